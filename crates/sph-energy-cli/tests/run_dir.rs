//! The run directory (hardening items 4–6): one writer at a time, a new run never mixed with an
//! earlier one's files unless `--force` (which clears them), and case names that are plain file
//! names.

mod common;

use common::{bin, still_tank, tmp};
use sph_energy::case::Case;
use std::path::Path;

/// A standing wave of a few seconds.
const WAVE: [&str; 10] = [
    "standing-wave",
    "--re",
    "250",
    "--eps",
    "0.1",
    "--resolution",
    "30",
    "--t-end",
    "3",
    "--no-snapshots",
];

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
        .args(WAVE)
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
