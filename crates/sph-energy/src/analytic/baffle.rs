//! The first sloshing frequency of a rectangular tank with a thin vertical baffle, by linear
//! potential theory solved with bilinear finite elements (docs/theory.md §10.5): the reference
//! the SPH plates (§3.4) are checked against where no closed form exists.
//!
//! The potential φ of a mode e^{iωt} satisfies ∇²φ = 0 in the liquid, ∂φ/∂n = 0 on the walls and
//! on both faces of the baffle, and ∂φ/∂z = (ω²/g) φ on the free surface. With bilinear
//! elements on an n_x × n_z grid (the baffle a cut: the nodes on it below its top are doubled,
//! one copy for the elements on each side) this is K φ = λ M φ, K the Laplacian's stiffness, M
//! the mass of the surface's linear elements, λ = ω²/g; the interior is eliminated (the Schur
//! complement S = K_ss − K_si K_ii⁻¹ K_is) and S v = λ M v solved on the surface nodes. The
//! eigenvalues converge as h² (tested against ω² = g k tanh kd without a baffle).

use nalgebra::{DMatrix, SymmetricEigen};

/// A tank L × d with a baffle at x = `x_b` from the floor to the height `h_b` (0: none; ≥ d:
/// through the surface, two tanks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaffledTank {
    pub breadth: f64,
    pub depth: f64,
    pub g: f64,
    pub x_b: f64,
    pub h_b: f64,
}

impl BaffledTank {
    /// ω of the first sloshing mode on an `nx` × `nz` grid (the baffle moved to the nearest
    /// grid line).
    pub fn omega1(&self, nx: usize, nz: usize) -> f64 {
        let mesh = self.mesh(nx, nz);
        let (k, m) = mesh.assemble();
        (self.g * smallest_sloshing_eigenvalue(&k, &m, &mesh.surface)).sqrt()
    }

    /// The grid's node numbers, the baffle's cut doubling the nodes on it below its top.
    fn mesh(&self, nx: usize, nz: usize) -> Mesh {
        let (hx, hz) = (self.breadth / nx as f64, self.depth / nz as f64);
        let ib = (self.x_b / hx).round() as usize;
        // nodes j < jb on the line i = ib are cut (the tip node jb joins the two sides)
        let jb = if self.h_b <= 0.0 {
            0
        } else if self.h_b >= self.depth {
            nz + 1
        } else {
            (self.h_b / hz).round() as usize
        };
        let cut = |i: usize, j: usize| i == ib && j < jb && ib > 0 && ib < nx;
        // node numbers: (i, j) row by row; a cut node's right copy gets a number of its own
        let mut id = vec![[usize::MAX; 2]; (nx + 1) * (nz + 1)];
        let mut n = 0;
        let mut surface = Vec::new();
        for j in 0..=nz {
            for i in 0..=nx {
                let k = j * (nx + 1) + i;
                id[k][0] = n;
                n += 1;
                id[k][1] = if cut(i, j) {
                    n += 1;
                    n - 1
                } else {
                    id[k][0]
                };
                if j == nz {
                    surface.push(id[k][0]);
                    if id[k][1] != id[k][0] {
                        surface.push(id[k][1]);
                    }
                }
            }
        }
        Mesh {
            nx,
            nz,
            hx,
            hz,
            ib,
            id,
            n,
            surface,
        }
    }

    /// [`BaffledTank::omega1`] extrapolated from the grids of `nz` and 2 `nz` cells over the
    /// depth (square cells): ω² converges as h², so (4 ω²_{h/2} − ω²_h)/3.
    pub fn omega1_extrapolated(&self, nz: usize) -> f64 {
        let nx = |nz: usize| ((self.breadth / self.depth) * nz as f64).round() as usize;
        let (w1, w2) = (self.omega1(nx(nz), nz), self.omega1(nx(2 * nz), 2 * nz));
        ((4.0 * w2 * w2 - w1 * w1) / 3.0).sqrt()
    }
}

/// The finite-element grid of a [`BaffledTank`]: `id[k]` the numbers of node k = j (nx + 1) + i
/// as the elements on its left and right see it (two where the baffle cuts).
struct Mesh {
    nx: usize,
    nz: usize,
    hx: f64,
    hz: f64,
    ib: usize,
    id: Vec<[usize; 2]>,
    n: usize,
    surface: Vec<usize>,
}

