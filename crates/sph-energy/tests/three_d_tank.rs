//! 3D tanks in prescribed motion (the six-degree-of-freedom body force of the tank frame,
//! docs/theory.md §11): heave against the quasi-static pressure it gives, a pitched tank's
//! sloshing against its linear period, and the budget's closure with the body force's work.

use sph_energy::case::three_d::Case3d;
use sph_energy::output::read_csv;
use sph_energy::run::three_d::{Options3d, Run3d, run_3d};

mod common;

/// A 3D case: a `length` × 0.2 × 0.4 m tank (open top) with water `depth` deep, Δx = `dx`,
/// δ-SPH, the `tank` table and the `probes` given.
fn case(length: f64, depth: f64, dx: f64, t_end: f64, tank: &str, probes: &str) -> Case3d {
    let c0 = 10.0 * (9.81 * depth).sqrt();
    let text = format!(
        r#"
name = "moving"
[domain]
x = [0.0, {length}]
y = [0.0, 0.2]
z = [0.0, 0.4]
x_min = "free-slip"
x_max = "free-slip"
y_min = "free-slip"
y_max = "free-slip"
z_min = "free-slip"
z_max = "open"
[fluid]
rho0 = 1000.0
c0 = {c0}
nu = 1e-6
gravity = [0.0, 0.0, -9.81]
[particles]
dx = {dx}
[[regions]]
x = [0.0, {length}]
y = [0.0, 0.2]
z = [0.0, {depth}]
[time]
t_end = {t_end}
energy_interval = 0.01
snapshot_interval = {t_end}
gauge_interval = 0.005
[delta_sph]
delta = 0.1
[tank]
{tank}
{probes}
"#
    );
    Case3d::from_toml(&text).unwrap()
}

fn column(head: &[String], name: &str) -> usize {
    head.iter().position(|h| h == name).unwrap()
}

