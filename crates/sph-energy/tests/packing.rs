//! The packing stage (docs/theory.md §4.4) against what a start at rest must give: a sloshing
//! mode in a fixed tank exchanges no work with its walls (fixed walls do none in the continuum),
//! so after packing the wall pressure work stays a fraction of the mode's energy where the
//! lattice start's settling makes it many times that; a start that is not at rest is refused.

mod common;

use sph_energy::case::Case;
use sph_energy::records::{EnergyRow, Summary};
use sph_energy::run::{Quiet, RunConfig, RunError, run};

/// The first mode of cases/numerics/mode_decay.toml at L/Δx = 20 without δ-SPH, two periods.
fn mode(packing: bool) -> Case {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/numerics/mode_decay.toml"),
    )
    .unwrap();
    let mut case = Case::from_toml(&text).unwrap();
    case.particles.dx = 0.05;
    case.delta_sph = None;
    case.time.t_end = 7.7;
    if packing {
        case.packing = Some(toml::from_str("").unwrap());
    }
    case
}

fn run_case(case: &Case, tag: &str) -> Result<(Summary, Vec<EnergyRow>, bool), RunError> {
    let dir = std::env::temp_dir().join(format!("sph-energy-pack-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = RunConfig {
        decomposition: false,
        ..RunConfig::new(&dir)
    };
    let s = run(case, &cfg, &mut Quiet)?;
    let rows = EnergyRow::read(&dir.join("energy.csv")).unwrap();
    let packed_vtu = dir.join("snapshots/packed.vtu").is_file();
    let _ = std::fs::remove_dir_all(dir);
    Ok((s, rows, packed_vtu))
}

/// Unpacked, the lattice settles against the dummy walls: their pressure work reaches 18 E_M0
/// (measured). Packed, it stays under E_M0 (0.4–0.6 E_M0 measured), 30–50 times less; the
/// budget starts after the packing (E_M0 the mode's E_K on the packed positions, every Δ zero at
/// t = 0), and the summary and snapshots/packed.vtu record the packing.
#[test]
fn a_packed_tank_holds_its_sloshing_mode() {
    let worst_wall = |rows: &[EnergyRow]| rows.iter().map(|r| r.de_wall.abs()).fold(0.0, f64::max);
    let (plain, plain_rows, _) = run_case(&mode(false), "plain").unwrap();
    let (packed, rows, packed_vtu) = run_case(&mode(true), "packed").unwrap();
    let (w0, w1) = (worst_wall(&plain_rows), worst_wall(&rows));
    eprintln!(
        "max |dE_wall|: lattice {:.3e} = {:.1} E_M0, packed {:.3e} = {:.2} E_M0",
        w0,
        w0 / plain.e_m0,
        w1,
        w1 / packed.e_m0
    );
    assert!(w0 > 5.0 * plain.e_m0, "the lattice start settles: {w0}");
    assert!(w1 < packed.e_m0 && w1 < 0.05 * w0, "{w1} vs {w0}");
    let p = packed.packing.unwrap();
    assert!(
        p.converged && p.steps > 0 && p.max_displacement < 1.0,
        "{p:?}"
    );
    assert!(packed_vtu);
    let first = &rows[0];
    assert_eq!((first.t, first.de_db, first.de_wall), (0.0, 0.0, 0.0));
    assert_eq!(first.e_k, packed.e_m0);
    // the mode's energy at the packed positions is the lattice's within a few per cent
    assert!((packed.e_m0 / plain.e_m0 - 1.0).abs() < 0.05);
    assert!(plain.packing.is_none());
}

/// A column with a free side is not at rest: its settling moves particles by more than
/// `packing.max_displacement` Δx, and the run is refused with the reason, before any step.
#[test]
fn a_start_that_is_not_at_rest_is_refused() {
    let mut case = common::load_case("dam_break.toml");
    case.particles.dx = 0.1;
    case.probes.clear();
    case.packing = Some(toml::from_str("").unwrap());
    let err = run_case(&case, "column").unwrap_err().to_string();
    assert!(
        err.contains("packing.max_displacement = 1") && err.contains("not at rest"),
        "{err}"
    );
}
