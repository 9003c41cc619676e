//! Second-order (quadratic) moving-least-squares fit of the velocity about an arbitrary point
//! (docs/theory.md §7.3), for the free-surface integral evaluated on the surface itself rather
//! than at the surface particles.
//!
//! Basis centred at the evaluation point c and scaled by h: p_j = [1, ξ, ζ, ξ², ξζ, ζ²] with
//! (ξ, ζ) = (r_j − c)/h. With M = Σ_j W(|r_j − c|) V_j p_j p_jᵀ and a_a = M⁻¹ Σ_j u_{j,a} W V_j p_j,
//! the fit gives u_a(c) = a_a,0 and ∂u_a/∂x_b(c) = a_a,b+1 / h. It reproduces quadratic fields
//! exactly, so at a point where the support is cut by the free surface (one-sided neighbours) the
//! gradient error is O(h²), where the linear fit of eq. (IV.35) is O(h).

use super::mls_sums::CloudSorted;
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use crate::particles::Vec2;

/// Guard on cond(M) of the 6×6 moment matrix (Frobenius estimate). On a flat, lattice surface
/// the estimate is ~1e4 at a point half a spacing above the top row (measured), ~1e3 above a jet
/// three rows thick, 1e17 above one two rows thick (tested), whose points lie on two lines
/// across which the fit's curvature is undetermined: in spray the fit's gradient is noise (at a
/// sloshing impact it put P_FS of the second-order form at 100–6000 × P_D+B). Above the guard
/// the fit is reported as failed and the caller falls back to the first-order value.
pub const MAX_CONDITION_QUADRATIC: f64 = 1e6;

/// Fewest points in the support for a quadratic fit: six unknowns, twice as many points (a drop
/// of a few particles has no quadratic field to fit). A free-surface point of a resolved flow
/// has ≈ 45 (half a support of h/Δx = 2.8).
pub const MIN_POINTS_QUADRATIC: usize = 12;

/// Quadratic fit of the velocity at one point.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QuadraticFit {
    /// u(c).
    pub u: Vec2,
    /// `g[a][b]` = ∂u_a/∂x_b at c.
    pub g: [[f64; 2]; 2],
    pub condition: f64,
    pub ok: bool,
}

