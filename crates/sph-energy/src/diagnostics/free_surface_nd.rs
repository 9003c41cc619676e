//! The free-surface term of the decomposition as a surface integral in `D` dimensions (paper eq.
//! III.22; docs/theory.md §6, §7.3, §11):
//!
//!   P_FS = 2μ ∮_FS [div u (u·n) − n·(u·∇)u] dS
//!
//! over the free-surface particles of Marrone et al.'s detector (λ the smallest eigenvalue of
//! L⁻¹ = Σ_j V_j r_ji ⊗ ∇_iW_ij, the 0.2 / 0.75 bands, ν = −L Σ_j V_j ∇_iW_ij, the scan along n),
//! with walls' dummy particles in the cloud so that the fluid beside a wall is not surface.
//!
//! The surface elements (the D−1 dimensional analogue of the 2D chords, §7.3): ΔS_k is the
//! inverse of the number density of the surface particles projected on k's tangent plane,
//! a (D−1)-dimensional kernel sum of the tangential distances (a staircase of two lattice layers
//! counts twice and weighs half). The integrand is taken at c_k = r_k + δ_k n_k, δ_k = ½V_k/ΔS_k,
//! with the renormalised (linear-exact) velocity gradient of [`super::enstrophy_nd`], and the
//! element carried out to c_k by (1 + κ_k δ_k), κ_k = ∇·n = (D−1) Σ_j w_j (n_j − n_k)·s_j /
//! Σ_j w_j |s_j|² over the surface neighbours (exact on a sphere and a cylinder), bounded to
//! [0.5, 1.5] as in 2D.

use super::enstrophy_nd::velocity_gradient;
use super::free_surface::{Class, LAMBDA_INTERIOR, LAMBDA_SURFACE};
use crate::kernel::WendlandC2;
use crate::neighbours::{CellList, NeighbourError};
use crate::particles::Vector;
use crate::scheme::nd::renormalised;
use rayon::prelude::*;

/// The detector's result at one fluid particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceNd<const D: usize> {
    pub lambda: f64,
    /// Outward unit normal (zero where it means nothing: interior particles).
    pub normal: Vector<D>,
    pub class: Class,
}

impl<const D: usize> SurfaceNd<D> {
    pub fn is_surface(&self) -> bool {
        self.class == Class::Surface
    }
}

/// The surface integral and what it was summed over.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SurfaceTerm {
    /// P_FS (W).
    pub p_fs: f64,
    /// Σ ΔS_k (1 + κ_k δ_k): the free surface's area (length in 2D).
    pub area: f64,
    pub surface_particles: usize,
}

/// The smallest eigenvalue of a symmetric D × D matrix (closed forms; D = 3 by the
/// trigonometric solution of the characteristic cubic).
fn min_eigenvalue<const D: usize>(m: &[[f64; D]; D]) -> f64 {
    match D {
        2 => {
            let (a, b, d) = (m[0][0], m[0][1], m[1][1]);
            0.5 * (a + d) - (0.25 * (a - d) * (a - d) + b * b).sqrt()
        }
        3 => {
            let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
            if p1 == 0.0 {
                return m[0][0].min(m[1][1]).min(m[2][2]);
            }
            let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
            let p2 = (0..3).map(|a| (m[a][a] - q).powi(2)).sum::<f64>() + 2.0 * p1;
            let p = (p2 / 6.0).sqrt();
            let b = |a: usize, c: usize| (m[a][c] - if a == c { q } else { 0.0 }) / p;
            let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
                - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
                + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
            let phi = (0.5 * det).clamp(-1.0, 1.0).acos() / 3.0;
            q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos()
        }
        _ => unreachable!("2 or 3 dimensions"),
    }
}

fn dot<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> f64 {
    (0..D).map(|k| a[k] * b[k]).sum()
}

