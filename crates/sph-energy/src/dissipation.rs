//! Decomposition of the viscous dissipation (paper §III-B, §IV-C/D; spec `methods.md` §7):
//! the enstrophy term P_ω^MLS, the free-surface term P_FS^MLS (eq. IV.36) and, by subtraction from
//! the exact SPH budget, P_FS^sub = P_{D+B}^SPH - P_ω^MLS (eq. IV.37).
//!
//! These are diagnostics: they read the state and never change it.

use crate::boundary::mirror::{GhostParams, Ghosts, build_ghosts};
use crate::free_surface::{Class, Step1, SurfaceInfo, classify};
use crate::kernel::WendlandC2;
use crate::lanes::{lane_sum, load};
use crate::mls::{Gradient, Moments};
use crate::neighbours::{CellList, NeighbourError};
use crate::particles::State;
use crate::particles::Vec2;
use crate::scheme::{LANES, Scheme};
use rayon::prelude::*;
use wide::f64x4;

// The diagnostics keep `wide`'s f64x4 (the SSE2 instructions chosen when the crate is compiled):
// on `simd::F64x4` their windows took 15–17.5 ms against 9–13 ms per evaluation (10⁴ particles,
// one thread, measured), unlike the pair pass, which runs as fast on either.

/// Which product enters the free-surface integrand. `Standard` is (⟨∇u⟩u)_a = Σ_b ∂u_a/∂x_b u_b,
/// i.e. n·(u·∇)u (spec §8.2); `Transposed` is the wrong one, kept so that a test can show that it
/// breaks the agreement of P_FS^MLS with P_FS^sub.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Convention {
    #[default]
    Standard,
    Transposed,
}

/// Summed powers of one diagnostic evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DissipationPowers {
    /// P_ω^MLS = -μ Σ_i ⟨ω⟩_i² V_i over fluid particles (eq. III.22 discretised).
    pub p_omega: f64,
    /// P_FS^MLS = 2μ Σ_{k∈FS} [⟨div u⟩_k (u_k·n_k) - n_k·(⟨∇u⟩_k u_k)] ΔS_k, ΔS_k = V_k^{1/d} (IV.36).
    pub p_fs_mls: f64,
    /// P_B^MLS = -2μ Σ_i ⟨div u⟩_i² V_i (spec §0.3), for reporting.
    pub p_bulk: f64,
    /// Free-surface particles found.
    pub n_surface: usize,
    /// Particles whose MLS moment matrix was ill-conditioned (skipped, reported).
    pub n_mls_flagged: usize,
}

/// Per-particle diagnostic fields (for snapshots).
#[derive(Debug, Clone, Default)]
pub struct ParticleFields {
    pub gradient: Vec<Gradient>,
    pub surface: Vec<SurfaceInfo>,
}

/// Reusable storage of the diagnostics (independent of the scheme's workspace).
#[derive(Debug, Default)]
pub struct Diagnostics {
    ghosts: Ghosts,
    /// Cell list over the fluid particles and then the ghosts (`pos`).
    cells: CellList,
    pos: Vec<Vec2>,
    pub fields: ParticleFields,
    /// The cloud's point data in cell order, for the fused pass.
    sorted: CloudSorted,
}

/// Point data of the diagnostic cloud in cell order (structure of arrays).
#[derive(Debug, Default)]
struct CloudSorted {
    x: Vec<f64>,
    z: Vec<f64>,
    ux: Vec<f64>,
    uz: Vec<f64>,
    vol: Vec<f64>,
}

