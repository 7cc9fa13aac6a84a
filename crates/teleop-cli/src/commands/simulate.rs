//! `teleop simulate SCENARIO`: time-domain simulation of a scenario's loop with its metrics as
//! text or JSON, the time series as CSV (`--csv FILE`) and SVG plots of positions and forces
//! (`--plots DIR`). The linear loop ([`teleop_sim::scenario_sim::simulate`]) runs unless the
//! scenario asks for a human-loop option ([`teleop_model::sim_spec::needs_human_engine`]: a wall,
//! free space, several axes, rendering details, a lossy network, an online estimator, passivity
//! control) — then the human-loop engine ([`teleop_sim::human_loop::simulate_human`]) does, and
//! the output adds its metrics and plots (energy; the estimate of model-mediated loops).

use crate::commands::analyze::{load_for_simulation, scenario_json, AnalyzeArgs};
use crate::error::InputError;
use crate::render::num;
use crate::svg::{Plot, Series, Style};
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::json;
use std::path::Path;
use teleop_lti::error::compact;
use teleop_model::scenario::SystemKind;
use teleop_model::sim_spec::needs_human_engine;
use teleop_sim::human_loop::{simulate_human, HumanMetrics};
use teleop_sim::scenario_sim::{
    simulate as run_simulation, RunMetrics, SimRun, TrackingPairs, DIVERGENCE_BOUND,
};
use teleop_sim::SimError;

/// Arguments of `teleop simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML, see docs/scenario.md; `-` for stdin); its optional [simulation]
    /// table sets the duration, step and trajectory, and its human-loop options (a wall,
    /// axes, rendering, network, model, sensor, passivity) select the human-loop engine
    #[arg(value_name = "SCENARIO")]
    pub file: String,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
    /// Write the time series (t, the input, every loop signal, channel energy) as CSV
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Write SVG plots of positions and forces against time into this directory (created if
    /// needed)
    #[arg(long, value_name = "DIR")]
    pub plots: Option<String>,
    /// Simulated time, s, replacing the scenario's simulation.duration
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
}

/// A simulation error that is the user's input (a delay that is not a whole number of steps,
/// a trajectory file) becomes an [`InputError`] naming the scenario; others stay computation
/// errors (which [`crate::run`] prefixes with the scenario's name, once).
fn classify(source: &str, e: SimError) -> anyhow::Error {
    match e {
        SimError::Parameter { .. } | SimError::Csv { .. } | SimError::Io { .. } => {
            InputError::new(source, e.to_string()).into()
        }
        other => anyhow::Error::new(other),
    }
}

/// The signals plotted, by kind: positions and forces.
/// The plotted columns: positions, then the two forces the metrics compare
/// ([`TrackingPairs::of_outputs`]: `u_m`, `u_s` for PEB/DFR, `f_h`, `f_e` for the four-channel
/// loop, which has no controller-force outputs).
fn plotted(run: &SimRun) -> ([&'static str; 3], [&'static str; 2]) {
    match run.kind {
        SystemKind::Human => (["x_o_star", "x_o", "x_n"], ["f_h", "f_n"]),
        SystemKind::Robot => {
            let pairs = TrackingPairs::of_outputs(run.kind, run.record.names());
            (["x_m", "x_s", "x_m"], [pairs.felt.0, pairs.environment.0])
        }
    }
}

/// At most this many points per plotted series (the run is decimated).
const PLOT_POINTS: usize = 2000;

fn series(run: &SimRun, name: &str, style: Style) -> Result<Series> {
    let t = run.column("t")?;
    let y = run.column(name)?;
    let stride = t.len().div_ceil(PLOT_POINTS).max(1);
    Ok(Series {
        name: name.to_string(),
        points: t
            .iter()
            .zip(y)
            .step_by(stride)
            .map(|(&a, &b)| (a, b))
            .collect(),
        style,
    })
}

