//! `sph-energy sweep`: the paper's matrix of standing-wave runs, or a study of any case
//! (`--case FILE --vary KEY=V1,V2,…`).

use crate::args::{ConvergeArgs, SweepArgs};
use crate::progress::CliProgress;
use crate::runs::{interrupt_flag, keep_awake, simd_form};
use anyhow::{Context, Result, anyhow, bail};
use indicatif::MultiProgress;
use sph_energy::case::Case;
use sph_energy::run::RunConfig;
use sph_energy::study::matrix::state;
use sph_energy::study::{RunState, execute_in, state_of};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// One run of a sweep: its number, how the log names it, where and what it runs.
struct Job {
    tag: String,
    dir: PathBuf,
    case: Case,
}

pub fn sweep(a: SweepArgs) -> Result<()> {
    if a.case.is_some() {
        return study(a);
    }
    use sph_energy::study::matrix::{runs, write_matrix};
    let matrix = matrix_of(&a)?;
    let root = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/sweep-N{}", matrix.resolution)));
    let specs = runs(&matrix, &root).map_err(|e| match &a.matrix {
        // the matrix file's keys, not the flags of a matrix given on the command line
        Some(f) => anyhow::Error::new(e.renamed(
            &[
                ("--re", "re"),
                ("--eps", "eps"),
                ("--resolution", "resolution"),
                ("--t-end", "t_end"),
                ("--snapshot-every", "snapshot_every"),
            ],
            &[],
        ))
        .context(format!("matrix file {}", f.display())),
        None => e.into(),
    })?;
    if a.list {
        list(&specs, &matrix);
        return Ok(());
    }
    let selected: Vec<_> = match a.only {
        Some(i) => {
            let Some(s) = specs.get(i) else {
                bail!(
                    "--only {i}: the matrix has {} runs (0 to {})",
                    specs.len(),
                    specs.len() - 1
                );
            };
            vec![s.clone()]
        }
        None => specs.clone(),
    };
    check_jobs(a.jobs)?;
    write_matrix(&matrix, &root).with_context(|| format!("writing {}", root.display()))?;
    let n = selected.len();
    let jobs = selected
        .into_iter()
        .enumerate()
        .map(|(k, s)| Job {
            tag: format!("[{}/{}] Re = {}, ε = {}", k + 1, n, s.re, s.eps),
            dir: s.dir,
            case: s.case,
        })
        .collect();
    run_jobs(jobs, &a)?;
    say!("{}", root.display());
    Ok(())
}

/// The matrix of `sweep`: from `--matrix FILE`, or the paper's at `--resolution` with the flags'
/// changes.
fn matrix_of(a: &SweepArgs) -> Result<sph_energy::study::matrix::Matrix> {
    use sph_energy::study::matrix::Matrix;
    Ok(match &a.matrix {
        Some(f) => {
            let text = std::fs::read_to_string(f)
                .with_context(|| format!("reading matrix file {}", f.display()))?;
            toml::from_str::<Matrix>(&text)
                .with_context(|| format!("matrix file {}", f.display()))?
        }
        None => {
            let mut m = Matrix::paper(a.resolution);
            if let Some(re) = a.re.clone() {
                m.re = re;
            }
            if let Some(eps) = a.eps.clone() {
                m.eps = eps;
            }
            m.init = a.init.into();
            m.t_end = a.t_end;
            m.snapshot_every = a.snapshot_every;
            m
        }
    })
}

/// `sweep --list`: one line per run of the matrix, with its state.
fn list(specs: &[sph_energy::study::matrix::RunSpec], matrix: &sph_energy::study::matrix::Matrix) {
    say!("index\tRe\teps\tresolution\tt_end [T_lin]\tt_end [√(H/g)]\tstate\tdir");
    for s in specs {
        let t_lin = s.case.standing_wave.as_ref().map_or(1.0, |m| m.t_lin);
        say!(
            "{}\t{}\t{}\t{}\t{:.4}\t{:.4}\t{:?}\t{}",
            s.index,
            s.re,
            s.eps,
            matrix.resolution,
            s.case.time.t_end / t_lin,
            s.case.time.t_end,
            state(s),
            s.dir.display()
        );
    }
}

/// A study of any case: `--case FILE --vary KEY=V1,V2,…` (several `--vary` vary together).
fn study(a: SweepArgs) -> Result<()> {
    let file = a.case.as_ref().expect("study mode");
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let root = study_text(&text, &a)?;
    if !a.list {
        say!("{}", root.display());
    }
    Ok(())
}

