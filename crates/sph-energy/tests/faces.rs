//! The front and back faces' friction (docs/theory.md §3.6) against what it must do: a uniform
//! flow decays at exactly the rate λ of `scheme::faces::drag`, its kinetic energy going into
//! heat and into the ledger's own term `dE_faces`; and on a rig-driven tank (SPHERIC 9's roll
//! rig, glycerin) both closures stay closed with the faces on.

mod common;

use common::{load_case, run_rows};
use sph_energy::case::{Case, FacesSpec};
use sph_energy::integrator::Rk4;
use sph_energy::scheme::Workspace;

/// A uniform flow u0 in a doubly periodic box between faces a gap b apart: every pair term
/// vanishes (u_ji = 0 on a uniform lattice), so u(t) = u0 e^{−λt} — exactly RK4's amplification
/// of the steps taken, within 1e-4 of the exponential at the faces' step limit λΔt ≤ 0.25 —
/// with λ = 12ν/b² (ω = 0) or the oscillating flow's λ(ω); the heat Σ m Δe is −ΔE_faces, and
/// ΔE_faces is ΔE_K to the time integration's error.
#[test]
fn a_uniform_flow_decays_at_the_faces_rate_into_heat() {
    let text = r#"
name = "uniform"
[domain]
x = [0.0, 1.0]
z = [0.0, 1.0]
x_min = "periodic"
x_max = "periodic"
z_min = "periodic"
z_max = "periodic"
[fluid]
rho0 = 1.0
c0 = 10.0
nu = 0.01
gravity = [0.0, 0.0]
[particles]
dx = 0.05
block_x = [0.0, 1.0]
block_z = [0.0, 1.0]
[initial]
u = "0.3"
w = "-0.1"
[time]
t_end = 0.2
energy_interval = 0.05
"#;
    for omega in [0.0, 40.0] {
        let mut case = Case::from_toml(text).unwrap();
        case.faces = Some(FacesSpec { gap: 0.1, omega });
        let lambda = sph_energy::scheme::faces::drag(0.01, 0.1, omega);
        if omega == 0.0 {
            assert!((lambda / 12.0 - 1.0).abs() < 1e-14, "{lambda}");
        }
        let setup = case.build().unwrap();
        let (mut s, mut ws) = (setup.state.clone(), Workspace::default());
        let ek = |s: &sph_energy::particles::State| {
            s.vel
                .iter()
                .zip(&s.mass)
                .map(|(u, m)| 0.5 * m * (u[0] * u[0] + u[1] * u[1]))
                .sum::<f64>()
        };
        let (ek0, e0) = (
            ek(&s),
            s.e.iter().zip(&s.mass).map(|(e, m)| m * e).sum::<f64>(),
        );
        let mut rk = Rk4::new(false);
        // RK4's amplification of du/dt = −λu over the steps taken: R(z) = Σ_{k≤4} z^k/k!
        let mut decay = 1.0;
        while s.t < 0.1 {
            let left = 0.1 - s.t;
            let dt = rk
                .step(&setup.scheme, &mut ws, &mut s, &setup.control, left)
                .unwrap()
                .dt;
            assert!(lambda * dt <= 0.25 * (1.0 + 1e-12), "λΔt {}", lambda * dt);
            let z = -lambda * dt;
            decay *= 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
        }
        let exact = (-lambda * s.t).exp();
        assert!(
            (decay / exact - 1.0).abs() < 1e-4,
            "RK4 {decay} against e^(-λt) {exact}"
        );
        for u in &s.vel {
            assert!(
                (u[0] / (0.3 * decay) - 1.0).abs() < 1e-10,
                "u_x {} at λ {lambda}",
                u[0]
            );
            assert!((u[1] / (-0.1 * decay) - 1.0).abs() < 1e-10, "u_z {}", u[1]);
        }
        let d_ek = ek(&s) - ek0;
        let heat = s.e.iter().zip(&s.mass).map(|(e, m)| m * e).sum::<f64>() - e0;
        // the ledger integrates the stage powers with RK4's weights, as the internal energy is
        // integrated: the heat is the term to round-off; against the kinetic energy's change
        // both differ by the time integration's error (the budget's own residual), O((λΔt)⁴)
        let faces = s.acc.faces;
        assert!(
            (heat / -faces - 1.0).abs() < 1e-10,
            "heat {heat}, dE_faces {faces}"
        );
        assert!(
            (faces / d_ek - 1.0).abs() < 2e-4,
            "dE_faces {faces} against ΔE_K {d_ek}"
        );
    }
}

/// SPHERIC 9's rolling damper with glycerin at 12 rows (Δx 8 mm), 4 s: with the faces' friction
/// (b = 62 mm, ω of the drive) the tank-frame and the lab closures stay within 1e-3 of the
/// rail's drive work (the faces' force on the liquid is a load on the tank), and the ledger's
/// dE_faces is −2λ∫E_K dt of the rows.
#[test]
fn the_faces_on_the_roll_rig_keep_both_budgets_closed() {
    let mut case = load_case("spheric9_water.toml");
    case.fluid.rho0 = 1261.0;
    case.fluid.nu = 7.41e-4;
    case.particles.dx = 0.008;
    case.time.t_end = 4.0;
    case.time.energy_interval = 0.02;
    let omega = 2.0 * std::f64::consts::PI / 1.94;
    case.faces = Some(FacesSpec { gap: 0.062, omega });
    let (_, rows) = run_rows(&case, "faces-roll", false);
    // the rail's drive work so far: the energy scale of the run
    let scale = rows
        .iter()
        .map(|r| r.tank.unwrap().w_rig.abs())
        .fold(0.0, f64::max);
    for r in &rows {
        let t = r.tank.unwrap();
        assert!(
            r.residual.abs() < 1e-3 * scale,
            "t {}: residual {}",
            r.t,
            r.residual
        );
        assert!(
            t.residual_lab.abs() < 1e-3 * scale,
            "t {}: residual_lab {}",
            r.t,
            t.residual_lab
        );
    }
    // the ledger's term against the kinetic energy it acts on: P_faces = −2λ E_K, integrated
    // over the rows by the trapezoid rule (rows every 0.02 s)
    let lambda = sph_energy::scheme::faces::drag(7.41e-4, 0.062, omega);
    let integral: f64 = rows
        .windows(2)
        .map(|w| -lambda * (w[0].e_k + w[1].e_k) * (w[1].t - w[0].t))
        .sum();
    let (first, last) = (&rows[0], rows.last().unwrap());
    let faces = last.faces.unwrap().de_faces - first.faces.unwrap().de_faces;
    let viscous = last.budget().db - first.budget().db;
    eprintln!(
        "dE_faces {faces:.4e} against -2λ∫E_K dt {integral:.4e} (λ {lambda:.3} 1/s); dE_DB {viscous:.4e}; residual_lab {:.2e} of W_rig {scale:.3e}",
        last.tank.unwrap().residual_lab
    );
    assert!(
        (faces / integral - 1.0).abs() < 0.02,
        "{faces} against {integral}"
    );
}
