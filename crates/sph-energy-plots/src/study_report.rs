//! The report of a study of any case (`sph-energy sweep --case FILE --vary …`, then `report
//! DIR`): per run the varied values and the response, as a table (response.csv, response.md)
//! and figures. For a harmonically driven tank the response is that of the last whole drive
//! period: the equivalent damper c_eq = W/(π ω A²) and the first harmonic of the fluid's force
//! (or moment) on the tank, against ω; for any case the budget's terms at the end (ΔE_D+B, the
//! wall pressure work, ΔE_δ) and the worst residual, against the first varied value.

use crate::plots::LinePlot;
use crate::run_data::{ReportError, RunData, input, line, plot};
use sph_energy::analytic::sloshing::first_harmonic;
use sph_energy::output::atomic_write;
use sph_energy::study::RunState;
use sph_energy::study::{Study, StudyRun, state};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The response of one run.
#[derive(Debug, Clone)]
pub struct Response {
    /// The varied values, in the study's order.
    pub values: Vec<f64>,
    /// The drive's angular frequency 2π/T (NaN without a harmonic drive).
    pub omega: f64,
    /// From summary.json's last_cycle (NaN without one).
    pub c_eq: f64,
    pub work_in: f64,
    pub dissipated: f64,
    /// The first harmonic of the fluid's force (moment for roll) at ω over the last period:
    /// amplitude and phase relative to the drive's sin ωt (degrees).
    pub force_amplitude: f64,
    pub force_phase_deg: f64,
    pub de_db: f64,
    pub de_wall: f64,
    pub de_delta: f64,
    pub max_abs_residual: f64,
    /// Every quantity of the run at its end, for the convergence table.
    pub quantities: Vec<(String, f64)>,
}

fn response(run: &RunData, values: Vec<f64>) -> Response {
    let s = run.summary.as_ref().expect("a completed run");
    let last = run.energy.last();
    let cycle = s.tank.as_ref().and_then(|t| t.last_cycle.clone());
    let drive = run.case.tank.as_ref().and_then(|t| t.harmonic_drive());
    let omega = drive.map_or(f64::NAN, |(_, _, p)| 2.0 * std::f64::consts::PI / p);
    let (mut amp, mut phase) = (f64::NAN, f64::NAN);
    if let (Some(c), Some((dof, _, _))) = (&cycle, drive) {
        let win: Vec<(f64, f64)> = run
            .energy
            .iter()
            .filter(|r| r.t >= c.t_start - 1e-9 && r.t <= c.t_end + 1e-9)
            .filter_map(|r| {
                let t = r.tank?;
                Some((
                    r.t,
                    match dof {
                        "surge" => t.f_x,
                        "heave" => t.f_z,
                        _ => t.moment,
                    },
                ))
            })
            .collect();
        if win.len() >= 8 {
            let (t, y): (Vec<f64>, Vec<f64>) = win.into_iter().unzip();
            let (a, b) = first_harmonic(&t, &y, omega, None);
            amp = a.hypot(b);
            phase = a.atan2(b).to_degrees();
        }
    }
    Response {
        values,
        omega,
        c_eq: cycle.as_ref().map_or(f64::NAN, |c| c.c_eq),
        work_in: cycle.as_ref().map_or(f64::NAN, |c| c.work_in),
        dissipated: cycle.as_ref().map_or(f64::NAN, |c| c.dissipated),
        force_amplitude: amp,
        force_phase_deg: phase,
        de_db: last.map_or(f64::NAN, |r| r.de_db),
        de_wall: last.map_or(f64::NAN, |r| r.de_wall),
        de_delta: last.map_or(f64::NAN, |r| r.extras.map_or(0.0, |x| x.de_delta)),
        max_abs_residual: s.max_abs_residual,
        quantities: crate::convergence::quantities(
            run,
            cycle.as_ref().map_or(f64::NAN, |c| c.c_eq),
            amp,
        ),
    }
}

