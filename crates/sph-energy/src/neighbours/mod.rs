//! Cell-linked list for fixed-radius neighbour search in `D` dimensions, with periodic minimum
//! image along periodic axes. Cells are 1/[`CELLS_PER_SUPPORT`] of the kernel support, so that the
//! scanned stencil ((2k+1)^D cells of size 2h/k) holds fewer candidates than 3^D cells of size 2h;
//! a *row* is the cells that share every coordinate but x, contiguous in cell order, so the cells
//! of a stencil row are scanned as one range.
//!
//! Points are bucketed by a stable counting sort and sorted by x within each cell (stably), so
//! every cell row is sorted by x and the order in which neighbours are visited is a function of
//! the input order alone: sums over neighbours are bitwise reproducible for any thread count.

mod query;
mod reach;
#[cfg(test)]
mod tests;

pub use query::{UpperSweep, brute_force_neighbours, norm2};
pub use reach::ReachMap;

use crate::domain::Domain;
use crate::parallel;
use crate::particles::DIM;
use thiserror::Error;

/// Why a neighbour structure could not be built.
#[derive(Debug, Error, PartialEq)]
pub enum NeighbourError {
    #[error("point {index} has a non-finite position {position:?}")]
    NonFinite { index: usize, position: Vec<f64> },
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
    /// Another rank of a domain decomposition could not build its list (every rank stops at
    /// the same evaluation).
    #[error("rank {rank}: {message}")]
    OnRank { rank: usize, message: String },
}

/// A cell-linked list over a set of points in `D` dimensions (the solver's [`DIM`] by default).
#[derive(Debug, Clone)]
pub struct CellList<const D: usize = DIM> {
    support2: f64,
    support: f64,
    origin: [f64; D],
    cell_size: [f64; D],
    /// 1 / cell_size: cells are found by a multiplication instead of a division per axis and
    /// point; a point within round-off of a cell edge may land in either cell, which the sweeps'
    /// margin covers.
    inv_cell: [f64; D],
    ncell: [usize; D],
    periodic: [bool; D],
    period: [f64; D],
    /// Start of each cell in `order`; length Π ncell + 1.
    cell_start: Vec<usize>,
    /// Point indices sorted by cell (stable).
    order: Vec<usize>,
    /// Positions in cell order, minimum-image ready (wrapped along periodic axes).
    sorted_pos: Vec<[f64; D]>,
    cell_of: Vec<usize>,
    /// Fill pointers of the counting sort (kept to avoid an allocation per build).
    fill: Vec<usize>,
    /// Wrapped positions in input order (scratch of the build).
    wrapped_input: Vec<[f64; D]>,
    /// Position of each point in cell order: `order[rank[i]] = i`.
    rank: Vec<usize>,
    /// Per part of a build's first pass: the first non-finite index, and the bounding box.
    #[allow(clippy::type_complexity)]
    part_bounds: Vec<(Option<usize>, [f64; D], [f64; D])>,
}

