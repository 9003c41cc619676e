//! Queries of a built cell list: the trimmed stencil rows around a point, the neighbours of a
//! point, and the half-stencil sweep of a row that visits every pair once.

use super::{CELLS_PER_SUPPORT, CellList};
use crate::domain::Domain;
use crate::particles::DIM;

impl<const D: usize> CellList<D> {
    /// Call `f(range, shift)` for each stencil row around `p` (split where a periodic axis
    /// wraps), trimmed to the points with |x_q - x_p| < sqrt(s² - Δ²) (Δ the distance from `p`
    /// to the row across the other axes; the rows are sorted by x): in 2D ≈ 1.2 candidates per
    /// neighbour for uniform points instead of 1.73 for the whole 7 × 7 cells. `range` indexes the cell-ordered arrays, and
    /// `shift` is the periodic image offset to subtract from `p` (wrapped) so that
    /// `p - shift - q` is the minimum-image separation from any point q of the range. Every point
    /// closer than the support is in a range. Returns the wrapped `p`.
    #[inline]
    pub fn for_each_cell(
        &self,
        p: [f64; D],
        mut f: impl FnMut(std::ops::Range<usize>, [f64; D]),
    ) -> [f64; D] {
        const K: isize = CELLS_PER_SUPPORT as isize;
        let pw = self.wrapped(p);
        // a point farther than the support from the grid along an open axis has no neighbour
        // (checked first: the cell lookup below divides)
        for a in 0..D {
            let lo = self.origin[a] - self.support;
            let hi = self.origin[a] + self.ncell[a] as f64 * self.cell_size[a] + self.support;
            let within = pw[a] >= lo && pw[a] <= hi;
            if !self.periodic[a] && !within {
                return pw;
            }
        }
        // the stencil's centre, unclamped along open axes (a point beyond the grid sees only the
        // cells within reach, or none)
        let mut c = [0isize; D];
        for a in 0..D {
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
        let margin = 1e-9 * self.cell_size.iter().fold(0.0f64, |m, &s| m.max(s));
        // the stencil rows: every offset of the axes but x (the last axis slowest)
        let mut off = [-K; D];
        loop {
            // the row's cell index (wrapped), its periodic shift, and its squared distance from
            // the point (the unwrapped row, each axis' gap less a margin against round-off)
            if let Some((row, mut shift, gap2)) = self.stencil_row(&c, &off, &pw, margin) {
                // the row trimmed to the x interval that can hold a neighbour: |x_j - x_p| <
                // sqrt(s² - gap²) (a wider range only adds candidates the caller rejects)
                let row = row * self.ncell[0];
                // (an empty row, common in a list of wall particles, costs no square root)
                let mut reach = None;
                for &(lo, hi, sx, _) in &runs[..nruns] {
                    let mut start = self.cell_start[row + lo];
                    let mut end = self.cell_start[row + hi + 1];
                    if start == end {
                        continue;
                    }
                    let reach = *reach
                        .get_or_insert_with(|| (self.support2 - gap2).max(0.0).sqrt() + margin);
                    let (x0, x1) = (pw[0] - sx - reach, pw[0] - sx + reach);
                    while start < end && self.sorted_pos[start][0] <= x0 {
                        start += 1;
                    }
                    while end > start && self.sorted_pos[end - 1][0] >= x1 {
                        end -= 1;
                    }
                    if start < end {
                        shift[0] = sx;
                        f(start..end, shift);
                    }
                }
            }
            if !next_offset(&mut off) {
                break;
            }
        }
        pw
    }

    /// The stencil row at offset `off` (the axes but x) from the cell `c` of the wrapped point
    /// `pw`: its index, its periodic shift and its squared distance from the point (each axis'
    /// gap less `margin`); `None` where it lies beyond an open side or a support away.
    #[inline(always)]
    fn stencil_row(
        &self,
        c: &[isize; D],
        off: &[isize; D],
        pw: &[f64; D],
        margin: f64,
    ) -> Option<(usize, [f64; D], f64)> {
        let (mut row, mut shift, mut gap2) = (0usize, [0.0; D], 0.0);
        for a in (1..D).rev() {
            let (k, n) = (c[a] + off[a], self.ncell[a] as isize);
            let ca = if self.periodic[a] {
                if k < 0 {
                    shift[a] = -self.period[a];
                    k + n
                } else if k >= n {
                    shift[a] = self.period[a];
                    k - n
                } else {
                    k
                }
            } else if k < 0 || k >= n {
                return None;
            } else {
                k
            };
            let row_lo = self.origin[a] + k as f64 * self.cell_size[a];
            let gap = (row_lo - pw[a]).max(pw[a] - (row_lo + self.cell_size[a]));
            let gap = (gap - margin).max(0.0);
            if gap >= self.support {
                return None;
            }
            gap2 += gap * gap;
            row = row * self.ncell[a] + ca as usize;
        }
        Some((row, shift, gap2))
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

    /// Number of cell rows (the cells' count over every axis but x; in 2D the cells along z).
    pub fn rows(&self) -> usize {
        self.ncell[1..].iter().product()
    }

    /// Cell-ordered index at which row `r` starts (`r = rows()` gives the length).
    pub fn row_start(&self, r: usize) -> usize {
        self.cell_start[r * self.ncell[0]]
    }

    /// Whether the rows wrap (the slowest axis, z, periodic).
    pub fn periodic_rows(&self) -> bool {
        self.periodic[D - 1]
    }

    /// Call `f(j, r_pj, r²)` for every point j with |r_p - r_j|² < support² (minimum image), where
    /// r_pj = r_p - r_j. The point itself is included (r² = 0) if `p` is one of the points.
    #[inline]
    pub fn for_each_neighbour(&self, p: [f64; D], mut f: impl FnMut(usize, [f64; D], f64)) {
        self.for_each_sorted_neighbour(p, |k, d, r2| f(self.order[k], d, r2));
    }

    /// [`CellList::for_each_neighbour`] with j's position in the cell order
    /// ([`CellList::order`]`[k]` = j): for passes over data gathered in that order.
    #[inline]
    pub fn for_each_sorted_neighbour(&self, p: [f64; D], mut f: impl FnMut(usize, [f64; D], f64)) {
        let pw = self.wrapped(p);
        self.for_each_cell(p, |range, shift| {
            let ps: [f64; D] = std::array::from_fn(|a| pw[a] - shift[a]);
            for k in range {
                let q = self.sorted_pos[k];
                let d: [f64; D] = std::array::from_fn(|a| ps[a] - q[a]);
                let r2 = norm2(d);
                if r2 < self.support2 {
                    f(k, d, r2);
                }
            }
        });
    }

    /// `p` wrapped into the box along the periodic axes.
    #[inline]
    pub fn wrapped(&self, p: [f64; D]) -> [f64; D] {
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

/// The next stencil offset across the axes but x, each in −k … k with k = [`CELLS_PER_SUPPORT`]
/// (axis 1 fastest, the last axis slowest); false after the last.
#[inline(always)]
fn next_offset<const D: usize>(off: &mut [isize; D]) -> bool {
    const K: isize = CELLS_PER_SUPPORT as isize;
    for o in off.iter_mut().skip(1) {
        if *o < K {
            *o += 1;
            return true;
        }
        *o = -K;
    }
    false
}

/// |d|², summed from the first axis on (in 2D: d_x² + d_z², the pair loops' order).
#[inline]
pub fn norm2<const D: usize>(d: [f64; D]) -> f64 {
    let mut s = d[0] * d[0];
    for x in &d[1..] {
        s += x * x;
    }
    s
}

/// The most rows of a half stencil (D ≤ 3): the own row and ((2k+1)^(D−1) − 1)/2 others.
const MAX_HALF_ROWS: usize = ((2 * CELLS_PER_SUPPORT + 1).pow(2) - 1) / 2 + 1;

/// The half stencils of the points of one cell row, visited in row order (increasing x): the
/// rest of the own row after the point and the rows "above" it (in 2D the [`CELLS_PER_SUPPORT`]
/// rows above; in 3D the rows whose offset across (y, z) is lexicographically positive, z
/// first: half of the others), each trimmed to the points with |x_j - x_k| < sqrt(s² - Δ²) (s
/// the support, Δ the distance from the point to the row across the other axes). Rows are sorted
/// by x, so each trimmed row is one contiguous range (split where a periodic x wraps); the sweep
/// keeps each row's range and moves it along as the points advance, a few steps per point, no
/// search. The points are visited one or two at a time ([`UpperSweep::visit`]: the union of two
/// consecutive points' stencils); in 2D the ranges hold ≈ 1.2 candidates per pair inside the
/// support for one point of uniform points, ≈ 1.35 per point for two (whole cells of the 7 × 3.5
/// half stencil: 1.73). Every unordered pair of listed points closer than the support is visited
/// exactly once when every row is swept (tested in 2D and 3D, with the zero-distance self pair
/// of a group's second point skipped).
pub struct UpperSweep<'a, const D: usize = DIM> {
    cells: &'a CellList<D>,
    row: usize,
    /// Per stencil row: first point, number of points, its offset across the other axes, and
    /// its periodic shift.
    rows: [HalfRow<D>; MAX_HALF_ROWS],
    nrows: usize,
    /// Per stencil row: the range [lo, hi) of virtual indices (a periodic row repeated to the
    /// left and right: index v ∈ [-m, 2m) is point v mod m shifted by ⌊v/m⌋ periods).
    lo: [isize; MAX_HALF_ROWS],
    hi: [isize; MAX_HALF_ROWS],
    margin: f64,
}

/// A row of a half stencil: where its points start, how many, its offset (in cells, across the
/// axes but x), its periodic shift, and the lower edges of its cell (unwrapped) on those axes.
#[derive(Debug, Clone, Copy)]
struct HalfRow<const D: usize> {
    start: usize,
    len: isize,
    off: [isize; D],
    shift: [f64; D],
    edge: [f64; D],
}

impl<const D: usize> HalfRow<D> {
    const EMPTY: Self = Self {
        start: 0,
        len: 0,
        off: [0; D],
        shift: [0.0; D],
        edge: [0.0; D],
    };
}

impl<const D: usize> HalfRow<D> {
    /// The row at offset `off` from the row of cell coordinates `own` (the axes but x), or
    /// `None` beyond an open side.
    fn at(cells: &CellList<D>, own: &[isize; D], off: [isize; D]) -> Option<Self> {
        let mut slot = HalfRow {
            off,
            ..HalfRow::EMPTY
        };
        let mut cell_row = 0usize;
        for a in (1..D).rev() {
            let (k, n) = (own[a] + off[a], cells.ncell[a] as isize);
            let ca = if k >= 0 && k < n {
                k
            } else if cells.periodic[a] {
                slot.shift[a] = if k < 0 {
                    -cells.period[a]
                } else {
                    cells.period[a]
                };
                k.rem_euclid(n)
            } else {
                return None;
            };
            slot.edge[a] = cells.origin[a] + k as f64 * cells.cell_size[a];
            cell_row = cell_row * cells.ncell[a] + ca as usize;
        }
        let nx = cells.ncell[0];
        let (a, b) = (
            cells.cell_start[cell_row * nx],
            cells.cell_start[(cell_row + 1) * nx],
        );
        slot.start = a;
        slot.len = (b - a) as isize;
        Some(slot)
    }
}

impl<'a, const D: usize> UpperSweep<'a, D> {
    /// The sweep of cell row `row` (`row < rows()`).
    pub fn new(cells: &'a CellList<D>, row: usize) -> Self {
        assert!(D <= 3, "the half stencil holds up to three dimensions");
        const K: isize = CELLS_PER_SUPPORT as isize;
        // the row's own coordinates across the axes but x
        let mut own = [0isize; D];
        let mut r = row;
        for a in 1..D {
            own[a] = (r % cells.ncell[a]) as isize;
            r /= cells.ncell[a];
        }
        let mut rows = [HalfRow::EMPTY; MAX_HALF_ROWS];
        let mut nrows = 0;
        // the offsets of the half stencil, in the order of the rows' indices: the own row,
        // then those whose last non-zero offset (z first) is positive
        let mut off = [-K; D];
        off[0] = 0;
        loop {
            let upper = match (1..D).rev().find(|&a| off[a] != 0) {
                None => true,
                Some(a) => off[a] > 0,
            };
            if let Some(slot) = upper.then(|| HalfRow::at(cells, &own, off)).flatten() {
                rows[nrows] = slot;
                nrows += 1;
            }
            if !next_offset(&mut off) {
                break;
            }
        }
        // the own row first (the 2D sweep's order: the own row, then the rows above)
        let own_at = rows[..nrows].iter().position(|h| h.off == [0; D]);
        if let Some(i) = own_at {
            rows[..=i].rotate_right(1);
        }
        Self {
            cells,
            row,
            rows,
            nrows,
            lo: [0; MAX_HALF_ROWS],
            hi: [0; MAX_HALF_ROWS],
            // against round-off in the cell edges: a wider range only adds candidates that the
            // exact test r² < s² rejects
            margin: 1e-9 * cells.cell_size.iter().fold(0.0f64, |m, &s| m.max(s)),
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
    pub fn visit(
        &mut self,
        k: usize,
        two: bool,
        mut f: impl FnMut(std::ops::Range<usize>, [f64; D]),
    ) {
        let cl = self.cells;
        let xs = &cl.sorted_pos;
        let (pa, pb) = (xs[k], xs[if two { k + 1 } else { k }]);
        // the group's reach: from the lower and the higher of its x, and from its extent across
        // the other axes
        let (xa, xb) = (pa[0].min(pb[0]), pa[0].max(pb[0]));
        let (s, s2, margin) = (cl.support, cl.support2, self.margin);
        let periodic = cl.periodic[0];
        let l = cl.period[0];
        for d in 0..self.nrows {
            let half = &self.rows[d];
            let (rs, m) = (half.start, half.len);
            if m == 0 {
                continue;
            }
            let reach = if d == 0 {
                s
            } else {
                // distance from the group to the row's cell across the other axes
                let (mut gap2, mut far) = (0.0, false);
                for a in 1..D {
                    let (off, edge) = (half.off[a], half.edge[a]);
                    let gap = if off > 0 {
                        (edge - pa[a].max(pb[a]) - margin).max(0.0)
                    } else if off < 0 {
                        (pa[a].min(pb[a]) - (edge + cl.cell_size[a]) - margin).max(0.0)
                    } else {
                        0.0
                    };
                    far |= gap >= s;
                    gap2 += gap * gap;
                }
                if far {
                    continue;
                }
                (s2 - gap2).max(0.0).sqrt()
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
                    let mut shift = half.shift;
                    shift[0] = q as f64 * l;
                    f((base + a) as usize..(base + b) as usize, shift);
                }
            }
        }
    }
}

/// Brute-force reference: every j with |r_p - r_j|² < support² (minimum image).
pub fn brute_force_neighbours<const D: usize>(
    domain: &Domain<D>,
    pos: &[[f64; D]],
    p: [f64; D],
    support: f64,
) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    for (j, q) in pos.iter().enumerate() {
        let d = domain.min_image(std::array::from_fn(|a| p[a] - q[a]));
        let r2 = norm2(d);
        if r2 < support * support {
            out.push((j, r2));
        }
    }
    out
}
