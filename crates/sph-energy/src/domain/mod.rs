//! The computational domain (docs/theory.md §3.1): the box, what bounds each of its sides, its
//! periodic axes (minimum image) and its planar walls; the polygons and plates inside it are in
//! [`geometry`]. Pure geometry, below the neighbour search and the wall models.

pub mod geometry;

use crate::particles::DIM;
use serde::{Deserialize, Serialize};

/// What bounds the domain on one side of one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// Periodic axis (both sides of the axis must say so).
    Periodic,
    /// No boundary (free surface or open space).
    Open,
    /// Fixed no-slip wall (u = 0).
    NoSlip,
    /// Fixed free-slip wall (u·n = 0, no shear).
    FreeSlip,
}

impl Side {
    /// Whether the side is a wall that generates ghosts.
    pub fn is_wall(self) -> bool {
        matches!(self, Side::NoSlip | Side::FreeSlip)
    }
}

/// One planar wall: `axis` = 0 (x) or 1 (z), at coordinate `position`, fluid on the side of
/// `inward` (+1 for a wall at the minimum, -1 for a wall at the maximum).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    pub axis: usize,
    pub position: f64,
    pub inward: f64,
    pub no_slip: bool,
}

/// The rectangular box [lo, hi] and what bounds each of its sides, in `D` dimensions (the
/// solver's [`DIM`] by default; the box's geometry is written once for any `D`).
#[derive(Debug, Clone, PartialEq)]
pub struct Domain<const D: usize = DIM> {
    pub lo: [f64; D],
    pub hi: [f64; D],
    /// `sides[axis][0]` at `lo[axis]`, `sides[axis][1]` at `hi[axis]`.
    pub sides: [[Side; 2]; D],
}

impl<const D: usize> Domain<D> {
    /// Whether `axis` is periodic.
    #[inline]
    pub fn periodic(&self, axis: usize) -> bool {
        self.sides[axis][0] == Side::Periodic
    }

    /// Length of the box along `axis`.
    #[inline]
    pub fn length(&self, axis: usize) -> f64 {
        self.hi[axis] - self.lo[axis]
    }

    /// Minimum-image form of a separation vector (docs/theory.md §3.1).
    #[inline]
    pub fn min_image(&self, mut d: [f64; D]) -> [f64; D] {
        for (a, da) in d.iter_mut().enumerate() {
            if self.periodic(a) {
                let l = self.length(a);
                *da -= l * (*da / l).round();
            }
        }
        d
    }

    /// A position wrapped into [lo, hi) along the periodic axes.
    #[inline]
    pub fn wrap(&self, mut p: [f64; D]) -> [f64; D] {
        for (a, pa) in p.iter_mut().enumerate() {
            // (a point inside the box is returned as it is, without the libm floor)
            if self.periodic(a) && !(*pa >= self.lo[a] && *pa < self.hi[a]) {
                let l = self.length(a);
                *pa -= l * ((*pa - self.lo[a]) / l).floor();
                if *pa >= self.hi[a] {
                    *pa = self.lo[a];
                }
            }
        }
        p
    }

    /// The walls of the box.
    pub fn walls(&self) -> Vec<Wall> {
        let mut w = Vec::new();
        for axis in 0..D {
            for (s, side) in self.sides[axis].iter().enumerate() {
                if side.is_wall() {
                    w.push(Wall {
                        axis,
                        position: if s == 0 { self.lo[axis] } else { self.hi[axis] },
                        inward: if s == 0 { 1.0 } else { -1.0 },
                        no_slip: *side == Side::NoSlip,
                    });
                }
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_image_and_wrap() {
        let d = Domain {
            lo: [0.0, -1.0],
            hi: [1.0, 0.0],
            sides: [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
        };
        let m = d.min_image([0.9, 0.3]);
        assert!((m[0] + 0.1).abs() < 1e-15 && m[1] == 0.3);
        let w = d.wrap([-0.25, -0.5]);
        assert!((w[0] - 0.75).abs() < 1e-15);
        let w = d.wrap([2.25, -0.5]);
        assert!((w[0] - 0.25).abs() < 1e-15);
    }

    /// The same box code in three dimensions: a channel periodic in x and y, walled in z.
    #[test]
    fn the_box_is_written_once_for_any_dimension() {
        let d = Domain::<3> {
            lo: [0.0, 0.0, 0.0],
            hi: [2.0, 1.0, 0.5],
            sides: [
                [Side::Periodic; 2],
                [Side::Periodic; 2],
                [Side::NoSlip, Side::FreeSlip],
            ],
        };
        assert_eq!(d.min_image([1.5, -0.75, 0.4]), [-0.5, 0.25, 0.4]);
        assert_eq!(d.wrap([-0.5, 1.25, 0.3]), [1.5, 0.25, 0.3]);
        let w = d.walls();
        assert_eq!(w.len(), 2);
        assert_eq!(
            (w[0].axis, w[0].position, w[0].inward, w[0].no_slip),
            (2, 0.0, 1.0, true)
        );
        assert_eq!(
            (w[1].axis, w[1].position, w[1].inward, w[1].no_slip),
            (2, 0.5, -1.0, false)
        );
    }
}
