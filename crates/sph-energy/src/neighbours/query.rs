//! Queries of a built cell list: the trimmed stencil rows around a point, the neighbours of a
//! point, and the half-stencil sweep of a row that visits every pair once.

use super::{CELLS_PER_SUPPORT, CellList};
use crate::domain::Domain;
use crate::particles::{DIM, Vec2};

impl CellList {
    /// Call `f(range, shift)` for each stencil row around `p` (split where a periodic axis
    /// wraps), trimmed to the points with |x_q - x_p| < sqrt(s² - Δz²) (Δz the distance from `p`
    /// to the row; the rows are sorted by x): ≈ 1.2 candidates per neighbour for uniform points
    /// instead of 1.73 for the whole 7 × 7 cells. `range` indexes the cell-ordered arrays, and
    /// `shift` is the periodic image offset to subtract from `p` (wrapped) so that
    /// `p - shift - q` is the minimum-image separation from any point q of the range. Every point
    /// closer than the support is in a range. Returns the wrapped `p`.
    #[inline]
    pub fn for_each_cell(&self, p: Vec2, mut f: impl FnMut(std::ops::Range<usize>, Vec2)) -> Vec2 {
        const K: isize = CELLS_PER_SUPPORT as isize;
        let pw = self.wrapped(p);
        // a point farther than the support from the grid along an open axis has no neighbour
        // (checked first: the cell lookup below divides)
        for a in 0..DIM {
            let lo = self.origin[a] - self.support;
            let hi = self.origin[a] + self.ncell[a] as f64 * self.cell_size[a] + self.support;
            let within = pw[a] >= lo && pw[a] <= hi;
            if !self.periodic[a] && !within {
                return pw;
            }
        }
        // the stencil's centre, unclamped along open axes (a point beyond the grid sees only the
        // cells within reach, or none)
        let mut c = [0isize; DIM];
        for a in 0..DIM {
            let f = (pw[a] - self.origin[a]) * self.inv_cell[a];
            let t = f as isize;
            let f = (if (t as f64) > f { t - 1 } else { t }) as f64; // floor, without libm
            let n = self.ncell[a] as isize;
            c[a] = if self.periodic[a] {
                (f.max(0.0) as isize).min(n - 1)
            } else if f < -(K as f64) - 1.0 || f > (n + K) as f64 {
                return pw;
            } else {
                f as isize
            };
        }
        let Some((runs, nruns)) = self.x_runs(c[0]) else {
            return pw;
        };
        let nz = self.ncell[1] as isize;
        let margin = 1e-9 * self.cell_size[1].max(self.cell_size[0]);
        for dz in -K..=K {
            let k = c[1] + dz;
            let (cz, sz) = if self.periodic[1] {
                if k < 0 {
                    ((k + nz) as usize, -self.period[1])
                } else if k >= nz {
                    ((k - nz) as usize, self.period[1])
                } else {
                    (k as usize, 0.0)
                }
            } else if k < 0 || k >= nz {
                continue;
            } else {
                (k as usize, 0.0)
            };
            // the row trimmed to the x interval that can hold a neighbour: |x_j - x_p| <
            // sqrt(s² - Δz²), Δz the distance from p to the row (unwrapped row index), with a
            // margin against round-off (a wider range only adds candidates the caller rejects)
            let row_lo = self.origin[1] + k as f64 * self.cell_size[1];
            let gap = (row_lo - pw[1]).max(pw[1] - (row_lo + self.cell_size[1]));
            let gap = (gap - margin).max(0.0);
            if gap >= self.support {
                continue;
            }
            let reach = (self.support2 - gap * gap).max(0.0).sqrt() + margin;
            let row = cz * self.ncell[0];
            for &(lo, hi, sx, _) in &runs[..nruns] {
                let (x0, x1) = (pw[0] - sx - reach, pw[0] - sx + reach);
                let mut start = self.cell_start[row + lo];
                let mut end = self.cell_start[row + hi + 1];
                while start < end && self.sorted_pos[start][0] <= x0 {
                    start += 1;
                }
                while end > start && self.sorted_pos[end - 1][0] >= x1 {
                    end -= 1;
                }
                if start < end {
                    f(start..end, [sx, sz]);
                }
            }
        }
        pw
    }

