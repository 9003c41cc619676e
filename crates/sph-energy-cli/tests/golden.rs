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
                "2d20168012d3f010645ed01461977872bef1388896a0097d7bd867ecdf749670",
                "37a181100d5c842d4926528603b2fd50b427b23788ca0174f6273f9855b21f2b",
                "990dd06be926ef4fa64c0f1a1848c43130b19ecd8cbdc8935c8fb304ed27956a",
            ],
        },
        Golden {
            tag: "sw-Re2000-eps0.4-N40",
            args: sw("2000", "0.4"),
            sums: [
                "6a27189c7e9c6f8141ee7e27f085f9caf1e624f46d1a2bd521704310e02333ed",
                "7a43798036d98a4e59222a063aea1df997261ecd356b5547846bf55d32a51169",
                "6ec19ad55c3d84f1f8dca6dc7d720325c31707a5d08d6aebc98a902d062a5bd5",
            ],
        },
        Golden {
            tag: "still_tank",
            args: case("still_tank.toml"),
            sums: [
                "67aaa539622a705c08f887e1ef179971bb2bd733a30d8b961b9fd54fd9e682f4",
                "16b430b6c3e74bd8ac8b3df45d9d169a888dac1b0e33d5d781473304b3dff051",
                "14a0ab94a172e7b1a9f6d4913b7c0d48fe7de3b77fbb29bc54f85f60fb22978c",
            ],
        },
        Golden {
            tag: "taylor_green",
            args: case("taylor_green.toml"),
            sums: [
                "be5fd8dd250d763eac46b970906f321bcab816270b0487acde34b6eb968c7b25",
                "0a628b4fe20b21abc8957c3cb8e93fc7d40635ef7c94dd0b65f6bfade6dd1e58",
                "69f35e95cff963c978090d5a93ff32a230df8da9a43e668bbe7560112fa76b90",
            ],
        },
        Golden {
            tag: "poiseuille",
            args: case("poiseuille.toml"),
            sums: [
                "116f28049974ea140ba80239986ce49e7b33d1998c17a6a6713e35fe9b56a216",
                "928086d13e703ada01763a42b79df2efb7c46eec3b163553597a1d731b2cb197",
                "6af1110006d664ad6e05af60fdb0dc258b5552e276b784ebd9a45ccb50f1318e",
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
