//! The diagnostics' fused pass: in one sweep over the neighbours of a point, the sums of its MLS
//! gradient ([`Moments`], eq. IV.35) and of step 1 of the free-surface detector ([`Step1`]),
//! vectorised on [`F64x4`] lanes. The scalar bodies are [`Moments::add`] and [`Step1::add`]
//! (called point by point by [`super::mls::gradient_at`] and
//! [`super::free_surface::detect_at`]); this pass is tested against them.

use super::free_surface::Step1;
use super::mls::Moments;
use crate::kernel::WendlandC2;
use crate::lanes::{F64x4, M64x4, lane_sum, load};
use crate::neighbours::CellList;
use crate::scheme::LANES;

/// Point data of the diagnostic cloud in cell order (structure of arrays).
#[derive(Debug, Default)]
pub(super) struct CloudSorted {
    pub(super) x: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) ux: Vec<f64>,
    pub(super) uz: Vec<f64>,
    pub(super) vol: Vec<f64>,
}

impl CloudSorted {
    pub(super) fn clear(&mut self) {
        for v in [
            &mut self.x,
            &mut self.z,
            &mut self.ux,
            &mut self.uz,
            &mut self.vol,
        ] {
            v.clear();
        }
    }

    pub(super) fn push(&mut self, q: [f64; 2], u: [f64; 2], vol: f64) {
        self.x.push(q[0]);
        self.z.push(q[1]);
        self.ux.push(u[0]);
        self.uz.push(u[1]);
        self.vol.push(vol);
    }
}

/// Constants of the fused pass.
pub(super) struct FusedConst {
    support2: f64,
    /// 1/(2h)
    half_inv_h: f64,
    /// -1/h
    neg_inv_h: f64,
    /// α_d of W = α_d t⁴ (5 - 4t) and c of F = c t³ (t = 1 - r/2h), applied per point
    w_coeff: f64,
    grad_coeff: f64,
}

impl FusedConst {
    pub(super) fn new(kernel: &WendlandC2, support2: f64) -> Self {
        let (grad_coeff, inv_h) = kernel.grad_constants();
        FusedConst {
            support2,
            half_inv_h: 0.5 * inv_h,
            neg_inv_h: -inv_h,
            w_coeff: kernel.w_coeff(),
            grad_coeff,
        }
    }
}

