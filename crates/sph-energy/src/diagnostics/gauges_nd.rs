//! Gauges of the scheme in `D` dimensions: the water height along a vertical line and the
//! pressure at a point on a wall, from the fluid particles by kernel sums.

use super::probes::DRY_FILL;
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use crate::particles::Vector;

/// The fill fraction φ(r) = Σ_j V_j W(|r − r_j|) at which a point counts as wet (φ = 1 inside
/// the liquid, ½ on a flat free surface of a full kernel).
pub const WET: f64 = 0.5;

/// The fill fraction at `r`: Σ_j V_j W(|r − r_j|) over the fluid of `cells` (`vol` its
/// volumes in particle order).
pub fn fill<const D: usize>(
    r: Vector<D>,
    cells: &CellList<D>,
    kernel: &WendlandC2,
    vol: &[f64],
) -> f64 {
    let mut s = 0.0;
    cells.for_each_neighbour(r, |j, _, r2| s += vol[j] * kernel.w_r2(r2));
    s
}

/// The water height above `base` along the vertical line through `base` (the last axis up):
/// the highest point of the line, sampled every `step` up to `top`, whose fill fraction is at
/// least [`WET`], linearly interpolated to the crossing; 0 where the line is dry at its foot.
pub fn water_height<const D: usize>(
    base: Vector<D>,
    top: f64,
    step: f64,
    cells: &CellList<D>,
    kernel: &WendlandC2,
    vol: &[f64],
) -> f64 {
    let z0 = base[D - 1];
    let at = |z: f64| {
        let mut r = base;
        r[D - 1] = z;
        fill(r, cells, kernel, vol)
    };
    let n = ((top - z0) / step).ceil() as usize;
    let mut height = 0.0;
    let mut prev = (z0, at(z0));
    for k in 1..=n {
        let z = (z0 + k as f64 * step).min(top);
        let f = at(z);
        if prev.1 >= WET && f < WET {
            // the crossing between the two samples
            height = prev.0 + (z - prev.0) * (prev.1 - WET) / (prev.1 - f) - z0;
        } else if f >= WET && k == n {
            height = z - z0;
        }
        prev = (z, f);
    }
    height
}

/// The pressure a sensor at `r` on a wall reads: the Shepard mean of the fluid pressure
/// Σ_j p_j V_j W / Σ_j V_j W, with the hydrostatic head between each particle and the
/// sensor added, p_j + ρ_j g·(r − r_j) (Adami et al. 2012 eq. 27's extrapolation to the wall,
/// the 2D gauges' formula, [`super::probes`]); 0 where Σ_j V_j W is below the 2D gauges'
/// [`DRY_FILL`] (a flat wall's full fill is ½, a corner's ¼).
#[allow(clippy::too_many_arguments)]
pub fn wall_pressure<const D: usize>(
    r: Vector<D>,
    g: Vector<D>,
    cells: &CellList<D>,
    kernel: &WendlandC2,
    vol: &[f64],
    p: &[f64],
    rho: &[f64],
) -> f64 {
    let (mut sw, mut sp) = (0.0, 0.0);
    cells.for_each_neighbour(r, |j, d, r2| {
        let w = vol[j] * kernel.w_r2(r2);
        let gd: f64 = (0..D).map(|a| g[a] * d[a]).sum();
        sw += w;
        sp += (p[j] + rho[j] * gd) * w;
    });
    if sw < DRY_FILL { 0.0 } else { sp / sw }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Domain, Side};

    /// A lattice of water 0.3 deep in a 1 × 1 × 1 box: the height gauge reads its surface
    /// (the top layer's centre + Δx/2) within Δx/4, and 0 beside it; a wall sensor in
    /// hydrostatic water reads ρ g (d − z) within 2 %.
    #[test]
    fn the_gauges_read_a_still_lattice() {
        let dx = 0.02;
        let kernel = WendlandC2::new(2.0 * dx, 3);
        let domain = Domain {
            lo: [0.0; 3],
            hi: [1.0; 3],
            sides: [[Side::NoSlip; 2]; 3],
        };
        let (rho0, g, depth) = (1000.0, 9.81, 0.3);
        let mut pos = Vec::new();
        for i in 0..25 {
            for j in 0..50 {
                for k in 0..15 {
                    pos.push([i, j, k].map(|q| (q as f64 + 0.5) * dx));
                }
            }
        }
        let vol = vec![dx * dx * dx; pos.len()];
        let p: Vec<f64> = pos.iter().map(|r| rho0 * g * (depth - r[2])).collect();
        let rho = vec![rho0; pos.len()];
        let mut cells = CellList::default();
        cells.build(&pos, &domain, kernel.support()).unwrap();
        let h = water_height([0.25, 0.5, 0.0], 1.0, 0.25 * dx, &cells, &kernel, &vol);
        assert!((h - depth).abs() < 0.25 * dx, "height {h}");
        let dry = water_height([0.9, 0.5, 0.0], 1.0, 0.25 * dx, &cells, &kernel, &vol);
        assert_eq!(dry, 0.0);
        // a sensor on the wall x = 0.5 (the lattice's end), 0.1 above the floor
        let pw = wall_pressure(
            [0.5, 0.5, 0.1],
            [0.0, 0.0, -g],
            &cells,
            &kernel,
            &vol,
            &p,
            &rho,
        );
        let expect = rho0 * g * (depth - 0.1);
        assert!((pw / expect - 1.0).abs() < 0.02, "{pw} {expect}");
        assert_eq!(
            wall_pressure(
                [0.9, 0.5, 0.1],
                [0.0, 0.0, -g],
                &cells,
                &kernel,
                &vol,
                &p,
                &rho
            ),
            0.0
        );
    }
}
