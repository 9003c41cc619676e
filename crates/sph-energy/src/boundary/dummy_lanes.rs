//! The dummy walls' Shepard sums ([`super::dummy`]'s module docs, Adami et al. 2012 eq. 22 and
//! 27) over the fluid in the cell order of its cell list, four fluid points at a time. A wall
//! particle that a plate may hide fluid from takes the scalar loop, which tests each fluid point
//! (docs/theory.md §3.4); both give the same sums to round-off (tested).

use super::Vec2;
use super::dummy::DummyWalls;
use crate::kernel::WendlandC2;
use crate::lanes::{F64x4, GatherConst, M64x4, lane_sum, load};
use crate::neighbours::CellList;

const LANES: usize = 4;

/// The fluid's columns in the cell order of its cell list.
#[derive(Clone, Copy)]
pub struct FluidColumns<'a> {
    pub x: &'a [f64],
    pub z: &'a [f64],
    pub ux: &'a [f64],
    pub uz: &'a [f64],
    pub p: &'a [f64],
    pub rho: &'a [f64],
    pub mass: &'a [f64],
}

/// One wall particle's sums over the fluid it sees: Σ W, Σ (p_f + ρ_f g·(r_w − r_f)) W,
/// Σ u_f W, Σ m_f W.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct WallSums {
    pub(super) w: f64,
    pub(super) p: f64,
    pub(super) u: Vec2,
    pub(super) m: f64,
}

impl DummyWalls {
    /// The sums of wall particle `j` under the apparent gravity `g`; `avx2` selects the AVX2
    /// form of the lanes.
    pub(super) fn wall_sums(
        &self,
        j: usize,
        kernel: &WendlandC2,
        cells: &CellList,
        cols: &FluidColumns,
        g: Vec2,
        avx2: bool,
    ) -> WallSums {
        let rw = self.pos[j];
        if self.face_of(j) != 0 || self.occluders.near(rw) {
            return self.scalar_sums(j, kernel, cells, cols, g);
        }
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: `avx2` is true only where `SimdForm::avx2` has checked at run time that
            // the CPU has every feature the function is compiled for (why `unsafe`: as the
            // fluid pair pass, docs/performance.md).
            return unsafe { lanes_avx2(rw, kernel, cells, cols, g) };
        }
        let _ = avx2;
        lanes_sse2(rw, kernel, cells, cols, g)
    }

    /// [`DummyWalls::wall_sums`] point by point, each fluid point tested for visibility.
    pub(super) fn scalar_sums(
        &self,
        j: usize,
        kernel: &WendlandC2,
        cells: &CellList,
        cols: &FluidColumns,
        g: Vec2,
    ) -> WallSums {
        let rw = self.pos[j];
        let pw = cells.wrapped(rw);
        let support2 = cells.support2();
        let mut s = WallSums::default();
        cells.for_each_cell(rw, |range, shift| {
            let ps = [pw[0] - shift[0], pw[1] - shift[1]];
            for k in range {
                // d = r_w − r_f (minimum image)
                let d = [ps[0] - cols.x[k], ps[1] - cols.z[k]];
                let r2 = d[0] * d[0] + d[1] * d[1];
                if r2 >= support2 || !self.sees(j, [rw[0] - d[0], rw[1] - d[1]]) {
                    continue;
                }
                let w = kernel.w_r2(r2);
                s.w += w;
                s.p += (cols.p[k] + cols.rho[k] * (g[0] * d[0] + g[1] * d[1])) * w;
                s.u[0] += cols.ux[k] * w;
                s.u[1] += cols.uz[k] * w;
                s.m += cols.mass[k] * w;
            }
        });
        s
    }
}

/// The lanes' sums and constants of one wall particle.
struct Lanes {
    w: F64x4,
    p: F64x4,
    u: [F64x4; 2],
    m: F64x4,
}

/// Constants of the wall sums: the gathered pass's and the kernel's α_d.
struct WallConst {
    g: GatherConst,
    alpha: F64x4,
}

impl WallConst {
    fn new(kernel: &WendlandC2, support2: f64) -> Self {
        WallConst {
            g: GatherConst::new(support2, kernel.grad_constants().1),
            alpha: F64x4::splat(kernel.w_coeff()),
        }
    }
}

impl Lanes {
    /// The fluid points (x, z, u_x, u_z, p, ρ, m) of one window against the wall particle at
    /// (px, pz) under gravity (gx, gz): W = α t⁴ (2q + 1), t = 1 − q/2 (docs/theory.md §1).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        [px, pz, gx, gz]: [F64x4; 4],
        [x, z, ux, uz, p, rho, m]: [F64x4; 7],
        valid: M64x4,
        wc: &WallConst,
    ) {
        let c = &wc.g;
        let (dx, dz) = (px - x, pz - z);
        let r2 = dx * dx + dz * dz;
        let inside = r2.simd_lt(c.support2) & valid;
        let r = r2.sqrt();
        let t = c.one - r * c.half_inv_h;
        let t2 = t * t;
        let w = inside.keep(wc.alpha * t2 * t2 * (c.two * (r * c.inv_h) + c.one));
        self.w += w;
        self.p += (p + rho * (gx * dx + gz * dz)) * w;
        self.u[0] += ux * w;
        self.u[1] += uz * w;
        self.m += m * w;
    }
}

