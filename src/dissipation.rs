//! Decomposition of the viscous dissipation (paper §III-B, §IV-C/D; spec `methods.md` §7):
//! the enstrophy term P_ω^MLS, the free-surface term P_FS^MLS (eq. IV.36) and, by subtraction from
//! the exact SPH budget, P_FS^sub = P_{D+B}^SPH - P_ω^MLS (eq. IV.37).
//!
//! These are diagnostics: they read the state and never change it.

use crate::boundary::{GhostParams, Ghosts, Vec2, build_ghosts};
use crate::free_surface::{Step1, SurfaceInfo, classify};
use crate::integrator::State;
use crate::mls::{Cloud, Gradient, gradient_with};
use crate::neighbours::{CellList, NeighbourError};
use crate::scheme::Scheme;
use rayon::prelude::*;

/// Which product enters the free-surface integrand. `Standard` is (⟨∇u⟩u)_a = Σ_b ∂u_a/∂x_b u_b,
/// i.e. n·(u·∇)u (spec §8.2); `Transposed` is the wrong one, kept so that a test can show that it
/// breaks the agreement of P_FS^MLS with P_FS^sub.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Convention {
    #[default]
    Standard,
    Transposed,
}

/// Summed powers of one diagnostic evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DissipationPowers {
    /// P_ω^MLS = -μ Σ_i ⟨ω⟩_i² V_i over fluid particles (eq. III.22 discretised).
    pub p_omega: f64,
    /// P_FS^MLS = 2μ Σ_{k∈FS} [⟨div u⟩_k (u_k·n_k) - n_k·(⟨∇u⟩_k u_k)] ΔS_k, ΔS_k = V_k^{1/d} (IV.36).
    pub p_fs_mls: f64,
    /// P_B^MLS = -2μ Σ_i ⟨div u⟩_i² V_i (spec §0.3), for reporting.
    pub p_bulk: f64,
    /// Free-surface particles found.
    pub n_surface: usize,
    /// Particles whose MLS moment matrix was ill-conditioned (skipped, reported).
    pub n_mls_flagged: usize,
}

/// Per-particle diagnostic fields (for snapshots).
#[derive(Debug, Clone, Default)]
pub struct ParticleFields {
    pub gradient: Vec<Gradient>,
    pub surface: Vec<SurfaceInfo>,
}

/// Reusable storage of the diagnostics (independent of the scheme's workspace).
#[derive(Debug, Default)]
pub struct Diagnostics {
    ghosts: Ghosts,
    cells: CellList,
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    vol: Vec<f64>,
    pub fields: ParticleFields,
    per: Vec<(Gradient, SurfaceInfo)>,
}

impl Diagnostics {
    /// Evaluate MLS gradients, free-surface detection and the dissipation powers of `state`.
    ///
    /// The cloud holds the fluid particles, their periodic images (through the cell list) and the
    /// wall ghosts with the velocity the viscous term sees (-u at a no-slip wall), so that the wall
    /// boundary layer enters ⟨ω⟩ and wall-adjacent particles are not taken for free surface.
    pub fn evaluate(
        &mut self,
        scheme: &Scheme,
        state: &State,
        convention: Convention,
    ) -> Result<DissipationPowers, NeighbourError> {
        let ph = scheme.physics;
        let kernel = scheme.kernel;
        let n = state.len();
        let p: Vec<f64> = state.rho.iter().map(|&r| ph.pressure(r)).collect();
        build_ghosts(
            &scheme.domain.walls(),
            &GhostParams {
                support: kernel.support(),
                rho0: ph.rho0,
                c0: ph.c0,
                gravity: ph.gravity,
            },
            &state.pos,
            &state.vel,
            &p,
            &state.mass,
            &mut self.ghosts,
        );
        self.pos.clear();
        self.pos.extend_from_slice(&state.pos);
        self.pos.extend_from_slice(&self.ghosts.pos);
        self.vel.clear();
        self.vel.extend_from_slice(&state.vel);
        self.vel.extend_from_slice(&self.ghosts.vel_viscous);
        self.vol.clear();
        self.vol
            .extend(state.mass.iter().zip(&state.rho).map(|(m, r)| m / r));
        self.vol.extend(
            self.ghosts
                .mass
                .iter()
                .zip(&self.ghosts.rho)
                .map(|(m, r)| m / r),
        );
        self.cells
            .build(&self.pos, &scheme.domain, kernel.support())?;
        let cloud = Cloud {
            pos: &self.pos,
            vel: &self.vel,
            vol: &self.vol,
            cells: &self.cells,
        };
        // into a kept buffer (a fresh megabyte per evaluation would be mapped and faulted in)
        let mut per = std::mem::take(&mut self.per);
        (0..n)
            .into_par_iter()
            .with_min_len(64)
            .map(|i| {
                // one neighbour search for the MLS moments and the detector's step 1
                let mut s1 = Step1::default();
                let g = gradient_with(i, &cloud, &kernel, |j, rij, r| {
                    s1.add(i, j, rij, r, cloud.vol[j], &kernel)
                });
                (g, classify(i, &s1, &cloud, &kernel))
            })
            .collect_into_vec(&mut per);
        let mu = ph.mu;
        let mut out = DissipationPowers::default();
        self.fields.gradient.clear();
        self.fields.surface.clear();
        for (i, &(g, s)) in per.iter().enumerate() {
            let v = self.vol[i];
            if g.ok {
                out.p_omega -= mu * g.vorticity * g.vorticity * v;
                out.p_bulk -= 2.0 * mu * g.div * g.div * v;
            } else {
                out.n_mls_flagged += 1;
            }
            if s.is_surface() {
                out.n_surface += 1;
                if g.ok {
                    let u = state.vel[i];
                    let nn = s.normal;
                    let gu = match convention {
                        Convention::Standard => [
                            g.g[0][0] * u[0] + g.g[0][1] * u[1],
                            g.g[1][0] * u[0] + g.g[1][1] * u[1],
                        ],
                        Convention::Transposed => [
                            g.g[0][0] * u[0] + g.g[1][0] * u[1],
                            g.g[0][1] * u[0] + g.g[1][1] * u[1],
                        ],
                    };
                    let un = u[0] * nn[0] + u[1] * nn[1];
                    let ngu = nn[0] * gu[0] + nn[1] * gu[1];
                    // eq. (IV.36), ΔS_k = V_k^{1/2} in 2D
                    out.p_fs_mls += 2.0 * mu * (g.div * un - ngu) * v.sqrt();
                }
            }
            self.fields.gradient.push(g);
            self.fields.surface.push(s);
        }
        self.per = per;
        Ok(out)
    }
}

/// Trapezoid-rule time integral of sampled powers (the stated rule for the MLS terms).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Trapezoid {
    pub last: Option<(f64, f64)>,
    pub integral: f64,
}

impl Trapezoid {
    pub fn push(&mut self, t: f64, p: f64) -> f64 {
        if let Some((t0, p0)) = self.last {
            self.integral += 0.5 * (p0 + p) * (t - t0);
        }
        self.last = Some((t, p));
        self.integral
    }
}
