//! `teleop qc SCENARIO` and `teleop qc --case-study`: the quantitative comparison of seed 003 over
//! a grid of gear ratios and sensory configurations, by [`teleop_qc`]. No numerics here.

use crate::error::InputError;
use crate::heatmap::{Heatmap, Panel, Scale};
use crate::progress::Progress;
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use teleop_lti::error::compact;
use teleop_qc::case_study::{case_study_grid, case_study_system_with, case_study_tdpo, Reading};
use teleop_qc::refine::{candidates, mu_prime, refine, RefineOptions, Refinement};
use teleop_qc::scenario::QcScenario;
use teleop_qc::sweep::{best, normalised, run_sweep, CellResult, Grid, SweepOutcome};
use teleop_qc::synthesis::{by_name, EscalatingDk, Synthesis};
use teleop_qc::tdpo::{Measure, QcOptions};
use teleop_qc::{Config, QcSystem};

/// Arguments of `teleop qc`.
#[derive(Debug, Args)]
pub struct QcArgs {
    /// QC scenario file (TOML, docs/commands/qc.md); omit with --case-study
    #[arg(value_name = "SCENARIO")]
    pub scenario: Option<String>,
    /// Run seed 003's case study (§IV, Table III) instead of a scenario
    #[arg(long, conflicts_with = "scenario")]
    pub case_study: bool,
    /// Reading of the case study's Fig. 3 (with --case-study): geared (default: the PHANTOM's
    /// inertia reflected through the gear, encoder and friction on the motor, 20-40 %
    /// uncertainty on the drive) or plain (no manipulator uncertainty, one end-point model)
    #[arg(long, value_name = "NAME")]
    pub reading: Option<String>,
    /// Gear ratios for both N_m and N_s, comma-separated (overrides the file's grid)
    #[arg(long, value_name = "LIST")]
    pub grid: Option<String>,
    /// Master gear ratios N_m, comma-separated (overrides --grid for N_m)
    #[arg(long, value_name = "LIST")]
    pub nm: Option<String>,
    /// Slave gear ratios N_s, comma-separated (overrides --grid for N_s)
    #[arg(long, value_name = "LIST")]
    pub ns: Option<String>,
    /// Sensory configurations, comma-separated (FSLAVE, FBOTH, FNONE, FMASTER)
    #[arg(long, value_name = "LIST")]
    pub configs: Option<String>,
    /// Inner synthesis: dk0 (D-K iteration with constant D-scales), dk (D-K with fitted dynamic
    /// D-scales, slow) or hinf (H-infinity, D = I)
    #[arg(long, value_name = "NAME", default_value = "dk0")]
    pub synthesis: String,
    /// Boundary refinement after the sweep: re-test with dk (D-K with dynamic D-scales,
    /// warm-started from dk0) the type-2 cells whose mu' is at most --refine-mu, and compute
    /// Q_beta1 where they turn type 1 (docs/commands/qc.md, "Boundary refinement")
    #[arg(long, value_name = "NAME")]
    pub refine: Option<String>,
    /// Threshold of --refine: re-test the type-2 cells with mu' <= MU
    #[arg(long, value_name = "MU", default_value_t = 1.5, requires = "refine")]
    pub refine_mu: f64,
    /// Relative tolerance of the bisection on beta1 of the refined cells
    #[arg(long, value_name = "TOL", default_value_t = 0.05, requires = "refine")]
    pub refine_tol: f64,
    /// With --refine, re-compute Q_beta1 of the type-1 cells too (dk0's can be far from what
    /// dynamic D-scales certify)
    #[arg(long, requires = "refine")]
    pub refine_type1: bool,
    /// Relative tolerance of each bisection on beta
    #[arg(
        long,
        value_name = "TOL",
        default_value_t = 0.02,
        allow_hyphen_values = true
    )]
    pub tol: f64,
    /// Directory for one JSON result per grid cell; existing cells are loaded, not recomputed
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write the heatmaps (feasibility, Q_beta1, Q_beta2, Q_beta1 normalised by FBOTH) as SVG
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Write progress lines on stderr when it is not a terminal (one each 10 % or 5 s; a
    /// terminal always shows a bar)
    #[arg(long)]
    pub progress: bool,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
}

