//! Decomposition of the viscous dissipation (paper §III-B, §IV-C/D; docs/theory.md §7): the
//! enstrophy term P_ω^MLS, the free-surface term P_FS^MLS (eq. IV.36) and, by subtraction from
//! the exact SPH budget, P_FS^sub = P_{D+B}^SPH - P_ω^MLS (eq. IV.37, [`fs_by_subtraction`]).
//!
//! These are diagnostics: they read the state and never change it.

use super::free_surface::SurfaceInfo;
use super::mls::Gradient;
use crate::particles::Vec2;

/// The free-surface term by subtraction from the exact SPH budget (eq. IV.37): P_FS^sub =
/// P_{D+B}^SPH - P_ω^MLS for powers, and ΔE_FS^sub = ΔE_{D+B} - ΔE_ω for their time integrals.
#[inline]
pub fn fs_by_subtraction(db: f64, omega: f64) -> f64 {
    db - omega
}

/// The free-surface term by subtraction with the second-order forms (docs/theory.md §7.3), the
/// bulk term of (III.22) kept: P_FS^{sub,Q} = P_{D+B}^SPH − P_ω^Q − P_B^Q (and the same for the
/// time integrals).
#[inline]
pub fn fs_by_subtraction_q(db: f64, omega_q: f64, bulk_q: f64) -> f64 {
    db - omega_q - bulk_q
}

/// The surface integral P_FS^Q (or its time integral) against its volume form, P_{D+B}^Q −
/// P_ω^Q − P_B^Q (docs/theory.md §7.4): |fs_q − volume| / |volume|. Both are evaluated on the
/// same field, so this measures the quadrature of the surface term alone, not the scheme.
pub fn fs_closure(fs_q: f64, db_q: f64, omega_q: f64, bulk_q: f64) -> f64 {
    let volume = fs_by_subtraction_q(db_q, omega_q, bulk_q);
    (fs_q - volume).abs() / volume.abs()
}

/// Particles whose detector eigenvalue λ (docs/theory.md §6; 1 for a full support) is below
/// this take their vorticity from the quadratic fit (§7.3). On a lattice λ = 0.50, 0.59, 0.78,
/// 0.94, 0.996 on the first five rows below a flat surface; the fifth row's support is cut only
/// by the kernel's tail (changes P_ω^Q by 5e-5 of itself at H/Δx 100, measured).
pub const LAMBDA_QUADRATIC: f64 = 0.99;

/// The bulk viscosity of the Monaghan–Cleary operator in units of μ: its continuum limit is
/// μ∇²u + 2μ∇(div u), i.e. λ = μ (paper eq. IV.29; docs/theory.md §2).
pub const LAMBDA_OVER_MU: f64 = 1.0;

/// The bulk term of the decomposition, in units of μ: P_B = −(2μ + λ)∫(div u)² dV. The 2μ comes
/// from the identity 2D:D = ω² + 2(div u)² + 2∇·[(u·∇)u − u div u] (docs/theory.md §0.3), the λ
/// from the scheme's own bulk viscosity, which P_{D+B}^SPH contains: P_{D+B}^SPH → P_ω + P_FS −
/// 3μ∫(div u)² (tested on a potential flow).
pub const BULK_COEFFICIENT: f64 = 2.0 + LAMBDA_OVER_MU;

/// D:D of a 2D velocity gradient (`g[a][b]` = ∂u_a/∂x_b): the integrand of P_D = −2μ∫D:D dV
/// (paper eq. III.15).
#[inline]
pub fn strain_rate_squared(g: &[[f64; 2]; 2]) -> f64 {
    let shear = 0.5 * (g[0][1] + g[1][0]);
    g[0][0] * g[0][0] + g[1][1] * g[1][1] + 2.0 * shear * shear
}

/// Which product enters the free-surface integrand. `Standard` is (⟨∇u⟩u)_a = Σ_b ∂u_a/∂x_b u_b,
/// i.e. n·(u·∇)u (docs/theory.md §7); `Transposed` is the wrong one, kept so that a test can show that it
/// breaks the agreement of P_FS^MLS with P_FS^sub.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Convention {
    #[default]
    Standard,
    Transposed,
}