/// The study of the case `text` (read from `a.case`) with `a`'s options: its runs not yet
/// completed run; the study's directory.
pub fn study_text(text: &str, a: &SweepArgs) -> Result<PathBuf> {
    use sph_energy::study::{Study, Vary, write_study};
    let file = a.case.as_ref().expect("study mode");
    let text = text.to_string();
    // the case as it stands must be valid (its errors point at its lines)
    Case::from_toml(&text).map_err(|e| {
        anyhow!(
            "{}",
            e.to_string()
                .replacen("<text>", &file.display().to_string(), 1)
        )
    })?;
    if a.vary.is_empty() {
        bail!("--case needs at least one --vary KEY=V1,V2,… (a dotted key of the case, numbers)");
    }
    let vary = a
        .vary
        .iter()
        .map(|v| Vary::parse(v))
        .collect::<Result<Vec<_>, _>>()?;
    let study = Study { case: text, vary };
    let name = Case::from_toml(&study.case)?.name;
    let root = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/study-{name}")));
    let runs = study.runs(&root)?;
    if a.list {
        let keys: Vec<&str> = study.vary.iter().map(|v| v.key.as_str()).collect();
        say!("index	{}	state	dir", keys.join("\t"));
        for r in &runs {
            let vals: Vec<String> = r.values.iter().map(|v| v.to_string()).collect();
            say!(
                "{}	{}	{:?}	{}",
                r.index,
                vals.join("\t"),
                sph_energy::study::state(r),
                r.dir.display()
            );
        }
        return Ok(root);
    }
    let runs: Vec<_> = match a.only {
        Some(i) if i >= runs.len() => {
            bail!(
                "--only {i}: the study has {} runs (0 to {})",
                runs.len(),
                runs.len() - 1
            )
        }
        Some(i) => vec![runs[i].clone()],
        None => runs,
    };
    check_jobs(a.jobs)?;
    write_study(&study, &root).with_context(|| format!("writing {}", root.display()))?;
    let n = runs.len();
    let key = study.vary[0]
        .key
        .rsplit('.')
        .next()
        .unwrap_or("")
        .to_string();
    let jobs = runs
        .into_iter()
        .enumerate()
        .map(|(k, r)| Job {
            tag: format!("[{}/{}] {key} = {}", k + 1, n, r.values[0]),
            dir: r.dir,
            case: r.case,
        })
        .collect();
    run_jobs(jobs, a)?;
    Ok(root)
}

/// `--jobs` within the pool.
fn check_jobs(jobs: usize) -> Result<()> {
    let threads = rayon::current_num_threads();
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    if jobs > threads {
        bail!(
            "--jobs {jobs}: more runs at once than the {threads} threads (--threads) to run them on"
        );
    }
    Ok(())
}

/// Run the jobs not yet completed, `--jobs` at a time.
fn run_jobs(jobs: Vec<Job>, a: &SweepArgs) -> Result<()> {
    let threads = rayon::current_num_threads();
    let template = RunConfig {
        checkpoint_every: a.ckpt.checkpoint_every,
        interrupt: Some(interrupt_flag()?),
        simd: simd_form(),
        keep_awake: keep_awake(),
        decomposition: true,
        ..RunConfig::new("")
    };
    let mut pending = Vec::new();
    for j in jobs {
        if state_of(&j.dir, &j.case) == RunState::Completed {
            note!("[sph-energy] {}: completed, skipped", j.tag);
        } else {
            pending.push(j);
        }
    }
    // cost model for the ETA: simulated time (the time step is the same rule for every run)
    let total: f64 = pending.iter().map(|j| j.case.time.t_end).sum();
    let ledger = Ledger {
        start: Instant::now(),
        total,
        done: Mutex::new(0.0),
        multi: (a.jobs > 1 && std::io::stderr().is_terminal()).then(MultiProgress::new),
        tagged: a.jobs > 1,
    };
    if a.jobs == 1 {
        for j in &pending {
            run_one(j, &template, &ledger)?;
        }
    } else {
        // the longest runs first, so that the last to finish are short ones
        pending.sort_by(|x, y| y.case.time.t_end.total_cmp(&x.case.time.t_end));
        // fewer runs than jobs: the threads shared among the runs there are
        let jobs = a.jobs.min(pending.len()).max(1);
        run_at_once(pending, jobs, threads / jobs, &template, &ledger)?;
    }
    Ok(())
}

/// How far the sweep has got, shared by the runs going on at once.
struct Ledger {
    start: Instant,
    /// simulated time of every run to do, and of those done
    total: f64,
    done: Mutex<f64>,
    /// the runs' bars, one line each (several runs at once, on a terminal)
    multi: Option<MultiProgress>,
    /// several runs at once: each progress line names its run
    tagged: bool,
}

impl Ledger {
    fn log(&self, line: &str) {
        match &self.multi {
            Some(m) => {
                let _ = m.println(line);
            }
            None => note!("{line}"),
        }
    }
}

