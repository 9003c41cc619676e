//! The tank on a rolling structure with a moving mass (SPHERIC benchmark 9, docs/theory.md
//! §10.6): with a liquid of negligible mass the run's roll is the empty structure's equation of
//! motion, integrated here on its own; with water the budget of liquid and structure closes as
//! the sway rig's does.

mod common;

use sph_energy::case::Case;
use sph_energy::records::EnergyRow;

/// The benchmark at spacing `dx` (0.009: ten rows of water, 90 mm).
fn case(dx: f64, t_end: f64) -> Case {
    let mut c = common::load_case("spheric9_water.toml");
    c.particles.dx = dx;
    c.time.t_end = t_end;
    c.time.energy_interval = 0.02;
    c
}

/// The empty structure of the benchmark, its own RK4 at a small step: (I0 + m ξ²) θ'' + 2 m ξ ξ' θ'
/// − g S_G sin θ + m g ξ cos θ = −K_df tanh(θ'/ε) − B_φ θ', ξ = A sin(2πt/T); θ at each of `times`.
fn empty_structure(times: &[f64]) -> Vec<f64> {
    let (i0, sg, m, kdf, b, g, eps) = (26.9, -29.2, 4.978, 0.540, 0.326, 9.81, 1e-3);
    let (amp, w) = (0.1, 2.0 * std::f64::consts::PI / 1.94);
    let acc = |t: f64, th: f64, om: f64| {
        let (xi, dxi) = (amp * (w * t).sin(), amp * w * (w * t).cos());
        (-kdf * (om / eps).tanh() - b * om - 2.0 * m * xi * dxi * om + g * sg * th.sin()
            - m * g * xi * th.cos())
            / (i0 + m * xi * xi)
    };
    let (mut t, mut th, mut om, dt) = (0.0f64, 0.0f64, 0.0f64, 1e-4f64);
    let mut out = Vec::new();
    for &target in times {
        while t < target - 1e-12 {
            let h = dt.min(target - t);
            let (k1x, k1v) = (om, acc(t, th, om));
            let (k2x, k2v) = (
                om + 0.5 * h * k1v,
                acc(t + 0.5 * h, th + 0.5 * h * k1x, om + 0.5 * h * k1v),
            );
            let (k3x, k3v) = (
                om + 0.5 * h * k2v,
                acc(t + 0.5 * h, th + 0.5 * h * k2x, om + 0.5 * h * k2v),
            );
            let (k4x, k4v) = (om + h * k3v, acc(t + h, th + h * k3x, om + h * k3v));
            th += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            om += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            t += h;
        }
        out.push(th);
    }
    out
}

fn theta(rows: &[EnergyRow]) -> (Vec<f64>, Vec<f64>) {
    rows.iter().map(|r| (r.t, r.tank.unwrap().theta)).unzip()
}

/// With the liquid's density a millionth of water's, its moment is nothing to the structure: the
/// run's θ(t) over two drive periods is the empty structure's, integrated on its own, to within
/// 1e-3 of its largest roll (measured 8e-7 of it: the friction's smoothed sign and the stages'
/// coupling included).
#[test]
fn with_a_massless_liquid_the_roll_is_the_empty_structures() {
    let mut c = case(0.009, 4.0);
    c.fluid.rho0 *= 1e-6;
    let (_, rows) = common::run_rows(&c, "roll-empty", false);
    let (t, th) = theta(&rows);
    let want = empty_structure(&t);
    let peak = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = th
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("empty structure: max |θ| {peak:.4e} rad, largest difference {worst:.3e}");
    assert!(peak > 0.01, "{peak}");
    assert!(worst < 1e-3 * peak, "{worst} against {peak}");
}

