//! Golden outputs: `energy.csv`, `decomposition.csv` and `summary.json` (less its wall-clock and
//! thread-count lines) of a fixed set of runs, byte for byte, on 1 and 2 threads. The checksums
//! were taken at commit 2729f84 with the release binary (kept through the architecture
//! redesign), then renewed once on purpose when the CSV format changed (counts as integers, −0
//! as 0) and the residuals of flows started from rest got their energy scale: every value was
//! checked equal to 2729f84's but the residual columns of still_tank and poiseuille; and again when
//! the second-order forms of the decomposition (docs/theory.md §7.3) added columns and summary
//! keys, every old column and key checked byte-identical to 4853535's; and when the fluid pair
//! pass changed the grouping of its sums (aligned lanes, targets two by two, terms weighted by
//! V_i V_j), every column checked equal to 7ecfa8e's within 7e-9 of its largest value (the
//! rounding of a different summation order; poiseuille's P_wall, zero to 1e-21, excepted);
//! and when the quadratic fit refused spray (at least 12 points, cond ≤ 1e6), which changed
//! only P_FS_q, dE_FS_q and n_quadratic_flagged of the Re 2000, ε 0.4 run; and when the bulk
//! term took the scheme's bulk viscosity (−3μ∫(div u)², docs/theory.md §0.3) and P_DB_q,
//! dE_DB_q and three summary keys were added: every other column checked byte-identical, the
//! bulk columns exactly 3/2 of their old values (to 1e-14); and when the files themselves were
//! stored beside the checksums (so that a failure names the value that moved) and the summary's
//! final energies gained dE_delta and dE_ext: every summary without those two lines checked
//! against its earlier checksum, the CSVs unchanged; and when every summary gained `losses` (the
//! energy lost, physics against numerics) and the still tank its numerical-share warning: every
//! earlier line of every file checked unchanged (the diff only adds lines); and when the wall pairs
//! went into the lanes (four ghosts at a time, their sums factored: another rounding order), every
//! column checked equal to the earlier files' within 2.8e-10 of its largest value (the residual
//! columns, differences of energies, within 5.8e-10), but poiseuille's P_wall and dE_wall, zero to
//! 1e-21, and taylor_green (no walls) byte-identical. Any change
//! to them is a change of the simulated physics or of the files' format, and must be made on
//! purpose (and said so).
//!
//! The case files are frozen copies under `tests/golden/`, so that editing a shipped case under
//! `cases/` does not move the reference.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sph-energy"))
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// summary.json without the lines that depend on the machine or the thread count.
fn summary_less_timings(text: &str) -> String {
    const VARYING: [&str; 4] = [
        "\"wall_seconds\"",
        "\"threads\"",
        "\"particle_steps_per_second\"",
        "\"pair_interactions_per_second\"",
    ];
    text.lines()
        .filter(|l| !VARYING.iter().any(|k| l.trim_start().starts_with(k)))
        .map(|l| format!("{l}\n"))
        .collect()
}

