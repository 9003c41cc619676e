//! 3D runs from a case file and from the `spheric2` command: the run directory, the case file
//! against the command, and bad case files refused by field.

/// `spheric2`'s run directory: every file written, energy.csv's rows as long as its header, the
/// front running from the column towards the box, a snapshot with 3D points, and the closure
/// within 2e-3 of the energy exchanged.
#[test]
fn a_spheric2_run_writes_its_run_directory() {
    use sph_energy::apps::spheric2::Spheric2;
    use sph_energy::output::{read_csv, read_pvd, read_vtu};
    use sph_energy::run::three_d::{Options3d, Run3d, run_3d};
    let dir = std::env::temp_dir().join(format!("sph-energy-spheric2-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("run");
    let case = Spheric2 {
        per_column: 5,
        ..Spheric2::default()
    };
    let spec = Run3d {
        t_end: 0.2,
        snapshot_interval: 0.1,
        ..Run3d::default()
    };
    let mut lines = 0;
    let opts = Options3d::default();
    let s = run_3d(&case.case(), &spec, &out, &opts, &mut |_| lines += 1).unwrap();
    assert!(lines >= 1 && s.steps > 0 && s.pairs > 0);
    for f in [
        "case.toml",
        "energy.csv",
        "gauges.csv",
        "snapshots.pvd",
        "snapshots/walls.vtu",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let (head, rows) = read_csv(&out.join("energy.csv")).unwrap();
    assert!(rows.iter().all(|r| r.len() == head.len()));
    assert_eq!(rows.last().unwrap()[0], 0.2);
    // at t = 0 the free surface is the column's top and its open face, 1.228 + 0.55 m²: the
    // surface integral's elements add up to 0.864 of it at 5 particles over the column (0.944,
    // 0.965 at 10, 15: first order, the edges' elements)
    let area = head.iter().position(|c| c == "FS_area").unwrap();
    let a0 = rows[0][area] / (1.228 + 0.55);
    assert!(a0 > 0.83 && a0 < 0.9, "{a0}");
    let (gh, g) = read_csv(&out.join("gauges.csv")).unwrap();
    assert!(g.iter().all(|r| r.len() == gh.len()));
    let front = gh.iter().position(|c| c == "front_x").unwrap();
    let (f0, f1) = (g[0][front], g.last().unwrap()[front]);
    // the front has left the column, and not faster than Ritter's 2√(gD) (an upper bound)
    let ritter = 2.0 * (9.81f64 * 0.55).sqrt() * 0.2;
    assert!(
        f0 > 1.99 && f1 < f0 - 0.1 && f0 - f1 < ritter,
        "front {f0} → {f1}"
    );
    let snaps = read_pvd(&out.join("snapshots.pvd")).unwrap();
    assert_eq!(snaps.len(), 3);
    let v = read_vtu(&out.join(&snaps[2].1)).unwrap();
    let (comp, pts) = v.get("Points").unwrap();
    assert_eq!(comp, 3);
    assert!(pts.chunks(3).any(|p| p[1] > 0.5), "the points have a y");
    assert!(
        s.max_residual < 2e-3 && s.max_residual_internal < 2e-3,
        "{s:?}"
    );
    // `analyse` recomputes the decomposition from the snapshots: the run's own P_ω, P_FS and
    // area at the snapshot times, to round-off
    let an = sph_energy::analyse::three_d::analyse_3d(&out).unwrap();
    assert_eq!(an.len(), 3);
    for r in &an {
        let row = rows.iter().find(|e| e[0] == r.t).unwrap();
        for (col, v) in [
            ("P_omega", r.p_omega),
            ("P_FS", r.p_fs),
            ("FS_area", r.fs_area),
        ] {
            let c = head.iter().position(|h| h == col).unwrap();
            assert!(
                (v - row[c]).abs() <= 1e-12 * row[c].abs().max(1e-300),
                "{col} at {}: {v} against {}",
                r.t,
                row[c]
            );
        }
        assert!(r.de_db.is_finite() && r.n_surface > 0);
    }
    // a second run into the same directory is refused, naming what is there
    let again = run_3d(&case.case(), &spec, &out, &opts, &mut |_| {});
    assert!(again.unwrap_err().to_string().contains("completed run"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 3D run stopped by an interruption (twice) and resumed, once with a later end time in its
/// case.toml, writes byte for byte the files of the run that went through; a resume of a
/// changed case or of a completed run is refused.
#[test]
fn a_resumed_3d_run_gives_the_same_bits() {
    use sph_energy::apps::spheric2::Spheric2;
    use sph_energy::run::three_d::{Options3d, Run3d, resume_3d, run_3d};
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;
    let dir = std::env::temp_dir().join(format!("sph-energy-resume3d-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let case = Spheric2 {
        per_column: 4,
        ..Spheric2::default()
    }
    .case();
    let spec = |t_end| Run3d {
        t_end,
        energy_interval: 0.01,
        gauge_interval: 0.004,
        snapshot_interval: 0.02,
        ..Run3d::default()
    };
    let (whole, parts) = (dir.join("whole"), dir.join("parts"));
    let quiet = Options3d::default();
    run_3d(&case, &spec(0.06), &whole, &quiet, &mut |_| {}).unwrap();
    let stop = Options3d {
        interrupt: Some(Arc::new(AtomicBool::new(true))),
        ..Options3d::default()
    };
    let e = run_3d(&case, &spec(0.04), &parts, &stop, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("sph-energy resume"), "{e}");
    assert!(resume_3d(&parts, &stop, &mut |_| {}).is_err());
    // the end time raised from 0.04 to 0.06 in case.toml; anything else changed is refused
    let path = parts.join("case.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let changed = text.replace("nu = 0.000001", "nu = 0.000002");
    assert_ne!(changed, text);
    std::fs::write(&path, &changed).unwrap();
    let e = resume_3d(&parts, &quiet, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("more than time.t_end"), "{e}");
    std::fs::write(&path, text.replace("t_end = 0.04", "t_end = 0.06")).unwrap();
    let every = Options3d {
        checkpoint_every: Some(sph_energy::run::CheckpointEvery::Simulated(0.02)),
        ..Options3d::default()
    };
    resume_3d(&parts, &every, &mut |_| {}).unwrap();
    let mut files = vec!["energy.csv".to_string(), "gauges.csv".into()];
    files.push("snapshots.pvd".into());
    for k in 0..4 {
        files.push(format!("snapshots/{k:05}.vtu"));
    }
    for f in &files {
        let (a, b) = (whole.join(f), parts.join(f));
        assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap(), "{f}");
    }
    let e = resume_3d(&parts, &quiet, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("completed run"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// cases/spheric2.toml is the `spheric2` command's run at 20 particles over the column: the same
/// particles, walls and gauges.
#[test]
fn the_3d_case_file_builds_what_the_spheric2_command_runs() {
    use sph_energy::apps::spheric2::Spheric2;
    use sph_energy::case::three_d::{Case3d, is_3d};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/spheric2.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(is_3d(&text));
    assert!(!is_3d(
        &std::fs::read_to_string(path.with_file_name("dam_break.toml")).unwrap()
    ));
    let file = Case3d::from_file(&path).unwrap().build().unwrap();
    let app = Spheric2::default().setup();
    let gap = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
            .fold(0.0, f64::max)
    };
    // (the file's Δx 0.0275 and the command's 0.55/20 differ in the last bit)
    assert!(gap(&file.state.pos, &app.state.pos) < 1e-12);
    for (a, b) in file.state.mass.iter().zip(&app.state.mass) {
        assert!((a / b - 1.0).abs() < 1e-6);
    }
    let (wf, wa) = (file.scheme.walls.unwrap(), app.scheme.walls.unwrap());
    assert!(gap(&wf.pos, &wa.pos) < 1e-12);
    assert_eq!(file.gauges, app.gauges);
    assert!((file.scheme.kernel.h / app.scheme.kernel.h - 1.0).abs() < 1e-12);
    assert_eq!(file.scheme.delta, app.scheme.delta);
}

/// Bad 3D case files are refused, naming the field.
#[test]
fn a_bad_3d_case_names_its_field() {
    use sph_energy::case::three_d::Case3d;
    let good = r#"
name = "t"
[domain]
x = [0.0, 1.0]
y = [0.0, 0.8]
z = [0.0, 1.0]
x_min = "no-slip"
x_max = "no-slip"
y_min = "periodic"
y_max = "periodic"
z_min = "no-slip"
z_max = "open"
[fluid]
rho0 = 1000.0
c0 = 20.0
nu = 1e-6
gravity = [0.0, 0.0, -9.81]
[particles]
dx = 0.05
[[regions]]
x = [0.0, 0.5]
y = [0.0, 0.8]
z = [0.0, 0.4]
[time]
t_end = 1.0
energy_interval = 0.01
snapshot_interval = 0.1
[[probes]]
name = "h"
height = [0.25, 0.25]
"#;
    let s = Case3d::from_toml(good).unwrap().build().unwrap();
    assert_eq!(s.state.len(), 10 * 16 * 8);
    for (change, field) in [
        (
            ("x_max = \"no-slip\"", "x_max = \"periodic\""),
            "domain.x_min",
        ),
        (("c0 = 20.0", "c0 = -1.0"), "fluid.c0"),
        (("x = [0.0, 0.5]", "x = [0.0, 1.5]"), "regions[0]"),
        (
            ("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, -9.81, 0.0]"),
            "fluid.gravity",
        ),
        (
            (
                "height = [0.25, 0.25]",
                "height = [0.25, 0.25]\nat = [0.1, 0.1, 0.1]",
            ),
            "probes[0]",
        ),
        (("dx = 0.05", "dx = 0.05\nh_over_dx = 4.0"), "domain.y"),
        (("dx = 0.05", "dx = 0.05\nspacing = 1.0"), "unknown field"),
    ] {
        let text = good.replace(change.0, change.1);
        assert_ne!(text, good, "{change:?}");
        let err = Case3d::from_toml(&text).and_then(|c| c.build().map(|_| ()));
        let msg = err.expect_err(field).to_string();
        assert!(msg.contains(field), "{field}: {msg}");
    }
}

/// An ASCII STL of the box [lo, hi] (12 outward faces).
fn box_stl(lo: [f64; 3], hi: [f64; 3]) -> String {
    let (v, f) = sph_energy::boundary::mesh::box_mesh(lo, hi);
    let mut s = String::from("solid box\n");
    for t in f {
        s.push_str("facet normal 0 0 0\nouter loop\n");
        for i in t {
            s.push_str(&format!("vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]));
        }
        s.push_str("endloop\nendfacet\n");
    }
    s.push_str("endsolid box\n");
    s
}

/// Water at rest around a cylindrical pile and an STL box standing through its surface stays at
/// rest: the solids' dummy particles hold the hydrostatic pressure (E_K stays below 1e-4 of
/// M g d over 0.3 s from the lattice, measured 6.7e-5; no particle enters a solid), and a
/// wall patch reads its mean hydrostatic pressure ρ g (d − z̄) (1.9 % over on the mean). A mesh that is not
/// closed and a cylinder without a radius are refused by field.
#[test]
fn still_water_around_a_cylinder_and_an_stl_solid_stays_still() {
    use sph_energy::case::three_d::Case3d;
    use sph_energy::output::read_csv;
    use sph_energy::run::three_d::{Options3d, Run3d, run_3d};
    let dir = std::env::temp_dir().join(format!("sph-energy-solids3d-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("block.stl"),
        box_stl([0.26, 0.26, 0.0], [0.36, 0.36, 0.3]),
    )
    .unwrap();
    let text = r#"
name = "solids"
[domain]
x = [0.0, 0.4]
y = [0.0, 0.4]
z = [0.0, 0.4]
x_min = "no-slip"
x_max = "no-slip"
y_min = "no-slip"
y_max = "no-slip"
z_min = "no-slip"
z_max = "open"
[fluid]
rho0 = 1000.0
c0 = 14.0
nu = 1e-6
gravity = [0.0, 0.0, -9.81]
[particles]
dx = 0.02
[[regions]]
x = [0.0, 0.4]
y = [0.0, 0.4]
z = [0.0, 0.2]
[[solids]]
name = "pile"
cylinder = { axis = "z", centre = [0.13, 0.13], radius = 0.05, extent = [0.0, 0.3] }
[[solids]]
name = "block"
stl = "block.stl"
[time]
t_end = 0.3
energy_interval = 0.01
snapshot_interval = 0.3
[delta_sph]
delta = 0.1
[[probes]]
name = "side"
patch = [[0.0, 0.26, 0.02], [0.0, 0.34, 0.12]]
"#;
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    let case = Case3d::from_file(&path).unwrap();
    let setup = case.build().unwrap();
    let w = setup.scheme.walls.as_ref().unwrap();
    assert_eq!(w.solids.len(), 2);
    assert!(setup.state.pos.iter().all(|&p| w.solid_at(p).is_none()));
    let out = dir.join("run");
    let s = run_3d(
        &case,
        &Run3d::from_case(&case, true),
        &out,
        &Options3d::default(),
        &mut |_| {},
    )
    .unwrap();
    let mass: f64 = setup.state.mass.iter().sum();
    let mgd = mass * 9.81 * 0.2;
    let (head, rows) = read_csv(&out.join("energy.csv")).unwrap();
    let ek = head.iter().position(|c| c == "E_K").unwrap();
    let ek_max = rows.iter().map(|r| r[ek]).fold(0.0, f64::max);
    assert!(s.max_residual < 1e-3, "{}", s.max_residual);
    assert!(ek_max < 1e-4 * mgd, "{}", ek_max / mgd);
    // the patch on the side wall, 0.02–0.12 m above the floor: its mean hydrostatic pressure
    let (gh, g) = read_csv(&out.join("gauges.csv")).unwrap();
    let side = gh.iter().position(|c| c == "side").unwrap();
    let expect = 1000.0 * 9.81 * (0.2 - 0.07);
    // (the unpacked start rings acoustically, 4d/c0 = 0.057 s: ±5 % about a mean 2 % high)
    let ratio: Vec<f64> = g.iter().map(|r| r[side] / expect).collect();
    let mean = ratio.iter().sum::<f64>() / ratio.len() as f64;
    assert!((mean - 1.0).abs() < 0.03, "{mean}");
    assert!(ratio.iter().all(|q| (q - 1.0).abs() < 0.06), "{ratio:?}");
    let end = sph_energy::output::read_pvd(&out.join("snapshots.pvd")).unwrap();
    let v = sph_energy::output::read_vtu(&out.join(&end.last().unwrap().1)).unwrap();
    let (_, pts) = v.get("Points").unwrap();
    assert!(
        pts.chunks(3)
            .all(|p| w.solid_at([p[0], p[1], p[2]]).is_none())
    );
    // refused: an open mesh (a face dropped) and a cylinder of no radius, by field
    let stl = box_stl([0.26, 0.26, 0.0], [0.36, 0.36, 0.3]);
    let cut = stl.find("facet").unwrap();
    let second = cut + 1 + stl[cut + 1..].find("facet normal").unwrap();
    std::fs::write(
        dir.join("block.stl"),
        format!("{}{}", &stl[..cut], &stl[second..]),
    )
    .unwrap();
    let e = Case3d::from_file(&path).unwrap_err().to_string();
    assert!(
        e.contains("solids[1].stl") && e.contains("not closed"),
        "{e}"
    );
    std::fs::write(&path, text.replace("radius = 0.05", "radius = 0.0")).unwrap();
    let e = Case3d::from_file(&path).unwrap_err().to_string();
    assert!(e.contains("solids[0].cylinder.radius"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 3D case file's `[packing]` settles the water before t = 0: the settling converges, the
/// run starts from the packed state (its largest E_K over 0.2 s is 0.012 of the lattice
/// start's, asserted below 0.03), and a bad `[packing]` field is refused by name.
#[test]
fn a_packed_3d_start_stays_at_rest() {
    use sph_energy::case::three_d::Case3d;
    use sph_energy::output::read_csv;
    use sph_energy::run::three_d::{Options3d, Run3d, run_3d};
    let text = |packing: &str| {
        format!(
            r#"
name = "packed"
[domain]
x = [0.0, 0.2]
y = [0.0, 0.2]
z = [0.0, 0.3]
x_min = "no-slip"
x_max = "no-slip"
y_min = "no-slip"
y_max = "no-slip"
z_min = "no-slip"
z_max = "open"
[fluid]
rho0 = 1000.0
c0 = 10.0
nu = 1e-6
gravity = [0.0, 0.0, -9.81]
[particles]
dx = 0.025
[[regions]]
x = [0.0, 0.2]
y = [0.0, 0.2]
z = [0.0, 0.1]
[time]
t_end = 0.2
energy_interval = 0.01
snapshot_interval = 0.2
[delta_sph]
delta = 0.1
{packing}
"#
        )
    };
    let dir = std::env::temp_dir().join(format!("sph-energy-packed3d-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut ek_max = Vec::new();
    for (k, packing) in ["", "[packing]\ntolerance = 1e-6"].iter().enumerate() {
        let case = Case3d::from_toml(&text(packing)).unwrap();
        let out = dir.join(format!("run{k}"));
        let s = run_3d(
            &case,
            &Run3d::from_case(&case, true),
            &out,
            &Options3d::default(),
            &mut |_| {},
        )
        .unwrap();
        if k == 1 {
            let p = s.packing.expect("the run was packed");
            assert!(p.converged && p.max_displacement < 0.5, "{p:?}");
        }
        let (head, rows) = read_csv(&out.join("energy.csv")).unwrap();
        let c = head.iter().position(|h| h == "E_K").unwrap();
        ek_max.push(rows.iter().map(|r| r[c]).fold(0.0, f64::max));
    }
    assert!(ek_max[1] < 0.03 * ek_max[0], "{ek_max:?}");
    let e = Case3d::from_toml(&text("[packing]\ntolerance = -1.0")).unwrap_err();
    assert!(e.to_string().contains("packing.tolerance"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Water filling a cylinder to a level, and a mesh: the cylinder's particles fill π R² level
/// within the lattice's error (2 %), start hydrostatic below the level, and collapse keeping
/// their centre on the axis (the lattice is symmetric about it). A box mesh
/// aligned with the lattice holds the particles of the same box given by its ranges.
#[test]
fn water_fills_a_cylinder_and_a_mesh() {
    use sph_energy::case::three_d::Case3d;
    let dir = std::env::temp_dir().join(format!("sph-energy-regions3d-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = |region: &str| {
        format!(
            r#"
name = "column"
[domain]
x = [0.0, 0.6]
y = [0.0, 0.6]
z = [0.0, 0.4]
x_min = "no-slip"
x_max = "no-slip"
y_min = "no-slip"
y_max = "no-slip"
z_min = "no-slip"
z_max = "open"
[fluid]
rho0 = 1000.0
c0 = 14.0
nu = 1e-6
gravity = [0.0, 0.0, -9.81]
[particles]
dx = 0.02
[[regions]]
{region}
[time]
t_end = 0.15
energy_interval = 0.01
snapshot_interval = 0.15
[delta_sph]
delta = 0.1
"#
        )
    };
    let cyl = "cylinder = { axis = \"z\", centre = [0.3, 0.3], radius = 0.1, extent = [0.0, 0.3] }\nlevel = 0.2";
    let path = dir.join("case.toml");
    std::fs::write(&path, text(cyl)).unwrap();
    let case = Case3d::from_file(&path).unwrap();
    let setup = case.build().unwrap();
    let n = setup.state.len() as f64;
    let exact = std::f64::consts::PI * 0.01 * 0.2 / 0.02f64.powi(3);
    assert!((n / exact - 1.0).abs() < 0.02, "{n} {exact}");
    assert!(setup.state.pos.iter().all(|r| r[2] < 0.2));
    // the lowest layer's pressure: compressible hydrostatics below the level,
    // ρ0 c0² (exp(g (level − z)/c0²) − 1)
    let ph = &setup.scheme.physics;
    let low = (0..setup.state.len())
        .find(|&i| setup.state.pos[i][2] < 0.011)
        .unwrap();
    let p = ph.pressure(setup.state.rho[low]);
    let z = setup.state.pos[low][2];
    let expect = 1000.0 * 196.0 * ((9.81 * (0.2 - z) / 196.0f64).exp() - 1.0);
    assert!((p / expect - 1.0).abs() < 1e-9, "{p} {expect}");
    let out = dir.join("run");
    let spec = sph_energy::run::three_d::Run3d::from_case(&case, true);
    let opts = sph_energy::run::three_d::Options3d::default();
    let s = sph_energy::run::three_d::run_3d(&case, &spec, &out, &opts, &mut |_| {}).unwrap();
    // (7.2e-3 of the energy exchanged by 0.15 s: the collapse's first steps, RK4 at C_a 1)
    assert!(s.max_residual < 1e-2, "{}", s.max_residual);
    let snaps = sph_energy::output::read_pvd(&out.join("snapshots.pvd")).unwrap();
    let v = sph_energy::output::read_vtu(&out.join(&snaps.last().unwrap().1)).unwrap();
    let (_, pts) = v.get("Points").unwrap();
    let m = pts.len() as f64 / 3.0;
    let (cx, cy) = pts
        .chunks(3)
        .fold((0.0, 0.0), |a, p| (a.0 + p[0] / m, a.1 + p[1] / m));
    let spread = pts
        .chunks(3)
        .map(|p| (p[0] - 0.3).abs())
        .fold(0.0, f64::max);
    assert!(spread > 0.13, "the column has spread: {spread}");
    assert!(
        (cx - 0.3).abs() < 1e-6 && (cy - 0.3).abs() < 1e-6,
        "{cx} {cy}"
    );
    // a box mesh on the lattice's lines holds the box's particles
    let stl = box_stl([0.1, 0.2, 0.0], [0.3, 0.4, 0.1]);
    std::fs::write(dir.join("water.stl"), stl).unwrap();
    std::fs::write(&path, text("stl = \"water.stl\"")).unwrap();
    let mesh = Case3d::from_file(&path).unwrap().build().unwrap().state.pos;
    std::fs::write(
        &path,
        text("x = [0.1, 0.3]\ny = [0.2, 0.4]\nz = [0.0, 0.1]"),
    )
    .unwrap();
    let boxed = Case3d::from_file(&path).unwrap().build().unwrap().state.pos;
    let key = |v: &Vec<[f64; 3]>| {
        let mut k: Vec<[i64; 3]> = v
            .iter()
            .map(|r| r.map(|x| (x * 1e6).round() as i64))
            .collect();
        k.sort();
        k
    };
    assert_eq!(key(&mesh), key(&boxed));
    assert_eq!(mesh.len(), 10 * 10 * 5);
    std::fs::remove_dir_all(&dir).unwrap();
}