    /// The runs of cells [lo, hi] along x of a stencil centred on column `cx`, with their periodic
    /// shifts and a tag (-1: wrapped from the left, 0: no wrap, 1: wrapped from the right).
    #[inline]
    #[allow(clippy::type_complexity)]
    fn x_runs(&self, cx: isize) -> Option<([(usize, usize, f64, i8); 3], usize)> {
        const K: isize = CELLS_PER_SUPPORT as isize;
        let nx = self.ncell[0] as isize;
        let (x0, x1) = (cx - K, cx + K);
        let mut runs = [(0usize, 0usize, 0.0f64, 0i8); 3];
        let mut nruns = 0;
        if self.periodic[0] {
            let l = self.period[0];
            if x0 < 0 {
                runs[nruns] = ((x0 + nx) as usize, (nx - 1) as usize, -l, -1);
                nruns += 1;
            }
            runs[nruns] = (x0.max(0) as usize, x1.min(nx - 1) as usize, 0.0, 0);
            nruns += 1;
            if x1 >= nx {
                runs[nruns] = (0, (x1 - nx) as usize, l, 1);
                nruns += 1;
            }
        } else {
            if x1 < 0 || x0 > nx - 1 {
                return None;
            }
            runs[0] = (x0.max(0) as usize, x1.min(nx - 1) as usize, 0.0, 0);
            nruns = 1;
        }
        Some((runs, nruns))
    }

    /// Number of cell rows (along z).
    pub fn rows(&self) -> usize {
        self.ncell[1]
    }

    /// Cell-ordered index at which row `r` starts (`r = rows()` gives the length).
    pub fn row_start(&self, r: usize) -> usize {
        self.cell_start[r * self.ncell[0]]
    }

    /// Whether the rows wrap (z periodic).
    pub fn periodic_rows(&self) -> bool {
        self.periodic[1]
    }

    /// Call `f(j, r_pj, r²)` for every point j with |r_p - r_j|² < support² (minimum image), where
    /// r_pj = r_p - r_j. The point itself is included (r² = 0) if `p` is one of the points.
    #[inline]
    pub fn for_each_neighbour(&self, p: Vec2, mut f: impl FnMut(usize, Vec2, f64)) {
        let pw = self.wrapped(p);
        self.for_each_cell(p, |range, shift| {
            let (px, pz) = (pw[0] - shift[0], pw[1] - shift[1]);
            for k in range {
                let q = self.sorted_pos[k];
                let d = [px - q[0], pz - q[1]];
                let r2 = d[0] * d[0] + d[1] * d[1];
                if r2 < self.support2 {
                    f(self.order[k], d, r2);
                }
            }
        });
    }

    /// `p` wrapped into the box along the periodic axes.
    #[inline]
    pub fn wrapped(&self, p: Vec2) -> Vec2 {
        let mut pw = p;
        for (a, x) in pw.iter_mut().enumerate() {
            if self.periodic[a] {
                let l = self.period[a];
                // (no division for a point inside the period, the usual case)
                if !(*x >= self.origin[a] && *x < self.origin[a] + l) {
                    let t = (*x - self.origin[a]) / l;
                    if !(0.0..1.0).contains(&t) {
                        *x -= l * t.floor();
                    }
                }
            }
        }
        pw
    }
}

/// The half stencils of the points of one cell row, visited in row order (increasing x): the
/// rest of the own row after the point and the [`CELLS_PER_SUPPORT`] rows above it, each
/// trimmed to the points with |x_j - x_k| < sqrt(s² - Δz²) (s the support, Δz the distance from
/// the point up to the row's lower edge). Rows are sorted by x, so each trimmed row is one
/// contiguous range (split where a periodic x wraps); the sweep keeps each row's range and moves
/// it along as the points advance, a few steps per point, no search. The points are visited one
/// or two at a time ([`UpperSweep::visit`]: the union of two consecutive points' stencils); the
/// ranges hold ≈ 1.2 candidates per pair inside the support for one point of uniform points,
/// ≈ 1.35 per point for two (whole cells of the 7 × 3.5 half stencil: 1.73). Every unordered pair
/// of listed points closer than the support is visited exactly once when every row is swept
/// (tested, with the zero-distance self pair of a group's second point skipped).
pub struct UpperSweep<'a> {
    cells: &'a CellList,
    row: usize,
    /// Per stencil row: first point, number of points, z shift, lower edge (unwrapped).
    rows: [(usize, isize, f64, f64); CELLS_PER_SUPPORT + 1],
    nrows: usize,
    /// Per stencil row: the range [lo, hi) of virtual indices (a periodic row repeated to the
    /// left and right: index v ∈ [-m, 2m) is point v mod m shifted by ⌊v/m⌋ periods).
    lo: [isize; CELLS_PER_SUPPORT + 1],
    hi: [isize; CELLS_PER_SUPPORT + 1],
    margin: f64,
}

