//! A 3D run (a 3D case file, [`crate::case::three_d`], or SPHERIC test 2,
//! [`crate::apps::spheric2`]): RK4 steps of the 3D scheme from the water at rest, and in the run
//! directory `case.toml` (for a case file), `energy.csv` (the energies, every term of the ledger,
//! the closures IV.32–33 and the enstrophy term every `energy_interval`), `gauges.csv` (the
//! gauges at the first step end past each multiple of `gauge_interval`, and the front's x),
//! `snapshots/*.vtu` with `snapshots.pvd` (ParaView) and `summary.json`.

use super::RunError;
use super::dir;
use crate::case::three_d::{Gauge3d, Setup3d};
use crate::diagnostics::energy::{Energies, EnergyOrigin, EnergyScale};
use crate::diagnostics::enstrophy_nd::enstrophy_powers;
use crate::diagnostics::gauges_nd;
use crate::integrator::nd::{self as ind, StagesNd};
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::neighbours::CellList;
use crate::output::{
    Collection as Pvd, CsvSeries, PointField, atomic_write, format_f64, vtu_string,
};
use crate::packing::{self, Settling};
use crate::particles::State;
use crate::scheme::nd::{SchemeNd, WorkspaceNd};
use std::path::Path;
use std::time::Instant;

/// How long to run and what to write.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run3d {
    pub t_end: f64,
    pub energy_interval: f64,
    pub gauge_interval: f64,
    pub snapshot_interval: f64,
    /// The acoustic Courant number C_a (docs/theory.md §4.3).
    pub courant_acoustic: f64,
    /// Settle the column under gravity before t = 0 (docs/theory.md §4.4); off by default (the
    /// column's free side has no door to settle against).
    pub packing: bool,
}

impl Default for Run3d {
    fn default() -> Self {
        Self {
            t_end: 6.0,
            energy_interval: 0.01,
            gauge_interval: 0.001,
            snapshot_interval: 0.1,
            courant_acoustic: 1.0,
            packing: false,
        }
    }
}

/// What the run ended with (summary.json).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary3d {
    pub particles: usize,
    pub wall_particles: usize,
    pub dx: f64,
    pub h: f64,
    pub c0: f64,
    pub delta: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    /// Ordered (particle, neighbour) pairs inside the support over every evaluation (fluid and
    /// wall neighbours), and their rate over the run's wall time (gauges and rows included).
    pub pairs: u64,
    pub pairs_per_second: f64,
    /// The resident memory's peak (bytes; 0 where the system does not say).
    pub peak_memory: u64,
    pub packing: Option<packing::PackingReport>,
    /// The energies at the end (ΔE_X of every ledger term in `budget`).
    pub end: Energies,
    /// The largest |residual| of the closures (IV.33 mechanical, IV.32 internal) over the run.
    pub max_residual: f64,
    pub max_residual_internal: f64,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The columns of energy.csv: the energies, each ledger term's integral, the closures, and the
/// decomposition's enstrophy and bulk powers with ΔE_ω (trapezoid over the rows) and
/// ΔE_FS^sub = ΔE_DB − ΔE_ω (eq. IV.37).
fn energy_header() -> Vec<&'static str> {
    let mut h = vec!["t", "E_K", "dE_P", "dE_C", "E_I"];
    h.extend(Budget::TERMS.iter().map(|t| t.energy));
    h.extend([
        "residual",
        "residual_internal",
        "P_omega",
        "P_B",
        "dE_omega",
        "dE_FS_sub",
    ]);
    h
}

/// The decomposition's running state: the last row's time and P_ω, and ΔE_ω.
#[derive(Debug, Clone, Copy, Default)]
struct Enstrophy {
    t: f64,
    p_omega: f64,
    de_omega: f64,
}

fn energy_row(e: &Energies, d: &Enstrophy, p_b: f64) -> Vec<String> {
    let mut r: Vec<f64> = vec![e.t, e.e_k, e.e_p, e.e_c, e.e_i];
    r.extend(e.budget.values());
    r.extend([
        e.residual,
        e.residual_internal,
        d.p_omega,
        p_b,
        d.de_omega,
        crate::diagnostics::dissipation::fs_by_subtraction(e.budget.db, d.de_omega),
    ]);
    r.into_iter().map(format_f64).collect()
}

