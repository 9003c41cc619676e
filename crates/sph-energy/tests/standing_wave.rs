//! The paper's standing wave (§V): initial energy against linear theory and the convergence of the
//! energy residual with the time step (docs/theory.md §5.6–5.4).

#![allow(clippy::needless_range_loop)]

use sph_energy::analytic::InitKind;
use sph_energy::apps::standing_wave::StandingWave;
use sph_energy::case::Case;
use sph_energy::diagnostics::energy::EnergyOrigin;
use sph_energy::run::{Quiet, RunConfig, run};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-energy-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn e_m0(sw: &StandingWave) -> f64 {
    let s = sw.case().unwrap().build().unwrap();
    EnergyOrigin::new(&s.state, &s.scheme.physics).e_m0
}

/// E_M0 = ρ0 g A² L/4 (docs/theory.md §5.6) for the irrotational start; the normal-mode start carries the
/// factor of docs/theory.md §9.3 (0.923769 at Re = 125, 0.969702 at Re = 250).
#[test]
fn initial_energy_matches_linear_theory_at_h_over_dx_40() {
    let eps = 0.1;
    let a = eps / 2.0;
    let theory = a * a / 4.0; // ρ0 = g = L = 1
    let mut sw = StandingWave::new(250.0, eps, 40);
    sw.init = InitKind::Irrotational;
    let e = e_m0(&sw);
    assert!((e / theory - 1.0).abs() < 5e-3, "IC-I: {e} vs {theory}");
    // the lattice sum at H/Δx = 40 (docs/theory.md §5.6)
    assert!((e - 6.229e-4).abs() < 1e-7, "{e}");
    for (re, factor) in [(125.0, 0.923769), (250.0, 0.969702)] {
        let e = e_m0(&StandingWave::new(re, eps, 40));
        assert!(
            (e / (factor * theory) - 1.0).abs() < 5e-3,
            "IC-N Re {re}: {e} vs {}",
            factor * theory
        );
    }
}

/// r(T/4) of eq. (IV.32) at Re = 250, ε = 0.1, H/Δx = 40 falls as the Courant number falls
/// (docs/theory.md §5.4 measured -4.6e-4, -5.3e-5, -1.6e-6 at C_a = 1.5, 0.75, 0.375): RK4 is fourth
/// order, so each halving must gain close to 16×; at least 6× is required. The second balance
/// (IV.33) must converge alike.
#[test]
fn energy_residual_falls_with_the_courant_number() {
    let mut last: Option<(f64, f64)> = None;
    for (ca, bound) in [(1.5, 1e-3), (0.75, 1.2e-4), (0.375, 5e-6)] {
        let mut sw = StandingWave::new(250.0, 0.1, 40);
        sw.init = InitKind::Irrotational;
        sw.t_end_over_t_lin = Some(0.25);
        sw.control.courant_acoustic = ca;
        let case = sw.case().unwrap();
        let dir = tmp(&format!("courant-{ca}"));
        let s = run(
            &case,
            &RunConfig {
                out_dir: dir.clone(),
                snapshots: false,
                decomposition: false,
                ..RunConfig::new(&dir)
            },
            &mut Quiet,
        )
        .unwrap();
        let r32 = s.final_energies.residual_internal.abs();
        let r33 = s.final_energies.residual.abs();
        assert!(r32 < bound, "C_a = {ca}: |r| = {r32:e} ≥ {bound:e}");
        if let Some((p32, p33)) = last {
            assert!(p32 / r32 > 6.0, "C_a = {ca}: {p32:e} → {r32:e}");
            assert!(p33 / r33 > 6.0, "C_a = {ca}: IV.33 {p33:e} → {r33:e}");
        }
        last = Some((r32, r33));
        // the ghost pressure work is part of the budget: docs/theory.md §3.2 measured -2.6e-3 E_M0 here
        let wall = s.final_energies.budget.wall / s.e_m0;
        assert!((-4e-3..-1.5e-3).contains(&wall), "dE_wall/E_M0 = {wall}");
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// The irrotational start of the case is the analytic IC-I.
#[test]
fn case_formulas_are_the_analytic_irrotational_start() {
    use sph_energy::analytic::ic_irrotational;
    let mut sw = StandingWave::new(250.0, 0.3, 30);
    sw.init = InitKind::Irrotational;
    let setup = sw.case().unwrap().build().unwrap();
    let k = 2.0 * std::f64::consts::PI;
    for (i, r) in setup.state.pos.iter().enumerate().step_by(29) {
        let f = ic_irrotational(1.0 / 250.0, 1.0, k, 1.0, 0.15, r[0], r[1]);
        let u = setup.state.vel[i];
        assert!((u[0] - f[0]).abs() < 1e-14 && (u[1] - f[1]).abs() < 1e-14);
        let c2 = 100.0;
        let p = c2 * ((-r[1] / c2).exp() - 1.0) + f[2];
        assert!((setup.state.rho[i] - (1.0 + p / c2)).abs() < 1e-15);
    }
}

/// `--write-case` → `run FILE` reproduces the same case and bitwise the same particles.
#[test]
fn standing_wave_case_round_trips_through_toml() {
    for init in [InitKind::NormalMode, InitKind::Irrotational] {
        let mut sw = StandingWave::new(125.0, 0.4, 30);
        sw.init = init;
        let case = sw.case().unwrap();
        let text = case.to_toml();
        let back = Case::from_toml(&text).unwrap();
        assert_eq!(back, case);
        let (a, b) = (case.build().unwrap(), back.build().unwrap());
        assert_eq!(a.state, b.state);
        // the initial surface velocity is the linear solution's: w(0, 0⁻) ≈ A ω_d
        let top = a.state.vel[0];
        assert!(top[1] > 0.0);
    }
}

/// The standing-wave case's IC-N formulas (evaluated by the expression engine from the TOML)
/// are the normal-mode fields of the analytic module, which satisfy the surface conditions.
#[test]
fn case_formulas_are_the_analytic_normal_mode() {
    use sph_energy::analytic::{deep_water_mode, ic_normal_mode};
    let sw = StandingWave::new(500.0, 0.2, 30);
    let setup = sw.case().unwrap().build().unwrap();
    let k = 2.0 * std::f64::consts::PI;
    let nu = 1.0 / 500.0;
    let mode = deep_water_mode(nu, 1.0, k).unwrap();
    for (i, r) in setup.state.pos.iter().enumerate().step_by(37) {
        let f = ic_normal_mode(&mode, nu, k, 0.1, r[0], r[1]);
        let u = setup.state.vel[i];
        assert!((u[0] - f[0]).abs() < 1e-14 && (u[1] - f[1]).abs() < 1e-14);
        // ρ = ρ0 + p/c0² with the compressible hydrostatic part (docs/theory.md §8.1)
        let c2 = 100.0;
        let p = c2 * ((-r[1] / c2).exp() - 1.0) + f[2];
        assert!((setup.state.rho[i] - (1.0 + p / c2)).abs() < 1e-15);
    }
}
