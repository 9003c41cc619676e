//! The run directory (hardening items 4–6): one writer at a time, a new run never mixed with an
//! earlier one's files unless `--force` (which clears them), and case names that are plain file
//! names.

mod common;

use common::{WAVE_3_TLIN, bin, still_tank, tmp};
use sph_energy::case::Case;
use std::path::Path;

/// A short standing wave (a fraction of a second).
const SHORT: [&str; 9] = [
    "standing-wave",
    "--re",
    "125",
    "--eps",
    "0.1",
    "--resolution",
    "20",
    "--t-end",
    "0.1",
];

fn run(args: &[&str], out: &Path) -> std::process::Output {
    bin().args(args).arg("--out").arg(out).output().unwrap()
}

/// Item 4: while a run writes a directory, a second run of another case into it and a `resume`
/// of it are refused with a message naming the lock, and the first run's energy.csv is whole.
#[test]
fn a_second_writer_is_refused() {
    let dir = tmp("lock");
    let out = dir.join("run");
    let mut first = bin()
        .args(WAVE_3_TLIN)
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let csv = out.join("energy.csv");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < 3 {
        assert!(start.elapsed().as_secs() < 60, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let second = run(&SHORT, &out);
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(
        err.contains("in use by another sph-energy process"),
        "{err}"
    );
    let resumed = bin().arg("resume").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&resumed.stderr);
    assert_eq!(resumed.status.code(), Some(1), "{err}");
    assert!(
        err.contains("in use by another sph-energy process"),
        "{err}"
    );
    assert!(first.wait().unwrap().success());
    let text = std::fs::read_to_string(&csv).unwrap();
    let widths: Vec<usize> = text.lines().map(|l| l.split(',').count()).collect();
    assert!(widths.iter().all(|&w| w == widths[0]) && !text.contains('\0'));
    let _ = std::fs::remove_dir_all(dir);
}

/// Item 5: a directory holding a finished run is refused (naming what it holds and --force);
/// `--force` clears the earlier run's files (its snapshots, checkpoint and decomposition.csv
/// included) and leaves other files alone.
#[test]
fn an_earlier_run_is_refused_unless_forced() {
    let dir = tmp("rerun");
    let out = dir.join("run");
    assert!(run(&SHORT, &out).status.success());
    assert!(bin().arg("analyse").arg(&out).status().unwrap().success());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("snapshots/snap_000099.vtu"), "stale").unwrap();
    std::fs::write(out.join("checkpoint.bin"), "stale").unwrap();
    // an earlier run's gauges (this case has none, so the new run writes no probes.csv)
    std::fs::write(out.join("probes.csv"), "t,old_p\n0,1\n").unwrap();
    let again = run(&SHORT, &out);
    let err = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(1), "{err}");
    assert!(
        err.contains("holds a completed run") && err.contains("--force"),
        "{err}"
    );
    let mut forced: Vec<&str> = SHORT.to_vec();
    forced.push("--force");
    let o = run(&forced, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for stale in [
        "snapshots/snap_000099.vtu",
        "checkpoint.bin",
        "decomposition.csv",
        "probes.csv",
    ] {
        assert!(!out.join(stale).exists(), "{stale} survived --force");
    }
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(out.join("summary.json").is_file());
    // an empty existing directory is fine
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    assert!(run(&SHORT, &empty).status.success());
    let _ = std::fs::remove_dir_all(dir);
}

/// Item 6: a case name must be a plain file name: `.`, `..` and paths are refused before
/// anything is written.
#[test]
fn case_names_are_plain_file_names() {
    for name in [".", "..", "a/b", "../up", ""] {
        let text = still_tank().replacen("name = \"still-tank\"", &format!("name = {name:?}"), 1);
        assert!(text.contains(&format!("name = {name:?}")));
        let msg = Case::from_toml(&text).unwrap_err().to_string();
        assert!(
            msg.contains("`name`") && msg.contains("plain file name"),
            "{name}: {msg}"
        );
    }
}

/// Round 3, item 4: `resume` of a completed run is refused and leaves its files as they are
/// (it would cut energy.csv back to the checkpoint under a summary that says completed).
#[test]
fn a_completed_run_is_not_resumed() {
    let dir = tmp("resume-done");
    let out = dir.join("run");
    let mut args: Vec<&str> = SHORT.to_vec();
    args.extend(["--checkpoint-every", "0.05"]);
    let o = run(&args, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("checkpoint.bin").is_file());
    let before = std::fs::read(out.join("energy.csv")).unwrap();
    let r = bin().arg("resume").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("holds a completed run"), "{err}");
    assert_eq!(std::fs::read(out.join("energy.csv")).unwrap(), before);
    let _ = std::fs::remove_dir_all(dir);
}

