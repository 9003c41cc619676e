//! Right-hand side of the WCSPH scheme (paper eq. IV.24–IV.25 with the corrections of spec
//! `methods.md` §0, as written out in spec §2), and the exact power bookkeeping of spec §3.2/§5.
//!
//! The scheme knows nothing of output: it maps a state to rates and powers.

use crate::boundary::{DIM, Domain, GhostParams, Ghosts, Vec2, Wall, build_ghosts};
use crate::kernel::WendlandC2;
use crate::neighbours::{CELLS_PER_SUPPORT, CellList, NeighbourError, UpperSweep};
use crate::parallel::{self, SetOnDrop};
use crate::simd::{F64x4, M64x4, lane_sum, load};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Physical constants of the scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physics {
    pub rho0: f64,
    pub c0: f64,
    /// Dynamic viscosity μ = ρ0 ν.
    pub mu: f64,
    pub gravity: Vec2,
}

impl Physics {
    /// Linear state equation p = c0² (ρ - ρ0)   (paper eq. II.2).
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        self.c0 * self.c0 * (rho - self.rho0)
    }
}

/// Monaghan–Cleary constant K = 2(n + 2)   (paper eq. IV.25).
pub const K_VISC: f64 = 2.0 * (DIM as f64 + 2.0);

/// Rates of one fluid particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ParticleRates {
    /// Dρ/Dt (fluid and ghost neighbours).
    pub drho: f64,
    /// Du/Dt including gravity.
    pub acc: Vec2,
    /// De/Dt.
    pub de: f64,
    /// m (p/ρ²) Dρ/Dt: contribution to P_C (eq. IV.28, spec §5.1).
    pub p_c: f64,
    /// Contribution to the fluid-fluid P_{D+B} (spec §0.2), ≤ 0.
    pub p_db_fluid: f64,
    /// m u·a^{visc,ghost}: viscous power at the walls, ≤ 0 (spec §3.2, P_visc,wall).
    pub p_visc_wall: f64,
    /// m [u·a^{p,ghost} + (p/ρ²)(Dρ/Dt)^{ghost}]: ghost pressure power (spec §3.2, P_wall,p).
    pub p_wall_p: f64,
}

/// Summed powers of one right-hand-side evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Powers {
    /// P_C^SPH = Σ m (p/ρ²) Dρ/Dt   (eq. IV.28, corrected; spec §5.1).
    pub p_c: f64,
    /// P_{D+B}^SPH including the wall viscous part (spec §5.1), ≤ 0.
    pub p_db: f64,
    /// The wall part of P_{D+B} (P_visc,wall, spec §3.2), ≤ 0.
    pub p_visc_wall: f64,
    /// P_wall,p (spec §3.2).
    pub p_wall: f64,
    /// Power of gravity Σ m g·u = -dE_P/dt.
    pub p_gravity: f64,
    /// Σ m u·a (= dE_K/dt).
    pub dek_dt: f64,
    /// Σ m ė (= dE_I/dt).
    pub dei_dt: f64,
    /// max |u| over fluid particles.
    pub max_speed: f64,
    /// max |a| over fluid particles.
    pub max_acc: f64,
    /// Number of ordered (fluid, neighbour) pairs inside the support, neighbour ≠ self.
    pub pairs: u64,
}

impl Powers {
    /// Sums of the powers and counts, maxima of the speeds.
    fn add(mut self, o: &Powers) -> Powers {
        self.p_c += o.p_c;
        self.p_db += o.p_db;
        self.p_visc_wall += o.p_visc_wall;
        self.p_wall += o.p_wall;
        self.p_gravity += o.p_gravity;
        self.dek_dt += o.dek_dt;
        self.dei_dt += o.dei_dt;
        self.max_speed = self.max_speed.max(o.max_speed);
        self.max_acc = self.max_acc.max(o.max_acc);
        self.pairs += o.pairs;
        self
    }
}

