//! The dissipation decomposition (docs/theory.md §8–§8.2): the enstrophy and free-surface terms
//! against exact values, their convergence, and the analyse pass over snapshots.

#![allow(clippy::needless_range_loop)]

mod common;

use common::unit_state as state;
use sph_energy::apps::standing_wave::StandingWave;
use sph_energy::diagnostics::Diagnostics;
use sph_energy::diagnostics::dissipation::{
    Convention, DissipationPowers, Trapezoid, fs_by_subtraction, fs_by_subtraction_q, fs_closure,
};
use sph_energy::domain::{Domain, Side};
use sph_energy::integrator::Rk4;
use sph_energy::kernel::WendlandC2;
use sph_energy::output::read_csv;
use sph_energy::particles::State;
use sph_energy::particles::Vec2;
use sph_energy::run::{Quiet, RunConfig, run};
use sph_energy::scheme::{Physics, Powers, Scheme, Workspace};
use std::f64::consts::PI;

/// The scheme's powers and the diagnostics' powers of `st` in an open box [-1, 1]² (h = 2.8 Δx,
/// no gravity), for clouds well inside it.
fn open_box_powers(st: &State, dx: f64, mu: f64) -> (Powers, DissipationPowers) {
    let dom = Domain {
        lo: [-1.0, -1.0],
        hi: [1.0, 1.0],
        sides: [[Side::Open; 2]; 2],
    };
    let scheme = Scheme::new(
        WendlandC2::new(2.8 * dx, 2),
        Physics {
            rho0: 1.0,
            c0: 10.0,
            mu,
            gravity: [0.0; 2],
        },
        dom,
    );
    let mut ws = Workspace::default();
    let pw = scheme
        .rhs(&mut ws, &st.pos, &st.vel, &st.rho, &st.mass)
        .unwrap();
    let p = Diagnostics::default()
        .evaluate(&scheme, st, Convention::Standard)
        .unwrap();
    (pw, p)
}

/// A rigidly rotating disc of free particles: π_ij vanishes, so P_{D+B} = 0 exactly; MLS is exact
/// for the linear field, so P_ω^MLS = -4μΩ²·area; hence P_FS^MLS must approach +4μΩ²·area, and its
/// error falls as the resolution rises.
#[test]
fn rotating_disc_free_surface_power() {
    let (radius, omega, mu) = (0.25, 2.0, 0.01);
    let (mut errors, mut surface) = (Vec::new(), Vec::new());
    for rings in [20usize, 40, 80] {
        let dx = radius / (rings as f64 + 0.5);
        let (pos, _) = common::disc(rings, dx);
        let n = pos.len();
        let vel: Vec<Vec2> = pos.iter().map(|p| [-omega * p[1], omega * p[0]]).collect();
        // the disc's area is carried by the particle volumes: V = π R² / N
        let area = PI * radius * radius;
        let mut st = state(pos, vel, 1.0);
        let vol = area / n as f64;
        st.mass = vec![vol; n];
        let (pw, p) = open_box_powers(&st, dx, mu);
        let scale = 4.0 * mu * omega * omega * area;
        assert!(
            pw.budget.db.abs() < 1e-12 * scale,
            "P_DB = {:e}",
            pw.budget.db
        );
        assert!(
            (p.p_omega + scale).abs() < 1e-9 * scale,
            "P_ω = {:e}",
            p.p_omega
        );
        // a rigid rotation has no strain: the continuum dissipation of the field vanishes
        assert!(p.p_db_q.abs() < 1e-9 * scale, "P_DB^Q = {:e}", p.p_db_q);
        let err = (p.p_fs_mls - scale).abs() / scale;
        errors.push(err);
        surface.push((p.p_fs_q - scale) / scale);
    }
    eprintln!("rotating disc: relative P_FS^MLS errors {errors:?}, on the surface {surface:?}");
    assert!(errors[2] < 0.05, "{errors:?}");
    assert!(errors[1] < errors[0] && errors[2] < errors[1], "{errors:?}");
    // on the surface (docs/theory.md §7.3) with the line element carried out by the curvature:
    // the paper's sum misses the outer half ring (κδ = Δx/2R, first order); measured 4e-6, 6e-5,
    // 2e-6, against 4.6, 2.6, 1.2 %
    assert!(surface.iter().all(|e| e.abs() < 1e-3), "{surface:?}");
    assert!(
        surface[2].abs() < errors[2] / 5.0,
        "{surface:?} vs {errors:?}"
    );
}

