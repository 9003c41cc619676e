//! Solids inside the tank, filled with dummy wall particles (docs/theory.md §3.3, §11): an
//! axis-aligned cuboid (any dimension), a circular cylinder along an axis (3D), and a closed
//! triangle mesh read from STL ([`super::mesh`], 3D). Each says whether a point is inside, how far
//! a point outside is from its surface (with the unit vector from the nearest surface point, for
//! the contact repulsion), and how deep a point inside lies (for the layers of wall particles).

use super::mesh::TriMesh;
use crate::domain::Domain;
use crate::particles::Vector;
use std::sync::Arc;

/// A solid's shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape<const D: usize> {
    /// The box [lo, hi].
    Cuboid { lo: Vector<D>, hi: Vector<D> },
    /// The circular cylinder of radius `radius` about the line through `centre` along `axis`,
    /// from `from` to `to` along it (`centre`'s component along the axis is not used).
    Cylinder {
        axis: usize,
        centre: Vector<D>,
        radius: f64,
        from: f64,
        to: f64,
    },
    /// A closed triangle mesh (3D).
    Mesh(Arc<TriMesh>),
}

/// A solid with its name (the wall it is in the ledger's and the snapshots' terms) and its
/// wall condition.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid<const D: usize> {
    pub name: String,
    pub shape: Shape<D>,
    pub no_slip: bool,
}

fn to3<const D: usize>(p: Vector<D>) -> Vector<3> {
    std::array::from_fn(|a| if a < D { p[a] } else { 0.0 })
}

fn from3<const D: usize>(p: Vector<3>) -> Vector<D> {
    std::array::from_fn(|a| p[a])
}

impl<const D: usize> Shape<D> {
    /// The bounding box.
    pub fn bounds(&self) -> (Vector<D>, Vector<D>) {
        match self {
            Shape::Cuboid { lo, hi } => (*lo, *hi),
            Shape::Cylinder {
                axis,
                centre,
                radius,
                from,
                to,
            } => {
                let lo = std::array::from_fn(|a| {
                    if a == *axis {
                        *from
                    } else {
                        centre[a] - radius
                    }
                });
                let hi = std::array::from_fn(|a| if a == *axis { *to } else { centre[a] + radius });
                (lo, hi)
            }
            Shape::Mesh(m) => (from3(m.lo), from3(m.hi)),
        }
    }

    /// Whether `p` lies inside (or on).
    pub fn contains(&self, p: Vector<D>) -> bool {
        match self {
            Shape::Cuboid { lo, hi } => (0..D).all(|a| p[a] >= lo[a] && p[a] <= hi[a]),
            Shape::Cylinder { .. } => self.depth(p) >= 0.0,
            Shape::Mesh(m) => m.contains(to3(p)),
        }
    }

    /// How deep `p` lies inside (its distance to the surface; negative outside for the cuboid
    /// and the cylinder; the mesh's is searched out to `reach` only, and is `reach` beyond).
    pub fn depth_within(&self, p: Vector<D>, reach: f64) -> f64 {
        match self {
            Shape::Mesh(m) => match m.nearest(to3(p), reach) {
                Some((d, _)) if m.contains(to3(p)) => d,
                Some((d, _)) => -d,
                None if m.contains(to3(p)) => reach,
                None => -reach,
            },
            _ => self.depth(p),
        }
    }

    fn depth(&self, p: Vector<D>) -> f64 {
        match self {
            Shape::Cuboid { lo, hi } => (0..D)
                .map(|a| (p[a] - lo[a]).min(hi[a] - p[a]))
                .fold(f64::INFINITY, f64::min),
            Shape::Cylinder {
                axis,
                centre,
                radius,
                from,
                to,
            } => {
                let r2: f64 = (0..D)
                    .filter(|&a| a != *axis)
                    .map(|a| (p[a] - centre[a]).powi(2))
                    .sum();
                (radius - r2.sqrt()).min(p[*axis] - from).min(to - p[*axis])
            }
            Shape::Mesh(m) => self.depth_within(p, m.hi[0] - m.lo[0]),
        }
    }

