//! First-order moving-least-squares gradients on scattered particles (paper eq. IV.35; docs/theory.md §7): the velocity-gradient tensor, div u and vorticity from positions, velocities
//! and volumes.
//!
//! Linear basis centred at r_i, scaled by h for conditioning: q_ij = [1, x_ji/h, z_ji/h]. With
//! M_i = Σ_j W_ij V_j q_ij q_ijᵀ and B_i = M_i⁻¹ the diffuse-derivative MLS gradient kernel is
//! ∇W^MLS_ij = (1/h) [(B_i q_ij)_1, (B_i q_ij)_2] W_ij, and ⟨∂u_a/∂x_b⟩_i = Σ_j u_{j,a} (∇W^MLS_ij)_b V_j
//! (the sum includes j = i). It reproduces linear fields exactly for any particle distribution with
//! an invertible M_i (docs/theory.md §7), also where the support is truncated at the free surface.

use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use crate::particles::Vec2;

/// The points an MLS or free-surface evaluation sees: targets first, then the other points
/// (ghosts); periodic images come from the cell list.
#[derive(Clone, Copy)]
pub struct Cloud<'a> {
    pub pos: &'a [Vec2],
    pub vel: &'a [Vec2],
    /// Volumes V_j = m_j/ρ_j.
    pub vol: &'a [f64],
    /// Cell list over `pos` with search radius 2h.
    pub cells: &'a CellList,
}

/// Guard on the moment matrix (docs/theory.md §7: flag when cond(M) > 1e8).
pub const MAX_CONDITION: f64 = 1e8;

/// MLS result at one particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Gradient {
    /// `g[a][b]` = ⟨∂u_a/∂x_b⟩ (a, b ∈ {x, z}).
    pub g: [[f64; 2]; 2],
    /// ⟨div u⟩ = `g[0][0] + g[1][1]`.
    pub div: f64,
    /// ⟨ω⟩ = ∂w/∂x - ∂u/∂z (2D scalar vorticity).
    pub vorticity: f64,
    /// Estimate of cond(M) (Frobenius norms, an upper bound of the 2-norm condition number).
    pub condition: f64,
    /// False when M is singular or ill-conditioned: the gradient is then set to zero and the
    /// particle is reported, never a NaN.
    pub ok: bool,
}

