//! Reports: the paper's Table I and figures (§V) from a sweep's directory, and the plots of one
//! run. Reads only what runs wrote (`case.toml`, `summary.json`, `energy.csv`, `reference.csv`,
//! snapshots); never re-runs anything.

use crate::plots::{Legend, Line, LinePlot};
use crate::run_data::{ReportError, RunData, TableRow, dec, input, line, plot};
use crate::run_plots::vorticity_plots;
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

/// The report of a sweep directory (every subdirectory holding a completed standing-wave run),
/// written into `DIR/report/`. Returns the files written.
pub fn report(dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let mut runs = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|e| input(dir, e))?;
    let mut subdirs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("summary.json").is_file())
        .collect();
    subdirs.sort();
    for d in subdirs {
        let r = RunData::load(&d)?;
        if r.summary.status == "completed" {
            runs.push(r);
        }
    }
    if runs.is_empty() {
        return Err(input(
            dir,
            "no completed standing-wave run in this directory",
        ));
    }
    runs.sort_by(|a, b| {
        (a.meta.re, a.meta.eps)
            .partial_cmp(&(b.meta.re, b.meta.eps))
            .expect("finite parameters")
    });
    let out = dir.join("report");
    std::fs::create_dir_all(&out).map_err(|source| ReportError::Io {
        path: out.display().to_string(),
        source,
    })?;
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

    // table1.csv
    let mut csv = String::from(
        "Re,eps,resolution,t_f_over_T_lin,Q,paper_Q,E_M_over_E_M0,dE_C_over_E_M0,residual,dE_omega_over_E_M0,enstrophy_share,reference_enstrophy_share,fs_mismatch,wall_seconds\n",
    );
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{:.4},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:.1}",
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
            r.wall_seconds
        );
    }
    let p = out.join("table1.csv");
    atomic_write(&p, csv.as_bytes()).map_err(io(&p))?;

    // table1.md
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Table I: [E_M0 − |ΔE_D+B(t_f)|]/E_M0 at H/Δx = {} (paper's value in parentheses)\n",
        rows[0].resolution
    );
    let _ = write!(md, "| Re | t_f/T_lin |");
    for e in &epss {
        let _ = write!(md, " ε = {e} |");
    }
    let _ = write!(md, "\n|---|---|");
    for _ in &epss {
        md.push_str("---|");
    }
    md.push('\n');
    for re in &res {
        let tf = rows
            .iter()
            .find(|r| r.re == *re)
            .map(|r| r.t_f)
            .unwrap_or(f64::NAN);
        let _ = write!(md, "| {re} | {tf:.1} |");
        for e in &epss {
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
        "\nParts (docs/theory.md §5.5: Q = E_M/E_M0 + ΔE_C/E_M0 + residual), the enstrophy share and the free-surface check:\n\n| Re | ε | Q | E_M(t_f)/E_M0 | ΔE_C(t_f)/E_M0 | residual | ΔE_ω/E_M0 | ΔE_ω/ΔE_D+B | linear ΔE_ω/ΔE_D | \\|ΔE_FS^MLS − ΔE_FS^sub\\|/\\|ΔE_FS^sub\\| | wall s |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.0} |",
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
            r.wall_seconds
        );
    }
    let p = out.join("table1.md");
    atomic_write(&p, md.as_bytes()).map_err(io(&p))?;

    // figures
    let mut figures: Vec<(String, PathBuf)> = Vec::new();
    for re in &res {
        let group: Vec<&RunData> = runs.iter().filter(|r| r.meta.re == *re).collect();
        let mut ek = Vec::new();
        let mut om = Vec::new();
        for (c, r) in group.iter().enumerate() {
            ek.push(line(
                format!("SPH ε = {}", r.meta.eps),
                r.normalised(|r| r.e_k),
                c,
                false,
            ));
            om.push(line(
                format!("SPH ε = {}", r.meta.eps),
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
                legend: Legend::default(),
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
                legend: Legend::LowerLeft,
            },
        )?;
        figures.push((format!("ΔE_ω(t), Re = {re}"), f));
        for r in &group {
            let f = plot(
                &out.join(format!("free_surface_Re{re}_eps{}", r.meta.eps)),
                &LinePlot {
                    title: format!(
                        "Free-surface dissipation, Re = {re}, ε = {} (paper Figs 6, 10)",
                        r.meta.eps
                    ),
                    x_label: "t / T_lin".into(),
                    y_label: "ΔE_FS / E_M0".into(),
                    lines: vec![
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
                            true,
                        ),
                    ],
                    log10_x: false,
                    legend: Legend::LowerLeft,
                },
            )?;
            figures.push((format!("ΔE_FS both ways, Re = {re}, ε = {}", r.meta.eps), f));
        }
    }
    // Fig. 11: final ΔE_ω over Re for each ε, linear theory dashed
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
    for re in &res {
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
            legend: Legend::LowerRight,
        },
    )?;
    figures.push(("ΔE_ω(t_f) over Re and ε (Fig. 11)".into(), f));
    for r in &runs {
        let prefix = format!("Re{}_eps{}_", r.meta.re, r.meta.eps);
        for f in vorticity_plots(r, &out, &prefix)? {
            figures.push((
                format!("vorticity, Re = {}, ε = {}", r.meta.re, r.meta.eps),
                f,
            ));
        }
    }

    // report.md and report.html
    let c = &runs[0].case;
    let params = format!(
        "H/Δx = {}, h/Δx = {}, c0 = {} √(gH), C_a = {}, C_ν = {}, start {:?}, {} runs, total wall time {:.0} s",
        rows[0].resolution,
        c.particles.h_over_dx,
        c.fluid.c0,
        c.time.courant_acoustic,
        c.time.courant_viscous,
        runs[0].meta.init,
        runs.len(),
        rows.iter().map(|r| r.wall_seconds).sum::<f64>()
    );
    let mut rmd = format!(
        "# Energy decomposition of the viscous standing wave\n\nReproduction of Colagrossi, Bouscasse & Souto-Iglesias §V with sph-energy.\n\n{params}.\n\n{md}\n## Figures\n\n"
    );
    let mut html = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>sph-energy report</title><style>body{{font-family:sans-serif;max-width:1000px;margin:auto}} table{{border-collapse:collapse}} td,th{{border:1px solid #999;padding:3px 6px;text-align:right}} img{{max-width:100%}}</style></head><body>\n<h1>Energy decomposition of the viscous standing wave</h1>\n<p>Reproduction of Colagrossi, Bouscasse &amp; Souto-Iglesias §V with sph-energy.</p>\n<p>{params}.</p>\n<table><tr><th>Re</th><th>ε</th><th>t_f/T_lin</th><th>Q</th><th>paper Q</th><th>E_M/E_M0</th><th>ΔE_C/E_M0</th><th>residual</th><th>ΔE_ω/E_M0</th><th>ΔE_ω/ΔE_D+B</th><th>linear share</th><th>FS mismatch</th></tr>\n"
    );
    for r in &rows {
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td></tr>",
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
            r.fs_mismatch
        );
    }
    html.push_str("</table>\n");
    for (caption, f) in &figures {
        let name = f.file_name().expect("file").to_string_lossy();
        let _ = writeln!(rmd, "### {caption}\n\n![{caption}]({name})\n");
        let _ = writeln!(
            html,
            "<h3>{caption}</h3>\n<img src=\"{name}\" alt=\"{caption}\">"
        );
    }
    html.push_str("</body></html>\n");
    let p = out.join("report.md");
    atomic_write(&p, rmd.as_bytes()).map_err(io(&p))?;
    let p = out.join("report.html");
    atomic_write(&p, html.as_bytes()).map_err(io(&p))?;
    let mut files: Vec<PathBuf> = vec![
        out.join("table1.csv"),
        out.join("table1.md"),
        out.join("report.md"),
        out.join("report.html"),
    ];
    files.extend(figures.into_iter().map(|(_, f)| f));
    Ok(files)
}
