//! Small versions of the dam-break validation (docs/validation/dam-break/README.md) against the
//! experiments' data kept in docs/validation/dam-break/data: the collapsing column's front against Martin
//! & Moyce (1952) and the far-wall pressure at P1 against Buchner (2002), at the coarsest
//! resolution that shows them, with the deviations measured there as the bounds.

use sph_energy::case::Case;
use sph_energy::integrator::Rk4;
use sph_energy::run::{Quiet, RunConfig, run};
use sph_energy::scheme::Workspace;
use std::path::Path;

mod common;
use common::load_case as load;

/// The (x, y) rows of a data file of docs/validation/dam-break/data (`#` comments, one header line).
fn data(name: &str) -> Vec<(f64, f64)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/validation/dam-break/data")
        .join(name);
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            let (a, b) = l.split_once(',').unwrap();
            (a.trim().parse().unwrap(), b.trim().parse().unwrap())
        })
        .collect()
}

/// Linear interpolation of the sorted series `s` at x.
fn interp(s: &[(f64, f64)], x: f64) -> f64 {
    let k = s.partition_point(|p| p.0 < x).clamp(1, s.len() - 1);
    let ((x0, y0), (x1, y1)) = (s[k - 1], s[k]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// The front (the largest particle x) of `case` every `every` in time to its end.
fn front(case: &Case, every: f64) -> Vec<(f64, f64)> {
    let setup = case.build().unwrap();
    let mut st = setup.state.clone();
    let (mut ws, mut rk) = (Workspace::default(), Rk4::default());
    let xmax =
        |st: &sph_energy::particles::State| st.pos.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
    let mut out = vec![(0.0, xmax(&st))];
    let mut next = every;
    while st.t < case.time.t_end - 1e-12 {
        let left = next.min(case.time.t_end) - st.t;
        rk.step(&setup.scheme, &mut ws, &mut st, &setup.control, left)
            .unwrap();
        if st.t >= next - 1e-9 {
            out.push((st.t, xmax(&st)));
            next += every;
        }
    }
    out
}

/// The column a × 2a (cases/martin_moyce.toml at a/Δx = 20): its front Z = x/a against Martin &
/// Moyce's T = t √(2g/a) leads the experiment, whose clock starts as the gate is lifted; with
/// the best shift of that origin (ΔT ∈ [0, 0.4]) the mean deviation is under 2 % and the
/// largest under 10 % (measured: ΔT = 0.119, −0.58 % and 7.9 % here; −0.6 % and 6.9 % at
/// a/Δx = 40).
#[test]
fn the_column_front_follows_martin_and_moyce() {
    let mut case = load("martin_moyce.toml");
    case.particles.dx = 0.05;
    let sph: Vec<(f64, f64)> = front(&case, 0.01)
        .into_iter()
        .map(|(t, x)| (t * 2f64.sqrt(), x))
        .collect();
    let t_last = sph.last().unwrap().0;
    let exp: Vec<(f64, f64)> = data("martin_moyce_1952_n2.csv")
        .into_iter()
        .filter(|&(t, _)| t > 0.0 && t <= t_last)
        .collect();
    assert!(exp.len() >= 10, "{} points", exp.len());
    let dev = |shift: f64| -> Vec<f64> {
        exp.iter()
            .map(|&(t, z)| (interp(&sph, (t - shift).max(0.0)) - z) / z)
            .collect()
    };
    let cost = |s: f64| dev(s).iter().map(|d| d * d).sum::<f64>();
    let best = (0..=400)
        .map(|k| k as f64 * 0.001)
        .min_by(|a, b| cost(*a).total_cmp(&cost(*b)))
        .unwrap();
    let (d0, ds) = (dev(0.0), dev(best));
    let mean = |d: &[f64]| d.iter().sum::<f64>() / d.len() as f64;
    let largest = |d: &[f64]| d.iter().map(|v| v.abs()).fold(0.0, f64::max);
    eprintln!(
        "Martin & Moyce, a/Δx = 20, {} points: mean {:+.2} %, largest {:.2} %; shifted by ΔT = {best:.3}: mean {:+.2} %, largest {:.2} %",
        exp.len(),
        100.0 * mean(&d0),
        100.0 * largest(&d0),
        100.0 * mean(&ds),
        100.0 * largest(&ds)
    );
    assert!(mean(&d0) > 0.0, "the computed front leads");
    assert!(best > 0.05 && best < 0.3, "ΔT = {best}");
    assert!(mean(&ds).abs() < 0.02 && largest(&ds) < 0.10, "{ds:?}");
}

/// The dam break of cases/dam_break.toml with free-slip walls at H/Δx = 20: the water reaches
/// Buchner's gauge P1 after his measured rise (t √(g/H) = 2.49; the computed one rises at 2.60 at
/// H/Δx = 40, 3.2 here) and before 3.3, and the run-up plateau's mean pressure over 4.5–5.5 is
/// his within 15 % (0.47–0.48 against 0.53 at H/Δx = 40–160; the impact itself is not resolved,
/// docs/validation/dam-break/README.md).
#[test]
fn the_far_wall_pressure_follows_buchner() {
    let mut case = load("dam_break.toml");
    case.particles.dx = 0.05;
    for s in [
        &mut case.domain.x_min,
        &mut case.domain.x_max,
        &mut case.domain.z_min,
    ] {
        *s = sph_energy::domain::Side::FreeSlip;
    }
    case.time.t_end = 6.5;
    let dir = std::env::temp_dir().join(format!("sph-energy-buchner-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = RunConfig {
        snapshots: false,
        decomposition: false,
        ..RunConfig::new(&dir)
    };
    run(&case, &cfg, &mut Quiet).unwrap();
    let (header, rows) = sph_energy::output::read_csv(&dir.join("probes.csv")).unwrap();
    let c = header.iter().position(|h| h == "P1_p").unwrap();
    let p1: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[c])).collect();
    let exp = data("buchner_2002_p1.csv");
    let rise = |s: &[(f64, f64)]| s.iter().find(|p| p.1 > 0.1).unwrap().0;
    let mean = |s: &[(f64, f64)], a: f64, b: f64| {
        let v: Vec<f64> = s
            .iter()
            .filter(|p| p.0 >= a && p.0 <= b)
            .map(|p| p.1)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (r_sph, r_exp) = (rise(&p1), rise(&exp));
    let (m_sph, m_exp) = (mean(&p1, 4.5, 5.5), mean(&exp, 4.5, 5.5));
    eprintln!(
        "P1: rise {r_sph:.3} (Buchner {r_exp:.3}), mean 4.5–5.5 {m_sph:.3} (Buchner {m_exp:.3})"
    );
    assert!(r_sph > r_exp && r_sph < 3.3, "rise at {r_sph}");
    assert!((m_sph / m_exp - 1.0).abs() < 0.15, "{m_sph} vs {m_exp}");
    let _ = std::fs::remove_dir_all(dir);
}
