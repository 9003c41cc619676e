//! The fluid-fluid pairs of the scheme (the terms of [`super::equations`]), each pair evaluated
//! once with both particles updated, vectorised: a target's neighbours come as contiguous ranges
//! of the cell order, evaluated [`LANES`] points at a time.
//!
//! Pairs are summed over blocks of cell rows: a block writes the sums of its own points and, into
//! separate upper sums, those of the next block, so all blocks run in parallel; blocks whose reach
//! wraps a periodic z axis run last, in order. The blocks do not depend on the thread count:
//! every sum is bitwise the same for any number of threads.

use super::equations::K_VISC;
use super::workspace::{AccMut, Dest, FluidSorted, Workspace};
use crate::kernel::WendlandC2;
use crate::lanes::{F64x4, M64x4, lane_sum, load};
use crate::neighbours::{CELLS_PER_SUPPORT, CellList, UpperSweep};
use crate::parallel;

/// Cell rows per block of the symmetric pass (at least [`CELLS_PER_SUPPORT`], the reach of the
/// half stencil).
const ROWS_PER_BLOCK: usize = CELLS_PER_SUPPORT;

/// The fluid-fluid pair sums of every fluid point (cell order) into the workspace's pair sums,
/// which [`Workspace::gather_fluid`] has zeroed; `avx2` selects the AVX2 form of the pair loop.
pub(super) fn pass(ws: &mut Workspace, kernel: &WendlandC2, mu: f64, avx2: bool) {
    let fc = &ws.fluid_cells;
    let n = fc.len();
    let rows = fc.rows();
    let per = ROWS_PER_BLOCK.max(CELLS_PER_SUPPORT);
    let nblocks = rows.div_ceil(per);
    let row_at = |r: usize| fc.row_start(r.min(rows));
    let wraps = |b: usize| fc.periodic_rows() && (b + 1) * per - 1 + CELLS_PER_SUPPORT >= rows;
    let fs = &ws.fluid;
    let mut blocks: Vec<(usize, Dest)> = Vec::new();
    let (mut own_rest, mut up_rest) = (ws.acc.as_mut(), ws.acc_up.as_mut());
    let (mut own_at, mut up_at) = (0, 0);
    for b in (0..nblocks).filter(|&b| !wraps(b)) {
        let (lo, mid, hi) = (
            row_at(b * per),
            row_at((b + 1) * per),
            row_at((b + 2) * per),
        );
        let (_, tail) = own_rest.split_at(lo - own_at);
        let (own, tail) = tail.split_at(mid - lo);
        own_rest = tail;
        own_at = mid;
        let (_, tail) = up_rest.split_at(mid - up_at);
        let (up, tail) = tail.split_at(hi - mid);
        up_rest = tail;
        up_at = hi;
        blocks.push((
            b,
            Dest {
                own,
                own_base: lo,
                up,
                up_base: mid,
            },
        ));
    }
    // Each thread starts on a contiguous run of blocks holding its share of the points (about
    // the part of the cell order it gathered), then takes the far ends of the others' runs
    // (better than rayon's work stealing over the blocks: docs/performance.md).
    parallel::for_each_balanced(
        blocks,
        |(_, dest)| dest.own.pairs.len(),
        |(b, mut dest)| {
            let targets = b * per..((b + 1) * per).min(rows);
            fluid_pairs(targets, &mut dest, fs, fc, kernel, mu, avx2);
        },
    );
    // blocks whose reach wraps a periodic z axis: last, in order, onto the own sums
    for b in (0..nblocks).filter(|&b| wraps(b)) {
        let targets = b * per..((b + 1) * per).min(rows);
        let mut dest = Dest {
            own: ws.acc.as_mut(),
            own_base: 0,
            up: ws.acc_up.as_mut().split_at(0).0,
            up_base: n,
        };
        fluid_pairs(targets, &mut dest, fs, fc, kernel, mu, avx2);
    }
}

