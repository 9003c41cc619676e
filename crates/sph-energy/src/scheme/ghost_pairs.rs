//! The wall pairs of a fluid point (its ghosts: mirrored particles or fixed dummy particles,
//! docs/theory.md §3.2, §3.3, §3.5), gathered over the ghosts' cell list [`LANES`] at a time.
//! The terms are those of [`super::equations`] with the ghosts' velocities, factored so that the
//! lanes sum only what depends on the ghost: with F = c t³ (t = 1 − r/2h),
//!
//!   Dρ_i/Dt = −ρ_i c Σ V_j t³ u^m_ji·r_ij                                   (continuity)
//!   a^p_i   = −(c/ρ_i) [p_i Σ V_j t³ r_ij + Σ V_j t³ p_j r_ij]               (pressure)
//!   a^p_i   = −(c/ρ_i) p_i Σ V_j t³ r_ij − (c/ρ0) Σ V_j t³ q_j r_ij          (conserving, §3.5)
//!   a^v_i   = (μ c/ρ_i) Σ V_j t³ π_ij r_ij,  π_ij = −K u^v_ji·r_ij/r²        (viscous)
//!
//! A point within reach of a thin plate takes the scalar loop, which tests each ghost's
//! visibility across the plate (§3.4).

use super::equations::{self, K_VISC};
use super::workspace::{FluidSorted, GhostSorted};
use crate::domain::geometry::Occluders;
use crate::kernel::WendlandC2;
use crate::lanes::{F64x4, GatherConst, M64x4, lane_sum, load};
use crate::neighbours::{CellList, ReachMap};
use crate::particles::DIM;

const LANES: usize = 4;

/// Particle k's sums over the wall's ghosts: the continuity term and the pressure and viscous
/// accelerations (Dρ_i/Dt and a_i of IV.24 with the ghosts' fields), and the pairs visited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct GhostSums {
    pub(super) drho: f64,
    pub(super) a_p: [f64; DIM],
    pub(super) a_v: [f64; DIM],
    pub(super) pairs: u32,
}

/// What every fluid point's ghost pairs share: the ghosts, their cell list and the constants.
pub(super) struct GhostPairs<'a> {
    pub(super) gs: &'a GhostSorted,
    pub(super) gc: &'a CellList,
    /// Which cells of `gc` have ghosts in their stencil.
    pub(super) reach: &'a ReachMap,
    pub(super) kernel: &'a WendlandC2,
    pub(super) mu: f64,
    pub(super) occ: Option<&'a Occluders>,
    pub(super) avx2: bool,
    c: GhostConst,
}

/// One fluid point: its index (cell order), velocity, 1/ρ and the pressure it shows the wall.
#[derive(Clone, Copy)]
pub(super) struct Point {
    pub(super) k: usize,
    pub(super) u: [f64; DIM],
    pub(super) inv_rho: f64,
    pub(super) p_wall: f64,
}

impl<'a> GhostPairs<'a> {
    pub(super) fn new(
        gs: &'a GhostSorted,
        gc: &'a CellList,
        reach: &'a ReachMap,
        kernel: &'a WendlandC2,
        mu: f64,
        occ: Option<&'a Occluders>,
        avx2: bool,
    ) -> Self {
        let c = GhostConst::new(kernel, gc.support2());
        GhostPairs {
            gs,
            gc,
            reach,
            kernel,
            mu,
            occ,
            avx2,
            c,
        }
    }

    /// The ghost sums of fluid point `pt`.
    pub(super) fn sums(&self, fs: &FluidSorted, pt: Point) -> GhostSums {
        let at = [fs.x[pt.k], fs.z[pt.k]];
        let occ = self.occ.filter(|o| !self.gs.face.is_empty() && o.near(at));
        if occ.is_some() {
            return scalar(self, fs, pt, occ);
        }
        if !self.reach.may_reach(self.gc, at) {
            // no ghost in the stencil: what the lanes give for no window
            return Sums::zero().finish(self, fs.rho[pt.k], &pt);
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only where `SimdForm::avx2` has checked at run time that
            // the CPU has every feature the function is compiled for (why `unsafe`: as the
            // fluid pair pass, docs/performance.md).
            return unsafe { lanes_avx2(self, fs, pt) };
        }
        lanes_sse2(self, fs, pt)
    }
}

/// Constants of the ghost pairs: the gathered pass's and −K of π_ij.
struct GhostConst {
    g: GatherConst,
    neg_k: F64x4,
}

