//! Wendland C2 kernel with support radius 2h (docs/theory.md §1).
//!
//! The dimension is a runtime constant of the kernel (`dim` = 2 or 3): only the normalisation α_d
//! changes, so the 3D kernel is a constant, not a rewrite.

use std::f64::consts::PI;

/// Wendland C2 kernel, W(r, h) = α_d (1 - q/2)^4 (2q + 1), q = r/h < 2 (docs/theory.md §1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WendlandC2 {
    /// Smoothing length h (support radius is 2h).
    pub h: f64,
    /// Spatial dimension (2 or 3).
    pub dim: usize,
    alpha: f64,
    inv_h: f64,
    support2: f64,
    grad_coeff: f64,
}

impl WendlandC2 {
    /// Kernel of smoothing length `h` in `dim` dimensions (2 or 3).
    ///
    /// # Panics
    /// If `dim` is not 2 or 3 or `h` is not positive and finite (callers validate inputs first).
    pub fn new(h: f64, dim: usize) -> Self {
        assert!(
            h.is_finite() && h > 0.0,
            "smoothing length must be positive"
        );
        // α_2D = 7/(4π h²), α_3D = 21/(16π h³)   (docs/theory.md §1)
        let alpha = match dim {
            2 => 7.0 / (4.0 * PI * h * h),
            3 => 21.0 / (16.0 * PI * h * h * h),
            _ => panic!("WendlandC2 supports dim = 2 or 3, got {dim}"),
        };
        Self {
            h,
            dim,
            alpha,
            inv_h: 1.0 / h,
            support2: 4.0 * h * h,
            // ∇_iW_ij = -(5 α_d / h²) (1 - q/2)^3 r_ij   (docs/theory.md §1)
            grad_coeff: -5.0 * alpha / (h * h),
        }
    }

    /// Support radius 2h.
    #[inline]
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// Squared support radius (4h²).
    #[inline]
    pub fn support2(&self) -> f64 {
        self.support2
    }