fn run(args: &[&str], threads: usize) {
    let out = bin()
        .arg("--threads")
        .arg(threads.to_string())
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{args:?} on {threads} threads failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Run one golden case on `threads` threads into a fresh directory and return its
/// (energy.csv, decomposition.csv, summary.json less timings).
fn outputs(tag: &str, threads: usize, args: &[&str]) -> [Vec<u8>; 3] {
    let dir = std::env::temp_dir().join(format!(
        "sph-energy-golden-{}-{tag}-{threads}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let mut full: Vec<&str> = args.to_vec();
    full.extend_from_slice(&["--out", d]);
    run(&full, threads);
    run(&["analyse", d], threads);
    let read = |f: &str| std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{tag}: {f}: {e}"));
    let summary = String::from_utf8(read("summary.json")).unwrap();
    let out = [
        read("energy.csv"),
        read("decomposition.csv"),
        summary_less_timings(&summary).into_bytes(),
    ];
    let _ = std::fs::remove_dir_all(&dir);
    out
}

/// Where two CSV files first differ: the row, the column and both values.
fn csv_difference(got: &str, want: &str) -> String {
    let (g, w): (Vec<&str>, Vec<&str>) = (got.lines().collect(), want.lines().collect());
    if g.first() != w.first() {
        return format!("header: {:?} (recorded {:?})", g.first(), w.first());
    }
    let header: Vec<&str> = w[0].split(',').collect();
    for (k, (a, b)) in g.iter().zip(&w).enumerate().skip(1) {
        for (c, (x, y)) in a.split(',').zip(b.split(',')).enumerate() {
            if x != y {
                let name = header.get(c).copied().unwrap_or("?");
                return format!("row {k}, column {name}: {x} (recorded {y})");
            }
        }
    }
    format!("{} rows (recorded {})", g.len(), w.len())
}

/// Where two summaries first differ: the line.
fn text_difference(got: &str, want: &str) -> String {
    for (a, b) in got.lines().zip(want.lines()) {
        if a != b {
            return format!("{} (recorded {})", a.trim(), b.trim());
        }
    }
    format!(
        "{} lines (recorded {})",
        got.lines().count(),
        want.lines().count()
    )
}

struct Golden {
    tag: &'static str,
    args: Vec<String>,
}

fn goldens() -> Vec<Golden> {
    let sw = |re: &str, eps: &str| -> Vec<String> {
        [
            "standing-wave",
            "--re",
            re,
            "--eps",
            eps,
            "--resolution",
            "40",
            "--t-end",
            "1",
        ]
        .map(String::from)
        .to_vec()
    };
    let case = |name: &str| -> Vec<String> {
        vec![
            "run".to_string(),
            fixture(name).to_str().unwrap().to_string(),
        ]
    };
    vec![
        Golden {
            tag: "sw-Re125-eps0.1-N40",
            args: sw("125", "0.1"),
        },
        Golden {
            tag: "sw-Re2000-eps0.4-N40",
            args: sw("2000", "0.4"),
        },
        Golden {
            tag: "still_tank",
            args: case("still_tank.toml"),
        },
        Golden {
            tag: "taylor_green",
            args: case("taylor_green.toml"),
        },
        Golden {
            tag: "poiseuille",
            args: case("poiseuille.toml"),
        },
    ]
}

/// Every golden run gives the recorded files (`tests/golden/expected/TAG/`, with their
/// checksums in `tests/golden/expected/SHA256SUMS`), byte for byte, on one thread and on two;
/// a difference names the file, the row and the column that moved. `SPH_ENERGY_BLESS=1` writes
/// the files anew from this build (a change made on purpose, to be said in the commit).
#[test]
fn outputs_are_byte_identical_to_the_recorded_ones() {
    let names = ["energy.csv", "decomposition.csv", "summary.json"];
    let bless = std::env::var_os("SPH_ENERGY_BLESS").is_some();
    let expected = fixture("expected");
    let mut wrong = Vec::new();
    let mut sums = String::new();
    for g in goldens() {
        let args: Vec<&str> = g.args.iter().map(String::as_str).collect();
        let dir = expected.join(g.tag);
        for threads in [1, 2] {
            let got = outputs(g.tag, threads, &args);
            for k in 0..3 {
                let path = dir.join(names[k]);
                if bless && threads == 1 {
                    std::fs::create_dir_all(&dir).unwrap();
                    std::fs::write(&path, &got[k]).unwrap();
                }
                if threads == 1 {
                    sums.push_str(&format!("{}  {}/{}\n", sha256(&got[k]), g.tag, names[k]));
                }
                let want = std::fs::read(&path).unwrap_or_else(|e| {
                    panic!("{}: {e} (SPH_ENERGY_BLESS=1 writes it)", path.display())
                });
                if got[k] != want {
                    let (a, b) = (
                        String::from_utf8_lossy(&got[k]),
                        String::from_utf8_lossy(&want),
                    );
                    let at = if k < 2 {
                        csv_difference(&a, &b)
                    } else {
                        text_difference(&a, &b)
                    };
                    wrong.push(format!("{} ({threads} threads) {}: {at}", g.tag, names[k]));
                }
            }
        }
    }
    let sums_path = expected.join("SHA256SUMS");
    if bless {
        std::fs::write(&sums_path, &sums).unwrap();
    }
    assert!(wrong.is_empty(), "changed outputs:\n{}", wrong.join("\n"));
    // the stored files are the ones the checksums name (nobody edited them by hand)
    assert_eq!(std::fs::read_to_string(&sums_path).unwrap(), sums);
}
