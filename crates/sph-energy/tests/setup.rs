//! The set-up of walls, solids and regions, checked before and after a short run: errors name
//! the field, outlines are laid out as drawn, memory is counted with the wall particles, the
//! snapshots carry them, gauges read the hydrostatic pressure, polygon regions get one id per
//! lattice point.

use sph_energy::case::Case;
use sph_energy::run::{Quiet, RunConfig, run};
use sph_energy::scheme::Workspace;

mod common;
use common::{STILL_HEAD, load_case as load};

/// Geometry errors name the field: a self-intersecting polygon, fluid inside a solid, a solid
/// thinner than the kernel, solids without the dummy model, a region that is neither shape.
#[test]
fn geometry_errors_name_the_field() {
    let base = format!(
        "{STILL_HEAD}
[particles]
dx = 0.05
block_x = [0.0, 1.0]
block_z = [0.0, 1.0]
"
    );
    let cases = [
        (
            "[[solids]]\nname = \"bow\"\nwall = \"no-slip\"\npolygon = [[1.2, 0.0], [1.8, 0.6], [1.8, 0.0], [1.2, 0.6]]\n",
            vec!["solids[0].polygon", "self-intersecting"],
        ),
        (
            "[[solids]]\nname = \"rock\"\nwall = \"no-slip\"\npolygon = [[0.2, 0.2], [0.8, 0.2], [0.8, 0.8], [0.2, 0.8]]\n",
            vec!["particles.block", "inside solid `rock`"],
        ),
        (
            "[[solids]]\nname = \"plate\"\nwall = \"no-slip\"\npolygon = [[1.2, 0.0], [1.9, 0.0], [1.9, 0.1], [1.2, 0.1]]\n",
            vec!["solids[0].polygon", "thinner than the kernel support"],
        ),
        (
            "[[solids]]\nname = \"rock\"\nwall = \"open\"\npolygon = [[1.2, 0.0], [1.9, 0.0], [1.9, 0.6], [1.2, 0.6]]\n",
            vec!["solids[0].wall", "no-slip"],
        ),
        (
            // overlaps the block by 0.024 with no lattice point inside: the points at x = 0.975
            // would sit 0.001 from its wall
            "[[solids]]\nname = \"sill\"\nwall = \"no-slip\"\npolygon = [[0.976, 0.0], [1.9, 0.0], [1.9, 0.6], [0.976, 0.6]]\n",
            vec![
                "particles.block",
                "from solid `sill`, less than a tenth of a spacing",
            ],
        ),
        (
            "[[regions]]\nx = [1.2, 1.8]\n",
            vec!["regions[0]", "either a rectangle"],
        ),
        (
            "[[probes]]\nname = \"P1\"\nat = [2.5, 0.3]\n",
            vec!["probes[0].at", "outside the domain"],
        ),
        (
            "[[probes]]\nname = \"P 1\"\nat = [1.5, 0.3]\n",
            vec!["probes[0].name", "letters, digits"],
        ),
        (
            "[[probes]]\nname = \"P1\"\nat = [1.5, 0.3]\nsegment = [[1.5, 0.3], [1.5, 0.4]]\n",
            vec!["probes[0]", "not both"],
        ),
        (
            "[[solids]]\nname = \"rock\"\nwall = \"no-slip\"\npolygon = [[1.2, 0.0], [1.9, 0.0], [1.9, 0.6], [1.2, 0.6]]\n[[probes]]\nname = \"P1\"\nat = [1.5, 0.3]\n",
            vec!["probes[0].at", "inside solid `rock`"],
        ),
        (
            // both ends in the fluid, the middle through the rock
            "[[solids]]\nname = \"rock\"\nwall = \"no-slip\"\npolygon = [[1.2, 0.0], [1.9, 0.0], [1.9, 0.6], [1.2, 0.6]]\n[[probes]]\nname = \"P1\"\nsegment = [[1.1, 0.3], [1.95, 0.3]]\n",
            vec!["probes[0].segment", "passes through solid `rock`"],
        ),
    ];
    for (extra, want) in cases {
        let text = format!("{base}{extra}");
        let err = Case::from_toml(&text).map(|_| ()).unwrap_err().to_string();
        for w in want.iter() {
            assert!(err.contains(w), "{extra}: {err}");
        }
        // the position is that of the key the error names, inside its `[[table]]` (the field
        // `solids[0].polygon` is the line `polygon = ...` of the first `[[solids]]`)
        let (field, key) = (want[0], want[0].rsplit('.').next().unwrap());
        let line: usize = err.split(':').nth(1).unwrap().parse().unwrap();
        let at = text.lines().nth(line - 1).unwrap();
        let leaf = key.split('[').next().unwrap();
        assert!(
            at.starts_with(&format!("{leaf} ="))
                || at.starts_with(&format!("[[{leaf}]]"))
                || (field == "particles.block" && at.starts_with("[particles]")),
            "{field}: line {line} is `{at}`: {err}"
        );
    }
    // a segment on the rock's face is a wall gauge, accepted
    Case::from_toml(&format!(
        "{base}[[solids]]\nname = \"rock\"\nwall = \"no-slip\"\npolygon = [[1.2, 0.0], [1.9, 0.0], [1.9, 0.6], [1.2, 0.6]]\n[[probes]]\nname = \"P1\"\nsegment = [[1.2, 0.1], [1.2, 0.5]]\n"
    ))
    .unwrap();
    // a segment of 2 000 m at Δx 0.05 would be 160 000 kernel sums a row: refused with its length
    let wide = base.replace("x = [0.0, 2.0]", "x = [0.0, 2000.0]");
    let err = Case::from_toml(&format!(
        "{wide}[[probes]]\nname = \"P1\"\nsegment = [[0.0, 0.1], [2000.0, 0.1]]\n"
    ))
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("probes[0].segment") && err.contains("40000 Δx long"),
        "{err}"
    );
    let mirror = base.replace("model = \"dummy\"", "model = \"mirror\"");
    let err = Case::from_toml(&format!(
        "{mirror}[[solids]]\nname = \"rock\"\nwall = \"no-slip\"\npolygon = [[1.2, 0.0], [1.9, 0.0], [1.9, 0.6], [1.2, 0.6]]\n"
    ))
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(err.contains("walls.model = \"dummy\""), "{err}");
}

