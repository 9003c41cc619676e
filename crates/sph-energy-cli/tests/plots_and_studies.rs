//! Through the binary: `plot` of any run (images not blank, to scale), a `sweep --case … --vary`
//! study and its report, and `sweep --jobs` reproducing the runs made one after the other.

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

/// Hardening item 16: any run can be plotted (a case that is not the standing wave, at the end
/// of the run with --plots): the energy budget, its residuals, the decomposition and particle
/// pictures at the snapshot times, each as PNG and SVG.
#[test]
fn any_run_is_plotted() {
    let dir = std::env::temp_dir().join(format!("sph-energy-plots-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/poiseuille.toml");
    let o = bin()
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&dir)
        .arg("--plots")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plots = dir.join("plots");
    for f in [
        "energy",
        "residual",
        "losses",
        "decomposition",
        "vorticity_000",
    ] {
        for ext in ["png", "svg"] {
            assert!(plots.join(format!("{f}.{ext}")).is_file(), "{f}.{ext}");
        }
    }
    // the curves are drawn in the data panel (left of the legend), in distinct colours: at
    // least four of the budget's six show (the zero ones lie under one another)
    let (w, h, px) = pixels(&plots.join("energy.png"));
    let palette: [[u8; 3]; 6] = [
        [31, 119, 180],
        [214, 39, 40],
        [44, 160, 44],
        [148, 103, 189],
        [255, 127, 14],
        [23, 190, 207],
    ];
    let shown = palette
        .iter()
        .filter(|c| {
            (0..h)
                .flat_map(|y| (0..w - 330).map(move |x| (x, y)))
                .filter(|&(x, y)| {
                    let k = 3 * (y * w + x) as usize;
                    px[k..k + 3] == c[..]
                })
                .count()
                > 200
        })
        .count();
    assert!(shown >= 4, "{shown} curves drawn");
    // the particle picture has particles coloured off the grey background and white
    let (w, h, px) = pixels(&plots.join("vorticity_000.png"));
    let coloured = px
        .chunks(3)
        .filter(|c| c[0] != c[1] || c[1] != c[2])
        .count();
    assert!(
        coloured as f64 > 0.02 * (w * h) as f64,
        "{coloured} coloured pixels"
    );
    // without the decomposition the pictures show the speed; a gauge gets its plot
    let plain = dir.join("plain");
    let gauged = dir.join("gauged.toml");
    let text = std::fs::read_to_string(&case).unwrap();
    std::fs::write(
        &gauged,
        format!("{text}\n[[probes]]\nname = \"mid\"\nat = [0.5, 0.5]\n"),
    )
    .unwrap();
    let o = bin()
        .arg("run")
        .arg(&gauged)
        .args(["--no-decomposition", "--out"])
        .arg(&plain)
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = bin().arg("plot").arg(&plain).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(plain.join("plots/speed_000.png").is_file());
    assert!(plain.join("plots/gauges.png").is_file());
    assert!(!plain.join("plots/decomposition.png").exists());
    let _ = std::fs::remove_dir_all(dir);
}