/// Defines one instruction-set form of the pair pass [`fluid_pairs`] (attributes, name): the
/// whole body is expanded in each form because a closure defined inside a `#[target_feature]`
/// function is compiled for those features, one defined in a function inlined there is not
/// (the window arithmetic stayed SSE2).
macro_rules! fluid_pairs_form {
    ($(#[$attr:meta])* fn $name:ident) => {
        $(#[$attr])*
        fn $name(
            rows: std::ops::Range<usize>,
            dest: &mut Dest,
            fs: &FluidSorted,
            cells: &CellList,
            kernel: &WendlandC2,
            mu: f64,
        ) {
            let splat = F64x4::splat;
            let c = PairConst::new(kernel, cells.support2(), mu);
            for row in rows {
                let mut sweep = UpperSweep::new(cells, row);
                for k in sweep.points() {
                    let (xk, zk) = (fs.x[k], fs.z[k]);
                    let mut lanes = Lanes::new();
                    sweep.visit(k, |range, shift| {
                        let me = Target {
                            x: splat(xk - shift[0]),
                            z: splat(zk - shift[1]),
                            ux: splat(fs.ux[k]),
                            uz: splat(fs.uz[k]),
                            p: splat(fs.p[k]),
                            vol: splat(fs.vol[k]),
                        };
                        let (acc, base) = if range.start >= dest.up_base {
                            (&mut dest.up, dest.up_base)
                        } else {
                            (&mut dest.own, dest.own_base)
                        };
                        strip(&me, range, fs, base, acc, &c, &mut lanes);
                    });
                    let (acc, o) = (&mut dest.own, k - dest.own_base);
                    acc.drho[o] += lane_sum(lanes.drho);
                    acc.ax[o] += lane_sum(lanes.ax);
                    acc.az[o] += lane_sum(lanes.az);
                    acc.heat[o] += lane_sum(lanes.heat);
                    // both orders of each pair, counted at the target (only the total is used)
                    acc.pairs[o] += 2 * lanes.n;
                }
            }
        }
    };
}

/// Fluid-fluid pair sums of the points of the cell rows `rows`, each pair once with both sides
/// updated: `dest` receives the sums of both points. The terms of [`super::equations`] are
/// evaluated factored: with F = c t³ (t = 1 - r/2h) and B = [μ π_ij - (p_i + p_j)] t³,
///   Dρ_i/Dt += -ρ_i V_j F u_ji·r_ij,   Dρ_j/Dt += -ρ_j V_i F u_ji·r_ij          (continuity)
///   Du_i/Dt += (V_j/ρ_i) c B r_ij,      Du_j/Dt -= (V_i/ρ_j) c B r_ij           (pressure, viscous)
///   heat_i  += ½ (V_j/ρ_i) c μ π_ij t³ u_ji·r_ij, heat_j likewise with V_i/ρ_j (heating)
/// and the sums are kept without each particle's own factor (ρ_i in Dρ_i/Dt, 1/ρ_i in the
/// acceleration and the heating), without c and without the ½ of the heating: the rates pass
/// applies them once.
///
/// The neighbours of a target come as a few contiguous ranges of the cell order (the rows of its
/// half stencil trimmed to the support, [`UpperSweep`]); each range is
/// evaluated [`LANES`] points at a time with contiguous loads and stores, candidates outside the
/// support masked to exact zeros (they add ±0 to every sum).
fn fluid_pairs(
    rows: std::ops::Range<usize>,
    dest: &mut Dest,
    fs: &FluidSorted,
    cells: &CellList,
    kernel: &WendlandC2,
    mu: f64,
    avx2: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is true only where `SimdForm::avx2` has checked at run time that the CPU
        // has every feature the function is compiled for. (Why `unsafe`: one binary that runs
        // everywhere and uses the AVX2 units where they exist: 1.18× the pairs/s of this code's
        // SSE2 form, docs/performance.md.)
        unsafe { fluid_pairs_avx2(rows, dest, fs, cells, kernel, mu) };
        return;
    }
    let _ = avx2;
    fluid_pairs_sse2(rows, dest, fs, cells, kernel, mu);
}

fluid_pairs_form!(
    /// [`fluid_pairs`] compiled for x86-64-v3 (AVX2 and friends): each [`F64x4`] is one register.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn fluid_pairs_avx2
);

fluid_pairs_form!(
    /// [`fluid_pairs`] in the crate's baseline instruction set (SSE2 on x86-64).
    fn fluid_pairs_sse2
);

/// Points evaluated together by [`strip`]: one F64x4 vector (one AVX register, or two SSE2
/// registers). The lane count fixes the grouping of the sums, so the results do not depend on
/// the instruction set the crate is compiled for.
pub(crate) const LANES: usize = 4;

/// Constants of the pair terms.
struct PairConst {
    support2: F64x4,
    /// 1/(2h)
    half_inv_h: F64x4,
    /// -μ K
    neg_mu_k: F64x4,
    zero: F64x4,
    one: F64x4,
    /// lane index (0, 1, 2, 3)
    lane: F64x4,
}

impl PairConst {
    fn new(kernel: &WendlandC2, support2: f64, mu: f64) -> Self {
        let splat = F64x4::splat;
        let (_, inv_h) = kernel.grad_constants();
        PairConst {
            support2: splat(support2),
            half_inv_h: splat(0.5 * inv_h),
            neg_mu_k: splat(-(mu * K_VISC)),
            zero: F64x4::ZERO,
            one: F64x4::ONE,
            lane: F64x4::new([0.0, 1.0, 2.0, 3.0]),
        }
    }
}

/// The target's own data, in every lane.
struct Target {
    x: F64x4,
    z: F64x4,
    ux: F64x4,
    uz: F64x4,
    p: F64x4,
    vol: F64x4,
}

/// The target's sums, one per lane.
struct Lanes {
    drho: F64x4,
    ax: F64x4,
    az: F64x4,
    heat: F64x4,
    n: u32,
}

impl Lanes {
    fn new() -> Self {
        let z = F64x4::ZERO;
        Lanes {
            drho: z,
            ax: z,
            az: z,
            heat: z,
            n: 0,
        }
    }
}

/// The pairs of the target `me` (at its periodic image) with the points `range`, in windows of
/// [`LANES`] contiguous points (formulas in [`fluid_pairs`]). A range that is not a multiple of
/// [`LANES`] long ends with a window shifted back to end at `range.end`, whose lanes already
/// evaluated are masked (they add exact zeros); a range too close to the start of `acc` for that
/// is loaded point by point.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn strip(
    me: &Target,
    range: std::ops::Range<usize>,
    fs: &FluidSorted,
    base: usize,
    acc: &mut AccMut,
    c: &PairConst,
    lanes: &mut Lanes,
) {
    let (start, end) = (range.start, range.end);
    if end < base + LANES {
        let mut w = start;
        while w < end {
            let stop = end.min(w + LANES);
            let valid = c.lane.simd_lt(F64x4::splat((stop - w) as f64));
            strip_edge(me, w..stop, fs, base, acc, c, lanes, valid);
            w = stop;
        }
        return;
    }
    // The arrays from s0 = min(start, end - LANES) to end, sliced once: the windows inside need
    // no further bounds checks (w + LANES <= len is evident to the compiler).
    let s0 = start.min(end - LANES);
    let len = end - s0;
    let (x, z, ux, uz) = (
        &fs.x[s0..end],
        &fs.z[s0..end],
        &fs.ux[s0..end],
        &fs.uz[s0..end],
    );
    let (p, vol) = (&fs.p[s0..end], &fs.vol[s0..end]);
    let o = s0 - base;
    let (adrho, aax, aaz, aheat) = (
        &mut acc.drho[o..o + len],
        &mut acc.ax[o..o + len],
        &mut acc.az[o..o + len],
        &mut acc.heat[o..o + len],
    );
    let mut j = start - s0;
    while j < len {
        // the window [w, w + LANES); lanes below `j` were done by the previous window
        let w = j.min(len - LANES);
        let valid = c.lane.simd_ge(F64x4::splat((j - w) as f64));
        let [d, ax, az, h] = window(
            me,
            // element by element: an array `map` here is left as an out-of-line call with a
            // memcpy per window
            [
                load(x, w),
                load(z, w),
                load(ux, w),
                load(uz, w),
                load(p, w),
                load(vol, w),
            ],
            valid,
            c,
            lanes,
        );
        let upd = |v: &mut [f64], d: F64x4| {
            let cur = load(v, w) + d;
            v[w..w + LANES].copy_from_slice(&cur.to_array());
        };
        let sub = |v: &mut [f64], d: F64x4| {
            let cur = load(v, w) - d;
            v[w..w + LANES].copy_from_slice(&cur.to_array());
        };
        sub(adrho, d);
        sub(aax, ax);
        sub(aaz, az);
        upd(aheat, h);
        j = w + LANES;
    }
}

