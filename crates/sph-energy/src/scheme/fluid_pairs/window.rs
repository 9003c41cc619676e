//! One window of the symmetric pair passes: [`LANES`] neighbours against two targets, in the
//! lanes. The kind `K` of pass: [`PAIRS`], the terms of [`super::fluid_pairs`]; [`WITH_DELTA`],
//! those and δ-SPH's diffusion; [`GRADIENT`], the sums of δ-SPH's renormalised density gradient.

use super::super::equations::K_VISC;
use super::super::workspace::{AccMut, FluidSorted};
use crate::kernel::WendlandC2;
use crate::lanes::{F64x4, M64x4, load};
const ONE: F64x4 = F64x4::ONE;

/// Points evaluated together by [`strip`]: one F64x4 vector (one AVX register, or two SSE2
/// registers). The lane count fixes the grouping of the sums, so the results do not depend on
/// the instruction set the crate is compiled for.
pub(crate) const LANES: usize = 4;

/// The kinds of pass (`K`): the scheme's pair terms; those with δ-SPH's diffusion; δ-SPH's
/// gradient sums, V_i V_j t³ (r_ij ⊗ r_ij, (ρ_j − ρ_i) r_ij), kept in the columns (drho, ax, az,
/// heat, diff) as (xx, xz, zz, x, z) — both symmetric in the pair, added to both points.
pub(super) const PAIRS: u8 = 0;
pub(super) const WITH_DELTA: u8 = 1;
pub(super) const GRADIENT: u8 = 2;

/// Constants of the pair terms.
pub(super) struct PairConst {
    support2: F64x4,
    /// 1e-12 s²: the least r² at which a lane is evaluated
    r2_floor: F64x4,
    /// 1/(2h)
    half_inv_h: F64x4,
    /// -μ K
    neg_mu_k: F64x4,
    zero: F64x4,
    one: F64x4,
    neg_two: F64x4,
    /// `from[i]`: the lanes ≥ i; `below[i]`: the lanes < i; `all`, `none`: every lane, none
    from: [M64x4; LANES],
    pub(super) below: [M64x4; LANES + 1],
    pub(super) all: M64x4,
    pub(super) none: M64x4,
}

impl PairConst {
    pub(super) fn new(kernel: &WendlandC2, support2: f64, mu: f64) -> Self {
        let splat = F64x4::splat;
        let (_, inv_h) = kernel.grad_constants();
        let lane = F64x4::new([0.0, 1.0, 2.0, 3.0]);
        PairConst {
            support2: splat(support2),
            r2_floor: splat(1e-12 * support2),
            half_inv_h: splat(0.5 * inv_h),
            neg_mu_k: splat(-(mu * K_VISC)),
            zero: F64x4::ZERO,
            one: F64x4::ONE,
            neg_two: splat(-2.0),
            from: std::array::from_fn(|i| lane.simd_ge(splat(i as f64))),
            below: std::array::from_fn(|i| lane.simd_lt(splat(i as f64))),
            all: lane.simd_lt(splat(LANES as f64)),
            none: lane.simd_lt(F64x4::ZERO),
        }
    }
}

/// A target's own data in every lane, or a window's points one per lane (each kind of pass reads
/// its own columns; the others are zero).
pub(super) struct Target {
    pub(super) x: F64x4,
    pub(super) z: F64x4,
    pub(super) ux: F64x4,
    pub(super) uz: F64x4,
    pub(super) p: F64x4,
    pub(super) vol: F64x4,
    pub(super) rho: F64x4,
    pub(super) gx: F64x4,
    pub(super) gz: F64x4,
}

