//! The scheme's reusable storage: the cell lists, the ghosts, the point data gathered in cell
//! order (structure of arrays) and the pair sums. Once warmed up, an evaluation allocates only
//! the short lists of work items of its parallel passes (one entry per block of rows or chunk of
//! points), no per-particle storage.

use super::ParticleRates;
use crate::boundary::Ghosts;
use crate::neighbours::{CellList, ReachMap};
use crate::parallel;
use crate::particles::Vec2;

/// Reusable storage for right-hand-side evaluations.
#[derive(Debug, Default)]
pub struct Workspace {
    pub ghosts: Ghosts,
    /// Cell list of the fluid particles, and one of the ghosts.
    pub(super) fluid_cells: CellList,
    pub(super) ghost_cells: CellList,
    /// Which cells of the ghosts' list have ghosts in their stencil (the fluid points elsewhere
    /// skip their ghost query).
    pub(super) ghost_reach: ReachMap,
    pub(super) fluid_p: Vec<f64>,
    /// Fluid and ghost point data in cell order (structure of arrays) for the pair loops.
    pub(super) fluid: FluidSorted,
    pub(super) ghost: GhostSorted,
    /// Fluid-fluid sums of the symmetric pass, in cell order: those a block of rows adds to
    /// its own points, and those it adds to the points of the next block.
    pub(super) acc: PairAcc,
    pub(super) acc_up: PairAcc,
    /// δ-SPH's gradient sums (own and upper, as the pair sums; the columns as the gradient
    /// pass keeps them).
    pub(super) grad_acc: PairAcc,
    pub(super) grad_acc_up: PairAcc,
    /// Rates in cell order.
    pub(super) sorted_rates: Vec<(ParticleRates, u32)>,
    /// Partial sums of the powers over fixed chunks.
    pub(super) partials: Vec<super::Powers>,
    /// Work of each chunk of the rates pass in the last evaluation (points plus ghost pairs):
    /// the weights that cut the next evaluation's chunks into the threads' runs.
    pub(super) rates_work: Vec<usize>,
    /// δ-LES-SPH: the renormalised density gradients and D_i in cell order (empty without
    /// the closure; plain δ-SPH's gradients are in the fluid data, its D_i in the pair sums).
    pub(super) delta_grad: Vec<[f64; 2]>,
    pub(super) delta_drho: Vec<f64>,
    /// Plain δ-SPH: D_i = `delta_factor` × (the diffusion pair sum)/V_i (δ h c0 times the
    /// kernel's gradient constant); `None` without it.
    pub(super) delta_factor: Option<f64>,
    /// δ-LES-SPH: each point's ν_T and δ_i, and its sub-grid acceleration and heating
    /// (a_x, a_z, ė) in cell order (empty without the closure).
    pub(super) les_coef: Vec<[f64; 2]>,
    pub(super) sgs: Vec<[f64; 3]>,
    /// The pairs a plate cuts and their terms (kept between evaluations: no allocation per step).
    pub(super) plate_cuts: Vec<(usize, usize, [f64; 5])>,
    /// With `Some`, each evaluation adds the wall time of its passes here (`bench --case`).
    pub profile: Option<PassTimes>,
}

/// Wall seconds spent in each pass of the right-hand side, summed over evaluations.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct PassTimes {
    /// The fluid's cell list and its data gathered in cell order (with mirrored walls, the
    /// ghosts' construction too: the two run side by side).
    pub neighbours: f64,
    /// The dummy particles' extrapolation, their cell list and gathered data.
    pub walls: f64,
    /// δ-SPH's (or δ-LES-SPH's) density gradients and diffusion, and the eddy viscosity.
    pub delta: f64,
    /// The fluid–fluid pairs (and a plate's cut pairs).
    pub pairs: f64,
    /// The ghost pairs, the rates and the powers' reduction.
    pub rates: f64,
    /// A moving tank's body force and its power.
    pub frame: f64,
}

impl PassTimes {
    /// The sum of the passes.
    pub fn total(&self) -> f64 {
        self.neighbours + self.walls + self.delta + self.pairs + self.rates + self.frame
    }
}

/// A stopwatch over the passes: `lap(slot)` adds the time since the last lap to `slot`. Without
/// a profile it reads no clock.
pub(super) struct Laps(Option<std::time::Instant>);

impl Laps {
    pub(super) fn start(ws: &Workspace) -> Self {
        Self(ws.profile.map(|_| std::time::Instant::now()))
    }

    pub(super) fn lap(&mut self, ws: &mut Workspace, slot: fn(&mut PassTimes) -> &mut f64) {
        if let (Some(t0), Some(p)) = (self.0, ws.profile.as_mut()) {
            let now = std::time::Instant::now();
            *slot(p) += (now - t0).as_secs_f64();
            self.0 = Some(now);
        }
    }
}

impl Workspace {
    /// The rates of fluid particle `i` (particle order) from the last evaluation: they are kept in
    /// cell order, and read through the cell-order rank by whoever needs them (the RK4 stages),
    /// so no pass puts them back in particle order.
    #[inline]
    pub fn rate(&self, i: usize) -> &ParticleRates {
        &self.sorted_rates[self.fluid_cells.rank()[i]].0
    }

