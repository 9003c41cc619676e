//! Which cells of a built list have points within the stencil: a point whose cell has none gets
//! no range from [`CellList::for_each_cell`], so a pass over another set of points (the fluid's
//! wall pairs, mostly far from any wall) can skip its query at once.

use super::{CELLS_PER_SUPPORT, CellList};

/// Per cell of a [`CellList`]: whether any cell within k = [`CELLS_PER_SUPPORT`] cells along
/// every axis (wrapped along periodic ones) holds a point — the cells the stencil of a point in
/// that cell visits.
#[derive(Debug, Default, Clone)]
pub struct ReachMap {
    reach: Vec<bool>,
}

impl ReachMap {
    /// Mark the cells of `cells` (rebuilt, reusing storage): for each cell holding points, the
    /// cells within k of it, a run along x per row of its stencil.
    pub fn build<const D: usize>(&mut self, cells: &CellList<D>) {
        const K: isize = CELLS_PER_SUPPORT as isize;
        let total: usize = cells.ncell.iter().product();
        let nx = cells.ncell[0] as isize;
        self.reach.clear();
        self.reach.resize(total, false);
        for c in 0..total {
            if cells.cell_start[c + 1] == cells.cell_start[c] {
                continue;
            }
            // the cell's coordinates, x fastest
            let mut at = [0isize; D];
            let mut r = c;
            for a in 0..D {
                at[a] = (r % cells.ncell[a]) as isize;
                r /= cells.ncell[a];
            }
            // the stencil's rows (offsets across the axes but x)
            let mut off = [-K; D];
            off[0] = 0;
            'rows: loop {
                let (mut row, mut stride, mut inside) = (0usize, nx as usize, true);
                for a in 1..D {
                    let n = cells.ncell[a] as isize;
                    let mut k = at[a] + off[a];
                    if cells.periodic[a] {
                        k = k.rem_euclid(n);
                    } else if k < 0 || k >= n {
                        inside = false;
                    }
                    row += k.max(0) as usize * stride;
                    stride *= cells.ncell[a];
                }
                if inside {
                    let (x0, x1) = (at[0] - K, at[0] + K);
                    let mut fill = |lo: isize, hi: isize| {
                        self.reach[row + lo as usize..=row + hi as usize].fill(true)
                    };
                    if cells.periodic[0] && x1 - x0 + 1 >= nx {
                        fill(0, nx - 1);
                    } else if cells.periodic[0] {
                        fill(x0.max(0), x1.min(nx - 1));
                        if x0 < 0 {
                            fill(x0 + nx, nx - 1);
                        }
                        if x1 >= nx {
                            fill(0, x1 - nx);
                        }
                    } else {
                        fill(x0.max(0), x1.min(nx - 1));
                    }
                }
                for a in 1..D {
                    if off[a] < K {
                        off[a] += 1;
                        continue 'rows;
                    }
                    off[a] = -K;
                }
                break;
            }
        }
    }

    /// Whether a point at `p` may have points of `cells` in its stencil (true where in doubt:
    /// beyond the grid along an open axis).
    pub fn may_reach<const D: usize>(&self, cells: &CellList<D>, p: [f64; D]) -> bool {
        if self.reach.is_empty() {
            return true;
        }
        let pw = cells.wrapped(p);
        let (mut idx, mut stride) = (0usize, 1usize);
        for a in 0..D {
            let f = (pw[a] - cells.origin[a]) * cells.inv_cell[a];
            let n = cells.ncell[a] as isize;
            // floor as the stencil's centre takes it (for_each_cell)
            let t = f as isize;
            let fl = if (t as f64) > f { t - 1 } else { t };
            let k = if cells.periodic[a] {
                ((fl as f64).max(0.0) as isize).min(n - 1)
            } else if fl < 0 || fl >= n {
                return true;
            } else {
                fl
            };
            idx += k as usize * stride;
            stride *= cells.ncell[a];
        }
        self.reach[idx]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Domain, Side};
    use crate::test_util::lcg;

    /// Where the map says no, the stencil query yields no range, for sparse points in boxes
    /// periodic along none, one and both axes, queried inside, outside and across the seams;
    /// and it says no for most of a box whose points lie along one wall.
    #[test]
    fn the_map_is_the_stencil_s_emptiness() {
        let support = 0.1;
        for sides in [
            [[Side::NoSlip; 2], [Side::NoSlip; 2]],
            [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
            [[Side::Periodic; 2], [Side::Periodic; 2]],
        ] {
            let d = Domain {
                lo: [0.0, 0.0],
                hi: [2.0, 1.0],
                sides,
            };
            let mut s = 3u64;
            // a wall-like line of points and a few strays: most of the box is out of reach
            let mut pos: Vec<[f64; 2]> = (0..60).map(|i| [i as f64 / 30.0, 0.02]).collect();
            for _ in 0..5 {
                pos.push([2.0 * lcg(&mut s), lcg(&mut s)]);
            }
            let mut cells = CellList::default();
            cells.build(&pos, &d, support).unwrap();
            let mut map = ReachMap::default();
            map.build(&cells);
            let (mut no, mut yes) = (0, 0);
            for _ in 0..4000 {
                let p = [2.4 * lcg(&mut s) - 0.2, 1.4 * lcg(&mut s) - 0.2];
                let mut ranges = 0;
                cells.for_each_cell(p, |r, _| ranges += !r.is_empty() as usize);
                if map.may_reach(&cells, p) {
                    yes += 1;
                } else {
                    assert_eq!(ranges, 0, "{p:?} in {sides:?}");
                    no += 1;
                }
            }
            assert!(no > 1000 && yes > 500, "{no} skipped, {yes} queried");
        }
    }
}
