//! Moving tanks (docs/theory.md §10) against independent references: exact conservation (the
//! tank-frame budget with the body force's work, and the lab-frame budget with the tank's work,
//! close to the time-integration error; liquid + structure on a rig), the linear sloshing
//! frequency ω₁² = g k tanh(k d), and the linear potential force under sway (Faltinsen & Timokha
//! 2009). The long versions, at three resolutions, are docs/validation/sloshing/README.md.

use sph_energy::analytic::sloshing::{RectTank, first_harmonic, fit_damped_harmonic};
use sph_energy::case::Case;
use sph_energy::case::{SignalSpec, TankSpec};
use sph_energy::records::EnergyRow;
use sph_energy::run::{Quiet, RunConfig, run};

mod common;
use common::load_case as load;

fn run_rows(case: &Case, tag: &str) -> Vec<EnergyRow> {
    let dir = std::env::temp_dir().join(format!("sph-energy-slosh-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = RunConfig {
        snapshots: false,
        decomposition: false,
        ..RunConfig::new(&dir)
    };
    run(case, &cfg, &mut Quiet).unwrap();
    let rows = EnergyRow::read(&dir.join("energy.csv")).unwrap();
    let _ = std::fs::remove_dir_all(dir);
    rows
}

/// The largest |residual| and |residual_lab| over the rows after t0 (the first rows compare the
/// start's transient with the little exchanged by then).
fn worst_residuals(rows: &[EnergyRow], t0: f64) -> (f64, f64) {
    rows.iter()
        .filter(|r| r.t > t0)
        .fold((0.0, 0.0), |(a, b), r| {
            (
                f64::max(a, r.residual.abs()),
                f64::max(b, r.tank.unwrap().residual_lab.abs()),
            )
        })
}

fn harmonic(amplitude: f64, period: f64, ramp: f64) -> Option<SignalSpec> {
    Some(SignalSpec {
        amplitude: Some(amplitude),
        period: Some(period),
        phase: 0.0,
        ramp,
        series: None,
    })
}

fn tank() -> RectTank {
    RectTank {
        breadth: 1.0,
        depth: 0.5,
        g: 1.0,
        nu: 1e-3,
        rho: 1.0,
    }
}

/// The free-decay tank (L/Δx = 30) surging, heaving and rolling at once, the last two through
/// a spline of sampled points: the tank-frame budget, whose body force works on the liquid
/// (ΔE_ext), and the lab-frame budget, where the tank's work W_tank comes in, both close at
/// every row to the time-integration error of the energy exchanged, and no particle leaves.
#[test]
fn moving_tank_budget_closes_in_both_frames() {
    let mut case = load("sloshing_free_decay.toml");
    case.particles.dx = 1.0 / 30.0;
    case.time.t_end = 4.0;
    case.time.energy_interval = 0.05;
    let roll: Vec<[f64; 2]> = (0..=50)
        .map(|k| {
            let t = k as f64 * 0.1;
            [t, 0.05 * (1.0 - (1.9 * t).cos())]
        })
        .collect();
    case.tank = Some(TankSpec {
        pivot: [0.5, 0.25],
        surge: harmonic(0.01, 3.0, 1.0),
        heave: harmonic(0.005, 2.1, 0.5),
        roll: Some(SignalSpec {
            amplitude: None,
            period: None,
            phase: 0.0,
            ramp: 0.0,
            series: Some(roll),
        }),
        rig: None,
        roll_rig: None,
    });
    let rows = run_rows(&case, "move");
    let last = rows.last().unwrap();
    let tk = last.tank.unwrap();
    assert!(tk.theta.abs() > 0.01 && tk.de_ext.abs() > 0.1 * last.e_k.max(1e-12));
    assert_eq!(
        rows.iter().map(|r| r.extras.unwrap().escaped).max(),
        Some(0)
    );
    let (res, res_lab) = worst_residuals(&rows, 0.5);
    eprintln!(
        "moving tank: max |residual| {res:.3e}, lab {res_lab:.3e}, dE_ext {:.3e}, W_tank {:.3e}",
        tk.de_ext, tk.w_tank
    );
    assert!(res < 5e-4 && res_lab < 5e-4, "{res} {res_lab}");
}

/// A `[tank]` table without motion writes the loads and leaves the particles bitwise as they
/// are without it; the fluid's force on a tank at rest with still water is its weight.
#[test]
fn fixed_tank_changes_nothing_and_feels_the_weight() {
    let mut case = load("sloshing_free_decay.toml");
    case.particles.dx = 1.0 / 20.0;
    case.time.t_end = 0.5;
    case.initial.u = "0".into();
    case.initial.w = "0".into();
    let with = run_rows(&case, "fixed-with");
    case.tank = None;
    let without = run_rows(&case, "fixed-without");
    for (a, b) in with.iter().zip(&without) {
        assert_eq!(a.e_k.to_bits(), b.e_k.to_bits());
        assert_eq!(a.residual.to_bits(), b.residual.to_bits());
    }
    let weight = 1.0 * 0.5 * 1.0; // ρ L d g
    let f = with[0].tank.unwrap();
    assert!(
        (f.f_z + weight).abs() < 0.01 * weight,
        "{} vs {}",
        f.f_z,
        -weight
    );
    assert!(f.f_x.abs() < 1e-3 * weight);
}

/// Free decay of the first mode (L/Δx = 40, three periods): the frequency of the fluid's force
/// on the tank is ω₁ of linear theory within 1 %, and its decay rate is of the size of the
/// boundary-layer estimate (the report shows it converging; at this resolution the Stokes layer
/// is 1.4 spacings thick).
#[test]
fn free_decay_frequency_matches_linear_theory() {
    let mut case = load("sloshing_free_decay.toml");
    case.particles.dx = 1.0 / 40.0;
    let w1 = tank().omega(1);
    case.time.t_end = 3.0 * 2.0 * std::f64::consts::PI / w1;
    let rows = run_rows(&case, "decay");
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let f: Vec<f64> = rows.iter().map(|r| r.tank.unwrap().f_x).collect();
    let (w, g, rel) = fit_damped_harmonic(&t, &f, w1, 0.5);
    let g_bl = tank().decay_rate(1);
    eprintln!(
        "free decay: omega/omega_1 = {:.5}, gamma {g:.4} (estimate {g_bl:.4}), fit rms {rel:.3}",
        w / w1
    );
    assert!((w / w1 - 1.0).abs() < 0.01, "{}", w / w1);
    // measured 1.13 × the estimate here (the scheme's own dissipation adds to the layers')
    assert!(g > 0.95 * g_bl && g < 1.4 * g_bl, "{g} vs {g_bl}");
}

/// Sway at 0.6 ω₁ (L/Δx = 40, A = 0.002 L, four periods after a two-period ramp): the first
/// harmonic of the fluid's force against the linear potential solution, amplitude within 3 %
/// and phase within 3°; and over the last period the work of the tank equals what the liquid
/// took (dissipation, wall and compressible terms and its change of energy) to 1 % of W_tank's
/// swing.
#[test]
fn forced_sway_force_matches_linear_theory() {
    let mut case = load("sloshing_forced_sway.toml");
    case.particles.dx = 1.0 / 40.0;
    let w1 = tank().omega(1);
    let w = 0.6 * w1;
    let period = 2.0 * std::f64::consts::PI / w;
    let amp = 0.002;
    case.tank.as_mut().unwrap().surge = harmonic(amp, period, 2.0 * period);
    case.time.t_end = 6.0 * period;
    let rows = run_rows(&case, "sway");
    let win: Vec<&EnergyRow> = rows.iter().filter(|r| r.t >= 3.0 * period).collect();
    let t: Vec<f64> = win.iter().map(|r| r.t).collect();
    let f: Vec<f64> = win.iter().map(|r| r.tank.unwrap().f_x).collect();
    let (a, b) = first_harmonic(&t, &f, w, Some((w1, tank().decay_rate(1))));
    // x = A sin ωt, a_O = −Aω² sin ωt, linear F = −M a_O (re + i im) → F = M A ω² (re sin + …)
    let (re, im) = tank().force_ratio(w, 200, true);
    let m = tank().mass();
    let (amp_sph, amp_lin) = (a.hypot(b), m * amp * w * w * re.hypot(im));
    let (ph_sph, ph_lin) = (a.atan2(b), im.atan2(re));
    eprintln!(
        "sway 0.6: |F| {amp_sph:.5e} vs {amp_lin:.5e} ({:+.2} %), phase {:.2}° vs {:.2}°",
        100.0 * (amp_sph / amp_lin - 1.0),
        ph_sph.to_degrees(),
        ph_lin.to_degrees()
    );
    assert!((amp_sph / amp_lin - 1.0).abs() < 0.03);
    assert!((ph_sph - ph_lin).to_degrees().abs() < 3.0);
    // the last period's work balance in the lab: W_tank = Δ(E_M,lab + E_C) − ΔE_D+B − ΔE_wall
    // − ΔE_δ, to 1 % of W_tank's swing over the period
    let last: Vec<&EnergyRow> = rows.iter().filter(|r| r.t >= 5.0 * period - 1e-9).collect();
    let took = |r: &EnergyRow| {
        let tk = r.tank.unwrap();
        tk.de_m_lab + r.e_c - r.de_db - r.de_wall - r.extras.map_or(0.0, |x| x.de_delta)
    };
    let (a0, a1) = (last[0], *last.last().unwrap());
    let work = a1.tank.unwrap().w_tank - a0.tank.unwrap().w_tank;
    let liquid = took(a1) - took(a0);
    let swing = last
        .iter()
        .map(|r| r.tank.unwrap().w_tank)
        .fold(f64::NEG_INFINITY, f64::max)
        - last
            .iter()
            .map(|r| r.tank.unwrap().w_tank)
            .fold(f64::INFINITY, f64::min);
    eprintln!(
        "sway 0.6: last period W_tank {work:.4e}, the liquid took {liquid:.4e}, swing {swing:.4e}"
    );
    assert!(
        (work - liquid).abs() < 0.01 * swing,
        "{work} vs {liquid} ({swing})"
    );
}

/// The tank on a sway spring–mass tuned to ω₁ (cases/tld_sway.toml at L/Δx = 30, four periods):
/// liquid and structure exchange energy through the fluid's force, and the budget of both
/// closes to the time-integration error of the structure's energy; the liquid takes energy from
/// the structure (it starts at rest in the tank).
#[test]
fn tuned_liquid_damper_budget_closes() {
    let mut case = load("tld_sway.toml");
    case.particles.dx = 1.0 / 30.0;
    let w1 = tank().omega(1);
    case.time.t_end = 4.0 * 2.0 * std::f64::consts::PI / w1;
    case.time.energy_interval = 0.05;
    let rows = run_rows(&case, "tld");
    let e_s0 = 0.5 * 28.815 * 0.02 * 0.02;
    let worst = rows
        .iter()
        .map(|r| r.tank.unwrap().residual_lab.abs())
        .fold(0.0, f64::max);
    let last = rows.last().unwrap().tank.unwrap();
    eprintln!(
        "tld: max |residual_lab| {worst:.3e}, dE_rig/E_s0 {:.4}, dE_M_lab/E_s0 {:.4}",
        last.de_rig / e_s0,
        last.de_m_lab / e_s0
    );
    assert!(worst < 2e-5, "{worst}");
    // tuned to the liquid, the damper takes most of the structure's energy in its first beat
    // (measured −0.996)
    assert!(last.de_rig < -0.95 * e_s0, "{}", last.de_rig / e_s0);
}

/// Sway at resonance with a large amplitude (cases/sloshing_breaking.toml at L/Δx = 50, three
/// periods): bores cross the tank, jets run up the walls and fall back; no particle is ever
/// outside the tank, and both budgets close to the time-integration error of the impacts.
#[test]
fn breaking_at_resonance_holds_and_closes() {
    let mut case = load("sloshing_breaking.toml");
    case.particles.dx = 1.0 / 50.0;
    let w1 = RectTank {
        depth: 0.2,
        ..tank()
    }
    .omega(1);
    case.time.t_end = 3.0 * 2.0 * std::f64::consts::PI / w1;
    let rows = run_rows(&case, "breaking");
    assert_eq!(
        rows.iter().map(|r| r.extras.unwrap().escaped).max(),
        Some(0)
    );
    let last = rows.last().unwrap();
    let tk = last.tank.unwrap();
    // the motion has put in more than the liquid's potential energy at rest above the floor
    // (ρ g L d²/2 = 0.02)
    assert!(tk.w_tank > 0.01, "{}", tk.w_tank);
    let (res, res_lab) = worst_residuals(&rows, 2.0);
    eprintln!(
        "breaking: W_tank {:.4e}, dE_DB {:.4e}, max |residual| {res:.2e}, lab {res_lab:.2e}",
        tk.w_tank, last.de_db
    );
    assert!(res < 5e-3 && res_lab < 5e-3, "{res} {res_lab}");
}

/// The still tank of the equivalence test below: water 1 deep in a box 1 wide, under gravity
/// `g_z`, started hydrostatic under `g_start` (the apparent gravity), in a tank that heaves with
/// `heave`.
fn heave_case(walls: &str, g_z: f64, g_start: f64, heave: &str) -> Case {
    Case::from_toml(&format!(
        r#"
name = "heave-{walls}"
[domain]
x = [0.0, 1.0]
z = [0.0, 1.6]
x_min = "no-slip"
x_max = "no-slip"
z_min = "no-slip"
z_max = "open"
[walls]
model = "{walls}"
[fluid]
rho0 = 1.0
c0 = 15.0
nu = 0.01
gravity = [0.0, {g_z}]
[particles]
dx = 0.05
block_x = [0.0, 1.0]
block_z = [0.0, 1.0]
[initial]
p = "rho0*c0^2*(exp({g_start}*(1 - z)/c0^2) - 1)"
[time]
t_end = 1.0
energy_interval = 0.1
{heave}
"#,
        g_start = -g_start,
    ))
    .unwrap()
}

/// A tank heaving with upward acceleration a is, in its own frame, a fixed tank under gravity
/// g − a (docs/theory.md §10.1): the frame change is exact only if the walls' hydrostatic
/// extrapolations (mirrored ghosts, dummy particles: Adami 2012 eq. 27's g − a_w) and the gauges
/// use the apparent gravity. Both wall models, a = g: the particles, the densities and a bottom
/// gauge agree with the fixed tank under 2g to the spline's and rounding's error, and the gauge
/// reads the hydrostatic ρ|g − a|d. (With the case's g in the walls, the mirrored floor leaked at
/// t = 0.55 and the dummy run drifted 0.36 Δx from the fixed one.)
#[test]
fn heaving_tank_is_a_fixed_tank_under_its_apparent_gravity() {
    use sph_energy::diagnostics::probes::{Probe, read};
    use sph_energy::integrator::Rk4;
    use sph_energy::neighbours::CellList;
    use sph_energy::scheme::Workspace;
    // z_O = t²/2 (a = 1 = g), as knots every 0.05 from t = −2 to 3: the natural spline's end
    // conditions are 40 knots away from the run
    let knots: Vec<String> = (-40..=60)
        .map(|k| {
            let t = k as f64 * 0.05;
            format!("[{t}, {}]", 0.5 * t * t)
        })
        .collect();
    let heave = format!("[tank]\nheave = {{ series = [{}] }}", knots.join(", "));
    let t_end = 0.7;
    for walls in ["mirror", "dummy"] {
        let advance = |case: &Case| {
            let setup = case.build().unwrap();
            let mut st = setup.state.clone();
            let (mut ws, mut rk) = (Workspace::default(), Rk4::default());
            while st.t < t_end - 1e-12 {
                let left = t_end - st.t;
                rk.step(&setup.scheme, &mut ws, &mut st, &setup.control, left)
                    .unwrap();
            }
            let mut cells = CellList::default();
            cells
                .build(&st.pos, &setup.scheme.domain, setup.scheme.kernel.support())
                .unwrap();
            let ph = setup.scheme.physics;
            let gauge = read(
                &[Probe::point("bottom", [0.5, 0.1])],
                &st,
                |r| ph.pressure(r),
                setup.scheme.apparent_gravity(st.t, st.rig),
                &setup.scheme.kernel,
                &cells,
            )[0]
            .p;
            (st, gauge)
        };
        let (fixed, p_fixed) = advance(&heave_case(walls, -2.0, -2.0, ""));
        let (moving, p_moving) = advance(&heave_case(walls, -1.0, -2.0, &heave));
        let dx = 0.05;
        let (mut dpos, mut drho) = (0.0_f64, 0.0_f64);
        for i in 0..fixed.len() {
            for d in 0..2 {
                dpos = dpos.max((fixed.pos[i][d] - moving.pos[i][d]).abs() / dx);
            }
            drho = drho.max((fixed.rho[i] - moving.rho[i]).abs());
        }
        assert!(
            dpos < 1e-6 && drho < 1e-8,
            "{walls}: positions differ by {dpos:.3e} Δx, densities by {drho:.3e}"
        );
        assert!(
            (p_fixed - p_moving).abs() < 1e-7,
            "{walls}: {p_fixed} vs {p_moving}"
        );
        // hydrostatic ρ|g − a|(1 − z) at z = 0.1 is 1.8; the gauge's kernel sum near the floor
        // reads it to a few per cent
        assert!(
            (p_moving / 1.8 - 1.0).abs() < 0.03,
            "{walls}: gauge {p_moving} vs 1.8"
        );
    }
}

/// The time step resolves the tank's motion (docs/theory.md §4.3, Δt ≤ T/50): a stiff rig
/// (m_s = 1, k_s = 1e4, T = 0.063) and a fast surge (period 0.05) keep both budgets closed,
/// where the acoustic step alone (Δt ≈ 0.04 T) left residuals of 0.50 and 0.59.
#[test]
fn the_time_step_resolves_a_stiff_rig_and_a_fast_drive() {
    let mut stiff = load("tld_sway.toml");
    stiff.particles.dx = 1.0 / 20.0;
    stiff.time.t_end = 0.3;
    stiff.time.energy_interval = 0.01;
    let rig = stiff.tank.as_mut().unwrap().rig.as_mut().unwrap();
    (rig.mass, rig.stiffness, rig.x0) = (1.0, 1e4, 1e-4);
    let mut fast = load("sloshing_forced_sway.toml");
    fast.particles.dx = 1.0 / 20.0;
    fast.time.t_end = 0.3;
    fast.time.energy_interval = 0.01;
    fast.tank.as_mut().unwrap().surge = harmonic(1e-4, 0.05, 0.0);
    for (case, tag) in [(stiff, "stiff-rig"), (fast, "fast-surge")] {
        let rows = run_rows(&case, tag);
        let (res, res_lab) = worst_residuals(&rows, 0.0);
        eprintln!("{tag}: max |residual| {res:.3e}, |residual_lab| {res_lab:.3e}");
        assert!(res < 1e-3 && res_lab < 1e-3, "{tag}: {res} {res_lab}");
    }
}

/// A series gives the motion point by point: a ramp or a phase beside it, which it would
/// ignore, is refused naming the key.
#[test]
fn a_series_with_a_ramp_or_phase_is_refused() {
    for (key, value) in [("ramp", 1.0), ("phase", 0.5)] {
        let mut case = load("sloshing_forced_sway.toml");
        let mut s = SignalSpec {
            amplitude: None,
            period: None,
            phase: 0.0,
            ramp: 0.0,
            series: Some(vec![[-1.0, 0.0], [100.0, 0.0]]),
        };
        if key == "ramp" {
            s.ramp = value;
        } else {
            s.phase = value;
        }
        case.tank = Some(TankSpec {
            pivot: [0.0, 0.0],
            surge: Some(s),
            heave: None,
            roll: None,
            rig: None,
            roll_rig: None,
        });
        let msg = case.build().err().expect("refused").to_string();
        assert!(msg.contains(&format!("tank.surge.{key}")), "{msg}");
    }
}

/// A plate from the floor through the surface to the lid at the middle of the tank (docs/theory.md
/// §3.4) makes two tanks of half the width: the first mode of the left one, started alone,
/// sloshes at ω = √(g k tanh kd) with k = π/(L/2) — 1.474 times the undivided tank's ω₁ — and
/// the right one stays at rest (L/Δx = 40, three periods; the frequency from the fluid's force
/// on the tank).
#[test]
fn a_full_height_plate_makes_two_tanks() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/sloshing_free_decay.toml"),
    )
    .unwrap();
    let mut case = Case::from_toml(&text).unwrap();
    case.particles.dx = 1.0 / 40.0;
    case.particles.block_x = None;
    case.particles.block_z = None;
    let half = RectTank {
        breadth: 0.5,
        ..tank()
    };
    let w = half.omega(1);
    let regions = r#"
