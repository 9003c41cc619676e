//! Method 2 of the linear reference (docs/theory.md §9.2, method (a)): Chebyshev
//! collocation in y of the linearised problem in its second-order (V, Ω) form, with exact
//! exponential time stepping.
//!
//! Unknowns at the N + 1 Gauss–Lobatto nodes (y_0 = H at the surface, y_N = 0 at the bottom): V_j,
//! Ω_j, and the elevation a. Algebraic rows: (D² - k²)V = kΩ at nodes 1..N, V = V′ = 0 at the
//! bottom, Ω + 2kV = 0 at the surface (zero shear). Dynamic rows: vorticity diffusion
//! Ω_t = ν(Ω″ - k²Ω) at nodes 1..N-2 (the node next to the bottom is released), the normal-stress
//! equation V′_t(H) = νV‴(H) - 3νk²V′(H) - gk²a, and a_t = V(H). The algebraic rows are removed
//! by expressing the state through the dynamic quantities q, giving q′ = G q, advanced exactly with
//! e^{GΔt}. P_ω = -(μL/2)∫Ω² dy (Clenshaw–Curtis) and P_FS = -2μL V(H)V′(H). The dissipation over
//! a step is exact too: ∫₀^Δt e^{Gᵀs} Q e^{Gs} ds = W solves the
//! Sylvester equation Gᵀ W + W G = e^{GᵀΔt} Q e^{GΔt} - Q (solved through the complex Schur form).

use super::mode::Layer;
use super::quadrature::{chebyshev, clenshaw_curtis};
use super::{Series, Start};
use nalgebra::{DMatrix, DVector, Schur};
use num_complex::Complex64 as C;
use std::f64::consts::PI;

/// The discretised problem.
pub struct Collocation {
    pub layer: Layer,
    pub n: usize,
    /// q′ = G q.
    pub g: DMatrix<f64>,
    /// State from dynamic quantities: X = Z q.
    z: DMatrix<f64>,
    y: Vec<f64>,
    d1: DMatrix<f64>,
    w: Vec<f64>,
}

impl Collocation {
    pub fn new(layer: Layer, n: usize) -> Self {
        let (k, nu, g, h) = (layer.k, layer.nu, layer.g, layer.depth);
        let (x, dx) = chebyshev(n);
        let y: Vec<f64> = x.iter().map(|x| 0.5 * h * (x + 1.0)).collect();
        let d1 = dx * (2.0 / h);
        let d2 = &d1 * &d1;
        let w: Vec<f64> = clenshaw_curtis(n).iter().map(|w| 0.5 * h * w).collect();
        let size = 2 * n + 3;
        let (iv, iw, ia) = (0usize, n + 1, 2 * n + 2);
        let mut a = DMatrix::<f64>::zeros(size, size);
        let mut f = DMatrix::<f64>::zeros(n, size);
        let mut row = 0;
        // (D² - k²) V - k Ω = 0 at nodes 1..N (the surface node's Ω is fixed by the shear row)
        for j in 1..=n {
            for c in 0..=n {
                a[(row, iv + c)] = d2[(j, c)];
            }
            a[(row, iv + j)] -= k * k;
            a[(row, iw + j)] = -k;
            row += 1;
        }
        // bottom: V_N = 0, (D V)_N = 0
        a[(row, iv + n)] = 1.0;
        row += 1;
        for c in 0..=n {
            a[(row, iv + c)] = d1[(n, c)];
        }
        row += 1;
        // surface: Ω_0 + 2k V_0 = 0
        a[(row, iw)] = 1.0;
        a[(row, iv)] = 2.0 * k;
        row += 1;
        // dynamic quantities q: Ω_1..Ω_{N-2}, (DV)_0, a
        let mut drow = 0;
        for j in 1..n - 1 {
            a[(row, iw + j)] = 1.0;
            for c in 0..=n {
                f[(drow, iw + c)] = nu * d2[(j, c)];
            }
            f[(drow, iw + j)] -= nu * k * k;
            row += 1;
            drow += 1;
        }
        // νV‴ - 3νk²V′ with V‴ = (kΩ + k²V)′ = kΩ′ + k²V′: ν k Ω′(H) - 2νk² V′(H)
        for c in 0..=n {
            a[(row, iv + c)] = d1[(0, c)];
            f[(drow, iv + c)] = -2.0 * nu * k * k * d1[(0, c)];
            f[(drow, iw + c)] = nu * k * d1[(0, c)];
        }
        f[(drow, ia)] = -g * k * k;
        row += 1;
        drow += 1;
        a[(row, ia)] = 1.0;
        f[(drow, iv)] = 1.0;
        row += 1;
        debug_assert_eq!(row, size);
        let mut rhs = DMatrix::<f64>::zeros(size, n);
        for i in 0..n {
            rhs[(n + 3 + i, i)] = 1.0;
        }
        let z = a.lu().solve(&rhs).expect("collocation system is regular");
        let gm = &f * &z;
        Self {
            layer,
            n,
            g: gm,
            z,
            y,
            d1,
            w,
        }
    }