fn list(opt: &str, text: &str) -> Result<Vec<f64>, InputError> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| InputError::new(opt, format!("{s:?} is not a number")))
        })
        .collect::<Result<_, _>>()?;
    if v.is_empty() || v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(InputError::new(
            opt,
            "gear ratios must be a non-empty list of positive numbers",
        ));
    }
    Ok(v)
}

/// The problem: system, TDPO, priority, grid (before the command-line overrides).
fn problem(a: &QcArgs) -> Result<(String, QcSystem, teleop_qc::tdpo::Tdpo, Vec<Measure>, Grid)> {
    if a.case_study {
        let name = a.reading.as_deref().unwrap_or("geared");
        let Some(reading) = Reading::by_name(name) else {
            return Err(InputError::new(
                "--reading",
                format!(
                    "unknown reading {name:?} (known: {})",
                    Reading::NAMES.join(", ")
                ),
            )
            .into());
        };
        return Ok((
            format!("seed 003 case study (Table III, PHANTOM, silicone gel; {name} reading)"),
            case_study_system_with(&reading),
            case_study_tdpo(),
            vec![Measure::Force, Measure::Position],
            case_study_grid(),
        ));
    }
    if a.reading.is_some() {
        return Err(InputError::new(
            "--reading",
            "is a reading of the case study: use it with --case-study (a scenario file states its \
             placements itself)",
        )
        .into());
    }
    let Some(path) = &a.scenario else {
        return Err(InputError::new("SCENARIO", "give a scenario file or --case-study").into());
    };
    let (_, src) = crate::sysfile::read_source(path)?;
    let s = QcScenario::parse(&src).map_err(|e| InputError::new(path.clone(), e.to_string()))?;
    Ok((s.name, s.system, s.tdpo, s.priority, s.grid))
}

/// A sweep's error: one reading or writing the `--out` directory is a bad option (exit 2, like
/// every output path), any other a failed computation.
fn out_error(e: teleop_qc::QcError) -> anyhow::Error {
    match e {
        teleop_qc::QcError::Io { .. } => InputError::new("--out", e.to_string()).into(),
        other => other.into(),
    }
}

/// Stop flag set when the file `DIR/STOP` appears (checked twice a second by a watcher thread).
fn stop_watcher(out: Option<&Path>) -> (Arc<AtomicBool>, Arc<AtomicBool>) {
    let stop = Arc::new(AtomicBool::new(false));
    let done = Arc::new(AtomicBool::new(false));
    if let Some(dir) = out {
        let file = dir.join("STOP");
        // a STOP left by an earlier, stopped run would end this one (the resume) at once
        let _ = std::fs::remove_file(&file);
        let (s, d) = (stop.clone(), done.clone());
        std::thread::spawn(move || {
            while !d.load(Ordering::Relaxed) {
                if file.exists() {
                    s.store(true, Ordering::Relaxed);
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(500));
            }
        });
    }
    (stop, done)
}

fn opt_num(x: Option<f64>) -> Value {
    match x {
        Some(v) if v.is_finite() => json!(v),
        _ => Value::Null,
    }
}

fn cell_json(c: &CellResult, cells: &[CellResult]) -> Value {
    let r = c.result.as_ref();
    json!({
        "config": c.config.name(),
        "nm": c.gears.nm,
        "ns": c.gears.ns,
        "type": r.map(|r| r.feasibility.kind.number()),
        "mu_tdpo": opt_num(r.map(|r| r.feasibility.mu_tdpo)),
        "q_force": opt_num(c.q(Measure::Force)),
        "q_position": opt_num(c.q(Measure::Position)),
        "q_human": opt_num(c.q(Measure::Human)),
        "q_environment": opt_num(c.q(Measure::Environment)),
        "q_force_normalised": opt_num(normalised(cells, c, Measure::Force)),
        "evaluations": r.map(|r| r.evaluations),
        "synthesis": r.map(|r| r.synthesis.clone()),
        "seconds": c.seconds,
        "error": c.error,
    })
}

fn fmt_gear(x: f64) -> String {
    format!("{x}")
}

