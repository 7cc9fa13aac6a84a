//! `teleop experiment NAME`: run one of the papers' protocols ([`teleop_sim::experiment`]) and
//! lay out its tables as text (like the paper's), JSON or CSV files; `--list` names them.
//!
//! The registry is [`registry`]: the experiments of `teleop-sim` followed by those other
//! crates provide (one [`Entry`] each).

use crate::error::InputError;
use crate::render::{num, table};
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use teleop_sim::experiment::{self, Cell, Control, Entry, Options, Report};

/// Arguments of `teleop experiment`.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// The experiment (see --list)
    #[arg(value_name = "NAME", required_unless_present = "list")]
    pub name: Option<String>,
    /// Name the experiments and what they reproduce
    #[arg(long)]
    pub list: bool,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
    /// Write each table as DIR/NAME_TABLE.csv (the directory is created if needed)
    #[arg(long, value_name = "DIR")]
    pub csv: Option<String>,
    /// A short version of the protocol (fewer points, shorter runs)
    #[arg(long)]
    pub quick: bool,
    /// Number of Monte Carlo runs (population experiments)
    #[arg(long, value_name = "N")]
    pub runs: Option<usize>,
    /// Seed of every random draw (population experiments; default 1)
    #[arg(long, value_name = "SEED")]
    pub seed: Option<u64>,
    /// Stop after this many seconds of wall-clock time and report the runs done (marked
    /// interrupted)
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Write progress lines on stderr when it is not a terminal (one each 10 % or 5 s; a
    /// terminal always shows a bar)
    #[arg(long)]
    pub progress: bool,
}

/// Every experiment `teleop experiment` knows, in `--list` order.
pub fn registry() -> Vec<Entry> {
    let mut entries = experiment::builtin();
    entries.push(super::qc_experiment::entry());
    entries
}

fn list(entries: &[Entry]) -> Output {
    let rows: Vec<Vec<String>> = entries
        .iter()
        .map(|e| vec![e.name.to_string(), e.source.to_string()])
        .collect();
    let mut text = table(&["experiment".into(), "reproduces".into()], &rows);
    text.push('\n');
    for e in entries {
        text.push_str(&format!("{}: {}\n", e.name, e.summary));
    }
    let json = json!({
        "experiments": entries.iter().map(|e| json!({
            "name": e.name, "source": e.source, "summary": e.summary
        })).collect::<Vec<_>>()
    });
    Output { json, text }
}

fn cell_text(c: &Cell) -> String {
    match c {
        Cell::Num(x) if x.is_finite() => num(*x),
        Cell::Num(_) | Cell::Missing => "-".into(),
        Cell::Text(s) => s.clone(),
    }
}

/// The report as text: title, engine, parameters, each table under its caption, notes.
pub fn render_text(r: &Report) -> String {
    let mut out = format!("{}: {}\n", r.name, r.title);
    out.push_str(&format!("engine: {}\n", r.engine));
    if r.interrupted {
        out.push_str("INTERRUPTED: the tables hold the runs finished before the stop\n");
    }
    if !r.parameters.is_empty() {
        out.push_str("parameters:\n");
        for p in &r.parameters {
            out.push_str(&format!("  {}: {}\n", p.name, p.description));
        }
    }
    for t in &r.tables {
        out.push_str(&format!("\n{}\n", t.title));
        let rows: Vec<Vec<String>> = t
            .rows
            .iter()
            .map(|row| row.iter().map(cell_text).collect())
            .collect();
        out.push_str(&table(&t.columns, &rows));
        if t.rows.iter().flatten().any(Cell::is_missing) {
            out.push_str("(-: not computed, see the notes)\n");
        }
    }
    if !r.notes.is_empty() {
        out.push_str("\nnotes:\n");
        for n in &r.notes {
            out.push_str(&format!("  - {n}\n"));
        }
    }
    out
}

