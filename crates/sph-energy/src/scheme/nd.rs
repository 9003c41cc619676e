//! The right-hand side of eq. (IV.24) in `D` dimensions, written once for any dimension from
//! the scalar pair equations of [`super::equations`]: the fluid pairs, the dummy walls of
//! [`crate::boundary::walls_nd`] (Adami et al. 2012, docs/theory.md §3.3), δ-SPH's density
//! diffusion with its renormalised gradient (docs/theory.md §0.4), and the powers of the budget
//! exactly as the 2D scheme sums them ([`super::rates`]). This is the 3D solver; in 2D it is the
//! plain reference the vectorised passes are tested against (`tests/three_d.rs`).
//!
//! Each particle gathers its own neighbours (no writes to another particle's sums), in the cell
//! list's order, and the powers are summed over fixed chunks in order: the result is bitwise
//! the same for any thread count.

use super::equations::{self, PairSide};
use super::{Physics, Powers};
use crate::boundary::walls_nd::{GhostsNd, WallsNd};
use crate::domain::Domain;
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::neighbours::{CellList, NeighbourError};
use crate::particles::Vector;
use rayon::prelude::*;
use std::sync::Arc;

/// Particles per chunk of the rates pass (the fixed grouping of the ordered power sums).
const CHUNK: usize = 512;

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

/// Storage reused between evaluations.
#[derive(Debug, Default)]
pub struct WorkspaceNd<const D: usize> {
    cells: CellList<D>,
    ghost_cells: CellList<D>,
    /// The wall particles with fluid in reach, as the last evaluation saw them.
    pub ghosts: GhostsNd<D>,
    p: Vec<f64>,
    /// ⟨∇ρ⟩^L of each particle (δ-SPH), empty without it.
    grad: Vec<Vector<D>>,
    /// The rates of the last evaluation, in particle order.
    pub rates: Vec<RatesNd<D>>,
    partials: Vec<Powers>,
}

