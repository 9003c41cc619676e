//! Reports: the paper's Table I and figures (§V) from a sweep's directory, and the plots of one
//! run. Reads only what runs wrote (`case.toml`, `summary.json`, `energy.csv`, `reference.csv`,
//! snapshots); never re-runs anything.

use crate::plots::{Line, LinePlot};
use crate::run_data::{ReportError, RunData, TableRow, dec, input, line, plot};
use crate::run_plots::particle_plots;
use sph_energy::apps::standing_wave::paper_table1;
use sph_energy::output::atomic_write;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "–".into()
    }
}

/// What [`report`] wrote.
#[derive(Debug, Clone)]
pub struct Report {
    /// `DIR/report/`.
    pub dir: PathBuf,
    /// Every file written (figures as PNG and SVG).
    pub files: Vec<PathBuf>,
    /// What the reader should know (runs left out, end times that are not the paper's).
    pub warnings: Vec<String>,
}

/// The completed runs of a sweep directory. With `DIR/sweep.toml` every run of its matrix must
/// be there and completed, or the missing ones are named (an error unless `allow_missing`, then
/// a warning); without it, every subdirectory with a run in it is taken, and those that are not
/// completed standing-wave runs are named in the warnings.
fn collect_runs(
    dir: &Path,
    allow_missing: bool,
) -> Result<(Vec<RunData>, Vec<String>), ReportError> {
    use sph_energy::study::RunState;
    use sph_energy::study::matrix::{Matrix, runs, state};
    let mut warnings = Vec::new();
    let mut found = Vec::new();
    let matrix_path = dir.join("sweep.toml");
    if matrix_path.is_file() {
        let text = std::fs::read_to_string(&matrix_path).map_err(|e| input(&matrix_path, e))?;
        let matrix: Matrix = toml::from_str(&text).map_err(|e| input(&matrix_path, e))?;
        let specs = runs(&matrix, dir).map_err(|e| input(&matrix_path, e))?;
        let mut missing = Vec::new();
        for spec in &specs {
            match state(spec) {
                RunState::Completed => found.push(RunData::load_wave(&spec.dir)?),
                st => missing.push(format!(
                    "Re = {}, ε = {} ({}: {})",
                    spec.re,
                    spec.eps,
                    spec.dir.display(),
                    match st {
                        RunState::Missing => "not run",
                        RunState::Changed => "a different case",
                        _ => "not completed",
                    }
                )),
            }
        }
        if !missing.is_empty() {
            let msg = format!(
                "{} of the {} runs of sweep.toml are missing: {}",
                missing.len(),
                specs.len(),
                missing.join("; ")
            );
            if !allow_missing || found.is_empty() {
                return Err(input(
                    dir,
                    format!(
                        "{msg} (run `sph-energy sweep` to complete them, or pass --allow-missing)"
                    ),
                ));
            }
            warnings.push(msg);
        }
    } else {
        let entries = std::fs::read_dir(dir).map_err(|e| input(dir, e))?;
        let mut subdirs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("case.toml").is_file())
            .collect();
        subdirs.sort();
        for d in subdirs {
            match RunData::load_wave(&d) {
                Ok(r) => found.push(r),
                Err(e) => warnings.push(format!("{e}: left out")),
            }
        }
        if found.is_empty() {
            return Err(input(
                dir,
                "no completed standing-wave run in this directory",
            ));
        }
    }
    for r in &found {
        let paper = sph_energy::apps::standing_wave::paper_t_final_over_t_lin(r.wave().re);
        let t_f = r.done().t_end / r.wave().t_lin;
        if let Some(p) = paper
            && (t_f - p).abs() > 1e-6 * p
        {
            warnings.push(format!(
                "Re = {}, ε = {} ran to t_f = {t_f:.4} T_lin, not the paper's {p} T_lin: its Q \
                 is not the one of the paper's Table I printed beside it",
                r.wave().re,
                r.wave().eps
            ));
        }
    }
    found.sort_by(|a, b| {
        (a.wave().re, a.wave().eps)
            .partial_cmp(&(b.wave().re, b.wave().eps))
            .expect("finite parameters")
    });
    Ok((found, warnings))
}

