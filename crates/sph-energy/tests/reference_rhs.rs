//! The optimised right-hand side against a plain O(N²) implementation of docs/theory.md §2
//! and §3.2 written here from the formulas (minimum image by rounding, ghosts from the same
//! mirror rules), to round-off.

#![allow(clippy::needless_range_loop)]

use sph_energy::boundary::mirror::build_ghosts;
use sph_energy::boundary::{GhostParams, Ghosts};
use sph_energy::domain::{Domain, Side};
use sph_energy::kernel::WendlandC2;
use sph_energy::particles::Vec2;
use sph_energy::scheme::{Physics, Scheme, Workspace};

mod common;
use common::Lcg;

/// (Dρ/Dt, Du/Dt, De/Dt) of every fluid particle by the plain double loop.
fn plain(
    dom: &Domain,
    k: &WendlandC2,
    ph: &Physics,
    pos: &[Vec2],
    vel: &[Vec2],
    rho: &[f64],
    mass: &[f64],
) -> (Vec<(f64, Vec2, f64)>, u64) {
    let mut pairs = 0u64;
    let p: Vec<f64> = rho.iter().map(|r| ph.c0 * ph.c0 * (r - ph.rho0)).collect();
    let mut g = Ghosts::default();
    build_ghosts(
        &dom.walls(),
        &GhostParams {
            support: k.support(),
            rho0: ph.rho0,
            c0: ph.c0,
            gravity: sph_energy::motion::ApparentGravity::fixed(ph.gravity),
        },
        pos,
        vel,
        &p,
        mass,
        &mut g,
    );
    let n = pos.len();
    let kv = 8.0; // K = 2(n+2), n = 2
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (mut drho, mut a, mut de_visc) = (0.0, [0.0; 2], 0.0);
        let mut a_visc_ghost = [0.0; 2];
        let total = n + g.len();
        for j in 0..total {
            if j == i {
                continue;
            }
            let (rj, um, uv, rhoj, pj, mj, ghost) = if j < n {
                (pos[j], vel[j], vel[j], rho[j], p[j], mass[j], false)
            } else {
                let q = j - n;
                (
                    g.pos[q],
                    g.vel_mirror[q],
                    g.vel_viscous[q],
                    g.rho[q],
                    g.p[q],
                    g.mass[q],
                    true,
                )
            };
            let mut d = [pos[i][0] - rj[0], pos[i][1] - rj[1]];
            for ax in 0..2 {
                if dom.periodic(ax) {
                    let l = dom.length(ax);
                    d[ax] -= l * (d[ax] / l).round();
                }
            }
            let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if r >= k.support() || r == 0.0 {
                continue;
            }
            pairs += 1;
            let grad = [k.dw_dr(r) * d[0] / r, k.dw_dr(r) * d[1] / r]; // ∇_iW_ij
            let uji = [um[0] - vel[i][0], um[1] - vel[i][1]];
            drho -= rho[i] * mj / rhoj * (uji[0] * grad[0] + uji[1] * grad[1]);
            let c = mj / (rho[i] * rhoj);
            let uvji = [uv[0] - vel[i][0], uv[1] - vel[i][1]];
            let rji = [-d[0], -d[1]];
            let pi = kv * (uvji[0] * rji[0] + uvji[1] * rji[1]) / (r * r);
            for ax in 0..2 {
                a[ax] += -c * (p[i] + pj) * grad[ax] + ph.mu * c * pi * grad[ax];
            }
            if ghost {
                for ax in 0..2 {
                    a_visc_ghost[ax] += ph.mu * c * pi * grad[ax];
                }
            } else {
                de_visc += 0.5 * ph.mu * c * pi * (uvji[0] * grad[0] + uvji[1] * grad[1]);
            }
        }
        a[0] += ph.gravity[0];
        a[1] += ph.gravity[1];
        let de = p[i] / (rho[i] * rho[i]) * drho + de_visc
            - (vel[i][0] * a_visc_ghost[0] + vel[i][1] * a_visc_ghost[1]);
        out.push((drho, a, de));
    }
    (out, pairs)
}

#[test]
fn optimised_rhs_equals_the_plain_double_loop() {
    // the standing wave's box, a walled tank and a doubly periodic box: every branch of the
    // pair sweep (seams along x and z, side walls); on 1, 2 and 3 threads (the blocks and the
    // chunks of the rates cut into runs per thread, and taken from the other runs' ends)
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            for sides in [
                [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
                [[Side::NoSlip; 2], [Side::NoSlip, Side::Open]],
                [[Side::Periodic; 2], [Side::Periodic; 2]],
            ] {
                check_against_plain(Domain {
                    lo: [0.0, -1.0],
                    hi: [1.0, 0.2],
                    sides,
                });
            }
        });
    }
}

fn check_against_plain(dom: Domain) {
    let mut rng = Lcg(99);
    let dx = 1.0 / 30.0;
    let (mut pos, mut vel, mut rho, mut mass) = (vec![], vec![], vec![], vec![]);
    for j in 0..30 {
        for i in 0..30 {
            pos.push([
                (i as f64 + 0.2 + 0.6 * rng.next()) * dx,
                -1.0 + (j as f64 + 0.2 + 0.6 * rng.next()) * dx,
            ]);
            vel.push([rng.next() - 0.5, rng.next() - 0.5]);
            let r = 1.0 + 0.02 * (rng.next() - 0.5);
            rho.push(r);
            mass.push(r * dx * dx);
        }
    }
    let k = WendlandC2::new(2.8 * dx, 2);
    let ph = Physics {
        rho0: 1.0,
        c0: 10.0,
        mu: 0.02,
        gravity: [0.0, -1.0],
    };
    let scheme = Scheme::new(k, ph, dom.clone());
    let mut ws = Workspace::default();
    // a first evaluation with other velocities leaves other sums in the reused workspace, which
    // the evaluation checked below must not see
    let other: Vec<[f64; 2]> = vel.iter().map(|v| [3.0 * v[1], -2.0 * v[0]]).collect();
    scheme.rhs(&mut ws, &pos, &other, &rho, &mass).unwrap();
    let powers = scheme.rhs(&mut ws, &pos, &vel, &rho, &mass).unwrap();
    let (reference, pairs) = plain(&dom, &k, &ph, &pos, &vel, &rho, &mass);
    // the pair count behind the benchmark's pairs per second
    assert_eq!(powers.pairs, pairs, "ordered pairs in {:?}", dom.sides);
    let (mut sd, mut sa, mut se) = (0.0f64, 0.0f64, 0.0f64);
    for r in &reference {
        sd = sd.max(r.0.abs());
        sa = sa.max(r.1[0].abs().max(r.1[1].abs()));
        se = se.max(r.2.abs());
    }
    for (i, (got, want)) in ws.rates_by_particle().iter().zip(&reference).enumerate() {
        assert!(
            (got.drho - want.0).abs() < 1e-12 * sd,
            "particle {i}: Dρ/Dt in {:?}",
            dom.sides
        );
        assert!(
            (got.acc[0] - want.1[0]).abs() < 1e-12 * sa,
            "particle {i}: a_x in {:?}",
            dom.sides
        );
        assert!(
            (got.acc[1] - want.1[1]).abs() < 1e-12 * sa,
            "particle {i}: a_z in {:?}",
            dom.sides
        );
        assert!(
            (got.de - want.2).abs() < 1e-12 * se,
            "particle {i}: De/Dt in {:?}",
            dom.sides
        );
    }
}
