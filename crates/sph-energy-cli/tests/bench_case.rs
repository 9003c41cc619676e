//! `sph-energy bench --case`: the benchmark of any case file, and its split of a step into the
//! passes of the right-hand side.

mod common;
use common::bin;

/// `bench --case FILE` times that case: a rolling tank with dummy walls and δ-SPH ends its timed
/// steps in the state the library's own RK4 steps reach from the case (bitwise), and its passes'
/// times are each positive where the case has the pass, and add up to no more than the steps.
#[test]
fn bench_case_times_the_case_and_splits_the_step_into_its_passes() {
    let path = format!(
        "{}/../../cases/sloshing_forced_roll.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let out = bin()
        .args([
            "--threads",
            "1",
            "bench",
            "--case",
            &path,
            "--steps",
            "2",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let case = sph_energy::case::Case::from_file(std::path::Path::new(&path)).unwrap();
    assert_eq!(v["case"], case.name.as_str());
    let setup = case.build().unwrap();
    let (mut s, mut ws) = (
        setup.state.clone(),
        sph_energy::scheme::Workspace::default(),
    );
    let mut rk = sph_energy::integrator::Rk4::new(false);
    for _ in 0..4 {
        rk.step(
            &setup.scheme,
            &mut ws,
            &mut s,
            &setup.control,
            f64::INFINITY,
        )
        .unwrap();
    }
    assert_eq!(v["state_digest"].as_str().unwrap(), s.digest());
    let p = &v["passes"];
    let wall = v["wall_seconds"].as_f64().unwrap();
    let mut sum = 0.0;
    for k in ["neighbours", "walls", "delta", "pairs", "rates", "frame"] {
        let t = p["seconds"][k].as_f64().unwrap();
        assert!(t > 0.0, "pass {k}: {p}");
        sum += t;
    }
    assert!(sum <= wall, "{sum} of {wall}");
    let shares: f64 = [
        "neighbours",
        "walls",
        "delta",
        "pairs",
        "rates",
        "frame",
        "other",
    ]
    .iter()
    .map(|k| p[format!("{k}_share")].as_f64().unwrap())
    .sum();
    assert!((shares - 1.0).abs() < 1e-9, "{shares}");
}
