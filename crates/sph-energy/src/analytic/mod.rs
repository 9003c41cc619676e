//! Linear viscous standing-wave theory (docs/theory.md §9): the damped-mode roots, the
//! initial fields of the standing-wave case, and the reference series E_K, E_P, E_M, ΔE_ω, ΔE_FS
//! computed two independent ways ([`laplace`]: Laplace transform exact in y; [`chebyshev`]:
//! Chebyshev collocation with exact exponential time stepping).

pub mod baffle;
pub mod chebyshev;
pub mod laplace;
pub mod mode;
pub mod quadrature;
pub mod roll;
pub mod sloshing;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How the standing wave is started (docs/theory.md §9.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitKind {
    /// IC-N: the damped normal mode, with its surface vorticity layer at t = 0 (default).
    NormalMode,
    /// IC-I: the irrotational start.
    Irrotational,
}

/// Short name used inside the analytic module.
pub use InitKind as Start;

/// Which independent method computes the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Laplace transform exact in y (Bromwich inversion for IC-I, exact mode evolution for IC-N).
    Laplace,
    /// Chebyshev collocation in y with exact exponential time stepping.
    Chebyshev,
}

/// A reference time series; energies divided by E_M0, so E_M = 1 + dE_omega + dE_FS up to the
/// method's error. ΔE_X = ∫P_X dt ≤ 0 (paper IV.34).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    pub t: Vec<f64>,
    pub e_k: Vec<f64>,
    pub e_p: Vec<f64>,
    pub e_m: Vec<f64>,
    pub de_omega: Vec<f64>,
    pub de_fs: Vec<f64>,
}

impl Series {
    pub fn push(&mut self, t: f64, e_k: f64, e_p: f64, de_omega: f64, de_fs: f64) {
        self.t.push(t);
        self.e_k.push(e_k);
        self.e_p.push(e_p);
        self.e_m.push(e_k + e_p);
        self.de_omega.push(de_omega);
        self.de_fs.push(de_fs);
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Default Chebyshev resolution of method 2.
pub const CHEBYSHEV_NODES: usize = 160;

/// The reference series for the standing wave of the paper (units H = g = ρ = 1, Re = H√(gH)/ν),
/// on t_n = n dt for n = 0..=steps.
pub fn reference(
    re: f64,
    kh: f64,
    start: Start,
    method: Method,
    dt: f64,
    steps: usize,
) -> Result<Series, RootError> {
    let layer = mode::Layer {
        nu: 1.0 / re,
        g: 1.0,
        k: kh,
        depth: 1.0,
    };
    match method {
        Method::Laplace => laplace::series(layer, start, dt, steps),
        Method::Chebyshev => {
            chebyshev::Collocation::new(layer, CHEBYSHEV_NODES).series(start, dt, steps)
        }
    }
}

/// Linear-theory period T_lin = 2π/√(g k tanh kH)   (paper §V; docs/theory.md §8).
pub fn t_lin(g: f64, k: f64, depth: f64) -> f64 {
    2.0 * PI / (g * k * (k * depth).tanh()).sqrt()
}

/// Damped standing-wave mode s1 = -γ + iω_d and the boundary-layer wavenumber m1 = m_r + i m_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedMode {
    /// Amplitude decay rate γ.
    pub gamma: f64,
    /// Damped angular frequency ω_d.
    pub omega_d: f64,
    /// Re m1, m1 = √(k² + s1/ν) (principal root).
    pub m_r: f64,
    /// Im m1.
    pub m_i: f64,
}

impl DampedMode {
    /// Damped period T_d = 2π/ω_d.
    pub fn period(&self) -> f64 {
        2.0 * PI / self.omega_d
    }
}

/// The exact finite-depth damped mode with a no-slip bottom (docs/theory.md §9.4):
/// root of det M(s) = 0 of [`mode::Layer`], with m1 = √(k² + s1/ν).
pub fn finite_depth_mode(nu: f64, g: f64, k: f64, depth: f64) -> Result<DampedMode, RootError> {
    if !(depth > 0.0 && depth.is_finite()) {
        return Err(RootError::BadInput { nu, g, k });
    }
    let layer = mode::Layer { nu, g, k, depth };
    let s = layer.root()?;
    let m = layer.m(s);
    Ok(DampedMode {
        gamma: -s.re,
        omega_d: s.im,
        m_r: m.re,
        m_i: m.im,
    })
}

/// The irrotational start IC-I of docs/theory.md §9.3 at (x, ζ = z - surface) in a
/// layer of depth H: (u, w, p_dyn), with ω0 = √(gk tanh kH).
pub fn ic_irrotational(
    nu: f64,
    g: f64,
    k: f64,
    depth: f64,
    amp: f64,
    x: f64,
    zeta: f64,
) -> [f64; 3] {
    let omega0 = (g * k * (k * depth).tanh()).sqrt();
    let y = zeta + depth;
    let sh = (k * depth).sinh();
    [
        -amp * omega0 * (k * y).cosh() / sh * (k * x).sin(),
        amp * omega0 * (k * y).sinh() / sh * (k * x).cos(),
        2.0 * nu * amp * omega0 * k / (k * depth).tanh() * (k * y).cosh() / (k * depth).cosh()
            * (k * x).cos(),
    ]
}

/// Why a dispersion root was not found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RootError {
    #[error("Newton iteration for the dispersion root did not converge (ν = {nu}, k = {k})")]
    NoConvergence { nu: f64, k: f64 },
    #[error("the dispersion relation needs ν > 0, g > 0, k > 0 (got ν = {nu}, g = {g}, k = {k})")]
    BadInput { nu: f64, g: f64, k: f64 },
}

