//! A prescribed roll against the linear potential solution (docs/theory.md §10.7): the liquid's
//! moment about the pivot and its horizontal force, first harmonics beside the free oscillation
//! the start leaves. The sweep through resonance at three resolutions is
//! docs/validation/sloshing/README.md §2b.

use num_complex::Complex64;
use sph_energy::analytic::sloshing::{RectTank, first_harmonic};
use sph_energy::case::SignalSpec;

mod common;
use common::{load_case, run_in_dir, run_rows};

/// Roll θ = θ0 r(t) sin ωt about the bottom's centre (z_O = −d), ω = 0.6 ω₁, θ0 = 0.004 (the
/// walls move 0.002 L at the still surface, as the sway test's), ν = 1e-4, L/Δx = 40, four
/// periods after a two-period ramp: the first harmonics of M_O and F_x against the linear
/// solution with the modes damped and the wall layers' shear (eq. 10.13–10.17), amplitude within
/// 3 % and phase within 3° (measured: M_O 0.6 % low, 0.0°; F_x 1.1 % high, 0.9°); and the lab
/// closure holds after the first period. At ν = 1e-3 the layers' part is larger and the
/// comparison is on the validation page (docs/validation/sloshing/README.md §2b).
#[test]
fn forced_roll_loads_match_linear_theory() {
    let mut case = load_case("sloshing_forced_roll.toml");
    case.particles.dx = 1.0 / 40.0;
    case.fluid.nu = 1e-4;
    let t = RectTank {
        breadth: 1.0,
        depth: 0.5,
        g: 1.0,
        nu: case.fluid.nu,
        rho: 1.0,
    };
    let (w1, w) = (t.omega(1), 0.6 * t.omega(1));
    let period = 2.0 * std::f64::consts::PI / w;
    let theta0 = 0.004;
    let tank = case.tank.as_mut().unwrap();
    assert_eq!(tank.pivot, [0.5, 0.0]);
    tank.roll = Some(SignalSpec {
        amplitude: Some(theta0),
        period: Some(period),
        phase: 0.0,
        ramp: 2.0 * period,
        series: None,
    });
    case.time.t_end = 6.0 * period;
    let (_, rows) = run_rows(&case, "forced-roll", false);
    let win: Vec<_> = rows.iter().filter(|r| r.t >= 3.0 * period).collect();
    let time: Vec<f64> = win.iter().map(|r| r.t).collect();
    let lin = t.roll_loads(w, -0.5, 200, true);
    let free = Some((w1, t.decay_rate(1)));
    let harmonic = |pick: fn(&sph_energy::records::TankRow) -> f64| {
        let y: Vec<f64> = win.iter().map(|r| pick(&r.tank.unwrap())).collect();
        let (a, b) = first_harmonic(&time, &y, w, free);
        // θ = θ0 sin ωt = Re(−iθ0 e^{iωt}): a load θ0 (Re R sin ωt + Im R cos ωt)
        Complex64::new(b, a) / theta0
    };
    let (m, f) = (harmonic(|k| k.moment), harmonic(|k| k.f_x));
    let report = |name: &str, got: Complex64, want: Complex64| {
        let r = got / want;
        eprintln!(
            "roll 0.6: {name} SPH {got:.4e}, linear {want:.4e}: |·| ratio {:.4}, phase {:+.2}°",
            r.norm(),
            r.arg().to_degrees()
        );
        r
    };
    for (name, got, want) in [("M_O", m, lin.moment), ("F_x", f, lin.force_x)] {
        let r = report(name, got, want);
        assert!(
            (r.norm() - 1.0).abs() < 0.03,
            "{name} amplitude ratio {}",
            r.norm()
        );
        let dp = r.arg().to_degrees();
        assert!(dp.abs() < 3.0, "{name} phase {dp}°");
    }
    // after the first period (the first rows compare the start's settling with the little the
    // roll has put in by then)
    let worst = rows
        .iter()
        .filter(|r| r.t > period)
        .map(|r| r.tank.unwrap().residual_lab.abs())
        .fold(0.0, f64::max);
    eprintln!("roll 0.6: max |residual_lab| after a period {worst:.2e}");
    assert!(worst < 1e-3, "residual_lab {worst}");
}

/// SPHERIC 10's lateral impact (cases/spheric10_water.toml) at ten rows, Δx = 9 mm, to 2.6 s:
/// past the first wave that overturns onto the left wall (at 2.19 s at Δx = 4 mm). The lab
/// budget closes through the impact, |residual_lab| within 1e-3 of the tank's work; Sensor 1
/// (read at every step) sees the impact: a reading above the hydrostatic pressure of the whole
/// depth, ρ0 g × 93 mm. The three resolutions are docs/validation/sloshing-impact/README.md.
#[test]
fn the_lateral_impact_closes_its_budget() {
    let mut case = load_case("spheric10_water.toml");
    case.particles.dx = 0.009;
    case.time.t_end = 2.6;
    let (dir, s, rows) = run_in_dir(&case, "s10", false);
    let (head, gauge) = sph_energy::output::read_csv(&dir.join("probes.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let w_tank = rows.last().unwrap().tank.unwrap().w_tank;
    let worst = rows
        .iter()
        .map(|r| r.tank.unwrap().residual_lab.abs())
        .fold(0.0, f64::max);
    let col = head.iter().position(|h| h == "S1_p").unwrap();
    let (t_peak, peak) = gauge
        .iter()
        .map(|r| (r[0], r[col]))
        .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    eprintln!(
        "SPHERIC 10 at 9 mm: {} steps, {} gauge rows; W_tank {w_tank:.3} J/m, max |residual_lab| \
         {worst:.2e}; Sensor 1 peak {peak:.0} Pa at {t_peak:.3} s",
        s.steps,
        gauge.len()
    );
    assert_eq!(gauge.len() as u64, s.steps + 1);
    assert!(
        worst < 1e-3 * w_tank,
        "residual_lab {worst} of W_tank {w_tank}"
    );
    assert!(
        peak > 998.0 * 9.81 * 0.093 && t_peak > 1.5,
        "{peak} Pa at {t_peak} s"
    );
}
