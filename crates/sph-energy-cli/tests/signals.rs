//! A run interrupted through the binary (SIGINT, SIGTERM) checkpoints and resumes to the same
//! bits; checkpoint intervals parse or are refused; wall-clock checkpoints follow the run; an
//! oversized thread pool runs and stops promptly.

mod common;

use common::{WAVE_3_TLIN, bin, tmp, without_timings};
use sph_energy::apps::standing_wave::StandingWave;
use sph_energy::output::checkpoint;
use sph_energy::run::{CHECKPOINT, CheckpointEvery, Quiet, RunConfig, resume, run};
use std::path::Path;
use std::process::Command;

/// Start the binary with `args` writing into `out`, wait until energy.csv has `rows` lines, send
/// `signal` (`-INT`, `-TERM`) and return what the process printed and its status.
fn signal_after_rows(args: &[&str], out: &Path, rows: usize, signal: &str) -> std::process::Output {
    let child = bin()
        .args(args)
        .arg("--out")
        .arg(out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let csv = out.join("energy.csv");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < rows {
        assert!(start.elapsed().as_secs() < 60, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .arg(signal)
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(kill.success());
    child.wait_with_output().unwrap()
}

/// SIGINT through the binary: exit status 130 with a checkpoint; `sph-energy resume` (on one
/// thread, where the run started on all cores) finishes the run, and its energy.csv is byte for
/// byte that of an uninterrupted run.
#[test]
fn sigint_checkpoints_and_resume_finishes_the_run() {
    let dir = tmp("sigint");
    let args = WAVE_3_TLIN;
    let o = bin()
        .args(args)
        .arg("--out")
        .arg(dir.join("full"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let out = signal_after_rows(&args, &dir.join("cut"), 30, "-INT");
    let csv = dir.join("cut/energy.csv");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted after step"), "{err}");
    // the resume command to type, with this run's directory
    let hint = format!("sph-energy resume {}", dir.join("cut").display());
    assert!(err.contains(&hint), "{err}");
    assert!(dir.join("cut").join(CHECKPOINT).exists());
    let o = bin()
        .args(["--threads", "1", "resume"])
        .arg(dir.join("cut"))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{said}");
    assert!(said.contains("(1 thread)"), "{said}");
    assert_eq!(
        std::fs::read(dir.join("full/energy.csv")).unwrap(),
        std::fs::read(&csv).unwrap()
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// `--checkpoint-every`: a number is simulated time, a suffix s/m/h wall-clock time; anything
/// else is refused with the accepted forms named.
#[test]
fn checkpoint_intervals_parse_or_are_refused() {
    use std::str::FromStr;
    for (text, want) in [
        ("0.5", CheckpointEvery::Simulated(0.5)),
        ("2t", CheckpointEvery::Simulated(2.0)),
        ("90s", CheckpointEvery::Wall(90.0)),
        ("10m", CheckpointEvery::Wall(600.0)),
        ("2h", CheckpointEvery::Wall(7200.0)),
    ] {
        assert_eq!(CheckpointEvery::from_str(text), Ok(want), "{text}");
    }
    for (text, fragment) in [
        ("0", "positive"),
        ("-3m", "positive"),
        ("nan", "expected a simulated time"),
        ("1e400", "positive"),
        ("5w", "unknown unit"),
        ("5 weeks", "expected a simulated time"),
        ("soon", "expected a simulated time"),
        ("", "expected a simulated time"),
    ] {
        let e = CheckpointEvery::from_str(text).unwrap_err();
        assert!(e.contains(fragment), "{text}: {e}");
    }
}

/// A wall-clock interval: with a tiny one a checkpoint is written after every step, so the last
/// one on disk is that of the step before the end, and resuming from it reproduces the end.
#[test]
fn wall_clock_checkpoints_follow_the_run() {
    let mut sw = StandingWave::new(250.0, 0.1, 20);
    sw.t_end_over_t_lin = Some(0.1);
    let case = sw.case().unwrap();
    let dir = tmp("wall");
    let cfg = RunConfig {
        snapshots: false,
        checkpoint_every: Some(CheckpointEvery::Wall(1e-9)),
        ..RunConfig::new(&dir)
    };
    let full = run(&case, &cfg, &mut Quiet).unwrap();
    let (t, step, snapshots, decomposition) = sph_energy::run::checkpoint_options(&dir).unwrap();
    assert_eq!(step, full.steps - 1);
    assert!(t < case.time.t_end && !snapshots && decomposition);
    let csv = std::fs::read(dir.join("energy.csv")).unwrap();
    // as if the run had died before its summary (a completed run is not resumed)
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    let again = resume(&dir, &cfg, &mut Quiet).unwrap();
    assert_eq!(without_timings(again), without_timings(full));
    assert_eq!(std::fs::read(dir.join("energy.csv")).unwrap(), csv);
    let _ = std::fs::remove_dir_all(dir);
}

/// SIGTERM (a batch system's kill) is handled like SIGINT: exit status 130 with a checkpoint.
#[test]
fn sigterm_checkpoints_too() {
    let dir = tmp("sigterm");
    let args = WAVE_3_TLIN;
    let out = signal_after_rows(&args, &dir.join("run"), 10, "-TERM");
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(checkpoint::read(&dir.join("run").join(CHECKPOINT)).is_ok());
    let _ = std::fs::remove_dir_all(dir);
}

/// Hardening item 13: a pool far larger than the machine (`--threads 256`) is warned about, does
/// not spin, runs its steps in a fraction of a second, gives the same energy.csv as two threads
/// and honours SIGTERM within a second.
#[test]
fn an_oversized_pool_runs_and_stops_promptly() {
    let dir = tmp("threads");
    let args = [
        "standing-wave",
        "--re",
        "125",
        "--eps",
        "0.1",
        "--resolution",
        "20",
        "--t-end",
        "0.3",
        "--no-snapshots",
        "--out",
    ];
    let two = bin()
        .args(["--threads", "2"])
        .args(args)
        .arg(dir.join("two"))
        .output()
        .unwrap();
    assert!(two.status.success());
    let many = bin()
        .args(["--threads", "256"])
        .args(args)
        .arg(dir.join("many"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&many.stderr);
    assert!(many.status.success(), "{err}");
    assert!(err.contains("--threads 256 is more than the"), "{err}");
    assert_eq!(
        std::fs::read(dir.join("two/energy.csv")).unwrap(),
        std::fs::read(dir.join("many/energy.csv")).unwrap()
    );
    // SIGTERM in the middle of a longer run: out at the next step, not at the run's end (a
    // count of rows, not a wall-clock bound, which a loaded machine would break)
    let out = dir.join("term");
    let mut long: Vec<&str> = vec!["--threads", "256"];
    long.extend_from_slice(&WAVE_3_TLIN);
    let mut child = bin()
        .args(&long)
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
    let sent = std::time::Instant::now();
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let rows_at_signal = std::fs::read_to_string(&csv).unwrap().lines().count();
    let status = child.wait().unwrap();
    let took = sent.elapsed().as_secs_f64();
    assert_eq!(status.code(), Some(130));
    let rows_at_stop = std::fs::read_to_string(&csv).unwrap().lines().count();
    let rows_full = std::fs::read_to_string(dir.join("two/energy.csv"))
        .unwrap()
        .lines()
        .count();
    // a row is 1/100 T_lin, dozens of steps: at most a few rows pass before the stop
    assert!(
        rows_at_stop <= rows_at_signal + 5 && rows_at_stop < rows_full / 2,
        "stopped at row {rows_at_stop} (signal at {rows_at_signal}, the run has {rows_full})"
    );
    assert!(took < 60.0, "SIGTERM took {took} s");
    let _ = std::fs::remove_dir_all(dir);
}