impl Diagnostics {
    /// Evaluate MLS gradients, free-surface detection and the dissipation powers of `state`.
    ///
    /// The cloud holds the fluid particles, their periodic images (through the cell list) and the
    /// wall ghosts with the velocity the viscous term sees (-u at a no-slip wall), so that the wall
    /// boundary layer enters ⟨ω⟩ and wall-adjacent particles are not taken for free surface.
    pub fn evaluate(
        &mut self,
        scheme: &Scheme,
        state: &State,
        convention: Convention,
    ) -> Result<DissipationPowers, NeighbourError> {
        let ph = scheme.physics;
        let kernel = scheme.kernel;
        let n = state.len();
        let p: Vec<f64> = state.rho.iter().map(|&r| ph.pressure(r)).collect();
        build_ghosts(
            &scheme.domain.walls(),
            &GhostParams {
                support: kernel.support(),
                rho0: ph.rho0,
                c0: ph.c0,
                gravity: ph.gravity,
            },
            &state.pos,
            &state.vel,
            &p,
            &state.mass,
            &mut self.ghosts,
        );
        self.pos.clear();
        self.pos.extend_from_slice(&state.pos);
        self.pos.extend_from_slice(&self.ghosts.pos);
        self.cells
            .build(&self.pos, &scheme.domain, kernel.support())?;
        // the cloud's data in cell order (positions wrapped into the box): velocity (the ghosts'
        // viscous one) and volume V = m/ρ
        let (order, rank) = (self.cells.order(), self.cells.rank());
        let (g, cs) = (&self.ghosts, &mut self.sorted);
        for v in [&mut cs.x, &mut cs.z, &mut cs.ux, &mut cs.uz, &mut cs.vol] {
            v.clear();
        }
        for (k, &j) in order.iter().enumerate() {
            let q = self.cells.sorted_positions()[k];
            let (u, vol) = if j < n {
                (state.vel[j], state.mass[j] / state.rho[j])
            } else {
                let j = j - n;
                (g.vel_viscous[j], g.mass[j] / g.rho[j])
            };
            cs.x.push(q[0]);
            cs.z.push(q[1]);
            cs.ux.push(u[0]);
            cs.uz.push(u[1]);
            cs.vol.push(vol);
        }
        // One pass over the neighbours of each fluid particle for the MLS moments and the
        // detector's step 1, step 2 only for the candidates; in parallel over fixed chunks of the
        // particles, written in place into the per-particle fields.
        let (cs, cells) = (&self.sorted, &self.cells);
        let c = FusedConst::new(&kernel, cells.support2());
        let avx2 = scheme.simd.avx2();
        let fields = &mut self.fields;
        fields.gradient.resize(n, Gradient::default());
        fields.surface.resize(
            n,
            SurfaceInfo {
                lambda: 0.0,
                normal: [0.0, 0.0],
                class: Class::Interior,
            },
        );
        const CHUNK: usize = 256;
        fields
            .gradient
            .par_chunks_mut(CHUNK)
            .zip(fields.surface.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(ch, (gs, ss))| {
                for (t, (g, s)) in gs.iter_mut().zip(ss.iter_mut()).enumerate() {
                    let i = ch * CHUNK + t;
                    let k = rank[i];
                    let (mo, s1) = sums_at(k, cs, cells, &c, avx2);
                    *g = mo.gradient(kernel.h);
                    *s = classify(i, state.pos[i], &s1, cells, &kernel);
                }
            });
        let mu = ph.mu;
        let mut out = DissipationPowers::default();
        for (i, (&g, &s)) in self
            .fields
            .gradient
            .iter()
            .zip(&self.fields.surface)
            .enumerate()
        {
            let v = state.mass[i] / state.rho[i];
            if g.ok {
                out.p_omega -= mu * g.vorticity * g.vorticity * v;
                out.p_bulk -= 2.0 * mu * g.div * g.div * v;
            } else {
                out.n_mls_flagged += 1;
            }
            if s.is_surface() {
                out.n_surface += 1;
                if g.ok {
                    let u = state.vel[i];
                    let nn = s.normal;
                    let gu = match convention {
                        Convention::Standard => [
                            g.g[0][0] * u[0] + g.g[0][1] * u[1],
                            g.g[1][0] * u[0] + g.g[1][1] * u[1],
                        ],
                        Convention::Transposed => [
                            g.g[0][0] * u[0] + g.g[1][0] * u[1],
                            g.g[0][1] * u[0] + g.g[1][1] * u[1],
                        ],
                    };
                    let un = u[0] * nn[0] + u[1] * nn[1];
                    let ngu = nn[0] * gu[0] + nn[1] * gu[1];
                    // eq. (IV.36), ΔS_k = V_k^{1/2} in 2D
                    out.p_fs_mls += 2.0 * mu * (g.div * un - ngu) * v.sqrt();
                }
            }
        }
        Ok(out)
    }
}