impl<const D: usize> Default for CellList<D> {
    fn default() -> Self {
        Self {
            support2: 0.0,
            support: 0.0,
            origin: [0.0; D],
            cell_size: [0.0; D],
            inv_cell: [0.0; D],
            ncell: [0; D],
            periodic: [false; D],
            period: [0.0; D],
            cell_start: Vec::new(),
            order: Vec::new(),
            sorted_pos: Vec::new(),
            cell_of: Vec::new(),
            fill: Vec::new(),
            wrapped_input: Vec::new(),
            rank: Vec::new(),
            part_bounds: Vec::new(),
        }
    }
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
struct Grid<const D: usize> {
    origin: [f64; D],
    inv_cell: [f64; D],
    ncell: [usize; D],
}

impl<const D: usize> Grid<D> {
    #[inline]
    fn coords(&self, p: [f64; D]) -> [usize; D] {
        let mut c = [0usize; D];
        for a in 0..D {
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

    /// The cell's index: x fastest, then the row (the other axes, the second fastest).
    #[inline]
    fn index(&self, c: [usize; D]) -> usize {
        let mut row = 0;
        for a in (1..D).rev() {
            row = row * self.ncell[a] + c[a];
        }
        row * self.ncell[0] + c[0]
    }
}

/// Sort the points of each cell of the cell rows `rows` by x (stable insertion sort), `pos` and
/// `order` being the cell-ordered data from index `base`; halves of the rows in parallel.
fn sort_rows<const D: usize>(
    cell_start: &[usize],
    ncx: usize,
    rows: std::ops::Range<usize>,
    base: usize,
    pos: &mut [[f64; D]],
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

/// Cells per kernel support along each axis (k): the stencil is (2k+1)² cells in 2D, covering 9,
/// 6.25, 5.4, 5.1 (2h)² for k = 1 … 4; k = 3 was the fastest (docs/performance.md).
pub const CELLS_PER_SUPPORT: usize = 3;

impl<const D: usize> CellList<D> {
    /// Build (or rebuild, reusing storage) the list for `pos` with search radius `support`.
    pub fn build(
        &mut self,
        pos: &[[f64; D]],
        domain: &Domain<D>,
        support: f64,
    ) -> Result<(), NeighbourError> {
        self.build_anchored(pos, domain, support, [None; D])
    }

    /// [`CellList::build`] with the grid's origin given along the open axes where `anchor` has
    /// one (at or below every point, with a spare cell above the points): part of the points
    /// binned into the rows a list of all of them would give (the same cell coordinates, bit for
    /// bit), so that each point's neighbours come in the same order (a domain decomposition's
    /// ranks, docs/architecture.md).
    pub fn build_anchored(
        &mut self,
        pos: &[[f64; D]],
        domain: &Domain<D>,
        support: f64,
        anchor: [Option<f64>; D],
    ) -> Result<(), NeighbourError> {
        self.support2 = support * support;
        self.support = support;
        let (lo, hi) = self.bounds(pos)?;
        self.size_grid(pos.len(), domain, support, lo, hi, anchor)?;
        self.bin(pos, domain);
        let nrows = self.rows();
        let parts = parallel::threads();
        if parts == 1 || pos.len() < SPLIT_SCATTER_MIN || nrows < 2 * parts {
            self.scatter_serial();
        } else {
            self.scatter_parallel(parts);
        }
        Ok(())
    }

    /// The bounding box of `pos`, or the first point that is not finite.
    #[allow(clippy::type_complexity)]
    fn bounds(&mut self, pos: &[[f64; D]]) -> Result<([f64; D], [f64; D]), NeighbourError> {
        // finite check and bounding box, in chunks run on the threads (see `parallel`; min and
        // max are exact, and the first bad index is the smallest: the same for any thread count)
        let ch = parallel::chunk_len(pos.len());
        self.part_bounds.clear();
        self.part_bounds.resize(
            pos.len().div_ceil(ch),
            (None, [f64::INFINITY; D], [f64::NEG_INFINITY; D]),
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
                    for a in 0..D {
                        finite &= p[a].is_finite();
                        lo[a] = if p[a] < lo[a] { p[a] } else { lo[a] };
                        hi[a] = if p[a] > hi[a] { p[a] } else { hi[a] };
                    }
                }
                if finite {
                    (out.1, out.2) = (lo, hi);
                } else {
                    out.0 = chunk
                        .iter()
                        .position(|p| !p.iter().all(|x| x.is_finite()))
                        .map(|t| b * ch + t);
                }
            },
        );
        let (bad, lo, hi) = self.part_bounds.iter().fold(
            (None, [f64::INFINITY; D], [f64::NEG_INFINITY; D]),
            |x, y| {
                let bad = x.0.or(y.0);
                let lo = std::array::from_fn(|a| x.1[a].min(y.1[a]));
                let hi = std::array::from_fn(|a| x.2[a].max(y.2[a]));
                (bad, lo, hi)
            },
        );
        if let Some(i) = bad {
            return Err(NeighbourError::NonFinite {
                index: i,
                position: pos[i].to_vec(),
            });
        }
        Ok((lo, hi))
    }

    /// The cells along each axis: the box's on a periodic axis, the points' span elsewhere.
    fn size_grid(
        &mut self,
        n_points: usize,
        domain: &Domain<D>,
        support: f64,
        lo: [f64; D],
        hi: [f64; D],
        anchor: [Option<f64>; D],
    ) -> Result<(), NeighbourError> {
        let empty = n_points == 0;
        for a in 0..D {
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
                let cell = support / CELLS_PER_SUPPORT as f64;
                let (from, spare) = match anchor[a] {
                    // (the spare cell: no point of this list clamped into the last cell where
                    // a list of all the points has more)
                    Some(o) if !empty => {
                        debug_assert!(o <= lo[a], "the anchor lies above a point");
                        (o, 1)
                    }
                    _ => (lo[a], 0),
                };
                let span = if empty { 0.0 } else { hi[a] - from };
                let n = (span / cell).floor() as usize + 1 + spare;
                if n > MAX_CELLS_PER_AXIS {
                    return Err(NeighbourError::TooManyCells {
                        axis: a,
                        span,
                        cells: n,
                    });
                }
                self.origin[a] = if empty { 0.0 } else { from };
                self.period[a] = 0.0;
                self.ncell[a] = n;
                self.cell_size[a] = cell;
            }
        }
        self.inv_cell = self.cell_size.map(|c| 1.0 / c);
        // Far more cells than points along the axes sized by the points' span means particles
        // have escaped; a periodic axis has the box's cells whatever the points (even none).
        let open_cells: usize = (0..D)
            .filter(|&a| !self.periodic[a])
            .map(|a| self.ncell[a])
            .product();
        if open_cells > 64 * n_points + 4096 {
            let a = (0..D)
                .filter(|&a| !self.periodic[a])
                .max_by_key(|&a| self.ncell[a])
                .unwrap_or(0);
            return Err(NeighbourError::TooManyCells {
                axis: a,
                span: hi[a] - lo[a],
                cells: self.ncell[a],
            });
        }
        Ok(())
    }

    /// Each point's wrapped position and cell (in input order, in chunks run on the threads),
    /// and the cells' starts by counting.
    fn bin(&mut self, pos: &[[f64; D]], domain: &Domain<D>) {
        let n = pos.len();
        let ncells: usize = self.ncell.iter().product();
        let ch = parallel::chunk_len(n);
        self.cell_start.clear();
        self.cell_start.resize(ncells + 1, 0);
        self.cell_of.resize(n, 0);
        self.sorted_pos.resize(n, [0.0; D]);
        self.wrapped_input.resize(n, [0.0; D]);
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
    }

    /// The cell order in one pass: each cell keeps the input order, then each cell row is
    /// sorted by x.
    fn scatter_serial(&mut self) {
        let (ncx, nrows) = (self.ncell[0], self.rows());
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
    }

    /// The same as [`CellList::scatter_serial`] in parallel, the same result.
    fn scatter_parallel(&mut self, parts: usize) {
        let (ncx, nrows, n) = (self.ncell[0], self.rows(), self.order.len());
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
    }

    /// The cell coordinates (x first) of a point of the box.
    pub fn cell_coords(&self, p: [f64; D]) -> [usize; D] {
        self.grid().coords(p)
    }

    fn grid(&self) -> Grid<D> {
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
    pub fn sorted_positions(&self) -> &[[f64; D]] {
        &self.sorted_pos
    }

    /// Squared search radius.
    pub fn support2(&self) -> f64 {
        self.support2
    }
}