/// Defines one instruction-set form of the lanes (the whole body, closures included, expanded
/// in each form: see the fluid pair pass).
macro_rules! lanes_form {
    ($(#[$attr:meta])* fn $name:ident) => {
        $(#[$attr])*
        fn $name(rw: Vec2, kernel: &WendlandC2, cells: &CellList, cols: &FluidColumns, g: Vec2) -> WallSums {
            let c = WallConst::new(kernel, cells.support2());
            let n = cols.x.len();
            let pw = cells.wrapped(rw);
            let z = F64x4::ZERO;
            let mut s = Lanes { w: z, p: z, u: [z; 2], m: z };
            let splat = F64x4::splat;
            let (gx, gz) = (splat(g[0]), splat(g[1]));
            cells.for_each_cell(rw, |range, shift| {
                let me = [splat(pw[0] - shift[0]), splat(pw[1] - shift[1]), gx, gz];
                let (start, end) = (range.start, range.end);
                let len = (end - start).div_ceil(LANES) * LANES;
                if start + len > n {
                    edge(&mut s, me, cols, range, &c);
                    return;
                }
                let r = start..start + len;
                let (x, zz, ux, uz) = (&cols.x[r.clone()], &cols.z[r.clone()], &cols.ux[r.clone()], &cols.uz[r.clone()]);
                let (p, rho, m) = (&cols.p[r.clone()], &cols.rho[r.clone()], &cols.mass[r]);
                let mut w = 0;
                while w < len {
                    let valid = c.g.below[(end - start - w).min(LANES)];
                    let pts = [load(x, w), load(zz, w), load(ux, w), load(uz, w), load(p, w), load(rho, w), load(m, w)];
                    s.add(me, pts, valid, &c);
                    w += LANES;
                }
            });
            WallSums {
                w: lane_sum(s.w),
                p: lane_sum(s.p),
                u: [lane_sum(s.u[0]), lane_sum(s.u[1])],
                m: lane_sum(s.m),
            }
        }
    };
}

lanes_form!(
    /// The lanes compiled for x86-64-v3 (AVX2 and friends).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn lanes_avx2
);

lanes_form!(
    /// The lanes in the crate's baseline instruction set.
    fn lanes_sse2
);

/// The windows of `range` when the last would leave the arrays: point by point (lanes past the
/// range repeat its first point, masked).
#[cold]
fn edge(
    s: &mut Lanes,
    me: [F64x4; 4],
    cols: &FluidColumns,
    range: std::ops::Range<usize>,
    c: &WallConst,
) {
    let mut w = range.start;
    while w < range.end {
        let pick = |v: &[f64]| {
            F64x4::new(std::array::from_fn(|l| {
                v[if w + l < range.end { w + l } else { w }]
            }))
        };
        let pts = [
            pick(cols.x),
            pick(cols.z),
            pick(cols.ux),
            pick(cols.uz),
            pick(cols.p),
            pick(cols.rho),
            pick(cols.mass),
        ];
        s.add(me, pts, c.g.below[(range.end - w).min(LANES)], c);
        w += LANES;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Domain, Side};
    use crate::lanes::avx2_available;
    use crate::test_util::lcg;

    /// The lanes give the scalar loop's sums to round-off, in both instruction sets, for every
    /// wall particle of a closed box (corners included) with jittered fluid along its walls,
    /// and under a tilted apparent gravity.
    #[test]
    fn lanes_are_the_scalar_sums() {
        let dx = 0.02;
        let d = Domain {
            lo: [0.0, 0.0],
            hi: [0.6, 0.4],
            sides: [[Side::NoSlip; 2], [Side::NoSlip; 2]],
        };
        let walls = DummyWalls::for_box(&d, dx, 3);
        let kernel = WendlandC2::new(1.4 * dx, 2);
        let mut s = 11u64;
        let mut pos = vec![];
        for i in 0..30 {
            for k in 0..20 {
                let j = |s: &mut u64| 0.3 * (lcg(s) - 0.5);
                pos.push([
                    (i as f64 + 0.5 + j(&mut s)) * dx,
                    (k as f64 + 0.5 + j(&mut s)) * dx,
                ]);
            }
        }
        let mut cells = CellList::default();
        cells.build(&pos, &d, kernel.support()).unwrap();
        let n = pos.len();
        let col =
            |s: &mut u64, a: f64, b: f64| -> Vec<f64> { (0..n).map(|_| a + b * lcg(s)).collect() };
        let (x, z): (Vec<f64>, Vec<f64>) = cells
            .sorted_positions()
            .iter()
            .map(|q| (q[0], q[1]))
            .unzip();
        let (ux, uz, p) = (
            col(&mut s, -0.5, 1.0),
            col(&mut s, -0.5, 1.0),
            col(&mut s, -10.0, 200.0),
        );
        let (rho, mass) = (col(&mut s, 990.0, 20.0), col(&mut s, 0.38, 0.04));
        let cols = FluidColumns {
            x: &x,
            z: &z,
            ux: &ux,
            uz: &uz,
            p: &p,
            rho: &rho,
            mass: &mass,
        };
        let g = [1.3, -9.81];
        let mut seen = 0;
        for avx2 in [false, avx2_available()] {
            for j in 0..walls.len() {
                let got = walls.wall_sums(j, &kernel, &cells, &cols, g, avx2);
                let want = walls.scalar_sums(j, &kernel, &cells, &cols, g);
                let close = |a: f64, b: f64, scale: f64| {
                    assert!(
                        (a - b).abs() <= 1e-12 * scale.max(1e-300),
                        "wall particle {j}: {a} vs {b}"
                    )
                };
                close(got.w, want.w, want.w);
                close(got.p, want.p, want.p.abs().max(1e-3 * want.w));
                close(got.u[0], want.u[0], want.w);
                close(got.u[1], want.u[1], want.w);
                close(got.m, want.m, want.m);
                seen += (want.w > 0.0) as usize;
            }
        }
        assert!(seen > 100, "{seen} wall particles with fluid in reach");
    }
}