/// For a surging rectangular tank (no solid, the liquid a block across the whole box), the
/// linear potential solution of the force amplitude M A ω² |F/(−M a)| over the study's ω range
/// (eq. 10.10, the modes' viscous damping included), dashed.
fn linear_force(run: &RunData, rows: &[&Response]) -> Option<crate::plots::Line> {
    let c = &run.case;
    let (dof, amp, _) = c.tank.as_ref()?.harmonic_drive()?;
    let (bx, bz) = (c.particles.block_x?, c.particles.block_z?);
    let full_width = (bx[0] - c.domain.x[0]).abs() < 1e-9 && (bx[1] - c.domain.x[1]).abs() < 1e-9;
    if dof != "surge" || !c.solids.is_empty() || !c.regions.is_empty() || !full_width {
        return None;
    }
    let tank = sph_energy::analytic::sloshing::RectTank {
        breadth: bx[1] - bx[0],
        depth: bz[1] - bz[0],
        g: c.fluid.gravity[1].abs(),
        nu: c.fluid.nu,
        rho: c.fluid.rho0,
    };
    let (w0, w1) = (rows.first()?.omega, rows.last()?.omega);
    if !(w0.is_finite() && w1 > w0) {
        return None;
    }
    let pts = (0..=400)
        .map(|k| {
            let w = w0 + (w1 - w0) * k as f64 / 400.0;
            let (re, im) = tank.force_ratio(w, 100, true);
            (w, tank.mass() * amp * w * w * re.hypot(im))
        })
        .collect();
    Some(line("linear potential theory", pts, 1, true))
}

impl Response {
    /// The response's numbers in the tables' column order (after the varied values).
    fn numbers(&self) -> [f64; 10] {
        [
            self.omega,
            self.c_eq,
            self.work_in,
            self.dissipated,
            self.force_amplitude,
            self.force_phase_deg,
            self.de_db,
            self.de_wall,
            self.de_delta,
            self.max_abs_residual,
        ]
    }
}

fn cell(v: f64) -> String {
    if v.is_finite() {
        sph_energy::text::sig(v, 6)
    } else {
        String::new()
    }
}

/// Write the study report of `dir` (which holds study.toml) into `out`: the files written and
/// the warnings (runs left out).
pub(crate) fn write_study_report(
    dir: &Path,
    study: &Study,
    allow_missing: bool,
    out: &Path,
) -> Result<(Vec<PathBuf>, Vec<String>), ReportError> {
    let study_path = dir.join(sph_energy::study::STUDY_FILE);
    let runs = study.runs(dir).map_err(|e| input(&study_path, e))?;
    let (rows, first, warnings) = completed_runs(dir, &runs, allow_missing)?;
    let keys: Vec<&str> = study.vary.iter().map(|v| v.key.as_str()).collect();
    let e_unit = first.unit("energy");
    let mut files = Vec::new();
    // response.csv: one row per run
    let mut csv = format!(
        "{},omega,c_eq,work_in,dissipated,force_amplitude,force_phase_deg,dE_DB,dE_wall,dE_delta,max_abs_residual\n",
        keys.join(",")
    );
    for r in &rows {
        let vals: Vec<String> = r.values.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(
            csv,
            "{},{}",
            vals.join(","),
            r.numbers().map(cell).join(",")
        );
    }
    let p = out.join("response.csv");
    atomic_write(&p, csv.as_bytes()).map_err(|e| input(&p, e))?;
    files.push(p);
    let figures = figures(&rows, &first, &keys, out)?;
    let md = response_md(&rows, &keys);
    let p = out.join("response.md");
    atomic_write(&p, md.as_bytes()).map_err(|e| input(&p, e))?;
    files.push(p);
    let mut report = format!(
        "# Study of {}\n\nVaried: {}. Energies in {e_unit}; the response of a driven tank is that of its last whole drive period (summary.json's last_cycle).\n\n{md}\n",
        first.case.name,
        study
            .vary
            .iter()
            .map(|v| format!("`{}` = {:?}", v.key, v.values))
            .collect::<Vec<_>>()
            .join(", "),
    );
    for w in &warnings {
        let _ = writeln!(report, "> {w}\n");
    }
    if keys[0] == RESOLUTION_KEY {
        files.push(convergence_section(&rows, out, &mut report)?);
    }
    for (caption, f) in &figures {
        let name = f.file_name().unwrap().to_string_lossy();
        let _ = writeln!(report, "## {caption}\n\n![{caption}]({name})\n");
        files.push(f.clone());
        files.push(crate::plots::with_suffix(&f.with_extension(""), "svg"));
    }
    let p = out.join("report.md");
    atomic_write(&p, report.as_bytes()).map_err(|e| input(&p, e))?;
    files.push(p);
    Ok((files, warnings))
}