/// A half-ellipse bump digitised 100 times finer than the lattice (4 001 vertices at Δx = 0.02)
/// is laid out as the same bump with 15 vertices (its chords Δx/10 off the arc): the same wall
/// volume in about as many particles (not one per short edge), none more crowded than a lattice,
/// and its set-up not quadratic in the vertices (the 20 002-vertex version took 115 s before step 1; it is thinned to 27 vertices).
#[test]
fn a_finely_digitised_solid_is_laid_out_as_its_outline() {
    use sph_energy::boundary::WallModel;
    let bump = |n: usize| {
        let mut pts = vec![[1.3, -0.1]];
        pts.extend((0..n).map(|k| {
            let t = std::f64::consts::PI * k as f64 / (n - 1) as f64;
            [1.0 + 0.3 * t.cos(), 0.15 * t.sin()]
        }));
        pts.push([0.7, -0.1]);
        let case = Case::from_toml(&format!(
            "{STILL_HEAD}
[particles]
dx = 0.02
block_x = [0.0, 0.6]
block_z = [0.0, 0.5]
[[solids]]
name = \"bump\"
wall = \"no-slip\"
polygon = {pts:?}
"
        ))
        .unwrap();
        let notes = case.outline_notes();
        let setup = case.build().unwrap();
        let WallModel::Dummy(w) = setup.scheme.walls() else {
            panic!("dummy walls")
        };
        let solid: Vec<[f64; 2]> = (0..w.len())
            .filter(|&i| w.wall[i] == 4)
            .map(|i| w.pos[i])
            .collect();
        let vol: f64 = (0..w.len())
            .filter(|&i| w.wall[i] == 4)
            .map(|i| w.vol[i])
            .sum();
        (solid, vol, w.solids[0].polygon.edges(), notes)
    };
    let (coarse, coarse_vol, coarse_edges, coarse_notes) = bump(15);
    let (fine, fine_vol, fine_edges, fine_notes) = bump(4001);
    assert_eq!(coarse_edges, 17, "{coarse_notes:?}");
    assert!(coarse_notes.is_empty());
    assert!(fine_edges < 60, "{fine_edges}");
    assert!(
        fine_notes[0].contains("4003 vertices thinned"),
        "{fine_notes:?}"
    );
    // about the same wall mass (Σ V_w, 9 % apart: the rows along edges of 1–2 Δx keep a whole
    // number of particles each) in about as many particles; 4 001 short edges had one particle
    // per edge and layer, 20 times as many
    assert!(
        (fine_vol / coarse_vol - 1.0).abs() < 0.12,
        "{fine_vol} vs {coarse_vol}"
    );
    let ratio = fine.len() as f64 / coarse.len() as f64;
    assert!(ratio < 1.25, "{} vs {}", fine.len(), coarse.len());
    // the most wall particles within 3 Δx of one (a full lattice has 29)
    let crowd = |pts: &[[f64; 2]]| {
        pts.iter()
            .map(|p| {
                pts.iter()
                    .filter(|q| (p[0] - q[0]).hypot(p[1] - q[1]) < 3.0 * 0.02)
                    .count()
            })
            .max()
            .unwrap()
    };
    let (cf, cc) = (crowd(&fine), crowd(&coarse));
    assert!(cf as f64 <= 1.25 * cc as f64, "{cf} vs {cc}");
}