/// ⟨∇φ⟩ = M⁻¹ s for D = 2 or 3 (Cramer's rule), M = Σ_j V_j r_ji ⊗ ∇_iW_ij; an isolated
/// particle (|det M| ≤ 1e-12 (Σ_a M_aa²)^{D/2}, no neighbours to renormalise with) keeps s.
fn renormalised<const D: usize>(m: [[f64; D]; D], s: Vector<D>) -> Vector<D> {
    let tr2: f64 = (0..D).map(|a| m[a][a] * m[a][a]).sum();
    match D {
        2 => {
            let g = super::delta::renormalised(&[m[0][0], m[0][1], m[1][0], m[1][1]], [s[0], s[1]]);
            std::array::from_fn(|a| g[a])
        }
        3 => {
            let det3 = |c: [[f64; 3]; 3]| {
                c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1])
                    - c[0][1] * (c[1][0] * c[2][2] - c[1][2] * c[2][0])
                    + c[0][2] * (c[1][0] * c[2][1] - c[1][1] * c[2][0])
            };
            let mm: [[f64; 3]; 3] = std::array::from_fn(|a| std::array::from_fn(|b| m[a][b]));
            let det = det3(mm);
            // (a NaN determinant is singular too)
            if det.abs() <= 1e-12 * tr2.powf(1.5) || det.is_nan() {
                return s;
            }
            // Cramer: column k replaced by s
            std::array::from_fn(|k| {
                let mut c = mm;
                for a in 0..3 {
                    c[a][k] = s[a];
                }
                det3(c) / det
            })
        }
        _ => unreachable!("the scheme runs in 2 or 3 dimensions"),
    }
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
        }
    }

    /// The rates of every particle (into `ws.rates`) and the summed powers of the budget.
    pub fn rhs(
        &self,
        ws: &mut WorkspaceNd<D>,
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        rho: &[f64],
        mass: &[f64],
    ) -> Result<Powers, NeighbourError> {
        let n = pos.len();
        let (kernel, ph) = (&self.kernel, &self.physics);
        let support = kernel.support();
        ws.cells.build(pos, &self.domain, support)?;
        ws.p.clear();
        ws.p.extend(rho.iter().map(|&r| ph.pressure(r)));
        ws.ghosts = GhostsNd::default();
        if let Some(w) = &self.walls {
            let mut g = std::mem::take(&mut ws.ghosts);
            w.extrapolate(
                kernel, &ws.cells, vel, &ws.p, rho, ph.gravity, ph.rho0, ph.c0, &mut g,
            );
            ws.ghosts = g;
            if !ws.ghosts.is_empty() {
                ws.ghost_cells
                    .build(&ws.ghosts.pos, &self.domain, support)?;
            }
        }
        let cells = &ws.cells;
        // δ-SPH's first pass: ⟨∇ρ⟩_i^L = L_i Σ_j (ρ_j − ρ_i) ∇_iW_ij V_j (docs/theory.md §0.4)
        ws.grad.clear();
        if self.delta > 0.0 {
            ws.grad = (0..n)
                .into_par_iter()
                .with_min_len(CHUNK)
                .map(|i| {
                    let (mut m, mut s) = ([[0.0; D]; D], [0.0; D]);
                    cells.for_each_neighbour(pos[i], |j, r, r2| {
                        if r2 == 0.0 {
                            return;
                        }
                        let vf = mass[j] / rho[j] * kernel.grad_factor(r2.sqrt());
                        for a in 0..D {
                            for b in 0..D {
                                m[a][b] -= vf * r[a] * r[b];
                            }
                            s[a] += (rho[j] - rho[i]) * vf * r[a];
                        }
                    });
                    renormalised(m, s)
                })
                .collect();
        }
        let delta_coef = self.delta * kernel.h * ph.c0;
        let ghosts = &ws.ghosts;
        let with_ghosts = !ghosts.is_empty();
        let (ghost_cells, grad, p) = (&ws.ghost_cells, &ws.grad, &ws.p);
        let walls = self.walls.as_deref();
        let gh = with_ghosts.then_some((ghosts, ghost_cells));
        ws.rates.resize(n, RatesNd::default());
        ws.partials.resize(n.div_ceil(CHUNK), Powers::default());
        ws.rates
            .par_chunks_mut(CHUNK)
            .zip(ws.partials.par_iter_mut())
            .enumerate()
            .for_each(|(c, (out, partial))| {
                let mut sum = Powers::default();
                for (t, o) in out.iter_mut().enumerate() {
                    let i = c * CHUNK + t;
                    let (r, pw) = self.particle(
                        i, pos, vel, rho, mass, p, grad, delta_coef, cells, gh, walls,
                    );
                    *o = r;
                    sum = sum.add(&pw);
                }
                *partial = sum;
            });
        let mut pw = ws.partials.iter().fold(Powers::default(), |a, b| a.add(b));
        pw.max_speed = pw.max_speed.sqrt();
        pw.max_acc = pw.max_acc.sqrt();
        Ok(pw)
    }

    /// The rates of particle `i` and its terms of the summed powers (docs/theory.md §3.2, §5,
    /// as [`super::rates`] forms them).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn particle(
        &self,
        i: usize,
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        rho: &[f64],
        mass: &[f64],
        p: &[f64],
        grad: &[Vector<D>],
        delta_coef: f64,
        cells: &CellList<D>,
        ghosts: Option<(&GhostsNd<D>, &CellList<D>)>,
        walls: Option<&WallsNd<D>>,
    ) -> (RatesNd<D>, Powers) {
        let (kernel, ph) = (&self.kernel, &self.physics);
        let (ui, rho_i, p_i, m_i) = (vel[i], rho[i], p[i], mass[i]);
        let inv_rho_i = 1.0 / rho_i;
        let me = PairSide {
            r: [0.0; D],
            u: ui,
            rho: rho_i,
            p: p_i,
            m: m_i,
        };
        // the fluid pairs (IV.24), and δ-SPH's Σ_j V_j F ψ_ij·r_ij
        let (mut drho_f, mut a_f, mut heat_f, mut diff) = (0.0, [0.0; D], 0.0, 0.0);
        let mut pairs = 0u64;
        cells.for_each_neighbour(pos[i], |j, r, r2| {
            if r2 == 0.0 {
                return;
            }
            pairs += 1;
            let f = kernel.grad_factor(r2.sqrt());
            let side = PairSide {
                r: r.map(|x| -x),
                u: vel[j],
                rho: rho[j],
                p: p[j],
                m: mass[j],
            };
            // r_ij = r_i − r_j: me at the origin, j at −r
            let t = equations::pair_rates(&me, &side, f, ph.mu);
            drho_f += t.drho;
            for a in 0..D {
                a_f[a] += t.acc_p[a] + t.acc_v[a];
            }
            heat_f += t.heat;
            if !grad.is_empty() {
                let vf = mass[j] / rho[j] * f;
                diff += equations::delta_pair(vf, rho_i, rho[j], grad[i], grad[j], r);
            }
        });
        // the wall pairs: velocity 0 in continuity and pressure, the viscous velocity in the
        // viscous term; a dummy wall only pushes (p_i⁺, docs/theory.md §3.3)
        let (mut drho_g, mut a_pg, mut a_vg) = (0.0, [0.0; D], [0.0; D]);
        if let Some((gs, gc)) = ghosts {
            let p_wall_i = p_i.max(0.0);
            gc.for_each_neighbour(pos[i], |g, r, r2| {
                if r2 == 0.0 {
                    return;
                }
                pairs += 1;
                let f = kernel.grad_factor(r2.sqrt());
                let v_j = gs.vol[g];
                let coef = v_j * inv_rho_i;
                let uji_r = equations::uji_dot_rij(ui, [0.0; D], r);
                drho_g += equations::continuity(rho_i, v_j, f, uji_r);
                let cp = equations::pressure_factor(coef, p_wall_i, gs.p[g], f);
                let uvji_r = equations::uji_dot_rij(ui, gs.vel_viscous[g], r);
                let pi = equations::pi_ij_in(D, uvji_r, r2);
                let cv = equations::viscous_factor(ph.mu, coef, pi, f);
                for a in 0..D {
                    a_pg[a] += cp * r[a];
                    a_vg[a] += cv * r[a];
                }
            });
        }
        let mut approach = 0.0;
        if let Some(w) = walls {
            // the contact repulsion, a normal wall force: its work is part of P_wall,p
            let a = w.contact(pos[i], ph.c0);
            for k in 0..D {
                a_pg[k] += a[k];
            }
            approach = w.approach_rate(pos[i], ui, ph.c0);
        }
        let d_delta = delta_coef * diff;
        let drho = drho_f + drho_g + d_delta;
        let acc: Vector<D> = std::array::from_fn(|a| a_f[a] + a_pg[a] + a_vg[a] + ph.gravity[a]);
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
                ..Budget::default()
            },
            p_gravity: m_i * dot(ph.gravity, ui),
            dek_dt: m_i * dot(ui, acc),
            dei_dt: m_i * de,
            max_speed: dot(ui, ui),
            max_acc: dot(acc, acc),
            max_approach: approach,
            pairs,
            ..Powers::default()
        };
        (RatesNd { drho, acc, de }, pw)
    }
}
