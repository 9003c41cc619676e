//! The right-hand side of eq. (IV.24) in `D` dimensions, written once for any dimension from
//! the scalar pair equations of [`super::equations`]: the fluid pairs, the dummy walls of
//! [`crate::boundary::walls_nd`] (Adami et al. 2012, docs/theory.md §3.3), δ-SPH's density
//! diffusion with its renormalised gradient (docs/theory.md §0.4), and the powers of the budget
//! exactly as the 2D scheme sums them ([`super::rates`]). This is the 3D solver; in 2D it is the
//! plain reference the vectorised passes are tested against (`tests/three_d.rs`).
//!
//! Each particle gathers its own neighbours (no writes to another particle's sums), in the cell
//! list's order, and the powers are summed exactly and rounded once ([`sum`]): the result is
//! bitwise the same for any thread count, and a rank of a domain decomposition that holds a
//! particle's neighbours gives its rates and its share of the sums bit for bit ([`Part`]).

mod plain;
mod renorm;
mod rig;
pub use rig::frame_of_planar;
mod sum;

pub use renorm::renormalised;

pub use sum::PowersSum;

use super::equations::{self, PairSide};
use super::{Physics, Powers};
use crate::boundary::walls_nd::{GhostsNd, WallsNd};
use crate::domain::Domain;
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::motion::six_dof::{Frame3, SixDof};
use crate::motion::{Tank, TankSample};
use crate::neighbours::{CellList, NeighbourError};
use crate::particles::RigState;
use crate::particles::Vector;
use rayon::prelude::*;
use std::sync::Arc;

/// Particles per chunk of the rates pass.
const CHUNK: usize = 512;

/// What one rank of a domain decomposition evaluates: its own particles among those it holds
/// (its own and its halo, in the order of their indices in the whole), and the lower corners of
/// the whole, which anchor the cell grids so that every neighbour comes in the order the whole
/// would give it (docs/architecture.md, "the decomposition").
pub struct Part<'a, const D: usize> {
    /// Whether each particle given is this rank's: its rates and its powers are computed (the
    /// others, its halo, are only neighbours).
    pub owned: &'a [bool],
    /// The lower corner of the whole fluid (the positions evaluated).
    pub fluid_lo: Vector<D>,
    /// The lower corner of the whole set of wall particles with fluid in reach, from this
    /// rank's (every rank's reduced).
    pub ghost_lo: &'a mut dyn FnMut(Vector<D>) -> Vector<D>,
}

/// The lower corner of `pos` (+∞ for none).
pub fn lower_corner<const D: usize>(pos: &[Vector<D>]) -> Vector<D> {
    pos.iter().fold([f64::INFINITY; D], |lo, p| {
        std::array::from_fn(|a| if p[a] < lo[a] { p[a] } else { lo[a] })
    })
}

/// The anchors of a cell grid with lower corner `lo`: the rows' axes (all but x) where open.
fn anchors<const D: usize>(lo: Vector<D>, domain: &Domain<D>) -> [Option<f64>; D] {
    std::array::from_fn(|a| (a > 0 && !domain.periodic(a)).then_some(lo[a]))
}

/// The scheme in `D` dimensions: kernel, physics, the box, δ-SPH's δ and the dummy walls.
#[derive(Debug, Clone)]
pub struct SchemeNd<const D: usize> {
    pub kernel: WendlandC2,
    pub physics: Physics<D>,
    pub domain: Domain<D>,
    /// The δ-SPH coefficient δ (docs/theory.md §0.4); 0: no density diffusion (the paper's).
    pub delta: f64,
    /// The dummy wall particles of the box's walls and solids; `None`: no walls (a periodic
    /// box).
    pub walls: Option<Arc<WallsNd<D>>>,
    /// A 3D tank's prescribed motion: the body force of the tank frame (eq. 10.1,
    /// [`crate::motion::six_dof`]) and its power P_ext; `None`: a fixed tank.
    pub motion: Option<Arc<SixDof>>,
    /// A tank moving in its x–z plane as a 2D tank does (surge, heave and roll, positive from x
    /// towards z; about y in 3D), prescribed or on a structure, the sway or roll rig, which the
    /// fluid's load drives (docs/theory.md §10, §11): a 2D case's moving tank, a 3D tank on a
    /// rig; `None` without one.
    pub planar: Option<Arc<Tank>>,
}