/// Constants of the fused pass.
struct FusedConst {
    support2: f64x4,
    /// 1/(2h)
    half_inv_h: f64x4,
    /// -1/h
    neg_inv_h: f64x4,
    /// α_d of W = α_d t⁴ (5 - 4t) and c of F = c t³ (t = 1 - r/2h), applied per point
    w_coeff: f64,
    grad_coeff: f64,
    lane: f64x4,
}

impl FusedConst {
    fn new(kernel: &WendlandC2, support2: f64) -> Self {
        let (grad_coeff, inv_h) = kernel.grad_constants();
        FusedConst {
            support2: f64x4::splat(support2),
            half_inv_h: f64x4::splat(0.5 * inv_h),
            neg_inv_h: f64x4::splat(-inv_h),
            w_coeff: kernel.w_coeff(),
            grad_coeff,
            lane: f64x4::new([0.0, 1.0, 2.0, 3.0]),
        }
    }
}

/// Per-lane sums of the fused pass: the MLS moments M (six entries) and S_a, the detector's
/// L⁻¹ (three entries) and Σ ∇W V, all without their kernel constant.
struct FusedLanes {
    m: [f64x4; 6],
    s: [[f64x4; 3]; 2],
    l: [f64x4; 3],
    g: [f64x4; 2],
}

/// The sums at point `k` (cell order) of the MLS gradient (eq. IV.35, as [`Moments`]) and of step 1
/// of the free-surface detector (spec §6, as [`Step1`]) over its neighbours, j = k included, in
/// windows of [`LANES`] contiguous points of the trimmed stencil rows; lanes outside the support
/// or outside the row add exact zeros. The same sums as [`crate::mls::gradient_at`] and
/// [`crate::free_surface::detect_at`], grouped by lanes.
fn point_sums(k: usize, cs: &CloudSorted, cells: &CellList, c: &FusedConst) -> (Moments, Step1) {
    let z = f64x4::ZERO;
    let mut acc = FusedLanes {
        m: [z; 6],
        s: [[z; 3]; 2],
        l: [z; 3],
        g: [z; 2],
    };
    let len = cs.x.len();
    let p = [cs.x[k], cs.z[k]];
    let pw = cells.wrapped(p);
    cells.for_each_cell(p, |range, shift| {
        let (px, pz) = (
            f64x4::splat(pw[0] - shift[0]),
            f64x4::splat(pw[1] - shift[1]),
        );
        if len < LANES {
            // fewer points than lanes: one by one, the missing lanes masked
            for j in range {
                let pick = |v: &[f64]| f64x4::new([v[j], v[j], v[j], v[j]]);
                let one = c.lane.simd_lt(f64x4::ONE);
                let pts = [
                    pick(&cs.x),
                    pick(&cs.z),
                    pick(&cs.ux),
                    pick(&cs.uz),
                    pick(&cs.vol),
                ];
                fused_window(px, pz, pts, one, c, &mut acc);
            }
            return;
        }
        let (start, end) = (range.start, range.end);
        let mut j = start;
        while j < end {
            // the window [w, w + LANES) inside the arrays; its lanes outside [j, end) were done
            // by the previous window or lie beyond the row
            let w = j.min(end.max(LANES) - LANES);
            let valid = c.lane.simd_ge(f64x4::splat((j - w) as f64))
                & c.lane.simd_lt(f64x4::splat((end - w) as f64));
            // element by element (an array `map` can stay an out-of-line call with a memcpy)
            let pts = [
                load(&cs.x, w),
                load(&cs.z, w),
                load(&cs.ux, w),
                load(&cs.uz, w),
                load(&cs.vol, w),
            ];
            fused_window(px, pz, pts, valid, c, &mut acc);
            j = w + LANES;
        }
    });
    let (a, g) = (c.w_coeff, c.grad_coeff);
    let mo = Moments {
        m: acc.m.map(|v| a * lane_sum(v)),
        s: acc.s.map(|r| r.map(|v| a * lane_sum(v))),
    };
    let s1 = Step1::from_sums(
        acc.l.map(|v| g * lane_sum(v)),
        acc.g.map(|v| g * lane_sum(v)),
    );
    (mo, s1)
}