fn write_csv(dir: &str, r: &Report) -> Result<Vec<String>> {
    crate::outdir::create_dir("--csv", Path::new(dir))?;
    let mut files = vec![];
    for t in &r.tables {
        let path = Path::new(dir).join(format!("{}_{}.csv", r.name, t.id));
        crate::outdir::write_file("--csv", &path, t.to_csv().as_bytes())?;
        files.push(path.display().to_string());
    }
    Ok(files)
}

/// Run `teleop experiment`.
pub fn run(a: &ExperimentArgs) -> Result<Output> {
    let entries = registry();
    if a.list {
        return Ok(list(&entries));
    }
    let name = a.name.as_deref().unwrap_or_default();
    let entry = experiment::find(&entries, name).ok_or_else(|| {
        let names: Vec<&str> = entries.iter().map(|e| e.name).collect();
        InputError::new(
            "NAME",
            format!(
                "unknown experiment {name:?}; the experiments are {}",
                names.join(", ")
            ),
        )
    })?;
    let max_runs = teleop_lti::limits::MAX_RUNS;
    if let Some(n) = a.runs.filter(|&n| n == 0 || n > max_runs) {
        return Err(InputError::new(
            "--runs",
            format!(
                "{} runs: a population needs between 1 and {} runs",
                teleop_lti::message::count(n as u64),
                teleop_lti::message::count(max_runs as u64)
            ),
        )
        .into());
    }
    if !entry.monte_carlo {
        let flag = match (a.runs, a.seed) {
            (Some(_), _) => Some("--runs"),
            (None, Some(_)) => Some("--seed"),
            (None, None) => None,
        };
        if let Some(flag) = flag {
            let random: Vec<&str> = entries
                .iter()
                .filter(|e| e.monte_carlo)
                .map(|e| e.name)
                .collect();
            return Err(InputError::new(
                flag,
                format!(
                    "experiment {} draws no random numbers; --runs and --seed are for {}",
                    entry.name,
                    random.join(", ")
                ),
            )
            .into());
        }
    }
    let cancel = Arc::new(AtomicBool::new(false));
    // Ctrl-C and SIGTERM stop between runs, as --time-limit does
    let _stoppable = crate::interrupt::Stoppable::new(Arc::clone(&cancel));
    if let Some(limit) = a.time_limit {
        if !(limit.is_finite() && limit >= 0.0) {
            return Err(InputError::new(
                "--time-limit",
                format!(
                    "must be a finite number of seconds >= 0, got {}",
                    teleop_lti::error::compact(limit)
                ),
            )
            .into());
        }
        let wait = std::time::Duration::try_from_secs_f64(limit).map_err(|_| {
            InputError::new(
                "--time-limit",
                format!(
                    "{} s is too long a limit",
                    teleop_lti::error::compact(limit)
                ),
            )
        })?;
        let flag = Arc::clone(&cancel);
        std::thread::spawn(move || {
            std::thread::sleep(wait);
            flag.store(true, Ordering::Relaxed);
        });
    }
    let bar = crate::progress::Progress::new(
        &format!("teleop experiment {}", entry.name),
        "runs",
        0,
        a.progress,
    );
    let progress = |done: usize, total: usize| bar.set(done as u64, total as u64);
    let mut opts = Options::default();
    opts.quick = a.quick;
    opts.runs = a.runs;
    if let Some(seed) = a.seed {
        opts.seed = seed;
    }
    let ctl = Control {
        cancel: &cancel,
        progress: &progress,
    };
    let report = (entry.run)(&opts, &ctl)?;
    bar.finish();
    let files = match &a.csv {
        Some(dir) => write_csv(dir, &report)?,
        None => vec![],
    };
    let mut text = render_text(&report);
    for f in &files {
        text.push_str(&format!("wrote {f}\n"));
    }
    let mut json = serde_json::to_value(&report)?;
    if !files.is_empty() {
        json["csv"] = json!(files);
    }
    Ok(Output { json, text })
}
