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
//! only P_FS_q, dE_FS_q and n_quadratic_flagged of the Re 2000, ε 0.4 run. Any change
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
                "211f1e31f0b70655dc609e4073d37c143c6bea9a2706a72d45b6bf30ccbf557c",
                "7877668a8ec3a5b034e2a709cfa92553f6a6d3fa4fcfcb598cb6668a6ca4d540",
                "75596f2f48dd759f3c5878df03f7dcbdc6ca16963cdb8f1b260453f799fdd637",
            ],
        },
        Golden {
            tag: "sw-Re2000-eps0.4-N40",
            args: sw("2000", "0.4"),
            sums: [
                "4249312aaf1831e93f318b21f8a643c0d4f2851aaf1fdca3bd9da4111072f619",
                "110318edbd673171dd4b2ffde76371db8eeb00f17b9b75de12d55feec221c58c",
                "13afc2097de8fadc9eb5c71d88dc428f32872defc8aca52c528ef5afab728981",
            ],
        },
        Golden {
            tag: "still_tank",
            args: case("still_tank.toml"),
            sums: [
                "ec5316e206d966ce2004eab3acb075fc4aeac206edc6c8579ad90606b17cf902",
                "73f3d41aafa1e58b37fe2664e2c439ed0c2652ddb9bb9212ad2f20c37398d734",
                "e427296721671add52ff914b595658fe69a6a5d71a488cfc571fe63823b4b38c",
            ],
        },
        Golden {
            tag: "taylor_green",
            args: case("taylor_green.toml"),
            sums: [
                "de1d0b2b6741a1e5d291dd94d3f068fbb661fca82061f70de3357d50b721e52c",
                "5e130fc80f0c69231aaab15d3d5a2935cf9d06a3482d12355d81dce77ff23dc2",
                "f2df42cafb4e2a8d5221e1e11d3d69c539906cfb57ea2dbf03d712068883b22c",
            ],
        },
        Golden {
            tag: "poiseuille",
            args: case("poiseuille.toml"),
            sums: [
                "d407cf83ef939dfabc72358b30b4dd2308e160ec135e46a81bd081035333519f",
                "0e169020d22ff6b7d5ea4f09a0df6c2b37349c59453203a1c86f364572dd8481",
                "ffeb1dd70421582a32660ea57d260452ed938a044f64261362cd3f8decd70f44",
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