/// Defines one instruction-set form of the fused pass (attributes, name); the whole body is
/// expanded in each form, as for the fluid pair pass, so that its closures are compiled for the
/// form's features.
///
/// The sums at point `k` (cell order) over its neighbours, j = k included, in windows of
/// [`LANES`] contiguous points of the trimmed stencil rows; lanes outside the support or outside
/// the row add exact zeros. With r_ij = r_i - r_j and t = 1 - |r_ij|/2h (docs/theory.md §1, §6,
/// §7): W_ij V_j = α t⁴ (5 - 4t) V_j, F V_j = c t³ V_j, q_ij = [1, -r_ij/h], and
///   M += W V q qᵀ, S_a += u_a W V q              (MLS moments, eq. IV.35)
///   L⁻¹ -= F V r_ij ⊗ r_ij, Σ∇W V += F V r_ij    (detector step 1)
/// the constants α and c applied once per point.
macro_rules! point_sums_form {
    ($(#[$attr:meta])* fn $name:ident) => {
        $(#[$attr])*
        fn $name(k: usize, cs: &CloudSorted, cells: &CellList, c: &FusedConst) -> (Moments, Step1) {
            let sp = F64x4::splat;
            let (support2, half_inv_h, neg_inv_h) =
                (sp(c.support2), sp(c.half_inv_h), sp(c.neg_inv_h));
            let (five, four) = (sp(5.0), sp(4.0));
            let lane = F64x4::new([0.0, 1.0, 2.0, 3.0]);
            let z0 = F64x4::ZERO;
            let mut acc = FusedLanes::default();
            let len = cs.x.len();
            let p = [cs.x[k], cs.z[k]];
            let pw = cells.wrapped(p);
            cells.for_each_cell(p, |range, shift| {
                let (px, pz) = (sp(pw[0] - shift[0]), sp(pw[1] - shift[1]));
                let FusedLanes { m, s, l, g } = &mut acc;
                let mut window = |[x, z, ux, uz, vol]: [F64x4; 5], valid: M64x4| {
                    let (rx, rz) = (px - x, pz - z);
                    let r2 = rx * rx + rz * rz;
                    let inside = r2.simd_lt(support2) & valid;
                    let t = F64x4::ONE - r2.sqrt() * half_inv_h;
                    let f = inside.select(t * t * t, z0) * vol;
                    let w = f * t * (five - four * t);
                    let (q1, q2) = (rx * neg_inv_h, rz * neg_inv_h);
                    let (wq1, wq2) = (w * q1, w * q2);
                    m[0] += w;
                    m[1] += wq1;
                    m[2] += wq2;
                    m[3] += wq1 * q1;
                    m[4] += wq1 * q2;
                    m[5] += wq2 * q2;
                    for (sa, u) in s.iter_mut().zip([ux, uz]) {
                        sa[0] += w * u;
                        sa[1] += wq1 * u;
                        sa[2] += wq2 * u;
                    }
                    let (fx, fz) = (f * rx, f * rz);
                    l[0] -= fx * rx;
                    l[1] -= fx * rz;
                    l[2] -= fz * rz;
                    g[0] += fx;
                    g[1] += fz;
                };
                if len < LANES {
                    // fewer points than lanes: one by one, the other lanes masked
                    let first = lane.simd_lt(F64x4::ONE);
                    for j in range {
                        let pick = |v: &[f64]| sp(v[j]);
                        window(
                            [pick(&cs.x), pick(&cs.z), pick(&cs.ux), pick(&cs.uz), pick(&cs.vol)],
                            first,
                        );
                    }
                    return;
                }
                let (start, end) = (range.start, range.end);
                let mut j = start;
                while j < end {
                    // the window [o, o + LANES) inside the arrays; its lanes outside [j, end)
                    // were done by the previous window or lie beyond the row
                    let o = j.min(end.max(LANES) - LANES);
                    let valid = lane.simd_ge(sp((j - o) as f64)) & lane.simd_lt(sp((end - o) as f64));
                    window(
                        [
                            load(&cs.x, o),
                            load(&cs.z, o),
                            load(&cs.ux, o),
                            load(&cs.uz, o),
                            load(&cs.vol, o),
                        ],
                        valid,
                    );
                    j = o + LANES;
                }
            });
            acc.finish(c)
        }
    };
}

/// Per-lane sums of the fused pass: the MLS moments M (six entries) and S_a, the detector's
/// L⁻¹ (three entries) and Σ ∇W V, all without their kernel constant.
#[derive(Default)]
struct FusedLanes {
    m: [F64x4; 6],
    s: [[F64x4; 3]; 2],
    l: [F64x4; 3],
    g: [F64x4; 2],
}

impl FusedLanes {
    /// The point's sums: lanes summed, kernel constants applied.
    #[inline(always)]
    fn finish(&self, c: &FusedConst) -> (Moments, Step1) {
        let (a, gc) = (c.w_coeff, c.grad_coeff);
        let mo = Moments {
            m: self.m.map(|v| a * lane_sum(v)),
            s: self.s.map(|r| r.map(|v| a * lane_sum(v))),
        };
        let s1 = Step1::from_sums(
            self.l.map(|v| gc * lane_sum(v)),
            self.g.map(|v| gc * lane_sum(v)),
        );
        (mo, s1)
    }
}

point_sums_form!(
    /// The fused pass compiled for x86-64-v3 (AVX2 and friends): each [`F64x4`] is one register.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn point_sums_avx2
);

point_sums_form!(
    /// The fused pass in the crate's baseline instruction set (SSE2 on x86-64).
    fn point_sums_baseline
);

/// The fused sums at point `k` (cell order), in the AVX2 form when `avx2` (see
/// [`crate::lanes::SimdForm`]); both forms give bitwise the same sums.
#[inline]
pub(super) fn point_sums(
    k: usize,
    cs: &CloudSorted,
    cells: &CellList,
    c: &FusedConst,
    avx2: bool,
) -> (Moments, Step1) {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is true only where `SimdForm::avx2` has checked at run time that the CPU
        // has every feature the function is compiled for (docs/performance.md: the AVX2 form's
        // gain).
        return unsafe { point_sums_avx2(k, cs, cells, c) };
    }
    let _ = avx2;
    point_sums_baseline(k, cs, cells, c)
}