/// Reusable storage for right-hand-side evaluations: once warmed up, an evaluation allocates
/// only the short lists of work items of its parallel passes (one entry per block of rows or
/// chunk of points, a few dozen at 10⁴ particles), no per-particle storage.
#[derive(Debug, Default)]
pub struct Workspace {
    pub ghosts: Ghosts,
    /// Cell list of the fluid particles, and one of the ghosts.
    fluid_cells: CellList,
    ghost_cells: CellList,
    fluid_p: Vec<f64>,
    /// Fluid and ghost point data in cell order (structure of arrays) for the pair loops.
    fluid: FluidSorted,
    ghost: GhostSorted,
    /// Fluid-fluid sums of the symmetric pass, in cell order: those a block of rows adds to
    /// its own points, and those it adds to the points of the next block.
    acc: PairAcc,
    acc_up: PairAcc,
    /// Rates in cell order.
    sorted_rates: Vec<(ParticleRates, u32)>,
    /// Partial sums of the powers over fixed chunks.
    partials: Vec<Powers>,
    /// Work of each chunk of the rates pass in the last evaluation (points plus ghost pairs):
    /// the weights that cut the next evaluation's chunks into the threads' runs.
    rates_work: Vec<usize>,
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
struct FluidSorted {
    x: Vec<f64>,
    z: Vec<f64>,
    ux: Vec<f64>,
    uz: Vec<f64>,
    rho: Vec<f64>,
    inv_rho: Vec<f64>,
    p: Vec<f64>,
    vol: Vec<f64>,
    mass: Vec<f64>,
}

impl FluidSorted {
    /// The columns, in the order x, z, u_x, u_z, ρ, 1/ρ, p, V, m.
    fn columns_mut(&mut self) -> [&mut Vec<f64>; 9] {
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
/// velocity (spec §3.1).
#[derive(Debug, Default)]
struct GhostSorted {
    x: Vec<f64>,
    z: Vec<f64>,
    umx: Vec<f64>,
    umz: Vec<f64>,
    uvx: Vec<f64>,
    uvz: Vec<f64>,
    p: Vec<f64>,
    vol: Vec<f64>,
}

impl GhostSorted {
    /// The ghosts' data in the cell order of `cells`.
    fn gather(&mut self, g: &Ghosts, cells: &CellList) {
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
        for (k, &j) in cells.order().iter().enumerate() {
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
struct PairSums {
    drho: f64,
    a: Vec2,
    heat: f64,
    pairs: u32,
}

/// How the per-particle powers are summed into the totals of [`Powers`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reduction {
    /// Over fixed chunks of the cell order, each summed in order, then the chunks' sums in order:
    /// bitwise the same for any thread count (the default).
    #[default]
    Ordered,
    /// A parallel tree reduction (rayon fold/reduce): the grouping of the sums depends on the
    /// thread count and on work stealing, so totals may differ in the last bits between runs.
    /// Kept to measure what determinism costs (`sph-energy bench --determinism`).
    Unordered,
}

/// The scheme: kernel, physics and boundaries.
#[derive(Debug, Clone)]
pub struct Scheme {
    pub kernel: WendlandC2,
    pub physics: Physics,
    pub domain: Domain,
    pub reduction: Reduction,
    walls: Vec<Wall>,
}

impl Scheme {
    pub fn new(kernel: WendlandC2, physics: Physics, domain: Domain) -> Self {
        let walls = domain.walls();
        Self {
            kernel,
            physics,
            domain,
            reduction: Reduction::Ordered,
            walls,
        }
    }

    /// Evaluate the rates of all fluid particles (read them with [`Workspace::rate`]) and the summed powers.
    pub fn rhs(
        &self,
        ws: &mut Workspace,
        pos: &[Vec2],
        vel: &[Vec2],
        rho: &[f64],
        mass: &[f64],
    ) -> Result<Powers, NeighbourError> {
        let n = pos.len();
        let ph = self.physics;
        ws.fluid_p.clear();
        ws.fluid_p.extend(rho.iter().map(|&r| ph.pressure(r)));
        let support = self.kernel.support();
        // The fluid cell list, and at the same time the ghosts, their cell list and their data
        // in cell order (independent serial work: one thread each).
        let (walls, domain) = (&self.walls, &self.domain);
        let (fluid_p, ghosts, ghost_cells, ghost) = (
            &ws.fluid_p,
            &mut ws.ghosts,
            &mut ws.ghost_cells,
            &mut ws.ghost,
        );
        // The ghosts' thread, done first, then takes part in the fluid list's parallel passes
        // (`rayon::yield_now` runs the pool's pending jobs: no pass of the build is a
        // `broadcast`, which it would not run) and waits, spinning, for the build's end, so that
        // it is awake for the passes that follow at once: a pool thread that finds no work falls
        // asleep within microseconds and takes ≈ 40 µs to wake (docs/performance.md).
        let fluid_built = AtomicBool::new(false);
        let (built, ghosts_built) = rayon::join(
            || {
                // set however the build ends (a panic included: the spinning thread must stop)
                let _done = SetOnDrop(&fluid_built);
                ws.fluid_cells.build(pos, domain, support)
            },
            || -> Result<(), NeighbourError> {
                build_ghosts(
                    walls,
                    &GhostParams {
                        support,
                        rho0: ph.rho0,
                        c0: ph.c0,
                        gravity: ph.gravity,
                    },
                    pos,
                    vel,
                    fluid_p,
                    mass,
                    ghosts,
                );
                ghost_cells.build(&ghosts.pos, domain, support)?;
                GhostSorted::gather(ghost, ghosts, ghost_cells);
                // (when this closure runs on the caller after the fluid build, the flag is set)
                while !fluid_built.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
                Ok(())
            },
        );
        built?;
        ghosts_built?;

        // Gather the point data in cell order so that the pair loops read contiguous memory.
        let fc = &ws.fluid_cells;
        {
            let fs = &mut ws.fluid;
            let (order, spos, fluid_p) = (fc.order(), fc.sorted_positions(), &ws.fluid_p);
            // in chunks cut into runs per thread like the pair blocks below, so that a thread
            // mostly writes the data it then reads (each element written once: the same for
            // any thread count)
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
        // Fluid-fluid pairs, each evaluated once with both sides updated, over blocks of cell
        // rows: a block writes the sums of its own points and, into separate upper sums, those of
        // the next block, so all blocks run in parallel; blocks whose reach wraps a periodic z
        // axis run last, in order. The blocks do not depend on the thread count: every sum is
        // bitwise the same for any number of threads.
        let rows = fc.rows();
        let per = ROWS_PER_BLOCK.max(CELLS_PER_SUPPORT);
        let nblocks = rows.div_ceil(per);
        let row_at = |r: usize| fc.row_start(r.min(rows));
        let wraps = |b: usize| fc.periodic_rows() && (b + 1) * per - 1 + CELLS_PER_SUPPORT >= rows;
        let (fs, kernel, mu) = (&ws.fluid, &self.kernel, ph.mu);
        let mut blocks: Vec<(usize, Dest)> = Vec::new();
        let (mut own_rest, mut up_rest) = (ws.acc.as_mut(), ws.acc_up.as_mut());
        let (mut own_at, mut up_at) = (0, 0);
        for b in (0..nblocks).filter(|&b| !wraps(b)) {
            let (lo, mid, hi) = (
                row_at(b * per),
                row_at((b + 1) * per),
                row_at((b + 2) * per),
            );
            let (_, tail) = own_rest.split_at(lo - own_at);
            let (own, tail) = tail.split_at(mid - lo);
            own_rest = tail;
            own_at = mid;
            let (_, tail) = up_rest.split_at(mid - up_at);
            let (up, tail) = tail.split_at(hi - mid);
            up_rest = tail;
            up_at = hi;
            blocks.push((
                b,
                Dest {
                    own,
                    own_base: lo,
                    up,
                    up_base: mid,
                },
            ));
        }
        // Each thread starts on a contiguous run of blocks holding its share of the points (about
        // the part of the cell order it gathered), then takes the far ends of the others' runs. Measured against rayon's `par_iter` over the blocks
        // (`bench --scaling`, 2 threads, five or six alternated pairs of runs): efficiency 0.94
        // against 0.88 (medians) at H/Δx = 200, 0.83 against 0.81 at 100; splitting rayon's
        // iterator to single blocks instead gave 0.89 of the throughput (the blocks then land on
        // either thread).
        parallel::for_each_balanced(
            blocks,
            |(_, dest)| dest.own.pairs.len(),
            |(b, mut dest)| {
                let targets = b * per..((b + 1) * per).min(rows);
                fluid_pairs(targets, &mut dest, fs, fc, kernel, mu);
            },
        );
        // blocks whose reach wraps a periodic z axis: last, in order, onto the own sums
        for b in (0..nblocks).filter(|&b| wraps(b)) {
            let targets = b * per..((b + 1) * per).min(rows);
            let mut dest = Dest {
                own: ws.acc.as_mut(),
                own_base: 0,
                up: ws.acc_up.as_mut().split_at(0).0,
                up_base: n,
            };
            fluid_pairs(targets, &mut dest, fs, fc, kernel, mu);
        }

        // Ghost pairs (gathered) and the rates of every fluid particle, in cell order.
        let (acc, acc_up, gs, gc) = (&ws.acc, &ws.acc_up, &ws.ghost, &ws.ghost_cells);
        let with_ghosts = !gs.x.is_empty();
        // One parallel pass over fixed chunks of the cell order: the rates of every particle and,
        // for the ordered reduction, each chunk's powers summed in order (then the chunks' sums
        // in order below): bitwise the same for any thread count.
        // (In place over fixed chunks: rayon's `collect_into_vec` here cost 2.7x this pass on
        // 2 threads, measured. The ghost pairs make the chunks of the bottom rows the heaviest:
        // an even split by points left one thread 100 ms of work against 56 ms for the other at
        // H/Δx = 100, measured. So the chunks are cut into the threads' runs by the work each
        // did in the last evaluation (points + ghost pairs; on the first, points), like the
        // pair blocks; measured against rayon's dynamic `par_chunks_mut` (2 threads, phase
        // timers, alternated runs, medians of the per-round ratios): this pass 0.87× the time at
        // H/Δx = 100 (12 rounds), 0.96× at 200 (8 rounds), and the RK4 updates that read its
        // rates 0.98× and 0.90×.)
        const RATES_CHUNK: usize = 512;
        let g = ph.gravity;
        let term = |k: usize, (r, pairs): &(ParticleRates, u32)| {
            let (u, m) = ([fs.ux[k], fs.uz[k]], fs.mass[k]);
            Powers {
                p_c: r.p_c,
                p_db: r.p_db_fluid + r.p_visc_wall,
                p_visc_wall: r.p_visc_wall,
                p_wall: r.p_wall_p,
                p_gravity: m * (g[0] * u[0] + g[1] * u[1]),
                dek_dt: m * (u[0] * r.acc[0] + u[1] * r.acc[1]),
                dei_dt: m * r.de,
                // squared here, the square root of the maxima taken once below (the same value:
                // √ is monotone)
                max_speed: u[0] * u[0] + u[1] * u[1],
                max_acc: r.acc[0] * r.acc[0] + r.acc[1] * r.acc[1],
                pairs: *pairs as u64,
            }
        };
        let ordered = self.reduction == Reduction::Ordered;
        ws.sorted_rates.resize(n, Default::default());
        ws.partials
            .resize(n.div_ceil(RATES_CHUNK), Powers::default());
        let chunks = n.div_ceil(RATES_CHUNK);
        if ws.rates_work.len() != chunks {
            ws.rates_work.clear();
            ws.rates_work.resize(chunks, RATES_CHUNK);
        }
        let items: Vec<_> = ws
            .sorted_rates
            .chunks_mut(RATES_CHUNK)
            .zip(ws.partials.iter_mut())
            .zip(ws.rates_work.iter_mut())
            .enumerate()
            .collect();
        parallel::for_each_balanced(
            items,
            |(_, (_, work))| **work,
            |(c, ((out, partial), work))| {
                let mut sum = Powers::default();
                let mut ghost_pairs = 0;
                for (t, o) in out.iter_mut().enumerate() {
                    let k = c * RATES_CHUNK + t;
                    let fl = acc.at(k, acc_up);
                    *o = finish_rates(k, &fl, fs, gs, gc, with_ghosts, kernel, &ph);
                    ghost_pairs += (o.1 - fl.pairs) as usize;
                    if ordered {
                        sum = sum.add(&term(k, o));
                    }
                }
                *partial = sum;
                *work = out.len() + ghost_pairs;
            },
        );
        let sorted = &ws.sorted_rates;
        let mut pw = match self.reduction {
            Reduction::Ordered => ws.partials.iter().fold(Powers::default(), |a, b| a.add(b)),
            Reduction::Unordered => (0..n)
                .into_par_iter()
                .fold(Powers::default, |a, k| a.add(&term(k, &sorted[k])))
                .reduce(Powers::default, |a, b| a.add(&b)),
        };
        pw.max_speed = pw.max_speed.sqrt();
        pw.max_acc = pw.max_acc.sqrt();
        Ok(pw)
    }
}

/// Cell rows per block of the symmetric pass (at least [`CELLS_PER_SUPPORT`], the reach of the
/// half stencil).
const ROWS_PER_BLOCK: usize = CELLS_PER_SUPPORT;

/// Defines one instruction-set form of the pair pass [`fluid_pairs`] (attributes, name): the
/// whole body is expanded in each form because a closure defined inside a `#[target_feature]`
/// function is compiled for those features, one defined in a function inlined there is not
/// (measured: the window arithmetic stayed SSE2).
macro_rules! fluid_pairs_form {
    ($(#[$attr:meta])* fn $name:ident) => {
        $(#[$attr])*
        fn $name(
            rows: std::ops::Range<usize>,
            dest: &mut Dest,
            fs: &FluidSorted,
            cells: &CellList,
            kernel: &WendlandC2,
            mu: f64,
        ) {
            let splat = F64x4::splat;
            let (_, inv_h) = kernel.grad_constants();
            let c = PairConst {
                support2: splat(cells.support2()),
                half_inv_h: splat(0.5 * inv_h),
                neg_mu_k: splat(-(mu * K_VISC)),
                zero: F64x4::ZERO,
                one: F64x4::ONE,
                lane: F64x4::new([0.0, 1.0, 2.0, 3.0]),
            };
            for row in rows {
                let mut sweep = UpperSweep::new(cells, row);
                for k in sweep.points() {
                    let (xk, zk) = (fs.x[k], fs.z[k]);
                    let mut lanes = Lanes::new();
                    sweep.visit(k, |range, shift| {
                        let me = Target {
                            x: splat(xk - shift[0]),
                            z: splat(zk - shift[1]),
                            ux: splat(fs.ux[k]),
                            uz: splat(fs.uz[k]),
                            p: splat(fs.p[k]),
                            vol: splat(fs.vol[k]),
                        };
                        let (acc, base) = if range.start >= dest.up_base {
                            (&mut dest.up, dest.up_base)
                        } else {
                            (&mut dest.own, dest.own_base)
                        };
                        strip(&me, range, fs, base, acc, &c, &mut lanes);
                    });
                    let (acc, o) = (&mut dest.own, k - dest.own_base);
                    acc.drho[o] += lane_sum(lanes.drho);
                    acc.ax[o] += lane_sum(lanes.ax);
                    acc.az[o] += lane_sum(lanes.az);
                    acc.heat[o] += lane_sum(lanes.heat);
                    // both orders of each pair, counted at the target (only the total is used)
                    acc.pairs[o] += 2 * lanes.n;
                }
            }
        }
    };
}

/// Fluid-fluid pair sums of spec §2 for the points of the cell rows `rows`, each pair once with
/// both sides updated: `dest` receives the sums of both points.
/// With r_ij, u_ji = u_j - u_i, V = m/ρ and F = F(|r_ij|) (∇_iW_ij = F r_ij, ∇_jW_ji = -F r_ij):
///   Dρ_i/Dt += -ρ_i V_j F u_ji·r_ij,   Dρ_j/Dt += -ρ_j V_i F u_ji·r_ij          (continuity)
///   Du_i/Dt += (V_j/ρ_i) B r_ij,        Du_j/Dt -= (V_i/ρ_j) B r_ij,
///   B = [μ π_ij - (p_i + p_j)] F,  π_ij = -K u_ji·r_ij/r²                       (eq. IV.25)
///   heat_i += ½ μ (V_j/ρ_i) π_ij F u_ji·r_ij, heat_j likewise with V_i/ρ_j      (spec §0.2)
/// The sums are kept without each particle's own factor (ρ_i in Dρ_i/Dt, 1/ρ_i in the
/// acceleration and the heating), without the kernel constant c of F = c (1 - r/2h)³ and without
/// the ½ of the heating: `finish_rates` applies them once.
///
/// The neighbours of a target come as a few contiguous ranges of the cell order (the rows of its
/// half stencil trimmed to the support, [`CellList::for_each_upper_strip`]); each range is
/// evaluated [`LANES`] points at a time with contiguous loads and stores, candidates outside the
/// support masked to exact zeros (they add ±0 to every sum).
fn fluid_pairs(
    rows: std::ops::Range<usize>,
    dest: &mut Dest,
    fs: &FluidSorted,
    cells: &CellList,
    kernel: &WendlandC2,
    mu: f64,
) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::avx2() {
        // SAFETY: `simd::avx2` has checked at run time that the CPU has every feature the
        // function is compiled for. (Why `unsafe`: one binary that runs everywhere and uses the
        // AVX2 units where they exist; measured on an AVX-512 Xeon, one thread, H/Δx = 100:
        // 1.25× the pairs/s of the SSE2-only build, 1.18× this code's SSE2 form;
        // docs/performance.md.)
        unsafe { fluid_pairs_avx2(rows, dest, fs, cells, kernel, mu) };
        return;
    }
    fluid_pairs_sse2(rows, dest, fs, cells, kernel, mu);
}

fluid_pairs_form!(
    /// [`fluid_pairs`] compiled for x86-64-v3 (AVX2 and friends): each [`F64x4`] is one register.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn fluid_pairs_avx2
);

fluid_pairs_form!(
    /// [`fluid_pairs`] in the crate's baseline instruction set (SSE2 on x86-64).
    fn fluid_pairs_sse2
);

/// Points evaluated together by [`strip`]: one F64x4 vector (one AVX register, or two SSE2
/// registers). The lane count fixes the grouping of the sums, so the results do not depend on
/// the instruction set the crate is compiled for.
pub(crate) const LANES: usize = 4;

/// Constants of the pair terms.
struct PairConst {
    support2: F64x4,
    /// 1/(2h)
    half_inv_h: F64x4,
    /// -μ K
    neg_mu_k: F64x4,
    zero: F64x4,
    one: F64x4,
    /// lane index (0, 1, 2, 3)
    lane: F64x4,
}

/// The target's own data, in every lane.
struct Target {
    x: F64x4,
    z: F64x4,
    ux: F64x4,
    uz: F64x4,
    p: F64x4,
    vol: F64x4,
}

/// The target's sums, one per lane.
struct Lanes {
    drho: F64x4,
    ax: F64x4,
    az: F64x4,
    heat: F64x4,
    n: u32,
}

impl Lanes {
    fn new() -> Self {
        let z = F64x4::ZERO;
        Lanes {
            drho: z,
            ax: z,
            az: z,
            heat: z,
            n: 0,
        }
    }
}

/// The pairs of the target `me` (at its periodic image) with the points `range`, in windows of
/// [`LANES`] contiguous points (formulas in [`fluid_pairs`]). A range that is not a multiple of
/// [`LANES`] long ends with a window shifted back to end at `range.end`, whose lanes already
/// evaluated are masked (they add exact zeros); a range too close to the start of `acc` for that
/// is loaded point by point.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn strip(
    me: &Target,
    range: std::ops::Range<usize>,
    fs: &FluidSorted,
    base: usize,
    acc: &mut AccMut,
    c: &PairConst,
    lanes: &mut Lanes,
) {
    let (start, end) = (range.start, range.end);
    if end < base + LANES {
        let mut w = start;
        while w < end {
            let stop = end.min(w + LANES);
            let valid = c.lane.simd_lt(F64x4::splat((stop - w) as f64));
            strip_edge(me, w..stop, fs, base, acc, c, lanes, valid);
            w = stop;
        }
        return;
    }
    // The arrays from s0 = min(start, end - LANES) to end, sliced once: the windows inside need
    // no further bounds checks (w + LANES <= len is evident to the compiler).
    let s0 = start.min(end - LANES);
    let len = end - s0;
    let (x, z, ux, uz) = (
        &fs.x[s0..end],
        &fs.z[s0..end],
        &fs.ux[s0..end],
        &fs.uz[s0..end],
    );
    let (p, vol) = (&fs.p[s0..end], &fs.vol[s0..end]);
    let o = s0 - base;
    let (adrho, aax, aaz, aheat) = (
        &mut acc.drho[o..o + len],
        &mut acc.ax[o..o + len],
        &mut acc.az[o..o + len],
        &mut acc.heat[o..o + len],
    );
    let mut j = start - s0;
    while j < len {
        // the window [w, w + LANES); lanes below `j` were done by the previous window
        let w = j.min(len - LANES);
        let valid = c.lane.simd_ge(F64x4::splat((j - w) as f64));
        let [d, ax, az, h] = window(
            me,
            // element by element: an array `map` here is left as an out-of-line call with a
            // 192-byte memcpy per window (measured: 14 % of the RHS)
            [
                load(x, w),
                load(z, w),
                load(ux, w),
                load(uz, w),
                load(p, w),
                load(vol, w),
            ],
            valid,
            c,
            lanes,
        );
        let upd = |v: &mut [f64], d: F64x4| {
            let cur = load::<F64x4>(v, w) + d;
            v[w..w + LANES].copy_from_slice(&cur.to_array());
        };
        let sub = |v: &mut [f64], d: F64x4| {
            let cur = load::<F64x4>(v, w) - d;
            v[w..w + LANES].copy_from_slice(&cur.to_array());
        };
        sub(adrho, d);
        sub(aax, ax);
        sub(aaz, az);
        upd(aheat, h);
        j = w + LANES;
    }
}

/// The last window of a range whose full window would leave `acc`: the points are loaded one by
/// one (the lanes beyond the range repeat its first point, masked by `valid`).
#[allow(clippy::too_many_arguments)]
#[cold]
fn strip_edge(
    me: &Target,
    range: std::ops::Range<usize>,
    fs: &FluidSorted,
    base: usize,
    acc: &mut AccMut,
    c: &PairConst,
    lanes: &mut Lanes,
    valid: M64x4,
) {
    let (w, end) = (range.start, range.end);
    let pick = |v: &[f64]| {
        F64x4::new(std::array::from_fn(|l| {
            v[if w + l < end { w + l } else { w }]
        }))
    };
    let points = [
        pick(&fs.x),
        pick(&fs.z),
        pick(&fs.ux),
        pick(&fs.uz),
        pick(&fs.p),
        pick(&fs.vol),
    ];
    let [d, ax, az, h] = window(me, points, valid, c, lanes).map(|v| v.to_array());
    for l in 0..end - w {
        let o = w + l - base;
        acc.drho[o] -= d[l];
        acc.ax[o] -= ax[l];
        acc.az[o] -= az[l];
        acc.heat[o] += h[l];
    }
}

/// The pairs of the target `me` with the points (x, z, u_x, u_z, p, V) of one window: the
/// target's side added to `lanes`, the points' side returned as the increments
/// (V_i F u_ji·r_ij, V_i B r_ij, ½-less heating) to subtract, subtract, subtract and add.
#[inline(always)]
fn window(
    me: &Target,
    [x, z, ux, uz, p, vol]: [F64x4; 6],
    valid: M64x4,
    c: &PairConst,
    lanes: &mut Lanes,
) -> [F64x4; 4] {
    let t = pair_terms(me, [x, z, ux, uz, p], valid, c);
    lanes.add(vol, &t);
    [me.vol * t.fu, me.vol * t.brx, me.vol * t.brz, me.vol * t.hv]
}

impl Lanes {
    /// The target's side of the pair terms `t` with neighbour volumes `vol`.
    #[inline(always)]
    fn add(&mut self, vol: F64x4, t: &Terms) {
        self.drho -= vol * t.fu;
        self.ax += vol * t.brx;
        self.az += vol * t.brz;
        self.heat += vol * t.hv;
        self.n += t.count;
    }
}

/// The terms of pairs (formulas in [`fluid_pairs`]); exact zeros in the lanes outside the
/// support, at zero distance or not `valid`.
struct Terms {
    /// F u_ji·r_ij
    fu: F64x4,
    /// B r_ij
    brx: F64x4,
    brz: F64x4,
    /// ½ μ π_ij F u_ji·r_ij
    hv: F64x4,
    /// lanes inside the support
    count: u32,
}

#[inline(always)]
fn pair_terms(me: &Target, [x, z, ux, uz, p]: [F64x4; 5], valid: M64x4, c: &PairConst) -> Terms {
    let (rx, rz) = (me.x - x, me.z - z);
    let r2 = rx * rx + rz * rz;
    let inside = r2.simd_lt(c.support2) & r2.simd_gt(c.zero) & valid;
    // a masked lane is evaluated at r = s (finite) and its factor set to zero
    let r2 = inside.select(r2, c.support2);
    // ∇_iW_ij = F(r) r_ij, F = grad_coeff (1 - r/2h)³   (spec §1)
    // (the constant grad_coeff is applied to the sums in `finish_rates`)
    let t = c.one - r2.sqrt() * c.half_inv_h;
    let f = inside.select(t * t * t, c.zero);
    let uji_r = (ux - me.ux) * rx + (uz - me.uz) * rz;
    let fu = f * uji_r;
    // μ π_ij, π_ij = K u_ji·r_ji/|r_ji|² = -K u_ji·r_ij/r²   (eq. IV.25)
    let mpi = c.neg_mu_k * uji_r / r2;
    let b = (mpi - (me.p + p)) * f;
    Terms {
        fu,
        brx: b * rx,
        brz: b * rz,
        hv: mpi * fu,
        count: inside.count(),
    }
}

/// Fluid-fluid sums of every point in cell order (structure of arrays).
#[derive(Debug, Default)]
struct PairAcc {
    drho: Vec<f64>,
    ax: Vec<f64>,
    az: Vec<f64>,
    heat: Vec<f64>,
    pairs: Vec<u32>,
}

impl PairAcc {
    /// n entries (not zeroed: see [`AccMut::zero`]).
    fn resize(&mut self, n: usize) {
        for v in [&mut self.drho, &mut self.ax, &mut self.az, &mut self.heat] {
            v.resize(n, 0.0);
        }
        self.pairs.resize(n, 0);
    }

    fn as_mut(&mut self) -> AccMut<'_> {
        AccMut {
            drho: &mut self.drho,
            ax: &mut self.ax,
            az: &mut self.az,
            heat: &mut self.heat,
            pairs: &mut self.pairs,
        }
    }

    /// The sums of point k: these plus those of `up` (in this order).
    fn at(&self, k: usize, up: &PairAcc) -> PairSums {
        PairSums {
            drho: self.drho[k] + up.drho[k],
            a: [self.ax[k] + up.ax[k], self.az[k] + up.az[k]],
            heat: self.heat[k] + up.heat[k],
            pairs: self.pairs[k],
        }
    }
}

/// Where a block of rows puts its sums: its own points (from `own_base`) in the own sums, the
/// points of the next block (from `up_base`) in the upper sums. Blocks write disjoint parts, so
/// they run in parallel, and a point's total (own + upper) is grouped the same way for any
/// thread count.
struct Dest<'a> {
    own: AccMut<'a>,
    own_base: usize,
    up: AccMut<'a>,
    up_base: usize,
}

/// A contiguous part of [`PairAcc`].
struct AccMut<'a> {
    drho: &'a mut [f64],
    ax: &'a mut [f64],
    az: &'a mut [f64],
    heat: &'a mut [f64],
    pairs: &'a mut [u32],
}

impl<'a> AccMut<'a> {
    fn zero(&mut self) {
        for v in [
            &mut *self.drho,
            &mut *self.ax,
            &mut *self.az,
            &mut *self.heat,
        ] {
            v.fill(0.0);
        }
        self.pairs.fill(0);
    }

    /// This part, leaving an empty one in its place.
    fn take(&mut self) -> AccMut<'a> {
        AccMut {
            drho: std::mem::take(&mut self.drho),
            ax: std::mem::take(&mut self.ax),
            az: std::mem::take(&mut self.az),
            heat: std::mem::take(&mut self.heat),
            pairs: std::mem::take(&mut self.pairs),
        }
    }

    fn split_at(self, m: usize) -> (AccMut<'a>, AccMut<'a>) {
        let (d0, d1) = self.drho.split_at_mut(m);
        let (x0, x1) = self.ax.split_at_mut(m);
        let (z0, z1) = self.az.split_at_mut(m);
        let (h0, h1) = self.heat.split_at_mut(m);
        let (p0, p1) = self.pairs.split_at_mut(m);
        (
            AccMut {
                drho: d0,
                ax: x0,
                az: z0,
                heat: h0,
                pairs: p0,
            },
            AccMut {
                drho: d1,
                ax: x1,
                az: z1,
                heat: h1,
                pairs: p1,
            },
        )
    }
}

/// The ghost-pair sums of spec §2/§3.2 for the fluid point `k` (cell order), gathered, and its
/// rates from those and the fluid-fluid sums `fl`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn finish_rates(
    k: usize,
    fl: &PairSums,
    fs: &FluidSorted,
    gs: &GhostSorted,
    gc: &CellList,
    with_ghosts: bool,
    kernel: &WendlandC2,
    ph: &Physics,
) -> (ParticleRates, u32) {
    let ui = [fs.ux[k], fs.uz[k]];
    let (rho_i, inv_rho_i, p_i, m_i) = (fs.rho[k], fs.inv_rho[k], fs.p[k], fs.mass[k]);
    let mu = ph.mu;
    let mut pairs = fl.pairs;
    let (mut drho_g, mut a_pg, mut a_vg) = (0.0, [0.0; DIM], [0.0; DIM]);
    if with_ghosts {
        let support2 = gc.support2();
        gc.for_each_cell([fs.x[k], fs.z[k]], |range, shift| {
            let (px, pz) = (fs.x[k] - shift[0], fs.z[k] - shift[1]);
            for j in range {
                let rij = [px - gs.x[j], pz - gs.z[j]];
                let r2 = rij[0] * rij[0] + rij[1] * rij[1];
                if r2 >= support2 || r2 == 0.0 {
                    continue;
                }
                pairs += 1;
                let f = kernel.grad_factor(r2.sqrt());
                let v_j = gs.vol[j];
                // m_j/(ρ_iρ_j) = V_j/ρ_i
                let coef = v_j * inv_rho_i;
                // continuity with the mirrored velocity: -ρ_i V_j u_ji·∇_iW_ij   (spec §2)
                let uji_r = (gs.umx[j] - ui[0]) * rij[0] + (gs.umz[j] - ui[1]) * rij[1];
                drho_g += -rho_i * v_j * f * uji_r;
                // pressure: -m_j/(ρ_iρ_j) (p_i + p_j) ∇_iW_ij   (spec §2)
                let cp = -coef * (p_i + gs.p[j]) * f;
                // viscous with the ghost's viscous velocity (-u at a no-slip wall)   (eq. IV.25)
                let uvji_r = (gs.uvx[j] - ui[0]) * rij[0] + (gs.uvz[j] - ui[1]) * rij[1];
                let pi_ij = -K_VISC * uvji_r / r2;
                let cv = mu * coef * pi_ij * f;
                a_pg[0] += cp * rij[0];
                a_pg[1] += cp * rij[1];
                a_vg[0] += cv * rij[0];
                a_vg[1] += cv * rij[1];
            }
        });
    }
    // the fluid-fluid sums without their factors ρ_i and 1/ρ_i, the kernel constant c of
    // F = c (1 - r/2h)³ and the ½ of the heating (see `fluid_pairs`)
    let c = kernel.grad_constants().0;
    let (drho_f, a_f, heat_f) = (
        rho_i * (c * fl.drho),
        [inv_rho_i * (c * fl.a[0]), inv_rho_i * (c * fl.a[1])],
        inv_rho_i * (0.5 * c * fl.heat),
    );
    let drho = drho_f + drho_g;
    let acc = [
        a_f[0] + a_pg[0] + a_vg[0] + ph.gravity[0],
        a_f[1] + a_pg[1] + a_vg[1] + ph.gravity[1],
    ];
    let p_rho2 = p_i * inv_rho_i * inv_rho_i;
    // wall viscous work goes into heat: ė_i += -u_i·a_i^{visc,ghost}   (spec §3.2)
    let u_avg = ui[0] * a_vg[0] + ui[1] * a_vg[1];
    // De/Dt = (p_i/ρ_i²) Dρ_i/Dt + viscous heating   (spec §0.1, §2)
    let de = p_rho2 * drho + heat_f - u_avg;
    let u_apg = ui[0] * a_pg[0] + ui[1] * a_pg[1];
    (
        ParticleRates {
            drho,
            acc,
            de,
            p_c: m_i * p_rho2 * drho,
            p_db_fluid: -m_i * heat_f,
            p_visc_wall: m_i * u_avg,
            p_wall_p: m_i * (u_apg + p_rho2 * drho_g),
        },
        pairs,
    )
}