impl<'a> UpperSweep<'a> {
    /// The sweep of cell row `row` (`row < rows()`).
    pub fn new(cells: &'a CellList, row: usize) -> Self {
        let (nx, nz) = (cells.ncell[0], cells.ncell[1]);
        let mut rows = [(0usize, 0isize, 0.0, 0.0); CELLS_PER_SUPPORT + 1];
        let mut nrows = 0;
        for (dz, slot) in rows.iter_mut().enumerate() {
            let r = row + dz;
            let (cz, sz) = if r < nz {
                (r, 0.0)
            } else if cells.periodic[1] {
                (r - nz, cells.period[1])
            } else {
                break;
            };
            let (a, b) = (cells.cell_start[cz * nx], cells.cell_start[(cz + 1) * nx]);
            let edge = cells.origin[1] + r as f64 * cells.cell_size[1];
            *slot = (a, (b - a) as isize, sz, edge);
            nrows += 1;
        }
        Self {
            cells,
            row,
            rows,
            nrows,
            lo: [0; CELLS_PER_SUPPORT + 1],
            hi: [0; CELLS_PER_SUPPORT + 1],
            // against round-off in the cell edges: a wider range only adds candidates that the
            // exact test r² < s² rejects
            margin: 1e-9 * cells.cell_size[1].max(cells.cell_size[0]),
        }
    }

    /// The points of the row, in order.
    pub fn points(&self) -> std::ops::Range<usize> {
        let nx = self.cells.ncell[0];
        self.cells.cell_start[self.row * nx]..self.cells.cell_start[(self.row + 1) * nx]
    }

    /// Call `f(range, shift)` (like [`CellList::for_each_cell`]) for the half stencils of the
    /// points `k` and, with `two`, `k + 1` of the row (groups must be visited in order): ranges
    /// holding, for each of them, every point of its half stencil. The own row starts after
    /// `k`, so `k + 1` meets itself there (at zero distance, which the pair terms skip) and
    /// never `k`: each pair still comes once.
    #[inline]
    pub fn visit(&mut self, k: usize, two: bool, mut f: impl FnMut(std::ops::Range<usize>, Vec2)) {
        let cl = self.cells;
        let xs = &cl.sorted_pos;
        let (pa, pb) = (xs[k], xs[if two { k + 1 } else { k }]);
        // the group's reach: from the lower and the higher of its x, and from its higher z
        let (xa, xb, ztop) = (pa[0].min(pb[0]), pa[0].max(pb[0]), pa[1].max(pb[1]));
        let (s, s2, margin) = (cl.support, cl.support2, self.margin);
        let periodic = cl.periodic[0];
        let l = cl.period[0];
        for d in 0..self.nrows {
            let (rs, m, sz, edge) = self.rows[d];
            if m == 0 {
                continue;
            }
            let reach = if d == 0 {
                s
            } else {
                // distance from the group up to the row's lower edge
                let gap = (edge - ztop - margin).max(0.0);
                if gap >= s {
                    break;
                }
                (s2 - gap * gap).max(0.0).sqrt()
            } + margin;
            let (x0, x1) = (xa - reach, xb + reach);
            // x of virtual index v
            let xv = |v: isize| {
                let q = (v >= m) as isize - (v < 0) as isize;
                xs[rs + (v - q * m) as usize][0] + q as f64 * l
            };
            let (vmin, vmax) = if periodic { (-m, 2 * m) } else { (0, m) };
            // lo: the first v with x(v) > x0; hi: the first v with x(v) >= x1
            let (mut lo, mut hi) = (self.lo[d], self.hi[d]);
            while lo < vmax && xv(lo) <= x0 {
                lo += 1;
            }
            while lo > vmin && xv(lo - 1) > x0 {
                lo -= 1;
            }
            hi = hi.max(lo);
            while hi < vmax && xv(hi) < x1 {
                hi += 1;
            }
            while hi > lo && xv(hi - 1) >= x1 {
                hi -= 1;
            }
            self.lo[d] = lo;
            self.hi[d] = hi;
            if d == 0 {
                // the own row: only the points after k (and those reached across the right seam)
                lo = lo.max((k - rs) as isize + 1);
            }
            // the parts left of, inside and right of the row, with their periodic shifts
            for q in -1..=1isize {
                let (a, b) = (lo.max(q * m), hi.min((q + 1) * m));
                if a < b {
                    let base = rs as isize - q * m;
                    f((base + a) as usize..(base + b) as usize, [q as f64 * l, sz]);
                }
            }
        }
    }
}

/// Brute-force reference: every j with |r_p - r_j|² < support² (minimum image).
pub fn brute_force_neighbours(
    domain: &Domain,
    pos: &[Vec2],
    p: Vec2,
    support: f64,
) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    for (j, q) in pos.iter().enumerate() {
        let d = domain.min_image([p[0] - q[0], p[1] - q[1]]);
        let r2 = d[0] * d[0] + d[1] * d[1];
        if r2 < support * support {
            out.push((j, r2));
        }
    }
    out
}