impl GhostConst {
    fn new(kernel: &WendlandC2, support2: f64) -> Self {
        GhostConst {
            g: GatherConst::new(support2, kernel.grad_constants().1),
            neg_k: F64x4::splat(-K_VISC),
        }
    }
}

/// The lanes' sums of one point: Σ V t³ u^m·r, Σ V t³ r, Σ V t³ p_j r, Σ V t³ π r, the pairs.
struct Sums {
    cont: F64x4,
    r: [F64x4; 2],
    pr: [F64x4; 2],
    pir: [F64x4; 2],
    n: F64x4,
}

/// The target of a window: its position (at the range's periodic image) and velocity.
struct Me {
    x: F64x4,
    z: F64x4,
    ux: F64x4,
    uz: F64x4,
}

impl Sums {
    fn zero() -> Self {
        let z = F64x4::ZERO;
        Sums {
            cont: z,
            r: [z; 2],
            pr: [z; 2],
            pir: [z; 2],
            n: z,
        }
    }

    /// The ghosts (x, z, u^m_x, u^m_z, u^v_x, u^v_z, p, V) of one window against `me`.
    #[inline(always)]
    fn add(
        &mut self,
        me: &Me,
        [x, z, umx, umz, uvx, uvz, p, vol]: [F64x4; 8],
        valid: M64x4,
        gc: &GhostConst,
    ) {
        let c = &gc.g;
        let (rx, rz) = (me.x - x, me.z - z);
        let r2 = rx * rx + rz * rz;
        let inside = r2.simd_lt(c.support2) & r2.simd_gt(c.zero) & valid;
        let r2 = r2.max_or(c.r2_floor);
        let t = c.one - r2.sqrt() * c.half_inv_h;
        let vt = inside.keep(t * t * t) * vol;
        let (vx, vz) = (vt * rx, vt * rz);
        self.cont += vx * (umx - me.ux) + vz * (umz - me.uz);
        self.r[0] += vx;
        self.r[1] += vz;
        self.pr[0] += p * vx;
        self.pr[1] += p * vz;
        // π_ij = −K u^v_ji·r_ij/r²   (eq. IV.25)
        let pi = gc.neg_k * ((uvx - me.ux) * rx + (uvz - me.uz) * rz) / r2;
        self.pir[0] += pi * vx;
        self.pir[1] += pi * vz;
        self.n += inside.keep(c.one);
    }

    /// The point's rates from the lane sums (the factors of the module's formulas).
    fn finish(&self, gp: &GhostPairs, rho_i: f64, pt: &Point) -> GhostSums {
        let c = gp.kernel.grad_constants().0;
        let s = |v: [F64x4; 2]| v.map(lane_sum);
        let (r, pr, pir) = (s(self.r), s(self.pr), s(self.pir));
        let ci = c * pt.inv_rho;
        let a_p = if gp.gs.conserving {
            let cw = c * gp.gs.inv_rho0;
            [
                -ci * pt.p_wall * r[0] - cw * pr[0],
                -ci * pt.p_wall * r[1] - cw * pr[1],
            ]
        } else {
            [
                -ci * (pt.p_wall * r[0] + pr[0]),
                -ci * (pt.p_wall * r[1] + pr[1]),
            ]
        };
        let mci = gp.mu * ci;
        GhostSums {
            drho: -rho_i * c * lane_sum(self.cont),
            a_p,
            a_v: [mci * pir[0], mci * pir[1]],
            pairs: lane_sum(self.n) as u32,
        }
    }
}

