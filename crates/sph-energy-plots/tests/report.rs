//! Sweep resume logic and the report of a tiny matrix.

use sph_energy::run::{Quiet, RunConfig};
use sph_energy::study::RunState;
use sph_energy::study::matrix::{Matrix, execute, runs, state};
use std::path::PathBuf;

fn no_snapshots() -> RunConfig {
    RunConfig {
        snapshots: false,
        ..RunConfig::new("")
    }
}

fn tiny(root: &str) -> (Matrix, PathBuf) {
    let dir = std::env::temp_dir().join(format!("sph-energy-{root}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let m = Matrix {
        re: vec![125.0],
        eps: vec![0.1, 0.4],
        resolution: 20,
        init: sph_energy::analytic::InitKind::NormalMode,
        t_end: Some(0.3),
        snapshot_every: 0.25,
    };
    (m, dir)
}

#[test]
fn completed_runs_are_skipped_and_changed_ones_rerun() {
    let (mut m, dir) = tiny("resume");
    let specs = runs(&m, &dir).unwrap();
    assert_eq!(specs.len(), 2);
    assert!(specs.iter().all(|s| state(s) == RunState::Missing));
    for s in &specs {
        assert!(execute(s, &no_snapshots(), &mut Quiet).unwrap().is_some());
        assert_eq!(state(s), RunState::Completed);
    }
    let stamp = |s: &sph_energy::study::matrix::RunSpec| {
        std::fs::metadata(s.dir.join("summary.json"))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before: Vec<_> = specs.iter().map(stamp).collect();
    for s in &specs {
        assert!(
            execute(s, &no_snapshots(), &mut Quiet).unwrap().is_none(),
            "re-ran a completed run"
        );
    }
    assert_eq!(before, specs.iter().map(stamp).collect::<Vec<_>>());
    // an interrupted run (no summary) is run again
    std::fs::remove_file(specs[0].dir.join("summary.json")).unwrap();
    assert_eq!(state(&specs[0]), RunState::Incomplete);
    assert!(
        execute(&specs[0], &no_snapshots(), &mut Quiet)
            .unwrap()
            .is_some()
    );
    // a changed case is run again
    m.t_end = Some(0.2);
    let changed = runs(&m, &dir).unwrap();
    assert_eq!(state(&changed[1]), RunState::Changed);
    let s = execute(&changed[1], &no_snapshots(), &mut Quiet)
        .unwrap()
        .unwrap();
    assert!((s.t_end - changed[1].case.time.t_end).abs() < 1e-12);
    assert_eq!(state(&changed[1]), RunState::Completed);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn report_of_a_tiny_matrix_writes_every_file() {
    let (m, dir) = tiny("report");
    for s in runs(&m, &dir).unwrap() {
        execute(&s, &RunConfig::new(""), &mut Quiet).unwrap();
    }
    let report = sph_energy_plots::report(&dir, false).unwrap();
    let files = &report.files;
    let out = dir.join("report");
    // every file is counted (PNG and SVG), and nothing else is in the folder
    assert_eq!(files.len(), std::fs::read_dir(&out).unwrap().count());
    // the runs ran to 0.3 T_lin, not the paper's t_f = 2.4: said so
    assert_eq!(report.warnings.len(), 2, "{:?}", report.warnings);
    assert!(report.warnings[0].contains("not the paper's 2.4 T_lin"));
    for f in [
        "table1.csv",
        "table1.md",
        "report.md",
        "report.html",
        "kinetic_energy_Re125.png",
        "kinetic_energy_Re125.svg",
        "enstrophy_Re125.png",
        "free_surface_Re125_eps0.1.png",
        "free_surface_Re125_eps0.4.svg",
        "fig11_final_enstrophy.png",
        "fig11_final_enstrophy.svg",
        "Re125_eps0.4_vorticity_000.png",
        "Re125_eps0.4_vorticity_001.png",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let mut pngs = 0;
    for f in files {
        if f.extension().is_some_and(|e| e == "png") {
            let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(f).unwrap()));
            let mut reader = dec.read_info().unwrap();
            let mut buf = vec![0; reader.output_buffer_size().unwrap()];
            let info = reader.next_frame(&mut buf).unwrap();
            let name = f.file_name().unwrap().to_string_lossy();
            // line plots at the plots' size; particle pictures as tall as their aspect needs
            if !name.contains("vorticity") {
                assert_eq!(
                    (info.width, info.height),
                    sph_energy_plots::plots::SIZE,
                    "{name}"
                );
            }
            // not blank: coloured pixels (neither white, grey nor black) in the data, left of a
            // line plot's legend panel (330 px)
            let w = info.width as usize;
            let data_w = if name.contains("vorticity") {
                w
            } else {
                w - 330
            };
            let coloured = buf[..info.buffer_size()]
                .chunks(3)
                .enumerate()
                .filter(|(k, c)| k % w < data_w && (c[0] != c[1] || c[1] != c[2]))
                .count();
            assert!(coloured > 50, "{name}: {coloured} coloured pixels");
            pngs += 1;
        }
    }
    assert!(pngs >= 8, "{pngs}");
    // Table I's Q recomputed from each run's own energy.csv: 1 + ΔE_D+B(t_f)/E_M0, E_M0 the
    // first row's E_K + E_P
    let table = std::fs::read_to_string(out.join("table1.csv")).unwrap();
    assert_eq!(table.lines().count(), 3);
    let head: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    for line in table.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let eps: f64 = cells[col("eps")].parse().unwrap();
        let q: f64 = cells[col("Q")].parse().unwrap();
        let rows =
            sph_energy::records::EnergyRow::read(&dir.join(format!("Re125-eps{eps}/energy.csv")))
                .unwrap();
        let e0 = rows[0].e_k + rows[0].e_p;
        let expect = 1.0 + rows.last().unwrap().de_db / e0;
        assert!(
            (q / expect - 1.0).abs() < 1e-5,
            "ε {eps}: Q {q} vs {expect}"
        );
        assert!(
            q < 1.0 && q > 0.5,
            "ε {eps}: Q {q} after 0.3 T_lin at Re 125"
        );
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("Table I") && md.contains("fig11_final_enstrophy.png"));
    assert!(md.contains("IC-N") && !md.contains("NormalMode"));
    assert!(md.contains("not the paper's 2.4 T_lin"));
    // a single run's plots
    let run_plots = sph_energy_plots::plot_run(&dir.join("Re125-eps0.1")).unwrap();
    assert!(run_plots.len() >= 4);
    assert!(run_plots.iter().all(|p| p.is_file()));
    let _ = std::fs::remove_dir_all(dir);
}

/// Hardening item 8: with sweep.toml, every run of the matrix must be there: a missing or
/// foreign one is named and the report refused (the old report left whole), or reported with
/// `allow_missing` and named in the report.
#[test]
fn a_report_names_the_runs_it_lacks() {
    use sph_energy::study::matrix::write_matrix;
    let (m, dir) = tiny("report-missing");
    write_matrix(&m, &dir).unwrap();
    for s in runs(&m, &dir).unwrap() {
        execute(&s, &no_snapshots(), &mut Quiet).unwrap();
    }
    let first = sph_energy_plots::report(&dir, false).unwrap();
    let before = std::fs::read(first.dir.join("table1.csv")).unwrap();
    // a foreign summary.json in one run
    let broken = dir.join("Re125-eps0.4/summary.json");
    std::fs::write(&broken, "{ \"not\": \"ours\" }").unwrap();
    let msg = sph_energy_plots::report(&dir, false)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("1 of the 2 runs of sweep.toml are missing")
            && msg.contains("Re = 125, ε = 0.4")
            && msg.contains("--allow-missing"),
        "{msg}"
    );
    assert_eq!(std::fs::read(first.dir.join("table1.csv")).unwrap(), before);
    let partial = sph_energy_plots::report(&dir, true).unwrap();
    assert!(partial.warnings.iter().any(|w| w.contains("ε = 0.4")));
    let table = std::fs::read_to_string(partial.dir.join("table1.csv")).unwrap();
    assert_eq!(table.lines().count(), 2);
    let md = std::fs::read_to_string(partial.dir.join("report.md")).unwrap();
    assert!(md.contains("1 of the 2 runs of sweep.toml are missing"));
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".report"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(dir);
}
