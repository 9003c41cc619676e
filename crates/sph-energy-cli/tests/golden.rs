//! Golden outputs: `energy.csv`, `decomposition.csv` and `summary.json` (less its wall-clock and
//! thread-count lines) of a fixed set of runs, byte for byte, on 1 and 2 threads. The checksums
//! were taken at commit 2729f84 with the release binary (kept through the architecture
//! redesign), then renewed once on purpose when the CSV format changed (counts as integers, −0
//! as 0) and the residuals of flows started from rest got their energy scale: every value was
//! checked equal to 2729f84's but the residual columns of still_tank and poiseuille; and again when
//! the second-order forms of the decomposition (docs/theory.md §7.3) added columns and summary
//! keys, every old column and key checked byte-identical to 4853535's. Any change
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
                "21fba3cdb1f0c2cf6c80481f7a5938a2f1964e20d3c8b56728704241ad85e752",
                "4d3263e8f0bca2d8711b3ffff910514d1a4efc8eeda838028b4e885b8441a143",
                "2422ff223164dd0739c778d704530abfb02e4c38f967e5887033bb017886501c",
            ],
        },
        Golden {
            tag: "sw-Re2000-eps0.4-N40",
            args: sw("2000", "0.4"),
            sums: [
                "531383ffdc7b204579a23b5964e8c68e9f46df3fbf067dfc75f9e1ae32032782",
                "c7e515360feeea34b039965a11f51b1241c7c469feace58cc7f24b0332955c1c",
                "44469c60cc06651b3675f425abdfc8f94628feb19f3ae2f0246a814492d07b39",
            ],
        },
        Golden {
            tag: "still_tank",
            args: case("still_tank.toml"),
            sums: [
                "312c3c167db9cd9c213e8608aca90db7be4189ad9bc63b052de4b0b277d61073",
                "9eb273daad2a1f6b4404f0d20c81f6a4c5ea8f0a8e895b4888e9dd6558fbdfca",
                "b7cd343d373ba5cf218638fc0d317c556f16246d7e6ed0a0a2c3c70617cc167e",
            ],
        },
        Golden {
            tag: "taylor_green",
            args: case("taylor_green.toml"),
            sums: [
                "0ce657d4c7b1283156547536fa37fe07677e489ca96883d680b9501ae2e543ba",
                "558863590fa73332796fe64ae524e0ce31a9f6f08d5438aad8a2da2d261624c6",
                "a586f8c1e325f7487d9bf997d9a652d8f1c2ecfe60ea588d345dc544cbd3f544",
            ],
        },
        Golden {
            tag: "poiseuille",
            args: case("poiseuille.toml"),
            sums: [
                "f4b5e947fdc6e4bea9ac0a407955aa03781b37be235345c89891f9ad6daeef1b",
                "659e7cf9d0a074a8aec1d8bcf9901cfe5ededdeda7be548f81fe344d12207226",
                "64d415ed58080ae5215a0b4c04d78b201f945203fd08f1cce519d59cb32d0de1",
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