    /// The rates of all fluid particles in particle order (a copy).
    pub fn rates_by_particle(&self) -> Vec<ParticleRates> {
        (0..self.sorted_rates.len())
            .map(|i| *self.rate(i))
            .collect()
    }
}

/// Fluid point data in cell order.
#[derive(Debug, Default)]
pub(super) struct FluidSorted {
    pub(super) x: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) ux: Vec<f64>,
    pub(super) uz: Vec<f64>,
    pub(super) rho: Vec<f64>,
    pub(super) inv_rho: Vec<f64>,
    pub(super) p: Vec<f64>,
    pub(super) vol: Vec<f64>,
    pub(super) mass: Vec<f64>,
    /// δ-SPH's renormalised density gradient ⟨∇ρ⟩^L (written by its gradient pass after the
    /// gather; empty without δ-SPH).
    pub(super) gx: Vec<f64>,
    pub(super) gz: Vec<f64>,
}

impl FluidSorted {
    /// The columns, in the order x, z, u_x, u_z, ρ, 1/ρ, p, V, m.
    pub(super) fn columns_mut(&mut self) -> [&mut Vec<f64>; 9] {
        [
            &mut self.x,
            &mut self.z,
            &mut self.ux,
            &mut self.uz,
            &mut self.rho,
            &mut self.inv_rho,
            &mut self.p,
            &mut self.vol,
            &mut self.mass,
        ]
    }
}

/// Ghost point data in cell order: the mirrored velocity (continuity) and the viscous-term
/// velocity (docs/theory.md §3.2).
#[derive(Debug, Default)]
pub(super) struct GhostSorted {
    pub(super) x: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) umx: Vec<f64>,
    pub(super) umz: Vec<f64>,
    pub(super) uvx: Vec<f64>,
    pub(super) uvz: Vec<f64>,
    pub(super) p: Vec<f64>,
    pub(super) vol: Vec<f64>,
    /// Whether the wall pairs use max(p_i, 0) (the dummy model, docs/theory.md §3.3).
    pub(super) push_only: bool,
    /// The conserving pair (docs/theory.md §3.5), with 1/ρ0.
    pub(super) conserving: bool,
    pub(super) inv_rho0: f64,
    /// With plates: each ghost's face tag (0: seen by all; else only by the fluid on the side
    /// of face (tag − 1) % 2 of plate (tag − 1)/2); empty without plates.
    pub(super) face: Vec<u32>,
}

impl GhostSorted {
    /// The ghosts' data in the cell order of `cells`.
    pub(super) fn gather(&mut self, g: &Ghosts, cells: &CellList) {
        for v in [
            &mut self.x,
            &mut self.z,
            &mut self.umx,
            &mut self.umz,
            &mut self.uvx,
            &mut self.uvz,
            &mut self.p,
            &mut self.vol,
        ] {
            v.clear();
        }
        self.face.clear();
        for (k, &j) in cells.order().iter().enumerate() {
            if !g.face.is_empty() {
                self.face.push(g.face[j]);
            }
            let q = cells.sorted_positions()[k];
            self.x.push(q[0]);
            self.z.push(q[1]);
            self.umx.push(g.vel_mirror[j][0]);
            self.umz.push(g.vel_mirror[j][1]);
            self.uvx.push(g.vel_viscous[j][0]);
            self.uvz.push(g.vel_viscous[j][1]);
            self.p.push(g.p[j]);
            self.vol.push(g.mass[j] / g.rho[j]);
        }
    }
}

/// Fluid-fluid pair sums of one particle.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PairSums {
    pub(super) drho: f64,
    pub(super) a: Vec2,
    pub(super) heat: f64,
    /// δ-SPH's diffusion sum
    pub(super) diff: f64,
    pub(super) pairs: u32,
}

/// Fluid-fluid sums of every point in cell order (structure of arrays).
#[derive(Debug, Default)]
pub(super) struct PairAcc {
    pub(super) drho: Vec<f64>,
    pub(super) ax: Vec<f64>,
    pub(super) az: Vec<f64>,
    pub(super) heat: Vec<f64>,
    pub(super) diff: Vec<f64>,
    pub(super) pairs: Vec<u32>,
}

impl PairAcc {
    /// n entries (not zeroed: see [`AccMut::zero`]).
    pub(super) fn resize(&mut self, n: usize) {
        for v in [
            &mut self.drho,
            &mut self.ax,
            &mut self.az,
            &mut self.heat,
            &mut self.diff,
        ] {
            v.resize(n, 0.0);
        }
        self.pairs.resize(n, 0);
    }

    pub(super) fn as_mut(&mut self) -> AccMut<'_> {
        AccMut {
            drho: &mut self.drho,
            ax: &mut self.ax,
            az: &mut self.az,
            heat: &mut self.heat,
            diff: &mut self.diff,
            pairs: &mut self.pairs,
        }
    }

    /// The sums of point k: these plus those of `up` (in this order).
    pub(super) fn at(&self, k: usize, up: &PairAcc) -> PairSums {
        PairSums {
            drho: self.drho[k] + up.drho[k],
            a: [self.ax[k] + up.ax[k], self.az[k] + up.az[k]],
            heat: self.heat[k] + up.heat[k],
            diff: self.diff[k] + up.diff[k],
            pairs: self.pairs[k],
        }
    }
}