/// Summed powers of one diagnostic evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DissipationPowers {
    /// P_ω^MLS = -μ Σ_i ⟨ω⟩_i² V_i over fluid particles (eq. III.22 discretised).
    pub p_omega: f64,
    /// P_FS^MLS = 2μ Σ_{k∈FS} [⟨div u⟩_k (u_k·n_k) - n_k·(⟨∇u⟩_k u_k)] ΔS_k, ΔS_k = V_k^{1/d} (IV.36).
    pub p_fs_mls: f64,
    /// P_ω^Q: the enstrophy term with the vorticity of the quadratic MLS fit (docs/theory.md
    /// §7.3), second order also where the support is cut by the free surface.
    pub p_omega_q: f64,
    /// P_FS^Q: the surface integral of eq. (IV.36) evaluated on the surface itself (docs/theory.md
    /// §7.3): the quadratic fit at c_k = r_k + δ_k n_k, half the layer of particle k outside it,
    /// with line elements from the neighbouring surface particles carried out to the surface.
    pub p_fs_q: f64,
    /// P_B^MLS = -3μ Σ_i ⟨div u⟩_i² V_i ([`BULK_COEFFICIENT`], docs/theory.md §0.3), for reporting.
    pub p_bulk: f64,
    /// P_B^Q, the same with the divergence of the second-order forms; it enters P_FS^{sub,Q}.
    pub p_bulk_q: f64,
    /// P_{D+B}^Q = −2μ Σ_i (D:D)_{Q,i} V_i − λ Σ_i ⟨div u⟩_{Q,i}² V_i: the continuum limit of the
    /// scheme's dissipation (eq. IV.29) evaluated on the particles' field with the gradients of
    /// the second-order forms (docs/theory.md §7.4). P_{D+B}^Q − P_{D+B}^SPH is the scheme's
    /// error; P_{D+B}^Q − P_ω^Q − P_B^Q is the volume form of P_FS^Q.
    pub p_db_q: f64,
    /// Free-surface particles found.
    pub n_surface: usize,
    /// Particles whose MLS moment matrix was ill-conditioned (skipped, reported).
    pub n_mls_flagged: usize,
    /// Quadratic fits that failed (the first-order value used instead).
    pub n_quadratic_flagged: usize,
}

/// Per-particle diagnostic fields (for snapshots).
#[derive(Debug, Clone, Default)]
pub struct ParticleFields {
    pub gradient: Vec<Gradient>,
    pub surface: Vec<SurfaceInfo>,
    /// Vorticity, divergence and D:D of the second-order forms (§7.3; the quadratic fit where
    /// the support is cut, the linear one elsewhere; None where the fit failed).
    pub gradient_q: Vec<Option<[f64; 3]>>,
    /// Each particle's term of P_FS^MLS and of P_FS^Q (zero off the surface).
    pub p_fs_mls: Vec<f64>,
    pub p_fs_q: Vec<f64>,
    /// Each particle's term of P_{D+B}^Q (§7.4): where the resolved field dissipates.
    pub p_db_q: Vec<f64>,
}

/// The free-surface integrand div u (u·n) − n·(∇u)u of eq. (IV.36) for a velocity gradient `g`
/// (`g[a][b]` = ∂u_a/∂x_b), velocity `u` and outward normal `n`.
pub(super) fn fs_integrand(g: &[[f64; 2]; 2], u: Vec2, n: Vec2, convention: Convention) -> f64 {
    let gu = match convention {
        Convention::Standard => [
            g[0][0] * u[0] + g[0][1] * u[1],
            g[1][0] * u[0] + g[1][1] * u[1],
        ],
        Convention::Transposed => [
            g[0][0] * u[0] + g[1][0] * u[1],
            g[0][1] * u[0] + g[1][1] * u[1],
        ],
    };
    let div = g[0][0] + g[1][1];
    div * (u[0] * n[0] + u[1] * n[1]) - (n[0] * gu[0] + n[1] * gu[1])
}

/// Decomposition sample at an energy row: the powers and their trapezoid integrals.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Dec {
    pub p: DissipationPowers,
    pub de_omega: f64,
    pub de_fs_mls: f64,
    pub de_omega_q: f64,
    pub de_fs_q: f64,
    pub de_b_q: f64,
    pub de_db_q: f64,
}

/// Running integrals of the decomposition.
#[derive(Debug, Default, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DecompositionIntegrals {
    pub omega: Trapezoid,
    pub fs_mls: Trapezoid,
    pub omega_q: Trapezoid,
    pub fs_q: Trapezoid,
    pub bulk_q: Trapezoid,
    pub db_q: Trapezoid,
}

impl DecompositionIntegrals {
    /// Take the powers `p` at time `t` into the integrals: the sample of that row.
    pub fn push(&mut self, t: f64, p: DissipationPowers) -> Dec {
        Dec {
            p,
            de_omega: self.omega.push(t, p.p_omega),
            de_fs_mls: self.fs_mls.push(t, p.p_fs_mls),
            de_omega_q: self.omega_q.push(t, p.p_omega_q),
            de_fs_q: self.fs_q.push(t, p.p_fs_q),
            de_b_q: self.bulk_q.push(t, p.p_bulk_q),
            de_db_q: self.db_q.push(t, p.p_db_q),
        }
    }
}

/// Trapezoid-rule time integral of sampled powers (the stated rule for the MLS terms).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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
