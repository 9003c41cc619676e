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
use crate::domain::geometry::Occluders;
use crate::kernel::WendlandC2;
use crate::lanes::{F64x4, M64x4, lane_sum, load};
const ONE: F64x4 = F64x4::ONE;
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

/// Take the pairs that a thin plate cuts (docs/theory.md §3.4) back out of the sums of
/// [`pass`]: each such pair's terms, evaluated by the same vector arithmetic, are subtracted
/// from both particles' sums (the pass added them), so the fluid on one face of a plate never
/// feels the fluid on the other. Only points within reach of a plate are looked at; a case
/// without plates never comes here.
pub(super) fn cut(ws: &mut Workspace, kernel: &WendlandC2, mu: f64, occ: &Occluders) {
    let (fc, fs) = (&ws.fluid_cells, &ws.fluid);
    let c = PairConst::new(kernel, fc.support2(), mu);
    let support2 = fc.support2();
    let splat = F64x4::splat;
    let mut cuts = std::mem::take(&mut ws.plate_cuts);
    cuts.clear();
    for i in 0..fc.len() {
        if !occ.near([fs.x[i], fs.z[i]]) {
            continue;
        }
        fc.for_each_cell([fs.x[i], fs.z[i]], |range, shift| {
            let (px, pz) = (fs.x[i] - shift[0], fs.z[i] - shift[1]);
            for j in range.filter(|&j| j > i) {
                let (rx, rz) = (px - fs.x[j], pz - fs.z[j]);
                let r2 = rx * rx + rz * rz;
                if r2 >= support2 || r2 == 0.0 || !occ.blocked([px, pz], [fs.x[j], fs.z[j]]) {
                    continue;
                }
                let me = Target {
                    x: splat(px),
                    z: splat(pz),
                    ux: splat(fs.ux[i]),
                    uz: splat(fs.uz[i]),
                    p: splat(fs.p[i]),
                    vol: splat(fs.vol[i]),
                };
                let pt = [fs.x[j], fs.z[j], fs.ux[j], fs.uz[j]].map(splat);
                let g = geometry(&me, pt, c.below[1], &c);
                let t = terms(&me, &g, splat(fs.p[j]), splat(fs.vol[j]), &c);
                let lane0 = |v: F64x4| v.to_array()[0];
                cuts.push((i, j, [lane0(t.fu), lane0(t.brx), lane0(t.brz), lane0(t.hv)]));
            }
        });
    }
    // the pass added, to the target i: −fu, +B r_ij, +hv; to the point j: −fu, −B r_ij, +hv
    let acc = &mut ws.acc;
    for &(i, j, [fu, brx, brz, hv]) in &cuts {
        acc.drho[i] += fu;
        acc.ax[i] -= brx;
        acc.az[i] -= brz;
        acc.heat[i] -= hv;
        // (the pass counts a pair twice at whichever was its target: only the total is used)
        if acc.pairs[i] >= 2 {
            acc.pairs[i] -= 2;
        } else {
            acc.pairs[j] = acc.pairs[j].saturating_sub(2);
        }
        acc.drho[j] += fu;
        acc.ax[j] += brx;
        acc.az[j] += brz;
        acc.heat[j] -= hv;
    }
    ws.plate_cuts = cuts;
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
            let target = |k: usize, shift: [f64; 2]| Target {
                x: splat(fs.x[k] - shift[0]),
                z: splat(fs.z[k] - shift[1]),
                ux: splat(fs.ux[k]),
                uz: splat(fs.uz[k]),
                p: splat(fs.p[k]),
                vol: splat(fs.vol[k]),
            };
            for row in rows {
                let mut sweep = UpperSweep::new(cells, row);
                let points = sweep.points();
                // the points two by two: each window of neighbours is loaded and its sums
                // stored once for both (a lone last point pairs with a masked copy of itself)
                for k in points.clone().step_by(2) {
                    let two = k + 1 < points.end;
                    let kb = if two { k + 1 } else { k };
                    let on_b = if two { c.all } else { c.none };
                    let (mut la, mut lb) = (Lanes::new(), Lanes::new());
                    // the targets once per pair of points; again only for a periodic image
                    let (ta, tb) = (target(k, [0.0; 2]), target(kb, [0.0; 2]));
                    sweep.visit(k, two, |range, shift| {
                        let image;
                        let (a, b) = if shift == [0.0; 2] {
                            (&ta, &tb)
                        } else {
                            image = (target(k, shift), target(kb, shift));
                            (&image.0, &image.1)
                        };
                        let (acc, base) = if range.start >= dest.up_base {
                            (&mut dest.up, dest.up_base)
                        } else {
                            (&mut dest.own, dest.own_base)
                        };
                        strip(&[a, b], on_b, range, fs, base, acc, &c, [&mut la, &mut lb]);
                    });
                    let acc = &mut dest.own;
                    for (kk, lanes) in [(k, &la), (kb, &lb)].into_iter().take(1 + two as usize) {
                        let o = kk - dest.own_base;
                        acc.drho[o] += lane_sum(lanes.drho);
                        acc.ax[o] += lane_sum(lanes.ax);
                        acc.az[o] += lane_sum(lanes.az);
                        acc.heat[o] += lane_sum(lanes.heat);
                        // both orders of each pair, counted at the target (only the total is
                        // used)
                        acc.pairs[o] += 2 * lane_sum(lanes.n) as u32;
                    }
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
/// and the sums are kept as sums of terms symmetric in the pair, each weighted by V_i V_j: a
/// particle's sums are its rates times m_i/ρ_i² (continuity) or m_i (acceleration, heating),
/// without c and without the ½ of the heating, which the rates pass applies once. So a pair
/// adds the same number to both particles' sums (the force m_i Du_i/Dt that j exerts on i is
/// exactly minus that of i on j), and a pair costs no multiplication by the partner's volume.
///
/// The targets go two by two along each cell row, and the neighbours of the two come as a few
/// contiguous ranges of the cell order (the rows of their half stencils trimmed to the support,
/// [`UpperSweep`]); each range is evaluated [`LANES`] points at a time against both targets,
/// with contiguous loads and one store of the points' sums per window, candidates outside the
/// support masked to exact zeros (they add ±0 to every sum). A point's sums are grouped by the
/// rows, the pairs of targets and the lanes alone, so they are bitwise the same for any number
/// of threads and either instruction set.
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
    /// 1e-12 s²: the least r² at which a lane is evaluated
    r2_floor: F64x4,
    /// 1/(2h)
    half_inv_h: F64x4,
    /// -μ K
    neg_mu_k: F64x4,
    zero: F64x4,
    one: F64x4,
    /// `from[i]`: the lanes ≥ i; `below[i]`: the lanes < i; `all`, `none`: every lane, none
    from: [M64x4; LANES],
    below: [M64x4; LANES + 1],
    all: M64x4,
    none: M64x4,
}

impl PairConst {
    fn new(kernel: &WendlandC2, support2: f64, mu: f64) -> Self {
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
            from: std::array::from_fn(|i| lane.simd_ge(splat(i as f64))),
            below: std::array::from_fn(|i| lane.simd_lt(splat(i as f64))),
            all: lane.simd_lt(splat(LANES as f64)),
            none: lane.simd_lt(F64x4::ZERO),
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
    /// pairs inside the support, per lane (exact in f64)
    n: F64x4,
}

impl Lanes {
    fn new() -> Self {
        let z = F64x4::ZERO;
        Lanes {
            drho: z,
            ax: z,
            az: z,
            heat: z,
            n: z,
        }
    }
}

/// The pairs of the target `me` (at its periodic image) with the points `range`, in windows of
/// [`LANES`] points aligned to multiples of [`LANES`] in the cell order (formulas in
/// [`fluid_pairs`]): point j is always in lane j mod [`LANES`], lanes outside the range are
/// masked (they add exact zeros). Aligned windows make the next target's window at the same
/// points load exactly what this one stored, which the store buffer forwards (an overlapping,
/// shifted window waits for the store to retire: docs/performance.md). A window that would
/// leave `acc` or the arrays is loaded point by point.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn strip(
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
            strip_edge(me, on_b, w, r, fs, base, acc, c, [&mut *l0, &mut *l1]);
            w += LANES;
        }
        return;
    }
    // the arrays from a0 to a1, sliced once: the windows inside need no further bounds checks
    let len = a1 - a0;
    let (x, z, ux, uz) = (&fs.x[a0..a1], &fs.z[a0..a1], &fs.ux[a0..a1], &fs.uz[a0..a1]);
    let (p, vol) = (&fs.p[a0..a1], &fs.vol[a0..a1]);
    let o = a0 - base;
    let (adrho, aax, aaz, aheat) = (
        &mut acc.drho[o..o + len],
        &mut acc.ax[o..o + len],
        &mut acc.az[o..o + len],
        &mut acc.heat[o..o + len],
    );
    let last = c.below[end - (a1 - LANES)];
    let mut valid = c.from[start - a0];
    let mut w = 0;
    while w < len {
        if w + LANES == len {
            valid = valid & last;
        }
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
            on_b,
            c,
            [&mut *l0, &mut *l1],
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
        w += LANES;
        valid = c.all;
    }
}