impl Target {
    /// Point k of `fs` at the periodic image `shift` (the columns the kind `K` reads).
    #[inline(always)]
    pub(super) fn of<const K: u8>(fs: &FluidSorted, k: usize, shift: [f64; 2]) -> Self {
        let splat = F64x4::splat;
        let col = |v: &[f64], read: bool| if read { splat(v[k]) } else { F64x4::ZERO };
        Target {
            x: splat(fs.x[k] - shift[0]),
            z: splat(fs.z[k] - shift[1]),
            ux: col(&fs.ux, K != GRADIENT),
            uz: col(&fs.uz, K != GRADIENT),
            p: col(&fs.p, K != GRADIENT),
            vol: splat(fs.vol[k]),
            rho: col(&fs.rho, K != PAIRS),
            gx: col(&fs.gx, K == WITH_DELTA),
            gz: col(&fs.gz, K == WITH_DELTA),
        }
    }
}

/// The target's sums, one per lane.
pub(super) struct Lanes {
    pub(super) drho: F64x4,
    pub(super) ax: F64x4,
    pub(super) az: F64x4,
    pub(super) heat: F64x4,
    /// δ-SPH's diffusion (zero without it; in the gradient pass, the last gradient sum)
    pub(super) diff: F64x4,
    /// pairs inside the support, per lane (exact in f64)
    pub(super) n: F64x4,
}

impl Lanes {
    pub(super) fn new() -> Self {
        let z = F64x4::ZERO;
        Lanes {
            drho: z,
            ax: z,
            az: z,
            heat: z,
            diff: z,
            n: z,
        }
    }

    /// The target's side of the pair terms `t`.
    #[inline(always)]
    fn add<const K: u8>(&mut self, t: &Terms) {
        self.drho -= t.fu;
        self.ax += t.brx;
        self.az += t.brz;
        self.heat += t.hv;
        if K == WITH_DELTA {
            self.diff += t.diff;
        }
        self.n += t.inside.keep(ONE);
    }

    /// The target's side of the gradient sums `t` (the same as the point's).
    #[inline(always)]
    fn add_gradient(&mut self, t: &[F64x4; 5]) {
        self.drho += t[0];
        self.ax += t[1];
        self.az += t[2];
        self.heat += t[3];
        self.diff += t[4];
    }
}

/// The neighbours' columns a window reads, one point per lane: the same columns as a target's
/// (x, z, u_x, u_z, p, V and, with δ-SPH, ρ, ⟨∇ρ⟩_x, ⟨∇ρ⟩_z; the gradient pass: x, z, ρ, V).
pub(super) type Points = Target;