/// [`point_sums`], in its AVX2 form where the CPU has it (as the pair pass: `simd::avx2`).
#[inline]
fn sums_at(
    k: usize,
    cs: &CloudSorted,
    cells: &CellList,
    c: &FusedConst,
    avx2: bool,
) -> (Moments, Step1) {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `simd::avx2` has checked at run time that the CPU has every feature the
        // function is compiled for. (Why `unsafe`: the fused pass in 256-bit registers, 1
        // thread, 10⁴ particles: docs/performance.md, third session of 2026-12-16.)
        return unsafe { avx2::point_sums(k, cs, cells, c) };
    }
    let _ = avx2;
    point_sums(k, cs, cells, c)
}

/// The fused pass in AVX2 intrinsics: the same IEEE operations, lane by lane and in the same
/// order, as [`point_sums`] with `wide`'s f64x4 (no fused multiply-add), so bitwise the same
/// sums (tested). (Written with intrinsics: the same body on `simd::F64x4` inside a
/// `#[target_feature]` function was compiled to scalar square roots and lane shuffles, 1.5×
/// slower than the SSE2 form, measured.)
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{CloudSorted, FusedConst, Moments, Step1};
    use crate::neighbours::CellList;
    use crate::scheme::LANES;
    use std::arch::x86_64::*;

    /// Sum of the four lanes in the order of `simd::lane_sum`.
    #[inline]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn lane_sum(v: __m256d) -> f64 {
        let mut a = [0.0f64; 4];
        // SAFETY: `a` has room for the four lanes (an unaligned store)
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
        (a[0] + a[1]) + (a[2] + a[3])
    }

    /// Four values of `v` from `at` (bounds-checked).
    #[inline]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn load4(v: &[f64], at: usize) -> __m256d {
        let s = &v[at..at + 4];
        // SAFETY: `s` holds four f64 (an unaligned load)
        unsafe { _mm256_loadu_pd(s.as_ptr()) }
    }

    /// As [`super::point_sums`].
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    pub(super) fn point_sums(
        k: usize,
        cs: &CloudSorted,
        cells: &CellList,
        c: &FusedConst,
    ) -> (Moments, Step1) {
        let sp = |v: f64| _mm256_set1_pd(v);
        let (support2, half_inv_h, neg_inv_h) = (
            sp(cells.support2()),
            sp(c.half_inv_h.to_array()[0]),
            sp(c.neg_inv_h.to_array()[0]),
        );
        let (zero, one, five, four) = (sp(0.0), sp(1.0), sp(5.0), sp(4.0));
        let lane = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
        let mut m = [zero; 6];
        let mut s = [[zero; 3]; 2];
        let mut l = [zero; 3];
        let mut g = [zero; 2];
        let len = cs.x.len();
        let p = [cs.x[k], cs.z[k]];
        let pw = cells.wrapped(p);
        cells.for_each_cell(p, |range, shift| {
            let (px, pz) = (sp(pw[0] - shift[0]), sp(pw[1] - shift[1]));
            // one window: points (x, z, u_x, u_z, V), lanes outside `valid` add exact zeros
            let mut window = |[x, z, ux, uz, vol]: [__m256d; 5], valid: __m256d| {
                let (rx, rz) = (_mm256_sub_pd(px, x), _mm256_sub_pd(pz, z));
                let r2 = _mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(rz, rz));
                let inside = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, support2), valid);
                let t = _mm256_sub_pd(one, _mm256_mul_pd(_mm256_sqrt_pd(r2), half_inv_h));
                // F V_j = c t³ V_j and W V_j = α_d t⁴ (5 - 4t) V_j   (spec §1)
                let t3 = _mm256_mul_pd(_mm256_mul_pd(t, t), t);
                let f = _mm256_mul_pd(_mm256_blendv_pd(zero, t3, inside), vol);
                let w = _mm256_mul_pd(
                    _mm256_mul_pd(f, t),
                    _mm256_sub_pd(five, _mm256_mul_pd(four, t)),
                );
                // MLS moments with q_ij = [1, -r_ij/h]   (eq. IV.35, spec §7)
                let (q1, q2) = (_mm256_mul_pd(rx, neg_inv_h), _mm256_mul_pd(rz, neg_inv_h));
                let (wq1, wq2) = (_mm256_mul_pd(w, q1), _mm256_mul_pd(w, q2));
                m[0] = _mm256_add_pd(m[0], w);
                m[1] = _mm256_add_pd(m[1], wq1);
                m[2] = _mm256_add_pd(m[2], wq2);
                m[3] = _mm256_add_pd(m[3], _mm256_mul_pd(wq1, q1));
                m[4] = _mm256_add_pd(m[4], _mm256_mul_pd(wq1, q2));
                m[5] = _mm256_add_pd(m[5], _mm256_mul_pd(wq2, q2));
                for (sa, u) in s.iter_mut().zip([ux, uz]) {
                    sa[0] = _mm256_add_pd(sa[0], _mm256_mul_pd(w, u));
                    sa[1] = _mm256_add_pd(sa[1], _mm256_mul_pd(wq1, u));
                    sa[2] = _mm256_add_pd(sa[2], _mm256_mul_pd(wq2, u));
                }
                // detector step 1   (spec §6)
                let (fx, fz) = (_mm256_mul_pd(f, rx), _mm256_mul_pd(f, rz));
                l[0] = _mm256_sub_pd(l[0], _mm256_mul_pd(fx, rx));
                l[1] = _mm256_sub_pd(l[1], _mm256_mul_pd(fx, rz));
                l[2] = _mm256_sub_pd(l[2], _mm256_mul_pd(fz, rz));
                g[0] = _mm256_add_pd(g[0], fx);
                g[1] = _mm256_add_pd(g[1], fz);
            };
            if len < LANES {
                // fewer points than lanes: one by one, the missing lanes masked
                let first = _mm256_cmp_pd::<_CMP_LT_OQ>(lane, one);
                for j in range {
                    let pick = |v: &[f64]| sp(v[j]);
                    window(
                        [
                            pick(&cs.x),
                            pick(&cs.z),
                            pick(&cs.ux),
                            pick(&cs.uz),
                            pick(&cs.vol),
                        ],
                        first,
                    );
                }
                return;
            }
            let (start, end) = (range.start, range.end);
            let mut j = start;
            while j < end {
                let w = j.min(end.max(LANES) - LANES);
                let valid = _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GE_OQ>(lane, sp((j - w) as f64)),
                    _mm256_cmp_pd::<_CMP_LT_OQ>(lane, sp((end - w) as f64)),
                );
                window(
                    [
                        load4(&cs.x, w),
                        load4(&cs.z, w),
                        load4(&cs.ux, w),
                        load4(&cs.uz, w),
                        load4(&cs.vol, w),
                    ],
                    valid,
                );
                j = w + LANES;
            }
        });
        let (a, gc) = (c.w_coeff, c.grad_coeff);
        let mo = Moments {
            m: m.map(|v| a * lane_sum(v)),
            s: s.map(|r| r.map(|v| a * lane_sum(v))),
        };
        let s1 = Step1::from_sums(l.map(|v| gc * lane_sum(v)), g.map(|v| gc * lane_sum(v)));
        (mo, s1)
    }
}

