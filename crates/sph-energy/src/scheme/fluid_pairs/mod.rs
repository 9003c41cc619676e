//! The fluid-fluid pairs of the scheme (the terms of [`super::equations`]), each pair evaluated
//! once with both particles updated, vectorised: a target's neighbours come as contiguous ranges
//! of the cell order, evaluated [`LANES`] points at a time.
//!
//! Pairs are summed over blocks of cell rows: a block writes the sums of its own points and, into
//! separate upper sums, those of the next block, so all blocks run in parallel; blocks whose reach
//! wraps a periodic z axis run last, in order. The blocks do not depend on the thread count:
//! every sum is bitwise the same for any number of threads.

mod window;

use super::workspace::{Dest, FluidSorted, PairAcc, Workspace};
use crate::domain::geometry::Occluders;
use crate::kernel::WendlandC2;
use crate::lanes::{F64x4, lane_sum};
use crate::neighbours::{CELLS_PER_SUPPORT, CellList, UpperSweep};
use crate::parallel;
pub(crate) use window::LANES;
use window::{
    GRADIENT, Lanes, PAIRS, PairConst, Target, WITH_DELTA, gradient_terms, pair_terms, strip,
};

/// Cell rows per block of the symmetric pass (at least [`CELLS_PER_SUPPORT`], the reach of the
/// half stencil).
const ROWS_PER_BLOCK: usize = CELLS_PER_SUPPORT;

/// The fluid-fluid pair sums of every fluid point (cell order) into the workspace's pair sums,
/// which [`Workspace::gather_fluid`] has zeroed; `avx2` selects the AVX2 form of the pair loop;
/// `delta`: with δ-SPH's diffusion (its density gradients in the fluid data).
pub(super) fn pass(ws: &mut Workspace, kernel: &WendlandC2, mu: f64, avx2: bool, delta: bool) {
    let kind = if delta { WITH_DELTA } else { PAIRS };
    let (fs, fc) = (&ws.fluid, &ws.fluid_cells);
    sweep(&mut ws.acc, &mut ws.acc_up, fs, fc, kernel, mu, avx2, kind);
}

/// δ-SPH's gradient sums of every fluid point (cell order) into `ws.grad_acc` and
/// `ws.grad_acc_up` (zeroed here), each pair once for both points (the columns:
/// [`window::GRADIENT`]).
pub(super) fn gradient_pass(ws: &mut Workspace, kernel: &WendlandC2, avx2: bool) {
    let n = ws.fluid_cells.len();
    for acc in [&mut ws.grad_acc, &mut ws.grad_acc_up] {
        acc.resize(n);
        acc.as_mut().zero();
    }
    let (fs, fc) = (&ws.fluid, &ws.fluid_cells);
    sweep(
        &mut ws.grad_acc,
        &mut ws.grad_acc_up,
        fs,
        fc,
        kernel,
        0.0,
        avx2,
        GRADIENT,
    );
}

/// The symmetric pass of kind `kind` over blocks of rows into the own and upper sums.
#[allow(clippy::too_many_arguments)]
fn sweep(
    acc: &mut PairAcc,
    acc_up: &mut PairAcc,
    fs: &FluidSorted,
    fc: &CellList,
    kernel: &WendlandC2,
    mu: f64,
    avx2: bool,
    kind: u8,
) {
    let n = fc.len();
    let rows = fc.rows();
    let per = ROWS_PER_BLOCK.max(CELLS_PER_SUPPORT);
    let nblocks = rows.div_ceil(per);
    let row_at = |r: usize| fc.row_start(r.min(rows));
    let wraps = |b: usize| fc.periodic_rows() && (b + 1) * per - 1 + CELLS_PER_SUPPORT >= rows;
    let mut blocks: Vec<(usize, Dest)> = Vec::new();
    let (mut own_rest, mut up_rest) = (acc.as_mut(), acc_up.as_mut());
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
            fluid_pairs(targets, &mut dest, fs, fc, kernel, mu, avx2, kind);
        },
    );
    // blocks whose reach wraps a periodic z axis: last, in order, onto the own sums
    for b in (0..nblocks).filter(|&b| wraps(b)) {
        let targets = b * per..((b + 1) * per).min(rows);
        let mut dest = Dest {
            own: acc.as_mut(),
            own_base: 0,
            up: acc_up.as_mut().split_at(0).0,
            up_base: n,
        };
        fluid_pairs(targets, &mut dest, fs, fc, kernel, mu, avx2, kind);
    }
}

/// Take the pairs that a thin plate cuts (docs/theory.md §3.4) back out of the sums of
/// [`pass`]: each such pair's terms, evaluated by the same vector arithmetic, are subtracted
/// from both particles' sums (the pass added them), so the fluid on one face of a plate never
/// feels the fluid on the other. Only points within reach of a plate are looked at; a case
/// without plates never comes here. `delta` as in [`pass`].
pub(super) fn cut(ws: &mut Workspace, kernel: &WendlandC2, mu: f64, occ: &Occluders, delta: bool) {
    if delta {
        cut_pairs::<WITH_DELTA>(ws, kernel, mu, occ)
    } else {
        cut_pairs::<PAIRS>(ws, kernel, mu, occ)
    }
}

