//! δ-SPH's density diffusion, evaluated by the vectorised gradient pass and the fluid pair pass,
//! against a plain O(N²) evaluation of docs/theory.md §0.4 written here from the formulas
//! (Antuono et al. 2010: the renormalised gradient by an explicit 2×2 inverse, then the pair
//! sum), to round-off; and bitwise the same on 1, 2 and 3 threads and in both instruction sets.

#![allow(clippy::needless_range_loop)]

use sph_energy::domain::{Domain, Side};
use sph_energy::kernel::WendlandC2;
use sph_energy::lanes::SimdForm;
use sph_energy::particles::Vec2;
use sph_energy::scheme::{Physics, Scheme, Workspace};

mod common;
use common::Lcg;

const DELTA: f64 = 0.1;

/// D_i of every particle by the double loop (minimum image by rounding).
fn plain(
    dom: &Domain,
    k: &WendlandC2,
    c0: f64,
    pos: &[Vec2],
    rho: &[f64],
    mass: &[f64],
) -> Vec<f64> {
    let n = pos.len();
    let sep = |i: usize, j: usize| {
        let mut d = [pos[i][0] - pos[j][0], pos[i][1] - pos[j][1]];
        for ax in 0..2 {
            if dom.periodic(ax) {
                let l = dom.length(ax);
                d[ax] -= l * (d[ax] / l).round();
            }
        }
        d
    };
    // ∇_iW_ij = W'(r) r_ij/r, or None outside the support
    let grad = |d: [f64; 2]| {
        let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
        (r < k.support() && r > 0.0).then(|| [k.dw_dr(r) * d[0] / r, k.dw_dr(r) * d[1] / r])
    };
    let g: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            // L_i = [Σ V_j r_ji ⊗ ∇_iW_ij]⁻¹, ⟨∇ρ⟩_i = L_i Σ (ρ_j − ρ_i) ∇_iW_ij V_j
            let (mut m, mut s) = ([[0.0; 2]; 2], [0.0; 2]);
            for j in (0..n).filter(|&j| j != i) {
                let d = sep(i, j);
                let Some(w) = grad(d) else { continue };
                let v = mass[j] / rho[j];
                for a in 0..2 {
                    for b in 0..2 {
                        m[a][b] += v * (-d[a]) * w[b];
                    }
                    s[a] += (rho[j] - rho[i]) * w[a] * v;
                }
            }
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            [
                (m[1][1] * s[0] - m[0][1] * s[1]) / det,
                (m[0][0] * s[1] - m[1][0] * s[0]) / det,
            ]
        })
        .collect();
    (0..n)
        .map(|i| {
            // D_i = δ h c0 Σ V_j ψ_ij·∇_iW_ij, ψ_ij = 2(ρ_j − ρ_i) r_ji/|r_ji|² − (g_i + g_j)
            let mut sum = 0.0;
            for j in (0..n).filter(|&j| j != i) {
                let d = sep(i, j);
                let Some(w) = grad(d) else { continue };
                let r2 = d[0] * d[0] + d[1] * d[1];
                let psi: [f64; 2] = std::array::from_fn(|a| {
                    2.0 * (rho[j] - rho[i]) * -d[a] / r2 - (g[i][a] + g[j][a])
                });
                sum += mass[j] / rho[j] * (psi[0] * w[0] + psi[1] * w[1]);
            }
            DELTA * k.h * c0 * sum
        })
        .collect()
}

/// A jittered lattice with a density field that has a gradient and noise.
fn particles() -> (Vec<Vec2>, Vec<Vec2>, Vec<f64>, Vec<f64>) {
    let mut rng = Lcg(7);
    let dx = 1.0 / 30.0;
    let (mut pos, mut vel, mut rho, mut mass) = (vec![], vec![], vec![], vec![]);
    for j in 0..30 {
        for i in 0..30 {
            let p = [
                (i as f64 + 0.2 + 0.6 * rng.next()) * dx,
                -1.0 + (j as f64 + 0.2 + 0.6 * rng.next()) * dx,
            ];
            pos.push(p);
            vel.push([rng.next() - 0.5, rng.next() - 0.5]);
            let r = 1.0 - 0.03 * p[1] + 0.01 * (rng.next() - 0.5);
            rho.push(r);
            mass.push(r * dx * dx);
        }
    }
    (pos, vel, rho, mass)
}

#[test]
fn delta_diffusion_equals_the_plain_double_loop_on_any_thread_count() {
    let (pos, vel, rho, mass) = particles();
    let dx = 1.0 / 30.0;
    let k = WendlandC2::new(2.8 * dx, 2);
    let ph = Physics {
        rho0: 1.0,
        c0: 10.0,
        mu: 0.02,
        gravity: [0.0, -1.0],
    };
    for sides in [
        [[Side::Periodic; 2], [Side::NoSlip, Side::Open]],
        [[Side::Periodic; 2], [Side::Periodic; 2]],
    ] {
        let dom = Domain {
            lo: [0.0, -1.0],
            hi: [1.0, 0.2],
            sides,
        };
        let want = plain(&dom, &k, ph.c0, &pos, &rho, &mass);
        let scale = want.iter().fold(0.0f64, |a, d| a.max(d.abs()));
        let mut first: Option<Vec<u64>> = None;
        for (threads, simd) in [
            (1, SimdForm::Auto),
            (2, SimdForm::Auto),
            (3, SimdForm::Auto),
            (2, SimdForm::Baseline),
        ] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (with, without) = pool.install(|| {
                let rates = |delta: f64| {
                    let mut s = Scheme::new(k, ph, dom.clone());
                    s.delta = delta;
                    s.simd = simd;
                    let mut ws = Workspace::default();
                    s.rhs(&mut ws, &pos, &vel, &rho, &mass).unwrap();
                    ws.rates_by_particle()
                };
                (rates(DELTA), rates(0.0))
            });
            for i in 0..pos.len() {
                let got = with[i].drho - without[i].drho;
                assert!(
                    (got - want[i]).abs() < 1e-10 * scale,
                    "particle {i}, {threads} threads, {simd:?}: D_i {got} against {}",
                    want[i]
                );
            }
            let bits: Vec<u64> = with
                .iter()
                .flat_map(|r| [r.drho, r.acc[0], r.acc[1], r.de, r.p_delta])
                .map(f64::to_bits)
                .collect();
            match &first {
                None => first = Some(bits),
                Some(b) => assert!(b == &bits, "{threads} threads, {simd:?}: not bitwise"),
            }
        }
        assert!(scale > 1e-3, "the density field diffuses ({scale})");
    }
}