/// One window of the fused pass: target at (px, pz) (its periodic image), points
/// (x, z, u_x, u_z, V); r_ij = r_i - r_j, t = 1 - |r_ij|/2h.
#[inline(always)]
fn fused_window(
    px: f64x4,
    pz: f64x4,
    [x, z, ux, uz, vol]: [f64x4; 5],
    valid: f64x4,
    c: &FusedConst,
    acc: &mut FusedLanes,
) {
    let (rx, rz) = (px - x, pz - z);
    let r2 = rx * rx + rz * rz;
    let inside = r2.simd_lt(c.support2) & valid;
    let t = f64x4::ONE - r2.sqrt() * c.half_inv_h;
    // F V_j = c t³ V_j and W V_j = α_d t⁴ (5 - 4t) V_j   (spec §1; constants applied per point)
    let f = inside.select(t * t * t, f64x4::ZERO) * vol;
    let w = f * t * (f64x4::splat(5.0) - f64x4::splat(4.0) * t);
    // MLS moments with q_ij = [1, -r_ij/h]   (eq. IV.35, spec §7)
    let (q1, q2) = (rx * c.neg_inv_h, rz * c.neg_inv_h);
    let (wq1, wq2) = (w * q1, w * q2);
    let m = &mut acc.m;
    m[0] += w;
    m[1] += wq1;
    m[2] += wq2;
    m[3] += wq1 * q1;
    m[4] += wq1 * q2;
    m[5] += wq2 * q2;
    for (s, u) in acc.s.iter_mut().zip([ux, uz]) {
        s[0] += w * u;
        s[1] += wq1 * u;
        s[2] += wq2 * u;
    }
    // detector step 1: L⁻¹ = -Σ_j F r_ij ⊗ r_ij V_j, Σ_j ∇_iW_ij V_j = Σ_j F r_ij V_j   (spec §6)
    let (fx, fz) = (f * rx, f * rz);
    acc.l[0] -= fx * rx;
    acc.l[1] -= fx * rz;
    acc.l[2] -= fz * rz;
    acc.g[0] += fx;
    acc.g[1] += fz;
}