/// The pairs of the target `me` (at its periodic image) with the points `range`, in windows of
/// [`LANES`] points aligned to multiples of [`LANES`] in the cell order (formulas in
/// [`super::fluid_pairs`]): point j is always in lane j mod [`LANES`], lanes outside the range
/// are masked (they add exact zeros). Aligned windows make the next target's window at the same
/// points load exactly what this one stored, which the store buffer forwards (an overlapping,
/// shifted window waits for the store to retire: docs/performance.md). A window that would
/// leave `acc` or the arrays is loaded point by point.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn strip<const K: u8>(
    me: &[&Target; 2],
    on_b: M64x4,
    range: std::ops::Range<usize>,
    fs: &FluidSorted,
    base: usize,
    acc: &mut AccMut,
    c: &PairConst,
    lanes: [&mut Lanes; 2],
) {
    let (start, end) = (range.start, range.end);
    let [l0, l1] = lanes;
    let a0 = start - start % LANES;
    let a1 = end.div_ceil(LANES) * LANES;
    if a0 < base || a1 - base > acc.drho.len() || a1 > fs.x.len() {
        let mut w = a0;
        while w < end {
            let r = start.max(w)..end.min(w + LANES);
            strip_edge::<K>(me, on_b, w, r, fs, base, acc, c, [&mut *l0, &mut *l1]);
            w += LANES;
        }
        return;
    }
    // the arrays from a0 to a1, sliced once: the windows inside need no further bounds checks
    // (the columns a kind does not read are empty)
    let len = a1 - a0;
    let (x, z, vol) = (&fs.x[a0..a1], &fs.z[a0..a1], &fs.vol[a0..a1]);
    let (ux, uz, p) = (
        part(&fs.ux, a0..a1, K != GRADIENT),
        part(&fs.uz, a0..a1, K != GRADIENT),
        part(&fs.p, a0..a1, K != GRADIENT),
    );
    let (rho, gx, gz) = (
        part(&fs.rho, a0..a1, K != PAIRS),
        part(&fs.gx, a0..a1, K == WITH_DELTA),
        part(&fs.gz, a0..a1, K == WITH_DELTA),
    );
    let o = a0 - base;
    let (adrho, aax, aaz, aheat) = (
        &mut acc.drho[o..o + len],
        &mut acc.ax[o..o + len],
        &mut acc.az[o..o + len],
        &mut acc.heat[o..o + len],
    );
    let adiff: &mut [f64] = if K != PAIRS {
        &mut acc.diff[o..o + len]
    } else {
        &mut []
    };
    let last = c.below[end - (a1 - LANES)];
    let mut valid = c.from[start - a0];
    let mut w = 0;
    while w < len {
        if w + LANES == len {
            valid = valid & last;
        }
        let opt = |v: &[f64], read: bool| if read { load(v, w) } else { F64x4::ZERO };
        // element by element: an array `map` here is left as an out-of-line call with a
        // memcpy per window
        let pts = Points {
            x: load(x, w),
            z: load(z, w),
            ux: opt(ux, K != GRADIENT),
            uz: opt(uz, K != GRADIENT),
            p: opt(p, K != GRADIENT),
            vol: load(vol, w),
            rho: opt(rho, K != PAIRS),
            gx: opt(gx, K == WITH_DELTA),
            gz: opt(gz, K == WITH_DELTA),
        };
        let [d, ax, az, h, df] = window::<K>(me, &pts, valid, on_b, c, [&mut *l0, &mut *l1]);
        let upd = |v: &mut [f64], d: F64x4| {
            let cur = load(v, w) + d;
            v[w..w + LANES].copy_from_slice(&cur.to_array());
        };
        let sub = |v: &mut [f64], d: F64x4| {
            let cur = load(v, w) - d;
            v[w..w + LANES].copy_from_slice(&cur.to_array());
        };
        if K == GRADIENT {
            upd(adrho, d);
            upd(aax, ax);
            upd(aaz, az);
            upd(aheat, h);
            upd(adiff, df);
        } else {
            sub(adrho, d);
            sub(aax, ax);
            sub(aaz, az);
            upd(aheat, h);
            if K == WITH_DELTA {
                sub(adiff, df);
            }
        }
        w += LANES;
        valid = c.all;
    }
}

/// `v[r]` where the pass reads the column, else empty (never read).
#[inline(always)]
fn part(v: &[f64], r: std::ops::Range<usize>, read: bool) -> &[f64] {
    if read { &v[r] } else { &[] }
}