/// [`cut`] for the gradient sums of [`gradient_pass`].
pub(super) fn cut_gradient(ws: &mut Workspace, kernel: &WendlandC2, occ: &Occluders) {
    cut_pairs::<GRADIENT>(ws, kernel, 0.0, occ)
}

fn cut_pairs<const K: u8>(ws: &mut Workspace, kernel: &WendlandC2, mu: f64, occ: &Occluders) {
    let (fc, fs) = (&ws.fluid_cells, &ws.fluid);
    let c = PairConst::new(kernel, fc.support2(), mu);
    let support2 = fc.support2();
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
                let me = Target::of::<K>(fs, i, shift);
                let pts = Target::of::<K>(fs, j, [0.0; 2]);
                let lane0 = |v: F64x4| v.to_array()[0];
                let terms = if K == GRADIENT {
                    gradient_terms(&me, &pts, c.below[1], &c).map(lane0)
                } else {
                    let t = pair_terms::<K>(&me, &pts, c.below[1], &c);
                    [t.fu, t.brx, t.brz, t.hv, t.diff].map(lane0)
                };
                cuts.push((i, j, terms));
            }
        });
    }
    if K == GRADIENT {
        // the pass added the same sums to both points
        let acc = &mut ws.grad_acc;
        for &(i, j, t) in &cuts {
            for k in [i, j] {
                acc.drho[k] -= t[0];
                acc.ax[k] -= t[1];
                acc.az[k] -= t[2];
                acc.heat[k] -= t[3];
                acc.diff[k] -= t[4];
            }
        }
        ws.plate_cuts = cuts;
        return;
    }
    // the pass added, to the target i: −fu, +B r_ij, +hv, +diff; to the point j: −fu, −B r_ij,
    // +hv, −diff
    let acc = &mut ws.acc;
    for &(i, j, [fu, brx, brz, hv, diff]) in &cuts {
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
        if K == WITH_DELTA {
            acc.diff[i] -= diff;
            acc.diff[j] += diff;
        }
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
        fn $name<const K: u8>(
            rows: std::ops::Range<usize>,
            dest: &mut Dest,
            fs: &FluidSorted,
            cells: &CellList,
            kernel: &WendlandC2,
            mu: f64,
        ) {
            let c = PairConst::new(kernel, cells.support2(), mu);
            let target = |k: usize, shift: [f64; 2]| Target::of::<K>(fs, k, shift);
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
                        strip::<K>(&[a, b], on_b, range, fs, base, acc, &c, [&mut la, &mut lb]);
                    });
                    let acc = &mut dest.own;
                    for (kk, lanes) in [(k, &la), (kb, &lb)].into_iter().take(1 + two as usize) {
                        let o = kk - dest.own_base;
                        acc.drho[o] += lane_sum(lanes.drho);
                        acc.ax[o] += lane_sum(lanes.ax);
                        acc.az[o] += lane_sum(lanes.az);
                        acc.heat[o] += lane_sum(lanes.heat);
                        if K != PAIRS {
                            acc.diff[o] += lane_sum(lanes.diff);
                        }
                        // both orders of each pair, counted at the target (only the total is
                        // used)
                        if K != GRADIENT {
                            acc.pairs[o] += 2 * lane_sum(lanes.n) as u32;
                        }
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
///
/// With the kind [`WITH_DELTA`], δ-SPH's diffusion joins the window (docs/theory.md §0.4,
/// [`super::equations::delta_pair`]): V_i V_j t³ [−2(ρ_j − ρ_i) − (⟨∇ρ⟩_i + ⟨∇ρ⟩_j)·r_ij] is added
/// to i's diffusion sum and subtracted from j's (the term changes sign with the pair's order);
/// D_i is δ h c0 c/V_i times the sum (the rates pass). The kind [`GRADIENT`] sums instead the
/// terms of δ-SPH's renormalised density gradient, which that needs (docs/theory.md §0.4).
#[allow(clippy::too_many_arguments)]
fn fluid_pairs(
    rows: std::ops::Range<usize>,
    dest: &mut Dest,
    fs: &FluidSorted,
    cells: &CellList,
    kernel: &WendlandC2,
    mu: f64,
    avx2: bool,
    kind: u8,
) {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is true only where `SimdForm::avx2` has checked at run time that the CPU
        // has every feature the function is compiled for. (Why `unsafe`: one binary that runs
        // everywhere and uses the AVX2 units where they exist: 1.18× the pairs/s of this code's
        // SSE2 form, docs/performance.md.)
        unsafe {
            match kind {
                PAIRS => fluid_pairs_avx2::<PAIRS>(rows, dest, fs, cells, kernel, mu),
                WITH_DELTA => fluid_pairs_avx2::<WITH_DELTA>(rows, dest, fs, cells, kernel, mu),
                _ => fluid_pairs_avx2::<GRADIENT>(rows, dest, fs, cells, kernel, mu),
            }
        };
        return;
    }
    let _ = avx2;
    match kind {
        PAIRS => fluid_pairs_sse2::<PAIRS>(rows, dest, fs, cells, kernel, mu),
        WITH_DELTA => fluid_pairs_sse2::<WITH_DELTA>(rows, dest, fs, cells, kernel, mu),
        _ => fluid_pairs_sse2::<GRADIENT>(rows, dest, fs, cells, kernel, mu),
    }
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

#[cfg(test)]
mod tests;
