//! Cell-linked list for fixed-radius neighbour search, with periodic minimum image along periodic
//! axes. Cells are 1/[`CELLS_PER_SUPPORT`] of the kernel support, so that the scanned stencil
//! ((2k+1)² cells of size 2h/k) holds fewer candidates than 3 × 3 cells of size 2h; the cells of a
//! stencil row are contiguous in cell order and are scanned as one range.
//!
//! Points are bucketed by a stable counting sort and sorted by x within each cell (stably), so
//! every cell row is sorted by x and the order in which neighbours are visited is a function of
//! the input order alone: sums over neighbours are bitwise reproducible for any thread count.

use crate::boundary::Domain;
use crate::parallel;
use crate::particles::{DIM, Vec2};
use thiserror::Error;

/// Why a neighbour structure could not be built.
#[derive(Debug, Error, PartialEq)]
pub enum NeighbourError {
    #[error("point {index} has a non-finite position ({x}, {z})")]
    NonFinite { index: usize, x: f64, z: f64 },
    #[error(
        "periodic axis {axis} of length {length} holds fewer than 3 cells of the kernel support \
         {support}: make the box at least 3 supports long"
    )]
    PeriodTooShort {
        axis: usize,
        length: f64,
        support: f64,
    },
    #[error(
        "the particles span {span} along axis {axis}, {cells} cells of the kernel support: \
         particles have escaped the domain"
    )]
    TooManyCells {
        axis: usize,
        span: f64,
        cells: usize,
    },
}

/// A cell-linked list over a set of points.
#[derive(Debug, Default, Clone)]
pub struct CellList {
    support2: f64,
    support: f64,
    origin: Vec2,
    cell_size: Vec2,
    /// 1 / cell_size: cells are found by a multiplication instead of a division per axis and
    /// point (the pass that wraps the points and finds their cells was 39 % of a build in a
    /// profile; the wall-time gain was within the noise); a point within round-off of a cell edge
    /// may land in either cell, which the sweeps' margin covers.
    inv_cell: Vec2,
    ncell: [usize; DIM],
    periodic: [bool; DIM],
    period: Vec2,
    /// Start of each cell in `order`; length ncell_x * ncell_z + 1.
    cell_start: Vec<usize>,
    /// Point indices sorted by cell (stable).
    order: Vec<usize>,
    /// Positions in cell order, minimum-image ready (wrapped along periodic axes).
    sorted_pos: Vec<Vec2>,
    cell_of: Vec<usize>,
    /// Fill pointers of the counting sort (kept to avoid an allocation per build).
    fill: Vec<usize>,
    /// Wrapped positions in input order (scratch of the build).
    wrapped_input: Vec<Vec2>,
    /// Position of each point in cell order: `order[rank[i]] = i`.
    rank: Vec<usize>,
    /// Per part of a build's first pass: the first non-finite index, and the bounding box.
    #[allow(clippy::type_complexity)]
    part_bounds: Vec<(Option<usize>, Vec2, Vec2)>,
}

const MAX_CELLS_PER_AXIS: usize = 1 << 20;

/// From this many points (and more than one thread) the scatter into cell order, the x sort of
/// the rows and the ranks run in one part per thread.
const SPLIT_SCATTER_MIN: usize = 4096;

/// From this many points in a part of the rows, its x sort is split again in two halves
/// (`rayon::join`).
const BUILD_PARALLEL_MIN: usize = 131_072;

/// The cell grid of a build (a copy for the parallel passes).
#[derive(Debug, Clone, Copy)]
struct Grid {
    origin: Vec2,
    inv_cell: Vec2,
    ncell: [usize; DIM],
}

impl Grid {
    #[inline]
    fn coords(&self, p: Vec2) -> [usize; DIM] {
        let mut c = [0usize; DIM];
        for a in 0..DIM {
            // truncation is the floor for f > 0 (and avoids a libm call)
            let f = (p[a] - self.origin[a]) * self.inv_cell[a];
            c[a] = if f <= 0.0 {
                0
            } else {
                (f as usize).min(self.ncell[a] - 1)
            };
        }
        c
    }