/// Round 3, item 3: a sweep never removes a run directory that another process is writing
/// (the restart from scratch takes the run's lock first), a second matrix is refused in a
/// directory that records another, and a matrix with a repeated entry is refused.
#[test]
fn sweeps_never_remove_what_another_writes() {
    use sph_energy::run::{Quiet, RunConfig};
    use sph_energy::study::RunState;
    use sph_energy::study::matrix::{Matrix, execute, runs, state, write_matrix};
    let root = tmp("sweep-lock");
    let mut m = Matrix::paper(20);
    m.re = vec![125.0];
    m.eps = vec![0.1];
    m.t_end = Some(0.05);
    write_matrix(&m, &root).unwrap();
    write_matrix(&m, &root).unwrap(); // the same matrix again: fine
    let spec = runs(&m, &root).unwrap().remove(0);
    // an incomplete run another process holds: its lock taken, its files in place
    std::fs::create_dir_all(spec.dir.join("snapshots")).unwrap();
    std::fs::write(spec.dir.join("case.toml"), "being written").unwrap();
    std::fs::write(spec.dir.join("snapshots/snap_000000.vtu"), "theirs").unwrap();
    assert_eq!(state(&spec), RunState::Incomplete);
    let held = sph_energy::run::dir::lock(&spec.dir).unwrap();
    let err = execute(&spec, &RunConfig::new(&root), &mut Quiet).unwrap_err();
    assert!(err.to_string().contains("in use by another"), "{err}");
    assert_eq!(
        std::fs::read_to_string(spec.dir.join("snapshots/snap_000000.vtu")).unwrap(),
        "theirs"
    );
    drop(held);
    // once free, the stale run is replaced by a completed one
    execute(&spec, &RunConfig::new(&root), &mut Quiet)
        .unwrap()
        .unwrap();
    assert_eq!(state(&spec), RunState::Completed);
    // another matrix into the same directory
    let mut other = m.clone();
    other.eps = vec![0.2];
    let msg = write_matrix(&other, &root).unwrap_err().to_string();
    assert!(msg.contains("records another matrix"), "{msg}");
    let recorded: Matrix =
        toml::from_str(&std::fs::read_to_string(root.join("sweep.toml")).unwrap()).unwrap();
    assert_eq!(recorded, m);
    // a repeated entry
    let mut dup = m.clone();
    dup.re = vec![125.0, 250.0, 125.0];
    let msg = runs(&dup, &root).unwrap_err().to_string();
    assert!(msg.contains("repeats an earlier one"), "{msg}");
    let _ = std::fs::remove_dir_all(root);
}

/// Round 3, item 15: `plot`, `analyse` and `report` on a run whose energy.csv has a row shorter
/// than its header say the file and the line, and do not panic.
#[test]
fn a_short_csv_row_is_named_not_a_panic() {
    let dir = tmp("short-row");
    let out = dir.join("run");
    assert!(run(&SHORT, &out).status.success());
    let csv = out.join("energy.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let k = lines.len() - 2;
    lines[k] = lines[k].split(',').take(3).collect::<Vec<_>>().join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    for cmd in ["plot", "analyse"] {
        let o = bin().arg(cmd).arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(
            err.contains("energy.csv: line") && err.contains("3 values where the header names"),
            "{cmd}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// Round 3, item 9: an undefined ratio (ν = 0: no dissipation to share) is `null` in
/// summary.json and the run still reads back: `plot` and `analyse` work on it.
#[test]
fn an_undefined_ratio_reads_back() {
    let dir = tmp("nan-ratio");
    let case = dir.join("inviscid.toml");
    let text = still_tank()
        .replacen("nu = 0.01", "nu = 0.0", 1)
        .replacen("dx = 0.025", "dx = 0.1", 1)
        .replacen("t_end = 5.0", "t_end = 0.2", 1)
        .replacen("snapshot_interval = 1.0", "snapshot_interval = 0.1", 1);
    assert!(text.contains("nu = 0.0"));
    std::fs::write(&case, text).unwrap();
    let out = dir.join("run");
    let o = bin()
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"enstrophy_share\": null"), "{summary}");
    let s: sph_energy::records::Summary = serde_json::from_str(&summary).unwrap();
    assert!(s.decomposition.unwrap().enstrophy_share.is_nan());
    for cmd in ["plot", "analyse"] {
        let o = bin().arg(cmd).arg(&out).output().unwrap();
        assert!(
            o.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}
