//! Exact semi-discrete identities of the scheme (docs/theory.md §5.2) on random particles,
//! with walls and periodicity: they hold to round-off at every right-hand-side evaluation.

#![allow(clippy::needless_range_loop)]

use sph_energy::domain::{Domain, Side};
use sph_energy::kernel::WendlandC2;
use sph_energy::particles::Vec2;
use sph_energy::scheme::{Physics, Scheme, Workspace};

mod common;
use common::Lcg;

struct Cloud {
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    rho: Vec<f64>,
    mass: Vec<f64>,
}

/// Jittered lattice (so no two particles coincide) with random velocities and densities.
fn cloud(domain: &Domain, dx: f64, seed: u64) -> Cloud {
    let mut r = Lcg(seed);
    let nx = (domain.length(0) / dx).round() as usize;
    let nz = (domain.length(1) / dx).round() as usize;
    let mut c = Cloud {
        pos: vec![],
        vel: vec![],
        rho: vec![],
        mass: vec![],
    };
    for j in 0..nz {
        for i in 0..nx {
            c.pos.push([
                domain.lo[0] + (i as f64 + 0.2 + 0.6 * r.next()) * dx,
                domain.lo[1] + (j as f64 + 0.2 + 0.6 * r.next()) * dx,
            ]);
            c.vel.push([r.next() - 0.5, r.next() - 0.5]);
            let rho = 1.0 + 0.02 * (r.next() - 0.5);
            c.rho.push(rho);
            c.mass.push(rho * dx * dx * (0.9 + 0.2 * r.next()));
        }
    }
    c
}

fn scheme(domain: Domain, h: f64, gravity: Vec2) -> Scheme {
    Scheme::new(
        WendlandC2::new(h, 2),
        Physics {
            rho0: 1.0,
            c0: 10.0,
            mu: 0.03,
            gravity,
        },
        domain,
    )
}

fn check_energy_identity(s: &Scheme, c: &Cloud) {
    let mut ws = Workspace::default();
    let p = s.rhs(&mut ws, &c.pos, &c.vel, &c.rho, &c.mass).unwrap();
    // Σ m u·a + Σ m g w + Σ m ė - P_wall,p = 0   (docs/theory.md §5.2; Σ m g w = -Σ m g·u)
    let sum = p.dek_dt - p.p_gravity + p.dei_dt - p.budget.wall;
    let scale = p.dek_dt.abs() + p.p_gravity.abs() + p.dei_dt.abs() + p.budget.wall.abs();
    assert!(
        sum.abs() <= 1e-13 * scale,
        "energy identity: {sum:e} against terms of size {scale:e}"
    );
    // dE_I/dt = P_C - P_{D+B}   (eq. IV.31)
    assert!(
        (p.dei_dt - (p.budget.c - p.budget.db)).abs()
            <= 1e-13 * (p.budget.c.abs() + p.budget.db.abs())
    );
    // the fluid-fluid viscous term is dissipative pair by pair (docs/theory.md §0.2); the ghost part is
    // not sign-definite per particle for arbitrary velocity fields, so it is not asserted
    assert!(p.budget.db - p.budget.visc_wall < 0.0);
    for r in &ws.rates_by_particle() {
        assert!(r.p_db_fluid <= 0.0);
    }
    assert!(!ws.ghosts.is_empty() || s.domain.walls().is_empty());
}

#[test]
fn energy_identity_periodic_channel_with_no_slip_bottom_and_free_slip_top() {
    let d = Domain {
        lo: [0.0, -1.0],
        hi: [1.0, 0.0],
        sides: [[Side::Periodic; 2], [Side::NoSlip, Side::FreeSlip]],
    };
    let c = cloud(&d, 1.0 / 24.0, 11);
    check_energy_identity(&scheme(d, 2.8 / 24.0, [0.0, -1.0]), &c);
}

