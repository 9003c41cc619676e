//! Linear viscous standing-wave theory (spec `linear-reference.md`): the damped-mode root and the
//! initial fields of the standing-wave case.

use num_complex::Complex64;
use std::f64::consts::PI;

/// Linear-theory period T_lin = 2π/√(g k tanh kH)   (paper §V; spec §8).
pub fn t_lin(g: f64, k: f64, depth: f64) -> f64 {
    2.0 * PI / (g * k * (k * depth).tanh()).sqrt()
}

/// The paper's final times t_f/T_lin for its five Reynolds numbers (Table I).
pub fn paper_t_final_over_t_lin(re: f64) -> Option<f64> {
    const TABLE: [(f64, f64); 5] = [
        (125.0, 2.4),
        (250.0, 4.0),
        (500.0, 6.4),
        (1000.0, 12.0),
        (2000.0, 20.0),
    ];
    TABLE
        .iter()
        .find(|(r, _)| (r - re).abs() < 1e-9 * re)
        .map(|&(_, t)| t)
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

/// Why a dispersion root was not found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RootError {
    #[error("Newton iteration for the dispersion root did not converge (ν = {nu}, k = {k})")]
    NoConvergence { nu: f64, k: f64 },
    #[error("the dispersion relation needs ν > 0, g > 0, k > 0 (got ν = {nu}, g = {g}, k = {k})")]
    BadInput { nu: f64, g: f64, k: f64 },
}

/// Root of Lamb's exact deep-water dispersion relation (spec `linear-reference.md` §2–3):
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
        // T_lin = 2.50663 √(H/g) for kH = 2π (spec §8)
        assert!((t_lin(1.0, 2.0 * PI, 1.0) - 2.50663).abs() < 1e-5);
        assert_eq!(paper_t_final_over_t_lin(125.0), Some(2.4));
        assert_eq!(paper_t_final_over_t_lin(300.0), None);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(deep_water_mode(0.0, 1.0, 1.0).is_err());
        assert!(deep_water_mode(f64::NAN, 1.0, 1.0).is_err());
    }
}
