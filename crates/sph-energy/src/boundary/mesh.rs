//! Closed triangle meshes as solids (read from STL with `stl_io`): the checks that make one a
//! solid (every edge shared by exactly two faces, in opposite directions; no two faces that do
//! not share a vertex crossing), whether a point is inside (the parity of a ray's crossings),
//! and the distance from a point to the surface with the unit vector from the nearest surface
//! point (Ericson, *Real-Time Collision Detection*, §5.1.5), over a uniform grid of the faces.

use crate::particles::Vector;
use std::collections::HashMap;
use std::path::Path;
use thiserror::Error;

/// Why a mesh is not a solid.
#[derive(Debug, Error, PartialEq)]
pub enum MeshError {
    #[error("{path}: {message}")]
    Read { path: String, message: String },
    #[error("{path} has no triangles")]
    Empty { path: String },
    #[error(
        "{path} is not closed: the edge from {a:?} to {b:?} belongs to {faces} face(s) going \
         that way and {back} going back (a solid's every edge has one face each way)"
    )]
    Open {
        path: String,
        a: [f64; 3],
        b: [f64; 3],
        faces: usize,
        back: usize,
    },
    #[error("{path} intersects itself: faces {f} and {g} cross (near {at:?})")]
    SelfIntersecting {
        path: String,
        f: usize,
        g: usize,
        at: [f64; 3],
    },
    #[error("{path} has a degenerate face {f} (zero area)")]
    Degenerate { path: String, f: usize },
}

type V = Vector<3>;

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn axpy(a: V, t: f64, d: V) -> V {
    [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]]
}

/// A closed triangle mesh with a grid of its faces for the queries.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    pub tris: Vec<[V; 3]>,
    pub lo: V,
    pub hi: V,
    cell: f64,
    n: [usize; 3],
    /// Faces overlapping each grid cell (x fastest).
    cells: Vec<Vec<u32>>,
}

impl TriMesh {
    /// Read `path` (ASCII or binary STL) and check that it is a closed solid.
    pub fn from_stl(path: &Path) -> Result<Self, MeshError> {
        Self::from_stl_placed(path, 1.0, [0.0; 3])
    }

    /// [`TriMesh::from_stl`] with the file's coordinates times `scale` plus `offset`.
    pub fn from_stl_placed(path: &Path, scale: f64, offset: V) -> Result<Self, MeshError> {
        let p = path.display().to_string();
        let read = |message: String| MeshError::Read {
            path: p.clone(),
            message,
        };
        let mut file = std::fs::File::open(path).map_err(|e| read(e.to_string()))?;
        let mesh =
            stl_io::read_stl(&mut file).map_err(|e| read(format!("not an STL file: {e}")))?;
        let verts: Vec<V> = mesh
            .vertices
            .iter()
            .map(|v| std::array::from_fn(|a| f64::from(v.0[a]) * scale + offset[a]))
            .collect();
        let faces: Vec<[usize; 3]> = mesh.faces.iter().map(|f| f.vertices).collect();
        Self::new(&p, &verts, &faces)
    }

