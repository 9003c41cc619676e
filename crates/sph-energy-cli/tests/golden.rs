//! Golden outputs: `energy.csv`, `decomposition.csv` and `summary.json` (less its wall-clock and
//! thread-count lines) of a fixed set of runs, byte for byte, on 1 and 2 threads. The checksums
//! were taken at commit 2729f84 with the release binary (kept through the architecture
//! redesign), then renewed once on purpose when the CSV format changed (counts as integers, −0
//! as 0) and the residuals of flows started from rest got their energy scale: every value was
//! checked equal to 2729f84's but the residual columns of still_tank and poiseuille. Any change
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
                "bec1cb4bb224abce20bd871cbf3f25c82e5c5fd015e5469e5c6120208f42458f",
                "5ec649f34f13ca82895c2af241e48c72d9f4a1fee757bbe4a8cc2266a14adafe",
                "86c6355c96ee7c84023291815bd4cbb04067e5c368f2b5836e3670bc635cc075",
            ],
        },
        Golden {
            tag: "sw-Re2000-eps0.4-N40",
            args: sw("2000", "0.4"),
            sums: [
                "fa35cd2e2308512bf9fcb883a2b4288001b7045c2f043111efec5f8884fb98d0",
                "efb540e7051fc6a01ba33f6f80df8cb5cf28ceba4729f7165ea070f54326caa9",
                "4fbc102e4f052e482d7e74a3c2c20bde9500839af0812043f3bddd4ea25f7eef",
            ],
        },
        Golden {
            tag: "still_tank",
            args: case("still_tank.toml"),
            sums: [
                "5972784abf8d2906cdb7a5bb524e780c14b88381c90afce439393e6aa2f5f2f5",
                "11cb53a4441134c2a48864082745d7aabe36b4d29ef24ac074365f00a4a5992c",
                "11f3c8b3d9413a9f4c79b5d3bd803fd231c03943492185d9cca4d27034b64663",
            ],
        },
        Golden {
            tag: "taylor_green",
            args: case("taylor_green.toml"),
            sums: [
                "5468051fb516125d92c7095b6a3feba9b5a23816fd876e92210d074dceaab5a3",
                "2507faf972e5b9b537189d4c0e5a6d0b022700556c74da38e681f140a2732e53",
                "b50affb00119e1d4e0aa19ae338868c6dd030dffffcb4d976329e7db1a73ca48",
            ],
        },
        Golden {
            tag: "poiseuille",
            args: case("poiseuille.toml"),
            sums: [
                "617746c591dc2d71e2767493d3e787f4629dbd434280a13b8c0e7ec21279c7df",
                "38236f83ddc2075b111ff7302ac4498bc7f626c4a5b125611561869f2ad631e6",
                "8d264b5775aeb8eac0f7ec951b2ab056f0f5f8cd19a5e6eec425a59b5c5bd8fe",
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