#[test]
fn energy_identity_closed_tank_with_corners_and_open_top() {
    let d = Domain {
        lo: [0.0, 0.0],
        hi: [1.5, 1.0],
        sides: [[Side::NoSlip, Side::FreeSlip], [Side::NoSlip, Side::Open]],
    };
    let c = cloud(&d, 0.05, 5);
    // gravity with a horizontal component exercises the hydrostatic ghost correction sideways
    check_energy_identity(&scheme(d, 0.14, [0.3, -1.0]), &c);
}

#[test]
fn energy_identity_and_momentum_doubly_periodic() {
    let d = Domain {
        lo: [0.0, 0.0],
        hi: [1.0, 1.0],
        sides: [[Side::Periodic; 2], [Side::Periodic; 2]],
    };
    let c = cloud(&d, 0.04, 3);
    let s = scheme(d, 0.112, [0.0, 0.0]);
    check_energy_identity(&s, &c);
    // Σ m a = 0 exactly in semi-discrete form (pairwise antisymmetric forces)
    let mut ws = Workspace::default();
    s.rhs(&mut ws, &c.pos, &c.vel, &c.rho, &c.mass).unwrap();
    let mut f = [0.0; 2];
    let mut scale = 0.0;
    for (r, m) in ws.rates_by_particle().iter().zip(&c.mass) {
        f[0] += m * r.acc[0];
        f[1] += m * r.acc[1];
        scale += m * (r.acc[0].abs() + r.acc[1].abs());
    }
    assert!(
        f[0].abs() < 1e-14 * scale && f[1].abs() < 1e-14 * scale,
        "{f:?} vs {scale}"
    );
    // and the heat goes where the mechanical energy went: P_wall,p = 0 without walls
    assert_eq!(ws.ghosts.len(), 0);
}

/// The same identity with every term of the budget switched on: dummy walls with a solid and
/// their contact force, δ-SPH, and a tank surging with its body force, on a disturbed dam-break
/// state; dE_C/dt is summed here from the densities' rates, Σ m (p/ρ²) Dρ/Dt, not taken from
/// the scheme: dE_K/dt − P_g + dE_C/dt − P_D+B − P_wall − P_δ − P_ext = 0 to round-off (the
/// time derivative of the residual of eq. IV.33 with ΔE_δ and ΔE_ext).
#[test]
fn energy_identity_with_dummy_walls_delta_and_a_moving_tank() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/dam_break_obstacle.toml"),
    )
    .unwrap();
    let mut case = sph_energy::case::Case::from_toml(&text).unwrap();
    case.particles.dx = 0.1;
    case.fluid.nu = 0.01;
    case.delta_sph = Some(sph_energy::case::DeltaSpec { delta: 0.1 });
    case.tank = Some(
        toml::from_str("pivot = [0.0, 0.0]\n[surge]\namplitude = 0.05\nperiod = 2.0\nramp = 0.0\n")
            .unwrap(),
    );
    let setup = case.build().unwrap();
    let s = &setup.scheme;
    let mut st = setup.state.clone();
    let mut r = Lcg(7);
    for i in 0..st.len() {
        st.vel[i] = [r.next() - 0.5, r.next() - 0.5];
        st.rho[i] *= 1.0 + 0.01 * (r.next() - 0.5);
    }
    assert!(
        s.wall_frame(0.3, st.rig).is_some(),
        "the tank moves at t = 0.3"
    );
    let mut ws = Workspace::default();
    let (p, _) = sph_energy::integrator::evaluate(
        s, &mut ws, &st.pos, &st.vel, &st.rho, &st.mass, 0.3, st.rig,
    )
    .unwrap();
    let rates = ws.rates_by_particle();
    let de_c: f64 = (0..st.len())
        .map(|i| {
            st.mass[i] * s.physics.pressure(st.rho[i]) / (st.rho[i] * st.rho[i]) * rates[i].drho
        })
        .sum();
    let terms = [
        p.dek_dt,
        -p.p_gravity,
        de_c,
        -p.budget.db,
        -p.budget.wall,
        -p.budget.delta,
        -p.budget.ext,
    ];
    let sum: f64 = terms.iter().sum();
    let scale: f64 = terms.iter().map(|t| t.abs()).sum();
    assert!(
        p.budget.delta != 0.0 && p.budget.ext != 0.0 && p.budget.wall != 0.0,
        "{p:?}"
    );
    assert!(
        sum.abs() <= 1e-12 * scale,
        "{sum:e} against {scale:e}: {terms:?}"
    );
}

