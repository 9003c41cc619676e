//! Exact semi-discrete identities of the scheme (docs/theory.md §5.2) on random particles,
//! with walls and periodicity: they hold to round-off at every right-hand-side evaluation.

#![allow(clippy::needless_range_loop)]

use sph_energy::boundary::{Domain, Side};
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
    let sum = p.dek_dt - p.p_gravity + p.dei_dt - p.p_wall;
    let scale = p.dek_dt.abs() + p.p_gravity.abs() + p.dei_dt.abs() + p.p_wall.abs();
    assert!(
        sum.abs() <= 1e-13 * scale,
        "energy identity: {sum:e} against terms of size {scale:e}"
    );
    // dE_I/dt = P_C - P_{D+B}   (eq. IV.31)
    assert!((p.dei_dt - (p.p_c - p.p_db)).abs() <= 1e-13 * (p.p_c.abs() + p.p_db.abs()));
    // the fluid-fluid viscous term is dissipative pair by pair (docs/theory.md §0.2); the ghost part is
    // not sign-definite per particle for arbitrary velocity fields, so it is not asserted
    assert!(p.p_db - p.p_visc_wall < 0.0);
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