impl Mesh {
    /// The stiffness K of the Laplacian and the mass M of the surface's linear elements.
    fn assemble(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let Mesh {
            nx,
            nz,
            hx,
            hz,
            ib,
            ref id,
            n,
            ..
        } = *self;
        // the node of (i, j) as the element with lower-left corner at column ie sees it
        let node =
            |i: usize, j: usize, ie: usize| id[j * (nx + 1) + i][usize::from(i == ib && ie == ib)];
        let mut k = DMatrix::<f64>::zeros(n, n);
        let mut m = DMatrix::<f64>::zeros(n, n);
        let (a, b) = (hz / (6.0 * hx), hx / (6.0 * hz));
        // bilinear element, local nodes (0,0), (1,0), (1,1), (0,1)
        let kx = [
            [2.0, -2.0, -1.0, 1.0],
            [-2.0, 2.0, 1.0, -1.0],
            [-1.0, 1.0, 2.0, -2.0],
            [1.0, -1.0, -2.0, 2.0],
        ];
        let kz = [
            [2.0, 1.0, -1.0, -2.0],
            [1.0, 2.0, -2.0, -1.0],
            [-1.0, -2.0, 2.0, 1.0],
            [-2.0, -1.0, 1.0, 2.0],
        ];
        for je in 0..nz {
            for ie in 0..nx {
                let nodes = [
                    node(ie, je, ie),
                    node(ie + 1, je, ie),
                    node(ie + 1, je + 1, ie),
                    node(ie, je + 1, ie),
                ];
                for p in 0..4 {
                    for q in 0..4 {
                        k[(nodes[p], nodes[q])] += a * kx[p][q] + b * kz[p][q];
                    }
                }
            }
        }
        for ie in 0..nx {
            let (p, q) = (node(ie, nz, ie), node(ie + 1, nz, ie));
            m[(p, p)] += hx / 3.0;
            m[(q, q)] += hx / 3.0;
            m[(p, q)] += hx / 6.0;
            m[(q, p)] += hx / 6.0;
        }
        (k, m)
    }
}

/// The smallest non-zero λ of K φ = λ M φ: the interior eliminated (the Schur complement onto
/// the surface nodes), S v = λ M v solved as a symmetric problem; λ = 0 are the constants (one
/// per compartment).
fn smallest_sloshing_eigenvalue(k: &DMatrix<f64>, m: &DMatrix<f64>, surface: &[usize]) -> f64 {
    let n = k.nrows();
    let inner: Vec<usize> = (0..n).filter(|v| !surface.contains(v)).collect();
    let pick = |mat: &DMatrix<f64>, rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |r, c| mat[(rows[r], cols[c])])
    };
    let kii = pick(k, &inner, &inner);
    let kis = pick(k, &inner, surface);
    let kss = pick(k, surface, surface);
    let chol = kii
        .cholesky()
        .expect("the interior stiffness is positive definite");
    let s = &kss - kis.transpose() * chol.solve(&kis);
    let mss = pick(m, surface, surface);
    // S v = λ M v as the symmetric L⁻¹ S L⁻ᵀ, M = L Lᵀ
    let l = mss
        .cholesky()
        .expect("the surface mass is positive definite")
        .l();
    let li = l.clone().try_inverse().expect("invertible");
    let a_sym = &li * s * li.transpose();
    let a_sym = (&a_sym + a_sym.transpose()) * 0.5;
    let mut lambda: Vec<f64> = SymmetricEigen::new(a_sym)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    lambda.sort_by(f64::total_cmp);
    let top = lambda.last().copied().unwrap_or(1.0).abs();
    // the constants (one per compartment) have λ = 0
    lambda
        .into_iter()
        .find(|&v| v > 1e-9 * top)
        .expect("a sloshing mode")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without a baffle the elements converge on ω² = g k tanh kd (k = π/L) as h², and the
    /// extrapolation is within 1e-4; a baffle through the surface at the middle makes two tanks
    /// of half the width; a low baffle lowers ω₁ a little, a high one more.
    #[test]
    fn the_elements_give_the_tank_modes() {
        let tank = |h_b: f64| BaffledTank {
            breadth: 1.0,
            depth: 0.5,
            g: 1.0,
            x_b: 0.5,
            h_b,
        };
        let exact = |l: f64| {
            let k = std::f64::consts::PI / l;
            (k * (k * 0.5f64).tanh()).sqrt()
        };
        let (e1, e2) = (
            (tank(0.0).omega1(20, 10) / exact(1.0) - 1.0).abs(),
            (tank(0.0).omega1(40, 20) / exact(1.0) - 1.0).abs(),
        );
        assert!(e2 < e1 / 3.5 && e2 < 1e-3, "{e1} {e2}");
        assert!((tank(0.0).omega1_extrapolated(10) / exact(1.0) - 1.0).abs() < 1e-4);
        assert!((tank(1.0).omega1_extrapolated(10) / exact(0.5) - 1.0).abs() < 1e-4);
        let (low, high) = (
            tank(0.2).omega1_extrapolated(10),
            tank(0.4).omega1_extrapolated(10),
        );
        eprintln!(
            "ω₁: no baffle {:.5}, h_b 0.2 {low:.5}, 0.3 {:.5}, 0.4 {high:.5}, through {:.5}",
            exact(1.0),
            tank(0.3).omega1_extrapolated(10),
            exact(0.5)
        );
        assert!(
            low < exact(1.0) && high < low,
            "{low} {high} {}",
            exact(1.0)
        );
    }
}
