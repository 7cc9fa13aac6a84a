//! The papers' experiments as protocols: `teleop experiment NAME`.
//!
//! An experiment is one [`Entry`] of a registry: a name, a one-line summary, the paper section
//! it reproduces and a function from [`Options`] to a [`Report`] — tables laid out like the
//! paper's, the gains and parameters used, and notes on what differs from the paper. The
//! built-in registry is [`builtin`]; a caller (the CLI) may append entries from other crates,
//! so adding an experiment is adding one entry.
//!
//! Long experiments check [`Control::cancel`] between runs and report progress through
//! [`Control::progress`]; an interrupted experiment returns what it has, marked
//! [`Report::interrupted`].

use crate::error::Result;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};

/// Options common to every experiment.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Options {
    /// A short version of the protocol (fewer points, shorter runs) for smoke tests and docs.
    pub quick: bool,
    /// The number of Monte Carlo runs, where an experiment has them (`None`: its default).
    pub runs: Option<usize>,
    /// The seed of every random draw.
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            quick: false,
            runs: None,
            seed: 1,
        }
    }
}

impl Options {
    /// The options with `quick` set.
    pub fn quick() -> Self {
        Options {
            quick: true,
            ..Self::default()
        }
    }
}

/// Cancellation and progress of a running experiment.
pub struct Control<'a> {
    /// Set (by another thread) to stop between runs.
    pub cancel: &'a AtomicBool,
    /// Called with `(done, total)` runs as they finish (from any thread).
    pub progress: &'a (dyn Fn(usize, usize) + Sync),
}

impl Control<'_> {
    /// Whether the experiment should stop.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// A control that never cancels and reports nothing.
pub fn silent<R>(f: impl FnOnce(&Control<'_>) -> R) -> R {
    let never = AtomicBool::new(false);
    let quiet = |_: usize, _: usize| {};
    f(&Control {
        cancel: &never,
        progress: &quiet,
    })
}

/// A table cell: a number (in the unit its column names), a text (`unstable`, a label), or a
/// value that could not be computed (its table's report says why in a note).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Cell {
    /// A number.
    Num(f64),
    /// A text.
    Text(String),
    /// Not computed: `null` in JSON, `-` in text, empty in CSV — never NaN or infinity.
    Missing,
}

impl Cell {
    /// Whether this cell holds no number ([`Cell::Missing`], or a non-finite [`Cell::Num`]).
    pub fn is_missing(&self) -> bool {
        match self {
            Cell::Num(x) => !x.is_finite(),
            Cell::Text(_) => false,
            Cell::Missing => true,
        }
    }
}

/// A finite number is a [`Cell::Num`]; NaN or an infinity (a statistic of no values, a
/// diverged run) is [`Cell::Missing`], so no table prints one.
impl From<f64> for Cell {
    fn from(x: f64) -> Self {
        if x.is_finite() {
            Cell::Num(x)
        } else {
            Cell::Missing
        }
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Self {
        Cell::Text(s.into())
    }
}

impl From<String> for Cell {
    fn from(s: String) -> Self {
        Cell::Text(s)
    }
}

/// A table of results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    /// A short identifier (the CSV file stem), e.g. `free_motion`.
    pub id: String,
    /// The caption, saying what the paper's table or figure it mirrors.
    pub title: String,
    /// Column headers with units.
    pub columns: Vec<String>,
    /// Rows of cells, one per column.
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// An empty table.
    pub fn new(id: &str, title: &str, columns: &[&str]) -> Self {
        Table {
            id: id.into(),
            title: title.into(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: vec![],
        }
    }

    /// Append a row; panics if its length is not the number of columns (an internal contract).
    #[track_caller]
    pub fn push(&mut self, row: Vec<Cell>) {
        assert_eq!(
            row.len(),
            self.columns.len(),
            "row length of table {}",
            self.id
        );
        self.rows.push(row);
    }

    /// The table as CSV (header line, then rows; numbers in shortest round-trip form, texts
    /// quoted when they contain a comma or a quote).
    pub fn to_csv(&self) -> String {
        let quote = |s: &str| {
            if s.contains([',', '"', '\n']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        };
        let mut out = self
            .columns
            .iter()
            .map(|c| quote(c))
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = row
                .iter()
                .map(|c| match c {
                    Cell::Num(x) if x.is_finite() => format!("{x}"),
                    Cell::Num(_) | Cell::Missing => String::new(),
                    Cell::Text(s) => quote(s),
                })
                .collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }
}

/// One number of an experiment's set-up, with its unit (`""` for a pure number).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantity {
    /// The symbol or name, e.g. `m_m`.
    pub name: String,
    /// The value, in `unit`.
    pub value: f64,
    /// The unit, e.g. `kg`, `N s/m`; empty for a pure number.
    pub unit: String,
}

/// One parameter (or group of parameters) of an experiment: a name, a description for people,
/// and the numbers it stands for, structured (`values`, empty for a purely descriptive entry).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Parameter {
    /// What it is, e.g. `robots`.
    pub name: String,
    /// The text shown to people (with the values and their units when there are values).
    pub description: String,
    /// The values, each with its unit.
    pub values: Vec<Quantity>,
}