/// A study of any case: `sweep --case FILE --vary KEY=…` runs the forced sway at two drive
/// periods (each with its own end time), `report` tabulates each run's c_eq as its summary.json
/// gives it and draws the response; a run already done is skipped, another study into the same
/// directory is refused, and a key that is not a number of the case is named.
#[test]
fn a_study_of_any_case_runs_and_reports() {
    let d = tmp("study");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/sloshing_forced_sway.toml");
    let text = std::fs::read_to_string(&case)
        .unwrap()
        .replacen("dx = 0.01", "dx = 0.1", 1)
        .replacen("ramp = 8.2256", "ramp = 0.0", 1);
    let file = d.join("sway.toml");
    std::fs::write(&file, text).unwrap();
    let study = |extra: &[&str]| {
        bin()
            .args(["sweep", "--case"])
            .arg(&file)
            .args([
                "--vary",
                "tank.surge.period=3.7,4.5",
                "--vary",
                "time.t_end=7.4,9.0",
            ])
            .args(extra)
            .arg("--out")
            .arg(d.join("s"))
            .output()
            .unwrap()
    };
    let o = study(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in ["period=3.7", "period=4.5"] {
        assert!(
            d.join("s").join(name).join("summary.json").is_file(),
            "{name}"
        );
    }
    let again = study(&[]);
    assert!(String::from_utf8_lossy(&again.stderr).contains("completed, skipped"));
    let o = bin().arg("report").arg(d.join("s")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (head, rows) = read_csv(&d.join("s/report/response.csv")).unwrap();
    assert_eq!(rows.len(), 2);
    let c = head.iter().position(|h| h == "c_eq").unwrap();
    for (row, name) in rows.iter().zip(["period=3.7", "period=4.5"]) {
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join("s").join(name).join("summary.json")).unwrap(),
        )
        .unwrap();
        let c_eq = s["tank"]["last_cycle"]["c_eq"].as_f64().unwrap();
        assert!(
            (row[c] / c_eq - 1.0).abs() < 1e-5,
            "{name}: {} vs {c_eq}",
            row[c]
        );
    }
    for f in [
        "c_eq.png",
        "force.png",
        "budget.png",
        "report.md",
        "response.md",
    ] {
        assert!(d.join("s/report").join(f).is_file(), "{f}");
    }
    // another study into the same directory, a key that is no number of the case
    let other = bin()
        .args(["sweep", "--case"])
        .arg(&file)
        .args(["--vary", "tank.surge.period=5.0", "--out"])
        .arg(d.join("s"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&other.stderr).contains("records another study"));
    let bad = bin()
        .args(["sweep", "--case"])
        .arg(&file)
        .args(["--vary", "name=1,2", "--out"])
        .arg(d.join("bad"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("`name` is not a number"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(d);
}

/// The RGB pixels of a PNG: (width, height, bytes).
fn pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// `sweep --jobs 2` (two runs at once, one thread each, the longest first) writes, run by run,
/// byte for byte the energy series and summaries of the same matrix run one after the other on
/// one thread; more jobs than threads is refused before anything is written.
#[test]
fn sweep_jobs_reproduce_the_runs_one_after_the_other() {
    let d = tmp("sweep-jobs");
    let sweep = |threads: &str, jobs: &str, out: &str| {
        let o = bin()
            .args(["--threads", threads, "sweep", "--resolution", "20"])
            .args(["--re", "125,1000", "--eps", "0.1,0.4", "--t-end", "0.15"])
            .args(["--jobs", jobs, "--out"])
            .arg(d.join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    sweep("1", "1", "one");
    let log = sweep("2", "2", "two");
    // every progress line of runs going on at once names its run
    assert!(
        log.lines()
            .filter(|l| l.contains(" t = "))
            .all(|l| l.contains("Re = ")),
        "{log}"
    );
    let mut compared = 0;
    for e in std::fs::read_dir(d.join("one")).unwrap() {
        let name = e.unwrap().file_name();
        if !name.to_string_lossy().starts_with("Re") {
            continue;
        }
        for f in ["energy.csv", "columns.csv"] {
            let a = std::fs::read(d.join("one").join(&name).join(f)).unwrap();
            let b = std::fs::read(d.join("two").join(&name).join(f)).unwrap();
            assert!(a == b, "{name:?}/{f} differs between --jobs 1 and --jobs 2");
            compared += 1;
        }
    }
    assert_eq!(compared, 8);
    let o = bin()
        .args([
            "--threads",
            "2",
            "sweep",
            "--resolution",
            "20",
            "--jobs",
            "3",
        ])
        .arg("--out")
        .arg(d.join("three"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--jobs 3"));
    assert!(!d.join("three").exists());
    let _ = std::fs::remove_dir_all(&d);
}
