//! Runs that survive faults: checkpoint/restart bitwise equal to an uninterrupted run, corrupted
//! checkpoints refused, a blown-up run stopped with its last good state kept, escapes, write
//! errors reported with the previous files intact, SIGINT and SIGTERM through the binary.

mod common;

use common::{bin, still_tank, tmp, without_timings};
use sph_energy::apps::standing_wave::StandingWave;
use sph_energy::case::Case;
use sph_energy::output::checkpoint;
use sph_energy::output::read_csv;
use sph_energy::run::{
    CHECKPOINT, CheckpointEvery, LAST_GOOD, Observer, Progress, Quiet, RunConfig, RunError, resume,
    run,
};
use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Interrupts a run (through the same flag as SIGINT/SIGTERM) once `at_step` steps are done.
struct InterruptAt {
    at_step: u64,
    flag: Arc<AtomicBool>,
}

impl Observer for InterruptAt {
    fn progress(&mut self, p: &Progress) {
        if p.step >= self.at_step {
            self.flag.store(true, Ordering::SeqCst);
        }
    }
}

fn files_under(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["energy.csv", "probes.csv", "snapshots.pvd"] {
        out.push((sub.to_string(), std::fs::read(dir.join(sub)).unwrap()));
    }
    let mut snaps: Vec<_> = std::fs::read_dir(dir.join("snapshots"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    snaps.sort();
    for p in snaps {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        out.push((name, std::fs::read(&p).unwrap()));
    }
    out
}

/// A packed run interrupted and resumed continues from its checkpoint without packing again:
/// packing.json is the fresh start's, untouched, and energy.csv is bitwise the uninterrupted
/// packed run's — its budget's origin (E_M0, r0, E_C0) the packed start of packed.bin, not the
/// lattice (which it was before this test: ΔE_P moved after a resume).
#[test]
fn a_resumed_packed_run_does_not_pack_again() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/numerics/mode_decay.toml"),
    )
    .unwrap();
    let mut case = Case::from_toml(&text).unwrap();
    case.particles.dx = 0.05;
    case.delta_sph = None;
    case.time.t_end = 2.0;
    case.packing = Some(toml::from_str("").unwrap());
    let cfg_of = |dir: &Path| RunConfig {
        snapshots: false,
        decomposition: false,
        ..RunConfig::new(dir)
    };
    let a = tmp("packed-a");
    let full = run(&case, &cfg_of(&a), &mut Quiet).unwrap();
    let b = tmp("packed-b");
    let flag = Arc::new(AtomicBool::new(false));
    let cfg = RunConfig {
        interrupt: Some(flag.clone()),
        ..cfg_of(&b)
    };
    let half = full.steps / 2;
    let mut obs = InterruptAt {
        at_step: half,
        flag: flag.clone(),
    };
    assert!(matches!(
        run(&case, &cfg, &mut obs).unwrap_err(),
        RunError::Interrupted { .. }
    ));
    let packing = std::fs::read(b.join("packing.json")).unwrap();
    flag.store(false, Ordering::SeqCst);
    let resumed = resume(&b, &cfg, &mut Quiet).unwrap();
    assert_eq!(std::fs::read(b.join("packing.json")).unwrap(), packing);
    let (p, q) = (full.packing.unwrap(), resumed.packing.unwrap());
    assert_eq!((p.steps, p.settling_time), (q.steps, q.settling_time));
    assert_eq!(
        std::fs::read(a.join("energy.csv")).unwrap(),
        std::fs::read(b.join("energy.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(a);
    let _ = std::fs::remove_dir_all(b);
}

/// Run N steps vs N/2 steps, interrupt (checkpoint), resume: the particles, every energy.csv row,
/// every snapshot and the summary (but for its wall-clock figures) are bitwise the same; a
/// periodic checkpoint does not change the run either.
#[test]
fn a_resumed_run_is_bitwise_the_uninterrupted_run() {
    resumed_run_is_bitwise(None, "restart");
}

/// The same with the gauge read at every step (`time.probe_interval = 0`): probes.csv, cut back
/// to the checkpoint and continued, is bitwise that of the uninterrupted run.
#[test]
fn a_resumed_run_with_gauges_at_every_step_is_bitwise_the_same() {
    resumed_run_is_bitwise(Some(0.0), "restart-pi");
}

fn resumed_run_is_bitwise(probe_interval: Option<f64>, tag: &str) {
    let mut sw = StandingWave::new(250.0, 0.3, 24);
    sw.t_end_over_t_lin = Some(0.3);
    sw.snapshot_every_t_lin = 0.1;
    let mut case = sw.case().unwrap();
    // a gauge near the floor: probes.csv continues bitwise too
    let (d, b) = (&case.domain, &case.particles);
    let z0 = b.block_z.map_or(d.z[0], |z| z[0]);
    case.probes.push(sph_energy::case::ProbeSpec {
        name: "floor".into(),
        at: Some([0.5 * (d.x[0] + d.x[1]), z0 + 0.05]),
        segment: None,
    });
    case.time.probe_interval = probe_interval;
    let a = tmp(&format!("{tag}-a"));
    let full = run(&case, &RunConfig::new(&a), &mut Quiet).unwrap();
    assert!(full.steps > 10);

    let b = tmp(&format!("{tag}-b"));
    let flag = Arc::new(AtomicBool::new(false));
    let cfg = RunConfig {
        checkpoint_every: Some(CheckpointEvery::Simulated(0.05)),
        interrupt: Some(flag.clone()),
        ..RunConfig::new(&b)
    };
    let half = full.steps / 2;
    let err = run(
        &case,
        &cfg,
        &mut InterruptAt {
            at_step: half,
            flag: flag.clone(),
        },
    )
    .unwrap_err();
    assert!(matches!(err, RunError::Interrupted { step, .. } if step == half));
    assert_eq!(err.exit_code(), 130);
    assert!(err.to_string().contains("sph-energy resume"));
    assert!(!b.join("summary.json").exists());
    // rows after the checkpoint may be on disk (a crash after a checkpoint); resume drops them
    let mut csv = std::fs::OpenOptions::new()
        .append(true)
        .open(b.join("energy.csv"))
        .unwrap();
    std::io::Write::write_all(&mut csv, b"9.9e9,partial row of a crash").unwrap();
    drop(csv);
    flag.store(false, Ordering::SeqCst);
    let resumed = resume(&b, &cfg, &mut Quiet).unwrap();

    assert_eq!(
        without_timings(resumed.clone()),
        without_timings(full.clone())
    );
    let (fa, fb) = (files_under(&a), files_under(&b));
    assert_eq!(fa.len(), fb.len());
    for ((na, ba), (nb, bb)) in fa.iter().zip(&fb) {
        assert_eq!(na, nb);
        assert!(ba == bb, "{na} differs after resume");
    }
    let (_, rows) = read_csv(&b.join("energy.csv")).unwrap();
    let n_rows = (case.time.t_end / case.time.energy_interval - 1e-9).ceil() as usize + 1;
    assert_eq!(rows.len(), n_rows);
    let _ = std::fs::remove_dir_all(a);
    let _ = std::fs::remove_dir_all(b);
}

/// A run stopped before its end goes on past it once its `case.toml` says a later `time.t_end`:
/// its energy.csv is byte for byte that of a run to the later end from the start, and the change
/// is in the summary's warnings; an end before the checkpoint's time is refused.
#[test]
fn a_run_resumed_to_a_later_end_is_the_run_to_that_end() {
    let mut sw = StandingWave::new(250.0, 0.3, 20);
    sw.t_end_over_t_lin = Some(0.3);
    let long = sw.case().unwrap();
    let a = tmp("extend-a");
    let full = run(&long, &RunConfig::new(&a), &mut Quiet).unwrap();
    let mut short = long.clone();
    short.time.t_end = 0.5 * long.time.t_end;
    let b = tmp("extend-b");
    let flag = Arc::new(AtomicBool::new(false));
    let cfg = RunConfig {
        interrupt: Some(flag.clone()),
        ..RunConfig::new(&b)
    };
    let at_step = full.steps / 4;
    let err = run(
        &short,
        &cfg,
        &mut InterruptAt {
            at_step,
            flag: flag.clone(),
        },
    )
    .unwrap_err();
    assert!(matches!(err, RunError::Interrupted { .. }), "{err}");
    flag.store(false, Ordering::SeqCst);
    let case_path = b.join("case.toml");
    let mut on_disk = Case::from_file(&case_path).unwrap();
    // an end before the checkpoint's time: refused, nothing changed
    on_disk.time.t_end = 1e-3 * long.time.t_end;
    std::fs::write(&case_path, on_disk.to_toml()).unwrap();
    let msg = resume(&b, &cfg, &mut Quiet).unwrap_err().to_string();
    assert!(msg.contains("is not after the checkpoint's time"), "{msg}");
    on_disk.time.t_end = long.time.t_end;
    std::fs::write(&case_path, on_disk.to_toml()).unwrap();
    let resumed = resume(&b, &cfg, &mut Quiet).unwrap();
    assert_eq!(resumed.steps, full.steps);
    assert!(
        resumed
            .warnings
            .iter()
            .any(|w| w.contains("time.t_end changed")),
        "{:?}",
        resumed.warnings
    );
    let (ea, eb) = (a.join("energy.csv"), b.join("energy.csv"));
    assert!(std::fs::read(ea).unwrap() == std::fs::read(eb).unwrap());
    let _ = std::fs::remove_dir_all(a);
    let _ = std::fs::remove_dir_all(b);
}

/// A corrupted, truncated, foreign or future-version checkpoint is refused with a clear
/// message, and the run directory is left as it was; so is a checkpoint of another case.
#[test]
fn a_damaged_checkpoint_is_refused() {
    let mut sw = StandingWave::new(250.0, 0.1, 20);
    sw.t_end_over_t_lin = Some(0.1);
    let case = sw.case().unwrap();
    let dir = tmp("damaged");
    let flag = Arc::new(AtomicBool::new(false));
    let cfg = RunConfig {
        snapshots: false,
        interrupt: Some(flag.clone()),
        ..RunConfig::new(&dir)
    };
    let mut obs = InterruptAt {
        at_step: 3,
        flag: flag.clone(),
    };
    assert!(matches!(
        run(&case, &cfg, &mut obs),
        Err(RunError::Interrupted { .. })
    ));
    flag.store(false, Ordering::SeqCst);
    let path = dir.join(CHECKPOINT);
    let good = std::fs::read(&path).unwrap();
    let csv_before = std::fs::read(dir.join("energy.csv")).unwrap();
    let mut flipped = good.clone();
    let k = good.len() / 2;
    flipped[k] ^= 0x10;
    let mut future = good.clone();
    future[8] = 99;
    let mut foreign = good.clone();
    foreign[0] = b'X';
    let damaged: [(&str, Vec<u8>, &[&str]); 5] = [
        ("a flipped bit", flipped, &["corrupted", "CRC-32"]),
        (
            "truncated",
            good[..good.len() - 100].to_vec(),
            &["truncated", "payload bytes announced"],
        ),
        ("header only", good[..10].to_vec(), &["truncated"]),
        (
            "future version",
            future,
            &[
                "format version 99",
                &format!("version {}", checkpoint::VERSION),
            ],
        ),
        ("foreign", foreign, &["not a sph-energy checkpoint"]),
    ];
    for (what, bytes, fragments) in damaged {
        std::fs::write(&path, &bytes).unwrap();
        let msg = resume(&dir, &cfg, &mut Quiet).unwrap_err().to_string();
        for f in fragments {
            assert!(msg.contains(f), "{what}: «{msg}» lacks «{f}»");
        }
        assert!(msg.contains("checkpoint.bin"), "{what}: {msg}");
        assert_eq!(std::fs::read(dir.join("energy.csv")).unwrap(), csv_before);
    }
    // a valid container whose payload is not a run's state
    checkpoint::write(&path, b"short").unwrap();
    let msg = resume(&dir, &cfg, &mut Quiet).unwrap_err().to_string();
    assert!(msg.contains("malformed payload"), "{msg}");
    // the right checkpoint but a changed case.toml
    std::fs::write(&path, &good).unwrap();
    let case_toml = std::fs::read_to_string(dir.join("case.toml")).unwrap();
    let other = case_toml.replacen("courant_acoustic = 1.5", "courant_acoustic = 1.0", 1);
    assert_ne!(other, case_toml);
    std::fs::write(dir.join("case.toml"), other).unwrap();
    let msg = resume(&dir, &cfg, &mut Quiet).unwrap_err().to_string();
    assert!(msg.contains("differs from the case"), "{msg}");
    // with the options it was written with, it resumes
    std::fs::write(dir.join("case.toml"), case_toml).unwrap();
    let wrong = RunConfig {
        decomposition: false,
        ..cfg.clone()
    };
    let msg = resume(&dir, &wrong, &mut Quiet).unwrap_err().to_string();
    assert!(msg.contains("same options"), "{msg}");
    assert!(resume(&dir, &cfg, &mut Quiet).is_ok());
    let _ = std::fs::remove_dir_all(dir);
}

/// A case that blows up (velocities of 1e200 with the sound-speed check switched off): the run
/// stops at the first step with the documented message and exit code 3, keeps the last good
/// state as a snapshot and a checkpoint, and writes no summary; every energy row is finite.
#[test]
fn a_blown_up_run_stops_and_keeps_the_last_good_state() {
    let text = still_tank()
        .replacen("dx = 0.025", "dx = 0.05", 1)
        .replacen("u = \"0\"", "u = \"big*sin(3*x)\"", 1)
        .replacen("[time]", "[initial.constants]\nbig = 1e200\n\n[time]", 1)
        + "\n[health]\ncheck_sound_speed = false\non_mach = \"ignore\"\non_density = \"ignore\"\non_escape = \"ignore\"\n";
    let case = Case::from_toml(&text).unwrap();
    let dir = tmp("nan");
    let err = run(&case, &RunConfig::new(&dir), &mut Quiet).unwrap_err();
    assert_eq!(err.exit_code(), 3);
    let msg = err.to_string();
    for f in [
        "step 1",
        "particle id",
        "non-finite",
        "blown up",
        "last good state (step 0, t = 0)",
        LAST_GOOD,
        CHECKPOINT,
    ] {
        assert!(msg.contains(f), "«{msg}» lacks «{f}»");
    }
    assert!(!dir.join("summary.json").exists());
    assert!(dir.join("snapshots").join(LAST_GOOD).exists());
    assert!(checkpoint::read(&dir.join(CHECKPOINT)).is_ok());
    let (_, rows) = read_csv(&dir.join("energy.csv")).unwrap();
    assert!(rows.iter().flatten().all(|v| v.is_finite()));

    // through the binary: exit status 3 and the message on stderr
    let f = dir.join("nan.toml");
    std::fs::write(&f, &text).unwrap();
    let o = bin()
        .args(["run", "--no-snapshots", "--out"])
        .arg(dir.join("cli"))
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("blown up"));
    let _ = std::fs::remove_dir_all(dir);
}

/// A tank motion that overflows (amplitude 1e300 at a period of 10⁻⁶) is named as the cause,
/// with its table, not as a particle position or a time step.
#[test]
fn a_tank_motion_that_overflows_is_named() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/sloshing_forced_sway.toml"),
    )
    .unwrap()
    .replacen("amplitude = 0.002", "amplitude = 1e300", 1)
    .replacen("period = 4.1128", "period = 1e-6", 1)
    .replacen("ramp = 8.2256", "ramp = 0.0", 1);
    let text = with_line(&text, "t_end = ", "t_end = 1e-5").replacen(
        "energy_interval = 0.02",
        "energy_interval = 1e-6",
        1,
    );
    let case = Case::from_toml(&text).unwrap();
    let dir = tmp("tank-nan");
    let cfg = RunConfig {
        snapshots: false,
        ..RunConfig::new(&dir)
    };
    let err = run(&case, &cfg, &mut Quiet).unwrap_err().to_string();
    assert!(err.contains("`tank.surge`"), "{err}");
    assert!(err.contains("not finite"), "{err}");
    assert!(!err.contains("particle"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

/// The dam break with mirrored walls (H/Δx = 20) loses a particle through the floor at the
/// column's foot at t ≈ 0.34: the run stops naming the wall and the model to use instead
/// (the same case with dummy walls holds to the end, `walls.rs`).
#[test]
fn a_leak_through_mirrored_walls_names_the_dummy_model() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/dam_break.toml"),
    )
    .unwrap()
    .replacen("model = \"dummy\"", "model = \"mirror\"", 1)
    .replacen("dx = 0.025", "dx = 0.05", 1);
    let text = with_line(&text, "t_end = ", "t_end = 1.0");
    let case = Case::from_toml(&text).unwrap();
    let dir = tmp("mirror-leak");
    let cfg = RunConfig {
        snapshots: false,
        decomposition: false,
        ..RunConfig::new(&dir)
    };
    let err = run(&case, &cfg, &mut Quiet).unwrap_err();
    let msg = err.to_string();
    assert_eq!(err.exit_code(), 3, "{msg}");
    for f in [
        "below the z_min side at z = 0 (a no-slip wall)",
        "mirrored walls hold only the paper's flat-wall flows",
        "[walls] model = \"dummy\"",
    ] {
        assert!(msg.contains(f), "«{msg}» lacks «{f}»");
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// `key = value` lines of a case replaced by `line` (the first line starting with `key`).
fn with_line(text: &str, key: &str, line: &str) -> String {
    text.lines()
        .map(|l| if l.starts_with(key) { line } else { l })
        .collect::<Vec<_>>()
        .join("\n")
}

/// A particle thrown out of the open top: with `on_escape = "stop"` (the default) the run stops
/// naming the particle; with "warn" it carries on and the summary records the warning.
#[test]
fn escaping_particles_stop_or_warn_as_configured() {
    let base = still_tank()
        .replacen("dx = 0.025", "dx = 0.05", 1)
        .replacen("z = [-1.0, 0.5]", "z = [-1.0, 0.05]", 1)
        .replacen("w = \"0\"", "w = \"4*exp(-40*((x-1)^2))*(z+1)\"", 1)
        .replacen("t_end = 5.0", "t_end = 0.3", 1)
        .replacen("c0 = 10.0", "c0 = 40.0", 1);
    let dir = tmp("escape");
    let case = Case::from_toml(&base).unwrap();
    let err = run(&case, &RunConfig::new(dir.join("stop")), &mut Quiet).unwrap_err();
    let msg = err.to_string();
    assert_eq!(err.exit_code(), 3, "{msg}");
    assert!(
        msg.contains("position outside the box")
            && msg.contains("health.on_escape")
            && msg.contains("above the z_max side at z = 0.05 (an open side)"),
        "{msg}"
    );
    let warn_text = base + "\n[health]\non_escape = \"warn\"\n";
    let warn = Case::from_toml(&warn_text).unwrap();
    let s = run(&warn, &RunConfig::new(dir.join("warn")), &mut Quiet).unwrap();
    // one escape warning; the escaped particles' budget (residual 1.4e-2) warns once too
    assert_eq!(s.warnings.len(), 2, "{:?}", s.warnings);
    assert!(s.warnings[0].contains("outside the box"));
    assert!(s.warnings[1].contains("beyond health.max_residual"));
    // Hardening item 14: the stopped run continues once its [health] table says "warn" (and
    // only that table may change); the change is recorded in the summary, and the result is
    // that of the run started with "warn"
    let stopped = dir.join("stop");
    let mut toml = std::fs::read_to_string(stopped.join("case.toml")).unwrap();
    let mut other = Case::from_toml(&toml).unwrap();
    other.time.energy_interval *= 2.0;
    std::fs::write(stopped.join("case.toml"), other.to_toml()).unwrap();
    let msg = resume(&stopped, &RunConfig::new(&stopped), &mut Quiet)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("beyond its [health] table and time.t_end"),
        "{msg}"
    );
    toml = toml.replacen("on_escape = \"stop\"", "on_escape = \"warn\"", 1);
    assert!(toml.contains("on_escape = \"warn\""));
    std::fs::write(stopped.join("case.toml"), &toml).unwrap();
    let r = resume(&stopped, &RunConfig::new(&stopped), &mut Quiet).unwrap();
    assert!(
        r.warnings[0].contains("[health] changed: on_escape: \"stop\" → \"warn\""),
        "{:?}",
        r.warnings
    );
    assert!(r.warnings.iter().any(|w| w.contains("outside the box")));
    let (a, b) = (
        std::fs::read_to_string(stopped.join("energy.csv")).unwrap(),
        std::fs::read_to_string(dir.join("warn/energy.csv")).unwrap(),
    );
    assert_eq!(
        a, b,
        "the continued run differs from the one started with warn"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Hardening item 7: a link placed in a run directory is never followed: a run refuses the
/// directory (it holds an earlier run's energy.csv), and `--force` removes the link itself, not
/// the file it points to. A failed atomic replacement leaves the previous file intact.
#[test]
fn a_link_in_the_run_directory_is_never_followed() {
    let dir = tmp("link");
    let mut sw = StandingWave::new(250.0, 0.1, 20);
    sw.t_end_over_t_lin = Some(0.05);
    let case = sw.case().unwrap();
    let outside = tmp("link-outside").join("precious.csv");
    std::fs::write(&outside, "keep").unwrap();
    std::os::unix::fs::symlink(&outside, dir.join("energy.csv")).unwrap();
    let msg = run(&case, &RunConfig::new(&dir), &mut Quiet)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("--force") && msg.contains("energy.csv"),
        "{msg}"
    );
    let forced = RunConfig {
        force: true,
        ..RunConfig::new(&dir)
    };
    run(&case, &forced, &mut Quiet).unwrap();
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "keep");
    assert!(
        std::fs::symlink_metadata(dir.join("energy.csv"))
            .unwrap()
            .is_file()
    );
    let target = dir.join("summary.json");
    // the temporary name is taken by a directory: the write fails before the rename
    std::fs::create_dir_all(dir.join(".summary.json.tmp")).unwrap();
    assert!(sph_energy::output::atomic_write(&target, b"new").is_err());
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .contains("completed")
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Hardening item 10: a file-size limit (`ulimit -f`, as on quota'd clusters) makes a write fail
/// with "File too large": the run stops with exit status 1 and a message naming the file, instead
/// of being killed by SIGXFSZ with a torn row and temporary files left.
#[test]
fn a_file_size_limit_stops_the_run_with_a_message() {
    let dir = tmp("fsize");
    let out = dir.join("run");
    let bin = env!("CARGO_BIN_EXE_sph-energy");
    // 300 blocks (150 KB where sh counts 512-byte blocks, 300 KB where it counts 1024): above a
    // snapshot (105 KB at H/Δx 20), below the energy.csv of this run (≈ 450 KB by t = 6), so
    // the limit strikes in the middle of energy.csv
    let cmd = format!(
        "ulimit -f 300; exec '{bin}' --threads 1 standing-wave --re 250 --eps 0.1 --resolution 20 \
         --t-end 6 --out '{}'",
        out.display()
    );
    let o = Command::new("sh").arg("-c").arg(&cmd).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("energy.csv: File too large"), "{err}");
    assert_eq!(err.matches("File too large").count(), 1, "said once: {err}");
    // every row of energy.csv is whole
    let text = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    assert!(text.ends_with('\n'));
    let widths: Vec<usize> = text.lines().map(|l| l.split(',').count()).collect();
    assert!(widths.len() > 10 && widths.iter().all(|&w| w == widths[0]));
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .chain(std::fs::read_dir(out.join("snapshots")).unwrap())
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
    let _ = std::fs::remove_dir_all(dir);
}