/// Inverse of a symmetric 3×3 matrix by cofactors; None if singular.
fn inverse3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    if !(det.is_finite() && det.abs() > 0.0) {
        return None;
    }
    let inv_det = 1.0 / det;
    let mut b = [[0.0; 3]; 3];
    b[0][0] = c00 * inv_det;
    b[1][0] = c01 * inv_det;
    b[2][0] = c02 * inv_det;
    b[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv_det;
    b[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv_det;
    b[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv_det;
    b[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv_det;
    b[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv_det;
    b[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv_det;
    Some(b)
}

fn frobenius(m: &[[f64; 3]; 3]) -> f64 {
    m.iter().flatten().map(|x| x * x).sum::<f64>().sqrt()
}

/// The sums behind the MLS gradient at one point (eq. IV.35): the moment matrix
/// M_i = Σ_j W_ij V_j q_ij q_ijᵀ by its six distinct entries (00, 01, 02, 11, 12, 22), and
/// S_a = Σ_j u_{j,a} q_ij W_ij V_j for a = x, z. The gradient is linear in the velocities, so
/// ⟨∂u_a/∂x_b⟩_i = Σ_j u_{j,a} (1/h) (B_i q_ij)_{b+1} W_ij V_j = (1/h) (B_i S_a)_{b+1}: one pass
/// over the neighbours gives both M_i and S_a.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    pub m: [f64; 6],
    pub s: [[f64; 3]; 2],
}

impl Moments {
    /// Add neighbour j (r_ij = r_i - r_j) with weight w = W_ij V_j and velocity u_j.
    #[inline]
    pub fn add(&mut self, rij: Vec2, w: f64, u: Vec2, inv_h: f64) {
        let q = [1.0, -rij[0] * inv_h, -rij[1] * inv_h]; // r_j - r_i = -r_ij
        let wq = [w, w * q[1], w * q[2]];
        let m = &mut self.m;
        m[0] += wq[0];
        m[1] += wq[1];
        m[2] += wq[2];
        m[3] += wq[1] * q[1];
        m[4] += wq[1] * q[2];
        m[5] += wq[2] * q[2];
        for (a, s) in self.s.iter_mut().enumerate() {
            for c in 0..3 {
                s[c] += wq[c] * u[a];
            }
        }
    }

    /// The gradient from the sums (h the smoothing length of the basis scaling); flagged, with
    /// zero gradient, when M_i is singular or its condition exceeds [`MAX_CONDITION`].
    pub fn gradient(&self, h: f64) -> Gradient {
        let e = self.m;
        let m = [[e[0], e[1], e[2]], [e[1], e[3], e[4]], [e[2], e[4], e[5]]];
        let Some(bm) = inverse3(&m) else {
            return Gradient {
                condition: f64::INFINITY,
                ..Gradient::default()
            };
        };
        let condition = frobenius(&m) * frobenius(&bm);
        if !(condition.is_finite() && condition <= MAX_CONDITION) {
            return Gradient {
                condition,
                ..Gradient::default()
            };
        }
        // ⟨∂u_a/∂x_b⟩_i = (1/h) (B_i S_a)_{b+1}
        let inv_h = 1.0 / h;
        let mut g = [[0.0f64; 2]; 2];
        for (a, s) in self.s.iter().enumerate() {
            for b in 0..2 {
                let row = &bm[b + 1];
                g[a][b] = (row[0] * s[0] + row[1] * s[1] + row[2] * s[2]) * inv_h;
            }
        }
        Gradient {
            g,
            div: g[0][0] + g[1][1],
            vorticity: g[1][0] - g[0][1],
            condition,
            ok: true,
        }
    }
}

/// MLS velocity gradient at point `i` of `cloud` (eq. IV.35, docs/theory.md §7), point by point: the plain
/// form of the fused, vectorised pass of [`crate::diagnostics::Diagnostics`].
pub fn gradient_at(i: usize, cloud: &Cloud, kernel: &WendlandC2) -> Gradient {
    let inv_h = 1.0 / kernel.h;
    let mut mo = Moments::default();
    cloud.cells.for_each_neighbour(cloud.pos[i], |j, rij, r2| {
        mo.add(rij, kernel.w(r2.sqrt()) * cloud.vol[j], cloud.vel[j], inv_h);
    });
    mo.gradient(kernel.h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Domain, Side};
    use crate::test_util::lcg;

    /// Linear fields are differentiated to round-off on random particles, also in a half disc
    /// (truncated support at the flat edge).
    #[test]
    fn exact_for_linear_fields_on_random_particles() {
        let mut s = 42u64;
        let h = 0.1;
        let kernel = WendlandC2::new(h, 2);
        let dom = Domain {
            lo: [-1.0, -1.0],
            hi: [1.0, 1.0],
            sides: [[Side::Open; 2]; 2],
        };
        let grad = [[0.7, -1.3], [2.1, 0.4]];
        let mut pos = Vec::new();
        while pos.len() < 1500 {
            let p = [2.0 * lcg(&mut s) - 1.0, lcg(&mut s) - 1.0]; // half disc z ≤ 0
            if p[0] * p[0] + p[1] * p[1] < 1.0 {
                pos.push(p);
            }
        }
        let vel: Vec<Vec2> = pos
            .iter()
            .map(|p| {
                [
                    0.3 + grad[0][0] * p[0] + grad[0][1] * p[1],
                    -0.2 + grad[1][0] * p[0] + grad[1][1] * p[1],
                ]
            })
            .collect();
        let vol: Vec<f64> = (0..pos.len())
            .map(|_| (0.5 + lcg(&mut s)) * 0.002)
            .collect();
        let mut cells = CellList::default();
        cells.build(&pos, &dom, kernel.support()).unwrap();
        let cloud = Cloud {
            pos: &pos,
            vel: &vel,
            vol: &vol,
            cells: &cells,
        };
        let mut checked = 0;
        for i in 0..pos.len() {
            let g = gradient_at(i, &cloud, &kernel);
            if !g.ok {
                continue;
            }
            checked += 1;
            for a in 0..2 {
                for b in 0..2 {
                    assert!(
                        (g.g[a][b] - grad[a][b]).abs() < 1e-11,
                        "particle {i} at {:?}: {:?}",
                        pos[i],
                        g.g
                    );
                }
            }
            assert!((g.vorticity - (2.1 + 1.3)).abs() < 1e-11);
        }
        assert!(checked > 1400, "{checked}");
    }

    #[test]
    fn isolated_particle_is_flagged_not_nan() {
        let kernel = WendlandC2::new(0.1, 2);
        let dom = Domain {
            lo: [0.0, 0.0],
            hi: [1.0, 1.0],
            sides: [[Side::Open; 2]; 2],
        };
        // an isolated particle and a collinear pair: M is singular
        let pos = vec![[0.5, 0.5], [0.9, 0.9], [0.95, 0.95]];
        let vel = vec![[1.0, 0.0]; 3];
        let vol = vec![0.01; 3];
        let mut cells = CellList::default();
        cells.build(&pos, &dom, kernel.support()).unwrap();
        let cloud = Cloud {
            pos: &pos,
            vel: &vel,
            vol: &vol,
            cells: &cells,
        };
        for i in 0..3 {
            let g = gradient_at(i, &cloud, &kernel);
            assert!(!g.ok);
            assert!(g.g.iter().flatten().all(|x| x.is_finite()) && g.vorticity == 0.0);
        }
    }
}