    /// The mesh of `faces` (vertex indices, counter-clockwise seen from outside) over `verts`,
    /// checked as [`TriMesh::from_stl`] checks a file (`name` in the errors).
    pub fn new(name: &str, verts: &[V], faces: &[[usize; 3]]) -> Result<Self, MeshError> {
        if faces.is_empty() {
            return Err(MeshError::Empty { path: name.into() });
        }
        let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
        for (k, f) in faces.iter().enumerate() {
            let [a, b, c] = f.map(|i| verts[i]);
            if dot(cross(sub(b, a), sub(c, a)), cross(sub(b, a), sub(c, a))) == 0.0 {
                return Err(MeshError::Degenerate {
                    path: name.into(),
                    f: k,
                });
            }
            for e in 0..3 {
                *edges.entry((f[e], f[(e + 1) % 3])).or_default() += 1;
            }
        }
        let mut sorted: Vec<_> = edges.iter().collect();
        sorted.sort();
        for (&(a, b), &count) in sorted {
            let back = edges.get(&(b, a)).copied().unwrap_or(0);
            if count != 1 || back != 1 {
                return Err(MeshError::Open {
                    path: name.into(),
                    a: verts[a],
                    b: verts[b],
                    faces: count,
                    back,
                });
            }
        }
        let tris: Vec<[V; 3]> = faces.iter().map(|f| f.map(|i| verts[i])).collect();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for t in &tris {
            for v in t {
                for a in 0..3 {
                    lo[a] = lo[a].min(v[a]);
                    hi[a] = hi[a].max(v[a]);
                }
            }
        }
        let size = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        // about 8 faces a cell for a smooth surface
        let cell = (size / (tris.len() as f64 / 8.0).sqrt().max(1.0)).max(1e-9 * size);
        let n = std::array::from_fn(|a| (((hi[a] - lo[a]) / cell).ceil() as usize).max(1));
        let mut m = TriMesh {
            tris,
            lo,
            hi,
            cell,
            n,
            cells: vec![Vec::new(); n[0] * n[1] * n[2]],
        };
        for k in 0..m.tris.len() {
            let (a, b) = m.tri_box(k);
            m.for_cells(a, b, |c, cells| cells[c].push(k as u32));
        }
        m.check_crossings(name)?;
        Ok(m)
    }

    fn tri_box(&self, k: usize) -> (V, V) {
        let t = &self.tris[k];
        let lo = std::array::from_fn(|a| t[0][a].min(t[1][a]).min(t[2][a]));
        let hi = std::array::from_fn(|a| t[0][a].max(t[1][a]).max(t[2][a]));
        (lo, hi)
    }

    /// The grid cells overlapping the box [a, b] (clamped to the grid).
    fn cell_range(&self, a: V, b: V) -> [(usize, usize); 3] {
        std::array::from_fn(|d| {
            let idx = |x: f64| {
                (((x - self.lo[d]) / self.cell).floor().max(0.0) as usize).min(self.n[d] - 1)
            };
            (idx(a[d]), idx(b[d]))
        })
    }

    fn for_cells(&mut self, a: V, b: V, mut f: impl FnMut(usize, &mut Vec<Vec<u32>>)) {
        let r = self.cell_range(a, b);
        for k in r[2].0..=r[2].1 {
            for j in r[1].0..=r[1].1 {
                for i in r[0].0..=r[0].1 {
                    f(i + self.n[0] * (j + self.n[1] * k), &mut self.cells);
                }
            }
        }
    }