/// The aligned window at `w` whose points `range` (inside [w, w + LANES)) would leave `acc` or
/// the arrays as a whole window: loaded point by point (the lanes outside `range` repeat its
/// first point, masked), lane l still holding point w + l.
#[allow(clippy::too_many_arguments)]
#[cold]
fn strip_edge<const K: u8>(
    me: &[&Target; 2],
    on_b: M64x4,
    w: usize,
    range: std::ops::Range<usize>,
    fs: &FluidSorted,
    base: usize,
    acc: &mut AccMut,
    c: &PairConst,
    lanes: [&mut Lanes; 2],
) {
    let (a, b) = (range.start, range.end);
    let pick = |v: &[f64], read: bool| {
        if !read {
            return F64x4::ZERO;
        }
        F64x4::new(std::array::from_fn(|l| {
            v[if (a..b).contains(&(w + l)) { w + l } else { a }]
        }))
    };
    let pts = Points {
        x: pick(&fs.x, true),
        z: pick(&fs.z, true),
        ux: pick(&fs.ux, K != GRADIENT),
        uz: pick(&fs.uz, K != GRADIENT),
        p: pick(&fs.p, K != GRADIENT),
        vol: pick(&fs.vol, true),
        rho: pick(&fs.rho, K != PAIRS),
        gx: pick(&fs.gx, K == WITH_DELTA),
        gz: pick(&fs.gz, K == WITH_DELTA),
    };
    let valid = c.from[a - w] & c.below[b - w];
    let [d, ax, az, h, df] = window::<K>(me, &pts, valid, on_b, c, lanes).map(|v| v.to_array());
    // the gradient sums add to both points; the pair terms' point side is −, −, −, +, −
    let s = if K == GRADIENT { 1.0 } else { -1.0 };
    for k in a..b {
        let (l, o) = (k - w, k - base);
        acc.drho[o] += s * d[l];
        acc.ax[o] += s * ax[l];
        acc.az[o] += s * az[l];
        acc.heat[o] += h[l];
        if K != PAIRS {
            acc.diff[o] += s * df[l];
        }
    }
}

/// The pairs of the targets `me` with the points of one window (the second target's lanes also
/// masked by `on_b`): each target's side added to its `lanes`, the points' side returned as the
/// increments: for the pair terms, the sums over the two targets of the terms (the same for
/// both particles of a pair, or opposite for the diffusion) to subtract, subtract, subtract, add
/// and subtract; for the gradient sums, to add.
#[inline(always)]
fn window<const K: u8>(
    me: &[&Target; 2],
    pts: &Points,
    valid: M64x4,
    on_b: M64x4,
    c: &PairConst,
    lanes: [&mut Lanes; 2],
) -> [F64x4; 5] {
    let [la, lb] = lanes;
    if K == GRADIENT {
        let ta = gradient_terms(me[0], pts, valid, c);
        let tb = gradient_terms(me[1], pts, valid & on_b, c);
        la.add_gradient(&ta);
        lb.add_gradient(&tb);
        return [
            ta[0] + tb[0],
            ta[1] + tb[1],
            ta[2] + tb[2],
            ta[3] + tb[3],
            ta[4] + tb[4],
        ];
    }
    let ga = geometry(me[0], pts, valid, c);
    let gb = geometry(me[1], pts, valid & on_b, c);
    let (ta, tb) = (
        terms::<K>(me[0], &ga, pts, c),
        terms::<K>(me[1], &gb, pts, c),
    );
    la.add::<K>(&ta);
    lb.add::<K>(&tb);
    [
        ta.fu + tb.fu,
        ta.brx + tb.brx,
        ta.brz + tb.brz,
        ta.hv + tb.hv,
        if K == WITH_DELTA {
            ta.diff + tb.diff
        } else {
            c.zero
        },
    ]
}

/// δ-SPH's gradient sums of the pairs (docs/theory.md §0.4, weighted by V_i V_j, without the
/// kernel's constant c): t³ (r ⊗ r as xx, xz, zz; (ρ_j − ρ_i) r), exact zeros outside the
/// support, at zero distance or not `valid`.
#[inline(always)]
pub(super) fn gradient_terms(me: &Target, pts: &Points, valid: M64x4, c: &PairConst) -> [F64x4; 5] {
    let (rx, rz) = (me.x - pts.x, me.z - pts.z);
    let r2 = rx * rx + rz * rz;
    let inside = r2.simd_lt(c.support2) & r2.simd_gt(c.zero) & valid;
    let t = c.one - r2.max_or(c.r2_floor).sqrt() * c.half_inv_h;
    let f = inside.keep(t * t * t) * (me.vol * pts.vol);
    let (fx, fz) = (f * rx, f * rz);
    let dr = pts.rho - me.rho;
    [fx * rx, fx * rz, fz * rz, dr * fx, dr * fz]
}