/// Defines one instruction-set form of the gathered ghost pairs (the whole body, closures
/// included, expanded in each form: see the fluid pair pass).
macro_rules! ghost_form {
    ($(#[$attr:meta])* fn $name:ident) => {
        $(#[$attr])*
        fn $name(gp: &GhostPairs, fs: &FluidSorted, pt: Point) -> GhostSums {
            let (gs, c) = (gp.gs, &gp.c);
            let n = gs.x.len();
            let splat = F64x4::splat;
            let mut sums = Sums::zero();
            let at = [fs.x[pt.k], fs.z[pt.k]];
            gp.gc.for_each_cell(at, |range, shift| {
                let me = Me {
                    x: splat(at[0] - shift[0]),
                    z: splat(at[1] - shift[1]),
                    ux: splat(pt.u[0]),
                    uz: splat(pt.u[1]),
                };
                let (start, end) = (range.start, range.end);
                let len = (end - start).div_ceil(LANES) * LANES;
                if start + len > n {
                    edge(&mut sums, &me, gs, range, c);
                    return;
                }
                // the range sliced once: no bounds check per window
                let r = start..start + len;
                let (x, zz, umx, umz) = (&gs.x[r.clone()], &gs.z[r.clone()], &gs.umx[r.clone()], &gs.umz[r.clone()]);
                let (uvx, uvz, p, vol) = (&gs.uvx[r.clone()], &gs.uvz[r.clone()], &gs.p[r.clone()], &gs.vol[r]);
                let mut w = 0;
                while w < len {
                    let valid = c.g.below[(end - start - w).min(LANES)];
                    let pts = [
                        load(x, w),
                        load(zz, w),
                        load(umx, w),
                        load(umz, w),
                        load(uvx, w),
                        load(uvz, w),
                        load(p, w),
                        load(vol, w),
                    ];
                    sums.add(&me, pts, valid, c);
                    w += LANES;
                }
            });
            sums.finish(gp, fs.rho[pt.k], &pt)
        }
    };
}

ghost_form!(
    /// The gathered ghost pairs compiled for x86-64-v3 (AVX2 and friends).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn lanes_avx2
);

ghost_form!(
    /// The gathered ghost pairs in the crate's baseline instruction set.
    fn lanes_sse2
);

/// The windows of `range` when the last would leave the arrays: point by point (lanes past the
/// range repeat its first point, masked).
#[cold]
fn edge(sums: &mut Sums, me: &Me, gs: &GhostSorted, range: std::ops::Range<usize>, c: &GhostConst) {
    let mut w = range.start;
    while w < range.end {
        let pick = |v: &[f64]| {
            F64x4::new(std::array::from_fn(|l| {
                v[if w + l < range.end { w + l } else { w }]
            }))
        };
        let pts = [
            pick(&gs.x),
            pick(&gs.z),
            pick(&gs.umx),
            pick(&gs.umz),
            pick(&gs.uvx),
            pick(&gs.uvz),
            pick(&gs.p),
            pick(&gs.vol),
        ];
        sums.add(me, pts, c.g.below[(range.end - w).min(LANES)], c);
        w += LANES;
    }
}

/// The ghost sums of point `pt` pair by pair from the scalar equations, each ghost tested for
/// visibility across the plates `occ` (§3.4): the path of the points near a plate, and the
/// reference the lanes are tested against.
pub(super) fn scalar(
    gp: &GhostPairs,
    fs: &FluidSorted,
    pt: Point,
    occ: Option<&Occluders>,
) -> GhostSums {
    let (gs, k, ui) = (gp.gs, pt.k, pt.u);
    let rho_i = fs.rho[k];
    let (mut drho_g, mut a_pg, mut a_vg, mut pairs) = (0.0, [0.0; DIM], [0.0; DIM], 0u32);
    let support2 = gp.gc.support2();
    gp.gc.for_each_cell([fs.x[k], fs.z[k]], |range, shift| {
        let (px, pz) = (fs.x[k] - shift[0], fs.z[k] - shift[1]);
        for j in range {
            let rij = [px - gs.x[j], pz - gs.z[j]];
            let r2 = rij[0] * rij[0] + rij[1] * rij[1];
            if r2 >= support2 || r2 == 0.0 {
                continue;
            }
            // a plate's wall particle is seen from its own face's side of the plate's strip
            // only, any other if no plate separates it (§3.4)
            if let Some(o) = occ {
                let q = [gs.x[j], gs.z[j]];
                let visible = match gs.face[j] {
                    0 => !o.blocked([px, pz], q),
                    tag => o.plates[((tag - 1) / 2) as usize].shows((tag - 1) % 2, [px, pz]),
                };
                if !visible {
                    continue;
                }
            }
            pairs += 1;
            let f = gp.kernel.grad_factor(r2.sqrt());
            let v_j = gs.vol[j];
            // m_j/(ρ_iρ_j) = V_j/ρ_i; continuity with the mirrored velocity (at rest for
            // dummy particles)
            let coef = v_j * pt.inv_rho;
            let uji_r = equations::uji_dot_rij(ui, [gs.umx[j], gs.umz[j]], rij);
            drho_g += equations::continuity(rho_i, v_j, f, uji_r);
            let cp = if gs.conserving {
                // the conserving pair (§3.5): the fluid particle's own p_i with V_j/ρ_i, the
                // wall's q_j (a function of its fill) with the nominal V_j/ρ0
                equations::pressure_factor(coef, pt.p_wall, 0.0, f)
                    + equations::pressure_factor(v_j * gs.inv_rho0, 0.0, gs.p[j], f)
            } else {
                equations::pressure_factor(coef, pt.p_wall, gs.p[j], f)
            };
            a_pg[0] += cp * rij[0];
            a_pg[1] += cp * rij[1];
            // viscous with the ghost's viscous velocity (-u at a no-slip wall)
            let uvji_r = equations::uji_dot_rij(ui, [gs.uvx[j], gs.uvz[j]], rij);
            let pi_ij = equations::pi_ij(uvji_r, r2);
            let cv = equations::viscous_factor(gp.mu, coef, pi_ij, f);
            a_vg[0] += cv * rij[0];
            a_vg[1] += cv * rij[1];
        }
    });
    GhostSums {
        drho: drho_g,
        a_p: a_pg,
        a_v: a_vg,
        pairs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::Ghosts;
    use crate::domain::{Domain, Side};
    use crate::lanes::avx2_available;
    use crate::test_util::lcg;

    /// The lanes give the scalar equations' sums, to round-off, for mirrored ghosts, dummy
    /// particles (push-only) and the conserving pair, in both instruction sets, on a box whose
    /// ghost list has a periodic seam; a point far from every ghost gets exact zeros.
    #[test]
    fn lanes_are_the_scalar_equations() {
        let h = 0.05;
        let kernel = WendlandC2::new(h, 2);
        let dom = Domain {
            lo: [0.0, 0.0],
            hi: [1.0, 0.6],
            sides: [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
        };
        let mut s = 5u64;
        let mut g = Ghosts::default();
        // three rows of ghosts under the bottom, jittered, with their own fields
        for row in 0..3 {
            for i in 0..40 {
                let x = (i as f64 + 0.5 + 0.3 * (lcg(&mut s) - 0.5)) / 40.0;
                g.pos.push([x, -(row as f64 + 0.5) * 0.025]);
                g.vel_mirror.push([lcg(&mut s) - 0.5, lcg(&mut s) - 0.5]);
                g.vel_viscous.push([lcg(&mut s) - 0.5, lcg(&mut s) - 0.5]);
                g.rho.push(1.0 + 0.02 * lcg(&mut s));
                g.p.push(3.0 * lcg(&mut s) - 0.5);
                g.mass.push(0.025 * 0.025 * (0.9 + 0.2 * lcg(&mut s)));
            }
        }
        let mut gc = CellList::default();
        gc.build(&g.pos, &dom, kernel.support()).unwrap();
        let mut gs = GhostSorted::default();
        gs.gather(&g, &gc);
        let mut fs = FluidSorted::default();
        for _ in 0..200 {
            fs.x.push(lcg(&mut s));
            fs.z.push(0.12 * lcg(&mut s));
            fs.rho.push(0.98 + 0.04 * lcg(&mut s));
        }
        fs.x.push(0.5);
        fs.z.push(0.5); // out of every ghost's reach
        fs.rho.push(1.0);
        for conserving in [false, true] {
            gs.conserving = conserving;
            gs.inv_rho0 = 1.0 / 1.01;
            for avx2 in [false, avx2_available()] {
                let mut reach = ReachMap::default();
                reach.build(&gc);
                let gp = GhostPairs::new(&gs, &gc, &reach, &kernel, 0.013, None, avx2);
                let mut seen = 0;
                for k in 0..fs.x.len() {
                    let pt = Point {
                        k,
                        u: [lcg(&mut s) - 0.5, lcg(&mut s) - 0.5],
                        inv_rho: 1.0 / fs.rho[k],
                        p_wall: 2.0 * lcg(&mut s) - 0.5,
                    };
                    let (got, want) = (gp.sums(&fs, pt), scalar(&gp, &fs, pt, None));
                    assert_eq!(got.pairs, want.pairs, "point {k}");
                    seen += got.pairs;
                    let close = |a: f64, b: f64| {
                        assert!(
                            (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
                            "point {k}, conserving {conserving}, avx2 {avx2}: {a} vs {b}"
                        )
                    };
                    close(got.drho, want.drho);
                    for d in 0..DIM {
                        close(got.a_p[d], want.a_p[d]);
                        close(got.a_v[d], want.a_v[d]);
                    }
                }
                assert!(seen > 1500, "{seen} pairs");
            }
        }
    }
}
