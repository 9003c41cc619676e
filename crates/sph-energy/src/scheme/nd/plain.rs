//! A 2D scheme in the plain n-dimensional form: the scheme a 2D case runs with over the ranks of
//! a domain decomposition (and on one process with `--plain`, its reference), where the case has
//! only what that form holds: dummy walls of the box and solids that are axis-aligned
//! rectangles, δ-SPH or none, the tank fixed or moving (prescribed, or on the sway or roll rig).

use super::SchemeNd;
use crate::boundary::WallModel;
use crate::boundary::dummy::DummyWalls;
use crate::boundary::walls_nd::{Cuboid, WallsNd};
use crate::domain::geometry::Polygon;
use crate::scheme::Scheme;
use std::sync::Arc;

/// Why a 2D scheme has no plain form.
fn refuse(what: &str) -> Result<SchemeNd<2>, String> {
    Err(format!(
        "{what}: a 2D case runs in the plain form (over ranks, or --plain) with the dummy walls \
         of its box and rectangular solids, without other solids, plates, conserving walls, faces \
         or δ-LES-SPH"
    ))
}

/// An axis-aligned rectangle's corners (four vertices, each a corner of its bounds, enclosing
/// their area: no bow tie).
fn rectangle(p: &Polygon) -> Option<([f64; 2], [f64; 2])> {
    let (lo, hi) = p.bounds();
    let v = p.vertices();
    let corner = |q: &[f64; 2]| (0..2).all(|a| q[a] == lo[a] || q[a] == hi[a]);
    let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    (v.len() == 4 && v.iter().all(corner) && (p.signed_area().abs() - area).abs() < 1e-9 * area)
        .then_some((lo, hi))
}

/// Whether the plain form's wall particles `w` are the case's `dw`, compared as sets by wall
/// and position (a rectangle's particles are the same lattice points, laid edge by edge there
/// and as a tensor product here), positions and volumes to round-off.
fn same_particles(w: &WallsNd<2>, dw: &DummyWalls) -> bool {
    if w.len() != dw.pos.len() {
        return false;
    }
    let tol = 1e-9 * dw.dx;
    let key = |p: [f64; 2], k: u16| (k, (p[0] / tol).round() as i64, (p[1] / tol).round() as i64);
    let list = |pos: &[[f64; 2]], vol: &[f64], slip: &[bool], wall: &[u16]| {
        let mut l: Vec<_> = (0..pos.len())
            .map(|i| (key(pos[i], wall[i]), pos[i], vol[i], slip[i]))
            .collect();
        l.sort_by_key(|e| e.0);
        l
    };
    let a = list(&w.pos, &w.vol, &w.no_slip, &w.wall);
    let b = list(&dw.pos, &dw.vol, &dw.no_slip, &dw.wall);
    a.iter().zip(&b).all(|(x, y)| {
        (0..2).all(|c| (x.1[c] - y.1[c]).abs() <= tol)
            && (x.2 - y.2).abs() <= 1e-9 * y.2
            && x.3 == y.3
            && x.0.0 == y.0.0
    })
}

impl SchemeNd<2> {
    /// The plain form of `s` (the same kernel, physics, box, δ and wall particles: its rates
    /// agree with the vectorised passes' to round-off, `tests/three_d.rs`).
    pub fn plain_of(s: &Scheme) -> Result<SchemeNd<2>, String> {
        if s.les.is_some() {
            return refuse("δ-LES-SPH");
        }
        if s.faces.is_some() {
            return refuse("the faces");
        }
        let walls = match s.walls() {
            WallModel::Mirror(w) if w.is_empty() => None,
            WallModel::Mirror(_) => return refuse("mirrored walls (walls.model = \"mirror\")"),
            WallModel::Dummy(dw) => {
                if !dw.plates.is_empty() {
                    return refuse("plates");
                }
                if dw.conserving.is_some() {
                    return refuse("conserving walls");
                }
                // the layers the case laid: the first count that gives as many particles of the
                // box's walls (indices 0–3; the solids' follow)
                let n_box = dw.wall.iter().filter(|&&k| k < 4).count();
                let mut l = 1;
                let mut w = loop {
                    let w = WallsNd::<2>::for_box(&s.domain, dw.dx, l);
                    if w.len() >= n_box || l > 64 {
                        break w;
                    }
                    l += 1;
                };
                for solid in &dw.solids {
                    let Some((lo, hi)) = rectangle(&solid.polygon) else {
                        return refuse("solids other than axis-aligned rectangles");
                    };
                    let c = Cuboid {
                        name: solid.name.clone(),
                        lo,
                        hi,
                        no_slip: solid.no_slip,
                    };
                    w.add_cuboid(c, &s.domain, l);
                }
                if !same_particles(&w, dw) {
                    return refuse("walls other than the box's own layers and rectangles");
                }
                Some(Arc::new(w))
            }
        };
        Ok(SchemeNd {
            delta: s.delta,
            walls,
            planar: s.tank.clone().map(Arc::new),
            ..SchemeNd::new(s.kernel, s.physics, s.domain.clone())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::rectangle;
    use crate::domain::geometry::Polygon;

    /// An axis-aligned rectangle is one in either orientation; a tilted square, a triangle and
    /// a house of five vertices are not.
    #[test]
    fn only_axis_aligned_rectangles_are_rectangles() {
        let poly = |v: &[[f64; 2]]| Polygon::new(v).unwrap();
        let r = poly(&[[3.0, 0.0], [3.3, 0.0], [3.3, 0.3], [3.0, 0.3]]);
        assert_eq!(rectangle(&r), Some(([3.0, 0.0], [3.3, 0.3])));
        let cw = poly(&[[0.0, 0.0], [0.0, 1.0], [2.0, 1.0], [2.0, 0.0]]);
        assert_eq!(rectangle(&cw), Some(([0.0, 0.0], [2.0, 1.0])));
        let tilted = poly(&[[1.0, 0.0], [2.0, 1.0], [1.0, 2.0], [0.0, 1.0]]);
        let triangle = poly(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        let house = poly(&[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 2.0], [0.0, 1.0]]);
        for p in [tilted, triangle, house] {
            assert_eq!(rectangle(&p), None, "{p:?}");
        }
    }
}