    /// The faces of the cells overlapping [a, b], each once, in increasing order.
    fn faces_near(&self, a: V, b: V) -> Vec<u32> {
        let r = self.cell_range(a, b);
        let mut out = Vec::new();
        for k in r[2].0..=r[2].1 {
            for j in r[1].0..=r[1].1 {
                for i in r[0].0..=r[0].1 {
                    out.extend(&self.cells[i + self.n[0] * (j + self.n[1] * k)]);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// No two faces without a shared vertex cross: an edge of one through the other.
    fn check_crossings(&self, name: &str) -> Result<(), MeshError> {
        for f in 0..self.tris.len() {
            let (a, b) = self.tri_box(f);
            for g in self.faces_near(a, b) {
                let g = g as usize;
                if g <= f {
                    continue;
                }
                let (s, t) = (&self.tris[f], &self.tris[g]);
                if s.iter().any(|v| t.contains(v)) {
                    continue;
                }
                for (p, q) in [(s, t), (t, s)] {
                    for e in 0..3 {
                        let (o, d) = (p[e], sub(p[(e + 1) % 3], p[e]));
                        if let Some(u) = ray_triangle(o, d, q)
                            && u <= 1.0
                        {
                            return Err(MeshError::SelfIntersecting {
                                path: name.into(),
                                f,
                                g,
                                at: axpy(o, u, d),
                            });
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Whether `p` lies inside the solid: the parity of the crossings of a ray from `p` along x
    /// (its origin nudged off the grid's lines so that it meets no edge).
    pub fn contains(&self, p: V) -> bool {
        if (0..3).any(|a| p[a] < self.lo[a] || p[a] > self.hi[a]) {
            return false;
        }
        let size = self.cell * self.n[0] as f64;
        let o = [p[0], p[1] + 1.3e-9 * size, p[2] + 0.7e-9 * size];
        let d = [1.0, 0.0, 0.0];
        let faces = self.faces_near(o, [self.hi[0], o[1], o[2]]);
        let hits = faces
            .iter()
            .filter(|&&k| ray_triangle(o, d, &self.tris[k as usize]).is_some())
            .count();
        hits % 2 == 1
    }

    /// The distance from `p` to the surface within `reach` and the unit vector from the nearest
    /// surface point to `p` (the face's outward normal where `p` is on it); `None` beyond reach.
    pub fn nearest(&self, p: V, reach: f64) -> Option<(f64, V)> {
        let a = p.map(|x| x - reach);
        let b = p.map(|x| x + reach);
        if (0..3).any(|k| b[k] < self.lo[k] || a[k] > self.hi[k]) {
            return None;
        }
        let mut best: Option<(f64, V, usize)> = None;
        for k in self.faces_near(a, b) {
            let t = &self.tris[k as usize];
            let q = closest_on_triangle(p, t);
            let d = sub(p, q);
            let r2 = dot(d, d);
            if best.is_none_or(|b| r2 < b.0) {
                best = Some((r2, d, k as usize));
            }
        }
        let (r2, d, k) = best?;
        let r = r2.sqrt();
        if r > reach {
            return None;
        }
        if r > 0.0 {
            return Some((r, d.map(|x| x / r)));
        }
        let t = &self.tris[k];
        let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let l = dot(n, n).sqrt();
        Some((0.0, n.map(|x| x / l)))
    }
}

/// The parameter u > 0 where the ray o + u d crosses triangle `t` (Möller–Trumbore), if it does.
fn ray_triangle(o: V, d: V, t: &[V; 3]) -> Option<f64> {
    let (e1, e2) = (sub(t[1], t[0]), sub(t[2], t[0]));
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    if det.abs() < 1e-14 * dot(e1, e1).max(dot(e2, e2)) * dot(d, d).sqrt() {
        return None; // parallel to the face
    }
    let inv = 1.0 / det;
    let s = sub(o, t[0]);
    let u = dot(s, pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(d, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let w = dot(e2, q) * inv;
    (w > 0.0).then_some(w)
}

/// The point of triangle `t` nearest to `p` (Ericson 2005, §5.1.5).
fn closest_on_triangle(p: V, t: &[V; 3]) -> V {
    let [a, b, c] = *t;
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return axpy(a, d1 / (d1 - d3), ab);
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return axpy(a, d2 / (d2 - d6), ac);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), sub(c, b));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    axpy(axpy(a, v, ab), w, ac)
}

/// A closed, outward-oriented mesh of the box [lo, hi] (12 faces): for tests and examples.
pub fn box_mesh(lo: V, hi: V) -> (Vec<V>, Vec<[usize; 3]>) {
    let v: Vec<V> = (0..8)
        .map(|k| std::array::from_fn(|a| if k >> a & 1 == 1 { hi[a] } else { lo[a] }))
        .collect();
    // each face: its four corners counter-clockwise seen from outside, split in two
    let quads = [
        [0, 2, 3, 1], // z = lo
        [4, 5, 7, 6], // z = hi
        [0, 1, 5, 4], // y = lo
        [2, 6, 7, 3], // y = hi
        [0, 4, 6, 2], // x = lo
        [1, 3, 7, 5], // x = hi
    ];
    let faces = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    (v, faces)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> TriMesh {
        let (v, f) = box_mesh([0.0; 3], [1.0, 2.0, 0.5]);
        TriMesh::new("box", &v, &f).unwrap()
    }

    /// Inside and outside of a box mesh, and the distance to its faces, edges and corners,
    /// against the box's own.
    #[test]
    fn a_box_mesh_knows_its_inside_and_its_distances() {
        let m = unit_box();
        for (p, inside) in [
            ([0.5, 1.0, 0.25], true),
            ([0.01, 1.99, 0.49], true),
            ([1.01, 1.0, 0.25], false),
            ([0.5, 1.0, -0.01], false),
            ([-3.0, 1.0, 0.25], false),
            ([0.5, 0.5, 0.25], true),
        ] {
            assert_eq!(m.contains(p), inside, "{p:?}");
        }
        // a face, an edge and a corner
        let (d, n) = m.nearest([0.5, 1.0, 0.6], 1.0).unwrap();
        assert!((d - 0.1).abs() < 1e-12 && (n[2] - 1.0).abs() < 1e-12);
        let (d, n) = m.nearest([1.3, 1.0, 0.9], 1.0).unwrap();
        assert!(
            (d - 0.5).abs() < 1e-12 && (n[0] - 0.6).abs() < 1e-12 && (n[2] - 0.8).abs() < 1e-12
        );
        let (d, _) = m.nearest([-0.1, -0.1, -0.1], 1.0).unwrap();
        assert!((d - 0.1 * 3f64.sqrt()).abs() < 1e-12);
        assert!(m.nearest([3.0, 1.0, 0.25], 1.0).is_none());
        // from inside: the distance to the nearest face
        let (d, _) = m.nearest([0.5, 1.0, 0.4], 1.0).unwrap();
        assert!((d - 0.1).abs() < 1e-12);
    }

    /// A mesh with a face removed is open, one with a face turned over is open both ways, and
    /// two boxes through each other intersect: each refused with what is wrong.
    #[test]
    fn open_and_self_intersecting_meshes_are_refused() {
        let (v, mut f) = box_mesh([0.0; 3], [1.0; 3]);
        let open = TriMesh::new("m.stl", &v, &f[1..]).unwrap_err();
        assert!(matches!(open, MeshError::Open { .. }), "{open}");
        assert!(open.to_string().contains("not closed"));
        f[0].swap(1, 2);
        assert!(matches!(
            TriMesh::new("m.stl", &v, &f).unwrap_err(),
            MeshError::Open { .. }
        ));
        let (v1, f1) = box_mesh([0.0; 3], [1.0; 3]);
        let (v2, f2) = box_mesh([0.5; 3], [1.5; 3]);
        let mut v = v1.clone();
        v.extend(v2);
        let mut f = f1.clone();
        f.extend(f2.iter().map(|t| t.map(|i| i + 8)));
        let e = TriMesh::new("two.stl", &v, &f).unwrap_err();
        assert!(matches!(e, MeshError::SelfIntersecting { .. }), "{e}");
        // apart, the two boxes are one solid of two pieces
        let (v2, f2) = box_mesh([2.0; 3], [3.0; 3]);
        let mut v = v1;
        v.extend(v2);
        let mut f = f1;
        f.extend(f2.iter().map(|t| t.map(|i| i + 8)));
        let m = TriMesh::new("apart.stl", &v, &f).unwrap();
        assert!(m.contains([2.5; 3]) && m.contains([0.5; 3]) && !m.contains([1.5; 3]));
    }

    /// An STL file (binary, as stl_io writes it) reads back to the same solid; a file that is
    /// not STL is refused naming it.
    #[test]
    fn an_stl_file_reads_back_to_its_solid() {
        let dir = std::env::temp_dir().join(format!("sph-energy-stl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (v, f) = box_mesh([0.0; 3], [1.0, 2.0, 0.5]);
        let tris: Vec<stl_io::Triangle> = f
            .iter()
            .map(|t| stl_io::Triangle {
                normal: stl_io::Normal::new([0.0; 3]),
                vertices: t.map(|i| stl_io::Vertex::new(v[i].map(|x| x as f32))),
            })
            .collect();
        let path = dir.join("box.stl");
        let mut file = std::fs::File::create(&path).unwrap();
        stl_io::write_stl(&mut file, tris.iter()).unwrap();
        drop(file);
        let m = TriMesh::from_stl(&path).unwrap();
        assert_eq!(m, unit_box());
        std::fs::write(&path, b"not an stl").unwrap();
        let e = TriMesh::from_stl(&path).unwrap_err().to_string();
        assert!(e.contains("box.stl"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
