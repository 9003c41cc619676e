//! Helpers shared by the binary's integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-energy-rob-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sph-energy"))
}

/// Run `cmd`, failing the test with its stderr unless it succeeds; its output.
pub fn succeeds(cmd: &mut Command) -> std::process::Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    out
}

pub fn still_tank() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/still_tank.toml"),
    )
    .unwrap()
}

/// Line (from 1) of the first line of `text` that contains `needle`.
pub fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .unwrap_or_else(|| panic!("{needle} not in the case"))
}

/// Summary fields that are wall-clock measurements (they differ between any two runs).
pub fn without_timings(mut s: sph_energy::records::Summary) -> sph_energy::records::Summary {
    s.wall_seconds = 0.0;
    s.particle_steps_per_second = 0.0;
    s.pair_interactions_per_second = 0.0;
    s
}

/// A standing-wave run of a few seconds (H/Δx = 30, 3 T_lin, no snapshots).
pub const WAVE_3_TLIN: [&str; 10] = [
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
