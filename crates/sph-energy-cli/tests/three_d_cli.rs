//! The 3D commands through the binary: `spheric2` with checkpoints, `resume` of a 3D run
//! directory, and SIGINT stopping a 3D run with a checkpoint that `resume` finishes.

mod common;

use common::{bin, tmp};
use sph_energy::output::read_csv;

/// `spheric2 --checkpoint-every` writes checkpoint.bin beside a complete run directory, whose
/// case.toml is what ran; `resume` sees a 3D run and refuses it as completed; `plot` draws it.
#[test]
fn spheric2_checkpoints_and_resume_knows_a_3d_run() {
    let d = tmp("spheric2-cli");
    let out = d.join("run");
    let st = bin()
        .args(["spheric2", "--per-column", "4", "--t-end", "0.03"])
        .args(["--checkpoint-every", "0.01", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    for f in ["checkpoint.bin", "case.toml", "summary.json", "energy.csv"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let case = std::fs::read_to_string(out.join("case.toml")).unwrap();
    assert!(case.contains("t_end = 0.03"), "{case}");
    let (_, rows) = read_csv(&out.join("energy.csv")).unwrap();
    assert_eq!(rows.last().unwrap()[0], 0.03);
    let r = bin().arg("resume").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        !r.status.success() && err.contains("completed run"),
        "{err}"
    );
    // `analyse` of the 3D run writes its decomposition.csv, a row a snapshot (the last state too)
    let a = bin().arg("analyse").arg(&out).output().unwrap();
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let (head, dec) = read_csv(&out.join("decomposition.csv")).unwrap();
    assert_eq!(head[3], "P_FS");
    assert_eq!(dec.len(), 2, "snapshots at 0 and at the end, 0.03");
    // `plot` draws the 3D run: the budget, residuals, decomposition, heights and pressures, and
    // side and plan pictures of the particles
    let p = bin()
        .args(["plot", "--gauge-filter", "0.01"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
    for f in [
        "energy",
        "residual",
        "decomposition",
        "heights",
        "pressures",
        "side_000",
        "plan_000",
        "side_001",
    ] {
        let png = std::fs::read(out.join("plots").join(format!("{f}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000, "{f}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// SIGINT stops a 3D run at the end of a step with a checkpoint (exit 130), and `resume`
/// finishes it with the rows of a run that went through.
#[cfg(unix)]
#[test]
fn sigint_stops_a_3d_run_that_resume_finishes() {
    let d = tmp("spheric2-sigint");
    let (whole, parts) = (d.join("whole"), d.join("parts"));
    let args = ["spheric2", "--per-column", "6", "--t-end", "0.3"];
    let st = bin().args(args).arg("--out").arg(&whole).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let child = bin()
        .args(args)
        .arg("--out")
        .arg(&parts)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // interrupt once the run has written its first energy row
    let energy = parts.join("energy.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&energy).map_or(0, |s| s.lines().count()) < 3
        && t0.elapsed().as_secs() < 120
    {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        // the run ended before the signal came: nothing to resume (a slow start of the test)
        eprintln!("the run finished before SIGINT");
    } else {
        assert_eq!(out.status.code(), Some(130), "{err}");
        assert!(parts.join("checkpoint.bin").is_file());
        let r = bin().arg("resume").arg(&parts).output().unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    for f in ["energy.csv", "gauges.csv", "snapshots.pvd"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(parts.join(f)).unwrap(),
            "{f}"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}