/// The memory check counts the dummy wall particles: the estimate from the walls' lengths is
/// within 5 % of the particles laid out (a box and a solid), and a box 100 km wide with a little
/// fluid in one corner (a hundred million wall particles) is refused before anything is
/// built, where the fluid alone would have been accepted.
#[test]
fn the_memory_check_counts_the_wall_particles() {
    use sph_energy::boundary::WallModel;
    let case = Case::from_toml(&format!(
        "{STILL_HEAD}
[particles]
dx = 0.05
block_x = [0.0, 1.0]
block_z = [0.0, 1.0]
[[solids]]
name = \"rock\"
wall = \"no-slip\"
polygon = [[1.2, 0.0], [1.9, 0.0], [1.9, 0.6], [1.2, 0.6]]
"
    ))
    .unwrap();
    let setup = case.build().unwrap();
    let WallModel::Dummy(w) = setup.scheme.walls() else {
        panic!("dummy walls")
    };
    let est = case.wall_particle_estimate() as f64;
    assert!(
        (est / w.len() as f64 - 1.0).abs() < 0.05,
        "{est} vs {}",
        w.len()
    );
    let wide = Case::from_toml(&format!(
        "{}
[particles]
dx = 0.005
block_x = [0.0, 1.0]
block_z = [0.0, 1.0]
",
        STILL_HEAD.replace("x = [0.0, 2.0]", "x = [0.0, 100000.0]")
    ))
    .unwrap();
    let fluid = sph_energy::resources::run_bytes(wide.particle_count());
    let need = wide.run_bytes();
    let available = Some(16u64 << 30);
    assert!(sph_energy::resources::check("fluid", fluid, available).is_ok());
    let err = sph_energy::resources::check(&wide.size_phrase(), need, available).unwrap_err();
    assert!(err.to_string().contains("wall particles"), "{err}");
}

