//! Flows with independent references, set up from the example case files under `cases/`:
//! a still tank against the compressible hydrostatic state, Poiseuille start-up against the exact
//! series solution (no-slip ghosts), and momentum conservation in a periodic vortex flow.

#![allow(clippy::needless_range_loop)]

use sph_energy::case::Case;
use sph_energy::integrator::Rk4;
use sph_energy::particles::State;
use sph_energy::scheme::Workspace;
use std::f64::consts::PI;
use std::path::Path;

fn load(name: &str) -> Case {
    Case::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases")
            .join(name),
    )
    .unwrap()
}

fn advance(case: &Case, t_end: f64) -> (State, sph_energy::case::Setup) {
    let setup = case.build().unwrap();
    let mut state = setup.state.clone();
    let mut ws = Workspace::default();
    let mut rk = Rk4::default();
    while state.t < t_end - 1e-12 {
        let left = t_end - state.t;
        rk.step(&setup.scheme, &mut ws, &mut state, &setup.control, left)
            .unwrap();
    }
    (state, setup)
}

/// docs/theory.md §8.1: ρ = ρ0 e^{-gz/c0²}, p = ρ0 c0² (e^{-gz/c0²} - 1). Started there, the tank must stay
/// still: after 5 √(H/g) (several periods of the box's gravest sloshing mode), max|u| stays below
/// 1e-4 √(gH). Below the surface layer of one kernel support the pressure stays within 1 % of
/// ρ0 g H of the hydrostatic profile at H/Δx = 20 and the error falls at H/Δx = 40 (it is largest
/// next to the bottom wall, an O(Δx) ghost-wall error). In the surface layer the truncated kernel
/// of this scheme, which imposes no free-surface condition, shifts the pressure by O(ρ0 g h): the
/// shift must stay below 0.5 ρ0 g h.
#[test]
fn still_tank_stays_still() {
    let mut bulk_errors = Vec::new();
    for dx in [0.05, 0.025] {
        let mut case = load("still_tank.toml");
        case.particles.dx = dx;
        case.domain.x = [0.0, 1.0];
        case.particles.block_x = [0.0, 1.0];
        let h = case.h();
        let (state, setup) = advance(&case, 5.0);
        let ph = setup.scheme.physics;
        let c2 = ph.c0 * ph.c0;
        let mut umax: f64 = 0.0;
        let (mut bulk, mut layer): (f64, f64) = (0.0, 0.0);
        for (i, r) in state.pos.iter().enumerate() {
            let u = state.vel[i];
            umax = umax.max((u[0] * u[0] + u[1] * u[1]).sqrt());
            let p_exact = ph.rho0 * c2 * ((-r[1] / c2).exp() - 1.0);
            let e = (ph.pressure(state.rho[i]) - p_exact).abs();
            if r[1] < -2.0 * h {
                bulk = bulk.max(e);
            } else {
                layer = layer.max(e);
            }
        }
        assert!(umax < 1e-4, "Δx = {dx}: max|u| = {umax:e}");
        assert!(
            layer < 0.5 * h,
            "Δx = {dx}: surface-layer pressure error {layer:e}"
        );
        bulk_errors.push(bulk);
    }
    assert!(bulk_errors[0] < 1e-2, "{bulk_errors:?}");
    assert!(bulk_errors[1] < 0.7 * bulk_errors[0], "{bulk_errors:?}");
}

/// Plane Poiseuille start-up: u(z,t) = f z(H-z)/(2ν) - Σ_odd 4fH²/(νπ³n³) sin(nπz/H) e^{-n²π²νt/H²}.
/// The RMS error at t = 2 is below 1.5 % of u_max = 1 at H/Δx = 20 and falls with resolution.
#[test]
fn poiseuille_start_up_matches_the_series_solution() {
    let exact = |z: f64, t: f64| {
        let (f, nu, h) = (0.8, 0.1, 1.0);
        let mut u = f / (2.0 * nu) * z * (h - z);
        for n in (1..400).step_by(2) {
            let n = n as f64;
            u -= 4.0 * f * h * h / (nu * PI.powi(3) * n.powi(3))
                * (n * PI * z / h).sin()
                * (-n * n * PI * PI * nu * t / (h * h)).exp();
        }
        u
    };
    let mut errors = Vec::new();
    for dx in [0.05, 0.025] {
        let mut case = load("poiseuille.toml");
        case.particles.dx = dx;
        let (state, _) = advance(&case, 2.0);
        let n = state.len() as f64;
        let rms = (state
            .pos
            .iter()
            .zip(&state.vel)
            .map(|(r, u)| (u[0] - exact(r[1], 2.0)).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let wmax = state.vel.iter().map(|u| u[1].abs()).fold(0.0, f64::max);
        assert!(
            wmax < 2e-3,
            "the flow must stay parallel: max|w| = {wmax:e}"
        );
        errors.push(rms);
    }
    assert!(errors[0] < 1.5e-2, "{errors:?}");
    assert!(errors[1] < errors[0] / 1.5, "{errors:?}");
}

/// Total momentum along a periodic axis is conserved without walls (docs/theory.md §2): the Taylor–Green
/// vortex of `cases/taylor_green.toml` with a uniform drift added.
#[test]
fn momentum_is_conserved_in_a_doubly_periodic_box() {
    let mut case = load("taylor_green.toml");
    case.particles.dx = 0.05;
    case.initial.u = format!("{} + 0.3", case.initial.u);
    case.fluid.c0 = 13.0; // the drift raises U_max to 1.28: c0 ≥ 10 U_max (1 % density rule)
    let setup = case.build().unwrap();
    let p0: [f64; 2] = momentum(&setup.state);
    let (state, _) = advance(&case, 0.3);
    let p1 = momentum(&state);
    let mass: f64 = state.mass.iter().sum();
    assert!((p0[0] - 0.3 * mass).abs() < 1e-12);
    for a in 0..2 {
        assert!(
            (p1[a] - p0[a]).abs() < 1e-12 * mass,
            "axis {a}: {} → {}",
            p0[a],
            p1[a]
        );
    }
    // the vortex has decayed meanwhile (the test is not trivially still)
    let ek: f64 = state
        .vel
        .iter()
        .zip(&state.mass)
        .map(|(u, m)| 0.5 * m * ((u[0] - 0.3).powi(2) + u[1] * u[1]))
        .sum();
    assert!(ek < 0.25 * 0.8 && ek > 0.25 * 0.5, "{ek}");
}

fn momentum(s: &State) -> [f64; 2] {
    let mut p = [0.0; 2];
    for (u, m) in s.vel.iter().zip(&s.mass) {
        p[0] += m * u[0];
        p[1] += m * u[1];
    }
    p
}