/// Root of Lamb's exact deep-water dispersion relation (docs/theory.md §9.2–3):
/// (s + 2νk²)² + gk = 4ν²k³ √(k² + s/ν), by Newton iteration from s = -2νk² + i√(gk).
pub fn deep_water_mode(nu: f64, g: f64, k: f64) -> Result<DampedMode, RootError> {
    if !(nu > 0.0 && g > 0.0 && k > 0.0 && nu.is_finite() && g.is_finite() && k.is_finite()) {
        return Err(RootError::BadInput { nu, g, k });
    }
    let nk2 = nu * k * k;
    let m_of = |s: Complex64| (Complex64::new(k * k, 0.0) + s / nu).sqrt();
    let mut s = Complex64::new(-2.0 * nk2, (g * k).sqrt());
    for _ in 0..100 {
        let m = m_of(s);
        let a = s + 2.0 * nk2;
        let f = a * a + g * k - 4.0 * nu * nu * k * k * k * m;
        // d/ds: 2(s + 2νk²) - 4ν²k³ /(2ν m)
        let df = 2.0 * a - 2.0 * nu * k * k * k / m;
        let ds = f / df;
        s -= ds;
        if ds.norm() <= 1e-15 * s.norm() {
            let m = m_of(s);
            return Ok(DampedMode {
                gamma: -s.re,
                omega_d: s.im,
                m_r: m.re,
                m_i: m.im,
            });
        }
    }
    Err(RootError::NoConvergence { nu, k })
}