/// The four figures of §IV-C; with a refinement, the feasibility map shows the cells it turned
/// type 1 in a class of their own.
fn plots(
    dir: &Path,
    grid: &Grid,
    out: &SweepOutcome,
    refinement: Option<&Refinement>,
) -> Result<Vec<String>> {
    crate::outdir::create_dir("--plots", dir)?;
    let find = |c: Config, nm: f64, ns: f64| {
        out.cells
            .iter()
            .find(|x| x.config == c && x.gears.nm == nm && x.gears.ns == ns)
    };
    let panels = |f: &dyn Fn(&CellResult) -> Option<f64>| -> Vec<Panel> {
        grid.configs
            .iter()
            .map(|&c| Panel {
                title: c.name().into(),
                x: grid.ns.iter().map(|&x| fmt_gear(x)).collect(),
                y: grid.nm.iter().map(|&x| fmt_gear(x)).collect(),
                values: grid
                    .nm
                    .iter()
                    .map(|&nm| {
                        grid.ns
                            .iter()
                            .map(|&ns| find(c, nm, ns).and_then(f))
                            .collect()
                    })
                    .collect(),
            })
            .collect()
    };
    let figs = [
        (
            "feasibility.svg",
            Heatmap {
                title: "Feasibility of the TDPO (seed 003 Fig. 6)".into(),
                x_label: "N_s".into(),
                y_label: "N_m".into(),
                scale: Scale::Categorical {
                    classes: {
                        let mut v: Vec<(String, String)> = vec![
                            ("type 1: feasible".into(), "#2ca02c".into()),
                            ("type 2: relaxable".into(), "#ffbf00".into()),
                            ("type 3: not stabilisable".into(), "#d62728".into()),
                        ];
                        if refinement.is_some() {
                            v.push(("type 1 by the dk refinement".into(), "#98df8a".into()));
                        }
                        v
                    },
                },
                panels: panels(&|c| {
                    let turned = refinement.is_some_and(|r| {
                        r.refined.iter().any(|x| {
                            x.turned() && x.after.config == c.config && x.after.gears == c.gears
                        })
                    });
                    if turned {
                        Some(3.0)
                    } else {
                        c.kind().map(|k| k.number() as f64 - 1.0)
                    }
                }),
            },
        ),
        (
            "q_force.svg",
            Heatmap {
                title: "Q_beta1: force-tracking error bound (seed 003 Fig. 7)".into(),
                x_label: "N_s".into(),
                y_label: "N_m".into(),
                scale: Scale::Continuous {
                    log: true,
                    label: "1/beta1*, N".into(),
                },
                panels: panels(&|c| c.q(Measure::Force)),
            },
        ),
        (
            "q_position.svg",
            Heatmap {
                title: "Q_beta2: position-tracking error bound (seed 003 Fig. 8)".into(),
                x_label: "N_s".into(),
                y_label: "N_m".into(),
                scale: Scale::Continuous {
                    log: true,
                    label: "1/beta2*".into(),
                },
                panels: panels(&|c| c.q(Measure::Position)),
            },
        ),
        (
            "q_force_normalised.svg",
            Heatmap {
                title: "Q_beta1 normalised by FBOTH (seed 003 Fig. 9)".into(),
                x_label: "N_s".into(),
                y_label: "N_m".into(),
                scale: Scale::Continuous {
                    log: true,
                    label: "Q / Q_FBOTH".into(),
                },
                panels: panels(&|c| normalised(&out.cells, c, Measure::Force)),
            },
        ),
    ];
    let mut written = Vec::new();
    for (name, fig) in figs {
        let path = dir.join(name);
        crate::outdir::write_file("--plots", &path, fig.to_svg().as_bytes())?;
        written.push(path.display().to_string());
    }
    Ok(written)
}