fn write_plots(dir: &Path, title: &str, run: &SimRun, engine: Engine) -> Result<Vec<String>> {
    crate::outdir::create_dir("--plots", dir)?;
    let (pos, force) = plotted(run);
    let mut pos_series = Vec::new();
    for (i, name) in pos.iter().enumerate() {
        if pos[..i].contains(name) {
            continue;
        }
        let style = if i == 0 && run.kind == SystemKind::Human {
            Style::Dashed
        } else {
            Style::Line
        };
        pos_series.push(series(run, name, style)?);
    }
    let force_series = force
        .iter()
        .map(|n| series(run, n, Style::Line))
        .collect::<Result<Vec<_>>>()?;
    let mut plots = vec![
        (
            "positions.svg",
            Plot {
                title: format!("{title}: positions"),
                x_label: "t (s)".into(),
                y_label: "position (m)".into(),
                log_x: false,
                log_y: false,
                series: pos_series,
            },
        ),
        (
            "forces.svg",
            Plot {
                title: format!("{title}: forces"),
                x_label: "t (s)".into(),
                y_label: "force (N)".into(),
                log_x: false,
                log_y: false,
                series: force_series,
            },
        ),
    ];
    if engine != Engine::Linear {
        plots.push((
            "energy.svg",
            Plot {
                title: format!("{title}: channel energy"),
                x_label: "t (s)".into(),
                y_label: "energy (J)".into(),
                log_x: false,
                log_y: false,
                series: ["energy", "energy_observed", "dissipated"]
                    .iter()
                    .map(|n| series(run, n, Style::Line))
                    .collect::<Result<Vec<_>>>()?,
            },
        ));
    }
    if engine == Engine::HumanModelMediated {
        plots.push((
            "estimate.svg",
            Plot {
                title: format!("{title}: environment estimate"),
                x_label: "t (s)".into(),
                y_label: "k_e_hat (N/m), b_e_hat (N s/m)".into(),
                log_x: false,
                log_y: false,
                series: ["k_e_hat", "b_e_hat"]
                    .iter()
                    .map(|n| series(run, n, Style::Line))
                    .collect::<Result<Vec<_>>>()?,
            },
        ));
    }
    let mut written = Vec::new();
    for (name, plot) in plots {
        let path = dir.join(name);
        crate::outdir::write_file("--plots", &path, plot.to_svg().as_bytes())?;
        written.push(path.display().to_string());
    }
    Ok(written)
}

fn metrics_text(m: &RunMetrics, kind: SystemKind) -> String {
    let (lead, follow) = match kind {
        SystemKind::Human => ("x_o", "x_n"),
        SystemKind::Robot => ("x_m", "x_s"),
    };
    let mut s = String::new();
    s.push_str(&format!(
        "RMS position error ({lead} - {follow}): {} m\n",
        num(m.rms_position_error)
    ));
    s.push_str(&format!("RMS force error: {} N\n", num(m.rms_force_error)));
    if !m.steady_state_position.per_segment.is_empty() {
        s.push_str(&format!(
            "steady-state error (mean |.| over {} dwells): {} m, {} N\n",
            m.steady_state_position.per_segment.len(),
            num(m.steady_state_position.mean_abs),
            num(m.steady_state_force.mean_abs)
        ));
    }
    match &m.lag {
        Some(l) => s.push_str(&format!(
            "lag of {follow} behind {lead}: {} s (correlation {})\n",
            num(l.lag),
            num(l.correlation)
        )),
        None => s.push_str(&format!(
            "lag: not computable ({})\n",
            m.lag_reason
                .as_deref()
                .map_or("no reason given", |r| r.trim_start_matches("lag: "))
        )),
    }
    s.push_str(&format!(
        "oscillation index (position error energy above 2 Hz): {}\n",
        num(m.oscillation_index)
    ));
    s.push_str(&format!(
        "channel energy: absorbed {} J, least {} J, net produced {} J\n",
        num(m.channel_energy.absorbed),
        num(m.channel_energy.min_absorbed),
        num(m.channel_energy.net_produced)
    ));
    s.push_str(&format!("largest |{follow}|: {} m\n", num(m.max_follower)));
    s
}

/// A run whose signals left [`DIVERGENCE_BOUND`] is a failed computation (exit 1), not a table
/// of infinities: the error says when, which signal, and the metrics of the run up to then.
fn check_divergence(run: &SimRun) -> Result<()> {
    let Some(d) = run.divergence() else {
        return Ok(());
    };
    let value = if d.value.is_finite() {
        format!(
            "reached {} (beyond ±{})",
            num(d.value),
            num(DIVERGENCE_BOUND)
        )
    } else {
        format!(
            "became {}",
            if d.value.is_nan() { "NaN" } else { "infinite" }
        )
    };
    let before = run.truncated(d.finite_samples);
    let upto = match before.metrics() {
        Ok(m) if d.finite_samples >= 2 => {
            let (lead, follow) = match run.kind {
                SystemKind::Human => ("x_o", "x_n"),
                SystemKind::Robot => ("x_m", "x_s"),
            };
            format!(
                "up to then ({} samples): RMS position error ({lead} - {follow}) {} m, RMS force \
                 error {} N, largest |{follow}| {} m",
                d.finite_samples,
                num(m.rms_position_error),
                num(m.rms_force_error),
                num(m.max_follower)
            )
        }
        _ => "no metrics: it diverged at its first samples".to_string(),
    };
    Err(anyhow::anyhow!(
        "the simulation diverged at t = {} s: {} {value}; {upto}",
        num(d.time),
        teleop_lti::message::key(&d.signal)
    ))
}

