//! Walls that the flow hits: the dummy-particle model with its contact repulsion (docs/theory.md
//! §3.3), polygonal solids and fluid regions, and δ-SPH (§0.4). References: exact conservation
//! (the energy budget closes with the wall and δ terms), the fluid domain (no particle ever
//! inside a wall), hydrostatics (still water over a step or a slope stays still) and the exact
//! cancellation of δ-SPH's renormalised term on a linear density field.

use sph_energy::case::Case;
use sph_energy::records::EnergyRow;
use sph_energy::scheme::Workspace;

mod common;
use common::{STILL_HEAD, load_case as load};

fn run_rows(case: &Case, tag: &str) -> (sph_energy::records::Summary, Vec<EnergyRow>) {
    common::run_rows(case, &format!("walls-{tag}"), false)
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
