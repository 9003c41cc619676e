//! End-to-end through the binary: `standing-wave --write-case` then `run FILE` gives bitwise the
//! same results; the output files open with a real XML parser and carry the documented columns;
//! (bad case files: tests/robustness.rs).

#![allow(clippy::needless_range_loop)]

use base64::Engine;
use quick_xml::Reader;
use quick_xml::events::Event;
use sph_energy::case::Case;
use sph_energy::output::read_csv;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sph-energy"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-energy-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// (name, values) of every DataArray of a VTU file, decoded from base64 with its UInt64 header.
fn read_vtu(path: &Path) -> Vec<(String, String, Vec<u8>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut reader = Reader::from_str(&text);
    let mut out = Vec::new();
    let mut current: Option<(String, String)> = None;
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) if e.name().as_ref() == "DataArray" => {
                let mut name = String::from("Points");
                let mut ty = String::new();
                for a in e.attributes() {
                    let a = a.unwrap();
                    let v = a.value.to_string();
                    match a.key.as_ref() {
                        "Name" => name = v,
                        "type" => ty = v,
                        _ => {}
                    }
                }
                current = Some((name, ty));
            }
            Event::Text(t) => {
                if let Some((name, ty)) = current.take() {
                    let raw = base64::engine::general_purpose::STANDARD
                        .decode(AsRef::<str>::as_ref(&t).trim())
                        .unwrap();
                    let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
                    assert_eq!(len, raw.len() - 8, "header of {name}");
                    out.push((name, ty, raw[8..].to_vec()));
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

fn f64s(b: &[u8]) -> Vec<f64> {
    b.chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

#[test]
fn write_case_then_run_reproduces_the_standing_wave_bitwise() {
    let dir = tmp("roundtrip");
    let case_file = dir.join("sw.toml");
    let args = [
        "standing-wave",
        "--re",
        "125",
        "--eps",
        "0.1",
        "--resolution",
        "20",
        "--t-end",
        "0.04",
        "--snapshot-every",
        "0.02",
    ];
    let a = bin()
        .args(["--threads", "2"])
        .args(args)
        .arg("--out")
        .arg(dir.join("a"))
        .output()
        .unwrap();
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let w = bin()
        .args(args)
        .arg("--write-case")
        .arg(&case_file)
        .output()
        .unwrap();
    assert!(w.status.success());
    assert!(!dir.join("b").exists());
    // route b also runs the pair pass in its baseline SSE2 form (route a in the AVX2 form where
    // the CPU has it): the two forms are bitwise the same (src/simd.rs)
    let b = bin()
        .env("SPH_ENERGY_SIMD", "sse2")
        .arg("--threads")
        .arg("1")
        .arg("run")
        .arg(&case_file)
        .arg("--out")
        .arg(dir.join("b"))
        .output()
        .unwrap();
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let ea = std::fs::read_to_string(dir.join("a/energy.csv")).unwrap();
    let eb = std::fs::read_to_string(dir.join("b/energy.csv")).unwrap();
    assert_eq!(
        ea, eb,
        "energy.csv differs between the two routes (thread counts, SIMD forms)"
    );

    // energy.csv: the required columns, one row per interval, residual consistent with its parts
    let (header, rows) = read_csv(&dir.join("a/energy.csv")).unwrap();
    for c in [
        "t", "E_K", "E_P", "E_C", "E_I", "dE_DB", "dE_wall", "residual",
    ] {
        assert!(header.iter().any(|h| h == c), "missing column {c}");
    }
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("a/summary.json")).unwrap())
            .unwrap();
    for k in [
        "E_M0",
        "particles",
        "steps",
        "wall_seconds",
        "max_abs_residual",
    ] {
        assert!(summary.get(k).is_some(), "summary lacks {k}");
    }
    let e_m0 = summary["E_M0"].as_f64().unwrap();
    assert_eq!(summary["particles"].as_u64(), Some(400));
    let t_lin = sph_energy::analytic::t_lin(1.0, 2.0 * std::f64::consts::PI, 1.0);
    assert_eq!(rows.len(), 5); // 0.04 T_lin at 100 rows per T_lin: t = 0, 0.01, ..., 0.04
    assert!((rows[4][col("t")] - 0.04 * t_lin).abs() < 1e-12);
    for r in &rows {
        let res =
            (r[col("E_K")] + r[col("E_P")] + r[col("E_C")] - r[col("dE_DB")] - r[col("dE_wall")])
                / e_m0
                - 1.0;
        assert!((res - r[col("residual")]).abs() < 1e-12);
        assert!(r[col("dE_DB")] <= 0.0);
    }
    assert_eq!(rows[0][col("E_K")], e_m0);

    // snapshots: the .pvd lists them; the first one holds the initial lattice and fields
    let pvd = std::fs::read_to_string(dir.join("a/snapshots.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3);
    let arrays = read_vtu(&dir.join("a/snapshots/snap_000000.vtu"));
    let names: Vec<&str> = arrays.iter().map(|(n, _, _)| n.as_str()).collect();
    for n in [
        "velocity",
        "pressure",
        "density",
        "internal_energy",
        "id",
        "Points",
        "connectivity",
        "offsets",
        "types",
    ] {
        assert!(names.contains(&n), "VTU lacks {n}: {names:?}");
    }
    let case = Case::from_file(&case_file).unwrap();
    let setup = case.build().unwrap();
    let pts = f64s(&arrays.iter().find(|a| a.0 == "Points").unwrap().2);
    let vel = f64s(&arrays.iter().find(|a| a.0 == "velocity").unwrap().2);
    assert_eq!(pts.len(), 3 * 400);
    for i in 0..400 {
        assert_eq!(pts[3 * i], setup.state.pos[i][0]);
        assert_eq!(pts[3 * i + 1], setup.state.pos[i][1]);
        assert_eq!(vel[3 * i + 1], setup.state.vel[i][1]);
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// `sph-energy analytic` writes the documented columns; the two methods agree through the CLI;
/// a standing-wave run writes `reference.csv` on its energy grid.
#[test]
fn analytic_cli_and_reference_csv() {
    let dir = tmp("analytic");
    let mut out = Vec::new();
    for method in ["laplace", "chebyshev"] {
        let f = dir.join(format!("{method}.csv"));
        let o = bin()
            .args([
                "analytic",
                "--re",
                "250",
                "--init",
                "irrotational",
                "--t-end",
                "0.5",
            ])
            .args(["--samples-per-period", "20", "--method", method, "--out"])
            .arg(&f)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (h, rows) = read_csv(&f).unwrap();
        assert_eq!(h, ["t", "E_K", "E_P", "E_M", "dE_omega", "dE_FS"]);
        assert_eq!(rows.len(), 11);
        for r in &rows {
            assert!(
                (r[3] - 1.0 - r[4] - r[5]).abs() < 1e-6,
                "E_M = 1 + dE_omega + dE_FS"
            );
        }
        out.push(rows);
    }
    for (a, b) in out[0].iter().zip(&out[1]) {
        for c in 0..6 {
            assert!(
                (a[c] - b[c]).abs() < 1e-6,
                "column {c}: {} vs {}",
                a[c],
                b[c]
            );
        }
    }
    let bad = bin()
        .args(["analytic", "--re", "-3", "--out"])
        .arg(dir.join("x.csv"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--re"));

    let run_dir = dir.join("run");
    let o = bin()
        .args([
            "standing-wave",
            "--re",
            "250",
            "--eps",
            "0.1",
            "--resolution",
            "20",
        ])
        .args(["--t-end", "0.05", "--no-snapshots", "--out"])
        .arg(&run_dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    let (_, energy) = read_csv(&run_dir.join("energy.csv")).unwrap();
    let (h, reference) = read_csv(&run_dir.join("reference.csv")).unwrap();
    assert_eq!(h[0], "t");
    assert_eq!(energy.len(), reference.len());
    for (e, r) in energy.iter().zip(&reference) {
        assert!((e[0] - r[0]).abs() < 1e-12);
    }
    assert_eq!(reference[0][1], 1.0);
    let _ = std::fs::remove_dir_all(dir);
}

/// `bench --json` carries the keys the speed issue names, and `--scaling` runs the same steps on
/// one and two threads and finds bitwise the same state (the scheme's sums do not depend on the
/// thread count), as do the same one-thread steps run at once on both threads (the workload's
/// reference), with the pair count consistent with the reported rate.
#[test]
fn bench_json_and_scaling_rounds_give_the_same_state_on_one_and_two_threads() {
    let out = bin()
        .args([
            "--threads",
            "2",
            "bench",
            "--resolution",
            "20",
            "--steps",
            "2",
        ])
        .args(["--scaling", "3", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "particles",
        "mean_neighbours",
        "rhs_evaluations",
        "wall_seconds",
        "pair_interactions_per_second",
        "particle_steps_per_second",
        "threads",
    ] {
        assert!(v[k].is_number(), "key {k} in {v}");
    }
    assert_eq!(v["particles"], 400);
    assert_eq!(v["rhs_evaluations"], 8);
    assert_eq!(v["threads"], 2);
    // ≈ 90 neighbours at h/Δx = 2.8 with 20 particles per wavelength (the wall rows have fewer)
    let nb = v["mean_neighbours"].as_f64().unwrap();
    assert!((80.0..100.0).contains(&nb), "{nb}");
    let s = &v["scaling"];
    assert_eq!(s["bitwise_equal"], true);
    // and not only by the binary's own word: a run on one thread, in another process, ends in
    // the same state
    let one = bin()
        .args([
            "--threads",
            "1",
            "bench",
            "--resolution",
            "20",
            "--steps",
            "2",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(one.status.success());
    let one: serde_json::Value = serde_json::from_slice(&one.stdout).unwrap();
    let digest = v["state_digest"].as_str().unwrap();
    assert_eq!(digest.len(), 16);
    assert_eq!(one["state_digest"].as_str().unwrap(), digest);
    assert_eq!(s["rounds"], 3);
    let effs = s["efficiencies"].as_array().unwrap();
    assert_eq!(effs.len(), 3);
    let (t1, t2) = (
        s["one_thread_wall_seconds"].as_array().unwrap(),
        s["threads_wall_seconds"].as_array().unwrap(),
    );
    for r in 0..3 {
        let (a, b) = (t1[r].as_f64().unwrap(), t2[r].as_f64().unwrap());
        assert!(a > 0.0 && b > 0.0);
        assert!((effs[r].as_f64().unwrap() - a / (2.0 * b)).abs() < 1e-12);
    }
    // the machine's own two-thread efficiency beside each round: a ratio of positive times (no
    // bound asserted: a shared machine gives anything from ≈ 0.5 to ≈ 1)
    let machine = s["machine_efficiencies"].as_array().unwrap();
    assert_eq!(machine.len(), 3);
    assert!(machine.iter().all(|m| m.as_f64().unwrap() > 0.0));
    let rel = s["relative_efficiency_median"].as_f64().unwrap();
    assert!(rel.is_finite() && rel > 0.0);
    // the workload's reference: the one-thread steps on both threads at once, each on its own
    // copy (its states are checked too: `bitwise_equal` above); efficiency = t1 / t_co-run
    let (tco, work) = (
        s["co_run_wall_seconds"].as_array().unwrap(),
        s["workload_efficiencies"].as_array().unwrap(),
    );
    assert_eq!((tco.len(), work.len()), (3, 3));
    for r in 0..3 {
        let (a, c) = (t1[r].as_f64().unwrap(), tco[r].as_f64().unwrap());
        assert!(c > 0.0);
        assert!((work[r].as_f64().unwrap() - a / c).abs() < 1e-12);
    }
    let bad = bin()
        .args([
            "bench",
            "--resolution",
            "20",
            "--steps",
            "1",
            "--scaling",
            "0",
        ])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--scaling"));
}

/// Hardening item 15: a closed standard output or error (`sph-energy … | head`) does not stop
/// the run: it finishes with status 0, and its files are byte for byte those of the same run
/// with its output read (summary.json but for its wall-clock figures).
#[test]
fn a_closed_pipe_does_not_stop_the_run() {
    let root = std::env::temp_dir().join(format!("sph-energy-pipe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let args = [
        "--threads",
        "1",
        "standing-wave",
        "--re",
        "125",
        "--eps",
        "0.1",
        "--resolution",
        "20",
        "--t-end",
        "0.3",
        "--out",
    ];
    let mut child = bin()
        .args(args)
        .arg(root.join("closed"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?}");
    let o = bin().args(args).arg(root.join("read")).output().unwrap();
    assert!(o.status.success());
    let files = |d: &str| -> Vec<(String, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![root.join(d)];
        while let Some(p) = stack.pop() {
            for e in std::fs::read_dir(&p).unwrap() {
                let e = e.unwrap().path();
                if e.is_dir() {
                    stack.push(e);
                } else if e.file_name().unwrap() != ".sph-energy.lock" {
                    let name = e.strip_prefix(root.join(d)).unwrap().display().to_string();
                    out.push((name, std::fs::read(&e).unwrap()));
                }
            }
        }
        out.sort();
        out
    };
    let (closed, read) = (files("closed"), files("read"));
    assert_eq!(
        closed.iter().map(|f| &f.0).collect::<Vec<_>>(),
        read.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, a), (_, b)) in closed.iter().zip(&read) {
        if name == "summary.json" {
            let strip = |v: &[u8]| {
                let mut j: serde_json::Value = serde_json::from_slice(v).unwrap();
                for k in [
                    "wall_seconds",
                    "particle_steps_per_second",
                    "pair_interactions_per_second",
                ] {
                    j.as_object_mut().unwrap().remove(k);
                }
                j
            };
            assert_eq!(strip(a), strip(b));
        } else {
            assert!(a == b, "{name} differs");
        }
    }
    let _ = std::fs::remove_dir_all(root);
}

/// Hardening item 19: counts are written as integers and zeros without a sign, and columns.csv
/// gives the unit and meaning of every column of energy.csv and reference.csv.
#[test]
fn csv_files_are_plain_and_explained() {
    let dir = std::env::temp_dir().join(format!("sph-energy-csv-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = bin()
        .args([
            "standing-wave",
            "--re",
            "125",
            "--eps",
            "0.1",
            "--resolution",
            "20",
            "--t-end",
            "0.2",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    let (header, _) = read_csv(&dir.join("energy.csv")).unwrap();
    let text = std::fs::read_to_string(dir.join("energy.csv")).unwrap();
    assert!(!text.contains("-0e0"), "a signed zero");
    let n = header.iter().position(|h| h == "n_surface").unwrap();
    for line in text.lines().skip(1) {
        let cell = line.split(',').nth(n).unwrap();
        assert!(cell.parse::<u64>().is_ok(), "n_surface = {cell}");
    }
    let columns = std::fs::read_to_string(dir.join("columns.csv")).unwrap();
    for h in &header {
        assert!(
            columns
                .lines()
                .any(|l| l.starts_with(&format!("energy.csv,{h},"))),
            "{h} not in columns.csv"
        );
    }
    assert!(columns.contains("reference.csv,E_K,E_M0,\"E_M0\","));
    // the standing wave is nondimensional (H = g = ρ0 = 1); the residual's terms are all named
    assert!(columns.contains("energy.csv,E_K,energy,\"energy per span (case units)\","));
    let residual = columns
        .lines()
        .find(|l| l.starts_with("energy.csv,residual,"))
        .unwrap();
    for term in ["dE_delta", "dE_ext", "E_M0", "energy_scale"] {
        assert!(residual.contains(term), "{residual}");
    }
    // a case of water on the Earth in SI units gets SI units; g = 1 does not
    let si = Case::from_toml(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/still_tank.toml"),
        )
        .unwrap()
        .replacen("gravity = [0.0, -1.0]", "gravity = [0.0, -9.81]", 1)
        .replacen("rho0 = 1.0", "rho0 = 1000.0", 1)
        .replacen("c0 = 10.0", "c0 = 40.0", 1),
    )
    .unwrap();
    assert!(si.is_si());
    assert!(
        !Case::from_file(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/still_tank.toml")
        )
        .unwrap()
        .is_si()
    );
    let si_columns = sph_energy::records::columns_csv(true);
    assert!(si_columns.contains("energy.csv,E_K,energy,\"J/m\","));
    assert!(si_columns.contains("energy.csv,P_DB,power,\"W/m\","));
    let _ = std::fs::remove_dir_all(dir);
}