/// The report of a sweep directory, written into `DIR/report/` atomically (into a temporary
/// folder renamed at the end, so a failed report leaves the previous one whole).
pub fn report(dir: &Path, allow_missing: bool) -> Result<Report, ReportError> {
    let study = match sph_energy::study::read_study(dir) {
        Some(Ok(s)) => Some(s),
        Some(Err(e)) => return Err(input(&dir.join(sph_energy::study::STUDY_FILE), e)),
        None => None,
    };
    let (runs, mut warnings) = match &study {
        Some(_) => (Vec::new(), Vec::new()),
        None => collect_runs(dir, allow_missing)?,
    };
    let final_dir = dir.join("report");
    let out = dir.join(format!(".report.tmp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).map_err(|source| ReportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let result = match &study {
        Some(s) => crate::study_report::write_study_report(dir, s, allow_missing, &out)
            .map(|(_, w)| warnings = w),
        None => write_report(&runs, &warnings, &out),
    };
    if let Err(e) = result {
        let _ = std::fs::remove_dir_all(&out);
        return Err(e);
    }
    publish(&out, &final_dir)?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&final_dir)
        .map_err(|e| input(&final_dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    files.sort();
    Ok(Report {
        dir: final_dir,
        files,
        warnings,
    })
}

/// Replace `to` by the folder `from` (the old one moved aside first, removed after).
fn publish(from: &Path, to: &Path) -> Result<(), ReportError> {
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |source| ReportError::Io { path, source }
    };
    let old = to.with_file_name(format!(".report.old-{}", std::process::id()));
    let had_old = std::fs::symlink_metadata(to).is_ok();
    if had_old {
        std::fs::rename(to, &old).map_err(io(to))?;
    }
    std::fs::rename(from, to).map_err(io(to))?;
    if had_old {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(())
}

/// ΔE_FS both ways, the paper's forms and (where the run has them) the second-order forms of
/// docs/theory.md §7.3, and linear theory.
fn fs_lines(r: &RunData) -> Vec<Line> {
    let mut v = vec![
        line(
            "direct, MLS (IV.36)",
            r.normalised(dec!(de_fs_mls)),
            0,
            false,
        ),
        line(
            "subtraction (IV.37)",
            r.normalised(dec!(de_fs_sub)),
            1,
            false,
        ),
    ];
    if r.has_q() {
        v.push(line(
            "direct, on the surface (Q)",
            r.normalised(dec!(de_fs_q)),
            2,
            false,
        ));
        v.push(line(
            "subtraction, ΔE_D+B − ΔE_ω^Q",
            r.normalised(dec!(de_fs_sub_q)),
            3,
            false,
        ));
    }
    if r.reference.is_some() {
        v.push(line(
            "linear theory",
            r.reference_series(|r| r.de_fs),
            5,
            true,
        ));
    }
    v
}

/// Write every file of the report of `runs` into `out`.
fn write_report(runs: &[RunData], warnings: &[String], out: &Path) -> Result<(), ReportError> {
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |source| ReportError::Io { path, source }
    };
    let rows: Vec<TableRow> = runs.iter().map(|r| r.table_row()).collect();
    let mut res: Vec<f64> = rows.iter().map(|r| r.re).collect();
    res.dedup();
    let mut epss: Vec<f64> = rows.iter().map(|r| r.eps).collect();
    epss.sort_by(f64::total_cmp);
    epss.dedup();
    let p = out.join("table1.csv");
    atomic_write(&p, table_csv(&rows).as_bytes()).map_err(io(&p))?;
    let md = table_md(&rows, &res, &epss);
    let p = out.join("table1.md");
    atomic_write(&p, md.as_bytes()).map_err(io(&p))?;
    let mut figures = re_figures(runs, &res, out)?;
    figures.push(fig11(&rows, &res, &epss, out)?);
    for r in runs {
        let prefix = format!("Re{}_eps{}_", r.wave().re, r.wave().eps);
        for f in particle_plots(r, out, &prefix, &[])? {
            figures.push((
                format!("vorticity, Re = {}, ε = {}", r.wave().re, r.wave().eps),
                f,
            ));
        }
    }
    let (rmd, html) = documents(runs, &rows, warnings, &md, &figures);
    let p = out.join("report.md");
    atomic_write(&p, rmd.as_bytes()).map_err(io(&p))?;
    let p = out.join("report.html");
    atomic_write(&p, html.as_bytes()).map_err(io(&p))?;
    Ok(())
}

/// table1.csv: one row per run.
fn table_csv(rows: &[TableRow]) -> String {
    let mut csv = String::from(
        "Re,eps,resolution,t_f_over_T_lin,Q,paper_Q,E_M_over_E_M0,dE_C_over_E_M0,residual,dE_omega_over_E_M0,enstrophy_share,reference_enstrophy_share,fs_mismatch,enstrophy_share_q,fs_mismatch_q,wall_seconds\n",
    );
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{:.4},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:.1}",
            r.re,
            r.eps,
            r.resolution,
            r.t_f,
            r.q,
            paper_table1(r.re, r.eps)
                .map(|v| format!("{v:e}"))
                .unwrap_or_default(),
            r.e_m,
            r.e_c,
            r.residual,
            r.de_omega,
            r.share,
            r.ref_share,
            r.fs_mismatch,
            r.share_q,
            r.fs_mismatch_q,
            r.wall_seconds
        );
    }
    csv
}