/// The last window of a range whose full window would leave `acc`: the points are loaded one by
/// one (the lanes beyond the range repeat its first point, masked by `valid`).
#[allow(clippy::too_many_arguments)]
#[cold]
fn strip_edge(
    me: &Target,
    range: std::ops::Range<usize>,
    fs: &FluidSorted,
    base: usize,
    acc: &mut AccMut,
    c: &PairConst,
    lanes: &mut Lanes,
    valid: M64x4,
) {
    let (w, end) = (range.start, range.end);
    let pick = |v: &[f64]| {
        F64x4::new(std::array::from_fn(|l| {
            v[if w + l < end { w + l } else { w }]
        }))
    };
    let points = [
        pick(&fs.x),
        pick(&fs.z),
        pick(&fs.ux),
        pick(&fs.uz),
        pick(&fs.p),
        pick(&fs.vol),
    ];
    let [d, ax, az, h] = window(me, points, valid, c, lanes).map(|v| v.to_array());
    for l in 0..end - w {
        let o = w + l - base;
        acc.drho[o] -= d[l];
        acc.ax[o] -= ax[l];
        acc.az[o] -= az[l];
        acc.heat[o] += h[l];
    }
}

/// The pairs of the target `me` with the points (x, z, u_x, u_z, p, V) of one window: the
/// target's side added to `lanes`, the points' side returned as the increments
/// (V_i F u_ji·r_ij, V_i B r_ij, ½-less heating) to subtract, subtract, subtract and add.
#[inline(always)]
fn window(
    me: &Target,
    [x, z, ux, uz, p, vol]: [F64x4; 6],
    valid: M64x4,
    c: &PairConst,
    lanes: &mut Lanes,
) -> [F64x4; 4] {
    let t = pair_terms(me, [x, z, ux, uz, p], valid, c);
    lanes.add(vol, &t);
    [me.vol * t.fu, me.vol * t.brx, me.vol * t.brz, me.vol * t.hv]
}

