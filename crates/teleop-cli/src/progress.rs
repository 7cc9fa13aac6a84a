//! Progress of a long run on stderr.
//!
//! On a terminal, a bar (indicatif) redrawn in place. When stderr is not a terminal (a log file,
//! CI, a pipe) and `--progress` is given, whole lines instead, which a log keeps readable:
//! `teleop qc: 120/400 cells (30%), 42 s elapsed, about 98 s left`, one at each further 10 % of
//! the work or after [`LINE_INTERVAL`] without one, and one at the end. Without `--progress` and
//! without a terminal nothing is written.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The longest time between two progress lines (when stderr is not a terminal).
pub const LINE_INTERVAL: Duration = Duration::from_secs(5);

/// Where progress goes.
#[derive(Debug)]
enum Sink {
    Hidden,
    Bar(ProgressBar),
    Lines {
        start: Instant,
        /// The time of the last line and the tenth of the work it reported.
        last: Mutex<(Instant, u64)>,
    },
}

/// A progress report of `total` steps named `unit` (e.g. `cells`, `runs`, `margins`).
#[derive(Debug)]
pub struct Progress {
    what: String,
    unit: String,
    sink: Sink,
}

impl Progress {
    /// A bar on a terminal; progress lines when `lines` (the `--progress` flag) and stderr is
    /// not a terminal; else nothing.
    pub fn new(what: &str, unit: &str, total: u64, lines: bool) -> Self {
        Self::with_terminal(what, unit, total, lines, std::io::stderr().is_terminal())
    }

    fn with_terminal(what: &str, unit: &str, total: u64, lines: bool, terminal: bool) -> Self {
        let sink = if terminal {
            let bar = ProgressBar::new(total);
            let template = format!("{what} [{{bar:40}}] {{pos}}/{{len}} {unit}, eta {{eta}}");
            bar.set_style(
                ProgressStyle::with_template(&template)
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            Sink::Bar(bar)
        } else if lines {
            let now = Instant::now();
            Sink::Lines {
                start: now,
                last: Mutex::new((now, 0)),
            }
        } else {
            Sink::Hidden
        };
        Progress {
            what: what.to_string(),
            unit: unit.to_string(),
            sink,
        }
    }

    /// `done` of `total` steps are finished (`total` may change, e.g. once it is known).
    pub fn set(&self, done: u64, total: u64) {
        match &self.sink {
            Sink::Hidden => {}
            Sink::Bar(bar) => {
                bar.set_length(total);
                bar.set_position(done);
            }
            Sink::Lines { start, last } => {
                let mut last = last.lock().unwrap_or_else(|p| p.into_inner());
                let tenth = (done * 10).checked_div(total).unwrap_or(0);
                let now = Instant::now();
                if tenth > last.1 || now.duration_since(last.0) >= LINE_INTERVAL {
                    *last = (now, tenth.max(last.1));
                    let line = self.line(done, total, now.duration_since(*start));
                    let _ = writeln!(std::io::stderr(), "{line}");
                }
            }
        }
    }

    /// The progress line for `done` of `total` after `elapsed`.
    fn line(&self, done: u64, total: u64, elapsed: Duration) -> String {
        let secs = elapsed.as_secs_f64();
        let mut s = format!(
            "{}: {}/{} {}",
            self.what,
            teleop_lti::message::count(done),
            teleop_lti::message::count(total),
            self.unit
        );
        if let Some(pct) = (done.min(total) * 100).checked_div(total) {
            s.push_str(&format!(" ({pct}%)"));
        }
        s.push_str(&format!(", {secs:.0} s elapsed"));
        if done > 0 && done < total {
            let left = secs * (total - done) as f64 / done as f64;
            s.push_str(&format!(", about {left:.0} s left"));
        }
        s
    }

    /// The run is over: clear the bar; in lines, say so if it ended before the last tenth (an
    /// interrupted run).
    pub fn finish(&self) {
        match &self.sink {
            Sink::Hidden => {}
            Sink::Bar(bar) => bar.finish_and_clear(),
            Sink::Lines { start, last } => {
                let last = last.lock().unwrap_or_else(|p| p.into_inner());
                if last.1 < 10 {
                    let _ = writeln!(
                        std::io::stderr(),
                        "{}: stopped after {:.0} s",
                        self.what,
                        start.elapsed().as_secs_f64()
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hardening_class9_progress_lines_say_done_total_percent_and_time() {
        let p = Progress::with_terminal("teleop qc", "cells", 400, true, false);
        assert!(matches!(p.sink, Sink::Lines { .. }));
        assert_eq!(
            p.line(120, 400, Duration::from_secs(42)),
            "teleop qc: 120/400 cells (30%), 42 s elapsed, about 98 s left"
        );
        assert_eq!(
            p.line(400, 400, Duration::from_secs(140)),
            "teleop qc: 400/400 cells (100%), 140 s elapsed"
        );
        let hidden = Progress::with_terminal("teleop qc", "cells", 400, false, false);
        assert!(matches!(hidden.sink, Sink::Hidden));
    }
}