/// The detector at every point of `cells` (the fluid and, after it, the walls' dummy particles;
/// `vol` in cell order), for the first `n_fluid` points of the particle order.
pub fn detect<const D: usize>(
    cells: &CellList<D>,
    vol: &[f64],
    n_fluid: usize,
    kernel: &WendlandC2,
) -> Vec<SurfaceNd<D>> {
    let (order, spos) = (cells.order(), cells.sorted_positions());
    let fluid: Vec<usize> = (0..order.len()).filter(|&k| order[k] < n_fluid).collect();
    let found: Vec<(usize, SurfaceNd<D>)> = fluid
        .par_chunks(512)
        .flat_map_iter(|ch| {
            ch.iter()
                .map(|&i| (order[i], detect_at(i, spos[i], cells, vol, kernel)))
                .collect::<Vec<_>>()
        })
        .collect();
    let none = SurfaceNd {
        lambda: 1.0,
        normal: [0.0; D],
        class: Class::Interior,
    };
    let mut out = vec![none; n_fluid];
    for (k, s) in found {
        out[k] = s;
    }
    out
}

/// Step 1 (λ, the normal) and step 2 (the scan) at point `i` of the cell order.
fn detect_at<const D: usize>(
    i: usize,
    ri: Vector<D>,
    cells: &CellList<D>,
    vol: &[f64],
    kernel: &WendlandC2,
) -> SurfaceNd<D> {
    // L⁻¹ = −Σ_j F r_ij ⊗ r_ij V_j, Σ_j ∇_iW_ij V_j = Σ_j F r_ij V_j   (docs/theory.md §6, step 1)
    let (mut m, mut g) = ([[0.0; D]; D], [0.0; D]);
    cells.for_each_sorted_neighbour(ri, |j, r, r2| {
        if j == i || r2 == 0.0 {
            return;
        }
        let f = kernel.grad_factor(r2.sqrt()) * vol[j];
        for a in 0..D {
            g[a] += f * r[a];
            for b in 0..D {
                m[a][b] -= f * r[a] * r[b];
            }
        }
    });
    let lambda = min_eigenvalue(&m);
    if lambda > LAMBDA_INTERIOR {
        return SurfaceNd {
            lambda,
            normal: [0.0; D],
            class: Class::Interior,
        };
    }
    let nu = renormalised(m, g).map(|v| -v);
    let norm = dot(&nu, &nu).sqrt();
    let normal = if norm > 0.0 && norm.is_finite() {
        nu.map(|v| v / norm)
    } else {
        [0.0; D]
    };
    if lambda <= LAMBDA_SURFACE || normal == [0.0; D] {
        return SurfaceNd {
            lambda,
            normal,
            class: Class::Surface,
        };
    }
    // Step 2: interior if a neighbour lies in the cone of half-angle 45° about n out to √2 h,
    // or within h of T = r_i + h n beyond it (docs/theory.md §6, step 2; the 2D rule with the
    // tangential distance a norm over the D − 1 tangent directions)
    let h = kernel.h;
    let mut covered = false;
    cells.for_each_sorted_neighbour(ri, |j, r, r2| {
        if covered || j == i {
            return;
        }
        // r_j − T relative to r_i: −r_ij − h n
        let d: Vector<D> = std::array::from_fn(|a| -r[a] - h * normal[a]);
        let dd = dot(&d, &d);
        covered = if r2 >= 2.0 * h * h {
            dd < h * h
        } else {
            let dn = dot(&d, &normal);
            dn.abs() + (dd - dn * dn).max(0.0).sqrt() < h
        };
    });
    SurfaceNd {
        lambda,
        normal,
        class: if covered {
            Class::CandidateInterior
        } else {
            Class::Surface
        },
    }
}

/// The (D−1)-dimensional Wendland C2 profile α (1 − q/2)⁴ (2q + 1) of the surface density:
/// α = 3/(4h) on a line, 7/(4π h²) on a plane (docs/theory.md §1).
fn surface_kernel(d: usize, h: f64, s: f64) -> f64 {
    let q = s / h;
    if q >= 2.0 {
        return 0.0;
    }
    let alpha = match d {
        1 => 3.0 / (4.0 * h),
        _ => 7.0 / (4.0 * std::f64::consts::PI * h * h),
    };
    alpha * (1.0 - 0.5 * q).powi(4) * (2.0 * q + 1.0)
}