/// table1.md: Table I (Re × ε, the paper's values beside) and the parts of each run's Q.
fn table_md(rows: &[TableRow], res: &[f64], epss: &[f64]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Table I: [E_M0 − |ΔE_D+B(t_f)|]/E_M0 at H/Δx = {} (paper's value in parentheses)\n",
        rows[0].resolution
    );
    let _ = write!(md, "| Re | t_f/T_lin |");
    for e in epss {
        let _ = write!(md, " ε = {e} |");
    }
    let _ = write!(md, "\n|---|---|");
    for _ in epss {
        md.push_str("---|");
    }
    md.push('\n');
    for re in res {
        let tf = rows
            .iter()
            .find(|r| r.re == *re)
            .map(|r| r.t_f)
            .unwrap_or(f64::NAN);
        let _ = write!(md, "| {re} | {tf:.1} |");
        for e in epss {
            match rows.iter().find(|r| r.re == *re && r.eps == *e) {
                Some(r) => {
                    let paper = paper_table1(*re, *e)
                        .map(|v| format!(" ({v:.1e})"))
                        .unwrap_or_default();
                    let _ = write!(md, " {:.2e}{paper} |", r.q);
                }
                None => md.push_str(" – |"),
            }
        }
        md.push('\n');
    }
    let _ = writeln!(
        md,
        "\nParts (docs/theory.md §5.5: Q = E_M/E_M0 + ΔE_C/E_M0 + residual), the enstrophy share and the free-surface check (Q: the second-order forms of docs/theory.md §7.3, quadratic MLS and the surface integral on the surface, beside the paper's forms):\n\n| Re | ε | Q | E_M(t_f)/E_M0 | ΔE_C(t_f)/E_M0 | residual | ΔE_ω/E_M0 | ΔE_ω/ΔE_D+B | linear ΔE_ω/ΔE_D | \\|ΔE_FS^MLS − ΔE_FS^sub\\|/\\|ΔE_FS^sub\\| | ΔE_ω^Q/ΔE_D+B | FS mismatch, Q forms | wall s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.4} | {:.0} |",
            r.re,
            r.eps,
            fmt(r.q),
            fmt(r.e_m),
            fmt(r.e_c),
            fmt(r.residual),
            fmt(r.de_omega),
            r.share,
            r.ref_share,
            r.fs_mismatch,
            r.share_q,
            r.fs_mismatch_q,
            r.wall_seconds
        );
    }
    md
}

