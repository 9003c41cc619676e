//! Free-surface detection of Marrone, Colagrossi, Le Touzé & Graziani (JCP 229, 2010), as specified
//! in docs/theory.md §6: λ from the renormalization matrix, the 0.2 / 0.75 bands, the outward normal,
//! and the geometric "umbrella" scan of the candidates. Usable on any particle set: ghosts and
//! periodic images must be in the cloud so that wall-adjacent and seam particles get full support.

use super::mls::Cloud;
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use crate::particles::Vec2;

/// Classification of a particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// λ > 0.75.
    Interior,
    /// 0.2 < λ ≤ 0.75 and some neighbour lies in the scan region.
    CandidateInterior,
    /// Free-surface particle (λ ≤ 0.2, or a candidate with an empty scan region).
    Surface,
}

/// Detection result at one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceInfo {
    /// Minimum eigenvalue of L⁻¹ = Σ_j (r_j - r_i) ⊗ ∇_iW_ij V_j.
    pub lambda: f64,
    /// Outward unit normal (zero for interior particles, where it means nothing).
    pub normal: Vec2,
    pub class: Class,
}

impl SurfaceInfo {
    pub fn is_surface(&self) -> bool {
        self.class == Class::Surface
    }
}

/// Thresholds of the detector (Marrone et al. 2010).
pub const LAMBDA_SURFACE: f64 = 0.2;
pub const LAMBDA_INTERIOR: f64 = 0.75;

/// Eigenvalues (min, max) of a symmetric 2×2 matrix.
fn eig_sym2(a: f64, b: f64, d: f64) -> (f64, f64) {
    let m = 0.5 * (a + d);
    let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    (m - r, m + r)
}

/// The sums of step 1 at one point: L⁻¹ (xx, xz, zz) and Σ_j ∇_iW_ij V_j.
#[derive(Debug, Clone, Copy, Default)]
pub struct Step1 {
    l: [f64; 3],
    gsum: [f64; 2],
}

impl Step1 {
    /// From sums gathered elsewhere: L⁻¹ as (xx, xz, zz) and Σ_j ∇_iW_ij V_j.
    pub fn from_sums(l: [f64; 3], gsum: [f64; 2]) -> Self {
        Step1 { l, gsum }
    }

    /// Add neighbour j of point i (r_ij and r = |r_ij| of the minimum image).
    /// L_i⁻¹ = Σ_j (r_j - r_i) ⊗ ∇_iW_ij V_j = -Σ_j F r_ij ⊗ r_ij V_j   (docs/theory.md §6, step 1)
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, rij: Vec2, r: f64, vol: f64, kernel: &WendlandC2) {
        if j == i || r == 0.0 {
            return;
        }
        let f = kernel.grad_factor(r) * vol;
        self.l[0] -= f * rij[0] * rij[0];
        self.l[1] -= f * rij[0] * rij[1];
        self.l[2] -= f * rij[1] * rij[1];
        self.gsum[0] += f * rij[0];
        self.gsum[1] += f * rij[1];
    }
}

/// Detect at point `i` of `cloud` (step 1: λ and normal; step 2: the scan for candidates).
pub fn detect_at(i: usize, cloud: &Cloud, kernel: &WendlandC2) -> SurfaceInfo {
    let mut s1 = Step1::default();
    cloud.cells.for_each_neighbour(cloud.pos[i], |j, rij, r2| {
        s1.add(i, j, rij, r2.sqrt(), cloud.vol[j], kernel)
    });
    classify(i, cloud.pos[i], &s1, cloud.cells, kernel)
}

/// Finish the detection at point `i` (at `ri`, in the cell list `cells`) from its step-1 sums
/// (λ, the normal, the step-2 scan).
pub fn classify(
    i: usize,
    ri: Vec2,
    s1: &Step1,
    cells: &CellList,
    kernel: &WendlandC2,
) -> SurfaceInfo {
    let (l, gsum) = (s1.l, s1.gsum);
    let (lambda, _) = eig_sym2(l[0], l[1], l[2]);
    if lambda > LAMBDA_INTERIOR {
        return SurfaceInfo {
            lambda,
            normal: [0.0, 0.0],
            class: Class::Interior,
        };
    }
    // ν = -L Σ_j ∇_iW_ij V_j with L = (L⁻¹)⁻¹; fall back to -Σ∇W V when L⁻¹ is singular.
    let det = l[0] * l[2] - l[1] * l[1];
    let scale = (l[0] * l[0] + 2.0 * l[1] * l[1] + l[2] * l[2]).max(1e-300);
    let nu = if det.abs() > 1e-12 * scale {
        [
            -(l[2] * gsum[0] - l[1] * gsum[1]) / det,
            -(-l[1] * gsum[0] + l[0] * gsum[1]) / det,
        ]
    } else {
        [-gsum[0], -gsum[1]]
    };
    let norm = (nu[0] * nu[0] + nu[1] * nu[1]).sqrt();
    let normal = if norm > 0.0 && norm.is_finite() {
        [nu[0] / norm, nu[1] / norm]
    } else {
        [0.0, 0.0]
    };
    if lambda <= LAMBDA_SURFACE || normal == [0.0, 0.0] {
        return SurfaceInfo {
            lambda,
            normal,
            class: Class::Surface,
        };
    }
    // Step 2: interior if some neighbour lies in the cone of half-angle 45° along n out to √2 h, or
    // in the far cap of the disc of radius h about T = r_i + h n   (docs/theory.md §6, step 2).
    let h = kernel.h;
    let tau = [-normal[1], normal[0]];
    let mut covered = false;
    cells.for_each_neighbour(ri, |j, rij, r2| {
        if covered || j == i {
            return;
        }
        // r_j - T expressed relative to r_i: (r_j - r_i) - h n = -r_ij - h n
        let d = [-rij[0] - h * normal[0], -rij[1] - h * normal[1]];
        if r2 >= 2.0 * h * h {
            covered = d[0] * d[0] + d[1] * d[1] < h * h;
        } else {
            let dn = d[0] * normal[0] + d[1] * normal[1];
            let dt = d[0] * tau[0] + d[1] * tau[1];
            covered = dn.abs() + dt.abs() < h;
        }
    });
    SurfaceInfo {
        lambda,
        normal,
        class: if covered {
            Class::CandidateInterior
        } else {
            Class::Surface
        },
    }
}