[[regions]]
x = [0.0, 0.5]
z = [0.0, 0.5]
[[regions]]
x = [0.5, 1.0]
z = [0.0, 0.5]
u = "0"
w = "0"
[[plates]]
name = "divider"
wall = "no-slip"
from = [0.5, 0.0]
to = [0.5, 1.0]
"#;
    let mut toml_text = case.to_toml();
    toml_text.push_str(regions);
    let mut case = Case::from_toml(&toml_text).unwrap();
    case.initial
        .constants
        .insert("k".into(), 2.0 * std::f64::consts::PI);
    case.initial.constants.insert("om".into(), w);
    case.initial.constants.insert("A".into(), 0.02);
    case.time.t_end = 3.0 * 2.0 * std::f64::consts::PI / w;
    case.time.snapshot_interval = case.time.t_end;
    // the run, and the right tank's kinetic energy at its end
    let go = |case: &Case, tag: &str| {
        let dir = std::env::temp_dir().join(format!("sph-energy-two-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cfg = RunConfig {
            decomposition: false,
            ..RunConfig::new(&dir)
        };
        sph_energy::run::run(case, &cfg, &mut Quiet).unwrap();
        let rows = EnergyRow::read(&dir.join("energy.csv")).unwrap();
        let entries = sph_energy::output::read_pvd(&dir.join("snapshots.pvd")).unwrap();
        let last = sph_energy::output::read_vtu(&dir.join(&entries.last().unwrap().1)).unwrap();
        let (_, pts) = last.get("Points").unwrap();
        let (_, u) = last.get("velocity").unwrap();
        let (_, m) = last.get("mass").unwrap();
        let ek_right: f64 = (0..m.len())
            .filter(|&i| pts[3 * i] > 0.5)
            .map(|i| 0.5 * m[i] * (u[3 * i].powi(2) + u[3 * i + 1].powi(2)))
            .sum();
        let _ = std::fs::remove_dir_all(&dir);
        (rows, ek_right)
    };
    let (rows, ek_right) = go(&case, "slosh");
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let f: Vec<f64> = rows.iter().map(|r| r.tank.unwrap().f_x).collect();
    let (w_sph, _, rel) = fit_damped_harmonic(&t, &f, w, 0.5);
    // the control: both tanks at rest, the right one settling from its lattice start alone
    let mut still = case.clone();
    still.initial.constants.insert("A".into(), 0.0);
    let (_, ek_still) = go(&still, "still");
    eprintln!(
        "two tanks: ω {w_sph:.4} against {w:.4} ({:+.2} %; the undivided tank's ω₁ {:.4}), fit rms {rel:.3}; right tank E_K {ek_right:.3e} (with the left at rest {ek_still:.3e}), the left's E_K0 {:.3e}",
        100.0 * (w_sph / w - 1.0),
        tank().omega(1),
        rows[0].e_k
    );
    assert!((w_sph / w - 1.0).abs() < 0.02, "{w_sph} vs {w}");
    // the sloshing next door does not reach the right tank: its motion is that of its own
    // settling (the start's, measured alike with the left tank at rest)
    assert!(
        ek_right < 2.0 * ek_still + 1e-4 * rows[0].e_k,
        "{ek_right} vs {ek_still}"
    );
}

