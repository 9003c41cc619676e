//! Tests of `dummy`.

use super::*;
use crate::domain::Side;

fn min_spacing(p: &[Vec2]) -> f64 {
    let mut m = f64::INFINITY;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            m = m.min((p[i][0] - p[j][0]).hypot(p[i][1] - p[j][1]));
        }
    }
    m
}

/// The box's wall particles fill the layers behind each wall and the corners, once.
#[test]
fn box_walls_fill_layers_and_corners() {
    let d = Domain {
        lo: [0.0, 0.0],
        hi: [1.0, 1.0],
        sides: [[Side::NoSlip, Side::FreeSlip], [Side::NoSlip, Side::Open]],
    };
    let w = DummyWalls::for_box(&d, 0.1, 3);
    // left and right: 3 × 10 each; bottom: 10 × 3; two bottom corners 3 × 3
    assert_eq!(w.len(), 30 + 30 + 30 + 18);
    assert!((min_spacing(&w.pos) - 0.1).abs() < 1e-12);
    let area: f64 = w.vol.iter().sum();
    assert!((area - 108.0 * 0.01).abs() < 1e-12);
    // a corner particle below the free-slip side is not no-slip; the left wall is
    let k = w.pos.iter().position(|p| p[0] > 1.0 && p[1] < 0.0).unwrap();
    assert!(!w.no_slip[k]);
    assert!(w.pos.iter().all(|p| p[1] < 1.0));
}

/// A square obstacle and an L-shaped tank wall: particles at the layer depths, none doubled,
/// the wrapped corner filled by arcs, the area of the layers about the polygon's band.
#[test]
fn solids_fill_their_band_without_doubles() {
    let d = Domain {
        lo: [-2.0, -2.0],
        hi: [2.0, 2.0],
        sides: [[Side::Open; 2], [Side::Open; 2]],
    };
    let dx = 0.05;
    let mut w = DummyWalls::default();
    let sq = Polygon::rectangle([0.0, 1.0], [0.0, 1.0]).unwrap();
    w.add_solid(
        Solid {
            name: "box".into(),
            polygon: sq.clone(),
            no_slip: true,
        },
        &d,
        dx,
        4,
    );
    assert!(min_spacing(&w.pos) > 0.6 * dx, "{}", min_spacing(&w.pos));
    for &q in &w.pos {
        let depth = sq.distance(q);
        let k = depth / dx - 0.5;
        assert!(
            sq.contains(q) && (k - k.round()).abs() < 1e-9 && k < 3.5,
            "{q:?}"
        );
    }
    // a band 4 Δx deep inside the unit square: 1 − (1 − 0.4)² = 0.64 of area
    let area: f64 = w.vol.iter().sum();
    assert!((area - 0.64).abs() < 0.02, "{area}");
    // an L (floor and left wall of a tank): the inner corner of the fluid is wrapped by arcs
    let l = Polygon::new(&[
        [-1.0, -1.0],
        [1.0, -1.0],
        [1.0, 0.0],
        [0.0, 0.0],
        [0.0, 1.0],
        [-1.0, 1.0],
    ])
    .unwrap();
    let mut w2 = DummyWalls::default();
    w2.add_solid(
        Solid {
            name: "L".into(),
            polygon: l.clone(),
            no_slip: false,
        },
        &d,
        dx,
        4,
    );
    assert!(min_spacing(&w2.pos) > 0.5 * dx, "{}", min_spacing(&w2.pos));
    // the quarter disc of radius 4Δx round the fluid corner (0, 0) is filled
    let arcs = w2
        .pos
        .iter()
        .filter(|q| q[0] < 0.0 && q[1] < 0.0 && q[0].hypot(q[1]) < 0.2)
        .count();
    let area: f64 = w2
        .pos
        .iter()
        .zip(&w2.vol)
        .filter(|(q, _)| q[0] < 0.0 && q[1] < 0.0 && q[0].hypot(q[1]) < 0.2)
        .map(|(_, v)| v)
        .sum();
    assert!(arcs > 5, "{arcs}");
    let quarter = std::f64::consts::PI * 0.2 * 0.2 / 4.0;
    assert!(
        (area - quarter).abs() < 0.1 * quarter,
        "{area} vs {quarter}"
    );
}