fn to3<const D: usize>(p: Vector<D>) -> Vector<3> {
    std::array::from_fn(|a| if a < D { p[a] } else { 0.0 })
}

/// Rates of one fluid particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RatesNd<const D: usize> {
    /// Dρ/Dt (fluid and wall neighbours, δ-SPH's D_i).
    pub drho: f64,
    /// Du/Dt including gravity.
    pub acc: Vector<D>,
    /// De/Dt.
    pub de: f64,
}

impl<const D: usize> Default for RatesNd<D> {
    fn default() -> Self {
        Self {
            drho: 0.0,
            acc: [0.0; D],
            de: 0.0,
        }
    }
}

/// The data of a set of points gathered in their cell list's order (for locality: a pass
/// reads its neighbours' data from contiguous ranges).
#[derive(Debug, Default)]
struct Sorted<const D: usize> {
    vel: Vec<Vector<D>>,
    rho: Vec<f64>,
    mass: Vec<f64>,
    p: Vec<f64>,
    /// m/ρ.
    vol: Vec<f64>,
}

impl<const D: usize> Sorted<D> {
    fn gather(
        &mut self,
        order: &[usize],
        vel: &[Vector<D>],
        rho: &[f64],
        mass: &[f64],
        ph: &Physics<D>,
    ) {
        self.vel.clear();
        self.vel.extend(order.iter().map(|&i| vel[i]));
        self.rho.clear();
        self.rho.extend(order.iter().map(|&i| rho[i]));
        self.mass.clear();
        self.mass.extend(order.iter().map(|&i| mass[i]));
        self.p.clear();
        self.p.extend(self.rho.iter().map(|&r| ph.pressure(r)));
        self.vol.clear();
        self.vol
            .extend(self.mass.iter().zip(&self.rho).map(|(m, r)| m / r));
    }
}

/// Storage reused between evaluations.
#[derive(Debug, Default)]
pub struct WorkspaceNd<const D: usize> {
    cells: CellList<D>,
    ghost_cells: CellList<D>,
    /// The wall particles with fluid in reach, as the last evaluation saw them (in their own
    /// order; `ghost_order` their cell order).
    pub ghosts: GhostsNd<D>,
    /// The ghosts' viscous velocity, pressure and volume in their cell order.
    ghost_sorted: (Vec<Vector<D>>, Vec<f64>, Vec<f64>),
    fluid: Sorted<D>,
    /// ⟨∇ρ⟩^L of each particle in cell order (δ-SPH), empty without it.
    grad: Vec<Vector<D>>,
    sorted_rates: Vec<RatesNd<D>>,
    /// The rates of the last evaluation, in particle order.
    pub rates: Vec<RatesNd<D>>,
}

/// What the rates pass reads.
struct Pass<'a, const D: usize> {
    fl: &'a Sorted<D>,
    /// The fluid's positions in cell order (wrapped along periodic axes).
    spos: &'a [Vector<D>],
    grad: &'a [Vector<D>],
    delta_coef: f64,
    cells: &'a CellList<D>,
    /// The ghosts' (viscous velocity, pressure, volume) in their cell order and their list.
    #[allow(clippy::type_complexity)]
    ghosts: Option<(&'a (Vec<Vector<D>>, Vec<f64>, Vec<f64>), &'a CellList<D>)>,
    walls: Option<&'a WallsNd<D>>,
    frame: Option<Frame3>,
    /// The frame whose carried velocity the walls' power P_tank is taken with (the tank's
    /// position and velocity are known before the pass, also on a rig).
    carry: Option<Frame3>,
    /// Sum the walls' load for a planar tank on a rig.
    planar: bool,
}

