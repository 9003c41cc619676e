//! Walls that the flow hits: the dummy-particle model with its contact repulsion (docs/theory.md
//! §3.3), polygonal solids and fluid regions, and δ-SPH (§0.4). References: exact conservation
//! (the energy budget closes with the wall and δ terms), the fluid domain (no particle ever
//! inside a wall), hydrostatics (still water over a step or a slope stays still) and the exact
//! cancellation of δ-SPH's renormalised term on a linear density field.

use sph_energy::case::Case;
use sph_energy::records::EnergyRow;
use sph_energy::run::{Quiet, RunConfig, run};
use sph_energy::scheme::Workspace;

mod common;
use common::load_case as load;

fn run_rows(case: &Case, tag: &str) -> (sph_energy::records::Summary, Vec<EnergyRow>) {
    let dir = std::env::temp_dir().join(format!("sph-energy-walls-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = RunConfig {
        snapshots: false,
        decomposition: false,
        ..RunConfig::new(&dir)
    };
    let s = run(case, &cfg, &mut Quiet).unwrap();
    let rows = EnergyRow::read(&dir.join("energy.csv")).unwrap();
    let _ = std::fs::remove_dir_all(dir);
    (s, rows)
}

/// The dam break of cases/dam_break.toml at H/Δx = 30, no-slip and free-slip, over the whole
/// run to t √(g/H) = 7 (the front hits the far wall, runs up it and plunges back): no particle
/// is ever outside the fluid domain (counted at every energy row), and the budget with the wall
/// and δ-SPH terms closes to the time-integration error of the potential energy released.
#[test]
fn dam_break_no_particle_leaves_and_the_budget_closes() {
    for side in ["no-slip", "free-slip"] {
        let mut case = load("dam_break.toml");
        case.particles.dx = 1.0 / 30.0;
        let side_v = if side == "no-slip" {
            sph_energy::domain::Side::NoSlip
        } else {
            sph_energy::domain::Side::FreeSlip
        };
        case.domain.x_min = side_v;
        case.domain.x_max = side_v;
        case.domain.z_min = side_v;
        case.domain.z_max = side_v;
        let (summary, rows) = run_rows(&case, side);
        assert_eq!(rows.last().unwrap().t, 7.0);
        let escaped = rows
            .iter()
            .map(|r| r.extras.unwrap().escaped)
            .max()
            .unwrap();
        assert_eq!(escaped, 0, "{side}: particles outside the fluid domain");
        // the potential energy released is the scale; the front has hit the wall and the
        // residual is the RK4 error left by the impacts
        let released = rows.iter().map(|r| r.e_p.abs()).fold(0.0, f64::max);
        assert!((summary.energy_scale - released).abs() < 1e-12, "{side}");
        assert!(released > 0.3, "{side}: {released}");
        let last = rows.last().unwrap();
        assert!(last.residual.abs() < 2e-3, "{side}: {}", last.residual);
        // δ-SPH takes energy out (Antuono et al. 2015), it never puts it in over a run
        assert!(last.extras.unwrap().de_delta < 0.0, "{side}");
        eprintln!(
            "{side}: residual {:.3e}, dE_wall/released {:.3e}, dE_delta/released {:.3e}, dE_DB/released {:.3e}",
            last.residual,
            last.de_wall / released,
            last.extras.unwrap().de_delta / released,
            last.de_db / released
        );
    }
}

/// The dam break against an obstacle (cases/dam_break_obstacle.toml, H/Δx = 30, to
/// t √(g/H) = 3.5: the front hits it, jets over it and plunges behind it) and the bore running up
/// a beach (cases/beach_runup.toml, H/Δx = 20, to t √(g/H) = 7): no particle ever enters a wall
/// or a solid, and the budget with the wall and δ-SPH terms closes at every row after the
/// release to 2e-3 of the potential energy released (the time-integration error). Later the
/// obstacle case's plunging jets hit the floor at up to 20 ρ0 g H and the residual grows to
/// 4e-3 at H/Δx = 30 (docs/validation/dam-break/README.md).
#[test]
fn obstacle_and_beach_hold_and_the_budget_closes() {
    for (name, dx, t_end) in [
        ("dam_break_obstacle.toml", 1.0 / 30.0, 3.5),
        ("beach_runup.toml", 0.05, 7.0),
    ] {
        let mut case = load(name);
        case.particles.dx = dx;
        case.time.t_end = t_end;
        let (summary, rows) = run_rows(&case, name);
        assert_eq!(rows.last().unwrap().t, t_end, "{name}");
        let escaped = rows
            .iter()
            .map(|r| r.extras.unwrap().escaped)
            .max()
            .unwrap();
        assert_eq!(escaped, 0, "{name}: particles outside the fluid domain");
        assert!(
            summary.energy_scale > 0.3,
            "{name}: {}",
            summary.energy_scale
        );
        let worst = rows
            .iter()
            .filter(|r| r.t > 0.5)
            .map(|r| r.residual.abs())
            .fold(0.0, f64::max);
        let last = rows.last().unwrap();
        eprintln!(
            "{name}: max |residual| {worst:.3e}, dE_wall {:.3e}, dE_delta {:.3e}, dE_DB {:.3e} of {:.3e}",
            last.de_wall / summary.energy_scale,
            last.extras.unwrap().de_delta / summary.energy_scale,
            last.de_db / summary.energy_scale,
            summary.energy_scale
        );
        assert!(worst < 2e-3, "{name}: {worst}");
    }
}

fn still_water(case_text: &str, tag: &str) -> (f64, f64) {
    let case = Case::from_toml(case_text).unwrap();
    let (_, rows) = run_rows(&case, tag);
    let e_k = rows.iter().map(|r| r.e_k).fold(0.0, f64::max);
    let escaped = rows
        .iter()
        .map(|r| r.extras.unwrap().escaped)
        .max()
        .unwrap();
    assert_eq!(escaped, 0, "{tag}");
    // the potential-energy scale of the column: m g H, m the fluid mass
    let setup = case.build().unwrap();
    let m: f64 = setup.state.mass.iter().sum();
    (e_k, m * 1.0 * 1.0)
}

const STILL_HEAD: &str = r#"
name = "still"
[domain]
x = [0.0, 2.0]
z = [0.0, 1.5]
x_min = "no-slip"
x_max = "no-slip"
z_min = "no-slip"
z_max = "open"
[walls]
model = "dummy"
[fluid]
rho0 = 1.0
c0 = 15.0
nu = 0.01
gravity = [0.0, -1.0]
[initial]
p = "rho0*c0^2*(exp(-g*(z - 1)/c0^2) - 1)"
[time]
t_end = 3.0
energy_interval = 0.05
[health]
on_escape = "warn"
"#;

/// Still water over a step and over a slope (solids inside the tank, polygonal fluid regions)
/// stays still: the largest kinetic energy over 3 √(H/g) stays below 2e-5 of m g H (the still
/// tank with mirrored walls reaches about 1e-7 of it; the corners and the slope's wall particles
/// give the rest), and no particle enters a wall.
#[test]
fn still_water_over_a_step_and_a_slope_stays_still() {
    let step = format!(
        "{STILL_HEAD}
[particles]
dx = 0.05
[[regions]]
x = [0.0, 1.0]
z = [0.0, 1.0]
[[regions]]
x = [1.0, 2.0]
z = [0.4, 1.0]
[[solids]]
name = \"step\"
wall = \"no-slip\"
polygon = [[1.0, 0.0], [2.0, 0.0], [2.0, 0.4], [1.0, 0.4]]
"
    );
    let slope = format!(
        "{STILL_HEAD}
[particles]
dx = 0.05
[[regions]]
polygon = [[0.0, 0.0], [0.6, 0.0], [2.0, 0.7], [2.0, 1.0], [0.0, 1.0]]
[[solids]]
name = \"beach\"
wall = \"free-slip\"
polygon = [[0.6, 0.0], [2.0, 0.0], [2.0, 0.7]]
"
    );
    for (text, tag) in [(step, "step"), (slope, "slope")] {
        let (e_k, scale) = still_water(&text, tag);
        eprintln!("{tag}: max E_K / (m g H) = {:.3e}", e_k / scale);
        assert!(e_k < 2e-5 * scale, "{tag}: {e_k} of {scale}");
    }
}

/// The δ-SPH term is zero for a linear density field wherever a particle has its full support
/// (the renormalised gradient cancels the first-order term exactly), and not zero for a noisy one.
#[test]
fn delta_sph_vanishes_on_a_linear_density_field() {
    let mut case = load("dam_break.toml");
    case.particles.dx = 0.05;
    let mut setup = case.build().unwrap();
    let st = &mut setup.state;
    for i in 0..st.len() {
        st.rho[i] = 1.0 + 2e-3 * st.pos[i][0] - 1e-3 * st.pos[i][1];
        st.vel[i] = [0.0, 0.0];
    }
    let support = 2.0 * case.h();
    let scheme_d = setup.scheme.clone();
    let mut scheme_0 = setup.scheme.clone();
    scheme_0.delta = 0.0;
    let rates = |s: &sph_energy::scheme::Scheme, rho: &[f64]| {
        let mut ws = Workspace::default();
        s.rhs(&mut ws, &st.pos, &st.vel, rho, &st.mass).unwrap();
        ws.rates_by_particle()
    };
    let (rd, r0) = (rates(&scheme_d, &st.rho), rates(&scheme_0, &st.rho));
    let mut interior = 0;
    for i in 0..st.len() {
        let p = st.pos[i];
        if p[0] > support && p[0] < 2.0 - support && p[1] > support && p[1] < 1.0 - support {
            interior += 1;
            let d = rd[i].drho - r0[i].drho;
            assert!(d.abs() < 1e-11, "particle {i} at {p:?}: D = {d:e}");
        }
    }
    assert!(interior > 50, "{interior}");
    // a checkerboard of density is smoothed: D opposes the deviation
    let noisy: Vec<f64> = (0..st.len())
        .map(|i| 1.0 + if i % 2 == 0 { 1e-3 } else { -1e-3 })
        .collect();
    let (rd, r0) = (rates(&scheme_d, &noisy), rates(&scheme_0, &noisy));
    let work: f64 = (0..st.len())
        .map(|i| (noisy[i] - 1.0) * (rd[i].drho - r0[i].drho))
        .sum();
    assert!(work < 0.0, "{work}");
}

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
/// suggests: the ids, the snapshots and a checkpoint cover exactly them. (The issue's region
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

/// Round 3, item 6: a dam break against a wedge with dummy walls and no δ-SPH (H/Δx = 20): the
/// walls' pressure work puts energy into the flow, E_K + ΔE_P + ΔE_C climbs above its start
/// (recomputed here from energy.csv), and the run says so in a warning that names the wall term.
/// With δ-SPH (which takes it out) the flow stays below its start and no such warning is given.
#[test]
fn energy_created_by_the_walls_is_flagged() {
    let base = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/dam_break.toml"),
    )
    .unwrap();
    let head = base.split("[[probes]]").next().unwrap();
    let wedge = "\n[[solids]]\nname = \"wedge\"\nwall = \"no-slip\"\n\
                 polygon = [[3.5, 0.0], [5.366, 0.0], [5.366, 1.2]]\n";
    let coarse = format!("{head}{wedge}")
        .replacen("dx = 0.025", "dx = 0.05", 1)
        .replacen("t_end = 7.0", "t_end = 2.6", 1);
    for delta in [false, true] {
        let text = if delta {
            coarse.clone()
        } else {
            coarse.replacen("[delta_sph]\ndelta = 0.1", "", 1)
        };
        let case = Case::from_toml(&text).unwrap();
        let tag = if delta { "wedge-delta" } else { "wedge" };
        let (summary, rows) = run_rows(&case, tag);
        let scale = summary.energy_scale;
        let gain = rows
            .iter()
            .map(|r| (r.e_k + r.e_p + r.e_c - summary.e_m0) / scale)
            .fold(f64::NEG_INFINITY, f64::max);
        let warned: Vec<_> = summary
            .warnings
            .iter()
            .filter(|w| w.contains("energy gain"))
            .collect();
        eprintln!("{tag}: max gain {gain:.4} of the scale; {warned:?}");
        if delta {
            assert!(gain < 0.01, "{tag}: {gain}");
            assert!(warned.is_empty(), "{tag}: {warned:?}");
        } else {
            assert!(gain > 0.05, "{tag}: {gain}");
            assert_eq!(warned.len(), 1, "{tag}: {:?}", summary.warnings);
            assert!(warned[0].contains("ΔE_wall +"), "{}", warned[0]);
        }
    }
}