    #[inline]
    fn index(&self, c: [usize; DIM]) -> usize {
        c[1] * self.ncell[0] + c[0]
    }
}

/// Sort the points of each cell of the cell rows `rows` by x (stable insertion sort), `pos` and
/// `order` being the cell-ordered data from index `base`; halves of the rows in parallel.
fn sort_rows(
    cell_start: &[usize],
    ncx: usize,
    rows: std::ops::Range<usize>,
    base: usize,
    pos: &mut [Vec2],
    order: &mut [usize],
) {
    if rows.len() >= 8 && pos.len() >= BUILD_PARALLEL_MIN {
        let mid = rows.start + rows.len() / 2;
        let split = cell_start[mid * ncx] - base;
        let (p0, p1) = pos.split_at_mut(split);
        let (o0, o1) = order.split_at_mut(split);
        rayon::join(
            || sort_rows(cell_start, ncx, rows.start..mid, base, p0, o0),
            || sort_rows(cell_start, ncx, mid..rows.end, base + split, p1, o1),
        );
        return;
    }
    for c in rows.start * ncx..rows.end * ncx {
        let (a, b) = (cell_start[c] - base, cell_start[c + 1] - base);
        for k in a + 1..b {
            let mut m = k;
            while m > a && pos[m - 1][0] > pos[m][0] {
                pos.swap(m - 1, m);
                order.swap(m - 1, m);
                m -= 1;
            }
        }
    }
}

/// Cells per kernel support along each axis (k): the stencil is (2k+1)² cells. Measured on the
/// standing wave at H/Δx = 100, one thread (docs/performance.md): k = 1, 2, 3, 4 gave 4.7e7,
/// 5.15e7, 5.5e7, 5.4e7 pairs/s (the stencil covers 9, 6.25, 5.4, 5.1 (2h)²).
pub const CELLS_PER_SUPPORT: usize = 3;

