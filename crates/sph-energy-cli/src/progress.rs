//! Progress of a run on the terminal: a bar with ETA on a terminal, plain log lines every 10 %
//! (or 30 s) otherwise.

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use sph_energy::run::{Observer, Progress};
use std::io::IsTerminal;
use std::time::Instant;

/// Progress as a bar on a terminal, as plain log lines otherwise.
pub struct CliProgress {
    pub bar: Option<ProgressBar>,
    /// Put before every line and bar: which run it is (runs of a sweep side by side).
    tag: String,
    last_log: Instant,
    next_fraction: f64,
}

impl CliProgress {
    pub fn new() -> Self {
        Self::tagged(String::new(), None)
    }

    /// Progress of one of several runs at once: `tag` names it in every line, and on a terminal
    /// its bar is one line of `multi`.
    pub fn tagged(tag: String, multi: Option<&MultiProgress>) -> Self {
        let bar = if std::io::stderr().is_terminal() {
            let b = ProgressBar::new(1000);
            b.set_style(
                ProgressStyle::with_template(
                    "{prefix}{elapsed_precise} [{bar:40}] {percent:>3}% ETA {eta} {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b.set_prefix(tag.clone());
            Some(match multi {
                Some(m) => m.add(b),
                None => b,
            })
        } else {
            None
        };
        Self {
            bar,
            tag,
            last_log: Instant::now(),
            next_fraction: 0.1,
        }
    }
}

impl Observer for CliProgress {
    fn warn(&mut self, message: &str) {
        let line = format!("[sph-energy] {}warning: {message}", self.tag);
        match &self.bar {
            Some(b) => b.println(line),
            None => note!("{line}"),
        }
    }

    fn packing(&mut self, t: f64, t_max: f64, ratio: f64) {
        let line = format!(
            "[sph-energy] {}packing: settled for {t:.4} of at most {t_max:.4}, E_K/(M|g|D) = {ratio:.3e}",
            self.tag
        );
        match &self.bar {
            Some(b) => b.set_message(line),
            None => note!("{line}"),
        }
    }

    fn progress(&mut self, p: &Progress) {
        let frac = (p.t / p.t_end).clamp(0.0, 1.0);
        let rate = p.step as f64 / p.wall_seconds.max(1e-9);
        if let Some(b) = &self.bar {
            b.set_position((frac * 1000.0) as u64);
            b.set_message(format!(
                "t = {:.4}/{:.4}, step {}, {:.1} steps/s, residual {:.2e}",
                p.t, p.t_end, p.step, rate, p.residual
            ));
        } else if frac >= self.next_fraction || self.last_log.elapsed().as_secs() >= 30 {
            let eta = if frac > 0.0 {
                p.wall_seconds * (1.0 - frac) / frac
            } else {
                0.0
            };
            note!(
                "[sph-energy] {}t = {:.4}/{:.4} ({:.0} %), step {}, dt = {:.3e}, {:.1} steps/s, residual {:.2e}, ETA {:.0} s",
                self.tag,
                p.t,
                p.t_end,
                100.0 * frac,
                p.step,
                p.dt,
                rate,
                p.residual,
                eta
            );
            self.last_log = Instant::now();
            while self.next_fraction <= frac {
                self.next_fraction += 0.1;
            }
        }
    }
}