#[inline(always)]
fn dot<const D: usize>(a: Vector<D>, b: Vector<D>) -> f64 {
    let mut s = a[0] * b[0];
    for k in 1..D {
        s += a[k] * b[k];
    }
    s
}

impl<const D: usize> SchemeNd<D> {
    /// The scheme without walls or δ-SPH.
    pub fn new(kernel: WendlandC2, physics: Physics<D>, domain: Domain<D>) -> Self {
        assert!(D == 2 || D == 3, "the scheme runs in 2 or 3 dimensions");
        Self {
            kernel,
            physics,
            domain,
            delta: 0.0,
            walls: None,
            motion: None,
            planar: None,
        }
    }

    /// The tank frame at time t (a moving 3D tank), `None` for a fixed tank; a tank on a rig
    /// in the structure's state `rig`, with its last evaluated acceleration (what the walls and
    /// the gauges see, docs/theory.md §10.4).
    pub fn frame_at(&self, t: f64, rig: RigState) -> Option<Frame3> {
        if let Some(tank) = &self.planar {
            let k = tank.wall_kinematics(t, rig);
            return Some(frame_of_planar::<D>(
                &tank.frame(&k, self.plane_gravity()),
                &k,
            ));
        }
        let m = self.motion.as_ref()?;
        assert!(D == 3, "a six-degree-of-freedom motion is a 3D tank's");
        Some(m.frame(t, to3(self.physics.gravity)))
    }

    /// The case's gravity in a planar tank's x–z plane.
    fn plane_gravity(&self) -> [f64; 2] {
        let g = self.physics.gravity;
        [g[0], g[D - 1]]
    }

    /// The apparent gravity g + b(r, 0) at the tank point r (the walls' hydrostatic
    /// extrapolation and the gauges): the case's g without a frame, bit for bit.
    #[inline]
    pub fn apparent_gravity(&self, frame: Option<&Frame3>, r: Vector<D>) -> Vector<D> {
        let g = self.physics.gravity;
        match frame {
            None => g,
            Some(f) => {
                let b = f.body(to3(r), [0.0; 3]);
                std::array::from_fn(|a| g[a] + b[a])
            }
        }
    }

    /// The rates of every particle (into `ws.rates`) and the summed powers of the budget, at
    /// time `t` (a moving tank's frame; a tank on a rig at rest, see [`SchemeNd::rhs_rig`]).
    #[allow(clippy::too_many_arguments)]
    pub fn rhs(
        &self,
        ws: &mut WorkspaceNd<D>,
        t: f64,
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        rho: &[f64],
        mass: &[f64],
    ) -> Result<Powers, NeighbourError> {
        Ok(self
            .rhs_rig(ws, t, RigState::default(), pos, vel, rho, mass)?
            .0)
    }

    /// [`SchemeNd::rhs`] with the structure of a tank on a rig at `rig`, and what the tank feels:
    /// the walls' load of this evaluation drives the structure (eq. 10.3), whose acceleration
    /// sets the body force added after the pass (the body force does not change the load).
    #[allow(clippy::too_many_arguments)]
    pub fn rhs_rig(
        &self,
        ws: &mut WorkspaceNd<D>,
        t: f64,
        rig: RigState,
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        rho: &[f64],
        mass: &[f64],
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        let sum = self.rhs_part(ws, t, rig, pos, vel, rho, mass, None)?;
        let mut pw = sum.value();
        let sample = self.planar.as_ref().map(|tank| {
            let kin = self.planar_kinematics(tank, t, rig, &pw);
            let body = self.add_planar_body(tank, &kin, ws, pos, vel, mass, None);
            self.planar_sample(tank, kin, t, rig, &body, &mut pw)
        });
        pw.max_speed = pw.max_speed.sqrt();
        pw.max_acc = pw.max_acc.sqrt();
        Ok((pw, sample))
    }

