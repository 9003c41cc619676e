//! The linear viscous reference (docs/theory.md §9), computed two independent ways.

#![allow(clippy::needless_range_loop)]

use num_complex::Complex64 as C;
use sph_energy::analytic::chebyshev::Collocation;
use sph_energy::analytic::mode::Layer;
use sph_energy::analytic::{Method, Start, reference, t_lin};
use std::f64::consts::PI;

fn layer(re: f64) -> Layer {
    Layer {
        nu: 1.0 / re,
        g: 1.0,
        k: 2.0 * PI,
        depth: 1.0,
    }
}

/// docs/theory.md §4: exact finite-depth no-slip roots, γ and ω_d to 1e-6 relative.
#[test]
fn finite_depth_roots_match_the_spec_table() {
    let table = [
        (125.0, 0.46305328, 2.35885773),
        (250.0, 0.25799462, 2.45237389),
        (500.0, 0.13778464, 2.48711413),
        (1000.0, 0.07189672, 2.49966669),
        (2000.0, 0.03699269, 2.50415100),
    ];
    for (re, gamma, wd) in table {
        let s = layer(re).root().unwrap();
        let m = sph_energy::analytic::finite_depth_mode(1.0 / re, 1.0, 2.0 * PI, 1.0).unwrap();
        assert_eq!((m.gamma, m.omega_d), (-s.re, s.im));
        // T_d/T_lin of the spec table: 1.062645 at Re = 125 … 1.000989 at Re = 2000
        let td = m.period() / t_lin(1.0, 2.0 * PI, 1.0);
        eprintln!("Re {re}: s1 = {s}, T_d/T_lin = {td:.6}");
        assert!((-s.re / gamma - 1.0).abs() < 1e-6, "Re {re}: γ = {}", -s.re);
        assert!((s.im / wd - 1.0).abs() < 1e-6, "Re {re}: ω_d = {}", s.im);
        assert!((td - 2.0 * PI / wd / t_lin(1.0, 2.0 * PI, 1.0)).abs() < 1e-6);
    }
}

/// The two methods agree over whole series (t_f of the paper) for Re = 125 … 2000 and both
/// starts: max |difference| ≤ 1e-6 E_M0 in E_K, E_M and ΔE_ω; and method 1 satisfies its own
/// energy identity E_M - 1 = ∫P_D dt to 1e-8.
#[test]
fn the_two_methods_agree_for_every_reynolds_number() {
    let tl = t_lin(1.0, 2.0 * PI, 1.0);
    for (re, tf) in [
        (125.0, 2.4),
        (250.0, 4.0),
        (500.0, 6.4),
        (1000.0, 12.0),
        (2000.0, 20.0),
    ] {
        let per_period = 40.0;
        let dt = tl / per_period;
        let steps = (tf * per_period) as usize;
        for start in [Start::NormalMode, Start::Irrotational] {
            let a = reference(re, 2.0 * PI, start, Method::Laplace, dt, steps).unwrap();
            let b = reference(re, 2.0 * PI, start, Method::Chebyshev, dt, steps).unwrap();
            let (mut dk, mut dm, mut dw, mut id) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for i in 0..a.len() {
                dk = dk.max((a.e_k[i] - b.e_k[i]).abs());
                dm = dm.max((a.e_m[i] - b.e_m[i]).abs());
                dw = dw.max((a.de_omega[i] - b.de_omega[i]).abs());
                id = id.max((a.e_m[i] - 1.0 - a.de_omega[i] - a.de_fs[i]).abs());
            }
            let n = a.len() - 1;
            eprintln!(
                "Re {re} {start:?}: E_M(t_f) = {:.6e}, ΔE_ω(t_f) = {:.6e}, share {:.4}; max diff E_K {dk:.1e}, E_M {dm:.1e}, ΔE_ω {dw:.1e}; identity {id:.1e}",
                a.e_m[n],
                a.de_omega[n],
                a.de_omega[n] / (a.e_m[n] - 1.0)
            );
            assert!(dk <= 1e-6 && dm <= 1e-6 && dw <= 1e-6, "Re {re} {start:?}");
            assert!(id <= 1e-8, "Re {re} {start:?}: identity {id:e}");
        }
    }
}

/// The collocation operator's least-damped oscillatory eigenvalue is the analytic root.
#[test]
fn collocation_eigenvalue_is_the_damped_mode() {
    for re in [125.0, 2000.0] {
        let lay = layer(re);
        let s1 = lay.root().unwrap();
        let col = Collocation::new(lay, 64);
        let best = col
            .eigenvalues()
            .iter()
            .map(|z| (z - s1).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-10 * s1.norm(), "Re {re}: {best:e}");
    }
}

/// Deep-water limit: with kH = 20π the finite-depth transform â(s) = V̂(H, s)/s of the
/// irrotational start equals Prosperetti's single-fluid amplitude
/// â(s) = u0/(s² + λ(s)s + ω0²), λ(s) = 4νk² + (4ν²k⁴/s)(1 - √(1 + s/(νk²))), to 1e-10.
#[test]
fn deep_water_limit_is_prosperettis_amplitude() {
    let (nu, k) = (1.0 / 125.0, 2.0 * PI);
    let lay = Layer {
        nu,
        g: 1.0,
        k,
        depth: 10.0,
    };
    let omega0 = (k * (k * 10.0f64).tanh()).sqrt();
    let v0p = omega0 * k / (k * 10.0f64).tanh();
    for s in [
        C::new(1.0, 2.0),
        C::new(0.3, 5.0),
        C::new(4.0, -0.5),
        C::new(-0.2, 3.0),
    ] {
        let b = lay.matrix(s).lu().solve(&lay.rhs(s, v0p, 0.0)).unwrap();
        let e = lay.basis(lay.m(s), 10.0);
        let vh = e[0][0] * b[0] + e[0][1] * b[1] + e[0][2] * b[2] + e[0][3] * b[3];
        let mine = vh / s;
        let nk2 = nu * k * k;
        let lam = 4.0 * nk2 + (4.0 * nk2 * nk2 / s) * (1.0 - (1.0 + s / nk2).sqrt());
        let pros = omega0 / (s * s + lam * s + omega0 * omega0);
        assert!(
            (mine - pros).norm() < 1e-10 * pros.norm(),
            "s = {s}: {mine} vs {pros}"
        );
    }
}