/// Round 3, item 11: δ-SPH's diffusion has its own explicit limit, Δt ≤ C_δ h/(δ c0)
/// (docs/theory.md §4.3): with it a still tank holds still for any δ in (0, 1], where δ ≥ 0.4
/// blew it up within 12–43 steps at the default Courant number.
#[test]
fn still_water_holds_for_any_delta() {
    for delta in [0.5, 1.0] {
        let text = format!(
            "{STILL_HEAD}
[particles]
dx = 0.05
block_x = [0.0, 2.0]
block_z = [0.0, 1.0]
[delta_sph]
delta = {delta}
"
        )
        .replacen("t_end = 3.0", "t_end = 1.5", 1);
        let (e_k, scale) = still_water(&text, &format!("delta-{delta}"));
        eprintln!("δ = {delta}: max E_K / (m g H) = {:.3e}", e_k / scale);
        assert!(e_k < 2e-5 * scale, "δ = {delta}: {e_k} of {scale}");
    }
}

/// Two compartments split by a plate from the floor to the lid (docs/theory.md §3.4), filled to
/// different levels, 0.4 and 0.2: each keeps its level and stays still (without the plate's cut
/// of the pairs across it the deep side would flow into the shallow one at once); no particle
/// crosses the plate, and the budget with its wall terms closes.
#[test]
fn a_plate_keeps_two_levels_apart() {
    let case = Case::from_toml(
        r#"
name = "two-levels"
[domain]
x = [0.0, 1.0]
z = [0.0, 1.0]
x_min = "no-slip"
x_max = "no-slip"
z_min = "no-slip"
z_max = "no-slip"
[walls]
model = "dummy"
[fluid]
rho0 = 1.0
c0 = 15.0
nu = 0.01
gravity = [0.0, -1.0]
[particles]
dx = 0.025
[[regions]]
x = [0.0, 0.5]
z = [0.0, 0.4]
p = "rho0*c0^2*(exp(-g*(z - 0.4)/c0^2) - 1)"
[[regions]]
x = [0.5, 1.0]
z = [0.0, 0.2]
p = "rho0*c0^2*(exp(-g*(z - 0.2)/c0^2) - 1)"
[initial]
p = "0"
[[plates]]
name = "wall"
wall = "no-slip"
from = [0.5, 0.0]
to = [0.5, 1.0]
[delta_sph]
delta = 0.1
[time]
t_end = 3.0
energy_interval = 0.05
"#,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("sph-energy-plate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = RunConfig {
        snapshots: false,
        decomposition: false,
        ..RunConfig::new(&dir)
    };
    let summary = run(&case, &cfg, &mut Quiet).unwrap();
    let rows = EnergyRow::read(&dir.join("energy.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    // the kinetic energy stays a small fraction of what levelling would release: ρ g w h²/2 of
    // each column, 0.04 + 0.01, against 0.045 at the common level 0.3 (per unit width)
    let release = 0.04 + 0.01 - 0.045;
    let ek_max = rows.iter().map(|r| r.e_k).fold(0.0, f64::max);
    let worst = rows
        .iter()
        .filter(|r| r.t > 0.5)
        .map(|r| r.residual.abs())
        .fold(0.0, f64::max);
    eprintln!(
        "two levels: max E_K {ek_max:.3e} (levelling would release ~{release:.3e}), ΔE_P {:.3e}, max |residual| {worst:.2e}, warnings {:?}",
        rows.last().unwrap().e_p,
        summary.warnings
    );
    assert!(ek_max < 0.02 * release, "{ek_max}");
    assert!(rows.last().unwrap().e_p.abs() < 0.02 * release);
    assert!(worst < 5e-3, "{worst}");
}

/// A plate is a wall to the fluid on each face (docs/theory.md §3.4): the first sloshing mode
/// of a half-width tank, once between walls at x = 0 and 0.5 and once in the left compartment of
/// a tank split at x = 0.5 by a plate from the floor to the lid (the other compartment still),
/// gives the left particles the same rates to round-off — the plate's rows, with the corner
/// they fill at its foot, stand exactly where the wall's particles stand.
#[test]
fn a_plate_is_a_wall_to_each_face() {
    let head = |x1: f64, pivot: f64| {
        format!(
            r#"
name = "half"
[domain]
x = [0.0, {x1}]
z = [0.0, 1.0]
x_min = "no-slip"
x_max = "no-slip"
z_min = "no-slip"
z_max = "no-slip"
[walls]
model = "dummy"
[fluid]
rho0 = 1.0
c0 = 10.0
nu = 0.001
gravity = [0.0, -1.0]
[particles]
dx = 0.025
[initial]
u = "A*om/sinh(k*depth)*sin(k*x)*cosh(k*z)"
w = "-A*om/sinh(k*depth)*cos(k*x)*sinh(k*z)"
p = "rho0*c0^2*(exp(-g*(z - depth)/c0^2) - 1)"
[initial.constants]
A = 0.02
k = 6.283185307179586
depth = 0.5
om = 2.50195
[time]
t_end = 1.0
energy_interval = 0.02
[delta_sph]
delta = 0.1
[tank]
pivot = [{pivot}, 0.0]
[[regions]]
x = [0.0, 0.5]
z = [0.0, 0.5]
"#
        )
    };
    let wall = Case::from_toml(&head(0.5, 0.25)).unwrap();
    let plate = Case::from_toml(&format!(
        "{}\n[[regions]]\nx = [0.5, 1.0]\nz = [0.0, 0.5]\nu = \"0\"\nw = \"0\"\n[[plates]]\nname = \"divider\"\nwall = \"no-slip\"\nfrom = [0.5, 0.0]\nto = [0.5, 1.0]\n",
        head(1.0, 0.5)
    ))
    .unwrap();
    let rates = |c: &Case| {
        let s = c.build().unwrap();
        let st = &s.state;
        let mut ws = Workspace::default();
        s.scheme
            .rhs(&mut ws, &st.pos, &st.vel, &st.rho, &st.mass)
            .unwrap();
        (st.pos.clone(), ws.rates_by_particle())
    };
    let ((pw, rw), (pp, rp)) = (rates(&wall), rates(&plate));
    let mut worst: f64 = 0.0;
    for (i, q) in pw.iter().enumerate() {
        let j = pp.iter().position(|p| p == q).unwrap();
        let scale = rw[i].acc[0].abs() + rw[i].acc[1].abs() + 1.0;
        worst = worst.max((rw[i].acc[0] - rp[j].acc[0]).hypot(rw[i].acc[1] - rp[j].acc[1]) / scale);
        worst = worst.max((rw[i].drho - rp[j].drho).abs() / (rw[i].drho.abs() + 1e-3));
    }
    assert!(worst < 1e-12, "{worst:e}");
}