/// The divided tank of cases/sloshing_divided.toml (a plate from the floor out of the water at
/// the middle) at L/Δx = 40, three periods, started from the undivided first mode's velocities:
/// the fluid's force on the tank oscillates at the half-width tank's first frequency, 2.5020
/// (+47 % on the undivided 1.6974), within 2.5 %; a plate whose end is under water is refused.
#[test]
fn a_divided_tank_sloshes_at_the_half_tank_frequency() {
    let mut case = load("sloshing_divided.toml");
    case.particles.dx = 1.0 / 40.0;
    let half = RectTank {
        breadth: 0.5,
        ..tank()
    };
    let reference = half.omega(1);
    case.time.t_end = 3.0 * 2.0 * std::f64::consts::PI / reference;
    let rows = run_rows(&case, "divided");
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let f: Vec<f64> = rows.iter().map(|r| r.tank.unwrap().f_x).collect();
    let (w, g, rel) = fit_damped_harmonic(&t, &f, reference, 0.5);
    let worst = rows.iter().map(|r| r.residual.abs()).fold(0.0, f64::max);
    eprintln!(
        "divided: ω {w:.4} against {reference:.4} ({:+.2} %; undivided {:.4}), γ {g:.4}, fit rms {rel:.3}, max |residual| {worst:.2e}",
        100.0 * (w / reference - 1.0),
        tank().omega(1)
    );
    assert!((w / reference - 1.0).abs() < 0.025, "{w} vs {reference}");
    assert!(worst < 5e-3, "{worst}");
    // the end under water: refused, naming the key
    let mut text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/sloshing_divided.toml"),
    )
    .unwrap();
    text = text.replacen("to = [0.5, 0.8]", "to = [0.5, 0.3]", 1);
    let err = Case::from_toml(&text).map(|_| ()).unwrap_err().to_string();
    assert!(
        err.contains("plates[0].to") && err.contains("under water"),
        "{err}"
    );
}