impl CellList {
    /// Build (or rebuild, reusing storage) the list for `pos` with search radius `support`.
    pub fn build(
        &mut self,
        pos: &[Vec2],
        domain: &Domain,
        support: f64,
    ) -> Result<(), NeighbourError> {
        self.support2 = support * support;
        self.support = support;
        // finite check and bounding box, in chunks run on the threads (see `parallel`; min and
        // max are exact, and the first bad index is the smallest: the same for any thread count)
        let ch = parallel::chunk_len(pos.len());
        self.part_bounds.clear();
        self.part_bounds.resize(
            pos.len().div_ceil(ch),
            (None, [f64::INFINITY; DIM], [f64::NEG_INFINITY; DIM]),
        );
        let items: Vec<_> = self
            .part_bounds
            .iter_mut()
            .zip(pos.chunks(ch))
            .enumerate()
            .collect();
        parallel::for_each_balanced(
            items,
            |(_, (_, p))| p.len(),
            |(b, (out, chunk))| {
                // without a branch per point (the loop vectorises): finiteness and-ed, the
                // bounds by comparison (exact for finite points), the first bad index looked
                // up only when there is one
                let (mut lo, mut hi) = (out.1, out.2);
                let mut finite = true;
                for p in chunk {
                    finite &= p[0].is_finite() & p[1].is_finite();
                    for a in 0..DIM {
                        lo[a] = if p[a] < lo[a] { p[a] } else { lo[a] };
                        hi[a] = if p[a] > hi[a] { p[a] } else { hi[a] };
                    }
                }
                if finite {
                    (out.1, out.2) = (lo, hi);
                } else {
                    out.0 = chunk
                        .iter()
                        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
                        .map(|t| b * ch + t);
                }
            },
        );
        let (bad, lo, hi) = self.part_bounds.iter().fold(
            (None, [f64::INFINITY; DIM], [f64::NEG_INFINITY; DIM]),
            |x, y| {
                let bad = x.0.or(y.0);
                let lo = [x.1[0].min(y.1[0]), x.1[1].min(y.1[1])];
                let hi = [x.2[0].max(y.2[0]), x.2[1].max(y.2[1])];
                (bad, lo, hi)
            },
        );
        if let Some(i) = bad {
            return Err(NeighbourError::NonFinite {
                index: i,
                x: pos[i][0],
                z: pos[i][1],
            });
        }
        for a in 0..DIM {
            self.periodic[a] = domain.periodic(a);
            if self.periodic[a] {
                let l = domain.length(a);
                let n = (CELLS_PER_SUPPORT as f64 * l / support).floor() as usize;
                if l < 3.0 * support {
                    return Err(NeighbourError::PeriodTooShort {
                        axis: a,
                        length: l,
                        support,
                    });
                }
                self.origin[a] = domain.lo[a];
                self.period[a] = l;
                self.ncell[a] = n;
                self.cell_size[a] = l / n as f64;
            } else {
                let span = if pos.is_empty() { 0.0 } else { hi[a] - lo[a] };
                let cell = support / CELLS_PER_SUPPORT as f64;
                let n = (span / cell).floor() as usize + 1;
                if n > MAX_CELLS_PER_AXIS {
                    return Err(NeighbourError::TooManyCells {
                        axis: a,
                        span,
                        cells: n,
                    });
                }
                self.origin[a] = if pos.is_empty() { 0.0 } else { lo[a] };
                self.period[a] = 0.0;
                self.ncell[a] = n;
                self.cell_size[a] = cell;
            }
        }
        self.inv_cell = [1.0 / self.cell_size[0], 1.0 / self.cell_size[1]];
        let ncells = self.ncell[0] * self.ncell[1];
        if ncells > 64 * pos.len() + 4096 {
            let a = if self.ncell[0] > self.ncell[1] { 0 } else { 1 };
            return Err(NeighbourError::TooManyCells {
                axis: a,
                span: hi[a] - lo[a],
                cells: self.ncell[a],
            });
        }
        let n = pos.len();
        self.cell_start.clear();
        self.cell_start.resize(ncells + 1, 0);
        self.cell_of.resize(n, 0);
        self.sorted_pos.resize(n, [0.0; DIM]);
        self.wrapped_input.resize(n, [0.0; DIM]);
        // the wrapped positions and cells in input order, in chunks run on the threads
        let grid = self.grid();
        let items: Vec<_> = self
            .wrapped_input
            .chunks_mut(ch)
            .zip(self.cell_of.chunks_mut(ch))
            .zip(pos.chunks(ch))
            .collect();
        parallel::for_each_balanced(
            items,
            |(_, p)| p.len(),
            |((w, c), p)| {
                for t in 0..p.len() {
                    w[t] = domain.wrap(p[t]);
                    c[t] = grid.index(grid.coords(w[t]));
                }
            },
        );
        // counting sort by cell (serial: a few operations per point)
        for &c in &self.cell_of {
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start[..ncells]);
        self.rank.clear();
        self.rank.resize(n, 0);
        let (ncx, nrows) = (self.ncell[0], self.ncell[1]);
        let parts = parallel::threads();
        if parts == 1 || n < SPLIT_SCATTER_MIN || nrows < 2 * parts {
            for (i, &c) in self.cell_of.iter().enumerate() {
                let k = self.fill[c];
                self.order[k] = i;
                self.sorted_pos[k] = self.wrapped_input[i];
                self.fill[c] += 1;
            }
            // Within each cell, sort by x (stable insertion sort: a cell holds a few points).
            // Cells of a row are in column order and the column is monotone in x, so every cell
            // row is then sorted by x: the points of a row within an x interval are one
            // contiguous range, which [`UpperSweep`] trims to the part of the row inside the
            // support.
            sort_rows(
                &self.cell_start,
                ncx,
                0..nrows,
                0,
                &mut self.sorted_pos,
                &mut self.order,
            );
            for (k, &i) in self.order.iter().enumerate() {
                self.rank[i] = k;
            }
            return Ok(());
        }
        // The same in parallel, the same result: one part of the cell rows per thread (cut by
        // points), each scanning all points in input order for those of its cells (so each
        // cell keeps the input order, as above) into its own part of the cell order, then
        // sorting its rows; then one part of the ranks per thread, each scanning the order.
        let cs = &self.cell_start;
        let mut row_cuts = vec![0usize; parts + 1];
        for (t, cut) in row_cuts.iter_mut().enumerate().skip(1) {
            let target = t * n / parts;
            // the first row whose start reaches the target share of the points
            *cut = (0..=nrows)
                .find(|&r| cs[r * ncx] >= target)
                .unwrap_or(nrows);
        }
        row_cuts[parts] = nrows;
        let mut items = Vec::with_capacity(parts);
        {
            let (mut order, mut spos, mut fill) = (
                &mut self.order[..],
                &mut self.sorted_pos[..],
                &mut self.fill[..],
            );
            for t in 0..parts {
                let (r0, r1) = (row_cuts[t], row_cuts[t + 1]);
                let len = cs[r1 * ncx] - cs[r0 * ncx];
                let (o, rest) = std::mem::take(&mut order).split_at_mut(len);
                order = rest;
                let (p, rest) = std::mem::take(&mut spos).split_at_mut(len);
                spos = rest;
                let (f, rest) = std::mem::take(&mut fill).split_at_mut((r1 - r0) * ncx);
                fill = rest;
                items.push((r0..r1, o, p, f));
            }
        }
        let (cell_of, wrapped) = (&self.cell_of, &self.wrapped_input);
        parallel::for_each_balanced(
            items,
            |(_, o, _, _)| o.len(),
            |(rows, o, p, f)| {
                let (c0, c1) = (rows.start * ncx, rows.end * ncx);
                let base = cs[c0];
                for (i, &c) in cell_of.iter().enumerate() {
                    if c >= c0 && c < c1 {
                        let k = f[c - c0];
                        o[k - base] = i;
                        p[k - base] = wrapped[i];
                        f[c - c0] += 1;
                    }
                }
                sort_rows(cs, ncx, rows, base, p, o);
            },
        );
        let order = &self.order;
        let items: Vec<_> = parallel::split_mut(&mut self.rank, parts)
            .zip(parallel::part_ranges(n, parts))
            .collect();
        parallel::for_each_balanced(
            items,
            |(r, _)| r.len(),
            |(r, range)| {
                for (k, &i) in order.iter().enumerate() {
                    if range.contains(&i) {
                        r[i - range.start] = k;
                    }
                }
            },
        );
        Ok(())
    }

