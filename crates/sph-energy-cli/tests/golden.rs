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
//! bulk columns exactly 3/2 of their old values (to 1e-14). Any change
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

/// Run one golden case on `threads` threads into a fresh directory and return the checksums of
/// (energy.csv, decomposition.csv, summary.json less timings).
fn checksums(tag: &str, threads: usize, args: &[&str]) -> [String; 3] {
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
    let sums = [
        sha256(&read("energy.csv")),
        sha256(&read("decomposition.csv")),
        sha256(summary_less_timings(&summary).as_bytes()),
    ];
    let _ = std::fs::remove_dir_all(&dir);
    sums
}

struct Golden {
    tag: &'static str,
    args: Vec<String>,
    sums: [&'static str; 3],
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
            sums: [
                "d36c08ed3f09748d23da89369618390c496f975c542edd78564482e7b45e7532",
                "9691379bbd28a5562ff0c2ac9a97c055e8f29e3b94a4518baee6c455e9115ba1",
                "aefe95dd1b7c49aa0bbfbcf79739f66033ac7744894766333aaa9a04fabf0564",
            ],
        },
        Golden {
            tag: "sw-Re2000-eps0.4-N40",
            args: sw("2000", "0.4"),
            sums: [
                "bdc34faa80cd8d728a49fbb22a488d18e0388b2f81eefcbe31d1a42173f8d701",
                "ebd80dbfd859cb37b99d5930de54cc5f4eb9db45633ddb76d9e423c27dae6e1b",
                "7933a08907d16985bcc2005d41ae60d270842eee5122a8e11e1313a20a9c1062",
            ],
        },
        Golden {
            tag: "still_tank",
            args: case("still_tank.toml"),
            sums: [
                "278c32219571513cea5d88c4313de18785d75734c58398b03e6db34a9a9baa78",
                "7379006c615c423f84a30742d72bfc5d2a61c66024f79c98722179340b869076",
                "ed23486064479dc17ca9d58a815dd58f815924591f68b172cb8d8861ebe230ac",
            ],
        },
        Golden {
            tag: "taylor_green",
            args: case("taylor_green.toml"),
            sums: [
                "7163545af1f9c03ecb1c98ea89334037a9bf0d8371fbc3652cec5738cecbadec",
                "057dc68d8e190715cc45118ce8e329c7da12c6c956ccf3c4c11df3cc8c1f9542",
                "ff372f52e110ab71083a4a7472fae68e2a0ccaa62340f600fb7e6780912967cb",
            ],
        },
        Golden {
            tag: "poiseuille",
            args: case("poiseuille.toml"),
            sums: [
                "4e77579d1b23cb4857095908ea9db9b7c8a7f34cff0f2513d218d9f28cf824ad",
                "c460f01c669895466ed0e1a97abefd92405c52930322717246c8e6eacaa7c162",
                "91cc1d03cc6adf633f377d76933b7e99369d41a6091c1ad32045d6fa52674a30",
            ],
        },
    ]
}

/// Every golden run gives the recorded files, on one thread and on two.
#[test]
fn outputs_are_byte_identical_to_the_recorded_ones() {
    let names = ["energy.csv", "decomposition.csv", "summary.json"];
    let mut wrong = Vec::new();
    for g in goldens() {
        let args: Vec<&str> = g.args.iter().map(String::as_str).collect();
        for threads in [1, 2] {
            let got = checksums(g.tag, threads, &args);
            for k in 0..3 {
                if got[k] != g.sums[k] {
                    wrong.push(format!(
                        "{} ({threads} threads) {}: {} (recorded {})",
                        g.tag, names[k], got[k], g.sums[k]
                    ));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "changed outputs:\n{}", wrong.join("\n"));
}
