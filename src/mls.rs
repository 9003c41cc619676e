//! First-order moving-least-squares gradients on scattered particles (paper eq. IV.35; spec
//! `methods.md` §7): the velocity-gradient tensor, div u and vorticity from positions, velocities
//! and volumes.
//!
//! Linear basis centred at r_i, scaled by h for conditioning: q_ij = [1, x_ji/h, z_ji/h]. With
//! M_i = Σ_j W_ij V_j q_ij q_ijᵀ and B_i = M_i⁻¹ the diffuse-derivative MLS gradient kernel is
//! ∇W^MLS_ij = (1/h) [(B_i q_ij)_1, (B_i q_ij)_2] W_ij, and ⟨∂u_a/∂x_b⟩_i = Σ_j u_{j,a} (∇W^MLS_ij)_b V_j
//! (the sum includes j = i). It reproduces linear fields exactly for any particle distribution with
//! an invertible M_i (spec §7), also where the support is truncated at the free surface.

use crate::boundary::Vec2;
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;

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

/// Guard on the moment matrix (spec §7: flag when cond(M) > 1e8).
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

/// MLS velocity gradient at point `i` of `cloud` (eq. IV.35, spec §7).
pub fn gradient_at(i: usize, cloud: &Cloud, kernel: &WendlandC2) -> Gradient {
    gradient_with(i, cloud, kernel, |_, _, _| {})
}

/// [`gradient_at`], also calling `visit(j, r_ij, |r_ij|)` for every neighbour in the first pass
/// (so that other sums over the same neighbours need no second search).
pub fn gradient_with(
    i: usize,
    cloud: &Cloud,
    kernel: &WendlandC2,
    mut visit: impl FnMut(usize, Vec2, f64),
) -> Gradient {
    let h = kernel.h;
    let inv_h = 1.0 / h;
    let ri = cloud.pos[i];
    // moment matrix M_i = Σ_j W_ij V_j q_ij q_ijᵀ (j = i included); the neighbours are kept
    // for the second sum (up to NB of them; beyond, it searches again)
    const NB: usize = 320;
    let mut nb_j = [0u32; NB];
    let mut nb_w = [0.0f64; NB];
    let mut nb_q = [[0.0f64; 2]; NB];
    let mut count = 0usize;
    let mut m = [[0.0f64; 3]; 3];
    cloud.cells.for_each_neighbour(ri, |j, rij, r2| {
        let r = r2.sqrt();
        visit(j, rij, r);
        let w = kernel.w(r) * cloud.vol[j];
        let q = [1.0, -rij[0] * inv_h, -rij[1] * inv_h]; // r_j - r_i = -r_ij
        // the six distinct entries of the symmetric M_i
        for a in 0..3 {
            let wq = w * q[a];
            for b in a..3 {
                m[a][b] += wq * q[b];
            }
        }
        if count < NB {
            nb_j[count] = j as u32;
            nb_w[count] = w;
            nb_q[count] = [q[1], q[2]];
        }
        count += 1;
    });
    for a in 0..3 {
        for b in 0..a {
            m[a][b] = m[b][a];
        }
    }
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
    // ⟨∂u_a/∂x_b⟩_i = Σ_j u_{j,a} (∇W^MLS_ij)_b V_j
    let mut g = [[0.0f64; 2]; 2];
    let mut term = |j: usize, wv: f64, q: [f64; 3]| {
        let w = wv * inv_h;
        let gx = (bm[1][0] * q[0] + bm[1][1] * q[1] + bm[1][2] * q[2]) * w;
        let gz = (bm[2][0] * q[0] + bm[2][1] * q[1] + bm[2][2] * q[2]) * w;
        let u = cloud.vel[j];
        g[0][0] += u[0] * gx;
        g[0][1] += u[0] * gz;
        g[1][0] += u[1] * gx;
        g[1][1] += u[1] * gz;
    };
    if count <= NB {
        for t in 0..count {
            term(nb_j[t] as usize, nb_w[t], [1.0, nb_q[t][0], nb_q[t][1]]);
        }
    } else {
        cloud.cells.for_each_neighbour(ri, |j, rij, r2| {
            let wv = kernel.w_r2(r2) * cloud.vol[j];
            term(j, wv, [1.0, -rij[0] * inv_h, -rij[1] * inv_h]);
        });
    }
    Gradient {
        g,
        div: g[0][0] + g[1][1],
        vorticity: g[1][0] - g[0][1],
        condition,
        ok: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::{Domain, Side};

    fn lcg(s: &mut u64) -> f64 {
        *s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*s >> 11) as f64 / (1u64 << 53) as f64
    }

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
