//! Free-surface detection (Marrone et al. 2010) and the MLS gradients at the surface
//! (docs/theory.md §6–§7) against independent values.

#![allow(clippy::needless_range_loop)]

mod common;

use common::unit_state as state;
use sph_energy::diagnostics::Diagnostics;
use sph_energy::diagnostics::dissipation::Convention;
use sph_energy::domain::{Domain, Side};
use sph_energy::kernel::WendlandC2;
use sph_energy::particles::Vec2;
use sph_energy::scheme::{Physics, Scheme};
use std::f64::consts::PI;

fn physics(mu: f64, gravity: Vec2) -> Physics {
    Physics {
        rho0: 1.0,
        c0: 10.0,
        mu,
        gravity,
    }
}

/// Lattice of the standing wave (periodic x, no-slip bottom at z = -1, open top), rows from the
/// surface down: particle (i, k) at ((i+½)Δx, -(k+½)Δx).
fn lattice(nx: usize, nz: usize, dx: f64) -> Vec<Vec2> {
    let mut p = Vec::new();
    for k in 0..nz {
        for i in 0..nx {
            p.push([(i as f64 + 0.5) * dx, -(k as f64 + 0.5) * dx]);
        }
    }
    p
}

fn tank_domain(depth: f64) -> Domain {
    Domain {
        lo: [0.0, -depth],
        hi: [1.0, 0.5],
        sides: [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
    }
}

/// docs/theory.md §6 lattice validation: λ by row 0.500, 0.591, 0.782, 0.939, 0.996; only the top row is
/// flagged, with normal (0, 1); nothing next to the ghost wall or across the periodic seam.
#[test]
fn flat_surface_lattice_lambda_rows_and_flags() {
    let n = 40;
    let dx = 1.0 / n as f64;
    let pos = lattice(n, n, dx);
    let st = state(pos, vec![[0.0; 2]; n * n], dx);
    let scheme = Scheme::new(
        WendlandC2::new(2.8 * dx, 2),
        physics(0.0, [0.0, -1.0]),
        tank_domain(1.0),
    );
    let mut d = Diagnostics::default();
    let p = d.evaluate(&scheme, &st, Convention::Standard).unwrap();
    let expect = [0.500, 0.591, 0.782, 0.939, 0.996];
    for (row, &lam) in expect.iter().enumerate() {
        for i in 0..n {
            let s = d.fields.surface[row * n + i];
            assert!(
                (s.lambda - lam).abs() < 1e-3,
                "row {row}, column {i}: λ = {}",
                s.lambda
            );
            if row < 2 {
                assert!(
                    (s.normal[0]).abs() < 1e-12 && (s.normal[1] - 1.0).abs() < 1e-12,
                    "row {row}: n = {:?}",
                    s.normal
                );
            }
            assert_eq!(s.is_surface(), row == 0, "row {row}, column {i}");
        }
    }
    assert_eq!(p.n_surface, n);
    // next to the bottom wall: full support through the ghosts
    for row in n - 5..n {
        for i in 0..n {
            let s = d.fields.surface[row * n + i];
            assert!(
                s.lambda > 0.95 && !s.is_surface(),
                "row {row}: λ {}",
                s.lambda
            );
        }
    }
}

/// A disc of concentric rings and a thin filament: every boundary particle is flagged; interior
/// particles of the disc are not.
#[test]
fn disc_and_filament_boundaries_are_flagged() {
    let dx = 0.01;
    let rings = 20;
    let (pos, ring_of) = common::disc(rings, dx);
    let open = Domain {
        lo: [-1.0, -1.0],
        hi: [1.0, 1.0],
        sides: [[Side::Open; 2]; 2],
    };
    let n = pos.len();
    let scheme = Scheme::new(
        WendlandC2::new(2.8 * dx, 2),
        physics(0.0, [0.0; 2]),
        open.clone(),
    );
    let mut d = Diagnostics::default();
    d.evaluate(
        &scheme,
        &state(pos.clone(), vec![[0.0; 2]; n], dx),
        Convention::Standard,
    )
    .unwrap();
    for i in 0..n {
        let s = d.fields.surface[i];
        if ring_of[i] == rings {
            assert!(
                s.is_surface(),
                "outer ring particle {i} not flagged (λ {})",
                s.lambda
            );
            let r = (pos[i][0].powi(2) + pos[i][1].powi(2)).sqrt();
            let radial = (s.normal[0] * pos[i][0] + s.normal[1] * pos[i][1]) / r;
            assert!(radial > 0.99, "normal not outward: {radial}");
        } else if ring_of[i] <= rings - 2 {
            assert!(
                !s.is_surface(),
                "interior particle {i} (ring {}) flagged",
                ring_of[i]
            );
        }
    }
    // filament: 3 rows of 200 particles; all flagged
    let fil: Vec<Vec2> = (0..600)
        .map(|k| [(k % 200) as f64 * dx, (k / 200) as f64 * dx])
        .collect();
    d.evaluate(
        &scheme,
        &state(fil, vec![[0.0; 2]; 600], dx),
        Convention::Standard,
    )
    .unwrap();
    assert!(d.fields.surface.iter().all(|s| s.is_surface()));
}

/// MLS at the free surface is first order (docs/theory.md §7 table): relative error of the velocity-gradient
/// tensor of u = ∇(e^{kz} cos kx) on the surface row ≈ 7.1e-2, 3.6e-2, 1.8e-2 at H/Δx = 100, 200, 400.
#[test]
fn mls_is_first_order_at_the_free_surface() {
    let k = 2.0 * PI;
    let mut errs = Vec::new();
    for (n, expected) in [(100usize, 7.1e-2), (200, 3.6e-2), (400, 1.8e-2)] {
        let dx = 1.0 / n as f64;
        let rows = 12; // the surface row sees 2h = 5.6 Δx deep
        let pos = lattice(n, rows, dx);
        let vel: Vec<Vec2> = pos
            .iter()
            .map(|p| {
                let e = (k * p[1]).exp();
                [-k * e * (k * p[0]).sin(), k * e * (k * p[0]).cos()]
            })
            .collect();
        let st = state(pos.clone(), vel, dx);
        // no walls: the strip is alone in an open-bottomed box; only the surface row is assessed
        let dom = Domain {
            lo: [0.0, -1.0],
            hi: [1.0, 0.5],
            sides: [[Side::Periodic; 2], [Side::Open; 2]],
        };
        let scheme = Scheme::new(WendlandC2::new(2.8 * dx, 2), physics(0.0, [0.0; 2]), dom);
        let mut d = Diagnostics::default();
        d.evaluate(&scheme, &st, Convention::Standard).unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let p = pos[i];
            let e = (k * p[1]).exp();
            let (s, c) = ((k * p[0]).sin(), (k * p[0]).cos());
            let exact = [
                [-k * k * e * c, -k * k * e * s],
                [-k * k * e * s, k * k * e * c],
            ];
            let g = d.fields.gradient[i].g;
            let num: f64 = (0..2)
                .flat_map(|a| (0..2).map(move |b| (a, b)))
                .map(|(a, b)| (g[a][b] - exact[a][b]).powi(2))
                .sum();
            let den: f64 = exact.iter().flatten().map(|x| x * x).sum();
            worst = worst.max((num / den).sqrt());
        }
        assert!(
            (worst / expected - 1.0).abs() < 0.1,
            "H/Δx = {n}: error {worst:e}, spec {expected:e}"
        );
        errs.push(worst);
    }
    eprintln!("MLS surface-row errors {errs:?}");
    assert!((errs[0] / errs[1] - 2.0).abs() < 0.2 && (errs[1] / errs[2] - 2.0).abs() < 0.2);
}