/// The refinement's summary for `--json`.
fn refine_json(
    r: &Refinement,
    seconds: f64,
    ro: &RefineOptions,
    s: Option<&EscalatingDk>,
) -> Value {
    json!({
        "synthesis": s.map(|s| s.name()),
        "mu_max": ro.mu_max,
        "tol": ro.rel_tol,
        "type1": ro.type1,
        "candidates": r.candidates,
        "loaded": r.loaded,
        "interrupted": r.interrupted,
        "turned": r.refined.iter().filter(|c| c.turned()).count(),
        "seconds": seconds,
        "cells": r.refined.iter().map(|c| json!({
            "config": c.after.config.name(),
            "nm": c.after.gears.nm,
            "ns": c.after.gears.ns,
            "mu_before": opt_num(Some(mu_prime(&c.before))),
            "mu_after": opt_num(Some(mu_prime(&c.after))),
            "type": c.after.kind().map(|k| k.number()),
            "q_force_before": opt_num(c.before.q(Measure::Force)),
            "q_force": opt_num(c.after.q(Measure::Force)),
            "seconds": c.after.seconds,
            "error": c.after.error,
        })).collect::<Vec<_>>(),
    })
}

/// The refinement's summary for people: the count, then every re-tested cell.
fn refine_text(
    r: &Refinement,
    seconds: f64,
    ro: &RefineOptions,
    s: Option<&EscalatingDk>,
) -> String {
    let turned = r.refined.iter().filter(|c| c.turned()).count();
    let mut t =
        format!(
        "boundary refinement ({} synthesis) of the type-2 cells with mu' <= {}{}: {} cells ({} \
         loaded) in {:.1} s, {} turned type 1{}\n",
        s.map(|s| s.name()).unwrap_or_default(),
        ro.mu_max,
        if ro.type1 { " and the type-1 cells" } else { "" },
        r.candidates,
        r.loaded,
        seconds,
        turned,
        if r.interrupted {
            " — INTERRUPTED: re-run with the same --out to resume"
        } else {
            ""
        }
    );
    for c in &r.refined {
        t.push_str(&format!(
            "  {:<8} N_m = {:<4} N_s = {:<4} mu' {:.3} -> {:.3}  type {}{}\n",
            c.after.config.name(),
            c.after.gears.nm,
            c.after.gears.ns,
            mu_prime(&c.before),
            mu_prime(&c.after),
            c.after
                .kind()
                .map(|k| k.number().to_string())
                .unwrap_or_else(|| "-".into()),
            match (
                c.before.q(Measure::Force),
                c.after.q(Measure::Force),
                &c.after.error
            ) {
                (_, _, Some(e)) => format!("  failed: {e}"),
                (Some(q0), Some(q), _) => format!("  Q_beta1 {q0:.4} -> {q:.4}"),
                (None, Some(q), _) => format!("  Q_beta1 {q:.4}"),
                _ => String::new(),
            }
        ));
    }
    t.push('\n');
    t
}