/// Small-amplitude standing wave (Re = 125, ε = 0.1, IC-N, H/Δx = 40) over its first half period:
/// ΔE_FS^MLS (direct surface sum, eq. IV.36) and ΔE_FS^sub = ΔE_{D+B} - ΔE_ω (eq. IV.37) agree
/// within 10 %. Their difference is the difference of two discretisation errors (docs/theory.md
/// §7: several per cent at H/Δx = 40–50 for this case), not a tolerance of the budget, which is
/// exact.
/// The transposed velocity-gradient convention, which an irrotational field cannot detect, gives
/// a mismatch of tens of per cent with the IC-N surface vorticity layer and must fail.
#[test]
fn standing_wave_free_surface_term_two_ways() {
    let mut sw = StandingWave::new(125.0, 0.1, 40);
    sw.t_end_over_t_lin = Some(0.5);
    let case = sw.case().unwrap();
    let setup = case.build().unwrap();
    let mut st = setup.state.clone();
    let (mut ws, mut rk) = (Workspace::default(), Rk4::default());
    let mut d = Diagnostics::default();
    let (mut om, mut fs, mut fs_t) = (
        Trapezoid::default(),
        Trapezoid::default(),
        Trapezoid::default(),
    );
    let (mut om_q, mut fs_q, mut b_q, mut db_q) = (
        Trapezoid::default(),
        Trapezoid::default(),
        Trapezoid::default(),
        Trapezoid::default(),
    );
    let dt_out = case.time.energy_interval;
    let mut sample = |st: &State, d: &mut Diagnostics| {
        let a = d.evaluate(&setup.scheme, st, Convention::Standard).unwrap();
        let b = d
            .evaluate(&setup.scheme, st, Convention::Transposed)
            .unwrap();
        assert_eq!(a.n_surface, 40, "one particle per column at t = {}", st.t);
        // the snapshot field p_db_q is the per-particle split of P_DB^Q, summed in the same order
        assert_eq!(d.fields.p_db_q.iter().sum::<f64>(), a.p_db_q);
        om.push(st.t, a.p_omega);
        fs.push(st.t, a.p_fs_mls);
        fs_t.push(st.t, b.p_fs_mls);
        om_q.push(st.t, a.p_omega_q);
        fs_q.push(st.t, a.p_fs_q);
        b_q.push(st.t, a.p_bulk_q);
        db_q.push(st.t, a.p_db_q);
    };
    sample(&st, &mut d);
    while st.t < case.time.t_end - 1e-12 {
        let left = (dt_out * ((st.t / dt_out + 1e-9).floor() + 1.0)).min(case.time.t_end) - st.t;
        rk.step(&setup.scheme, &mut ws, &mut st, &setup.control, left)
            .unwrap();
        let k = (st.t / dt_out).round();
        if (st.t - k * dt_out).abs() < 1e-9 || st.t >= case.time.t_end - 1e-12 {
            sample(&st, &mut d);
        }
    }
    let sub = fs_by_subtraction(st.acc.db, om.integral);
    let mismatch = (fs.integral - sub).abs() / sub.abs();
    let transposed = (fs_t.integral - sub).abs() / sub.abs();
    eprintln!(
        "ΔE_DB = {:e}, ΔE_ω = {:e}, ΔE_FS^MLS = {:e}, ΔE_FS^sub = {sub:e}: mismatch {mismatch:.4}, transposed {transposed:.4}",
        st.acc.db, om.integral, fs.integral
    );
    assert!(mismatch < 0.10, "mismatch {mismatch}");
    // the second-order forms (docs/theory.md §7.3, the bulk term −3μ∫(div u)² kept) agree
    // better: measured 4.3 % against 8.3 % here (3.3 % with the bulk term lacking the scheme's
    // λ = μ, a closure that the potential-flow test above refutes)
    let sub_q = fs_by_subtraction_q(st.acc.db, om_q.integral, b_q.integral);
    let mismatch_q = (fs_q.integral - sub_q).abs() / sub_q.abs();
    let closure = fs_closure(fs_q.integral, db_q.integral, om_q.integral, b_q.integral);
    let excess = (db_q.integral - st.acc.db) / db_q.integral.abs();
    eprintln!(
        "second-order forms: ΔE_ω^Q = {:e}, ΔE_FS^Q = {:e}: mismatch {mismatch_q:.4}; ΔE_DB^Q = {:e}, excess {excess:.4}, closure {closure:.4}",
        om_q.integral, fs_q.integral, db_q.integral
    );
    assert!(
        mismatch_q < 0.05 && mismatch_q < 0.6 * mismatch,
        "{mismatch_q} vs {mismatch}"
    );
    assert!(
        transposed > 0.3,
        "the transposed convention passed: {transposed}"
    );
    // the enstrophy share against linear theory's over the same half period: the scheme
    // dissipates more than the continuum at the surface (docs/validation/free-surface-term/README.md),
    // so its share is lower, measured 0.284 against 0.396 (0.72 of it) at H/Δx = 40
    let share = om.integral / st.acc.db;
    let steps = 500;
    let lin = sph_energy::analytic::reference(
        125.0,
        2.0 * PI,
        sph_energy::analytic::Start::NormalMode,
        sph_energy::analytic::Method::Laplace,
        case.time.t_end / steps as f64,
        steps,
    )
    .unwrap();
    let lin_share = lin.de_omega[steps] / (lin.e_m[steps] - 1.0);
    eprintln!("enstrophy share {share:.4} vs linear theory {lin_share:.4}");
    let ratio = share / lin_share;
    assert!(ratio > 0.65 && ratio < 0.8, "share {share} vs {lin_share}");
}