/// Inverse of a symmetric positive 6×6 matrix by Gauss–Jordan elimination with partial pivoting.
fn inverse6(m: &[[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let mut a = *m;
    let mut b = [[0.0f64; 6]; 6];
    for (i, row) in b.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for col in 0..6 {
        let piv = (col..6).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[piv][col].abs() > 0.0 && a[piv][col].is_finite()) {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let inv = 1.0 / a[col][col];
        for k in 0..6 {
            a[col][k] *= inv;
            b[col][k] *= inv;
        }
        for r in 0..6 {
            if r != col {
                let f = a[r][col];
                if f != 0.0 {
                    for k in 0..6 {
                        a[r][k] -= f * a[col][k];
                        b[r][k] -= f * b[col][k];
                    }
                }
            }
        }
    }
    Some(b)
}

fn frobenius6(m: &[[f64; 6]; 6]) -> f64 {
    m.iter().flatten().map(|x| x * x).sum::<f64>().sqrt()
}

/// The quadratic fit of the cloud's velocity at point `c` over the points within the support
/// (periodic images through the cell list).
pub(super) fn quadratic_at(
    c: Vec2,
    cloud: &CloudSorted,
    cells: &CellList,
    kernel: &WendlandC2,
) -> QuadraticFit {
    let inv_h = 1.0 / kernel.h;
    let s2 = cells.support2();
    let cw = cells.wrapped(c);
    let mut m = [[0.0f64; 6]; 6];
    let mut s = [[0.0f64; 6]; 2];
    let mut points = 0;
    cells.for_each_cell(c, |range, shift| {
        let (px, pz) = (cw[0] - shift[0], cw[1] - shift[1]);
        for k in range {
            let (dx, dz) = (cloud.x[k] - px, cloud.z[k] - pz); // r_j - c
            let r2 = dx * dx + dz * dz;
            if r2 >= s2 {
                continue;
            }
            points += 1;
            let w = kernel.w(r2.sqrt()) * cloud.vol[k];
            let (xi, ze) = (dx * inv_h, dz * inv_h);
            let p = [1.0, xi, ze, xi * xi, xi * ze, ze * ze];
            for a in 0..6 {
                let wp = w * p[a];
                for b in a..6 {
                    m[a][b] += wp * p[b];
                }
                s[0][a] += wp * cloud.ux[k];
                s[1][a] += wp * cloud.uz[k];
            }
        }
    });
    for a in 0..6 {
        for b in 0..a {
            m[a][b] = m[b][a];
        }
    }
    if points < MIN_POINTS_QUADRATIC {
        return QuadraticFit {
            condition: f64::INFINITY,
            ..QuadraticFit::default()
        };
    }
    let Some(inv) = inverse6(&m) else {
        return QuadraticFit {
            condition: f64::INFINITY,
            ..QuadraticFit::default()
        };
    };
    let condition = frobenius6(&m) * frobenius6(&inv);
    if !(condition.is_finite() && condition <= MAX_CONDITION_QUADRATIC) {
        return QuadraticFit {
            condition,
            ..QuadraticFit::default()
        };
    }
    let coef = |a: usize, r: usize| -> f64 { (0..6).map(|k| inv[r][k] * s[a][k]).sum() };
    let mut fit = QuadraticFit {
        condition,
        ok: true,
        ..QuadraticFit::default()
    };
    for a in 0..2 {
        fit.u[a] = coef(a, 0);
        fit.g[a][0] = coef(a, 1) * inv_h;
        fit.g[a][1] = coef(a, 2) * inv_h;
    }
    fit
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Domain, Side};
    use crate::test_util::lcg;

    /// A quadratic velocity field is fitted exactly (value and gradient) on random particles in
    /// a half disc, at points on, inside and just outside its flat edge, where the support is
    /// one-sided; a cubic field's gradient error there falls as h².
    #[test]
    fn quadratic_fit_is_exact_for_quadratics_and_second_order_at_an_edge() {
        let field = |p: Vec2, cubic: f64| -> Vec2 {
            let (x, z) = (p[0], p[1]);
            [
                0.3 + 0.7 * x - 1.3 * z + 0.9 * x * x - 0.4 * x * z
                    + 1.1 * z * z
                    + cubic * z * z * z,
                -0.2 + 2.1 * x + 0.4 * z - 0.6 * x * x + 0.8 * x * z - 0.5 * z * z
                    + cubic * x * z * z,
            ]
        };
        let grad = |p: Vec2, cubic: f64| -> [[f64; 2]; 2] {
            let (x, z) = (p[0], p[1]);
            [
                [
                    0.7 + 1.8 * x - 0.4 * z,
                    -1.3 - 0.4 * x + 2.2 * z + 3.0 * cubic * z * z,
                ],
                [
                    2.1 - 1.2 * x + 0.8 * z + cubic * z * z,
                    0.4 + 0.8 * x - z + 2.0 * cubic * x * z,
                ],
            ]
        };
        let dom = Domain {
            lo: [-1.0, -1.0],
            hi: [1.0, 1.0],
            sides: [[Side::Open; 2]; 2],
        };
        let mut cubic_errors = Vec::new();
        for (k, n) in [(0, 4000usize), (1, 16000)] {
            let mut s = 42u64 + k;
            let h = 0.08 / (1 << k) as f64;
            let kernel = WendlandC2::new(h, 2);
            let mut pos = Vec::new();
            while pos.len() < n {
                let p = [2.0 * lcg(&mut s) - 1.0, lcg(&mut s) - 1.0]; // half disc z ≤ 0
                if p[0] * p[0] + p[1] * p[1] < 1.0 {
                    pos.push(p);
                }
            }
            let mut cells = CellList::default();
            cells.build(&pos, &dom, kernel.support()).unwrap();
            let vol = std::f64::consts::PI / 2.0 / n as f64;
            for cubic in [0.0, 2.0] {
                let mut cloud = CloudSorted::default();
                for (k, &j) in cells.order().iter().enumerate() {
                    cloud.push(cells.sorted_positions()[k], field(pos[j], cubic), vol);
                }
                let mut worst = 0.0f64;
                for c in [[0.1, 0.0], [-0.2, -0.3 * h], [0.3, 0.25 * h], [0.0, -0.5]] {
                    let q = quadratic_at(c, &cloud, &cells, &kernel);
                    assert!(q.ok, "{c:?}: cond {}", q.condition);
                    let (u, g) = (field(c, cubic), grad(c, cubic));
                    for a in 0..2 {
                        if cubic == 0.0 {
                            assert!((q.u[a] - u[a]).abs() < 1e-10, "{c:?} {q:?}");
                        }
                        for b in 0..2 {
                            let e = (q.g[a][b] - g[a][b]).abs();
                            if cubic == 0.0 {
                                assert!(e < 1e-9, "{c:?}: {:?} vs {g:?}", q.g);
                            }
                            worst = worst.max(e);
                        }
                    }
                }
                if cubic != 0.0 {
                    cubic_errors.push(worst);
                }
            }
        }
        // h halves: a second-order gradient error falls by about 4
        let ratio = cubic_errors[0] / cubic_errors[1];
        assert!(ratio > 3.0, "{cubic_errors:?}");
    }

    /// Spray has no quadratic fit: a jet one or two particles thick (too few points; points on
    /// two lines, across which a quadratic is undetermined) and a drop of seven particles are
    /// refused, while three rows, and a block of five, are fitted (a linear field exactly).
    #[test]
    fn quadratic_fit_refuses_jets_and_drops() {
        let dx = 0.01;
        let kernel = WendlandC2::new(2.8 * dx, 2);
        let dom = Domain {
            lo: [-1.0, -1.0],
            hi: [1.0, 1.0],
            sides: [[Side::Open; 2]; 2],
        };
        let fit = |pos: &[Vec2], c: Vec2| {
            let mut cells = CellList::default();
            cells.build(pos, &dom, kernel.support()).unwrap();
            let mut cloud = CloudSorted::default();
            for (k, &j) in cells.order().iter().enumerate() {
                let p = pos[j];
                cloud.push(
                    cells.sorted_positions()[k],
                    [0.5 + 2.0 * p[0], -p[1]],
                    dx * dx,
                );
            }
            quadratic_at(c, &cloud, &cells, &kernel)
        };
        let rows = |n: usize| -> Vec<Vec2> {
            (0..n)
                .flat_map(|r| (0..40).map(move |i| [(i as f64 - 20.0) * dx, -(r as f64) * dx]))
                .collect()
        };
        // one row: 11 points in the support, too few; two rows: 22 points, but a quadratic
        // across the jet through two values is undetermined (refused by the condition)
        assert!(!fit(&rows(1), [0.0, 0.5 * dx]).ok);
        let jet = fit(&rows(2), [0.0, 0.5 * dx]);
        assert!(
            !jet.ok && jet.condition > MAX_CONDITION_QUADRATIC,
            "{jet:?}"
        );
        let three = fit(&rows(3), [0.0, 0.5 * dx]);
        assert!(three.ok && three.condition < 1e4, "{three:?}");
        let drop: Vec<Vec2> = (0..7)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 7.0;
                [dx * a.cos(), dx * a.sin()]
            })
            .collect();
        assert!(!fit(&drop, [0.0, 0.0]).ok);
        let block = fit(&rows(5), [0.0, 0.5 * dx]);
        assert!(block.ok, "{block:?}");
        assert!((block.g[0][0] - 2.0).abs() < 1e-8 && (block.g[1][1] + 1.0).abs() < 1e-8);
    }
}
