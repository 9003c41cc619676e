//! δ-SPH density diffusion (Antuono, Colagrossi, Marrone & Molteni 2010, CPC 181; Antuono et
//! al. 2012, CPC 183; Marrone et al. 2011, CMAME 200; docs/theory.md §0.4), an option that is
//! off by default (the paper's scheme has none):
//!
//!   D_i = δ h c0 Σ_j V_j ψ_ij·∇_iW_ij,
//!   ψ_ij = 2(ρ_j − ρ_i) r_ji/|r_ji|² − (⟨∇ρ⟩_i^L + ⟨∇ρ⟩_j^L),
//!   ⟨∇ρ⟩_i^L = Σ_j (ρ_j − ρ_i) L_i ∇_iW_ij V_j,  L_i = [Σ_j V_j r_ji ⊗ ∇_iW_ij]⁻¹,
//!
//! added to Dρ_i/Dt over the fluid neighbours. Its power Σ m_i (p_i/ρ_i²) D_i (P_δ, Antuono,
//! Marrone, Colagrossi & Bouscasse 2015, CMAME 289) is a term of the energy budget of its own.
//! With ∇_iW_ij = F(r) r_ij, the pair term is V_j F [−2(ρ_j − ρ_i) − (⟨∇ρ⟩_i + ⟨∇ρ⟩_j)·r_ij]
//! ([`super::equations::delta_pair`]).

use super::fluid_pairs;
use super::workspace::{FluidSorted, Workspace};
use crate::domain::geometry::Occluders;
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use rayon::prelude::*;

/// Points per parallel chunk.
pub(super) const CHUNK: usize = 256;

/// Fill the fluid data's ⟨∇ρ⟩^L (cell order) and set `ws.delta_factor` from `coef` = δ h c0:
/// the first of δ-SPH's two passes, the second (the diffusion D_i) being a term of the fluid
/// pair pass. The sums of M_i and of the unrenormalised gradient come from a symmetric pass
/// (each pair once, for both points, vectorised: [`fluid_pairs::gradient_pass`]), with the
/// pairs a plate cuts taken out again; each point then solves its 2×2 system. `avx2` selects
/// the AVX2 form.
pub(super) fn gradients(
    ws: &mut Workspace,
    kernel: &WendlandC2,
    coef: f64,
    occ: Option<&Occluders>,
    avx2: bool,
) {
    fluid_pairs::gradient_pass(ws, kernel, avx2);
    if let Some(occ) = occ {
        fluid_pairs::cut_gradient(ws, kernel, occ);
    }
    let n = ws.fluid_cells.len();
    let c = kernel.grad_constants().0;
    let (mut gx, mut gz) = (
        std::mem::take(&mut ws.fluid.gx),
        std::mem::take(&mut ws.fluid.gz),
    );
    gx.resize(n, 0.0);
    gz.resize(n, 0.0);
    let (acc, up, vol) = (&ws.grad_acc, &ws.grad_acc_up, &ws.fluid.vol);
    gx.par_chunks_mut(CHUNK)
        .zip(gz.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(ch, (ox, oz))| {
            for (t, (gx, gz)) in ox.iter_mut().zip(oz.iter_mut()).enumerate() {
                let i = ch * CHUNK + t;
                // the sums are weighted by V_i V_j t³: M = −(c/V_i) Σ r ⊗ r, s = (c/V_i) Σ Δρ r
                let sum = acc.at(i, up);
                let f = c / vol[i];
                let (mxx, mxz, mzz) = (-f * sum.drho, -f * sum.a[0], -f * sum.a[1]);
                let g = renormalised(&[mxx, mxz, mxz, mzz], [f * sum.heat, f * sum.diff]);
                (*gx, *gz) = (g[0], g[1]);
            }
        });
    ws.fluid.gx = gx;
    ws.fluid.gz = gz;
    ws.delta_factor = Some(coef * c);
}

/// ⟨∇φ⟩ = M⁻¹ s from the sums M = Σ_j V_j r_ji ⊗ ∇_iW_ij (row-major, symmetric) and
/// s = Σ_j (φ_j − φ_i) V_j ∇_iW_ij; an isolated particle (no neighbours to renormalise with)
/// keeps the plain gradient s.
#[inline]
pub(super) fn renormalised(m: &[f64; 4], s: [f64; 2]) -> [f64; 2] {
    let det = m[0] * m[3] - m[1] * m[2];
    if det.abs() > 1e-12 * (m[0] * m[0] + m[3] * m[3]) && det != 0.0 {
        [
            (m[3] * s[0] - m[1] * s[1]) / det,
            (m[0] * s[1] - m[2] * s[0]) / det,
        ]
    } else {
        s
    }
}

/// `f(j, r_ij, V_j F(r))` for every fluid neighbour j ≠ i of point i (cell order) that no plate
/// of `occ` cuts off.
#[inline]
pub(super) fn neighbours(
    fs: &FluidSorted,
    cells: &CellList,
    kernel: &WendlandC2,
    occ: Option<&Occluders>,
    i: usize,
    mut f: impl FnMut(usize, [f64; 2], f64),
) {
    let support2 = cells.support2();
    let occ = occ.filter(|o| o.near([fs.x[i], fs.z[i]]));
    cells.for_each_cell([fs.x[i], fs.z[i]], |range, shift| {
        let (px, pz) = (fs.x[i] - shift[0], fs.z[i] - shift[1]);
        for j in range {
            let r = [px - fs.x[j], pz - fs.z[j]];
            let r2 = r[0] * r[0] + r[1] * r[1];
            if r2 >= support2 || r2 == 0.0 {
                continue;
            }
            if occ.is_some_and(|o| o.blocked([px, pz], [fs.x[j], fs.z[j]])) {
                continue;
            }
            f(j, r, fs.vol[j] * kernel.grad_factor(r2.sqrt()));
        }
    });
}
