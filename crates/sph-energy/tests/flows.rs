//! Flows with independent references, set up from the example case files under `cases/`:
//! a still tank against the compressible hydrostatic state, Poiseuille start-up against the exact
//! series solution (no-slip ghosts), and momentum conservation in a periodic vortex flow.

#![allow(clippy::needless_range_loop)]

use sph_energy::case::Case;
use sph_energy::integrator::Rk4;
use sph_energy::particles::State;
use sph_energy::scheme::Workspace;
use std::f64::consts::PI;

mod common;
use common::load_case as load;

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
        case.particles.block_x = Some([0.0, 1.0]);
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

/// The Taylor–Green vortex decays as the Navier–Stokes solution says, E_K(t) = E_K(0)
/// e^(−4νk²t) (cases/taylor_green.toml, Re 100): over t ∈ [0, 0.1] the SPH decay exponent
/// converges on 4νk² (measured −4.0 %, −0.08 %, +1.1 % at 20, 40, 80 particles per side).
/// Later the lattice disorders at the stagnation points (this scheme has no particle shifting)
/// and the decay runs ahead: over [0, 0.5] the exponent is 6 %, 12 %, 9 % above 4νk²; the test
/// holds that excess to what is measured, so that a change of it is seen.
#[test]
fn taylor_green_decays_at_the_viscous_rate() {
    let mut early = Vec::new();
    for n in [20.0, 40.0, 80.0] {
        let mut case = load("taylor_green.toml");
        case.particles.dx = 1.0 / n;
        let setup = case.build().unwrap();
        let ek = |st: &State| -> f64 {
            st.vel
                .iter()
                .zip(&st.mass)
                .map(|(u, m)| 0.5 * m * (u[0] * u[0] + u[1] * u[1]))
                .sum()
        };
        let e0 = ek(&setup.state);
        let k = 2.0 * std::f64::consts::PI;
        let exact = 4.0 * case.fluid.nu * k * k;
        let rate = |t: f64| {
            let (st, _) = advance(&case, t);
            -(ek(&st) / e0).ln() / st.t / exact - 1.0
        };
        let (e, late) = (rate(0.1), rate(0.5));
        eprintln!(
            "Taylor–Green, {n} per side: decay exponent {e:+.4} (t ≤ 0.1), {late:+.4} (t ≤ 0.5)"
        );
        assert!(late > 0.0 && late < 0.15, "{n}: {late}");
        early.push(e.abs());
    }
    assert!(early[1] < 0.015 && early[2] < 0.015, "{early:?}");
    assert!(early[0] > early[1], "{early:?}");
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

/// The case files' initial fields are the flows they claim. Taylor–Green: the pressure is the
/// one of the exact solution, so the SPH acceleration at t = 0 is the exact Lagrangian one,
/// Du/Dt = ∂u/∂t + (u·∇)u = -2νk² u + (u·∇)u (with the pressure's sign reversed it would be off
/// by 2(u·∇)u, ≈ U²k = 6.3 against a viscous part of 0.8). Poiseuille: started from rest in
/// uniform pressure, every particle feels the body force alone. Still tank: below the surface
/// layer and off the walls the hydrostatic start is in equilibrium.
#[test]
fn case_files_start_from_the_flows_they_claim() {
    let rhs = |case: &Case| {
        let setup = case.build().unwrap();
        let s = &setup.state;
        let mut ws = Workspace::default();
        setup
            .scheme
            .rhs(&mut ws, &s.pos, &s.vel, &s.rho, &s.mass)
            .unwrap();
        (setup.state.clone(), ws.rates_by_particle(), setup)
    };
    let case = load("taylor_green.toml");
    let (u0, k) = (case.initial.constants["U"], case.initial.constants["k"]);
    let nu = case.fluid.nu;
    let (state, rates, _) = rhs(&case);
    let mut worst: f64 = 0.0;
    for (r, rate) in state.pos.iter().zip(&rates) {
        let (x, z) = (r[0], r[1]);
        let (sx, cx, sz, cz) = ((k * x).sin(), (k * x).cos(), (k * z).sin(), (k * z).cos());
        let u = [-u0 * cx * sz, u0 * sx * cz];
        // (u·∇)u for u = -U cos kx sin kz, w = U sin kx cos kz
        let conv = [
            -0.5 * u0 * u0 * k * (2.0 * k * x).sin(),
            -0.5 * u0 * u0 * k * (2.0 * k * z).sin(),
        ];
        for d in 0..2 {
            let exact = -2.0 * nu * k * k * u[d] + conv[d];
            worst = worst.max((rate.acc[d] - exact).abs());
        }
    }
    // the kernel smooths the pressure's 2k modes ((2kh)² = 0.77 here): about 10 % of the
    // convective term at this resolution; the reversed sign is off by twice the term
    let scale = 0.5 * u0 * u0 * k;
    assert!(
        worst < 0.15 * scale,
        "Taylor–Green: max error {worst} of {scale}"
    );

    let case = load("poiseuille.toml");
    let g = case.fluid.gravity;
    let (_, rates, _) = rhs(&case);
    assert!(
        rates.iter().all(|r| r.acc == g),
        "Poiseuille: a ≠ f at rest"
    );

    let case = load("still_tank.toml");
    let (state, rates, setup) = rhs(&case);
    let (h, dom) = (case.h(), &setup.scheme.domain);
    let gmag = case.fluid.gravity[1].abs();
    let mut checked = 0;
    for (r, rate) in state.pos.iter().zip(&rates) {
        let inside = r[1] < case.particles.block_z.unwrap()[1] - 2.0 * h
            && r[1] > dom.lo[1] + 2.0 * h
            && r[0] > dom.lo[0] + 2.0 * h
            && r[0] < dom.hi[0] - 2.0 * h;
        if inside {
            checked += 1;
            let a = (rate.acc[0].powi(2) + rate.acc[1].powi(2)).sqrt();
            assert!(a < 1e-3 * gmag, "still tank: |a| = {a} at {r:?}");
        }
    }
    assert!(checked > 100);
}

/// The Taylor–Green box at 128 particles per side (more than 4096 neighbour cells, no walls)
/// runs: its first steps conserve momentum like the coarse one.
#[test]
fn a_fine_doubly_periodic_box_runs() {
    let mut case = load("taylor_green.toml");
    case.particles.dx = 1.0 / 128.0;
    let setup = case.build().unwrap();
    let mut state = setup.state.clone();
    let (mut ws, mut rk) = (Workspace::default(), Rk4::default());
    for _ in 0..2 {
        rk.step(
            &setup.scheme,
            &mut ws,
            &mut state,
            &setup.control,
            f64::INFINITY,
        )
        .unwrap();
    }
    let p = momentum(&state);
    assert!(p[0].abs() < 1e-12 && p[1].abs() < 1e-12, "{p:?}");
}

fn momentum(s: &State) -> [f64; 2] {
    let mut p = [0.0; 2];
    for (u, m) in s.vel.iter().zip(&s.mass) {
        p[0] += m * u[0];
        p[1] += m * u[1];
    }
    p
}

/// Hardening item 18: the residual of a flow started from rest (a small dam break: a 0.5 × 0.5
/// column in a 2 × 1 box) is divided by the energy it exchanged, not by E_C(0): the scale in the
/// summary is the largest |ΔE_P| reached (the potential energy released), and the residual is a
/// small fraction of it.
#[test]
fn a_flow_from_rest_is_normalised_by_the_energy_it_exchanged() {
    let mut case = load("still_tank.toml");
    case.name = "dam-break".into();
    case.domain.x = [0.0, 2.0];
    case.domain.z = [0.0, 1.0];
    case.particles.dx = 0.025;
    case.particles.block_x = Some([0.0, 0.5]);
    case.particles.block_z = Some([0.0, 0.5]);
    case.fluid.c0 = 20.0;
    // (before the front's tip reaches the far wall)
    case.time.t_end = 0.2;
    case.time.energy_interval = 0.01;
    case.time.snapshot_interval = 0.0;
    case.initial.p = "rho0*c0^2*(exp(-g*(z - 0.5)/c0^2) - 1)".into();
    let (s, rows) = common::run_rows(&case, "dam", false);
    let released = rows.iter().map(|r| r.e_p.abs()).fold(0.0, f64::max);
    assert!(released > 1e-3, "{released}");
    assert_eq!(s.e_m0, 0.0);
    assert!(
        (s.energy_scale - released).abs() <= 1e-12 * released,
        "{}",
        s.energy_scale
    );
    // the release's first steps leave ≈ 3e-7 out of the budget (RK4 on the impulsive start), a
    // few per cent of the little exchanged by the first row, 6e-4 of it by t = 0.2
    let last = rows.last().unwrap().residual;
    assert!(last.abs() < 1e-3, "{last}");
    assert!(s.max_abs_residual < 0.05, "{}", s.max_abs_residual);
}