/// A plate cuts every interaction across it (docs/theory.md §3.4): on a disturbed state of two
/// compartments the rates of the fluid on one side do not depend on the fluid on the other
/// (their velocities and densities redrawn, the rates on this side agree to round-off), while
/// the energy identity with the plate's wall terms holds to round-off.
#[test]
fn a_plate_cuts_every_interaction_across_it() {
    let text = r#"
name = "plate"
[domain]
x = [0.0, 1.0]
z = [0.0, 0.6]
x_min = "no-slip"
x_max = "no-slip"
z_min = "no-slip"
z_max = "open"
[walls]
model = "dummy"
[fluid]
rho0 = 1.0
c0 = 10.0
nu = 0.02
gravity = [0.0, -1.0]
[particles]
dx = 0.05
block_x = [0.0, 1.0]
block_z = [0.0, 0.5]
[initial]
p = "rho0*c0^2*(exp(-g*(z - 0.5)/c0^2) - 1)"
[[plates]]
name = "baffle"
wall = "no-slip"
from = [0.5, 0.0]
to = [0.5, 0.6]
[delta_sph]
delta = 0.1
[time]
t_end = 1.0
energy_interval = 0.1
"#;
    let case = sph_energy::case::Case::from_toml(text).unwrap();
    let setup = case.build().unwrap();
    let s = &setup.scheme;
    let base = setup.state.clone();
    let disturb = |seed: u64, right_only: bool| {
        let mut st = base.clone();
        let mut r = Lcg(seed);
        let mut keep = Lcg(99);
        for i in 0..st.len() {
            let right = st.pos[i][0] > 0.5;
            // the left side always the same draw, the right side per seed
            let g = if right_only && !right {
                &mut keep
            } else {
                &mut r
            };
            st.vel[i] = [g.next() - 0.5, g.next() - 0.5];
            st.rho[i] *= 1.0 + 0.01 * (g.next() - 0.5);
        }
        st
    };
    let rates = |st: &sph_energy::particles::State| {
        let mut ws = Workspace::default();
        let p = s.rhs(&mut ws, &st.pos, &st.vel, &st.rho, &st.mass).unwrap();
        (p, ws.rates_by_particle())
    };
    let (a, b) = (disturb(1, true), disturb(2, true));
    let ((pa, ra), (_, rb)) = (rates(&a), rates(&b));
    // every particle on the left (the plate rises through the surface to the open top)
    let mut compared = 0;
    for i in 0..a.len() {
        let q = a.pos[i];
        if q[0] < 0.5 {
            let scale = ra[i].acc[0].abs() + ra[i].acc[1].abs() + 1.0;
            for k in 0..2 {
                assert!(
                    (ra[i].acc[k] - rb[i].acc[k]).abs() < 1e-12 * scale,
                    "particle at {q:?}: {:?} vs {:?}",
                    ra[i].acc,
                    rb[i].acc
                );
            }
            assert!((ra[i].drho - rb[i].drho).abs() < 1e-11 * (ra[i].drho.abs() + 1.0));
            compared += 1;
        }
    }
    assert!(compared >= 4, "{compared}");
    // the energy identity, dE_C/dt from the density rates
    let st = &a;
    let de_c: f64 = (0..st.len())
        .map(|i| st.mass[i] * s.physics.pressure(st.rho[i]) / (st.rho[i] * st.rho[i]) * ra[i].drho)
        .sum();
    let terms = [
        pa.dek_dt,
        -pa.p_gravity,
        de_c,
        -pa.budget.db,
        -pa.budget.wall,
        -pa.budget.delta,
    ];
    let sum: f64 = terms.iter().sum();
    let scale: f64 = terms.iter().map(|t| t.abs()).sum();
    assert!(
        sum.abs() <= 1e-12 * scale,
        "{sum:e} against {scale:e}: {terms:?}"
    );
}