/// The gauges' readings of `state`, then the front's x.
fn gauge_row(
    scheme: &SchemeNd<3>,
    gauges: &[Gauge3d],
    state: &State<3>,
    cells: &mut CellList<3>,
    kernel: &WendlandC2,
) -> Result<Vec<f64>, RunError> {
    cells
        .build(&state.pos, &scheme.domain, kernel.support())
        .map_err(|source| RunError::Neighbours {
            step: 0,
            t: state.t,
            source,
        })?;
    let vol: Vec<f64> = state
        .mass
        .iter()
        .zip(&state.rho)
        .map(|(m, r)| m / r)
        .collect();
    let p: Vec<f64> = state
        .rho
        .iter()
        .map(|&r| scheme.physics.pressure(r))
        .collect();
    let step = 0.25 * kernel.h;
    let g = scheme.physics.gravity;
    let mut row: Vec<f64> = gauges
        .iter()
        .map(|gauge| match gauge {
            Gauge3d::Height {
                x, y, floor, top, ..
            } => gauges_nd::water_height([*x, *y, *floor], *top, step, cells, kernel, &vol),
            Gauge3d::Pressure { at, .. } => {
                gauges_nd::wall_pressure(*at, g, cells, kernel, &vol, &p, &state.rho)
            }
        })
        .collect();
    // the front: the smallest x a fluid particle has reached (the flow runs towards x = 0)
    row.push(state.pos.iter().map(|r| r[0]).fold(f64::INFINITY, f64::min));
    Ok(row)
}