/// The figures of each Re: E_K(t) and ΔE_ω(t) of its runs against linear theory, and ΔE_FS both
/// ways for each run.
fn re_figures(
    runs: &[RunData],
    res: &[f64],
    out: &Path,
) -> Result<Vec<(String, PathBuf)>, ReportError> {
    let mut figures: Vec<(String, PathBuf)> = Vec::new();
    for re in res {
        let group: Vec<&RunData> = runs.iter().filter(|r| r.wave().re == *re).collect();
        let mut ek = Vec::new();
        let mut om = Vec::new();
        for (c, r) in group.iter().enumerate() {
            ek.push(line(
                format!("SPH ε = {}", r.wave().eps),
                r.normalised(|r| r.e_k),
                c,
                false,
            ));
            om.push(line(
                format!("SPH ε = {}", r.wave().eps),
                r.normalised(dec!(de_omega)),
                c,
                false,
            ));
        }
        if let Some(r) = group.first() {
            ek.push(line(
                "linear theory",
                r.reference_series(|r| r.e_k),
                5,
                true,
            ));
            om.push(line(
                "linear theory",
                r.reference_series(|r| r.de_omega),
                5,
                true,
            ));
        }
        let f = plot(
            &out.join(format!("kinetic_energy_Re{re}")),
            &LinePlot {
                title: format!("Kinetic energy, Re = {re} (paper Figs 3, 5, 7, 9)"),
                x_label: "t / T_lin".into(),
                y_label: "E_K / E_M0".into(),
                lines: ek,
                log10_x: false,
                x_ticks: None,
                note: None,
            },
        )?;
        figures.push((format!("E_K(t), Re = {re}"), f));
        let f = plot(
            &out.join(format!("enstrophy_Re{re}")),
            &LinePlot {
                title: format!("Enstrophy dissipation, Re = {re} (paper Figs 3, 5, 7, 9)"),
                x_label: "t / T_lin".into(),
                y_label: "ΔE_ω / E_M0".into(),
                lines: om,
                log10_x: false,
                x_ticks: None,
                note: None,
            },
        )?;
        figures.push((format!("ΔE_ω(t), Re = {re}"), f));
        for r in &group {
            let f = plot(
                &out.join(format!("free_surface_Re{re}_eps{}", r.wave().eps)),
                &LinePlot {
                    title: format!(
                        "Free-surface dissipation, Re = {re}, ε = {} (paper Figs 6, 10)",
                        r.wave().eps
                    ),
                    x_label: "t / T_lin".into(),
                    y_label: "ΔE_FS / E_M0".into(),
                    lines: fs_lines(r),
                    log10_x: false,
                    x_ticks: None,
                    note: None,
                },
            )?;
            figures.push((
                format!("ΔE_FS both ways, Re = {re}, ε = {}", r.wave().eps),
                f,
            ));
        }
    }
    Ok(figures)
}

/// Fig. 11: the final ΔE_ω over Re for each ε, linear theory dashed.
fn fig11(
    rows: &[TableRow],
    res: &[f64],
    epss: &[f64],
    out: &Path,
) -> Result<(String, PathBuf), ReportError> {
    let mut lines = Vec::new();
    for (c, e) in epss.iter().enumerate() {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.eps == *e)
            .map(|r| (r.re.log10(), r.de_omega))
            .collect();
        lines.push(Line {
            label: format!("SPH ε = {e}"),
            points: pts,
            color: c,
            dashed: false,
            markers: true,
        });
    }
    let mut reference: Vec<(f64, f64)> = Vec::new();
    for re in res {
        if let Some(r) = rows.iter().find(|r| r.re == *re) {
            reference.push((re.log10(), r.ref_de_omega));
        }
    }
    lines.push(Line {
        label: "linear theory".into(),
        points: reference,
        color: 5,
        dashed: true,
        markers: true,
    });
    let f = plot(
        &out.join("fig11_final_enstrophy"),
        &LinePlot {
            title: "ΔE_ω(t_f) over Re and ε (paper Fig. 11)".into(),
            x_label: "Re".into(),
            y_label: "ΔE_ω(t_f) / E_M0".into(),
            lines,
            log10_x: true,
            x_ticks: Some(res.to_vec()),
            note: None,
        },
    )?;
    Ok(("ΔE_ω(t_f) over Re and ε (Fig. 11)".into(), f))
}