    /// The rates (into `ws.rates`) of the particles `part` owns (all without one) and their
    /// powers' exact sums, before a rig's body force: the pass of [`SchemeNd::rhs_rig`].
    #[allow(clippy::too_many_arguments)]
    pub fn rhs_part(
        &self,
        ws: &mut WorkspaceNd<D>,
        t: f64,
        rig: RigState,
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        rho: &[f64],
        mass: &[f64],
        mut part: Option<Part<D>>,
    ) -> Result<PowersSum, NeighbourError> {
        let n = pos.len();
        let (kernel, ph) = (&self.kernel, &self.physics);
        let support = kernel.support();
        let fluid_lo = part
            .as_ref()
            .map_or_else(|| lower_corner(pos), |p| p.fluid_lo);
        let anchor = anchors(fluid_lo, &self.domain);
        if let Err(e) = ws.cells.build_anchored(pos, &self.domain, support, anchor) {
            // the other ranks wait for this one's walls' corner: it takes part, then stops
            if let (Some(p), Some(_)) = (part.as_mut(), &self.walls) {
                (p.ghost_lo)([f64::INFINITY; D]);
            }
            return Err(e);
        }
        ws.fluid.gather(ws.cells.order(), vel, rho, mass, ph);
        let fl = &ws.fluid;
        let frame = self.frame_at(t, rig);
        ws.ghosts = GhostsNd::default();
        if let Some(w) = &self.walls {
            let mut g = std::mem::take(&mut ws.ghosts);
            let gravity = |r: Vector<D>| self.apparent_gravity(frame.as_ref(), r);
            w.extrapolate(
                kernel, &ws.cells, &fl.vel, &fl.p, &fl.rho, &gravity, ph.rho0, ph.c0, &mut g,
            );
            ws.ghosts = g;
            let mut ghost_lo = lower_corner(&ws.ghosts.pos);
            if let Some(p) = part.as_mut() {
                // (every rank takes part, with walls in reach or not)
                ghost_lo = (p.ghost_lo)(ghost_lo);
            }
            if !ws.ghosts.is_empty() {
                let anchor = anchors(ghost_lo, &self.domain);
                ws.ghost_cells
                    .build_anchored(&ws.ghosts.pos, &self.domain, support, anchor)?;
                let (o, gs) = (ws.ghost_cells.order(), &ws.ghosts);
                ws.ghost_sorted = (
                    o.iter().map(|&j| gs.vel_viscous[j]).collect(),
                    o.iter().map(|&j| gs.p[j]).collect(),
                    o.iter().map(|&j| gs.vol[j]).collect(),
                );
            }
        }
        let cells = &ws.cells;
        let spos = cells.sorted_positions();
        // δ-SPH's first pass: ⟨∇ρ⟩_i^L = L_i Σ_j (ρ_j − ρ_i) ∇_iW_ij V_j (docs/theory.md §0.4)
        ws.grad.clear();
        if self.delta > 0.0 {
            ws.grad = (0..n)
                .into_par_iter()
                .with_min_len(CHUNK)
                .map(|i| {
                    let (mut m, mut s) = ([[0.0; D]; D], [0.0; D]);
                    cells.for_each_sorted_neighbour(spos[i], |j, r, r2| {
                        if r2 == 0.0 {
                            return;
                        }
                        let vf = fl.vol[j] * kernel.grad_factor(r2.sqrt());
                        let dr = (fl.rho[j] - fl.rho[i]) * vf;
                        for a in 0..D {
                            for b in a..D {
                                m[a][b] -= vf * r[a] * r[b];
                            }
                            s[a] += dr * r[a];
                        }
                    });
                    for a in 0..D {
                        for b in 0..a {
                            m[a][b] = m[b][a];
                        }
                    }
                    renormalised(m, s)
                })
                .collect();
        }
        let ghosts = (!ws.ghosts.is_empty()).then_some((&ws.ghost_sorted, &ws.ghost_cells));
        let pass = Pass {
            fl,
            spos,
            grad: &ws.grad,
            delta_coef: self.delta * kernel.h * ph.c0,
            cells,
            ghosts,
            walls: self.walls.as_deref(),
            // a rig's body force waits for this pass's load (added below)
            frame: if self.planar.is_some() { None } else { frame },
            carry: frame,
            planar: self.planar.is_some(),
        };
        ws.sorted_rates.resize(n, RatesNd::default());
        let order = cells.order();
        let owned = part.as_ref().map(|p| p.owned);
        let sum = ws
            .sorted_rates
            .par_chunks_mut(CHUNK)
            .enumerate()
            .fold(PowersSum::default, |mut acc, (c, out)| {
                for (t, o) in out.iter_mut().enumerate() {
                    let k = c * CHUNK + t;
                    if owned.is_some_and(|w| !w[order[k]]) {
                        *o = RatesNd::default();
                        continue;
                    }
                    let (r, pw) = self.particle(k, &pass);
                    *o = r;
                    acc.push(&pw);
                }
                acc
            })
            .reduce(PowersSum::default, |mut a, b| {
                a.merge(&b);
                a
            });
        ws.rates.resize(n, RatesNd::default());
        for (k, &i) in order.iter().enumerate() {
            ws.rates[i] = ws.sorted_rates[k];
        }
        Ok(sum)
    }

