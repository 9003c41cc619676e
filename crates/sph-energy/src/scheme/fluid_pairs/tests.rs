//! Tests of `fluid_pairs`.

use super::window::Points;
use super::*;
use crate::scheme::equations::{PairSide, delta_pair, pair_rates};
use crate::test_util::lcg;

/// The vectorised pair terms, lane by lane and for both particles of each pair, with the
/// factors the rates pass applies, are the scalar equations of `scheme::equations` (δ-SPH's
/// diffusion included); lanes outside the support or at zero distance add exact zeros.
#[test]
fn vector_pair_terms_are_the_scalar_equations() {
    let kernel = WendlandC2::new(0.07, 2);
    let mu = 0.013;
    let c = PairConst::new(&kernel, kernel.support2(), mu);
    let (cc, _) = kernel.grad_constants();
    let all = c.all;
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
        let lane = |g: &dyn Fn(&PairSide) -> f64| F64x4::new(std::array::from_fn(|l| g(&js[l])));
        // density gradients, one per particle
        let gi = [lcg(&mut s) - 0.5, lcg(&mut s) - 0.5];
        let gj: [[f64; 2]; 4] = std::array::from_fn(|_| [lcg(&mut s) - 0.5, lcg(&mut s) - 0.5]);
        let me = Target {
            x: F64x4::splat(i.r[0]),
            z: F64x4::splat(i.r[1]),
            ux: F64x4::splat(i.u[0]),
            uz: F64x4::splat(i.u[1]),
            p: F64x4::splat(i.p),
            vol: F64x4::splat(i.m / i.rho),
            rho: F64x4::splat(i.rho),
            gx: F64x4::splat(gi[0]),
            gz: F64x4::splat(gi[1]),
        };
        let pts = Points {
            x: lane(&|j| j.r[0]),
            z: lane(&|j| j.r[1]),
            ux: lane(&|j| j.u[0]),
            uz: lane(&|j| j.u[1]),
            p: lane(&|j| j.p),
            vol: lane(&|j| j.m / j.rho),
            rho: lane(&|j| j.rho),
            gx: F64x4::new(gj.map(|g| g[0])),
            gz: F64x4::new(gj.map(|g| g[1])),
        };
        let t = pair_terms::<{ super::window::WITH_DELTA }>(&me, &pts, all, &c);
        let (fu, brx, brz, hv, diff) = (
            t.fu.to_array(),
            t.brx.to_array(),
            t.brz.to_array(),
            t.hv.to_array(),
            t.diff.to_array(),
        );
        let mut counted = 0;
        for (l, j) in js.iter().enumerate() {
            let r = ((i.r[0] - j.r[0]).powi(2) + (i.r[1] - j.r[1]).powi(2)).sqrt();
            if r >= kernel.support() || r == 0.0 {
                outside += 1;
                assert!(
                    [fu[l], brx[l], brz[l], hv[l], diff[l]]
                        .iter()
                        .all(|&v| v == 0.0)
                );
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
            // δ-SPH: the rates pass's factor c/V_i, opposite for the point
            let rij = [i.r[0] - j.r[0], i.r[1] - j.r[1]];
            let (vi, vj) = (i.m / i.rho, j.m / j.rho);
            let e = delta_pair(vj * f, i.rho, j.rho, gi, gj[l], rij);
            close(cc * diff[l] / vi, e, e.abs());
            let e = delta_pair(vi * f, j.rho, i.rho, gj[l], gi, rij.map(|x| -x));
            close(-cc * diff[l] / vj, e, e.abs());
            for (me_s, other, sign) in [(&i, j, 1.0), (j, &i, -1.0)] {
                let e = pair_rates(me_s, other, f, mu);
                // the rates pass's factors: ρ_i²/m_i, 1/m_i
                let drho = me_s.rho * me_s.rho / me_s.m * (cc * -fu[l]);
                let acc = [sign * (cc * brx[l]) / me_s.m, sign * (cc * brz[l]) / me_s.m];
                let heat = (0.5 * cc * hv[l]) / me_s.m;
                close(drho, e.drho, e.drho.abs());
                for d in 0..2 {
                    let want = e.acc_p[d] + e.acc_v[d];
                    close(acc[d], want, e.acc_p[d].abs() + e.acc_v[d].abs());
                }
                close(heat, e.heat, e.heat.abs());
            }
        }
        assert_eq!(t.inside.count(), counted);
    }
    assert!(inside > 1000 && outside > 1000, "{inside} {outside}");
}
