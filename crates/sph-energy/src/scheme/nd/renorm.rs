//! δ-SPH's renormalised gradient in 2 and 3 dimensions (docs/theory.md §0.4).

use crate::particles::Vector;

/// ⟨∇φ⟩ = M⁻¹ s for D = 2 or 3 (Cramer's rule), M = Σ_j V_j r_ji ⊗ ∇_iW_ij; an isolated
/// particle (|det M| ≤ 1e-12 (Σ_a M_aa²)^{D/2}, no neighbours to renormalise with) keeps s.
pub fn renormalised<const D: usize>(m: [[f64; D]; D], s: Vector<D>) -> Vector<D> {
    let tr2: f64 = (0..D).map(|a| m[a][a] * m[a][a]).sum();
    match D {
        2 => {
            let g = crate::scheme::delta::renormalised(
                &[m[0][0], m[0][1], m[1][0], m[1][1]],
                [s[0], s[1]],
            );
            std::array::from_fn(|a| g[a])
        }
        3 => {
            let det3 = |c: [[f64; 3]; 3]| {
                c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1])
                    - c[0][1] * (c[1][0] * c[2][2] - c[1][2] * c[2][0])
                    + c[0][2] * (c[1][0] * c[2][1] - c[1][1] * c[2][0])
            };
            let mm: [[f64; 3]; 3] = std::array::from_fn(|a| std::array::from_fn(|b| m[a][b]));
            let det = det3(mm);
            // (a NaN determinant is singular too)
            if det.abs() <= 1e-12 * tr2.powf(1.5) || det.is_nan() {
                return s;
            }
            // Cramer: column k replaced by s
            std::array::from_fn(|k| {
                let mut c = mm;
                for a in 0..3 {
                    c[a][k] = s[a];
                }
                det3(c) / det
            })
        }
        _ => unreachable!("the scheme runs in 2 or 3 dimensions"),
    }
}