/// Run `s` on the current thread pool, with its progress and a line when it is done.
fn run_one(s: &Job, template: &RunConfig, ledger: &Ledger) -> Result<()> {
    let tag = &s.tag;
    ledger.log(&format!(
        "[sph-energy] {tag}: running → {} (threads: {})",
        s.dir.display(),
        rayon::current_num_threads()
    ));
    let mut obs = if ledger.tagged {
        CliProgress::tagged(format!("{tag}: "), ledger.multi.as_ref())
    } else {
        CliProgress::new()
    };
    let summary = execute_in(&s.dir, &s.case, template, &mut obs)
        .with_context(|| format!("run {}", s.dir.display()))?;
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    let done = {
        let mut d = ledger.done.lock().expect("sweep ledger");
        *d += s.case.time.t_end;
        *d
    };
    let elapsed = ledger.start.elapsed().as_secs_f64();
    let eta = elapsed * (ledger.total - done) / done.max(1e-300);
    if let Some(sm) = summary {
        ledger.log(&format!(
            "[sph-energy] {tag}: done in {:.1} s, max |residual| {:.2e}; sweep {:.0} % of the work, elapsed {:.0} s, ETA {:.0} s",
            sm.wall_seconds,
            sm.max_abs_residual,
            100.0 * done / ledger.total.max(1e-300),
            elapsed,
            eta
        ));
    }
    Ok(())
}

/// The runs `pending` (numbered of `n`), `jobs` at a time, each on a pool of its own of `per`
/// threads: the runs share nothing, so a run's results are bitwise those it has alone (they do
/// not depend on the thread count). After a failed run no other starts; the ones going on
/// finish, and the first error is returned.
fn run_at_once(
    pending: Vec<Job>,
    jobs: usize,
    per: usize,
    template: &RunConfig,
    ledger: &Ledger,
) -> Result<()> {
    let queue = Mutex::new(pending.into_iter());
    let failed = AtomicBool::new(false);
    let job = || -> Result<()> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(per)
            .build()
            .context("setting up a run's thread pool")?;
        while !failed.load(Ordering::Relaxed) {
            let Some(s) = queue.lock().expect("sweep queue").next() else {
                break;
            };
            if let Err(e) = pool.install(|| run_one(&s, template, ledger)) {
                failed.store(true, Ordering::Relaxed);
                return Err(e);
            }
        }
        Ok(())
    };
    let results: Vec<Result<()>> = std::thread::scope(|sc| {
        let handles: Vec<_> = (0..jobs).map(|_| sc.spawn(job)).collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow!("a run of the sweep panicked")))
            })
            .collect()
    });
    let mut errors = results.into_iter().filter_map(Result::err);
    match errors.next() {
        Some(first) => {
            for e in errors {
                ledger.log(&format!(
                    "[sph-energy] also failed: {}",
                    crate::describe(&e)
                ));
            }
            Err(first)
        }
        None => Ok(()),
    }
}

/// `converge`: a study of `particles.dx` (one per δ with --delta), run, then reported.
pub fn converge(c: ConvergeArgs) -> Result<()> {
    if !(2..=4).contains(&c.dx.len()) {
        bail!(
            "--dx: give two to four spacings (got {}): three or more give the observed order",
            c.dx.len()
        );
    }
    let text = std::fs::read_to_string(&c.case)
        .with_context(|| format!("reading {}", c.case.display()))?;
    let name = Case::from_toml(&text)
        .map_err(|e| {
            anyhow!(
                "{}",
                e.to_string()
                    .replacen("<text>", &c.case.display().to_string(), 1)
            )
        })?
        .name;
    let root = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/converge-{name}")));
    let dx =
        c.dx.iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(",");
    // one study per combination of the optional keys, each in its own directory
    let mut studies: Vec<(PathBuf, String)> = vec![(root.clone(), text.clone())];
    for (key, values) in [
        ("delta_sph.delta", &c.delta),
        ("particles.h_over_dx", &c.h_over_dx),
    ] {
        let Some(values) = values else { continue };
        let mut next = Vec::new();
        for (dir, text) in &studies {
            for &v in values {
                let t = sph_energy::study::with_key(text, key, v)
                    .map_err(|why| anyhow!("{key} = {v}: {why}"))?;
                next.push((dir.join(sph_energy::study::run_name(key, v)), t));
            }
        }
        studies = next;
    }
    for (dir, text) in studies {
        let a = SweepArgs {
            case: Some(c.case.clone()),
            vary: vec![format!(
                "{}={dx}",
                sph_energy_plots::study_report::RESOLUTION_KEY
            )],
            matrix: None,
            resolution: 50,
            re: None,
            eps: None,
            init: crate::args::InitArg::NormalMode,
            t_end: None,
            snapshot_every: 0.25,
            out: Some(dir.clone()),
            list: false,
            only: None,
            jobs: c.jobs,
            ckpt: c.ckpt.clone(),
        };
        study_text(&text, &a)?;
        let r = sph_energy_plots::report(&dir, false)
            .with_context(|| format!("report {}", dir.display()))?;
        for w in &r.warnings {
            note!("[sph-energy] warning: {w}");
        }
        say!("{}", r.dir.join("report.md").display());
    }
    Ok(())
}