/// With water (Δx = 9 mm, ten rows, two drive periods): the liquid's moment drives the structure, and
/// the lab budget of liquid and structure — the rail's drive, the friction and the damper put in
/// and take out what the structure and the liquid store and the liquid loses — closes to the
/// time integration's error, as the sway rig's (tests/sloshing.rs): max |residual_lab| 4.9e-6.
#[test]
fn the_roll_dampers_budget_closes() {
    let (s, rows) = common::run_rows(&case(0.009, 4.0), "roll-water", false);
    let worst = rows
        .iter()
        .map(|r| r.tank.unwrap().residual_lab.abs())
        .fold(0.0, f64::max);
    let last = rows.last().unwrap().tank.unwrap();
    let (t, th) = theta(&rows);
    let empty = empty_structure(&t);
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    eprintln!(
        "water: max |residual_lab| {worst:.3e}, W_rig {:.4e}, dE_rig {:.4e}, dE_M_lab {:.4e} J/m; \
         max |θ| {:.4e} (empty {:.4e})",
        last.w_rig,
        last.de_rig,
        last.de_m_lab,
        peak(&th),
        peak(&empty)
    );
    // (at ten rows the budget's dissipation is δ-SPH's and the walls': the share warns)
    assert!(
        s.warnings.iter().all(|w| !w.contains("residual")),
        "{:?}",
        s.warnings
    );
    assert!(worst < 2e-5, "{worst}");
    // the liquid takes part: its moment changes the roll
    let differs = th
        .iter()
        .zip(&empty)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(differs > 0.01 * peak(&empty), "{differs}");
}

/// The benchmark's structure damped hard (B_φ = 50 N m s, a damping ratio of 0.29, so the start
/// has died out after eight drive periods) with glycerin at seven rows (Δx = 12 mm): over the
/// last period the rail drive's work equals what the friction, the damper and the liquid
/// dissipate within 2 % (the structure's and the liquid's energies come back to their values a
/// period earlier); the drive's work is W_rig plus the friction and damper's, integrated here
/// from the roll rate.
#[test]
fn in_the_periodic_state_the_drive_pays_for_the_losses() {
    let period = 1.94;
    let mut c = case(0.012, 8.0 * period);
    c.fluid.rho0 = 1261.0;
    c.fluid.nu = 7.41e-4;
    let rr = c.tank.as_mut().unwrap().roll_rig.as_mut().unwrap();
    rr.linear_damping = 50.0;
    let (kdf, b, eps, span) = (
        rr.dry_friction,
        rr.linear_damping,
        rr.friction_width,
        rr.span,
    );
    let (_, rows) = common::run_rows(&c, "roll-periodic", false);
    let last: Vec<_> = rows.iter().filter(|r| r.t >= 7.0 * period - 1e-9).collect();
    let damper = last
        .windows(2)
        .map(|w| {
            let p = |om: f64| (kdf * (om / eps).tanh() * om + b * om * om) / span;
            let (a, z) = (w[0].tank.unwrap(), w[1].tank.unwrap());
            0.5 * (p(a.omega) + p(z.omega)) * (w[1].t - w[0].t)
        })
        .sum::<f64>();
    let (a, z) = (last[0], *last.last().unwrap());
    let lost = |r: &EnergyRow| -(r.de_db + r.de_wall + r.extras.map_or(0.0, |x| x.de_delta));
    let liquid = lost(z) - lost(a);
    let drive = z.tank.unwrap().w_rig - a.tank.unwrap().w_rig + damper;
    let stored = |r: &EnergyRow| {
        let k = r.tank.unwrap();
        k.de_rig + k.de_m_lab + r.e_c
    };
    eprintln!(
        "periodic roll: drive {drive:.4e}, friction + damper {damper:.4e}, liquid {liquid:.4e} \
         J/m a period; stored energy changed {:.3e}",
        stored(z) - stored(a)
    );
    assert!(
        liquid > 0.05 * drive,
        "the liquid takes part: {liquid} of {drive}"
    );
    let gap = (drive - damper - liquid) / drive;
    assert!(
        gap.abs() < 0.02,
        "in {drive}, dissipated {}",
        damper + liquid
    );
}

/// A tank on two structures, or a structure without inertia, is refused, naming the field.
#[test]
fn a_bad_roll_rig_is_refused() {
    let mut c = case(0.009, 1.0);
    let rr = c.tank.as_ref().unwrap().roll_rig.clone().unwrap();
    c.tank.as_mut().unwrap().rig = Some(sph_energy::case::RigSpec {
        mass: 1.0,
        stiffness: 1.0,
        damping: 0.0,
        x0: 0.0,
        v0: 0.0,
        force: None,
    });
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("tank.roll_rig"), "{e}");
    c.tank.as_mut().unwrap().rig = None;
    c.tank.as_mut().unwrap().roll_rig = Some(sph_energy::case::RollRigSpec {
        inertia: -1.0,
        ..rr
    });
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("tank.roll_rig.inertia"), "{e}");
}