/// Trapezoid-rule time integral of sampled powers (the stated rule for the MLS terms).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Trapezoid {
    pub last: Option<(f64, f64)>,
    pub integral: f64,
}

impl Trapezoid {
    pub fn push(&mut self, t: f64, p: f64) -> f64 {
        if let Some((t0, p0)) = self.last {
            self.integral += 0.5 * (p0 + p) * (t - t0);
        }
        self.last = Some((t, p));
        self.integral
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::StandingWave;
    use crate::free_surface::detect_at;
    use crate::mls::{Cloud, gradient_at};
    use crate::test_util::lcg;

    /// The standing wave at 24 particles per wavelength, its particles jittered by up to 0.15 Δx
    /// (a disordered cloud, a ragged surface) and a non-linear velocity field added.
    fn disordered_wave(seed: u64) -> (crate::cases::Setup, State) {
        let setup = StandingWave::new(125.0, 0.1, 24)
            .case()
            .unwrap()
            .build()
            .unwrap();
        let mut state = setup.state.clone();
        let dx = 1.0 / 24.0;
        let mut s = seed;
        for (p, u) in state.pos.iter_mut().zip(state.vel.iter_mut()) {
            p[0] += 0.3 * dx * (lcg(&mut s) - 0.5);
            p[1] += 0.3 * dx * (lcg(&mut s) - 0.5);
            *u = [u[0] + (3.0 * p[1]).sin(), u[1] + p[0] * p[0]];
        }
        (setup, state)
    }

    /// The fused, vectorised pass gives, particle by particle, what the plain point-by-point
    /// MLS gradient and free-surface detector give on the same cloud (periodic images, wall
    /// ghosts, a disordered free surface), to round-off.
    #[test]
    fn fused_pass_matches_the_plain_point_by_point_evaluation() {
        let (setup, state) = disordered_wave(7);
        let mut d = Diagnostics::default();
        let powers = d
            .evaluate(&setup.scheme, &state, Convention::Standard)
            .unwrap();
        assert!(powers.n_surface > 20 && powers.n_mls_flagged == 0);
        let kernel = setup.scheme.kernel;
        // the same cloud as plain arrays: fluid particles, then the ghosts
        let g = &d.ghosts;
        let vel: Vec<Vec2> = state.vel.iter().chain(&g.vel_viscous).copied().collect();
        let vol: Vec<f64> = (state.mass.iter().zip(&state.rho))
            .chain(g.mass.iter().zip(&g.rho))
            .map(|(m, r)| m / r)
            .collect();
        let cloud = Cloud {
            pos: &d.pos,
            vel: &vel,
            vol: &vol,
            cells: &d.cells,
        };
        let scale = d
            .fields
            .gradient
            .iter()
            .flat_map(|g| g.g.iter().flatten())
            .fold(0.0f64, |a, x| a.max(x.abs()));
        let mut candidates = 0;
        for i in 0..state.len() {
            let (g, f) = (d.fields.gradient[i], d.fields.surface[i]);
            let (gr, fr) = (
                gradient_at(i, &cloud, &kernel),
                detect_at(i, &cloud, &kernel),
            );
            assert!(g.ok && gr.ok);
            for (a, b) in g.g.iter().flatten().zip(gr.g.iter().flatten()) {
                assert!(
                    (a - b).abs() < 1e-11 * scale,
                    "particle {i}: {g:?} vs {gr:?}"
                );
            }
            assert!((g.condition - gr.condition).abs() < 1e-10 * gr.condition);
            assert!((f.lambda - fr.lambda).abs() < 1e-12, "particle {i}");
            assert_eq!(f.class, fr.class, "particle {i}");
            for a in 0..2 {
                assert!((f.normal[a] - fr.normal[a]).abs() < 1e-10, "particle {i}");
            }
            candidates += (f.class == Class::CandidateInterior) as usize;
        }
        assert!(candidates > 0, "the step-2 scan was not exercised");
    }

    /// The AVX2 form of the fused pass gives bitwise the sums of the baseline form, point by
    /// point, on a disordered cloud with periodic images and wall ghosts (on a CPU with AVX2;
    /// elsewhere only the baseline form runs and there is nothing to compare).
    #[test]
    fn avx2_form_of_the_fused_pass_is_bitwise_the_baseline() {
        #[cfg(target_arch = "x86_64")]
        {
            if !crate::lanes::avx2_available() {
                eprintln!("no AVX2 form on this CPU: nothing to compare");
                return;
            }
            let (setup, state) = disordered_wave(11);
            let mut d = Diagnostics::default();
            d.evaluate(&setup.scheme, &state, Convention::Standard)
                .unwrap();
            let c = FusedConst::new(&setup.scheme.kernel, d.cells.support2());
            for i in 0..state.len() {
                let k = d.cells.rank()[i];
                let base = point_sums(k, &d.sorted, &d.cells, &c);
                // SAFETY: AVX2 and the form's other features were detected above
                let fast = unsafe { avx2::point_sums(k, &d.sorted, &d.cells, &c) };
                // (Debug prints the shortest exact form of each f64: equal strings, equal bits)
                assert_eq!(format!("{base:?}"), format!("{fast:?}"), "particle {i}");
            }
        }
    }
}