/// The responses of the study's completed runs, the first run's data and the warnings; missing
/// runs are an error unless `allow_missing` (and one run at least is there).
fn completed_runs(
    dir: &Path,
    runs: &[StudyRun],
    allow_missing: bool,
) -> Result<(Vec<Response>, RunData, Vec<String>), ReportError> {
    let mut warnings = Vec::new();
    let mut missing = Vec::new();
    let mut rows = Vec::new();
    let mut first: Option<RunData> = None;
    for r in runs {
        if state(r) == RunState::Completed {
            let data = RunData::load(&r.dir)?;
            rows.push(response(&data, r.values.clone()));
            first.get_or_insert(data);
        } else {
            missing.push(r.dir.display().to_string());
        }
    }
    if !missing.is_empty() {
        let msg = format!(
            "{} of the {} runs of the study are missing or not completed: {}",
            missing.len(),
            runs.len(),
            missing.join("; ")
        );
        if !allow_missing || rows.is_empty() {
            return Err(input(
                dir,
                format!(
                    "{msg} (run the same `sph-energy sweep --case …` to complete them, or pass --allow-missing)"
                ),
            ));
        }
        warnings.push(msg);
    }
    Ok((rows, first.expect("at least one run"), warnings))
}

/// The key whose study is a convergence study.
pub const RESOLUTION_KEY: &str = "particles.dx";

/// A study over Δx: convergence.csv, and its table in the report.
fn convergence_section(
    rows: &[Response],
    out: &Path,
    report: &mut String,
) -> Result<PathBuf, ReportError> {
    use crate::convergence as cv;
    let h: Vec<f64> = rows.iter().map(|r| r.values[0]).collect();
    let per_run: Vec<Vec<(String, f64)>> = rows.iter().map(|r| r.quantities.clone()).collect();
    let table = cv::rows(&h, &per_run);
    let p = out.join("convergence.csv");
    atomic_write(&p, cv::csv(&h, &table).as_bytes()).map_err(|e| input(&p, e))?;
    let converged = table
        .iter()
        .filter(|r| r.estimate.verdict == cv::Verdict::Converged)
        .count();
    let _ = writeln!(
        report,
        "## Convergence with Δx\n\n{converged} of the {} quantities converged (convergence.csv).\n\n{}",
        table.len(),
        cv::markdown(&h, &table)
    );
    Ok(p)
}

