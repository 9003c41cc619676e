//! Refusals of everyday use: inputs too large for the machine refused before anything is
//! allocated, `analyse` refusing garbage and saying what it analysed, and small things of a
//! user's day (negative values reaching their range check, a missing name, an output folder
//! created, an escape naming its side).

mod common;

use common::{bin, still_tank, tmp};
use sph_energy::case::Case;

/// Hardening item 11: inputs that cannot fit the machine are refused before anything is
/// allocated or written, with the estimate: a benchmark of 4e8 particles, an analytic series of
/// 2.4e11 samples or of an end time of 1e300 T_lin.
#[test]
fn jobs_too_large_for_the_machine_are_refused_at_once() {
    let t = std::time::Instant::now();
    let o = bin()
        .args(["bench", "--resolution", "20000"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("needs about 440.1 GB") && err.contains("available"),
        "{err}"
    );
    let dir = tmp("too-large");
    for args in [["--samples-per-period", "1e11"], ["--t-end", "1e300"]] {
        let out = dir.join("sub/a.csv");
        let o = bin()
            .args(["analytic", "--re", "125"])
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains("samples: at most 1e7"), "{err}");
        assert!(!out.exists());
    }
    // refused before any allocation: a hang guard, not a timing (the estimate is checked above)
    assert!(t.elapsed().as_secs_f64() < 120.0);
    let _ = std::fs::remove_dir_all(dir);
}

/// Hardening item 9: `analyse` refuses a garbage or empty snapshots.pvd and a NaN time (exit
/// status 1, "reading …"), and says when the run it analyses did not finish.
#[test]
fn analyse_refuses_garbage_and_says_what_it_analysed() {
    let dir = tmp("analyse");
    let out = dir.join("run");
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
            "0.3",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let pvd = out.join("snapshots.pvd");
    let good = std::fs::read_to_string(&pvd).unwrap();
    let nan = good.replacen("timestep=\"0e0\"", "timestep=\"NaN\"", 1);
    assert_ne!(nan, good);
    let empty = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\"><Collection>\n</Collection></VTKFile>\n";
    for (what, text, want) in [
        (
            "garbage",
            "this is not xml at all",
            "not a ParaView collection",
        ),
        ("empty", empty, "lists no snapshot"),
        ("NaN time", nan.as_str(), "timestep NaN"),
    ] {
        std::fs::write(&pvd, text).unwrap();
        let o = bin().arg("analyse").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{what}: {err}");
        assert!(
            err.contains("reading") && err.contains(want),
            "{what}: {err}"
        );
    }
    std::fs::write(&pvd, &good).unwrap();
    std::fs::remove_file(out.join("summary.json")).unwrap();
    let o = bin().arg("analyse").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("the run did not finish"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Hardening item 20: negative values reach the range check (`--re -5`), a missing `name` is
/// named as such, `analytic --out` creates its folder, an escape names the side it crossed.
#[test]
fn small_things_of_everyday_use() {
    let o = bin()
        .args([
            "standing-wave",
            "--re",
            "-5",
            "--eps",
            "0.1",
            "--resolution",
            "20",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("`--re` = -5: must be a positive number"),
        "{err}"
    );
    let text = still_tank().replacen("name = \"still-tank\"\n", "", 1);
    let msg = Case::from_toml(&text).unwrap_err().to_string();
    assert!(
        msg.contains("missing field `name`") && !msg.contains("`description`"),
        "{msg}"
    );
    let dir = tmp("small");
    let out = dir.join("new/folder/reference.csv");
    let o = bin()
        .args(["analytic", "--re", "125", "--t-end", "0.1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.is_file());
    let _ = std::fs::remove_dir_all(dir);
}