    /// The cell (column, row) of a point of the box.
    pub fn cell_coords(&self, p: Vec2) -> [usize; DIM] {
        self.grid().coords(p)
    }

    fn grid(&self) -> Grid {
        Grid {
            origin: self.origin,
            inv_cell: self.inv_cell,
            ncell: self.ncell,
        }
    }

    /// Number of points in the structure.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Point indices in cell order (stable counting sort of the input order, then sorted by x
    /// within each cell).
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// The position of each point in cell order (the inverse of [`CellList::order`]).
    pub fn rank(&self) -> &[usize] {
        &self.rank
    }

    /// Positions in cell order, wrapped into the box along periodic axes.
    pub fn sorted_positions(&self) -> &[Vec2] {
        &self.sorted_pos
    }

    /// Squared search radius.
    pub fn support2(&self) -> f64 {
        self.support2
    }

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
/// it along as the points advance, a few steps per point, no search. The ranges hold ≈ 1.2
/// candidates per pair inside the support for uniform points (whole cells of the 7 × 3.5 half
/// stencil: 1.73). Every unordered pair of listed points closer than the support is visited
/// exactly once when every row is swept (tested).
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

    /// Call `f(range, shift)` (like [`CellList::for_each_cell`]) for the half stencil of point
    /// `k` of the row; the points must be visited in order.
    #[inline]
    pub fn visit(&mut self, k: usize, mut f: impl FnMut(std::ops::Range<usize>, Vec2)) {
        let cl = self.cells;
        let xs = &cl.sorted_pos;
        let p = xs[k];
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
                // distance from the point up to the row's lower edge
                let gap = (edge - p[1] - margin).max(0.0);
                if gap >= s {
                    break;
                }
                (s2 - gap * gap).max(0.0).sqrt()
            } + margin;
            let (x0, x1) = (p[0] - reach, p[0] + reach);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::Side;
    use crate::test_util::lcg;

