//! The energy lost, physics against numerics (docs/theory.md §5.6), against what is known of each
//! flow: the paper's standing wave loses its energy to viscosity (linear theory's damping, checked
//! in tests/standing_wave.rs), so its numerical share is small; still water has no velocity and
//! hence no physical dissipation, so what it loses while it settles is all numerics, and the run
//! says so; a driven tank's last cycle splits what it dissipated the same way as the rows.

mod common;

use sph_energy::apps::standing_wave::StandingWave;
use sph_energy::case::{Action, Case};
use sph_energy::records::{EnergyRow, Summary};

fn run_case(case: &Case, tag: &str, decomposition: bool) -> (Summary, Vec<EnergyRow>) {
    common::run_rows(case, &format!("loss-{tag}"), decomposition)
}

/// The standing wave of the paper (mirrored walls, no δ-SPH): its losses are the viscous
/// dissipation, split by the decomposition into its parts, with a small numerical share (the
/// mirrored walls' pressure work and the time integration: 0.036 at H/Δx = 24 over a quarter
/// period, 0.0033 at H/Δx = 40 over a period), and no warning.
#[test]
fn the_standing_waves_losses_are_physics() {
    let mut sw = StandingWave::new(125.0, 0.1, 24);
    sw.t_end_over_t_lin = Some(0.25);
    let (s, _) = run_case(&sw.case().unwrap(), "sw", true);
    let l = s.losses.as_ref().unwrap();
    assert_eq!(l.physical, -s.final_energies.budget.db);
    assert_eq!(l.part("viscous"), Some(l.physical));
    let (om, fs) = (
        l.part("enstrophy").unwrap(),
        l.part("free_surface").unwrap(),
    );
    let (co, ex) = (
        l.part("continuum").unwrap(),
        l.part("particle_scale_excess").unwrap(),
    );
    assert!((om + fs - l.physical).abs() < 1e-14 * l.physical);
    assert!((co + ex - l.physical).abs() < 1e-14 * l.physical);
    assert!(om > 0.0 && fs > 0.0 && co > 0.0);
    eprintln!("standing wave: share {:.3e}", l.numerical_share);
    assert!(l.numerical_share < 0.1, "{l:?}");
    assert!(s.warnings.iter().all(|w| !w.contains("numerical share")));
}

fn still() -> Case {
    let text = format!(
        "{}[particles]\ndx = 0.05\nblock_x = [0.0, 2.0]\nblock_z = [0.0, 1.0]\n",
        common::STILL_HEAD.replace("t_end = 3.0", "t_end = 1.0")
    );
    Case::from_toml(&text).unwrap()
}

/// Still water has nothing to lose: what it loses while it settles on the dummy walls is the wall
/// model's pressure work and the time integration's, and the viscous dissipation of the settling
/// motion they start (0.76 of the loss numerical at Δx = 0.05); the run warns (once, at the end)
/// unless told not to.
#[test]
fn still_waters_losses_are_numerics_and_said_so() {
    let (s, _) = run_case(&still(), "still", false);
    let l = s.losses.as_ref().unwrap();
    eprintln!("still water: {l:?}");
    assert!(l.numerical_share > 0.5, "{l:?}");
    let w: Vec<&String> = s
        .warnings
        .iter()
        .filter(|w| w.contains("numerical share"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", s.warnings);
    assert!(w[0].contains("health.max_numerical_share = 0.5") && w[0].contains("wall pressure"));
    let mut quiet = still();
    quiet.health.on_numerical = Action::Ignore;
    let (quiet, _) = run_case(&quiet, "still-quiet", false);
    assert!(
        quiet
            .warnings
            .iter()
            .all(|w| !w.contains("numerical share"))
    );
    assert_eq!(quiet.losses, s.losses);
}

/// The last cycle of a driven tank: its physical part is −Δ(dE_DB) over the period, taken here
/// from energy.csv's rows, and its gross numerical part at least the net numerical work
/// −Δ(dE_wall + dE_delta) that `dissipated` counts.
#[test]
fn a_driven_cycle_splits_what_it_dissipated() {
    let mut case = common::load_case("sloshing_forced_sway.toml");
    case.particles.dx = 0.025;
    case.time.t_end = 3.0 * 4.1128;
    let (s, rows) = run_case(&case, "cycle", false);
    let c = s.tank.unwrap().last_cycle.unwrap();
    let at = |t: f64, f: fn(&EnergyRow) -> f64| {
        let k = rows.iter().rposition(|r| r.t <= t + 1e-9).unwrap();
        let (a, b) = (&rows[k], &rows[(k + 1).min(rows.len() - 1)]);
        let w = if b.t > a.t {
            (t - a.t) / (b.t - a.t)
        } else {
            0.0
        };
        f(a) + w * (f(b) - f(a))
    };
    let change = |f: fn(&EnergyRow) -> f64| at(c.t_end, f) - at(c.t_start, f);
    let db = change(|r| r.de_db);
    assert!((c.physical + db).abs() < 1e-12 * db.abs(), "{c:?} {db}");
    let net = -change(|r| r.de_wall + r.extras.map_or(0.0, |x| x.de_delta));
    assert!((c.physical + net - c.dissipated).abs() < 1e-9 * c.dissipated.abs());
    assert!(c.numerical >= net.abs());
    assert!(c.numerical_share > 0.0 && c.numerical_share < 1.0);
}