    /// Kernel value W(r).
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        self.alpha * t2 * t2 * (2.0 * q + 1.0)
    }

    /// dW/dr = -(5 α_d / h) q (1 - q/2)^3 (docs/theory.md §1).
    #[inline]
    pub fn dw_dr(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        -5.0 * self.alpha * self.inv_h * q * t * t * t
    }

    /// The factor F(r) = W'(r)/r ≤ 0 such that ∇_iW_ij = F(r_ij) (r_i - r_j) (docs/theory.md §1).
    /// Finite at r = 0 (no singularity).
    #[inline]
    pub fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        self.grad_coeff * t * t * t
    }

    /// F(r) for r known to be inside the support (no test; for the pair loops, which select
    /// r < 2h before calling it).
    #[inline]
    pub fn grad_factor_inside(&self, r: f64) -> f64 {
        let t = 1.0 - 0.5 * r * self.inv_h;
        self.grad_coeff * t * t * t
    }

    /// The constants of [`WendlandC2::grad_factor_inside`], F(r) = c (1 - r i/2)³, as (c, i):
    /// for vectorised pair loops that evaluate the same expression.
    pub fn grad_constants(&self) -> (f64, f64) {
        (self.grad_coeff, self.inv_h)
    }

    /// The constants of W in the variable t = 1 - r/2h of the pair loops: with q = r/h = 2(1 - t),
    /// W = α_d t⁴ (2q + 1) = α_d t⁴ (5 - 4t) (docs/theory.md §1). Returns α_d.
    pub fn w_coeff(&self) -> f64 {
        self.alpha
    }

    /// F(r) from the squared distance; zero at and beyond the support.
    #[inline]
    pub fn grad_factor_r2(&self, r2: f64) -> f64 {
        if r2 >= self.support2 {
            return 0.0;
        }
        self.grad_factor(r2.sqrt())
    }

    /// W(r) from the squared distance; zero at and beyond the support.
    #[inline]
    pub fn w_r2(&self, r2: f64) -> f64 {
        if r2 >= self.support2 {
            return 0.0;
        }
        self.w(r2.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫W dV by the midpoint rule in spherical shells: 2πr (2D) or 4πr² (3D).
    fn radial_integral(k: &WendlandC2, n: usize) -> f64 {
        let rmax = k.support();
        let dr = rmax / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                let shell = if k.dim == 2 {
                    2.0 * PI * r
                } else {
                    4.0 * PI * r * r
                };
                k.w(r) * shell * dr
            })
            .sum()
    }

    #[test]
    fn unit_integral_2d_and_3d() {
        for dim in [2, 3] {
            let k = WendlandC2::new(0.37, dim);
            let i = radial_integral(&k, 200_000);
            assert!((i - 1.0).abs() < 1e-9, "dim {dim}: integral {i}");
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let k = WendlandC2::new(0.5, 2);
        for &r in &[0.05, 0.2, 0.4, 0.7, 0.95] {
            let fd = (k.w(r + 1e-6) - k.w(r - 1e-6)) / 2e-6;
            assert!((fd - k.dw_dr(r)).abs() < 1e-7 * k.dw_dr(0.25).abs());
            assert!((k.grad_factor(r) * r - k.dw_dr(r)).abs() < 1e-12);
        }
        // docs/theory.md §1: W(0) h² = 0.55704 and max|dW/dq| h² = 0.58751 at q = 0.5 in 2D.
        let k1 = WendlandC2::new(1.0, 2);
        assert!((k1.w(0.0) - 0.55704).abs() < 5e-6);
        assert!((k1.dw_dr(0.5).abs() - 0.58751).abs() < 5e-6);
        assert_eq!(k1.w(2.0), 0.0);
        assert_eq!(k1.grad_factor(2.0), 0.0);
    }

    /// The t-form of the pair loops, W = α_d t⁴ (5 - 4t) and F = c t³ with t = 1 - r/2h, is the
    /// kernel of docs/theory.md §1.
    #[test]
    fn t_form_matches_the_kernel() {
        for dim in [2, 3] {
            let k = WendlandC2::new(0.37, dim);
            let (c, inv_h) = k.grad_constants();
            for i in 0..=100 {
                let r = k.support() * i as f64 / 100.0;
                let t = 1.0 - 0.5 * r * inv_h;
                let w = k.w_coeff() * t.powi(4) * (5.0 - 4.0 * t);
                assert!((w - k.w(r)).abs() <= 1e-14 * k.w(0.0), "W at r = {r}");
                assert!((c * t.powi(3) - k.grad_factor(r)).abs() <= 1e-14 * c.abs());
            }
        }
    }

    /// docs/theory.md §1 lattice sums at h/Δx = 2.8: 96 neighbours, Shepard 1.00023, Σ r⊗∇W V = 0.99937 I.
    #[test]
    fn lattice_sums_at_h_over_dx_2_8() {
        let dx = 1.0;
        let k = WendlandC2::new(2.8 * dx, 2);
        let n = 8;
        let mut count = 0;
        let mut shepard = 0.0;
        let mut m = [[0.0f64; 2]; 2];
        for i in -n..=n {
            for j in -n..=n {
                let rj = [i as f64 * dx, j as f64 * dx];
                let r2 = rj[0] * rj[0] + rj[1] * rj[1];
                let v = dx * dx;
                shepard += k.w_r2(r2) * v;
                if r2 > 0.0 && r2 < k.support2() {
                    count += 1;
                }
                // ∇_iW_ij with r_i = 0: F (r_i - r_j) = -F r_j
                let f = k.grad_factor_r2(r2);
                let grad = [-f * rj[0], -f * rj[1]];
                for a in 0..2 {
                    for b in 0..2 {
                        m[a][b] += rj[a] * grad[b] * v;
                    }
                }
            }
        }
        assert_eq!(count, 96);
        assert!((shepard - 1.00023).abs() < 5e-6, "Shepard {shepard}");
        assert!((m[0][0] - 0.99937).abs() < 5e-6, "{m:?}");
        assert!((m[1][1] - 0.99937).abs() < 5e-6);
        assert!(m[0][1].abs() < 1e-14 && m[1][0].abs() < 1e-14);
    }
}
