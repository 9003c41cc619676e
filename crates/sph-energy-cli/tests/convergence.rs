//! Through the binary: `converge` runs a case at several Δx and reports each quantity's observed
//! order and Richardson limit, checked on the Taylor–Green vortex, whose kinetic energy decays
//! as E_K0 exp(−4νk²t) (the incompressible solution; c0 = 10 U keeps the compressible part of
//! E_K near 1e-4 of it).

use std::process::Command;

/// E_K(t) of the Taylor–Green case (U = 1, k = 2π, ν = 0.01, E_K0 = ¼ on the unit square).
fn e_k_exact(t: f64) -> f64 {
    let k = 2.0 * std::f64::consts::PI;
    0.25 * (-4.0 * 0.01 * k * k * t).exp()
}

/// Both studies' E_K converges at about second order (1.94 at h/Δx = 2.8, 1.87 at 4, measured)
/// to a limit within 1.1 % of the exact decay; the limit at h/Δx = 4 is closer (−0.24 % against
/// −1.0 %): at a fixed ratio the limit keeps the ratio's discretisation error, which the report
/// says. The residual vanishes with Δx.
#[test]
fn converge_finds_the_order_and_limit_of_the_taylor_green_decay() {
    let dir = std::env::temp_dir().join(format!("sph-energy-converge-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let case = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/taylor_green.toml"),
    )
    .unwrap()
    .replace("t_end = 1.0", "t_end = 0.2");
    let file = dir.join("tg.toml");
    std::fs::write(&file, case).unwrap();
    let out = dir.join("conv");
    let o = Command::new(env!("CARGO_BIN_EXE_sph-energy"))
        .args(["converge", "--case"])
        .arg(&file)
        .args(["--dx", "0.04,0.02,0.01", "--h-over-dx", "2.8,4", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let exact = e_k_exact(0.2);
    let mut errors = Vec::new();
    for ratio in ["2.8", "4"] {
        let report = out.join(format!("h_over_dx={ratio}/report"));
        let md = std::fs::read_to_string(report.join("report.md")).unwrap();
        assert!(md.contains("## Convergence with Δx") && md.contains("Quinlan"));
        // the quoted names and the verdict words are text: read the file as lines
        let text = std::fs::read_to_string(report.join("convergence.csv")).unwrap();
        assert!(text.starts_with("quantity,dx=0.04,dx=0.02,dx=0.01,order,"));
        let row = |name: &str| -> Vec<String> {
            let line = text
                .lines()
                .find(|l| l.starts_with(&format!("\"{name}\",")))
                .unwrap_or_else(|| panic!("{name} in {text}"));
            line.split(',').map(str::to_string).collect()
        };
        let ek = row("E_K");
        let (order, limit): (f64, f64) = (ek[4].parse().unwrap(), ek[5].parse().unwrap());
        assert!((1.5..2.5).contains(&order), "order {order}");
        assert_eq!(ek[7], "converged");
        let err = (limit - exact) / exact;
        assert!(err.abs() < 0.011, "h/dx {ratio}: limit {limit} vs {exact}");
        errors.push(err.abs());
        assert_eq!(row("max abs residual")[7], "vanishing");
        assert_eq!(row("dE_wall")[7], "zero");
    }
    assert!(errors[1] < 0.5 * errors[0], "{errors:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
