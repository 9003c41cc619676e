//! Progress of a run on the terminal: a bar with ETA on a terminal, plain log lines every 10 %
//! (or 30 s) otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use sph_energy::run::{Observer, Progress};
use std::io::IsTerminal;
use std::time::Instant;

/// Progress as a bar on a terminal, as plain log lines otherwise.
pub struct CliProgress {
    pub bar: Option<ProgressBar>,
    last_log: Instant,
    next_fraction: f64,
}

impl CliProgress {
    pub fn new(t_end: f64) -> Self {
        let bar = if std::io::stderr().is_terminal() {
            let b = ProgressBar::new(1000);
            b.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {percent:>3}% ETA {eta} {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            let _ = t_end;
            Some(b)
        } else {
            None
        };
        Self {
            bar,
            last_log: Instant::now(),
            next_fraction: 0.1,
        }
    }
}

impl Observer for CliProgress {
    fn warn(&mut self, message: &str) {
        let line = format!("[sph-energy] warning: {message}");
        match &self.bar {
            Some(b) => b.println(line),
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
                "[sph-energy] t = {:.4}/{:.4} ({:.0} %), step {}, dt = {:.3e}, {:.1} steps/s, residual {:.2e}, ETA {:.0} s",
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