/// Run `setup` into `out` (a fresh run directory, or one replaced with `force`), `case_toml`
/// written there as case.toml; `progress` told how it goes now and then.
pub fn run_3d(
    setup: Setup3d,
    spec: &Run3d,
    case_toml: Option<&str>,
    out: &Path,
    force: bool,
    progress: &mut dyn FnMut(&str),
) -> Result<Summary3d, RunError> {
    let _lock = dir::prepare_fresh(out, force)?;
    if let Some(text) = case_toml {
        let path = out.join("case.toml");
        atomic_write(&path, text.as_bytes()).map_err(io(&path))?;
    }
    let clock = Instant::now();
    let Setup3d {
        scheme,
        state: start,
        dx,
        gauges: gauge_list,
    } = setup;
    let kernel = scheme.kernel;
    let mut ctl = ind::control_of(&scheme);
    ctl.courant_acoustic = spec.courant_acoustic;
    let nb = |step: u64, t: f64| move |source| RunError::Neighbours { step, t, source };
    progress(&format!(
        "3D: {} particles, {} wall particles, dx = {dx:.4}, h = {:.4}",
        start.len(),
        scheme.walls.as_ref().map_or(0, |w| w.len()),
        kernel.h
    ));
    let (mut state, report) = if spec.packing {
        // the water's depth: its extent along gravity
        let zs = start.pos.iter().map(|r| r[2]);
        let depth =
            zs.clone().fold(f64::NEG_INFINITY, f64::max) - zs.fold(f64::INFINITY, f64::min) + dx;
        let gn = -scheme.physics.gravity[2];
        let t_g = (depth / gn).sqrt();
        let m: f64 = start.mass.iter().sum();
        // (the column's free side, where the door was, has no wall to settle against: the
        // settling stops once a particle has moved Δx, and says so in the summary)
        let s = Settling {
            damping_time: 0.5 * t_g,
            max_time: 4.0 * t_g,
            tolerance: 1e-7,
            energy_scale: m * gn * depth,
            max_displacement: 1.0,
        };
        let (st, r) = packing::settle_nd(&scheme, &ctl, &start, &s, dx, &mut |t, tm, ratio| {
            progress(&format!(
                "settling: {t:.3} of {tm:.3} s, E_K/(M g D) = {ratio:.2e}"
            ))
        })
        .map_err(nb(0, 0.0))?;
        (st, Some(r))
    } else {
        (start, None)
    };
    let origin = EnergyOrigin::new(&state, &scheme.physics);
    let mut scale = EnergyScale::new(origin.e_m0);
    let energy_path = out.join("energy.csv");
    let mut energy = CsvSeries::create(&energy_path, &energy_header()).map_err(io(&energy_path))?;
    let gauge_path = out.join("gauges.csv");
    let mut gh: Vec<String> = vec!["t".into()];
    gh.extend(gauge_list.iter().map(|g| g.name().to_string()));
    gh.push("front_x".into());
    let ghr: Vec<&str> = gh.iter().map(|s| s.as_str()).collect();
    let mut gauges = CsvSeries::create(&gauge_path, &ghr).map_err(io(&gauge_path))?;
    let snap_dir = out.join("snapshots");
    std::fs::create_dir_all(&snap_dir).map_err(io(&snap_dir))?;
    let mut pvd = Pvd::from_entries(Vec::new());
    let mut cells = CellList::default();
    let (mut ws, mut stages) = (WorkspaceNd::default(), StagesNd::default());
    let (mut steps, mut next_e, mut next_g, mut next_s) = (0u64, 0.0, 0.0, 0.0);
    let (mut max_res, mut max_res_i) = (0.0f64, 0.0f64);
    let (mut pairs, run_clock) = (0u64, Instant::now());
    let mut dec = Enstrophy::default();
    let mut last_report = Instant::now();
    let mut e = origin.frame_energies(&state, &scheme.physics, &mut scale);
    loop {
        let t = state.t;
        if t >= next_e - 1e-12 {
            e = origin.frame_energies(&state, &scheme.physics, &mut scale);
            max_res = max_res.max(e.residual.abs());
            max_res_i = max_res_i.max(e.residual_internal.abs());
            let (p_omega, p_b) = enstrophy_powers(
                &state.pos,
                &state.vel,
                &state.rho,
                &state.mass,
                scheme.physics.mu,
                &kernel,
                &scheme.domain,
                &mut cells,
            )
            .map_err(nb(steps, t))?;
            if steps > 0 {
                dec.de_omega += 0.5 * (t - dec.t) * (p_omega + dec.p_omega);
            }
            (dec.t, dec.p_omega) = (t, p_omega);
            energy
                .row(&energy_row(&e, &dec, p_b))
                .map_err(io(&energy_path))?;
            next_e += spec.energy_interval;
        }
        if t >= next_g - 1e-12 {
            let mut row = vec![t];
            row.extend(gauge_row(
                &scheme,
                &gauge_list,
                &state,
                &mut cells,
                &kernel,
            )?);
            let cells_txt: Vec<String> = row.into_iter().map(format_f64).collect();
            gauges.row(&cells_txt).map_err(io(&gauge_path))?;
            next_g = (t / spec.gauge_interval).floor() * spec.gauge_interval + spec.gauge_interval;
        }
        if t >= next_s - 1e-12 {
            write_snapshot(&scheme, &state, &snap_dir, &mut pvd, out)?;
            next_s += spec.snapshot_interval;
        }
        if t >= spec.t_end - 1e-12 {
            break;
        }
        // a step never passes the next energy row (rows at exact times); gauges at step ends
        let dt_max = (next_e.min(spec.t_end) - t).max(1e-12);
        let info = ind::step(&scheme, &mut ws, &mut stages, &mut state, &ctl, dt_max)
            .map_err(nb(steps, t))?;
        steps += 1;
        pairs += info.pairs;
        if let Some(i) =
            (0..state.len()).find(|&i| !state.rho[i].is_finite() || state.rho[i] <= 0.0)
        {
            return Err(RunError::NonFinite {
                step: steps,
                t: state.t,
                id: state.id[i],
                what: format!("a density of {}", state.rho[i]),
                kept: format!("the rows up to t = {} are in {}", e.t, out.display()),
            });
        }
        if last_report.elapsed().as_secs_f64() > 10.0 {
            progress(&format!(
                "t = {:.4} of {} s, step {steps}, residual {:.2e}, {:.0} s",
                state.t,
                spec.t_end,
                e.residual,
                clock.elapsed().as_secs_f64()
            ));
            last_report = Instant::now();
        }
    }
    let summary = Summary3d {
        particles: state.len(),
        wall_particles: scheme.walls.as_ref().map_or(0, |w| w.len()),
        dx,
        h: kernel.h,
        c0: scheme.physics.c0,
        delta: scheme.delta,
        steps,
        wall_seconds: clock.elapsed().as_secs_f64(),
        pairs,
        pairs_per_second: pairs as f64 / run_clock.elapsed().as_secs_f64(),
        peak_memory: crate::resources::peak_rss().unwrap_or(0),
        packing: report,
        end: e,
        max_residual: max_res,
        max_residual_internal: max_res_i,
    };
    let path = out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).expect("the summary serialises");
    atomic_write(&path, text.as_bytes()).map_err(io(&path))?;
    Ok(summary)
}

/// snapshots/NNNNN.vtu of the fluid (velocity, pressure, density, id) and the PVD beside it.
fn write_snapshot(
    scheme: &SchemeNd<3>,
    state: &State<3>,
    snap_dir: &Path,
    pvd: &mut Pvd,
    out: &Path,
) -> Result<(), RunError> {
    let p: Vec<f64> = state
        .rho
        .iter()
        .map(|&r| scheme.physics.pressure(r))
        .collect();
    let name = format!("{:05}.vtu", pvd.entries().len());
    let text = vtu_string(
        &state.pos,
        &[
            PointField::Vector3("velocity", &state.vel),
            PointField::Scalar("pressure", &p),
            PointField::Scalar("density", &state.rho),
            PointField::Id("id", &state.id),
        ],
    );
    let path = snap_dir.join(&name);
    atomic_write(&path, text.as_bytes()).map_err(io(&path))?;
    pvd.push(state.t, format!("snapshots/{name}"));
    let pp = out.join("snapshots.pvd");
    pvd.write(&pp, &[]).map_err(io(&pp))
}