/// report.md and report.html: the parameters, any warnings, the tables and the figures.
fn documents(
    runs: &[RunData],
    rows: &[TableRow],
    warnings: &[String],
    md: &str,
    figures: &[(String, PathBuf)],
) -> (String, String) {
    let c = &runs[0].case;
    let start = match runs[0].wave().init {
        sph_energy::analytic::InitKind::NormalMode => "the damped normal mode (IC-N)",
        sph_energy::analytic::InitKind::Irrotational => "the irrotational start (IC-I)",
    };
    let params = format!(
        "H/Δx = {}, h/Δx = {}, c0 = {} √(gH), C_a = {}, C_ν = {}, started from {start}, {} runs, total wall time {:.0} s",
        rows[0].resolution,
        c.particles.h_over_dx,
        c.fluid.c0,
        c.time.courant_acoustic,
        c.time.courant_viscous,
        runs.len(),
        rows.iter().map(|r| r.wall_seconds).sum::<f64>()
    );
    let warning_md: String = warnings
        .iter()
        .map(|w| format!("> **Note.** {w}\n\n"))
        .collect();
    let mut rmd = format!(
        "# Energy decomposition of the viscous standing wave\n\nReproduction of Colagrossi, Bouscasse & Souto-Iglesias §V with sph-energy.\n\n{params}.\n\n{warning_md}{md}\n## Figures\n\n"
    );
    let mut html = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>sph-energy report</title><style>body{{font-family:sans-serif;max-width:1000px;margin:auto}} table{{border-collapse:collapse}} td,th{{border:1px solid #999;padding:3px 6px;text-align:right;white-space:nowrap}} img{{max-width:100%}}</style></head><body>\n<h1>Energy decomposition of the viscous standing wave</h1>\n<p>Reproduction of Colagrossi, Bouscasse &amp; Souto-Iglesias §V with sph-energy.</p>\n<p>{params}.</p>\n<table><tr><th>Re</th><th>ε</th><th>t_f/T_lin</th><th>Q</th><th>paper Q</th><th>E_M/E_M0</th><th>ΔE_C/E_M0</th><th>residual</th><th>ΔE_ω/E_M0</th><th>ΔE_ω/ΔE_D+B</th><th>linear share</th><th>FS mismatch</th><th>share, Q</th><th>FS mismatch, Q</th></tr>\n"
    );
    for r in rows {
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.4}</td></tr>",
            r.re,
            r.eps,
            r.t_f,
            fmt(r.q),
            paper_table1(r.re, r.eps).map(fmt).unwrap_or_default(),
            fmt(r.e_m),
            fmt(r.e_c),
            fmt(r.residual),
            fmt(r.de_omega),
            r.share,
            r.ref_share,
            r.fs_mismatch,
            r.share_q,
            r.fs_mismatch_q
        );
    }
    html.push_str("</table>\n");
    for (caption, f) in figures {
        let name = f.file_name().expect("file").to_string_lossy();
        let _ = writeln!(rmd, "### {caption}\n\n![{caption}]({name})\n");
        let _ = writeln!(
            html,
            "<h3>{caption}</h3>\n<img src=\"{name}\" alt=\"{caption}\">"
        );
    }
    html.push_str("</body></html>\n");
    (rmd, html)
}