    fn check(domain: &Domain, pos: &[Vec2], support: f64) {
        let mut cl = CellList::default();
        cl.build(pos, domain, support).unwrap();
        for (i, &p) in pos.iter().enumerate() {
            let mut got = Vec::new();
            cl.for_each_neighbour(p, |j, d, r2| {
                assert!((d[0] * d[0] + d[1] * d[1] - r2).abs() <= 1e-15 * r2.max(1e-300));
                got.push(j)
            });
            got.sort_unstable();
            let mut want: Vec<usize> = brute_force_neighbours(domain, pos, p, support)
                .into_iter()
                .map(|(j, _)| j)
                .collect();
            want.sort_unstable();
            assert_eq!(got, want, "particle {i} at {p:?}");
        }
    }

    #[test]
    fn random_points_periodic_and_walls_match_brute_force() {
        let mut s = 7u64;
        let domain = Domain {
            lo: [0.0, -1.0],
            hi: [1.0, 0.0],
            sides: [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
        };
        // include points outside [lo, hi] in z (ghosts, splashes) and unwrapped in x
        let pos: Vec<Vec2> = (0..1500)
            .map(|_| [3.0 * lcg(&mut s) - 1.0, 1.4 * lcg(&mut s) - 1.2])
            .collect();
        check(&domain, &pos, 0.13);
        let doubly = Domain {
            lo: [0.0, 0.0],
            hi: [1.0, 0.7],
            sides: [[Side::Periodic; 2], [Side::Periodic; 2]],
        };
        check(&doubly, &pos, 0.2);
    }

    /// The sweep visits every unordered pair within the support exactly once, with the
    /// minimum-image separation, for periodic, walled and doubly periodic boxes.
    #[test]
    fn upper_sweep_visits_each_pair_once() {
        let mut s = 5u64;
        let pos: Vec<Vec2> = (0..1200)
            .map(|_| [lcg(&mut s), 0.7 * lcg(&mut s)])
            .collect();
        for sides in [
            [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
            [[Side::Periodic; 2], [Side::Periodic; 2]],
            [[Side::NoSlip, Side::NoSlip], [Side::NoSlip, Side::Open]],
        ] {
            let domain = Domain {
                lo: [0.0, 0.0],
                hi: [1.0, 0.7],
                sides,
            };
            let support = 0.11;
            let mut cl = CellList::default();
            cl.build(&pos, &domain, support).unwrap();
            for (k, w) in cl.sorted_positions().windows(2).enumerate() {
                let same_row = cl.cell_coords(w[0])[1] == cl.cell_coords(w[1])[1];
                assert!(
                    !same_row || w[0][0] <= w[1][0],
                    "row not sorted by x at {k}"
                );
            }
            let mut seen = std::collections::BTreeMap::new();
            let mut candidates = 0usize;
            for row in 0..cl.rows() {
                let mut sweep = UpperSweep::new(&cl, row);
                for k in sweep.points() {
                    let p = cl.sorted_positions()[k];
                    sweep.visit(k, |range, shift| {
                        candidates += range.len();
                        for j in range {
                            let q = cl.sorted_positions()[j];
                            let d = [p[0] - shift[0] - q[0], p[1] - shift[1] - q[1]];
                            let r2 = d[0] * d[0] + d[1] * d[1];
                            if r2 < support * support {
                                let (a, b) = (cl.order()[k], cl.order()[j]);
                                let key = (a.min(b), a.max(b));
                                *seen.entry(key).or_insert(0) += 1;
                                let m = domain
                                    .min_image([pos[a][0] - pos[b][0], pos[a][1] - pos[b][1]]);
                                assert!((m[0] * m[0] + m[1] * m[1] - r2).abs() < 1e-14);
                            }
                        }
                    });
                }
            }
            let mut want = 0;
            for a in 0..pos.len() {
                for (b, _) in brute_force_neighbours(&domain, &pos, pos[a], support) {
                    if b > a {
                        want += 1;
                        assert_eq!(seen.get(&(a, b)), Some(&1), "pair ({a}, {b}) in {sides:?}");
                    }
                }
            }
            assert_eq!(seen.len(), want);
            // the trimmed rows hold ≈ 1.2 candidates per pair for uniform points (whole cells of
            // the 7 × 3.5 half stencil would hold 1.73)
            let per_pair = candidates as f64 / want as f64;
            assert!(
                (1.0..1.35).contains(&per_pair),
                "{per_pair} candidates per pair"
            );
        }
    }

    /// Query points that are not in the list (as fluid particles querying the ghost list), inside
    /// and far outside its grid: the same neighbours as brute force.
    #[test]
    fn query_points_off_the_grid_match_brute_force() {
        let mut s = 11u64;
        for sides in [
            [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
            [[Side::NoSlip, Side::NoSlip], [Side::NoSlip, Side::Open]],
        ] {
            let domain = Domain {
                lo: [0.0, -1.0],
                hi: [1.0, 0.5],
                sides,
            };
            // a thin layer of points below z = -1 (ghost-like)
            let pts: Vec<Vec2> = (0..400)
                .map(|_| [1.2 * lcg(&mut s) - 0.1, -1.0 - 0.15 * lcg(&mut s)])
                .collect();
            let mut cl = CellList::default();
            cl.build(&pts, &domain, 0.13).unwrap();
            for _ in 0..2000 {
                let q = [1.6 * lcg(&mut s) - 0.3, 2.0 * lcg(&mut s) - 1.5];
                let mut got = Vec::new();
                cl.for_each_neighbour(q, |j, _, _| got.push(j));
                got.sort_unstable();
                let mut want: Vec<usize> = brute_force_neighbours(&domain, &pts, q, 0.13)
                    .into_iter()
                    .map(|(j, _)| j)
                    .collect();
                want.sort_unstable();
                assert_eq!(got, want, "query {q:?}");
            }
        }
    }

    /// The build's parallel scatter, row sort and ranks (2 and 3 threads, a few thousand points,
    /// with duplicate x inside cells) give exactly the one-thread order.
    #[test]
    fn split_scatter_gives_the_one_thread_order() {
        let mut s = 7u64;
        let domain = Domain {
            lo: [0.0, 0.0],
            hi: [1.0, 1.0],
            sides: [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
        };
        for n in [SPLIT_SCATTER_MIN, 3 * SPLIT_SCATTER_MIN + 17] {
            // x on a coarse grid, so that points of one cell share their x (the order among
            // them is the input order)
            let pos: Vec<Vec2> = (0..n)
                .map(|_| [(64.0 * lcg(&mut s)).floor() / 64.0, 1.2 * lcg(&mut s) - 0.1])
                .collect();
            let one = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap();
            let mut want = CellList::default();
            one.install(|| want.build(&pos, &domain, 0.05)).unwrap();
            for t in [2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .unwrap();
                let mut got = CellList::default();
                pool.install(|| got.build(&pos, &domain, 0.05)).unwrap();
                assert_eq!(got.order(), want.order(), "{n} points, {t} threads");
                assert_eq!(got.rank(), want.rank());
                assert_eq!(got.sorted_positions(), want.sorted_positions());
                assert_eq!(got.cell_start, want.cell_start);
            }
        }
    }

    /// Pairs at 0.9999, 1.0 and 1.0001 × the support, in the bulk and across the periodic seam.
    #[test]
    fn pairs_at_the_support_edge_and_across_the_seam() {
        let domain = Domain {
            lo: [0.0, 0.0],
            hi: [4.0, 4.0],
            sides: [[Side::Periodic; 2], [Side::Open; 2]],
        };
        let support = 0.5; // exactly representable, so 1.0 × support is exactly on the edge
        for (factor, inside) in [(0.9999, true), (1.0, false), (1.0001, false)] {
            let d = factor * support;
            // bulk pair along x, bulk pair along z, seam pair (x = 0.1 and x = 4 - (d - 0.1))
            let pos = vec![
                [1.0, 1.0],
                [1.0 + d, 1.0],
                [2.0, 2.0],
                [2.0, 2.0 + d],
                [0.125, 3.0],
                [4.0 - (d - 0.125), 3.0],
            ];
            let mut cl = CellList::default();
            cl.build(&pos, &domain, support).unwrap();
            for (a, b) in [(0usize, 1usize), (2, 3), (4, 5)] {
                let mut found = false;
                cl.for_each_neighbour(pos[a], |j, _, _| found |= j == b);
                assert_eq!(found, inside, "factor {factor}, pair ({a},{b})");
                let bf = brute_force_neighbours(&domain, &pos, pos[a], support)
                    .iter()
                    .any(|&(j, _)| j == b);
                assert_eq!(bf, inside, "brute force, factor {factor}, pair ({a},{b})");
            }
            check(&domain, &pos, support);
        }
    }

    /// A build large enough for the parallel passes (several chunks, rows sorted in parallel
    /// halves) is a consistent structure: `order` a permutation with `rank` its inverse, each
    /// point in its cell at its wrapped position, every cell row sorted by x; and the first
    /// non-finite point is the one reported.
    #[test]
    fn large_parallel_build_is_consistent() {
        let mut s = 99u64;
        let domain = Domain {
            lo: [0.0, 0.0],
            hi: [2.0, 1.0],
            sides: [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
        };
        // enough points for the split build (BUILD_PARALLEL_MIN)
        let mut pos: Vec<Vec2> = (0..BUILD_PARALLEL_MIN + 20_000)
            .map(|_| [4.0 * lcg(&mut s) - 1.0, lcg(&mut s)])
            .collect();
        let support = 0.03;
        let mut cl = CellList::default();
        cl.build(&pos, &domain, support).unwrap();
        // the same order from a one-part build on one thread
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut serial = CellList::default();
        one.install(|| serial.build(&pos, &domain, support))
            .unwrap();
        assert_eq!(serial.order(), cl.order());
        assert_eq!(serial.sorted_positions(), cl.sorted_positions());
        let n = pos.len();
        let mut seen = vec![false; n];
        for k in 0..n {
            let i = cl.order()[k];
            assert!(!seen[i]);
            seen[i] = true;
            assert_eq!(cl.rank()[i], k);
            let w = domain.wrap(pos[i]);
            assert_eq!(cl.sorted_positions()[k], w);
            let c = cl.cell_coords(w);
            let cell = c[1] * cl.ncell[0] + c[0];
            assert!(cl.cell_start[cell] <= k && k < cl.cell_start[cell + 1]);
        }
        for r in 0..cl.rows() {
            let row = &cl.sorted_positions()[cl.row_start(r)..cl.row_start(r + 1)];
            assert!(row.windows(2).all(|w| w[0][0] <= w[1][0]), "row {r}");
        }
        pos[12_345][1] = f64::NAN;
        pos[20_000][0] = f64::INFINITY;
        match cl.build(&pos, &domain, support) {
            Err(NeighbourError::NonFinite { index, .. }) => assert_eq!(index, 12_345),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn errors_are_reported() {
        let domain = Domain {
            lo: [0.0, 0.0],
            hi: [1.0, 1.0],
            sides: [[Side::Periodic; 2], [Side::Open; 2]],
        };
        let mut cl = CellList::default();
        assert!(matches!(
            cl.build(&[[0.5, f64::NAN]], &domain, 0.1),
            Err(NeighbourError::NonFinite { index: 0, .. })
        ));
        assert!(matches!(
            cl.build(&[[0.5, 0.5]], &domain, 0.4),
            Err(NeighbourError::PeriodTooShort { axis: 0, .. })
        ));
    }
}
