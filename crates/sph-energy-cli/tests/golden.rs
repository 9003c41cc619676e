//! Golden outputs: `energy.csv`, `decomposition.csv` and `summary.json` (less its wall-clock and
//! thread-count lines) of a fixed set of runs, byte for byte, on 1 and 2 threads. The checksums
//! were taken at commit 2729f84 with the release binary (kept through the architecture
//! redesign), then renewed once on purpose when the CSV format changed (counts as integers, −0
//! as 0) and the residuals of flows started from rest got their energy scale: every value was
//! checked equal to 2729f84's but the residual columns of still_tank and poiseuille; and again when
//! the second-order forms of the decomposition (docs/theory.md §7.3) added columns and summary
//! keys, every old column and key checked byte-identical to 4853535's; and when the fluid pair
//! pass changed the grouping of its sums (aligned lanes, targets two by two), every column
//! checked equal to 7ecfa8e's within 2e-9 of its largest value (the rounding of a different
//! summation order; poiseuille's P_wall, zero to 1e-21, excepted). Any change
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
                "350ea864e04a83462d78c86d7adf200b43e316208499a07b5a03d6f1ea11b294",
                "68e48232fee82fc1263444e3ee558f93d444b788b25886dd33a2dd2524aef8a5",
                "722fe22d828dc8f2f66d12f4ab1e87d529912117f022447e8f449f5a2b44d7e4",
            ],
        },
        Golden {
            tag: "sw-Re2000-eps0.4-N40",
            args: sw("2000", "0.4"),
            sums: [
                "9462739564941629d7a3535de83fb1f007cc6bcdaed282cfce7e606a4dd52846",
                "7fe5bf4b6ecc9397ec8219d21aa4b4bc5a562eb07799a57ef27453331bf33ed6",
                "c344e566cf7fb5792a13cd4a51611203b3dec19672feed2a1740ae5188f6698d",
            ],
        },
        Golden {
            tag: "still_tank",
            args: case("still_tank.toml"),
            sums: [
                "08fab28666f9cac7305c2e0b6e7f4aa237fc818d4d704249e5c6bc2646c63dde",
                "558d245cfaca69d5dcab707a87b1b06234ddacd298d70505dda1daf33aed3a84",
                "6c5574714ce70d6649edf620a7d3106f84b7f212bde149356983a3434c62b43b",
            ],
        },
        Golden {
            tag: "taylor_green",
            args: case("taylor_green.toml"),
            sums: [
                "2e451089ae8e5ca4e146a15bc4a463a73826354ac9642b73a508b7bfbc06473f",
                "4ed05900dc893ea98e56f69fc71ba58f47a4dfd492814cae70411238bdb6371b",
                "f0886f41f54652ab4d8f79de79e6e8eb2fcb1012b92b84af3cafdc9f8391063c",
            ],
        },
        Golden {
            tag: "poiseuille",
            args: case("poiseuille.toml"),
            sums: [
                "e3f1cf2701b4a72de97f4dd8a59806a5aefa1c5c710344ecef79333d63dd660b",
                "2dbc82b6f116004649e8593755f4f8d8740f7b4d2079439568c81aae2818b642",
                "bb8f6ddbd72a90ca3d7215711ad0e9eed1c45cbe7f1fe400a91e9db4f57d432b",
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