/// The snapshots carry the geometry: snapshots/walls.vtu holds every dummy wall particle (the
/// box's and the obstacle's, with the wall each belongs to), listed in snapshots.pvd as part 1
/// of every timestep beside the particles; the reader of the collection returns the particles.
#[test]
fn snapshots_carry_the_wall_particles() {
    use sph_energy::boundary::WallModel;
    let mut case = load("dam_break_obstacle.toml");
    case.particles.dx = 0.1;
    case.time.t_end = 0.2;
    case.time.snapshot_interval = 0.1;
    let dir = std::env::temp_dir().join(format!("sph-energy-walls-vtu-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    run(&case, &RunConfig::new(&dir), &mut Quiet).unwrap();
    let setup = case.build().unwrap();
    let WallModel::Dummy(w) = setup.scheme.walls() else {
        panic!("dummy walls")
    };
    let vtu = sph_energy::output::read_vtu(&dir.join("snapshots/walls.vtu")).unwrap();
    let (_, pts) = vtu.get("Points").unwrap();
    assert_eq!(pts.len(), 3 * w.len());
    for (k, p) in w.pos.iter().enumerate() {
        assert_eq!([pts[3 * k], pts[3 * k + 1]], *p);
    }
    let (_, wall) = vtu.get("wall").unwrap();
    assert!(
        wall.contains(&4.0) && wall.contains(&2.0),
        "the obstacle and the floor"
    );
    let pvd = std::fs::read_to_string(dir.join("snapshots.pvd")).unwrap();
    let parts = |k: usize| pvd.matches(&format!("part=\"{k}\"")).count();
    assert_eq!(parts(0), 3);
    assert_eq!(parts(1), 3);
    let entries = sph_energy::output::read_pvd(&dir.join("snapshots.pvd")).unwrap();
    assert_eq!(entries.len(), 3);
    assert!(entries.iter().all(|(_, f)| !f.contains("walls")));
    let _ = std::fs::remove_dir_all(dir);
}

/// The default wall model of the paper's cases is unchanged: a case without `[walls]` gets the
/// mirrored ghosts, and its RHS equals that of `[walls] model = "mirror"` bit for bit.
#[test]
fn the_mirror_model_is_the_default() {
    let case = load("still_tank.toml");
    let setup = case.build().unwrap();
    assert_eq!(setup.scheme.walls().name(), "mirror");
    let mut explicit = case.clone();
    explicit.walls = Some(sph_energy::case::WallsSpec {
        model: sph_energy::case::WallModelKind::Mirror,
        layers: None,
        pressure: Default::default(),
    });
    let s2 = explicit.build().unwrap();
    let st = &setup.state;
    let mut a = Workspace::default();
    let mut b = Workspace::default();
    let pa = setup
        .scheme
        .rhs(&mut a, &st.pos, &st.vel, &st.rho, &st.mass)
        .unwrap();
    let pb = s2
        .scheme
        .rhs(&mut b, &st.pos, &st.vel, &st.rho, &st.mass)
        .unwrap();
    assert_eq!(pa, pb);
}

/// Gauges against exact fields: in still water (dummy walls) a gauge on the side wall, one in
/// the fluid and a segment on the floor read the compressible hydrostatic pressure
/// ρ0 c0² (exp(g d/c0²) − 1) at their depth d: to 1e-4 ρ0 g H at t = 0 (measured 1.3e-5), and
/// on average over t ∈ [1, 2] √(H/g) to 1e-2 (the discrete equilibrium differs from the exact
/// state by about 0.5 %, and the difference rings acoustically with ±0.5 %); a gauge above the
/// surface reads dry (p = 0, no velocity); a point gauge reads a linear velocity field where its
/// support is full.
#[test]
fn gauges_read_the_hydrostatic_pressure_and_a_linear_velocity() {
    let text = format!(
        "{STILL_HEAD}
[particles]
dx = 0.05
block_x = [0.0, 2.0]
block_z = [0.0, 1.0]
[[probes]]
name = \"wall\"
at = [0.0, 0.3]
[[probes]]
name = \"mid\"
at = [1.03, 0.61]
[[probes]]
name = \"floor\"
segment = [[0.8, 0.0], [1.2, 0.0]]
[[probes]]
name = \"air\"
at = [1.0, 1.3]
"
    )
    .replace("t_end = 3.0", "t_end = 2.0");
    let case = Case::from_toml(&text).unwrap();
    let dir = std::env::temp_dir().join(format!("sph-energy-probes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = RunConfig {
        snapshots: false,
        decomposition: false,
        ..RunConfig::new(&dir)
    };
    run(&case, &cfg, &mut Quiet).unwrap();
    let (header, rows) = sph_energy::output::read_csv(&dir.join("probes.csv")).unwrap();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (rho0, c0, g) = (1.0, 15.0, 1.0);
    let exact = |depth: f64| rho0 * c0 * c0 * ((g * depth / (c0 * c0)).exp() - 1.0);
    assert_eq!(rows.len(), 41);
    let gauges = [("wall_p", 0.7), ("mid_p", 0.39), ("floor_p", 1.0)];
    let late: Vec<_> = rows.iter().filter(|r| r[0] >= 1.0).collect();
    for (name, depth) in gauges {
        let (p0, want) = (rows[0][col(name)], exact(depth));
        let mean = late.iter().map(|r| r[col(name)]).sum::<f64>() / late.len() as f64;
        eprintln!("{name}: {p0:.6} at t = 0, mean {mean:.6} over t in [1, 2]; exact {want:.6}");
        assert!((p0 - want).abs() < 1e-4 * rho0 * g, "{name} at t = 0: {p0}");
        assert!(
            (mean - want).abs() < 1e-2 * rho0 * g,
            "{name} late mean: {mean}"
        );
    }
    for row in &rows {
        assert_eq!(row[col("air_p")], 0.0);
        assert!(row[col("air_u")].is_nan() && row[col("air_fill")] < 0.1);
        assert!(row[col("wall_fill")] > 0.4 && row[col("mid_fill")] > 0.95);
    }
    let _ = std::fs::remove_dir_all(&dir);

    // a linear velocity field, read at t = 0 by the same gauges
    let lin = text.replace("t_end = 2.0", "t_end = 0.05").replace(
        "[initial]",
        "[initial]\nu = \"0.1 + 0.2*z\"\nw = \"-0.3*x\"",
    );
    let case = Case::from_toml(&lin).unwrap();
    run(&case, &cfg, &mut Quiet).unwrap();
    let (header, rows) = sph_energy::output::read_csv(&dir.join("probes.csv")).unwrap();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (u, w) = (rows[0][col("mid_u")], rows[0][col("mid_w")]);
    eprintln!(
        "mid: u = {u:.6e} (exact {:.6e}), w = {w:.6e} (exact {:.6e})",
        0.1 + 0.2 * 0.61,
        -0.3 * 1.03
    );
    assert!((u - (0.1 + 0.2 * 0.61)).abs() < 1e-4 && (w + 0.3 * 1.03).abs() < 1e-4);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A polygonal region's particles are the lattice points inside it, however many its area
/// suggests: the ids, the snapshots and a checkpoint cover exactly them. (The region
/// holds 100 points where its area says 96; the thin triangle holds fewer than its area says.
/// Sized by the area, the first ran past the id array, the second wrote surplus ids.)
#[test]
fn polygon_regions_get_one_id_per_lattice_point() {
    use sph_energy::run::{CheckpointEvery, RunConfig, run};
    for (tag, poly, points) in [
        ("quad", "[[0.52, 0], [1, 0], [1, 0.5], [0.52, 0.5]]", 100),
        ("wedge", "[[0.0, 0.0], [1.0, 0.0], [1.0, 0.52]]", 0),
    ] {
        let text = format!(
            "{STILL_HEAD}
[particles]
dx = 0.05
[[regions]]
polygon = {poly}
"
        )
        .replace("t_end = 3.0", "t_end = 0.1");
        let case = Case::from_toml(&text).unwrap();
        let s = case.build().unwrap().state;
        let n = s.pos.len();
        if points > 0 {
            assert_eq!(n, points, "{tag}");
        }
        assert_eq!(s.id, (0..n as u64).collect::<Vec<_>>(), "{tag}");
        assert_eq!((s.mass.len(), s.e.len()), (n, n), "{tag}");
        // a run with snapshots and checkpoints
        let dir =
            std::env::temp_dir().join(format!("sph-energy-poly-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cfg = RunConfig {
            checkpoint_every: Some(CheckpointEvery::Simulated(0.05)),
            ..RunConfig::new(&dir)
        };
        let summary = run(&case, &cfg, &mut sph_energy::run::Quiet).unwrap();
        assert_eq!(summary.particles, n, "{tag}");
        let vtu = std::fs::read_to_string(dir.join("snapshots/snap_000000.vtu")).unwrap();
        assert!(vtu.contains(&format!("NumberOfPoints=\"{n}\"")), "{tag}");
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// `time.probe_interval` reads the gauges at the steps' own ends, never shortening a step: the
/// energy rows are bitwise those of a run without it; with 0 the gauges are read at every step
/// (the energy rows' readings among them, equal), with an interval at the first step end at or
/// past each multiple; refused without gauges or below 0.
#[test]
fn gauges_at_their_own_interval_leave_the_steps_alone() {
    let base = format!(
        "{STILL_HEAD}
[particles]
dx = 0.1
block_x = [0.0, 2.0]
block_z = [0.0, 1.0]
[[probes]]
name = \"wall\"
at = [0.0, 0.3]
"
    )
    .replace("t_end = 3.0", "t_end = 0.5")
    .replace("energy_interval = 0.05", "energy_interval = 0.25");
    let read = |tag: &str, extra: &str| {
        let text = base.replace("[time]", &format!("[time]\n{extra}"));
        let case = Case::from_toml(&text).unwrap();
        let (dir, _, _) = common::run_in_dir(&case, &format!("pi-{tag}"), false);
        let energy = std::fs::read(dir.join("energy.csv")).unwrap();
        let (_, rows) = sph_energy::output::read_csv(&dir.join("probes.csv")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        (energy, rows)
    };
    let (e_rows, at_rows) = read("rows", "");
    let (e_every, every) = read("every", "probe_interval = 0.0");
    let (e_pi, at_pi) = read("pi", "probe_interval = 0.06");
    assert_eq!(
        e_rows, e_every,
        "reading the gauges at every step changed the steps"
    );
    assert_eq!(e_rows, e_pi, "a probe interval changed the steps");
    // every step: strictly increasing times, the energy rows' readings among them
    assert!(every.windows(2).all(|w| w[1][0] > w[0][0]));
    assert!(every.len() > 2 * at_rows.len(), "{} steps", every.len() - 1);
    for r in &at_rows {
        assert!(
            every.contains(r),
            "energy-row reading at t = {} not in the step series",
            r[0]
        );
    }
    // an interval: t = 0, then the first step end at or past each multiple of it
    let mut want = vec![every[0].clone()];
    let mut k = 1.0_f64;
    while k * 0.06 <= 0.5 {
        let first = every.iter().find(|r| r[0] >= k * 0.06 - 1e-12).unwrap();
        if want.last() != Some(first) {
            want.push(first.clone());
        }
        k += 1.0;
    }
    assert_eq!(at_pi, want);
    assert!(at_rows.len() < at_pi.len() && at_pi.len() < every.len());

    for (extra, needle) in [
        ("probe_interval = -0.1", "must be ≥ 0"),
        ("probe_interval = 0.01", "no [[probes]]"),
    ] {
        let text = base.replace("[time]", &format!("[time]\n{extra}"));
        let text = if needle.contains("probes") {
            text.split("[[probes]]").next().unwrap().to_string()
        } else {
            text
        };
        let err = Case::from_toml(&text).unwrap_err().to_string();
        assert!(
            err.contains("time.probe_interval") && err.contains(needle),
            "{err}"
        );
    }
}