/// Heave z(t) = A sin(ωt) (ramped over a period): the water rides with the tank, and the floor
/// pressure follows the apparent gravity, p/p_0 = (g + z̈)/g (the column's acoustic period,
/// 0.057 s, is a ninth of the motion's: quasi-static), within 4 % of p_0 after the ramp
/// (measured 2.7 % at 8 particles over the depth, 1.8 % at 10); the budget closes with the body
/// force's work ΔE_ext (residual 3.5e-4), and in the lab with the tank's work W_tank.
#[test]
fn heave_presses_the_floor_as_the_apparent_gravity_says() {
    let (a, period) = (0.01, 0.5);
    let c = case(
        0.2,
        0.2,
        0.025,
        1.0,
        &format!("heave = {{ amplitude = {a}, period = {period}, ramp = {period} }}"),
        "[[probes]]\nname = \"floor\"\nat = [0.1, 0.1, 0.0]",
    );
    let dir = std::env::temp_dir().join(format!("sph-energy-heave-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = run_3d(
        &c,
        &Run3d::from_case(&c, true),
        &dir,
        &Options3d::default(),
        &mut |_| {},
    )
    .unwrap();
    let (gh, g) = read_csv(&dir.join("gauges.csv")).unwrap();
    let fc = column(&gh, "floor");
    let p0 = g[0][fc];
    let motion = c.tank.as_ref().unwrap().motion(1.0).unwrap().unwrap();
    let mut worst = 0.0f64;
    for r in g.iter().filter(|r| r[0] > 0.5) {
        let zdd = motion.kinematics(r[0]).a[2];
        worst = worst.max((r[fc] / p0 - (9.81 + zdd) / 9.81).abs());
    }
    assert!(worst < 0.04, "{worst}");
    let (eh, e) = read_csv(&dir.join("energy.csv")).unwrap();
    let ext = column(&eh, "dE_ext");
    assert!(e.iter().any(|r| r[ext].abs() > 0.0), "the body force works");
    assert!(s.max_residual < 2e-3, "{}", s.max_residual);
    // the lab frame: the tank's work W_tank is what the fluid's lab energy gains beyond the
    // tank frame's budget (measured 2.2e-7 of the scale, W_tank up to 0.79 J)
    let w = column(&eh, "W_tank");
    let w_max = e.iter().map(|r| r[w].abs()).fold(0.0, f64::max);
    assert!(
        w_max > 0.1 && s.max_residual_lab < 1e-5,
        "{}",
        s.max_residual_lab
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A tank pitched by a constant θ from the start: its water, flat in tank axes, is a standing
/// wave about the tilted equilibrium, which sloshes at the first mode's period
/// T₁ = 2π/√(g k tanh kd), k = π/L (E_K peaks twice a period: measured 2.7 % short at 5
/// particles over the depth); the floor pressure is higher at the end the apparent gravity
/// leans to (+x for θ > 0), by ρ g sin θ ΔX on the mean (measured 2.4 % over); the budget closes
/// (residual 3.6e-4).
#[test]
fn a_pitched_tank_sloshes_at_its_first_mode() {
    let (length, depth, theta): (f64, f64, f64) = (0.4, 0.1, 0.05);
    let c = case(
        length,
        depth,
        0.02,
        0.8,
        &format!("pitch = {{ series = [[0.0, {theta}], [2.0, {theta}]] }}"),
        "[[probes]]\nname = \"left\"\nat = [0.05, 0.1, 0.0]\n[[probes]]\nname = \"right\"\nat = [0.35, 0.1, 0.0]",
    );
    let dir = std::env::temp_dir().join(format!("sph-energy-pitch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = run_3d(
        &c,
        &Run3d::from_case(&c, true),
        &dir,
        &Options3d::default(),
        &mut |_| {},
    )
    .unwrap();
    let (eh, e) = read_csv(&dir.join("energy.csv")).unwrap();
    let ek = column(&eh, "E_K");
    // the first two maxima of E_K (half a period apart)
    let peaks: Vec<f64> = (1..e.len() - 1)
        .filter(|&i| e[i][ek] > e[i - 1][ek] && e[i][ek] >= e[i + 1][ek])
        .map(|i| e[i][0])
        .collect();
    let k = std::f64::consts::PI / length;
    let t1 = 2.0 * std::f64::consts::PI / (9.81 * k * (k * depth).tanh()).sqrt();
    assert!(peaks.len() >= 2, "{peaks:?}");
    let half = peaks[1] - peaks[0];
    assert!(
        (2.0 * half / t1 - 1.0).abs() < 0.05,
        "{} against {t1}",
        2.0 * half
    );
    let (gh, g) = read_csv(&dir.join("gauges.csv")).unwrap();
    let (l, r) = (column(&gh, "left"), column(&gh, "right"));
    let mean = |c: usize| g.iter().map(|row| row[c]).sum::<f64>() / g.len() as f64;
    let dp = mean(r) - mean(l);
    let expect = 1000.0 * 9.81 * theta.sin() * 0.3;
    assert!((dp / expect - 1.0).abs() < 0.1, "{dp} {expect}");
    assert!(s.max_residual < 2e-3, "{}", s.max_residual);
    assert!(s.max_residual_lab < 1e-9, "{}", s.max_residual_lab);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 3D tank on a sway spring–mass (the 2D case's rig in the tank's x–z plane), its water's
/// first sloshing mode (0.53 s) far above the rig's: the structure swings at nearly the period
/// of the structure with the water carried rigidly, 2π √((m_s + m_w)/k) = 2 s (the first mode
/// adds about 1 %; measured 0.87 % over); the budget closes (7.6e-4), and the lab identity
/// ΔE_M,lab = ΔE_M − ΔE_ext + W_tank holds (9.9e-8).
#[test]
fn a_tank_on_a_sway_rig_swings_at_its_carried_mass_period() {
    let (period, m_s) = (2.0f64, 4.0f64);
    let probe = case(
        0.2,
        0.1,
        0.025,
        0.1,
        "surge = { amplitude = 0.0, period = 1.0 }",
        "",
    );
    let m_w: f64 = probe.build().unwrap().state.mass.iter().sum();
    let k = (m_s + m_w) * (2.0 * std::f64::consts::PI / period).powi(2);
    let c = case(
        0.2,
        0.1,
        0.025,
        2.2,
        &format!("rig = {{ mass = {m_s}, stiffness = {k}, v0 = 0.05 }}"),
        "",
    );
    let dir = std::env::temp_dir().join(format!("sph-energy-sway3d-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = run_3d(
        &c,
        &Run3d::from_case(&c, true),
        &dir,
        &Options3d::default(),
        &mut |_| {},
    )
    .unwrap();
    let (eh, e) = read_csv(&dir.join("energy.csv")).unwrap();
    let x = column(&eh, "rig_x");
    // the upward zero crossing near one period (X = (v0/ω) sin ωt)
    let i = (1..e.len())
        .find(|&i| e[i][0] > 1.5 && e[i - 1][x] < 0.0 && e[i][x] >= 0.0)
        .expect("a full swing");
    let (t0, t1, x0, x1) = (e[i - 1][0], e[i][0], e[i - 1][x], e[i][x]);
    let t_cross = t0 - x0 * (t1 - t0) / (x1 - x0);
    assert!((t_cross / period - 1.0).abs() < 0.02, "{t_cross}");
    assert!(s.max_residual < 2e-3 && s.max_residual_lab < 1e-6, "{s:?}");
    let w_rig = column(&eh, "W_rig");
    assert!(
        e.iter().all(|r| r[w_rig] == 0.0),
        "no external force, no damper"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The roll rig of the tests below: about the tank's centre line, released from 0.02 rad.
const ROLL_RIG: &str = "pivot = [0.1, 0.1, 0.0]\nroll_rig = { inertia = 0.2, static_moment = -0.5, span = 0.2, theta0 = 0.02 }";

/// A 3D tank on a roll rig about its y axis (a 2D case's `[tank.roll_rig]`, its moments per
/// unit span taken over the tank's whole span): released from 0.02 rad it swings back through
/// upright; both closures hold (tank frame, and lab with the tank's work); a span other than the
/// domain's y extent is refused by field.
#[test]
fn a_tank_on_a_roll_rig_swings_and_its_budget_closes() {
    let c = case(0.2, 0.1, 0.025, 0.8, ROLL_RIG, "");
    let dir = std::env::temp_dir().join(format!("sph-energy-roll3d-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = run_3d(
        &c,
        &Run3d::from_case(&c, true),
        &dir,
        &Options3d::default(),
        &mut |_| {},
    )
    .unwrap();
    let (eh, e) = read_csv(&dir.join("energy.csv")).unwrap();
    let x = column(&eh, "rig_x");
    assert!(e.iter().any(|r| r[x] < 0.0), "it swings through upright");
    // (measured 7.8e-4 and 2.2e-6)
    assert!(s.max_residual < 2e-3 && s.max_residual_lab < 1e-5, "{s:?}");
    std::fs::remove_dir_all(&dir).unwrap();
    let text = toml::to_string(&c)
        .unwrap()
        .replace("span = 0.2", "span = 0.3");
    let e = sph_energy::case::three_d::Case3d::from_toml(&text).unwrap_err();
    assert!(e.to_string().contains("tank.roll_rig.span"), "{e}");
}

/// A tank on a roll rig over 2 and 3 thread ranks (the structure driven by the load summed
/// over the ranks, the body force's power too) writes the rows and snapshots of one process,
/// byte for byte.
#[test]
fn a_rig_run_over_ranks_writes_one_process_s_files() {
    use sph_energy::run::three_d::run_3d_on;
    let c = case(0.2, 0.1, 0.025, 0.1, ROLL_RIG, "");
    let dir = std::env::temp_dir().join(format!("sph-energy-rigranks-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (spec, quiet) = (Run3d::from_case(&c, true), Options3d::default());
    let one = run_3d(&c, &spec, &dir.join("one"), &quiet, &mut |_| {}).unwrap();
    for n in [2, 3] {
        let out = dir.join(format!("ranks{n}"));
        let (s, ok) = common::over_ranks(n, |comm| {
            run_3d_on(&c, &spec, &out, &quiet, Some(comm), &mut |_| {})
        });
        assert!(ok);
        assert_eq!(s.unwrap().steps, one.steps);
        for f in ["energy.csv", "snapshots.pvd", "snapshots/00001.vtu"] {
            let a = std::fs::read(dir.join("one").join(f)).unwrap();
            assert!(a == std::fs::read(out.join(f)).unwrap(), "{n} ranks: {f}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A tank on a rig stopped after its first step and resumed writes the rows of the run that went
/// through, byte for byte (the structure's state rides in the checkpoint).
#[test]
fn a_resumed_rig_run_gives_the_same_bits() {
    use sph_energy::run::three_d::resume_3d;
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;
    let c = case(
        0.2,
        0.1,
        0.025,
        0.2,
        "rig = { mass = 4.0, stiffness = 80.0, v0 = 0.05 }",
        "",
    );
    let dir = std::env::temp_dir().join(format!("sph-energy-rigresume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let spec = Run3d::from_case(&c, true);
    run_3d(
        &c,
        &spec,
        &dir.join("whole"),
        &Options3d::default(),
        &mut |_| {},
    )
    .unwrap();
    let stop = Options3d {
        interrupt: Some(Arc::new(AtomicBool::new(true))),
        ..Options3d::default()
    };
    assert!(run_3d(&c, &spec, &dir.join("parts"), &stop, &mut |_| {}).is_err());
    resume_3d(&dir.join("parts"), &Options3d::default(), &mut |_| {}).unwrap();
    for f in ["energy.csv", "snapshots.pvd"] {
        let a = std::fs::read(dir.join("whole").join(f)).unwrap();
        assert_eq!(a, std::fs::read(dir.join("parts").join(f)).unwrap(), "{f}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
