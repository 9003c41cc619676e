//! Plane polygons for solids and fluid regions: validation (closed, simple, of positive area),
//! point location and distances (docs/theory.md §3.3).

use crate::particles::Vec2;
use thiserror::Error;

/// Why a list of points is not a usable polygon.
#[derive(Debug, Error, PartialEq)]
pub enum PolygonError {
    #[error("has {0} distinct vertices; a polygon needs at least 3")]
    TooFew(usize),
    #[error("vertex {0} is not a finite point")]
    NotFinite(usize),
    #[error("has zero area (its vertices are on one line)")]
    Degenerate,
    #[error("is self-intersecting: edge {0} crosses edge {1} near ({2:.6}, {3:.6})")]
    SelfIntersecting(usize, usize, f64, f64),
}

/// A simple closed polygon, vertices counter-clockwise (the last joined to the first).
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    v: Vec<Vec2>,
}

fn sub(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] - b[0], a[1] - b[1]]
}

fn cross(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn dot(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

impl Polygon {
    /// A polygon from its vertices in either orientation; a repeated closing vertex is dropped.
    pub fn new(points: &[Vec2]) -> Result<Self, PolygonError> {
        if let Some(i) = points
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(PolygonError::NotFinite(i));
        }
        let mut v: Vec<Vec2> = Vec::with_capacity(points.len());
        for &p in points {
            if v.last() != Some(&p) {
                v.push(p);
            }
        }
        if v.len() > 1 && v.first() == v.last() {
            v.pop();
        }
        if v.len() < 3 {
            return Err(PolygonError::TooFew(v.len()));
        }
        let mut poly = Polygon { v };
        poly.check_simple()?;
        let area = poly.signed_area();
        let scale = poly.diameter().powi(2);
        if area.abs() <= 1e-12 * scale {
            return Err(PolygonError::Degenerate);
        }
        if area < 0.0 {
            poly.v.reverse();
        }
        Ok(poly)
    }

    /// An axis-aligned rectangle [x0, x1] × [z0, z1].
    pub fn rectangle(x: [f64; 2], z: [f64; 2]) -> Result<Self, PolygonError> {
        Self::new(&[[x[0], z[0]], [x[1], z[0]], [x[1], z[1]], [x[0], z[1]]])
    }

    pub fn vertices(&self) -> &[Vec2] {
        &self.v
    }

    /// Edge k: from vertex k to vertex k+1 (cyclic).
    pub fn edge(&self, k: usize) -> (Vec2, Vec2) {
        (self.v[k], self.v[(k + 1) % self.v.len()])
    }

    pub fn edges(&self) -> usize {
        self.v.len()
    }

    /// Shoelace area, positive for counter-clockwise vertices.
    pub fn signed_area(&self) -> f64 {
        (0..self.v.len())
            .map(|k| {
                let (a, b) = self.edge(k);
                cross(a, b)
            })
            .sum::<f64>()
            * 0.5
    }

    /// Bounding box (lower, upper corner).
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in &self.v {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        (lo, hi)
    }

    fn diameter(&self) -> f64 {
        let (lo, hi) = self.bounds();
        (hi[0] - lo[0]).hypot(hi[1] - lo[1])
    }

    /// No two non-adjacent edges meet, and adjacent edges meet only at their common vertex.
    /// Edges are swept in order of their least x, so only pairs whose x-ranges overlap are
    /// tested: O(n log n) for a digitised curve, where all pairs would be O(n²).
    fn check_simple(&self) -> Result<(), PolygonError> {
        let n = self.v.len();
        let span = |k: usize| {
            let (a, b) = self.edge(k);
            (a[0].min(b[0]), a[0].max(b[0]))
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| span(i).0.total_cmp(&span(j).0).then(i.cmp(&j)));
        let mut found: Option<(usize, usize, Vec2)> = None;
        for (oi, &i) in order.iter().enumerate() {
            let hi = span(i).1;
            for &j in order[oi + 1..].iter().take_while(|&&j| span(j).0 <= hi) {
                let (i, j) = (i.min(j), i.max(j));
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                let (a, b) = self.edge(i);
                let (c, d) = self.edge(j);
                if let Some(p) = segments_meet(a, b, c, d, adjacent) {
                    // the first pair in edge order, as a plain double loop would report it
                    if found.is_none_or(|(fi, fj, _)| (i, j) < (fi, fj)) {
                        found = Some((i, j, p));
                    }
                }
            }
        }
        match found {
            Some((i, j, p)) => Err(PolygonError::SelfIntersecting(i, j, p[0], p[1])),
            None => Ok(()),
        }
    }

    /// The polygon with the vertices dropped that change its outline by less than `tol`
    /// (Douglas & Peucker 1973, on the closed ring), if the result is still a simple polygon:
    /// a curve digitised far finer than the particle spacing would otherwise give every short
    /// edge its own rows of wall particles and cost O(vertices) in every distance test.
    pub fn simplified(&self, tol: f64) -> Polygon {
        let n = self.v.len();
        if n <= 3 {
            return self.clone();
        }
        // split the ring at vertex 0 and the vertex farthest from it
        let far = (1..n)
            .max_by(|&i, &j| {
                let (di, dj) = (sub(self.v[i], self.v[0]), sub(self.v[j], self.v[0]));
                dot(di, di).total_cmp(&dot(dj, dj))
            })
            .unwrap_or(1);
        let mut keep = vec![false; n];
        keep[0] = true;
        keep[far] = true;
        let mut stack = vec![(0, far), (far, n)];
        while let Some((i, j)) = stack.pop() {
            let (a, b) = (self.v[i], self.v[j % n]);
            let worst = (i + 1..j)
                .map(|k| (k, segment_distance(a, b, self.v[k])))
                .max_by(|x, y| x.1.total_cmp(&y.1));
            if let Some((k, d)) = worst
                && d > tol
            {
                keep[k] = true;
                stack.push((i, k));
                stack.push((k, j));
            }
        }
        let v: Vec<Vec2> = (0..n).filter(|&k| keep[k]).map(|k| self.v[k]).collect();
        match Polygon::new(&v) {
            Ok(p) if v.len() < n => p,
            _ => self.clone(),
        }
    }

    /// Whether `p` is strictly inside (crossing number; a point on an edge may go either way).
    pub fn contains(&self, p: Vec2) -> bool {
        let mut inside = false;
        let n = self.v.len();
        let mut j = n - 1;
        for i in 0..n {
            let (a, b) = (self.v[i], self.v[j]);
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if p[0] < x {
                    inside = !inside;
                }
            }
            j = i;
        }
        inside
    }

    /// Distance from `p` to edge `k` and the edge parameter s ∈ [0, 1] of the nearest point.
    pub fn edge_distance(&self, k: usize, p: Vec2) -> (f64, f64) {
        let (a, b) = self.edge(k);
        let ab = sub(b, a);
        let s = (dot(sub(p, a), ab) / dot(ab, ab)).clamp(0.0, 1.0);
        let q = [a[0] + s * ab[0], a[1] + s * ab[1]];
        (sub(p, q)[0].hypot(sub(p, q)[1]), s)
    }

    /// Distance from `p` to the boundary.
    pub fn distance(&self, p: Vec2) -> f64 {
        (0..self.v.len())
            .map(|k| self.edge_distance(k, p).0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether the segment ab passes through the interior, farther than `tol` from the boundary
    /// somewhere: it is cut where it meets the edges, and each piece is tested at its middle.
    pub fn crossed_by(&self, a: Vec2, b: Vec2, tol: f64) -> bool {
        let r = sub(b, a);
        let mut cuts = vec![0.0, 1.0];
        for k in 0..self.v.len() {
            let (c, d) = self.edge(k);
            let s = sub(d, c);
            let den = cross(r, s);
            if den.abs() <= 1e-14 * dot(r, r).max(dot(s, s)) {
                continue; // parallel: a piece along an edge lies on the boundary
            }
            let qp = sub(c, a);
            let (t, u) = (cross(qp, s) / den, cross(qp, r) / den);
            if (0.0..=1.0).contains(&t) && (-1e-12..=1.0 + 1e-12).contains(&u) {
                cuts.push(t);
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.windows(2).any(|w| {
            let t = 0.5 * (w[0] + w[1]);
            let m = [a[0] + t * r[0], a[1] + t * r[1]];
            w[1] > w[0] && self.contains(m) && self.distance(m) > tol
        })
    }

    /// The unit normal of edge k pointing out of the polygon (to the right of a counter-clockwise
    /// edge).
    pub fn outward_normal(&self, k: usize) -> Vec2 {
        let (a, b) = self.edge(k);
        let t = sub(b, a);
        let l = t[0].hypot(t[1]);
        [t[1] / l, -t[0] / l]
    }
}

/// A thin plate: the segment from `a` to `b`, with the unit normal `n` to the left of a → b;
/// its face 0 looks along +n, face 1 along −n (docs/theory.md §3.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plate {
    pub a: Vec2,
    pub b: Vec2,
    pub n: Vec2,
}

impl Plate {
    pub fn new(a: Vec2, b: Vec2) -> Self {
        let t = sub(b, a);
        let l = t[0].hypot(t[1]);
        Plate {
            a,
            b,
            n: [-t[1] / l, t[0] / l],
        }
    }

    /// (p − a)·n: positive on face 0's side.
    #[inline]
    pub fn signed(&self, p: Vec2) -> f64 {
        dot(sub(p, self.a), self.n)
    }

    /// Distance from `p` to the plate.
    pub fn distance(&self, p: Vec2) -> f64 {
        segment_distance(self.a, self.b, p)
    }

    /// Whether `p` lies in the plate's strip: its foot on the plate's line falls on the plate.
    #[inline]
    pub fn in_strip(&self, p: Vec2) -> bool {
        let ab = sub(self.b, self.a);
        let u = dot(sub(p, self.a), ab) / dot(ab, ab);
        (0.0..=1.0).contains(&u)
    }

    /// Whether the plate separates `p` and `q`: both in its strip, on its two sides. The space
    /// a point in the strip sees on the other side is then cut in two without gap or overlap:
    /// the strip (the plate's wall particles stand there) and the rest (the fluid there).
    #[inline]
    pub fn separates(&self, p: Vec2, q: Vec2) -> bool {
        let (sp, sq) = (self.signed(p), self.signed(q));
        ((sp > 0.0 && sq < 0.0) || (sp < 0.0 && sq > 0.0)) && self.in_strip(p) && self.in_strip(q)
    }

    /// Whether the plate's wall particles of face `face` are seen from `p`: on that face's side,
    /// in the strip.
    #[inline]
    pub fn shows(&self, face: u32, p: Vec2) -> bool {
        let s = self.signed(p);
        (if face == 0 { s > 0.0 } else { s < 0.0 }) && self.in_strip(p)
    }

    /// Whether the segment pq crosses the plate: its ends strictly on the two sides, and the
    /// crossing within the plate (its ends included).
    #[inline]
    pub fn crosses(&self, p: Vec2, q: Vec2) -> bool {
        let (sp, sq) = (self.signed(p), self.signed(q));
        if (sp > 0.0) == (sq > 0.0) || sp == 0.0 || sq == 0.0 {
            return false;
        }
        // the crossing point, and its place along a → b
        let s = sp / (sp - sq);
        let c = [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])];
        let ab = sub(self.b, self.a);
        let u = dot(sub(c, self.a), ab) / dot(ab, ab);
        (0.0..=1.0).contains(&u)
    }

    /// Bounding box widened by `reach`.
    fn near(&self, p: Vec2, reach: f64) -> bool {
        (0..2).all(|k| {
            p[k] >= self.a[k].min(self.b[k]) - reach && p[k] <= self.a[k].max(self.b[k]) + reach
        })
    }
}

/// The plates of a case as the neighbour searches see them: a pair that a plate separates is no
/// pair (the fluid on its two sides does not interact through it).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Occluders {
    pub plates: Vec<Plate>,
    /// The kernel support: no pair reaches farther.
    pub reach: f64,
}

