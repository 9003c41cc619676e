//! `mpirun -np 2 sph-energy run CASE.toml` (the `mpi` feature, with the system's MPI launcher):
//! a 3D case, a 2D dam break and a 2D tank on a sway rig on 2 MPI ranks write the files one
//! process writes, byte for byte; a command that does not go over the ranks is refused on every rank, naming what does.
#![cfg(feature = "mpi")]

mod common;

use common::{bin, succeeds, tmp};

/// `mpirun -np 2` of the binary, as root where the tests run as root (Open MPI asks for both
/// variables; MPICH ignores them).
fn mpirun() -> std::process::Command {
    let mut c = std::process::Command::new("mpirun");
    c.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .args(["-np", "2"])
        .arg(env!("CARGO_BIN_EXE_sph-energy"))
        .args(["--threads", "1"]);
    c
}

#[test]
fn a_3d_case_on_two_mpi_ranks_writes_one_process_s_files() {
    let d = tmp("mpi-3d");
    let one = d.join("one");
    succeeds(
        bin()
            .args(["spheric2", "--per-column", "4", "--t-end", "0.04"])
            .args(["--snapshot-interval", "0.02", "--out"])
            .arg(&one),
    );
    // the case spheric2 ran, run from its case file on one process and on two ranks
    let case = one.join("case.toml");
    let (a, b) = (d.join("a"), d.join("b"));
    succeeds(bin().arg("run").arg(&case).arg("--out").arg(&a));
    let st = succeeds(mpirun().arg("run").arg(&case).arg("--out").arg(&b));
    let out = String::from_utf8_lossy(&st.stdout);
    assert!(out.contains("on 2 ranks"), "{out}");
    for f in [
        "case.toml",
        "energy.csv",
        "gauges.csv",
        "snapshots.pvd",
        "snapshots/walls.vtu",
        "snapshots/00000.vtu",
        "snapshots/00001.vtu",
        "snapshots/00002.vtu",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["ranks"]["ranks"], 2);
    // a 2D dam break and the sway-rig damper (its structure driven by the load summed over
    // the ranks) on 2 ranks: the files of `run --plain` on one process
    let cases = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
    for (name, edits, files) in [
        (
            "dam_break",
            [("dx = 0.025", "dx = 0.05"), ("t_end = 7.0", "t_end = 0.6")],
            &["probes.csv", "snapshots.pvd", "snapshots/snap_000002.vtu"][..],
        ),
        (
            "tld_sway",
            [("dx = 0.01", "dx = 0.025"), ("t_end = 37.0", "t_end = 1.0")],
            &[][..],
        ),
    ] {
        let mut text = std::fs::read_to_string(cases.join(format!("{name}.toml"))).unwrap();
        for (from, to) in edits {
            assert!(text.contains(from), "{name}: {from}");
            text = text.replace(from, to);
        }
        let c = d.join(format!("{name}.toml"));
        std::fs::write(&c, text).unwrap();
        let (p, q) = (
            d.join(format!("{name}-plain")),
            d.join(format!("{name}-ranks")),
        );
        succeeds(bin().arg("run").arg(&c).arg("--plain").arg("--out").arg(&p));
        succeeds(mpirun().arg("run").arg(&c).arg("--out").arg(&q));
        for f in ["case.toml", "energy.csv", "columns.csv"]
            .iter()
            .chain(files)
        {
            assert_eq!(
                std::fs::read(p.join(f)).unwrap(),
                std::fs::read(q.join(f)).unwrap(),
                "{name}: {f}"
            );
        }
    }
    // a command that does not go over the ranks: refused on every rank
    let st = mpirun().args(["plot"]).arg(&a).output().unwrap();
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        !st.status.success() && err.contains("go over the ranks"),
        "{err}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}
