//! The enstrophy term of the dissipation decomposition in `D` dimensions (paper eq. III.15–III.22,
//! IV.35–IV.37; docs/theory.md §7, §11): P_ω = −μ Σ_i V_i |ω_i|², ω the curl of the velocity
//! gradient ⟨∇u⟩_i, and the bulk term P_B = −3μ Σ_i V_i (div u_i)² (the 2 of the identity and
//! the scheme's own bulk viscosity λ = μ, [`super::dissipation::BULK_COEFFICIENT`]). The free-
//! surface term is then P_FS^sub = P_{D+B} − P_ω (eq. IV.37, [`super::dissipation::fs_by_subtraction`]).
//!
//! ⟨∇u⟩_i is the renormalised kernel gradient of δ-SPH (docs/theory.md §0.4), exact for a
//! linear field also where the support is cut by the free surface: ∂u_a/∂x_b = (L_i s^a)_b,
//! s^a = Σ_j V_j (u_j,a − u_i,a) ∇_iW_ij, over the fluid neighbours (the 2D pipeline's MLS
//! gradients with their quadratic fit near the surface stay 2D).

use super::dissipation::BULK_COEFFICIENT;
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use crate::particles::Vector;
use crate::scheme::nd::renormalised;
use rayon::prelude::*;

/// The velocity gradient `g[a][b]` = ∂u_a/∂x_b of the particle at `i` of the cell order of
/// `cells` (`vel`, `vol` in that order).
pub fn velocity_gradient<const D: usize>(
    i: usize,
    cells: &CellList<D>,
    kernel: &WendlandC2,
    vel: &[Vector<D>],
    vol: &[f64],
) -> [[f64; D]; D] {
    let spos = cells.sorted_positions();
    let (mut m, mut s) = ([[0.0; D]; D], [[0.0; D]; D]);
    cells.for_each_sorted_neighbour(spos[i], |j, r, r2| {
        if r2 == 0.0 {
            return;
        }
        let vf = vol[j] * kernel.grad_factor(r2.sqrt());
        for a in 0..D {
            for b in 0..D {
                m[a][b] -= vf * r[a] * r[b];
                // s^a_b: (u_j − u_i)_a V_j F r_ij,b
                s[a][b] += (vel[j][a] - vel[i][a]) * vf * r[b];
            }
        }
    });
    std::array::from_fn(|a| renormalised(m, s[a]))
}

/// |ω|² of a velocity gradient: in 2D (∂w/∂x − ∂u/∂z)², in 3D the squared curl.
pub fn vorticity_squared<const D: usize>(g: &[[f64; D]; D]) -> f64 {
    let c = |a: usize, b: usize| g[a][b] - g[b][a];
    match D {
        2 => c(1, 0).powi(2),
        _ => c(2, 1).powi(2) + c(0, 2).powi(2) + c(1, 0).powi(2),
    }
}

/// (P_ω, P_B) of the fluid at `pos` with `vel`, `rho`, `mass` (particle order); `cells` is
/// scratch, built here over `domain` with the kernel's support.
#[allow(clippy::too_many_arguments)]
pub fn enstrophy_powers<const D: usize>(
    pos: &[Vector<D>],
    vel: &[Vector<D>],
    rho: &[f64],
    mass: &[f64],
    mu: f64,
    kernel: &WendlandC2,
    domain: &crate::domain::Domain<D>,
    cells: &mut CellList<D>,
) -> Result<(f64, f64), crate::neighbours::NeighbourError> {
    cells.build(pos, domain, kernel.support())?;
    let order = cells.order();
    let vel_s: Vec<Vector<D>> = order.iter().map(|&i| vel[i]).collect();
    let vol_s: Vec<f64> = order.iter().map(|&i| mass[i] / rho[i]).collect();
    let cells = &*cells;
    // summed over fixed chunks in order: the same for any thread count
    let parts: Vec<(f64, f64)> = (0..pos.len())
        .collect::<Vec<_>>()
        .par_chunks(512)
        .map(|ch| {
            ch.iter().fold((0.0, 0.0), |(w, b), &i| {
                let g = velocity_gradient(i, cells, kernel, &vel_s, &vol_s);
                let div: f64 = (0..D).map(|a| g[a][a]).sum();
                (
                    w + vol_s[i] * vorticity_squared(&g),
                    b + vol_s[i] * div * div,
                )
            })
        })
        .collect();
    let (w, b) = parts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    Ok((-mu * w, -BULK_COEFFICIENT * mu * b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Domain, Side};

    /// A block of lattice particles with a linear velocity field (a rotation plus a shear plus
    /// an expansion): the renormalised gradient is exact at every particle, the surface ones
    /// included, so P_ω = −μ |ω|² V and P_B = −3μ (div u)² V to round-off.
    fn linear_field<const D: usize>() {
        let dx = 0.05;
        let kernel = WendlandC2::new(2.0 * dx, D);
        let domain = Domain {
            lo: [0.0; D],
            hi: [1.0; D],
            sides: [[Side::Open; 2]; D],
        };
        let n = 10usize;
        let mut pos = Vec::new();
        for q in 0..n.pow(D as u32) {
            let mut r = [0.0; D];
            let mut rest = q;
            for a in 0..D {
                r[a] = ((rest % n) as f64 + 0.5) * dx;
                rest /= n;
            }
            pos.push(r);
        }
        // u = A r with A = [[0.3, −1.1, 0.2], [1.1, 0.1, 0.0], [0.4, 0.0, −0.2]] (cut to D)
        let a_full = [[0.3, -1.1, 0.2], [1.1, 0.1, 0.0], [0.4, 0.0, -0.2]];
        let a: [[f64; D]; D] = std::array::from_fn(|i| std::array::from_fn(|j| a_full[i][j]));
        let vel: Vec<Vector<D>> = pos
            .iter()
            .map(|r| std::array::from_fn(|i| (0..D).map(|j| a[i][j] * r[j]).sum()))
            .collect();
        let (rho, mass) = (vec![1.0; pos.len()], vec![dx.powi(D as i32); pos.len()]);
        let mu = 0.01;
        let mut cells = CellList::default();
        let (pw, pb) =
            enstrophy_powers(&pos, &vel, &rho, &mass, mu, &kernel, &domain, &mut cells).unwrap();
        let vol: f64 = mass.iter().sum();
        let w2 = vorticity_squared(&a);
        let div: f64 = (0..D).map(|i| a[i][i]).sum();
        assert!(
            (pw / (-mu * w2 * vol) - 1.0).abs() < 1e-10,
            "{pw} {}",
            -mu * w2 * vol
        );
        assert!(
            (pb / (-3.0 * mu * div * div * vol) - 1.0).abs() < 1e-10,
            "{pb}"
        );
    }

    #[test]
    fn a_linear_velocity_field_gives_its_enstrophy_exactly() {
        linear_field::<2>();
        linear_field::<3>();
    }
}