    /// The rates of the particle at `i` of the cell order and its terms of the summed powers
    /// (docs/theory.md §3.2, §5, as [`super::rates`] forms them).
    #[inline]
    fn particle(&self, i: usize, pass: &Pass<D>) -> (RatesNd<D>, Powers) {
        let (kernel, ph, fl) = (&self.kernel, &self.physics, pass.fl);
        let (ui, rho_i, p_i, m_i) = (fl.vel[i], fl.rho[i], fl.p[i], fl.mass[i]);
        let at = pass.spos[i];
        let inv_rho_i = 1.0 / rho_i;
        let me = PairSide {
            r: [0.0; D],
            u: ui,
            rho: rho_i,
            p: p_i,
            m: m_i,
        };
        let grad = pass.grad;
        // the fluid pairs (IV.24), and δ-SPH's Σ_j V_j F ψ_ij·r_ij
        let (mut drho_f, mut a_f, mut heat_f, mut diff) = (0.0, [0.0; D], 0.0, 0.0);
        let mut pairs = 0u64;
        pass.cells.for_each_sorted_neighbour(at, |j, r, r2| {
            if r2 == 0.0 {
                return;
            }
            pairs += 1;
            let f = kernel.grad_factor(r2.sqrt());
            let side = PairSide {
                r: r.map(|x| -x),
                u: fl.vel[j],
                rho: fl.rho[j],
                p: fl.p[j],
                m: fl.mass[j],
            };
            // r_ij = r_i − r_j: me at the origin, j at −r
            let t = equations::pair_rates(&me, &side, f, ph.mu);
            drho_f += t.drho;
            for a in 0..D {
                a_f[a] += t.acc_p[a] + t.acc_v[a];
            }
            heat_f += t.heat;
            if !grad.is_empty() {
                let vf = fl.vol[j] * f;
                diff += equations::delta_pair(vf, rho_i, fl.rho[j], grad[i], grad[j], r);
            }
        });
        // the wall pairs: velocity 0 in continuity and pressure, the viscous velocity in the
        // viscous term; a dummy wall only pushes (p_i⁺, docs/theory.md §3.3)
        let (mut drho_g, mut a_pg, mut a_vg) = (0.0, [0.0; D], [0.0; D]);
        if let Some(((g_vel, g_p, g_vol), gc)) = pass.ghosts {
            let p_wall_i = p_i.max(0.0);
            gc.for_each_sorted_neighbour(at, |g, r, r2| {
                if r2 == 0.0 {
                    return;
                }
                pairs += 1;
                let f = kernel.grad_factor(r2.sqrt());
                let v_j = g_vol[g];
                let coef = v_j * inv_rho_i;
                let uji_r = equations::uji_dot_rij(ui, [0.0; D], r);
                drho_g += equations::continuity(rho_i, v_j, f, uji_r);
                let cp = equations::pressure_factor(coef, p_wall_i, g_p[g], f);
                let uvji_r = equations::uji_dot_rij(ui, g_vel[g], r);
                let pi = equations::pi_ij_in(D, uvji_r, r2);
                let cv = equations::viscous_factor(ph.mu, coef, pi, f);
                for a in 0..D {
                    a_pg[a] += cp * r[a];
                    a_vg[a] += cv * r[a];
                }
            });
        }
        let mut approach = 0.0;
        if let Some(w) = pass.walls {
            // the contact repulsion, a normal wall force: its work is part of P_wall,p
            let a = w.contact(at, ph.c0);
            for k in 0..D {
                a_pg[k] += a[k];
            }
            approach = w.approach_rate(at, ui, ph.c0);
        }
        let delta_coef = pass.delta_coef;
        let d_delta = delta_coef * diff;
        let drho = drho_f + drho_g + d_delta;
        // a moving tank's body force beyond g (eq. 10.1), its work P_ext; the walls' force on
        // the particle times the tank's velocity there is its share of P_tank, the power the
        // tank gives the fluid in the lab (eq. 10.4: F·V_O + M·Ω = Σ_i f_i·(V_O + Ω × ρ_i))
        let b: Vector<D> = match &pass.frame {
            None => [0.0; D],
            Some(f) => {
                let b3 = f.body(to3(at), to3(ui));
                std::array::from_fn(|a| b3[a])
            }
        };
        let p_tank = match &pass.carry {
            None => 0.0,
            Some(f) => {
                let vc = f.carried(to3(at));
                m_i * (0..D).map(|a| (a_pg[a] + a_vg[a]) * vc[a]).sum::<f64>()
            }
        };
        let acc: Vector<D> =
            std::array::from_fn(|a| a_f[a] + a_pg[a] + a_vg[a] + ph.gravity[a] + b[a]);
        let p_rho2 = equations::p_over_rho2(p_i, inv_rho_i);
        // wall viscous work goes into heat: ė_i += −u_i·a_i^{visc,wall} (docs/theory.md §3.2)
        let u_avg = dot(ui, a_vg);
        // De/Dt = (p_i/ρ_i²) Dρ_i/Dt + viscous heating (IV.24 corrected, docs/theory.md §0)
        let de = p_rho2 * drho + heat_f - u_avg;
        let p_visc_wall = m_i * u_avg;
        let pw = Powers {
            budget: Budget {
                c: m_i * p_rho2 * drho,
                db: -m_i * heat_f + p_visc_wall,
                visc_wall: p_visc_wall,
                wall: m_i * (dot(ui, a_pg) + p_rho2 * drho_g),
                delta: m_i * p_rho2 * d_delta,
                ext: m_i * dot(ui, b),
                tank: p_tank,
                ..Budget::default()
            },
            p_gravity: m_i * dot(ph.gravity, ui),
            dek_dt: m_i * dot(ui, acc),
            dei_dt: m_i * de,
            max_speed: dot(ui, ui),
            max_acc: dot(acc, acc),
            max_approach: approach,
            pairs,
            // the walls' load in the x–z plane (a planar tank's, eq. 10.3): Σ m a_wall and
            // its moment Σ m (x a_z − z a_x) about the origin
            wall_force: if pass.planar {
                [m_i * (a_pg[0] + a_vg[0]), m_i * (a_pg[D - 1] + a_vg[D - 1])]
            } else {
                [0.0; 2]
            },
            wall_moment: if pass.planar {
                let (fx, fz) = (a_pg[0] + a_vg[0], a_pg[D - 1] + a_vg[D - 1]);
                m_i * (at[0] * fz - at[D - 1] * fx)
            } else {
                0.0
            },
        };
        (RatesNd { drho, acc, de }, pw)
    }
}