/// What an experiment reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The experiment's name.
    pub name: String,
    /// What it reproduces (paper and section).
    pub title: String,
    /// The engine the runs used, e.g. `linear loop (teleop_sim::scenario_sim)`.
    pub engine: String,
    /// The parameters and gains used.
    pub parameters: Vec<Parameter>,
    /// The result tables.
    pub tables: Vec<Table>,
    /// Notes: what differs from the paper, how to read the tables.
    pub notes: Vec<String>,
    /// Whether the experiment was interrupted (the tables hold the runs done).
    pub interrupted: bool,
}

impl Report {
    /// A report with no tables yet.
    pub fn new(name: &str, title: &str, engine: &str) -> Self {
        Report {
            name: name.into(),
            title: title.into(),
            engine: engine.into(),
            parameters: vec![],
            tables: vec![],
            notes: vec![],
            interrupted: false,
        }
    }

    /// Record a parameter given by its description only (no number in it, or numbers that
    /// are a fixed part of the protocol's text).
    pub fn parameter(&mut self, name: &str, description: impl std::fmt::Display) {
        self.parameters.push(Parameter {
            name: name.into(),
            description: description.to_string(),
            values: Vec::new(),
        });
    }

    /// Record a parameter made of numbers with units, `(name, value, unit)`; the description is
    /// made from them (`m_m 0.2 kg, b_m 0.5 N s/m`), followed by `note` when it is not empty.
    pub fn quantities(&mut self, name: &str, values: &[(&str, f64, &str)], note: &str) {
        let mut description = values
            .iter()
            .map(|(n, v, u)| {
                if u.is_empty() {
                    format!("{n} {v}")
                } else {
                    format!("{n} {v} {u}")
                }
            })
            .collect::<Vec<_>>()
            .join(", ");
        if !note.is_empty() {
            description.push_str("; ");
            description.push_str(note);
        }
        self.structured(name, &description, values);
    }

    /// Record a parameter with its own description and its numbers, `(name, value, unit)`.
    pub fn structured(&mut self, name: &str, description: &str, values: &[(&str, f64, &str)]) {
        self.parameters.push(Parameter {
            name: name.into(),
            description: description.into(),
            values: values
                .iter()
                .map(|(n, v, u)| Quantity {
                    name: (*n).into(),
                    value: *v,
                    unit: (*u).into(),
                })
                .collect(),
        });
    }
}

/// An experiment's protocol.
pub type RunFn = fn(&Options, &Control<'_>) -> Result<Report>;

/// One experiment of the registry.
#[derive(Clone, Copy)]
pub struct Entry {
    /// The name on the command line, e.g. `peb-sampling`.
    pub name: &'static str,
    /// What it does, one line.
    pub summary: &'static str,
    /// The paper and section it reproduces.
    pub source: &'static str,
    /// The protocol.
    pub run: RunFn,
    /// Whether the protocol draws random numbers, i.e. takes [`Options::runs`] and
    /// [`Options::seed`] (`--runs`, `--seed`); a deterministic protocol rejects them.
    pub monte_carlo: bool,
}

impl std::fmt::Debug for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Entry")
            .field("name", &self.name)
            .field("source", &self.source)
            .finish()
    }
}

/// The built-in experiments of this crate.
pub fn builtin() -> Vec<Entry> {
    vec![
        Entry {
            name: "peb-sampling",
            summary: "tracking error against gain for continuous and 1 ms / 10 ms sampled PEB, \
                  free motion and hard contact under a hanging weight, and the gain at which \
                  the sampled loop becomes unstable",
            source: "seed 002 §6 (Figs 8, 9, 11)",
            run: crate::peb_sampling::run,
            monte_carlo: false,
        },
        Entry {
            name: "ht-population",
            summary: "Monte Carlo over novices drawn log-normally around Table I (PFPF, MFP at \
                  zero delay): distributions of RMS errors, steady-state error, lag and \
                  oscillation (--runs N, --seed S)",
            source: "seed 000 §II-G, Table I",
            run: crate::population::run_experiment,
            monte_carlo: true,
        },
        Entry {
            name: "ht-architectures",
            summary: "PF, PFP, PFPF, M, MP, MFP at zero delay against a 0.4 N/mm wall: RMS and \
                      steady-state position and force errors, lag, oscillation",
            source: "seed 000 Table II",
            run: crate::ht_experiments::architectures,
            monte_carlo: false,
        },
        Entry {
            name: "ht-delay",
            summary: "PFPF and MFP at one-way delays of 0, 50, 250, 500, 1000 ms: RMS and \
                      aligned errors, oscillation",
            source: "seed 000 Figs 9-10",
            run: crate::ht_experiments::delay,
            monte_carlo: false,
        },
        Entry {
            name: "ht-stiffness",
            summary: "PFPF with and without a 0.1 s low-pass on the fed-back force at 0.2, 0.4, \
                      0.8 N/mm: RMS error and oscillation",
            source: "seed 000 Table III",
            run: crate::ht_experiments::stiffness,
            monte_carlo: false,
        },
    ]
}

/// The entry named `name` in `entries`.
pub fn find<'a>(entries: &'a [Entry], name: &str) -> Option<&'a Entry> {
    entries.iter().find(|e| e.name == name)
}

/// `x` rounded to `digits` significant digits (for table cells that are read by people; the
/// JSON keeps full precision where it matters through [`Cell::Num`] of unrounded values).
pub fn significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32;
    let scale = 10f64.powi(digits - 1 - e);
    (x * scale).round() / scale
}
