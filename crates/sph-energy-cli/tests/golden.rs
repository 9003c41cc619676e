//! Golden outputs: `energy.csv`, `decomposition.csv` and `summary.json` (less its wall-clock and
//! thread-count lines) of a fixed set of runs, byte for byte, on 1 and 2 threads. The checksums
//! were taken at commit 2729f84 with the release binary; any change to them is a change of the
//! simulated physics or of the files' format, and must be made on purpose (and said so).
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
                "aad1ecb621877ca3d8e461c7221584afc57204db8c742392e19f8fa872d4294f",
                "1feb16531e599e759b7a81331c939a8624e162b4a5bb9e8d4212e59588a24332",
                "86c6355c96ee7c84023291815bd4cbb04067e5c368f2b5836e3670bc635cc075",
            ],
        },
        Golden {
            tag: "sw-Re2000-eps0.4-N40",
            args: sw("2000", "0.4"),
            sums: [
                "cfdda9b43cf9dc3f525c5ae764c5d3916d0151f87bc75c3a0af2148848156da7",
                "c9771c55b227ca3420fb86a96aa35822d44d58e81f548b06faebb588ed4c0ff2",
                "4fbc102e4f052e482d7e74a3c2c20bde9500839af0812043f3bddd4ea25f7eef",
            ],
        },
        Golden {
            tag: "still_tank",
            args: case("still_tank.toml"),
            sums: [
                "25dc2bd3297f584fecdf4cd12bafcfbc884d4917726443e0e80e331c170f49df",
                "eea5cbd5d2bcbe4f97d17ff41067b84cb7d6f8366a2564352ea7ce137aae2cce",
                "716fac2624ec770bd61b922b240731d137425a84d2d6a1b7e4949ef18b4c09a9",
            ],
        },
        Golden {
            tag: "taylor_green",
            args: case("taylor_green.toml"),
            sums: [
                "19b0cbf6ca81f43c0ed5045ccf8297953b12140d0c745c8ed7eefa4dedbe0458",
                "ec40e3455c7df27c5f3951bb7cc6d0476f8ab4fca47bcc80726ad9e381d6c0e6",
                "b50affb00119e1d4e0aa19ae338868c6dd030dffffcb4d976329e7db1a73ca48",
            ],
        },
        Golden {
            tag: "poiseuille",
            args: case("poiseuille.toml"),
            sums: [
                "cf246280a5ad3cf2595dd4b4cd28947d53cc8b460b4e6ea181efa9fc1a1a2d38",
                "0cb223cdc4e48dc1b3cecdcbba39c05c2a1882ea844e62e0986917344bae73ce",
                "94d22522f404ccb1dcd1e874c1b2c566013a008dd3b47accaaf1c2d0c126c7af",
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
