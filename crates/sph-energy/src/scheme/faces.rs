//! The friction of a tank's front and back faces on the 2D flow between them (docs/theory.md
//! §3.6): a flow of gap-averaged velocity u between plates a gap b apart, oscillating at ω, feels
//! the plates' shear as −λ u with (Womersley's solution between plates, its in-phase part)
//!
//!   λ(ω) = Re[ iω T/(1 − T) ],  T = tanh(κ b/2)/(κ b/2),  κ = √(iω/ν),
//!
//! whose limits are Hele-Shaw's 12ν/b² (ω → 0: the steady Poiseuille profile across the gap)
//! and the thin Stokes layers' √(2νω)/b (ω b²/ν ≫ 1). The part in quadrature (the layers'
//! added inertia) is left out.

use num_complex::Complex64 as C;

/// λ (1/s) for kinematic viscosity `nu`, gap `gap` and angular frequency `omega` (0: steady).
pub fn drag(nu: f64, gap: f64, omega: f64) -> f64 {
    let hele_shaw = 12.0 * nu / (gap * gap);
    // |z|² = |κ b/2|²: below 1e-3, 1 − T would lose its digits to cancellation; there λ is
    // 12ν/b² (1 + z²/10 + …), whose in-phase part differs from Hele-Shaw's at order |z|⁴ (1e-7)
    let z2 = omega * gap * gap / (4.0 * nu);
    if z2 < 1e-3 {
        return hele_shaw;
    }
    let z = (C::new(0.0, z2)).sqrt();
    // tanh(z)/z, written for large |z| without overflow
    let t = if z.re > 20.0 {
        C::new(1.0, 0.0) / z
    } else {
        z.tanh() / z
    };
    let lambda = C::new(0.0, omega) * t / (C::new(1.0, 0.0) - t);
    lambda.re
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hele-Shaw's 12ν/b² for slow flow, the Stokes layers' √(2νω)/b for fast, and between them
    /// a smooth rise (glycerin in SPHERIC 9's tank, Womersley number 2, lies there).
    #[test]
    fn the_drag_joins_hele_shaw_and_the_stokes_layers() {
        let (nu, b) = (7.41e-4, 0.062);
        let hs = 12.0 * nu / (b * b);
        for omega in [1e-6, 1e-3, 1e-2] {
            let l = drag(nu, b, omega);
            assert!((l / hs - 1.0).abs() < 1e-4, "ω {omega}: {l} against {hs}");
        }
        for omega in [1e3, 1e4, 1e6] {
            let stokes = (2.0 * nu * omega).sqrt() / b;
            // (the thin-layer expansion's next term, relative: of order √(ν/ω)/b)
            let l = drag(nu, b, omega);
            assert!(
                (l / stokes - 1.0).abs() < 0.15,
                "ω {omega}: {l} against {stokes}"
            );
        }
        let stokes = |w: f64| (2.0 * nu * w).sqrt() / b;
        assert!((drag(nu, b, 1e6) / stokes(1e6) - 1.0).abs() < 0.02);
        let mut last = 0.0;
        for k in 0..60 {
            let omega = 10f64.powf(-2.0 + 0.1 * k as f64);
            let l = drag(nu, b, omega);
            assert!(l >= last * (1.0 - 1e-9), "not rising at ω {omega}");
            assert!(l >= hs * (1.0 - 1e-4) && l >= 0.9 * stokes(omega));
            last = l;
        }
    }
}
