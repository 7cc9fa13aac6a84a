//! `teleop experiment qc-case-study`: seed 003 §IV (the PHANTOM, Table III, gear ratios
//! 0.1–10) through the experiment registry, laid out as the paper reports it — the best
//! force-tracking error `1/β₁*` per sensory configuration and where it occurs, beside the
//! paper's, with the count of Table II's feasibility types per configuration (Fig. 6).
//!
//! The computation is [`teleop_qc::case_study::qc_case_study`]; `teleop qc --case-study` runs the
//! same sweep with its resumable output directory and heatmaps.

use std::sync::atomic::AtomicBool;
use teleop_qc::case_study::{case_study_grid, qc_case_study, Reading, PAPER_BEST_FORCE};
use teleop_qc::sweep::Grid;
use teleop_qc::synthesis::{StaticDkSynthesis, Synthesis};
use teleop_qc::tdpo::{FeasibilityType, Measure, QcOptions};
use teleop_qc::Config;
use teleop_sim::experiment::{Cell, Control, Entry, Options, Report, Table};
use teleop_sim::{Result, SimError};

/// The registry entry.
pub fn entry() -> Entry {
    Entry {
        name: "qc-case-study",
        summary: "seed 003 §IV: best force-tracking error per sensory configuration over gear \
                  ratios 0.1-10 (4 x 10 x 10 cells; --quick: one gear pair, Q_beta1 only)",
        source: "seed 003 §IV, Figs 6-9",
        run,
        monte_carlo: false,
    }
}

/// The quick version: every configuration at the paper's FSLAVE/FNONE optimum (2, 4), the
/// force measure only, a coarse bisection (in the default reading FNONE is type 2 there with
/// dk0: it reports no type-1 cell).
fn quick_problem() -> (Grid, QcOptions) {
    let grid = Grid {
        configs: Config::ALL.to_vec(),
        nm: vec![2.0],
        ns: vec![4.0],
    };
    let mut o = QcOptions::default();
    o.priority = vec![Measure::Force];
    o.rel_tol = 0.25;
    (grid, o)
}

fn run(opts: &Options, control: &Control<'_>) -> Result<Report> {
    let (grid, qc_opts) = if opts.quick {
        quick_problem()
    } else {
        (case_study_grid(), QcOptions::default())
    };
    let synth = StaticDkSynthesis::default();
    // the registry's cancel flag is the sweep's stop flag
    let stop: &AtomicBool = control.cancel;
    let r = qc_case_study(
        &Reading::default(),
        &grid,
        &synth,
        &qc_opts,
        None,
        stop,
        control.progress,
    )
    .map_err(|e| SimError::Invalid(e.to_string()))?;
    let mut report = Report::new(
        "qc-case-study",
        "seed 003 §IV: quantitative comparison of the PHANTOM teleoperator's sensory \
         configurations (Table III) over gear ratios",
        &format!(
            "teleop_qc: generalised plant of Figs 1, 3, 4, Q_beta by bisection with {} synthesis, \
             each closed loop certified by mu analysis",
            synth.name()
        ),
    );
    for (name, v) in [("N_m", &grid.nm), ("N_s", &grid.ns)] {
        let text = v
            .iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        let values: Vec<(&str, f64, &str)> = v.iter().map(|x| (name, *x, "")).collect();
        report.structured(name, &text, &values);
    }
    report.parameter(
        "priority",
        qc_opts
            .priority
            .iter()
            .map(|m| format!("{m:?}"))
            .collect::<Vec<_>>()
            .join(" then "),
    );
    report.quantities("bisection", &[("rel_tol", qc_opts.rel_tol, "")], "");
    report.quantities("wall time", &[("wall time", r.seconds, "s")], "");

    let mut best = Table::new(
        "best_force",
        "best force-tracking error 1/beta1* per configuration (seed 003 §IV-C)",
        &[
            "configuration",
            "1/beta1* (N)",
            "at N_m",
            "at N_s",
            "paper (N)",
            "paper N_m",
            "paper N_s",
        ],
    );
    for &(config, q_paper, nm_paper, ns_paper) in &PAPER_BEST_FORCE {
        let ours = r.best_force.iter().find(|b| b.config == config);
        let (q, nm, ns): (Cell, Cell, Cell) = match ours {
            Some(b) => (b.q.into(), b.gears.nm.into(), b.gears.ns.into()),
            None => ("no type-1 cell".into(), "-".into(), "-".into()),
        };
        best.push(vec![
            config.name().into(),
            q,
            nm,
            ns,
            q_paper.into(),
            nm_paper.into(),
            ns_paper.into(),
        ]);
    }
    report.tables.push(best);

    let mut types = Table::new(
        "feasibility",
        "cells of each Table II feasibility type per configuration (Fig. 6)",
        &["configuration", "type 1", "type 2", "type 3", "failed"],
    );
    for &config in &grid.configs {
        let cells: Vec<_> = r
            .outcome
            .cells
            .iter()
            .filter(|c| c.config == config)
            .collect();
        let count = |t: FeasibilityType| cells.iter().filter(|c| c.kind() == Some(t)).count();
        let failed = cells.iter().filter(|c| c.result.is_none()).count();
        types.push(vec![
            config.name().into(),
            (count(FeasibilityType::Feasible) as f64).into(),
            (count(FeasibilityType::Relaxable) as f64).into(),
            (count(FeasibilityType::Unstabilisable) as f64).into(),
            (failed as f64).into(),
        ]);
    }
    report.tables.push(types);
    report.interrupted = r.outcome.interrupted;
    report.notes.push(
        "Default (geared) reading of Fig. 3: the PHANTOM's inertia reflected through the gear, \
         encoder and friction on the motor, sec. V's 20-40 % uncertainty on the drive. Over the \
         full grid the best errors come out in the paper's order FBOTH < FMASTER < FSLAVE < \
         FNONE, each within a factor 2 of the paper's; the feasibility regions differ at small \
         master gear ratios and there is no type 3 (a zero controller is robustly stable); \
         the type-1 regions are smaller than Fig. 6's with this sweep's constant D-scales, and \
         `teleop qc --case-study --refine dk` re-tests the boundary cells with dynamic ones \
         (docs/commands/qc.md, docs/seed-notes.md, seed 003)."
            .into(),
    );
    if opts.quick {
        report.notes.push(
            "--quick: one gear pair (2, 4), the force measure only, bisection to 25%; the \
             full grid takes minutes (docs/commands/qc.md)."
                .into(),
        );
    }
    Ok(report)
}