/// The study's figures: c_eq(ω) and the force's first harmonic for a driven tank, and the
/// budget's terms at the end of each run.
fn figures(
    rows: &[Response],
    first: &RunData,
    keys: &[&str],
    out: &Path,
) -> Result<Vec<(&'static str, PathBuf)>, ReportError> {
    let driven = rows.iter().any(|r| r.c_eq.is_finite());
    // the figures: against ω for a driven tank, else against the first varied value
    let x_of = |r: &Response| if driven { r.omega } else { r.values[0] };
    let x_label = if driven {
        "ω (drive's angular frequency)".to_string()
    } else {
        keys[0].to_string()
    };
    let mut sorted: Vec<&Response> = rows.iter().collect();
    sorted.sort_by(|a, b| x_of(a).total_cmp(&x_of(b)));
    let axis = Abscissa {
        xs: sorted.iter().map(|r| x_of(r)).collect(),
        sorted,
        label: x_label,
    };
    let mut figures = Vec::new();
    if driven {
        driven_figures(&axis, first, out, &mut figures)?;
    }
    let e = |name: &str, f: fn(&Response) -> f64, colour: usize| {
        marked(line(name, axis.series(f), colour, false))
    };
    figures.push((
        "The budget's terms at the end of each run",
        plot(
            &out.join("budget"),
            &LinePlot {
                title: format!("Where the energy went, {}", first.case.name),
                x_label: axis.label.clone(),
                y_label: first.axis("ΔE", "energy"),
                lines: vec![
                    e("ΔE_D+B (viscous)", |r| r.de_db, 4),
                    e("ΔE_wall (wall pressure work)", |r| r.de_wall, 5),
                    e("ΔE_δ (density diffusion)", |r| r.de_delta, 6),
                ],
                ..LinePlot::default()
            },
        )?,
    ));
    Ok(figures)
}

/// The runs in the order of the figures' x axis, with their abscissae.
struct Abscissa<'a> {
    sorted: Vec<&'a Response>,
    xs: Vec<f64>,
    label: String,
}

impl Abscissa<'_> {
    fn series(&self, f: fn(&Response) -> f64) -> Vec<(f64, f64)> {
        self.xs
            .iter()
            .zip(&self.sorted)
            .map(|(&x, r)| (x, f(r)))
            .collect()
    }
}

fn marked(mut l: crate::plots::Line) -> crate::plots::Line {
    l.markers = true;
    l
}

/// A driven tank's figures: the equivalent damper and the force's first harmonic against ω.
fn driven_figures(
    axis: &Abscissa,
    first: &RunData,
    out: &Path,
    figures: &mut Vec<(&'static str, PathBuf)>,
) -> Result<(), ReportError> {
    let e_unit = first.unit("energy");
    figures.push((
        "The equivalent damper of the last drive period",
        plot(
            &out.join("c_eq"),
            &LinePlot {
                title: format!("Equivalent damping, {}", first.case.name),
                x_label: axis.label.clone(),
                y_label: "c_eq = W/(π ω A²)".into(),
                lines: vec![marked(line("c_eq", axis.series(|r| r.c_eq), 0, false))],
                note: Some(format!(
                    "Work per cycle W in {e_unit} over each run's last drive period (a \
                     steady state only where the run is long enough); A the drive's amplitude"
                )),
                ..LinePlot::default()
            },
        )?,
    ));
    let mut lines = vec![marked(line(
        "first harmonic at ω",
        axis.series(|r| r.force_amplitude),
        1,
        false,
    ))];
    if let Some(reference) = linear_force(first, &axis.sorted) {
        lines.push(reference);
    }
    figures.push((
        "The first harmonic of the fluid's force on the tank",
        plot(
            &out.join("force"),
            &LinePlot {
                title: format!("Force response, {}", first.case.name),
                x_label: axis.label.clone(),
                y_label: first.axis("|F|", "force"),
                lines,
                ..LinePlot::default()
            },
        )?,
    ));
    Ok(())
}

/// response.md: one row per run.
fn response_md(rows: &[Response], keys: &[&str]) -> String {
    let mut md = format!(
        "| {} | ω | c_eq | W per cycle | dissipated | force amplitude | phase (°) | ΔE_D+B | ΔE_wall | ΔE_δ | max residual |\n|{}\n",
        keys.join(" | "),
        "---|".repeat(keys.len() + 10)
    );
    for r in rows {
        let vals: Vec<String> = r.values.iter().map(|v| v.to_string()).collect();
        let cells = r.numbers().map(|v| {
            if v.is_finite() {
                sph_energy::text::sig(v, 4)
            } else {
                "–".into()
            }
        });
        let _ = writeln!(md, "| {} | {} |", vals.join(" | "), cells.join(" | "));
    }
    md
}
