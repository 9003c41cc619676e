//! The linearised viscous layer 0 < y < H (surface at y = H, no-slip bottom at y = 0) for one
//! Fourier mode cos kx (docs/theory.md §9.2): the Laplace-domain boundary-value matrix,
//! the exact finite-depth damped mode and its residue.
//!
//! For t > 0 the transform of V solves (D² - k²)(s - ν(D² - k²))V̂ = 0 when the start is
//! irrotational, so V̂ = B1 e^{k(y-H)} + B2 e^{-ky} + B3 e^{m(y-H)} + B4 e^{-my}, m = √(k² + s/ν),
//! with the four rows M(s) B = r(s):
//! 1. V(0) = 0; 2. V′(0) = 0; 3. zero shear, 2k² V̂_p(H) + (m² + k²) V̂_r(H) = 0;
//! 4. normal stress and kinematics, (s² + 2νk²s) V̂′_p(H) + 2νk²s V̂′_r(H) + gk² V̂(H)
//!    = s V0′(H) - gk² a0.

use nalgebra::{Matrix4, Vector4};
use num_complex::Complex64 as C;

/// Parameters of the layer (ρ = 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    pub nu: f64,
    pub g: f64,
    pub k: f64,
    pub depth: f64,
}

/// Values, first and second y-derivatives of the four basis functions at one y.
pub type Basis = [[C; 4]; 3];

impl Layer {
    /// m = √(k² + s/ν), principal root (Re m ≥ 0).
    pub fn m(&self, s: C) -> C {
        (C::new(self.k * self.k, 0.0) + s / self.nu).sqrt()
    }

    /// The boundary-value matrix M(s).
    pub fn matrix(&self, s: C) -> Matrix4<C> {
        let (k, h, nu, g) = (self.k, self.depth, self.nu, self.g);
        let m = self.m(s);
        let ekh = C::new((-k * h).exp(), 0.0);
        let emh = (-m * h).exp();
        let one = C::new(1.0, 0.0);
        let kc = C::new(k, 0.0);
        let a = s * s + 2.0 * nu * k * k * s;
        let b = 2.0 * nu * k * k * s;
        let gk2 = C::new(g * k * k, 0.0);
        Matrix4::new(
            // V(0) = 0
            ekh,
            one,
            emh,
            one,
            // V'(0) = 0
            kc * ekh,
            -kc,
            m * emh,
            -m,
            // 2k² V_p(H) + (m² + k²) V_r(H) = 0
            C::new(2.0 * k * k, 0.0),
            C::new(2.0 * k * k, 0.0) * ekh,
            m * m + k * k,
            (m * m + k * k) * emh,
            // (s² + 2νk²s) V_p'(H) + 2νk²s V_r'(H) + gk² V(H)
            a * kc + gk2,
            (-a * kc + gk2) * ekh,
            b * m + gk2,
            (-b * m + gk2) * emh,
        )
    }

    /// Right-hand side r(s) for an irrotational start with surface slope V0′(H) and elevation a0.
    pub fn rhs(&self, s: C, v0p_surface: f64, a0: f64) -> Vector4<C> {
        Vector4::new(
            C::new(0.0, 0.0),
            C::new(0.0, 0.0),
            C::new(0.0, 0.0),
            s * v0p_surface - self.g * self.k * self.k * a0,
        )
    }

    /// Basis functions e^{k(y-H)}, e^{-ky}, e^{m(y-H)}, e^{-my} and their derivatives at y.
    pub fn basis(&self, m: C, y: f64) -> Basis {
        let (k, h) = (self.k, self.depth);
        let e1 = C::new((k * (y - h)).exp(), 0.0);
        let e2 = C::new((-k * y).exp(), 0.0);
        let e3 = (m * (y - h)).exp();
        let e4 = (-m * y).exp();
        let kc = C::new(k, 0.0);
        [
            [e1, e2, e3, e4],
            [kc * e1, -kc * e2, m * e3, -m * e4],
            [kc * kc * e1, kc * kc * e2, m * m * e3, m * m * e4],
        ]
    }

    /// Exact finite-depth no-slip damped mode s1 = -γ + iω_d: Newton on det M(s) from the
    /// deep-water root.
    pub fn root(&self) -> Result<C, super::RootError> {
        let deep = super::deep_water_mode(self.nu, self.g, self.k)?;
        let mut s = C::new(-deep.gamma, deep.omega_d);
        let det = |s: C| self.matrix(s).determinant();
        for _ in 0..60 {
            let d = 1e-7 * s.norm();
            let f = det(s);
            let df = (det(s + d) - det(s - d)) / (2.0 * d);
            let ds = f / df;
            s -= ds;
            if ds.norm() <= 1e-15 * s.norm() {
                return Ok(s);
            }
        }
        Err(super::RootError::NoConvergence {
            nu: self.nu,
            k: self.k,
        })
    }

    /// Residue of B(s) = M(s)⁻¹ r(s) at the simple pole s1: ψ (φᵀ r) / (φᵀ M′ ψ), with ψ and φ the
    /// right and left null vectors of M(s1).
    pub fn residue(&self, s1: C, r: &Vector4<C>) -> Vector4<C> {
        let (psi, phi) = self.null_vectors(s1);
        let d = 1e-6 * s1.norm();
        let dm = (self.matrix(s1 + d) - self.matrix(s1 - d)) / C::new(2.0 * d, 0.0);
        let num = (phi.transpose() * r)[0];
        let den = (phi.transpose() * dm * psi)[0];
        psi * (num / den)
    }

    /// Right and left null vectors of M(s) (from the SVD), M ψ ≈ 0 and φᵀ M ≈ 0.
    pub fn null_vectors(&self, s: C) -> (Vector4<C>, Vector4<C>) {
        let svd = self.matrix(s).svd(true, true);
        let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
        // smallest singular value
        let imin = (0..4)
            .min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))
            .expect("4 values");
        let psi: Vector4<C> = vt.row(imin).transpose().map(|z| z.conj());
        let phi: Vector4<C> = u.column(imin).map(|z| z.conj());
        (psi, phi)
    }
}