/// The terms of pairs (formulas in [`super::fluid_pairs`]), each weighted by V_i V_j; exact
/// zeros in the lanes outside the support, at zero distance or not `valid`.
pub(super) struct Terms {
    /// F u_ji·r_ij
    pub(super) fu: F64x4,
    /// B r_ij
    pub(super) brx: F64x4,
    pub(super) brz: F64x4,
    /// ½ μ π_ij F u_ji·r_ij
    pub(super) hv: F64x4,
    /// δ-SPH: F [−2(ρ_j − ρ_i) − (⟨∇ρ⟩_i + ⟨∇ρ⟩_j)·r_ij] (zero without it)
    pub(super) diff: F64x4,
    /// the lanes inside the support
    pub(super) inside: M64x4,
}

/// The pair terms in one call (what the tests and the plates' cut use).
#[inline(always)]
pub(super) fn pair_terms<const K: u8>(
    me: &Target,
    pts: &Points,
    valid: M64x4,
    c: &PairConst,
) -> Terms {
    terms::<K>(me, &geometry(me, pts, valid, c), pts, c)
}

/// The first half of the pair terms: the separation and everything that needs the divider
/// unit (the square root and the division), so that a window's long-latency operations can be
/// issued ahead of the arithmetic that waits on them (docs/performance.md).
struct Geometry {
    rx: F64x4,
    rz: F64x4,
    inside: M64x4,
    /// |r_ij| (s in masked lanes)
    r: F64x4,
    uji_r: F64x4,
    /// μ π_ij
    mpi: F64x4,
}

#[inline(always)]
fn geometry(me: &Target, pts: &Points, valid: M64x4, c: &PairConst) -> Geometry {
    let (rx, rz) = (me.x - pts.x, me.z - pts.z);
    let r2 = rx * rx + rz * rz;
    let inside = r2.simd_lt(c.support2) & r2.simd_gt(c.zero) & valid;
    // every lane is evaluated at r² ≥ 1e-12 s² (finite terms; a pair inside the support is
    // farther apart than that), and a masked lane's factor set to zero
    let r2 = r2.max_or(c.r2_floor);
    let uji_r = (pts.ux - me.ux) * rx + (pts.uz - me.uz) * rz;
    Geometry {
        rx,
        rz,
        inside,
        r: r2.sqrt(),
        uji_r,
        // μ π_ij, π_ij = K u_ji·r_ji/|r_ji|² = -K u_ji·r_ij/r²   (eq. IV.25)
        mpi: c.neg_mu_k * uji_r / r2,
    }
}

/// The second half of the pair terms, from the [`geometry`] and the neighbours' pressures and
/// volumes (and, with δ-SPH's diffusion, densities and density gradients).
#[inline(always)]
fn terms<const K: u8>(me: &Target, g: &Geometry, pts: &Points, c: &PairConst) -> Terms {
    // ∇_iW_ij = F(r) r_ij, F = c (1 - r/2h)³   (docs/theory.md §1; c applied by the rates pass),
    // weighted by V_i V_j
    let t = c.one - g.r * c.half_inv_h;
    let f = g.inside.keep(t * t * t) * (me.vol * pts.vol);
    let fu = f * g.uji_r;
    let b = (g.mpi - (me.p + pts.p)) * f;
    // δ-SPH's pair term, equations::delta_pair (docs/theory.md §0.4), weighted by V_i V_j: it
    // changes sign with the pair's order
    let diff = if K == WITH_DELTA {
        let gdot = (me.gx + pts.gx) * g.rx + (me.gz + pts.gz) * g.rz;
        f * (c.neg_two * (pts.rho - me.rho) - gdot)
    } else {
        c.zero
    };
    Terms {
        fu,
        brx: b * g.rx,
        brz: b * g.rz,
        hv: g.mpi * fu,
        diff,
        inside: g.inside,
    }
}