/// Which simulator ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Engine {
    /// The linear loop of the analysis.
    Linear,
    /// The human-loop engine.
    Human,
    /// The human-loop engine with a model-mediated architecture.
    HumanModelMediated,
}

fn engine_text(m: &HumanMetrics) -> String {
    let mut s = format!(
        "passivity: least observed channel energy {} J, dissipated {} J
",
        num(m.min_observed_energy),
        num(m.dissipated)
    );
    s.push_str(&format!(
        "contact: {} of the time, largest normal force {} N
",
        num(m.contact_fraction),
        num(m.max_contact_force)
    ));
    if let Some([k, b]) = m.final_estimate {
        s.push_str(&format!(
            "final estimate: k_e_hat {} N/m, b_e_hat {} N s/m
",
            num(k),
            num(b)
        ));
    }
    if let Some([f, b]) = m.packets_lost {
        s.push_str(&format!(
            "packets lost: {f} operator->novice, {b} novice->operator
"
        ));
    }
    s
}

/// Run `teleop simulate`.
pub fn simulate(args: &SimulateArgs) -> Result<Output> {
    let (source, mut scenario) = load_for_simulation(&AnalyzeArgs {
        file: Some(args.file.clone()),
        json: args.json,
        w: None,
        plots: None,
    })?;
    if let Some(d) = args.duration {
        if !d.is_finite() || d <= 0.0 {
            return Err(InputError::new(
                "--duration",
                format!("must be a number of seconds > 0, got {}", compact(d)),
            )
            .into());
        }
        scenario.simulation.duration = Some(d);
    }
    if let Some(dir) = &args.plots {
        // checked before the run, not found unwritable at its end
        crate::outdir::create_dir("--plots", Path::new(dir))?;
    }
    let (run, m, human) = if needs_human_engine(&scenario) {
        let h = simulate_human(&scenario).map_err(|e| classify(&source, e))?;
        check_divergence(&h.run)?;
        let mm = teleop_model::scenario::human_architecture_spec(&scenario.architecture)
            .is_some_and(|a| a.model_mediated);
        let hm = h.metrics(mm).map_err(|e| classify(&source, e))?;
        let engine = if mm {
            Engine::HumanModelMediated
        } else {
            Engine::Human
        };
        (h.run, hm.base.clone(), Some((hm, engine)))
    } else {
        let run = run_simulation(&scenario).map_err(|e| classify(&source, e))?;
        check_divergence(&run)?;
        let m = run.metrics().map_err(|e| classify(&source, e))?;
        (run, m, None)
    };
    let engine = human.as_ref().map_or(Engine::Linear, |h| h.1);
    let title = scenario.title();
    let steps = run.record.len();
    let mut text = format!(
        "{source}: {title}, one-way delay {} s\nsimulated {} s at a step of {} s ({steps} samples)\n",
        num(scenario.channel.delay),
        num(run.dt * (steps - 1) as f64),
        num(run.dt)
    );
    text.push_str(&metrics_text(&m, run.kind));
    if let Some((hm, _)) = &human {
        text.push_str(&engine_text(hm));
    }
    let mut json = json!({
        "scenario": scenario_json(&source, &scenario),
        "dt": run.dt,
        "samples": steps,
        "engine": if engine == Engine::Linear { "linear" } else { "human_loop" },
        "metrics": m,
    });
    if let Some((hm, _)) = &human {
        json["metrics"] = json!(hm);
    }
    if let Some(path) = &args.csv {
        let mut csv = Vec::new();
        run.record
            .write_csv(&mut csv)
            .map_err(|e| anyhow::anyhow!("cannot format the time series: {e}"))?;
        crate::outdir::write_file("--csv", Path::new(path), &csv)?;
        text.push_str(&format!("time series: {path}\n"));
        json["csv"] = json!(path);
    }
    if let Some(dir) = &args.plots {
        let written = write_plots(Path::new(dir), &title, &run, engine)?;
        text.push_str(&format!("plots: {}\n", written.join(", ")));
        json["plots"] = json!(written);
    }
    Ok(Output { json, text })
}