/// Run `teleop qc`.
pub fn qc(a: &QcArgs) -> Result<Output> {
    let (name, system, tdpo, priority, mut grid) = problem(a)?;
    if let Some(g) = &a.grid {
        let v = list("--grid", g)?;
        grid.nm = v.clone();
        grid.ns = v;
    }
    if let Some(g) = &a.nm {
        grid.nm = list("--nm", g)?;
    }
    if let Some(g) = &a.ns {
        grid.ns = list("--ns", g)?;
    }
    if let Some(c) = &a.configs {
        grid.configs = c
            .split(',')
            .map(|n| {
                Config::parse(n).ok_or_else(|| {
                    InputError::new(
                        "--configs",
                        format!(
                            "unknown configuration {n:?} (known: FSLAVE, FBOTH, FNONE, FMASTER)"
                        ),
                    )
                })
            })
            .collect::<Result<_, _>>()?;
    }
    let cells = grid
        .configs
        .len()
        .saturating_mul(grid.nm.len())
        .saturating_mul(grid.ns.len());
    let max_cells = teleop_lti::limits::MAX_QC_CELLS;
    if cells > max_cells {
        return Err(InputError::new(
            "grid",
            format!(
                "{} configurations x {} N_m x {} N_s are {} cells; at most {} are allowed",
                grid.configs.len(),
                grid.nm.len(),
                grid.ns.len(),
                teleop_lti::message::count(cells as u64),
                max_cells
            ),
        )
        .into());
    }
    let synth = by_name(&a.synthesis).ok_or_else(|| {
        InputError::new(
            "--synthesis",
            format!("unknown synthesis {:?} (known: dk0, dk, hinf)", a.synthesis),
        )
    })?;
    if !(a.tol > 0.0 && a.tol < 1.0) {
        return Err(InputError::new(
            "--tol",
            format!("must lie in (0, 1), got {}", compact(a.tol)),
        )
        .into());
    }
    let refining = match a.refine.as_deref() {
        None => None,
        Some("dk") => Some(EscalatingDk::default()),
        Some(other) => {
            return Err(InputError::new(
                "--refine",
                format!("unknown refinement {other:?} (known: dk)"),
            )
            .into())
        }
    };
    if !(a.refine_mu >= 1.0 && a.refine_mu.is_finite()) {
        return Err(InputError::new(
            "--refine-mu",
            format!(
                "must be a finite number >= 1 (type-2 cells have mu' > 1), got {}",
                compact(a.refine_mu)
            ),
        )
        .into());
    }
    if !(a.refine_tol > 0.0 && a.refine_tol < 1.0) {
        return Err(InputError::new(
            "--refine-tol",
            format!("must lie in (0, 1), got {}", compact(a.refine_tol)),
        )
        .into());
    }
    let mut opts = QcOptions::default();
    opts.priority = priority;
    opts.rel_tol = a.tol;
    // the output directories are checked before the sweep, not found unwritable at its end
    if let Some(dir) = &a.out {
        crate::outdir::create_dir("--out", dir)?;
    }
    if let Some(dir) = &a.plots {
        crate::outdir::create_dir("--plots", dir)?;
    }
    let pb = Progress::new("teleop qc", "cells", grid.len() as u64, a.progress);
    let (stop, done) = stop_watcher(a.out.as_deref());
    // Ctrl-C and SIGTERM stop the sweep as `DIR/STOP` does
    let _stoppable = crate::interrupt::Stoppable::new(Arc::clone(&stop));
    let t = std::time::Instant::now();
    let progress = |d: usize, n: usize| pb.set(d as u64, n as u64);
    let outcome = run_sweep(
        &system,
        &tdpo,
        &grid,
        synth.as_ref(),
        &opts,
        a.out.as_deref(),
        &stop,
        &progress,
    );
    pb.finish();
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => {
            done.store(true, Ordering::Relaxed);
            return Err(out_error(e));
        }
    };
    let sweep_seconds = t.elapsed().as_secs_f64();
    // the boundary refinement: after a complete sweep only (an interrupted one resumes first)
    let refinement = match &refining {
        Some(synth_r) if !outcome.interrupted => {
            let ro = RefineOptions {
                mu_max: a.refine_mu,
                rel_tol: a.refine_tol,
                type1: a.refine_type1,
                ..RefineOptions::default()
            };
            let n = candidates(&outcome.cells, &ro).len();
            let pb = Progress::new("teleop qc --refine", "cells", n as u64, a.progress);
            let progress = |d: usize, n: usize| pb.set(d as u64, n as u64);
            let t_r = std::time::Instant::now();
            let r = refine(
                &system,
                &tdpo,
                &outcome.cells,
                synth_r,
                &opts,
                &ro,
                a.out.as_deref(),
                &stop,
                &progress,
            );
            pb.finish();
            Some((r, t_r.elapsed().as_secs_f64(), ro))
        }
        _ => None,
    };
    done.store(true, Ordering::Relaxed);
    let refinement = match refinement {
        Some((r, secs, ro)) => Some((r.map_err(out_error)?, secs, ro)),
        None => None,
    };
    let outcome = match &refinement {
        Some((r, _, _)) => SweepOutcome {
            cells: r.cells.clone(),
            loaded: outcome.loaded,
            interrupted: outcome.interrupted || r.interrupted,
        },
        None => outcome,
    };
    let seconds = t.elapsed().as_secs_f64();
    let bests = best(&outcome.cells, &grid.configs, Measure::Force);
    let best_pos = best(&outcome.cells, &grid.configs, Measure::Position);
    let written = match &a.plots {
        Some(dir) => plots(dir, &grid, &outcome, refinement.as_ref().map(|r| &r.0))?,
        None => vec![],
    };
    let failed: Vec<&CellResult> = outcome.cells.iter().filter(|c| c.error.is_some()).collect();
    if !outcome.cells.is_empty() && failed.len() == outcome.cells.len() {
        // nothing was computed: a failed computation, exit 1 (the cells are on disk for a retry)
        anyhow::bail!(
            "every one of the {} cells failed; the first: {}",
            failed.len(),
            failed[0].error.as_deref().unwrap_or("")
        );
    }
    // --refine asked for, but the sweep was interrupted: say so (the refinement runs on the
    // resumed, complete sweep)
    let skipped = (refining.is_some() && refinement.is_none())
        .then_some("the sweep was interrupted; re-run with the same --out to resume and refine");
    let json = json!({
        "name": name,
        "synthesis": synth.name(),
        "tdpo": {"beta1": tdpo.b1, "beta2": tdpo.b2, "beta_zh": tdpo.bzh, "beta_ze": tdpo.bze},
        "grid": {"configs": grid.configs.iter().map(|c| c.name()).collect::<Vec<_>>(),
                 "nm": grid.nm, "ns": grid.ns},
        "best_force": bests.iter().map(|b| json!({"config": b.config.name(), "q": b.q,
            "nm": b.gears.nm, "ns": b.gears.ns})).collect::<Vec<_>>(),
        "best_position": best_pos.iter().map(|b| json!({"config": b.config.name(), "q": b.q,
            "nm": b.gears.nm, "ns": b.gears.ns})).collect::<Vec<_>>(),
        "cells": outcome.cells.iter().map(|c| cell_json(c, &outcome.cells)).collect::<Vec<_>>(),
        "loaded": outcome.loaded,
        "interrupted": outcome.interrupted,
        "refine": refinement.as_ref().map(|(r, secs, ro)| refine_json(r, *secs, ro, refining.as_ref())),
        "refine_skipped": skipped,
        "seconds": seconds,
        "plots": written,
    });
    let mut text = format!(
        "QC of {name} ({} synthesis, mu-certified)\nTDPO: beta1' = {}, beta2' = {}, beta_zh' = {}, \
         beta_ze' = {}\n{} cells ({} loaded from --out) in {:.1} s{}\n\n",
        synth.name(),
        tdpo.b1,
        tdpo.b2,
        tdpo.bzh,
        tdpo.bze,
        outcome.cells.len(),
        outcome.loaded,
        sweep_seconds,
        if outcome.interrupted {
            " — INTERRUPTED: re-run with the same --out to resume"
        } else {
            ""
        }
    );
    if let Some((r, secs, ro)) = &refinement {
        text.push_str(&refine_text(r, *secs, ro, refining.as_ref()));
    }
    if let Some(why) = skipped {
        text.push_str(&format!("refinement not run: {why}\n\n"));
    }
    text.push_str(&format!(
        "feasibility (type 1/2/3 cells) and best force-tracking error 1/beta1*{}:\n",
        if refinement.is_some() {
            " after the refinement"
        } else {
            ""
        }
    ));
    for &c in &grid.configs {
        let count = |k: u8| {
            outcome
                .cells
                .iter()
                .filter(|x| x.config == c && x.kind().map(|t| t.number()) == Some(k))
                .count()
        };
        let b = bests.iter().find(|b| b.config == c);
        let bp = best_pos.iter().find(|b| b.config == c);
        text.push_str(&format!(
            "  {:<8} types {:>3}/{:>3}/{:>3}   best force {}   best position {}\n",
            c.name(),
            count(1),
            count(2),
            count(3),
            b.map(|b| format!("{:.4} at N_m = {}, N_s = {}", b.q, b.gears.nm, b.gears.ns))
                .unwrap_or_else(|| "- (no type-1 cell)".into()),
            bp.map(|b| format!("{:.4} at N_m = {}, N_s = {}", b.q, b.gears.nm, b.gears.ns))
                .unwrap_or_else(|| if refinement.is_some() {
                    "- (refined cells carry Q_beta1 only)".into()
                } else {
                    "-".into()
                }),
        ));
    }
    if !failed.is_empty() {
        text.push_str(&format!("\n{} cells failed:\n", failed.len()));
        for c in failed {
            text.push_str(&format!(
                "  {} N_m = {} N_s = {}: {}\n",
                c.config,
                c.gears.nm,
                c.gears.ns,
                c.error.as_deref().unwrap_or("")
            ));
        }
    }
    for w in &written {
        text.push_str(&format!("wrote {w}\n"));
    }
    Ok(Output { json, text })
}