/// The free-surface integral of the fluid at `pos` (`vel`, `rho`, `mass` in particle order),
/// with the walls' dummy particles `walls` (positions, volumes) in the detector's cloud.
/// `cloud` and `fluid` are scratch cell lists.
#[allow(clippy::too_many_arguments)]
pub fn surface_term<const D: usize>(
    pos: &[Vector<D>],
    vel: &[Vector<D>],
    rho: &[f64],
    mass: &[f64],
    walls: Option<(&[Vector<D>], &[f64])>,
    mu: f64,
    kernel: &WendlandC2,
    domain: &crate::domain::Domain<D>,
    (cloud, fluid): (&mut CellList<D>, &mut CellList<D>),
) -> Result<SurfaceTerm, NeighbourError> {
    let n = pos.len();
    let vol: Vec<f64> = mass.iter().zip(rho).map(|(m, r)| m / r).collect();
    let (wp, wv) = walls.unwrap_or((&[], &[]));
    let all: Vec<Vector<D>> = pos.iter().chain(wp).copied().collect();
    cloud.build(&all, domain, kernel.support())?;
    let vol_all: Vec<f64> = cloud
        .order()
        .iter()
        .map(|&k| if k < n { vol[k] } else { wv[k - n] })
        .collect();
    let surf = detect(cloud, &vol_all, n, kernel);
    fluid.build(pos, domain, kernel.support())?;
    let order = fluid.order();
    let vel_s: Vec<Vector<D>> = order.iter().map(|&k| vel[k]).collect();
    let vol_s: Vec<f64> = order.iter().map(|&k| vol[k]).collect();
    // the cloud's points as the elements see them: a fluid particle's detection, or a wall
    let cloud_surf: Vec<Option<SurfaceNd<D>>> = cloud
        .order()
        .iter()
        .map(|&k| (k < n).then(|| surf[k]))
        .collect();
    let (fluid, cloud) = (&*fluid, &*cloud);
    let (cpos, crank) = (cloud.sorted_positions(), cloud.rank());
    let at: Vec<usize> = (0..n).filter(|&i| surf[order[i]].is_surface()).collect();
    // summed over fixed chunks in order: the same for any thread count
    let parts: Vec<(f64, f64)> = at
        .par_chunks(256)
        .map(|ch| {
            ch.iter().fold((0.0, 0.0), |acc, &i| {
                let k = order[i];
                let nk = surf[k].normal;
                let layer = 0.5 * vol_s[i].powf(1.0 / D as f64);
                let (mut density, mut bend, mut spread) = (0.0, 0.0, 0.0);
                let mut walled = false;
                cloud.for_each_sorted_neighbour(cpos[crank[k]], |j, r, _| {
                    // s_j: the tangential part of r_j − r_k
                    let rn = dot(&r, &nk);
                    let s: Vector<D> = std::array::from_fn(|a| -(r[a] - rn * nk[a]));
                    let s2 = dot(&s, &s);
                    let w = surface_kernel(D - 1, kernel.h, s2.sqrt());
                    match &cloud_surf[j] {
                        Some(sj) if sj.is_surface() && dot(&sj.normal, &nk) > 0.0 => {
                            density += w;
                            let dn: Vector<D> = std::array::from_fn(|a| sj.normal[a] - nk[a]);
                            bend += w * dot(&dn, &s);
                            spread += w * s2;
                        }
                        // a wall's particles in the surface's layer continue it past the
                        // contact line (as a mirror would), so the edge's elements are not
                        // taken for twice their size
                        None => {
                            walled = true;
                            if rn.abs() < layer {
                                density += w;
                            }
                        }
                        _ => {}
                    }
                });
                let ds = 1.0 / density;
                let delta = 0.5 * vol_s[i] / ds;
                // (beside a wall the detector's normals turn from it: no curvature there)
                let kappa = if spread > 0.0 && !walled {
                    (D - 1) as f64 * bend / spread
                } else {
                    0.0
                };
                let area = ds * (1.0 + kappa * delta).clamp(0.5, 1.5);
                let g = velocity_gradient(i, fluid, kernel, &vel_s, &vol_s);
                // u and (u·∇)u at c_k = r_k + δ_k n_k (the gradient is that of a linear fit)
                let gn: Vector<D> = std::array::from_fn(|a| dot(&g[a], &nk));
                let u: Vector<D> = std::array::from_fn(|a| vel_s[i][a] + delta * gn[a]);
                let ugu: Vector<D> = std::array::from_fn(|a| dot(&g[a], &u));
                let div: f64 = (0..D).map(|a| g[a][a]).sum();
                let f = div * dot(&u, &nk) - dot(&nk, &ugu);
                (acc.0 + 2.0 * mu * f * area, acc.1 + area)
            })
        })
        .collect();
    let (p_fs, area) = parts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    Ok(SurfaceTerm {
        p_fs,
        area,
        surface_particles: at.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Domain, Side};

    #[test]
    fn the_smallest_eigenvalue_of_a_symmetric_matrix() {
        // eigenvalues 1, 2, 4 rotated
        let m = [[2.5, 0.5, -1.0], [0.5, 2.5, 1.0], [-1.0, 1.0, 2.0]];
        let tr: f64 = 7.0;
        let lmin = min_eigenvalue(&m);
        assert!((m[0][0] + m[1][1] + m[2][2] - tr).abs() < 1e-12);
        // det(M − λI) = 0 at λmin, and λmin ≤ every diagonal entry
        let a = |i: usize, j: usize| m[i][j] - if i == j { lmin } else { 0.0 };
        let det = a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1))
            - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0))
            + a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
        assert!(det.abs() < 1e-10 && lmin <= 2.0, "{lmin} {det}");
        assert!(
            (min_eigenvalue(&[[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]) - 1.0).abs()
                < 1e-15
        );
        assert!((min_eigenvalue(&[[2.0, 1.0], [1.0, 2.0]]) - 1.0).abs() < 1e-15);
    }

    /// A ball (a disc in 2D) of lattice particles in rigid rotation Ω in the plane of the first
    /// and last axes: D = 0, so the identity of docs/theory.md §0.3 gives P_FS = −P_ω = 4μΩ²V exactly, and
    /// the surface is the sphere's 4πR² (the circle's 2πR). Returns the relative errors of P_FS
    /// and of the area.
    fn rotating_ball<const D: usize>(per_radius: usize) -> (f64, f64) {
        let radius = 1.0;
        let dx = radius / per_radius as f64;
        let kernel = WendlandC2::new(2.0 * dx, D);
        let domain = Domain {
            lo: [-2.0; D],
            hi: [2.0; D],
            sides: [[Side::Open; 2]; D],
        };
        let m = 2 * per_radius + 2;
        let mut pos = Vec::new();
        for q in 0..m.pow(D as u32) {
            let mut r = [0.0; D];
            let mut rest = q;
            for a in 0..D {
                r[a] = ((rest % m) as f64 + 0.5 - 0.5 * m as f64) * dx;
                rest /= m;
            }
            if dot(&r, &r) < radius * radius {
                pos.push(r);
            }
        }
        let omega = 0.7;
        let vel: Vec<Vector<D>> = pos
            .iter()
            .map(|r| {
                let mut u = [0.0; D];
                u[0] = -omega * r[D - 1];
                u[D - 1] = omega * r[0];
                u
            })
            .collect();
        let vol_each = dx.powi(D as i32);
        let (rho, mass) = (vec![1.0; pos.len()], vec![vol_each; pos.len()]);
        let mu = 0.01;
        let (mut a, mut b) = (CellList::default(), CellList::default());
        let t = surface_term(
            &pos,
            &vel,
            &rho,
            &mass,
            None,
            mu,
            &kernel,
            &domain,
            (&mut a, &mut b),
        )
        .unwrap();
        let vol = vol_each * pos.len() as f64;
        let exact = 4.0 * mu * omega * omega * vol;
        let area = match D {
            2 => 2.0 * std::f64::consts::PI * radius,
            _ => 4.0 * std::f64::consts::PI * radius * radius,
        };
        ((t.p_fs / exact - 1.0).abs(), (t.area / area - 1.0).abs())
    }

    /// On the rotating ball the surface integral converges to 4μΩ²V and the elements to the
    /// sphere's area (circle's length); measured errors in the assertions' comments.
    #[test]
    fn the_surface_integral_of_a_rotating_ball_is_four_mu_omega_squared_v() {
        // measured: P_FS 2.5 %, 1.2 %; area 1.7 %, 0.75 % at R/Δx 8, 16 (first order);
        // 2D at R/Δx 32: 0.81 %, 0.21 %
        let (p8, a8) = rotating_ball::<3>(8);
        let (p16, a16) = rotating_ball::<3>(16);
        assert!(p8 < 0.035 && a8 < 0.025, "{p8} {a8}");
        assert!(
            p16 < 0.6 * p8 && a16 < 0.6 * a8,
            "{p8} → {p16}, {a8} → {a16}"
        );
        let (p2, a2) = rotating_ball::<2>(32);
        assert!(p2 < 0.012 && a2 < 0.004, "{p2} {a2}");
    }

    /// Water half filling a box (n particles across) with three layers of wall particles below
    /// and around, up to the box's top: the surface particles, the area of the elements and
    /// P_FS (the water at rest).
    fn half_full_box(n: usize) -> (usize, f64, f64) {
        let layers = 3usize;
        let dx = 1.0 / n as f64;
        let kernel = WendlandC2::new(2.0 * dx, 3);
        let domain = Domain {
            lo: [-0.5; 3],
            hi: [1.5; 3],
            sides: [[Side::Open; 2]; 3],
        };
        let (mut fluid, mut walls) = (Vec::new(), Vec::new());
        let l = layers as i64;
        let (nn, half) = (n as i64, (n / 2) as i64);
        for i in -l..nn + l {
            for j in -l..nn + l {
                for k in -l..nn {
                    let r = [i as f64, j as f64, k as f64].map(|v| (v + 0.5) * dx);
                    let inside = (0..nn).contains(&i) && (0..nn).contains(&j);
                    if inside && (0..half).contains(&k) {
                        fluid.push(r)
                    } else if !inside || k < 0 {
                        walls.push(r)
                    }
                }
            }
        }
        let vol = dx.powi(3);
        let (vel, rho, mass) = (
            vec![[0.0; 3]; fluid.len()],
            vec![1.0; fluid.len()],
            vec![vol; fluid.len()],
        );
        let wv = vec![vol; walls.len()];
        let (mut a, mut b) = (CellList::default(), CellList::default());
        let t = surface_term(
            &fluid,
            &vel,
            &rho,
            &mass,
            Some((&walls, &wv)),
            0.01,
            &kernel,
            &domain,
            (&mut a, &mut b),
        )
        .unwrap();
        (t.surface_particles, t.area, t.p_fs)
    }

    /// The elements beside the walls are a little small (the detector's normals turn from the
    /// walls' particles above the water): the area is 5.6 % and 3.2 % short at 12 and 24
    /// particles across, first order in Δx.
    #[test]
    fn beside_walls_only_the_top_is_surface() {
        let mut gaps = Vec::new();
        for n in [12, 24] {
            let (count, area, p) = half_full_box(n);
            assert_eq!(count, n * n, "one layer: the top");
            assert_eq!(p, 0.0);
            gaps.push((area - 1.0).abs());
        }
        assert!(gaps[0] < 0.07 && gaps[1] < 0.6 * gaps[0], "{gaps:?}");
    }
}