/// The normal-mode start IC-N of docs/theory.md §9.3 at (x, ζ = z - surface), with the
/// derivatives needed to check its surface conditions: (u, w, p_dyn, ∂u/∂ζ, ∂w/∂x, ∂w/∂ζ).
/// These are the fields the standing-wave case writes as formulas.
pub fn ic_normal_mode(mode: &DampedMode, nu: f64, k: f64, amp: f64, x: f64, zeta: f64) -> [f64; 6] {
    let (wd, gamma, mr, mi) = (mode.omega_d, mode.gamma, mode.m_r, mode.m_i);
    let (ek, er) = ((k * zeta).exp(), (mr * zeta).exp());
    let (sz, cz) = ((mi * zeta).sin(), (mi * zeta).cos());
    let (sx, cx) = ((k * x).sin(), (k * x).cos());
    let fu = -wd * ek + 2.0 * nu * k * er * (mr * sz + mi * cz);
    let fw = wd * ek - 2.0 * nu * k * k * er * sz;
    // d/dζ of the profiles
    let fu_z = -wd * k * ek
        + 2.0 * nu * k * er * (mr * (mr * sz + mi * cz) + (mr * mi * cz - mi * mi * sz));
    let fw_z = wd * k * ek - 2.0 * nu * k * k * er * (mr * sz + mi * cz);
    let pd = amp * (2.0 * wd / k) * (gamma - nu * k * k) * ek * cx;
    [
        amp * fu * sx,
        amp * fw * cx,
        pd,
        amp * fu_z * sx,
        -amp * k * fw * sx,
        amp * fw_z * cx,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spec `linear-reference.md` §3 table (H = g = 1, k = 2π).
    #[test]
    fn deep_water_roots_match_the_spec_table() {
        let table = [
            (125.0, 0.4630454842, 2.3588678899, 11.769238, 12.526660),
            (250.0, 0.2579898951, 2.4523848254, 17.154991, 17.869325),
            (500.0, 0.1377817019, 2.4871247822, 24.642420, 25.232148),
            (1000.0, 0.0718948207, 2.4996768895, 35.124569, 35.583026),
            (2000.0, 0.0369914249, 2.5041608075, 49.869510, 50.214265),
        ];
        for (re, gamma, wd, mr, mi) in table {
            let m = deep_water_mode(1.0 / re, 1.0, 2.0 * PI).unwrap();
            assert!(
                (m.gamma - gamma).abs() < 1e-9 * gamma,
                "Re {re}: γ {}",
                m.gamma
            );
            assert!(
                (m.omega_d - wd).abs() < 1e-9 * wd,
                "Re {re}: ω_d {}",
                m.omega_d
            );
            assert!((m.m_r - mr).abs() < 2e-6 * mr, "Re {re}: m_r {}", m.m_r);
            assert!((m.m_i - mi).abs() < 2e-6 * mi, "Re {re}: m_i {}", m.m_i);
        }
    }

    #[test]
    fn t_lin_for_kh_2pi() {
        // T_lin = 2.50663 √(H/g) for kH = 2π (docs/theory.md §8)
        assert!((t_lin(1.0, 2.0 * PI, 1.0) - 2.50663).abs() < 1e-5);
    }

    /// IC-N satisfies the zero-shear condition ∂u/∂ζ + ∂w/∂x = 0 and the normal-stress condition
    /// p_dyn = 2μ ∂w/∂ζ at the flat surface to round-off (docs/theory.md §9.3), for every Re of the paper.
    #[test]
    fn normal_mode_start_satisfies_the_surface_conditions() {
        let k = 2.0 * PI;
        for re in [125.0, 250.0, 500.0, 1000.0, 2000.0] {
            let nu = 1.0 / re;
            let m = deep_water_mode(nu, 1.0, k).unwrap();
            for x in [0.03, 0.21, 0.37, 0.66, 0.9] {
                let f = ic_normal_mode(&m, nu, k, 0.05, x, 0.0);
                let scale = 0.05 * m.omega_d * k;
                assert!(
                    (f[3] + f[4]).abs() < 1e-13 * scale,
                    "Re {re}: shear {}",
                    f[3] + f[4]
                );
                assert!(
                    (f[2] - 2.0 * nu * f[5]).abs() < 1e-13 * scale,
                    "Re {re}: normal stress"
                );
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(deep_water_mode(0.0, 1.0, 1.0).is_err());
        assert!(deep_water_mode(f64::NAN, 1.0, 1.0).is_err());
    }
}