    /// Quadratic forms (on the full state X) of E_K, E_P, P_ω and P_FS, mapped to q.
    fn forms(&self) -> [DMatrix<f64>; 4] {
        let n = self.n;
        let (k, nu, g) = (self.layer.k, self.layer.nu, self.layer.g);
        let l = 2.0 * PI / k;
        let size = 2 * n + 3;
        let wd = DMatrix::from_diagonal(&DVector::from_vec(self.w.clone()));
        let mut qk = DMatrix::<f64>::zeros(size, size);
        let mut qp = DMatrix::<f64>::zeros(size, size);
        let mut qo = DMatrix::<f64>::zeros(size, size);
        let mut qfs = DMatrix::<f64>::zeros(size, size);
        let vk = (self.d1.transpose() * &wd * &self.d1) / (k * k) + &wd;
        qk.view_mut((0, 0), (n + 1, n + 1))
            .copy_from(&(vk * (0.25 * l)));
        qo.view_mut((n + 1, n + 1), (n + 1, n + 1))
            .copy_from(&(wd * (-0.5 * nu * l)));
        qp[(2 * n + 2, 2 * n + 2)] = 0.25 * l * g;
        // P_FS = -2μL V(H) V′(H) (symmetrised form; the surface is node 0). The volume form of
        // P_D is not used: with the surface vorticity layer it converges more slowly than the
        // boundary form, and P_D = P_ω + P_FS holds for the continuous problem.
        for c in 0..=n {
            qfs[(0, c)] -= nu * l * self.d1[(0, c)];
            qfs[(c, 0)] -= nu * l * self.d1[(0, c)];
        }
        let map = |q: DMatrix<f64>| self.z.transpose() * q * &self.z;
        [map(qk), map(qp), map(qo), map(qfs)]
    }

    /// Initial dynamic quantities: Ω at nodes 1..N-2, V′(H), a.
    fn initial(&self, start: Start) -> Result<DVector<f64>, super::RootError> {
        let n = self.n;
        let lay = &self.layer;
        let (k, h) = (lay.k, lay.depth);
        let mut q = DVector::zeros(n);
        match start {
            Start::Irrotational => {
                // interior Ω = 0, V′(H) = V0′(H) = ω0 k coth kH, a = 0 (docs/theory.md §9.2)
                let omega0 = (lay.g * k * (k * h).tanh()).sqrt();
                q[n - 2] = omega0 * k / (k * h).tanh();
            }
            Start::NormalMode => {
                let s1 = lay.root()?;
                let (psi, _) = lay.null_vectors(s1);
                let m1 = lay.m(s1);
                let dot =
                    |b: &[C; 4]| b[0] * psi[0] + b[1] * psi[1] + b[2] * psi[2] + b[3] * psi[3];
                let bh = lay.basis(m1, h);
                let c = C::new(0.0, 1.0) * s1 / dot(&bh[0]);
                for j in 1..n - 1 {
                    let b = lay.basis(m1, self.y[j]);
                    let om = c * (dot(&b[2]) - k * k * dot(&b[0])) / k;
                    q[j - 1] = om.re;
                }
                q[n - 2] = (c * dot(&bh[1])).re;
            }
        }
        Ok(q)
    }

    /// The series on t_n = n dt, n = 0..=steps, normalised by the initial E_K of the discrete
    /// state.
    pub fn series(&self, start: Start, dt: f64, steps: usize) -> Result<Series, super::RootError> {
        let [qk, qp, qo, qfs] = self.forms();
        let gdt = &self.g * dt;
        let phi = gdt.exp();
        let w_o = sylvester(&self.g, &(phi.transpose() * &qo * &phi - &qo));
        let w_fs = sylvester(&self.g, &(phi.transpose() * &qfs * &phi - &qfs));
        let mut q = self.initial(start)?;
        let quad = |m: &DMatrix<f64>, q: &DVector<f64>| (q.transpose() * m * q)[0];
        let e0 = quad(&qk, &q) + quad(&qp, &q);
        let mut s = Series::default();
        let (mut dom, mut dfs) = (0.0, 0.0);
        s.push(0.0, quad(&qk, &q) / e0, quad(&qp, &q) / e0, 0.0, 0.0);
        for n in 1..=steps {
            dom += quad(&w_o, &q);
            dfs += quad(&w_fs, &q);
            q = &phi * &q;
            s.push(
                n as f64 * dt,
                quad(&qk, &q) / e0,
                quad(&qp, &q) / e0,
                dom / e0,
                dfs / e0,
            );
        }
        Ok(s)
    }

    /// Eigenvalues of G.
    pub fn eigenvalues(&self) -> Vec<C> {
        self.g.complex_eigenvalues().iter().copied().collect()
    }
}

/// Solve Gᵀ W + W G = R for W (real), through the complex Schur form G = U T Uᴴ:
/// with W = Ū X Uᴴ, Tᵀ X + X T = Uᵀ R U, solved element by element (T upper triangular).
pub fn sylvester(g: &DMatrix<f64>, r: &DMatrix<f64>) -> DMatrix<f64> {
    let n = g.nrows();
    let gc = g.map(|x| C::new(x, 0.0));
    let (u, t) = Schur::new(gc).unpack();
    let rc = r.map(|x| C::new(x, 0.0));
    let ct = u.transpose() * rc * &u;
    let mut x = DMatrix::<C>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            let mut v = ct[(i, j)];
            for p in 0..i {
                v -= t[(p, i)] * x[(p, j)];
            }
            for q in 0..j {
                v -= x[(i, q)] * t[(q, j)];
            }
            x[(i, j)] = v / (t[(i, i)] + t[(j, j)]);
        }
    }
    let w = u.map(|z| z.conj()) * x * u.adjoint();
    w.map(|z| z.re)
}