impl Lanes {
    /// The target's side of the pair terms `t` with neighbour volumes `vol`.
    #[inline(always)]
    fn add(&mut self, vol: F64x4, t: &Terms) {
        self.drho -= vol * t.fu;
        self.ax += vol * t.brx;
        self.az += vol * t.brz;
        self.heat += vol * t.hv;
        self.n += t.count;
    }
}

/// The terms of pairs (formulas in [`fluid_pairs`]); exact zeros in the lanes outside the
/// support, at zero distance or not `valid`.
struct Terms {
    /// F u_ji·r_ij
    fu: F64x4,
    /// B r_ij
    brx: F64x4,
    brz: F64x4,
    /// ½ μ π_ij F u_ji·r_ij
    hv: F64x4,
    /// lanes inside the support
    count: u32,
}

#[inline(always)]
fn pair_terms(me: &Target, [x, z, ux, uz, p]: [F64x4; 5], valid: M64x4, c: &PairConst) -> Terms {
    let (rx, rz) = (me.x - x, me.z - z);
    let r2 = rx * rx + rz * rz;
    let inside = r2.simd_lt(c.support2) & r2.simd_gt(c.zero) & valid;
    // a masked lane is evaluated at r = s (finite) and its factor set to zero
    let r2 = inside.select(r2, c.support2);
    // ∇_iW_ij = F(r) r_ij, F = c (1 - r/2h)³   (docs/theory.md §1; c applied by the rates pass)
    let t = c.one - r2.sqrt() * c.half_inv_h;
    let f = inside.select(t * t * t, c.zero);
    let uji_r = (ux - me.ux) * rx + (uz - me.uz) * rz;
    let fu = f * uji_r;
    // μ π_ij, π_ij = K u_ji·r_ji/|r_ji|² = -K u_ji·r_ij/r²   (eq. IV.25)
    let mpi = c.neg_mu_k * uji_r / r2;
    let b = (mpi - (me.p + p)) * f;
    Terms {
        fu,
        brx: b * rx,
        brz: b * rz,
        hv: mpi * fu,
        count: inside.count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scheme::equations::{PairSide, pair_rates};
    use crate::test_util::lcg;

    /// The vectorised pair terms, lane by lane and for both particles of each pair, with the
    /// factors the rates pass applies, are the scalar equations of `scheme::equations`; lanes
    /// outside the support or at zero distance add exact zeros.
    #[test]
    fn vector_pair_terms_are_the_scalar_equations() {
        let kernel = WendlandC2::new(0.07, 2);
        let mu = 0.013;
        let c = PairConst::new(&kernel, kernel.support2(), mu);
        let (cc, _) = kernel.grad_constants();
        let all = c.lane.simd_lt(F64x4::splat(4.0));
        let mut s = 17u64;
        let side = |s: &mut u64| PairSide {
            r: [0.3 * lcg(s), 0.3 * lcg(s)],
            u: [lcg(s) - 0.5, lcg(s) - 0.5],
            rho: 0.97 + 0.06 * lcg(s),
            p: 2.0 * lcg(s) - 0.5,
            m: 0.004 * (0.5 + lcg(s)),
        };
        let (mut inside, mut outside) = (0, 0);
        for round in 0..2000 {
            let i = side(&mut s);
            let mut js: [PairSide; 4] = std::array::from_fn(|_| side(&mut s));
            if round % 50 == 0 {
                js[1].r = i.r; // zero distance
            }
            let lane =
                |g: &dyn Fn(&PairSide) -> f64| F64x4::new(std::array::from_fn(|l| g(&js[l])));
            let me = Target {
                x: F64x4::splat(i.r[0]),
                z: F64x4::splat(i.r[1]),
                ux: F64x4::splat(i.u[0]),
                uz: F64x4::splat(i.u[1]),
                p: F64x4::splat(i.p),
                vol: F64x4::splat(i.m / i.rho),
            };
            let pts = [
                lane(&|j| j.r[0]),
                lane(&|j| j.r[1]),
                lane(&|j| j.u[0]),
                lane(&|j| j.u[1]),
                lane(&|j| j.p),
            ];
            let t = pair_terms(&me, pts, all, &c);
            let (fu, brx, brz, hv) = (
                t.fu.to_array(),
                t.brx.to_array(),
                t.brz.to_array(),
                t.hv.to_array(),
            );
            let mut counted = 0;
            for (l, j) in js.iter().enumerate() {
                let r = ((i.r[0] - j.r[0]).powi(2) + (i.r[1] - j.r[1]).powi(2)).sqrt();
                if r >= kernel.support() || r == 0.0 {
                    outside += 1;
                    assert!([fu[l], brx[l], brz[l], hv[l]].iter().all(|&v| v == 0.0));
                    continue;
                }
                inside += 1;
                counted += 1;
                let f = kernel.grad_factor(r);
                let close = |a: f64, b: f64, scale: f64| {
                    assert!(
                        (a - b).abs() <= 1e-12 * scale.max(1e-300),
                        "round {round} lane {l}: {a} vs {b}"
                    )
                };
                for (me_s, other, sign) in [(&i, j, 1.0), (j, &i, -1.0)] {
                    let e = pair_rates(me_s, other, f, mu);
                    let v_other = other.m / other.rho;
                    let drho = me_s.rho * (cc * (-v_other * fu[l]));
                    let acc = [
                        sign * (cc * v_other * brx[l]) / me_s.rho,
                        sign * (cc * v_other * brz[l]) / me_s.rho,
                    ];
                    let heat = (0.5 * cc * v_other * hv[l]) / me_s.rho;
                    close(drho, e.drho, e.drho.abs());
                    for d in 0..2 {
                        let want = e.acc_p[d] + e.acc_v[d];
                        close(acc[d], want, e.acc_p[d].abs() + e.acc_v[d].abs());
                    }
                    close(heat, e.heat, e.heat.abs());
                }
            }
            assert_eq!(t.count, counted);
        }
        assert!(inside > 1000 && outside > 1000, "{inside} {outside}");
    }
}