/// The aligned window at `w` whose points `range` (inside [w, w + LANES)) would leave `acc` or
/// the arrays as a whole window: loaded point by point (the lanes outside `range` repeat its
/// first point, masked), lane l still holding point w + l.
#[allow(clippy::too_many_arguments)]
#[cold]
fn strip_edge(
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
    let pick = |v: &[f64]| {
        F64x4::new(std::array::from_fn(|l| {
            v[if (a..b).contains(&(w + l)) { w + l } else { a }]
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
    let valid = c.from[a - w] & c.below[b - w];
    let [d, ax, az, h] = window(me, points, valid, on_b, c, lanes).map(|v| v.to_array());
    for k in a..b {
        let (l, o) = (k - w, k - base);
        acc.drho[o] -= d[l];
        acc.ax[o] -= ax[l];
        acc.az[o] -= az[l];
        acc.heat[o] += h[l];
    }
}

/// The pairs of the targets `me` with the points (x, z, u_x, u_z, p, V) of one window (the
/// second target's lanes also masked by `on_b`): each target's side added to its `lanes`, the
/// points' side returned as the increments (the sums over the two targets of the terms, which
/// are the same for both particles of a pair) to subtract, subtract, subtract and add.
#[inline(always)]
fn window(
    me: &[&Target; 2],
    [x, z, ux, uz, p, vol]: [F64x4; 6],
    valid: M64x4,
    on_b: M64x4,
    c: &PairConst,
    lanes: [&mut Lanes; 2],
) -> [F64x4; 4] {
    let [la, lb] = lanes;
    let ga = geometry(me[0], [x, z, ux, uz], valid, c);
    let gb = geometry(me[1], [x, z, ux, uz], valid & on_b, c);
    let (ta, tb) = (terms(me[0], &ga, p, vol, c), terms(me[1], &gb, p, vol, c));
    la.add(&ta);
    lb.add(&tb);
    [
        ta.fu + tb.fu,
        ta.brx + tb.brx,
        ta.brz + tb.brz,
        ta.hv + tb.hv,
    ]
}

impl Lanes {
    /// The target's side of the pair terms `t`.
    #[inline(always)]
    fn add(&mut self, t: &Terms) {
        self.drho -= t.fu;
        self.ax += t.brx;
        self.az += t.brz;
        self.heat += t.hv;
        self.n += t.inside.keep(ONE);
    }
}

/// The terms of pairs (formulas in [`fluid_pairs`]), each weighted by V_i V_j; exact zeros in
/// the lanes outside the support, at zero distance or not `valid`.
struct Terms {
    /// F u_ji·r_ij
    fu: F64x4,
    /// B r_ij
    brx: F64x4,
    brz: F64x4,
    /// ½ μ π_ij F u_ji·r_ij
    hv: F64x4,
    /// the lanes inside the support
    inside: M64x4,
}

/// The pair terms in one call (what the tests compare with the scalar equations).
#[cfg(test)]
fn pair_terms(
    me: &Target,
    [x, z, ux, uz, p, vol]: [F64x4; 6],
    valid: M64x4,
    c: &PairConst,
) -> Terms {
    terms(me, &geometry(me, [x, z, ux, uz], valid, c), p, vol, c)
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
fn geometry(me: &Target, [x, z, ux, uz]: [F64x4; 4], valid: M64x4, c: &PairConst) -> Geometry {
    let (rx, rz) = (me.x - x, me.z - z);
    let r2 = rx * rx + rz * rz;
    let inside = r2.simd_lt(c.support2) & r2.simd_gt(c.zero) & valid;
    // every lane is evaluated at r² ≥ 1e-12 s² (finite terms; a pair inside the support is
    // farther apart than that), and a masked lane's factor set to zero
    let r2 = r2.max_or(c.r2_floor);
    let uji_r = (ux - me.ux) * rx + (uz - me.uz) * rz;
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
/// volumes.
#[inline(always)]
fn terms(me: &Target, g: &Geometry, p: F64x4, vol: F64x4, c: &PairConst) -> Terms {
    // ∇_iW_ij = F(r) r_ij, F = c (1 - r/2h)³   (docs/theory.md §1; c applied by the rates pass),
    // weighted by V_i V_j
    let t = c.one - g.r * c.half_inv_h;
    let f = g.inside.keep(t * t * t) * (me.vol * vol);
    let fu = f * g.uji_r;
    let b = (g.mpi - (me.p + p)) * f;
    Terms {
        fu,
        brx: b * g.rx,
        brz: b * g.rz,
        hv: g.mpi * fu,
        inside: g.inside,
    }
}

#[cfg(test)]
#[path = "fluid_pairs_tests.rs"]
mod tests;