    /// Call `f(d, n)` for the solid's surfaces within `reach` of `p` outside it: the distance
    /// and the unit vector from the nearest surface point to `p` (each face of a cuboid; the
    /// nearest point of a cylinder or a mesh).
    pub fn surfaces(&self, p: Vector<D>, reach: f64, mut f: impl FnMut(f64, Vector<D>)) {
        let (lo, hi) = self.bounds();
        if (0..D).any(|a| p[a] < lo[a] - reach || p[a] > hi[a] + reach) {
            return;
        }
        match self {
            Shape::Cuboid { lo, hi } => {
                if self.contains(p) {
                    return;
                }
                for axis in 0..D {
                    for side in 0..2 {
                        let (d, n) = cuboid_face(lo, hi, axis, side, p);
                        if d < reach {
                            f(d, n);
                        }
                    }
                }
            }
            Shape::Cylinder {
                axis,
                centre,
                radius,
                from,
                to,
            } => {
                // the nearest point of the (convex) solid cylinder
                let mut q = p;
                q[*axis] = p[*axis].clamp(*from, *to);
                let rho: f64 = (0..D)
                    .filter(|&a| a != *axis)
                    .map(|a| (p[a] - centre[a]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                if rho > *radius {
                    for a in (0..D).filter(|&a| a != *axis) {
                        q[a] = centre[a] + (p[a] - centre[a]) * radius / rho;
                    }
                }
                let d: Vector<D> = std::array::from_fn(|a| p[a] - q[a]);
                let r = d.iter().map(|x| x * x).sum::<f64>().sqrt();
                if r > 0.0 && r < reach {
                    f(r, d.map(|x| x / r));
                }
            }
            Shape::Mesh(m) => {
                if let Some((d, n)) = m.nearest(to3(p), reach)
                    && d > 0.0
                    && !m.contains(to3(p))
                {
                    f(d, from3(n));
                }
            }
        }
    }

    /// The wall particles of a cylinder or a mesh: the points of the domain's lattice (spacing
    /// `dx` from its corner, (i + ½)Δx) inside the solid and less than `depth` deep, with their
    /// volume Δx^D. A cuboid is filled on its own lattice ([`super::walls_nd::WallsNd::add_cuboid`]).
    pub fn lattice_fill(&self, domain: &Domain<D>, dx: f64, depth: f64) -> Vec<Vector<D>> {
        self.lattice_where(domain, dx, |p| {
            let d = self.depth_within(p, depth);
            d >= 0.0 && d < depth
        })
    }

    /// The points of the domain's lattice inside the solid (water filling it).
    pub fn lattice_inside(&self, domain: &Domain<D>, dx: f64) -> Vec<Vector<D>> {
        self.lattice_where(domain, dx, |p| self.contains(p))
    }

    /// The points of the domain's lattice in the shape's bounds and the domain that `keep`.
    fn lattice_where(
        &self,
        domain: &Domain<D>,
        dx: f64,
        keep: impl Fn(Vector<D>) -> bool,
    ) -> Vec<Vector<D>> {
        let (lo, hi) = self.bounds();
        let range: [(i64, i64); D] = std::array::from_fn(|a| {
            let i0 = ((lo[a] - domain.lo[a]) / dx - 0.5).floor() as i64;
            let i1 = ((hi[a] - domain.lo[a]) / dx - 0.5).ceil() as i64;
            (i0, i1)
        });
        let mut out = Vec::new();
        let mut idx: [i64; D] = std::array::from_fn(|a| range[a].0);
        loop {
            let p: Vector<D> = std::array::from_fn(|a| domain.lo[a] + (idx[a] as f64 + 0.5) * dx);
            let inside_box =
                (0..D).all(|a| domain.periodic(a) || (p[a] > domain.lo[a] && p[a] < domain.hi[a]));
            if inside_box && keep(p) {
                out.push(p);
            }
            let mut a = D;
            loop {
                if a == 0 {
                    return out;
                }
                a -= 1;
                idx[a] += 1;
                if idx[a] <= range[a].1 {
                    break;
                }
                idx[a] = range[a].0;
            }
        }
    }
}

/// The distance from `p` to face (`axis`, `side`: 0 at lo, 1 at hi) of the box [lo, hi] and
/// the unit vector from the face's nearest point to `p` (the outward normal where `p` is on it).
fn cuboid_face<const D: usize>(
    lo: &Vector<D>,
    hi: &Vector<D>,
    axis: usize,
    side: usize,
    p: Vector<D>,
) -> (f64, Vector<D>) {
    let mut q = p;
    for a in 0..D {
        q[a] = p[a].clamp(lo[a], hi[a]);
    }
    q[axis] = if side == 0 { lo[axis] } else { hi[axis] };
    let d: Vector<D> = std::array::from_fn(|a| p[a] - q[a]);
    let r = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    if r > 0.0 {
        (r, d.map(|x| x / r))
    } else {
        let mut n = [0.0; D];
        n[axis] = if side == 0 { -1.0 } else { 1.0 };
        (0.0, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Side;

    fn tank() -> Domain<3> {
        Domain {
            lo: [0.0; 3],
            hi: [1.0; 3],
            sides: [[Side::NoSlip; 2]; 3],
        }
    }

    /// A cylinder filled to two layers: the count of lattice points in the annulus and the caps'
    /// layers is the annulus' volume over Δx³ within the lattice's error, and the repulsion
    /// pushes radially and from the caps.
    #[test]
    fn a_cylinder_is_filled_to_its_depth_and_pushes_radially() {
        let (dx, depth) = (0.005, 0.02);
        let c = Shape::Cylinder {
            axis: 2,
            centre: [0.5, 0.5, 0.0],
            radius: 0.1,
            from: 0.2,
            to: 0.6,
        };
        let pts = c.lattice_fill(&tank(), dx, depth);
        let (r, h) = (0.1f64, 0.4f64);
        let pi = std::f64::consts::PI;
        // the solid less its core: π r² h − π (r − d)² (h − 2d)
        let shell = pi * r * r * h - pi * (r - depth).powi(2) * (h - 2.0 * depth);
        let count = pts.len() as f64 * dx.powi(3);
        assert!((count / shell - 1.0).abs() < 0.01, "{count} {shell}");
        assert!(pts.iter().all(|&p| c.contains(p)));
        let mut seen = Vec::new();
        c.surfaces([0.5 + 0.105, 0.5, 0.4], 0.01, |d, n| seen.push((d, n)));
        assert_eq!(seen.len(), 1);
        assert!((seen[0].0 - 0.005).abs() < 1e-12 && (seen[0].1[0] - 1.0).abs() < 1e-12);
        seen.clear();
        c.surfaces([0.52, 0.5, 0.605], 0.01, |d, n| seen.push((d, n)));
        assert!((seen[0].0 - 0.005).abs() < 1e-12 && (seen[0].1[2] - 1.0).abs() < 1e-12);
        seen.clear();
        c.surfaces([0.5, 0.5, 0.4], 0.01, |d, n| seen.push((d, n)));
        assert!(seen.is_empty(), "inside: no push");
    }

    /// A mesh of a box fills as the box would on the same lattice, and pushes from its faces.
    #[test]
    fn a_box_mesh_fills_as_its_box() {
        let (lo, hi) = ([0.3, 0.3, 0.0], [0.5, 0.6, 0.2]);
        let (v, f) = super::super::mesh::box_mesh(lo, hi);
        let mesh = Shape::<3>::Mesh(Arc::new(TriMesh::new("box", &v, &f).unwrap()));
        let cuboid = Shape::<3>::Cuboid { lo, hi };
        let (dx, depth) = (0.02, 0.04);
        let a = mesh.lattice_fill(&tank(), dx, depth);
        let b = cuboid.lattice_fill(&tank(), dx, depth);
        assert_eq!(a, b);
        // 10 × 15 × 10 less the 6 × 11 × 6 core (the floor's layer is in the domain)
        assert_eq!(a.len(), 10 * 15 * 10 - 6 * 11 * 6);
        let mut seen = Vec::new();
        mesh.surfaces([0.4, 0.45, 0.205], 0.01, |d, n| seen.push((d, n)));
        assert_eq!(seen.len(), 1);
        assert!((seen[0].0 - 0.005).abs() < 1e-12 && (seen[0].1[2] - 1.0).abs() < 1e-12);
    }
}