impl Occluders {
    /// Whether the pair p–q (q at its minimum image next to p) is cut by a plate: the plate
    /// separates them ([`Plate::separates`]; symmetric in p and q, so pairs stay pairs).
    #[inline]
    pub fn blocked(&self, p: Vec2, q: Vec2) -> bool {
        self.plates
            .iter()
            .any(|pl| pl.near(p, self.reach) && pl.separates(p, q))
    }

    /// Whether a point has a plate within reach (pairs from farther points are never cut).
    #[inline]
    pub fn near(&self, p: Vec2) -> bool {
        self.plates.iter().any(|pl| pl.near(p, self.reach))
    }
}

/// Distance from `p` to the segment ab.
fn segment_distance(a: Vec2, b: Vec2, p: Vec2) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let s = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = sub(p, [a[0] + s * ab[0], a[1] + s * ab[1]]);
    q[0].hypot(q[1])
}

/// Where segments ab and cd meet (for adjacent edges, anywhere but their shared vertex b = c or
/// a = d), if they do.
fn segments_meet(a: Vec2, b: Vec2, c: Vec2, d: Vec2, adjacent: bool) -> Option<Vec2> {
    let r = sub(b, a);
    let s = sub(d, c);
    let den = cross(r, s);
    let qp = sub(c, a);
    let scale = r[0].hypot(r[1]).max(s[0].hypot(s[1]));
    if den.abs() <= 1e-14 * scale * scale {
        // parallel: overlapping collinear segments meet
        if cross(qp, r).abs() > 1e-12 * scale * scale {
            return None;
        }
        let rr = dot(r, r);
        let (t0, t1) = (dot(qp, r) / rr, dot(sub(d, a), r) / rr);
        let (lo, hi) = (t0.min(t1), t0.max(t1));
        let overlap = hi.min(1.0) - lo.max(0.0);
        // adjacent collinear edges that only touch at the shared vertex are fine
        return (overlap > 1e-12).then_some(c);
    }
    let t = cross(qp, s) / den;
    let u = cross(qp, r) / den;
    let eps = 1e-12;
    if t < -eps || t > 1.0 + eps || u < -eps || u > 1.0 + eps {
        return None;
    }
    if adjacent {
        // the shared vertex is at t = 1, u = 0 (b = c) or t = 0, u = 1 (a = d)
        let at_shared = (t > 1.0 - 1e-9 && u < 1e-9) || (t < 1e-9 && u > 1.0 - 1e-9);
        if at_shared {
            return None;
        }
    }
    Some([a[0] + t * r[0], a[1] + t * r[1]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygons_are_checked_and_located() {
        // clockwise input is turned counter-clockwise
        let sq =
            Polygon::new(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]).unwrap();
        assert_eq!(sq.edges(), 4);
        assert!((sq.signed_area() - 1.0).abs() < 1e-15);
        assert!(sq.contains([0.5, 0.5]) && !sq.contains([1.5, 0.5]) && !sq.contains([0.5, -0.1]));
        assert!((sq.distance([0.5, 0.2]) - 0.2).abs() < 1e-15);
        assert!((sq.distance([2.0, 2.0]) - 2f64.sqrt()).abs() < 1e-15);
        // outward normals of a counter-clockwise square
        let n0 = sq.outward_normal(0);
        let (a, b) = sq.edge(0);
        let mid = [
            (a[0] + b[0]) / 2.0 + 1e-3 * n0[0],
            (a[1] + b[1]) / 2.0 + 1e-3 * n0[1],
        ];
        assert!(!sq.contains(mid));
        // a bow tie crosses itself; a line has no area; two points are too few
        let bow = Polygon::new(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]);
        assert!(
            matches!(bow, Err(PolygonError::SelfIntersecting(..))),
            "{bow:?}"
        );
        // (three points on a line fold back on themselves)
        assert!(Polygon::new(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_err());
        assert_eq!(
            Polygon::new(&[[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]]),
            Err(PolygonError::TooFew(2))
        );
        // a concave L is simple
        let l = Polygon::new(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ])
        .unwrap();
        assert!(l.contains([0.5, 1.5]) && !l.contains([1.5, 1.5]));
        // an edge folding back on the previous one is refused
        let fold = Polygon::new(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
        assert!(fold.is_err());
    }

    /// Thinning keeps the corners, drops points on a straight edge and the points of a finely
    /// digitised arc that lie within the tolerance of the chord, and keeps a polygon that would
    /// cross itself as it is.
    #[test]
    fn thinning_keeps_the_outline_within_its_tolerance() {
        let sq = Polygon::new(&[
            [0.0, 0.0],
            [0.5, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.0, 0.5 + 1e-6],
        ])
        .unwrap();
        let thin = sq.simplified(1e-3);
        assert_eq!(thin, Polygon::rectangle([0.0, 1.0], [0.0, 1.0]).unwrap());
        // a circle of radius 1 in 10 000 vertices: no chord of sagitta ≤ tol is longer than
        // √(8 tol), so at least π/√(2 tol) vertices remain (Douglas–Peucker splits at the
        // farthest point, not where it would be fewest: within twice that); every dropped one
        // is within tol
        let n = 10_000;
        let pts: Vec<Vec2> = (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                [t.cos(), t.sin()]
            })
            .collect();
        let circle = Polygon::new(&pts).unwrap();
        let tol = 1e-3;
        let c = circle.simplified(tol);
        let ideal = std::f64::consts::PI / (2.0 * tol).sqrt();
        assert!(
            (c.edges() as f64) < 2.0 * ideal && (c.edges() as f64) >= ideal.floor(),
            "{} vs {ideal}",
            c.edges()
        );
        assert!(pts.iter().all(|&p| c.distance(p) <= tol * (1.0 + 1e-9)));
        assert!((c.signed_area() - std::f64::consts::PI).abs() < 2.0 * tol * std::f64::consts::TAU);
        // a sharp tooth taller than the tolerance stays
        let tooth = Polygon::new(&[
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.51, 1.0],
            [0.5, 1.1],
            [0.49, 1.0],
            [0.0, 1.0],
        ])
        .unwrap();
        assert_eq!(tooth.simplified(1e-3).edges(), 7);
    }

    /// The sweep finds the crossing a plain double loop finds, and the same first pair.
    #[test]
    fn the_sweep_reports_the_first_crossing() {
        // a zig-zag whose last edge returns across the first
        let z = Polygon::new(&[[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [2.0, -1.0], [1.0, 1.0]]);
        assert!(
            matches!(z, Err(PolygonError::SelfIntersecting(0, 2, ..))),
            "{z:?}"
        );
        let spiral: Vec<Vec2> = (0..400)
            .map(|k| {
                let t = 0.05 * k as f64;
                [(1.0 + 0.01 * t) * t.cos(), (1.0 + 0.01 * t) * t.sin()]
            })
            .collect();
        // 20 radians wind round more than three times: the closing edge crosses the turns
        assert!(matches!(
            Polygon::new(&spiral),
            Err(PolygonError::SelfIntersecting(..))
        ));
    }

    /// A plate cuts the pairs across it and only those: not pairs beside it or beyond its ends.
    #[test]
    fn a_plate_cuts_the_pairs_across_it() {
        let pl = Plate::new([0.5, 0.0], [0.5, 0.6]);
        let occ = Occluders {
            plates: vec![pl],
            reach: 0.1,
        };
        assert!(occ.blocked([0.45, 0.3], [0.55, 0.3]));
        assert!(occ.blocked([0.55, 0.3], [0.45, 0.31]));
        assert!(!occ.blocked([0.45, 0.3], [0.48, 0.35]), "same side");
        assert!(!occ.blocked([0.45, 0.65], [0.55, 0.65]), "above its end");
        // one of the two beyond the end: the other sees it, and it the other (no gap, no
        // one-sided pair)
        assert!(!occ.blocked([0.45, 0.58], [0.55, 0.62]));
        assert!(!occ.blocked([0.55, 0.62], [0.45, 0.58]));
        assert!(!occ.blocked([0.2, 0.3], [0.29, 0.3]), "far from it");
        assert!(pl.shows(0, [0.45, 0.3]) && !pl.shows(0, [0.55, 0.3]));
        assert!(
            !pl.shows(0, [0.45, 0.61]),
            "beyond the end the fluid itself is seen"
        );
        // n = (−1, 0) for a plate going up: face 0 looks to the left
        assert!(pl.shows(0, [0.4, 0.1]) && pl.shows(1, [0.6, 0.1]));
        assert!((pl.distance([0.5, 0.7]) - 0.1).abs() < 1e-15);
    }

    #[test]
    fn a_segment_crosses_a_polygon_only_through_its_inside() {
        let sq = Polygon::rectangle([0.0, 1.0], [0.0, 1.0]).unwrap();
        let tol = 1e-9;
        // through, and with both ends outside
        assert!(sq.crossed_by([-1.0, 0.5], [2.0, 0.5], tol));
        // ending inside
        assert!(sq.crossed_by([-1.0, 0.5], [0.5, 0.5], tol));
        // along an edge (a gauge on the wall), touching a corner, wholly outside
        assert!(!sq.crossed_by([0.0, -1.0], [0.0, 2.0], tol));
        assert!(!sq.crossed_by([-1.0, 1.0], [1.0, 3.0], tol));
        assert!(!sq.crossed_by([2.0, 0.0], [2.0, 1.0], tol));
        // across the notch of a concave L: outside, though both ends are on its edges
        let l = Polygon::new(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ])
        .unwrap();
        assert!(!l.crossed_by([1.0, 1.5], [2.0, 1.5], tol));
        assert!(l.crossed_by([0.5, 1.5], [1.5, 0.5], tol));
    }
}