/// The diagnostics never change the simulated state: with the decomposition on or off the energy
/// columns are bitwise the same.
#[test]
fn decomposition_on_or_off_gives_bitwise_the_same_run() {
    let mut sw = StandingWave::new(250.0, 0.3, 24);
    sw.t_end_over_t_lin = Some(0.1);
    let case = sw.case().unwrap();
    let mut cols = Vec::new();
    for on in [true, false] {
        let dir = std::env::temp_dir().join(format!("sph-energy-dec-{}-{on}", std::process::id()));
        run(
            &case,
            &RunConfig {
                out_dir: dir.clone(),
                snapshots: false,
                decomposition: on,
                ..RunConfig::new(&dir)
            },
            &mut Quiet,
        )
        .unwrap();
        let (header, rows) = read_csv(&dir.join("energy.csv")).unwrap();
        assert_eq!(header.iter().any(|h| h == "dE_FS_sub"), on);
        cols.push(rows.iter().map(|r| r[..17].to_vec()).collect::<Vec<_>>());
        let _ = std::fs::remove_dir_all(dir);
    }
    assert_eq!(cols[0], cols[1]);
}

/// `analyse DIR` recomputes, from the VTU snapshots alone, the same powers as the run computed.
#[test]
fn analyse_recomputes_the_decomposition_from_snapshots() {
    let mut sw = StandingWave::new(125.0, 0.2, 24);
    sw.t_end_over_t_lin = Some(0.05);
    sw.snapshot_every_t_lin = 0.01; // a snapshot at every energy row
    let case = sw.case().unwrap();
    let dir = std::env::temp_dir().join(format!("sph-energy-analyse-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    run(
        &case,
        &RunConfig {
            out_dir: dir.clone(),
            snapshots: true,
            decomposition: true,
            ..RunConfig::new(&dir)
        },
        &mut Quiet,
    )
    .unwrap();
    let rows = sph_energy::analyse::analyse(&dir).unwrap().rows;
    let (h, energy) = read_csv(&dir.join("energy.csv")).unwrap();
    assert_eq!(rows.len(), energy.len());
    let c = |n: &str| h.iter().position(|x| x == n).unwrap();
    for (a, e) in rows.iter().zip(&energy) {
        assert_eq!(a.t, e[c("t")]);
        assert_eq!(a.p_db, e[c("P_DB")]);
        assert_eq!(a.dec.p_omega, e[c("P_omega")]);
        assert_eq!(a.dec.p_fs_mls, e[c("P_FS_mls")]);
        assert_eq!(a.dec.de_omega, e[c("dE_omega")]);
        assert_eq!(a.dec.de_fs_sub, e[c("dE_FS_sub")]);
    }
    // the snapshots' per-particle shares of P_DB (the scheme) and P_DB^Q (the resolved field)
    // add up to the rows' powers (summed in another order: to rounding)
    let pvd = sph_energy::output::read_pvd(&dir.join("snapshots.pvd")).unwrap();
    assert_eq!(pvd.len(), energy.len());
    for ((_, file), e) in pvd.iter().zip(&energy) {
        let v = sph_energy::output::read_vtu(&dir.join(file)).unwrap();
        let sum = |n: &str| v.get(n).unwrap().1.iter().sum::<f64>();
        for (field, col) in [("p_db", "P_DB"), ("p_db_q", "P_DB_q")] {
            let want = e[c(col)];
            assert!(
                (sum(field) - want).abs() <= 1e-12 * want.abs(),
                "{file}: Σ {field} = {:e}, {col} = {want:e}",
                sum(field)
            );
        }
    }
    let (h2, _) = read_csv(&dir.join("decomposition.csv")).unwrap();
    let names: Vec<&str> = sph_energy::records::ANALYSE_COLUMNS
        .iter()
        .map(|c| c.name)
        .collect();
    assert_eq!(h2, names);
    let _ = std::fs::remove_dir_all(dir);
}

/// The two terms of the decomposition at t = 0 of the standing wave (Re = 125, ε = 0.1, IC-N)
/// against linear theory (the exact powers: one-sided derivatives of the reference at t = 0).
/// The paper's forms converge at first order at the surface (P_FS^MLS) and about second order in
/// the volume (P_ω^MLS, through its surface layer); the second-order forms of docs/theory.md
/// §7.3 (quadratic MLS; the surface integral on the surface) converge faster. Measured
/// (docs/validation/free-surface-term/README.md): P_FS^MLS +9.6 %, +7.2 %; P_FS^Q +2.5 %, +0.55 %;
/// P_ω^MLS −32 %, −11 %; P_ω^Q −2.9 %, −0.2 % at H/Δx 50, 100.
#[test]
fn second_order_forms_converge_to_linear_theory_at_t0() {
    use sph_energy::analytic::{Method, Start, reference};
    let dt = 1e-4;
    let r = reference(125.0, 2.0 * PI, Start::NormalMode, Method::Laplace, dt, 2).unwrap();
    let d0 = |v: &[f64]| (-3.0 * v[0] + 4.0 * v[1] - v[2]) / (2.0 * dt);
    let (exact_fs, exact_om) = (d0(&r.de_fs), d0(&r.de_omega));
    let mut rows = Vec::new();
    for n in [50usize, 100] {
        let setup = StandingWave::new(125.0, 0.1, n)
            .case()
            .unwrap()
            .build()
            .unwrap();
        let st = &setup.state;
        let e0: f64 = (0..st.len())
            .map(|i| 0.5 * st.mass[i] * (st.vel[i][0].powi(2) + st.vel[i][1].powi(2)))
            .sum();
        let mut d = Diagnostics::default();
        let p = d.evaluate(&setup.scheme, st, Convention::Standard).unwrap();
        assert_eq!(p.n_quadratic_flagged, 0);
        let err = |x: f64, exact: f64| x / e0 / exact - 1.0;
        rows.push([
            err(p.p_fs_mls, exact_fs),
            err(p.p_fs_q, exact_fs),
            err(p.p_omega, exact_om),
            err(p.p_omega_q, exact_om),
        ]);
    }
    eprintln!("[FS^MLS, FS^Q, ω^MLS, ω^Q] relative errors at H/Δx 50, 100: {rows:?}");
    let [paper_fs, q_fs, paper_om, q_om] =
        [0, 1, 2, 3].map(|c| [rows[0][c].abs(), rows[1][c].abs()]);
    // the paper's surface sum: first order (the error falls by less than 2.5 when Δx halves)
    assert!(
        paper_fs[1] > 0.05 && paper_fs[0] / paper_fs[1] < 2.5,
        "{paper_fs:?}"
    );
    // the second-order forms: within 1 % at 100, the surface term's error falling by ≥ 3, the
    // enstrophy term's at least five times below the paper's form
    assert!(q_fs[1] < 0.01 && q_fs[0] / q_fs[1] > 3.0, "{q_fs:?}");
    assert!(
        q_om[1] < 0.01 && q_om[1] < paper_om[1] / 5.0,
        "{q_om:?} vs {paper_om:?}"
    );
}

/// The Monaghan–Cleary operator carries a bulk viscosity λ = μ (paper eq. IV.29), so the bulk
/// term that closes the decomposition is −(2μ + λ)∫(div u)² = −3μ∫(div u)² (docs/theory.md §0.3).
/// On the potential flow u = ∇φ, φ = A exp(−r²/s²), there is no vorticity and no surface (the
/// field is 1e-11 of its peak at the block's edge), and −2μ∫D:D = −2μ∫(∇²φ)² for a decaying
/// field, so P_{D+B}^SPH → −3μ∫(∇²φ)² = −12π μ A²/s² (with λ = 0 it would be −8π μ A²/s²), and the
/// second-order forms close it: P_ω^Q + P_B^Q + P_FS^Q → P_{D+B}^SPH.
#[test]
fn monaghan_cleary_bulk_viscosity_closes_with_the_bulk_term() {
    let (amp, s, mu) = (1e-3, 0.1, 0.01);
    let exact = -12.0 * PI * mu * amp * amp / (s * s);
    let mut rows = Vec::new();
    for per_s in [10usize, 20] {
        let dx = s / per_s as f64;
        let half = (0.5 / dx).round() as i64;
        let mut pos = Vec::new();
        for k in -half..half {
            for i in -half..half {
                pos.push([(i as f64 + 0.5) * dx, (k as f64 + 0.5) * dx]);
            }
        }
        let vel: Vec<Vec2> = pos
            .iter()
            .map(|p| {
                let phi = amp * (-(p[0] * p[0] + p[1] * p[1]) / (s * s)).exp();
                [-2.0 * p[0] / (s * s) * phi, -2.0 * p[1] / (s * s) * phi]
            })
            .collect();
        let st = state(pos, vel, dx);
        let (pw, p) = open_box_powers(&st, dx, mu);
        rows.push([
            pw.budget.db / exact - 1.0,
            p.p_bulk_q / exact - 1.0,
            p.p_omega_q / exact,
            p.p_fs_q / exact,
            (p.p_omega_q + p.p_bulk_q + p.p_fs_q) / pw.budget.db - 1.0,
            p.p_db_q / exact - 1.0,
        ]);
    }
    eprintln!(
        "[P_DB, P_B^Q, P_ω^Q, P_FS^Q, closure, P_DB^Q] relative to −12πμA²/s² at s/Δx 10, 20: {rows:?}"
    );
    // measured: P_DB −3.6 %, −0.96 % (second order); with λ = 0 it would tend to −33 %
    let db = [rows[0][0].abs(), rows[1][0].abs()];
    assert!(db[1] < 0.015 && db[0] / db[1] > 3.0, "P_DB: {db:?}");
    for r in &rows {
        // nothing rotates, nothing reaches the edge of the block
        assert!(r[2].abs() < 1e-9 && r[3].abs() < 1e-9, "{r:?}");
    }
    // the bulk term and the closure: the MLS divergence converges at second order in the bulk
    let (bulk, closure) = (
        [rows[0][1].abs(), rows[1][1].abs()],
        [rows[0][4].abs(), rows[1][4].abs()],
    );
    assert!(bulk[1] < 0.05 && bulk[0] / bulk[1] > 3.0, "P_B^Q: {bulk:?}");
    assert!(
        closure[1] < 0.05 && closure[0] / closure[1] > 3.0,
        "closure: {closure:?}"
    );
    // the continuum dissipation of the particles' field (theory §7.4) converges to the same
    assert!(
        rows[1][5].abs() < 0.05 && rows[0][5].abs() / rows[1][5].abs() > 3.0,
        "{rows:?}"
    );
}

/// The split of the mismatch (docs/theory.md §7.4) on the standing wave (Re 125, ε 0.4, IC-N, to
/// half a period): the surface sum ΔE_FS^Q against its volume form on the same field converges
/// at about second order, the scheme's excess dissipation over the continuum one of its own field
/// at about first order. Measured here 12.1 → 3.8 % and 8.2 → 3.5 % (H/Δx 40 → 80), while the
/// mismatch, where the two partly cancel, goes 1.4 → 2.1 %; to t_f at H/Δx 50, 100, 200 the
/// runs give 9.2, 2.5, 0.49 % and 6.4, 2.9, 1.3 % (docs/validation/free-surface-term/README.md).
#[test]
fn surface_term_converges_to_its_volume_form_and_the_scheme_excess_at_first_order() {
    let mut found = Vec::new();
    for n in [40usize, 80] {
        let mut sw = StandingWave::new(125.0, 0.4, n);
        sw.t_end_over_t_lin = Some(0.5);
        let case = sw.case().unwrap();
        let dir = std::env::temp_dir().join(format!("sph-energy-split-{}-{n}", std::process::id()));
        let s = run(
            &case,
            &RunConfig {
                out_dir: dir.clone(),
                snapshots: false,
                ..RunConfig::new(&dir)
            },
            &mut Quiet,
        )
        .unwrap();
        let _ = std::fs::remove_dir_all(dir);
        let d = s.decomposition.unwrap();
        let excess = (d.de_db_q - s.final_energies.budget.db) / d.de_db_q.abs();
        assert!((excess - d.dissipation_excess_q).abs() < 1e-12);
        found.push([d.fs_closure_q, excess, d.fs_mismatch_q]);
    }
    eprintln!("[surface vs volume, excess, mismatch] at H/Δx 40, 80: {found:?}");
    let [(c0, c1), (e0, e1)] = [0, 1].map(|k| (found[0][k].abs(), found[1][k].abs()));
    assert!(c0 / c1 > 3.0, "surface vs volume {c0} → {c1}");
    assert!(e0 / e1 > 1.6 && e1 > 0.0, "excess {e0} → {e1}");
}