/// Where a block of rows puts its sums: its own points (from `own_base`) in the own sums, the
/// points of the next block (from `up_base`) in the upper sums. Blocks write disjoint parts, so
/// they run in parallel, and a point's total (own + upper) is grouped the same way for any
/// thread count.
pub(super) struct Dest<'a> {
    pub(super) own: AccMut<'a>,
    pub(super) own_base: usize,
    pub(super) up: AccMut<'a>,
    pub(super) up_base: usize,
}

/// A contiguous part of [`PairAcc`].
pub(super) struct AccMut<'a> {
    pub(super) drho: &'a mut [f64],
    pub(super) ax: &'a mut [f64],
    pub(super) az: &'a mut [f64],
    pub(super) heat: &'a mut [f64],
    pub(super) diff: &'a mut [f64],
    pub(super) pairs: &'a mut [u32],
}

impl<'a> AccMut<'a> {
    pub(super) fn zero(&mut self) {
        for v in [
            &mut *self.drho,
            &mut *self.ax,
            &mut *self.az,
            &mut *self.heat,
            &mut *self.diff,
        ] {
            v.fill(0.0);
        }
        self.pairs.fill(0);
    }

    /// This part, leaving an empty one in its place.
    pub(super) fn take(&mut self) -> AccMut<'a> {
        AccMut {
            drho: std::mem::take(&mut self.drho),
            ax: std::mem::take(&mut self.ax),
            az: std::mem::take(&mut self.az),
            heat: std::mem::take(&mut self.heat),
            diff: std::mem::take(&mut self.diff),
            pairs: std::mem::take(&mut self.pairs),
        }
    }

    pub(super) fn split_at(self, m: usize) -> (AccMut<'a>, AccMut<'a>) {
        let (d0, d1) = self.drho.split_at_mut(m);
        let (x0, x1) = self.ax.split_at_mut(m);
        let (z0, z1) = self.az.split_at_mut(m);
        let (h0, h1) = self.heat.split_at_mut(m);
        let (f0, f1) = self.diff.split_at_mut(m);
        let (p0, p1) = self.pairs.split_at_mut(m);
        (
            AccMut {
                drho: d0,
                ax: x0,
                az: z0,
                heat: h0,
                diff: f0,
                pairs: p0,
            },
            AccMut {
                drho: d1,
                ax: x1,
                az: z1,
                heat: h1,
                diff: f1,
                pairs: p1,
            },
        )
    }
}

impl Workspace {
    /// Gather the fluid point data in the cell order of the fluid cell list (so that the pair
    /// loops read contiguous memory) and zero the pair sums, in chunks cut into runs per thread
    /// like the pair blocks, so that a thread mostly writes the data it then reads (each element
    /// is written once: the same for any thread count).
    pub(super) fn gather_fluid(&mut self, pos: &[Vec2], vel: &[Vec2], rho: &[f64], mass: &[f64]) {
        let n = pos.len();
        let ws = self;
        let fc = &ws.fluid_cells;
        {
            let fs = &mut ws.fluid;
            let (order, spos, fluid_p) = (fc.order(), fc.sorted_positions(), &ws.fluid_p);
            let ch = parallel::chunk_len(n);
            let mut cols = fs.columns_mut().map(|c| {
                c.resize(n, 0.0);
                c.chunks_mut(ch)
            });
            // the pair sums of the same chunk zeroed in the same pass (parallel, and by the
            // thread whose pair blocks then mostly add to them)
            ws.acc.resize(n);
            ws.acc_up.resize(n);
            let (mut own, mut up) = (ws.acc.as_mut(), ws.acc_up.as_mut());
            let items: Vec<_> = (0..n.div_ceil(ch))
                .map(|b| {
                    let len = ch.min(n - b * ch);
                    let (o, rest) = own.take().split_at(len);
                    own = rest;
                    let (u, rest) = up.take().split_at(len);
                    up = rest;
                    (b * ch, cols.each_mut().map(|c| c.next().unwrap()), o, u)
                })
                .collect();
            parallel::for_each_balanced(
                items,
                |(_, [x, ..], _, _)| x.len(),
                |(start, [x, z, ux, uz, r, ir, p, v, m], mut own, mut up)| {
                    own.zero();
                    up.zero();
                    for t in 0..x.len() {
                        let k = start + t;
                        let i = order[k];
                        x[t] = spos[k][0];
                        z[t] = spos[k][1];
                        ux[t] = vel[i][0];
                        uz[t] = vel[i][1];
                        r[t] = rho[i];
                        ir[t] = 1.0 / rho[i];
                        p[t] = fluid_p[i];
                        v[t] = mass[i] / rho[i];
                        m[t] = mass[i];
                    }
                },
            );
        }
    }
}
