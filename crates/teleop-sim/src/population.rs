//! Monte Carlo over novices: seed 000's loop with the novice's parameters drawn around Table I,
//! run in parallel, summarised as distributions.
//!
//! ## The distribution
//! Each novice parameter `θ ∈ {m_n, b_n, k_n}` (seed 000 eq. (1)) is drawn independently,
//! log-normal with median the Table I value `θ₀` and coefficient of variation `c`:
//!
//! ```text
//!   θ = θ₀ · exp(σ z),   z ~ N(0, 1),   σ = √(ln(1 + c²)),
//! ```
//!
//! so that `θ > 0` always (a mass, a damping and a stiffness), `sd(θ)/E(θ) = c` exactly and the
//! median is `θ₀` (the mean is `θ₀ e^{σ²/2}`). The default `c = 0.3` is our choice: the paper
//! publishes one set of parameters, measured lags of 200–350 ms and steady-state errors below
//! 3 mm across its subjects, a spread of this order. Run `i` draws from its own generator
//! seeded `splitmix64` of `seed + i` ([`crate::rng`]), so a run is reproducible alone and the
//! population does not depend on the number of threads.
//!
//! ## Runs and metrics
//! Each run simulates the scenario's linear loop ([`crate::scenario_sim::LinearLoop`], exact
//! ZOH at its step) driven by its `[simulation.trajectory]`, and keeps only the signals the
//! metrics need (no full record): RMS position error `x_o − x_n` and force error
//! `f_h − f_n`, the mean steady-state error over the dwells of a step-like trajectory, the
//! novice's lag by cross-correlation ([`crate::metrics::lag`], ±2 s search) on the signals
//! decimated to 100 Hz (the search costs `O(N K)`; the parabolic refinement keeps sub-sample
//! resolution), and the oscillation index.
//!
//! ## Parallelism, progress, interruption
//! Runs are distributed by rayon over its thread pool; each finished run calls
//! [`Control::progress`]; [`Control::cancel`] is checked before each run starts, so an
//! interrupted population holds the runs that finished (`interrupted = true`).
//!
//! ## Summaries
//! [`Summary`]: mean, sample standard deviation (`n − 1`), minimum, maximum and the 5, 25, 50,
//! 75, 95 % percentiles by linear interpolation between order statistics (Hyndman & Fan,
//! *Sample quantiles in statistical packages*, Am. Stat. 50(4), 1996, definition 7 — numpy's
//! default). Non-finite values (a diverged run) are counted apart and left out.

use crate::error::{non_negative, positive, Result, SimError};
use crate::experiment::Control;
use crate::metrics;
use crate::rng::{splitmix64, Xoshiro256StarStar};
use crate::scenario_sim::{trajectory_of, LinearLoop, OSCILLATION_CUTOFF_HZ};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use teleop_model::params::Novice;
use teleop_model::scenario::{Scenario, SystemKind};

/// A log-normal draw with median `median` and coefficient of variation `cv` (module docs).
pub fn lognormal(rng: &mut Xoshiro256StarStar, median: f64, cv: f64) -> f64 {
    let sigma = (1.0 + cv * cv).ln().sqrt();
    median * (sigma * rng.normal()).exp()
}

/// A novice drawn around `base` with coefficient of variation `cv` on each parameter.
pub fn draw_novice(rng: &mut Xoshiro256StarStar, base: &Novice, cv: f64) -> Novice {
    Novice {
        m_n: lognormal(rng, base.m_n, cv),
        b_n: lognormal(rng, base.b_n, cv),
        k_n: lognormal(rng, base.k_n, cv),
    }
}

/// The generator of run `i` of a population seeded `seed`.
pub fn run_rng(seed: u64, i: usize) -> Xoshiro256StarStar {
    let mut s = seed.wrapping_add(i as u64);
    Xoshiro256StarStar::seed_from_u64(splitmix64(&mut s))
}

/// Summary statistics of a sample (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Number of finite values.
    pub n: usize,
    /// Number of non-finite values left out.
    pub non_finite: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1; 0 for one value).
    pub sd: f64,
    /// Minimum.
    pub min: f64,
    /// 5 % percentile.
    pub p5: f64,
    /// 25 % percentile.
    pub p25: f64,
    /// Median.
    pub p50: f64,
    /// 75 % percentile.
    pub p75: f64,
    /// 95 % percentile.
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

/// The percentile `q ∈ [0, 1]` of sorted values (Hyndman & Fan definition 7).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, frac) = (h.floor() as usize, h - h.floor());
    match sorted.get(lo + 1) {
        Some(next) => sorted[lo] + frac * (next - sorted[lo]),
        None => sorted[lo],
    }
}

/// Summarise `values` (NaN fields when none is finite).
pub fn summarize(values: &[f64]) -> Summary {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else if n == 1 {
        0.0
    } else {
        f64::NAN
    };
    Summary {
        n,
        non_finite: values.len() - n,
        mean,
        sd,
        min: v.first().copied().unwrap_or(f64::NAN),
        p5: percentile(&v, 0.05),
        p25: percentile(&v, 0.25),
        p50: percentile(&v, 0.5),
        p75: percentile(&v, 0.75),
        p95: percentile(&v, 0.95),
        max: v.last().copied().unwrap_or(f64::NAN),
    }
}

/// Run `f(i)` for `i in 0..n` in parallel (rayon), calling `ctl.progress` as runs finish and
/// skipping the runs not started when `ctl.cancel` is set. Returns the finished runs in index
/// order and whether the population was interrupted.
pub fn monte_carlo<T: Send>(
    n: usize,
    ctl: &Control<'_>,
    f: impl Fn(usize) -> Result<T> + Sync,
) -> Result<(Vec<T>, bool)> {
    let done = AtomicUsize::new(0);
    let out: Vec<Option<Result<T>>> = (0..n)
        .into_par_iter()
        .map(|i| {
            if ctl.cancelled() {
                return None;
            }
            let r = f(i);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            (ctl.progress)(d, n);
            Some(r)
        })
        .collect();
    let interrupted = out.iter().any(Option::is_none);
    let mut runs = Vec::with_capacity(n);
    for r in out.into_iter().flatten() {
        runs.push(r?);
    }
    Ok((runs, interrupted))
}

/// One novice's run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoviceRun {
    /// The novice drawn.
    pub novice: Novice,
    /// RMS of `x_o − x_n`, m.
    pub rms_position_error: f64,
    /// RMS of `f_h − f_n`, N.
    pub rms_force_error: f64,
    /// Mean |steady-state position error| over the dwells, m.
    pub steady_state_error: f64,
    /// Lag of `x_n` behind `x_o`, s (NaN when it cannot be computed).
    pub lag: f64,
    /// Oscillation index of the position error.
    pub oscillation_index: f64,
}

/// A population of novices.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Population {
    /// The runs finished, in index order.
    pub runs: Vec<NoviceRun>,
    /// Whether the population was interrupted before every run started.
    pub interrupted: bool,
}

impl Population {
    /// The summary of one metric over the runs.
    pub fn summary(&self, metric: impl Fn(&NoviceRun) -> f64) -> Summary {
        let v: Vec<f64> = self.runs.iter().map(metric).collect();
        summarize(&v)
    }
}

/// Simulate the human scenario `s` with novice `novice` for `duration` s at the scenario's step,
/// keeping only what [`NoviceRun`] needs.
///
/// Errors: not a human scenario, a loop that cannot be built or discretised, a bad trajectory.
pub fn novice_run(s: &Scenario, novice: Novice, duration: f64) -> Result<NoviceRun> {
    if s.system != SystemKind::Human {
        return Err(SimError::Invalid(
            "a novice population needs a human scenario".into(),
        ));
    }
    positive("duration", duration)?;
    let mut s = s.clone();
    s.novice = Some(novice);
    let dt = s.simulation.step(s.sampling.as_ref());
    let sys = teleop_model::analysis::scenario_closed_loop(&s)
        .map_err(|e| SimError::Invalid(e.to_string()))?
        .ok_or_else(|| SimError::Invalid(format!("no loop for {}", s.architecture)))?;
    let trajectory = trajectory_of(&s, duration)?;
    let mut lp = LinearLoop::new(&sys, dt)?;
    let idx = |name: &str| -> Result<usize> {
        lp.output_names()
            .iter()
            .position(|o| o == name)
            .ok_or_else(|| SimError::Invalid(format!("the loop has no output {name:?}")))
    };
    let (ixo, ixn, ifh, ifn) = (idx("x_o")?, idx("x_n")?, idx("f_h")?, idx("f_n")?);
    let n = (duration / dt).round() as usize + 1;
    let stride = ((0.01 / dt).round() as usize).max(1);
    let mut e_x = Vec::with_capacity(n);
    let (mut sf, mut xo_d, mut xn_d) = (0.0, Vec::new(), Vec::new());
    let mut u = vec![0.0; lp.input_names().len()];
    for k in 0..n {
        u[0] = trajectory.position(k as f64 * dt);
        let y = lp.step(&u);
        e_x.push(y[ixo] - y[ixn]);
        let ef = y[ifh] - y[ifn];
        sf += ef * ef;
        if k % stride == 0 {
            xo_d.push(y[ixo]);
            xn_d.push(y[ixn]);
        }
    }
    let ddt = dt * stride as f64;
    let span = ddt * xo_d.len() as f64;
    let lag = metrics::lag(&xo_d, &xn_d, ddt, 2.0f64.min(span / 3.0))
        .map(|l| l.lag)
        .unwrap_or(f64::NAN);
    let steady = metrics::steady_state_error(&e_x, 0.0, dt, trajectory.segments(), 0.5)?;
    Ok(NoviceRun {
        novice,
        rms_position_error: metrics::rms(&e_x),
        rms_force_error: (sf / n as f64).sqrt(),
        steady_state_error: steady.mean_abs,
        lag,
        oscillation_index: metrics::oscillation_index(&e_x, dt, OSCILLATION_CUTOFF_HZ)?,
    })
}

/// `n` novices drawn around the scenario's novice (Table I when absent) with coefficient of
/// variation `cv`, each simulated for `duration` s (see the [module documentation](self)).
///
/// Errors: `n = 0`, a negative or non-finite `cv`, and the errors of [`novice_run`].
pub fn novice_population(
    s: &Scenario,
    n: usize,
    cv: f64,
    seed: u64,
    duration: f64,
    ctl: &Control<'_>,
) -> Result<Population> {
    if n == 0 || n > teleop_lti::limits::MAX_RUNS {
        return Err(SimError::Parameter {
            key: "runs".into(),
            value: n as f64,
            problem: format!(
                "a population needs between 1 and {} runs",
                teleop_lti::limits::MAX_RUNS
            ),
        });
    }
    non_negative("cv", cv)?;
    let base = s.novice.unwrap_or_default();
    let (runs, interrupted) = monte_carlo(n, ctl, |i| {
        let novice = draw_novice(&mut run_rng(seed, i), &base, cv);
        novice_run(s, novice, duration)
    })?;
    Ok(Population { runs, interrupted })
}

/// Seed 000's Table I scenario with architecture `arch` (PFPF or MFP gains: `k_fo = 1`,
/// `k_pn = 2` 1/s, `k_fn = 0.01` m/(N·s); MFP's estimate `k̂_e = 10` N/m, `b̂_e = 1` N·s/m)
/// at the paper's nominal zero delay (2 ms each way, [`crate::ht_experiments::NOMINAL_DELAY`]),
/// stepped at 1 ms, driven by the default step-like trajectory (levels uniform on ±5 cm, 2 s
/// dwells, 0.5 s moves, seed 1) — `examples/human_pfpf.toml` and `examples/human_mfp.toml`
/// with that delay.
pub fn table_one_scenario(arch: &str) -> Result<Scenario> {
    let text = format!(
        "system = \"human\"\narchitecture = \"{arch}\"\n\
         [operator]\nm_o = 0.1\nb_o = 0.1\nk_o1 = 0.01\nk_o2 = 80.0\nk_a = 100.0\n\
         [novice]\nm_n = 0.02\nb_n = 0.275\nk_n = 1.0\n\
         [environment]\nk_e = 10.0\nb_e = 1.0\n{}\
         [gains]\n{}k_pn = 2.0\nk_fn = 0.01\n\
         [channel]\ndelay = {}\n",
        if arch.starts_with('M') {
            "[estimate]\nk_e_hat = 10.0\nb_e_hat = 1.0\n"
        } else {
            ""
        },
        if arch.starts_with('M') {
            ""
        } else {
            "k_fo = 1.0\n"
        },
        crate::ht_experiments::NOMINAL_DELAY,
    );
    Scenario::parse(&text).map_err(|e| SimError::Invalid(format!("{arch} scenario: {e}")))
}

/// A metric read off one run.
type Metric = fn(&NoviceRun) -> f64;

/// The default coefficient of variation of the novice parameters.
pub const DEFAULT_CV: f64 = 0.3;

/// `ht-population` (the experiment registry's entry): PFPF and MFP at zero delay over a
/// population of novices (default 1000 runs of 60 s; `--quick` 40 runs of 20 s).
pub fn run_experiment(
    opts: &crate::experiment::Options,
    ctl: &Control<'_>,
) -> Result<crate::experiment::Report> {
    use crate::experiment::{significant, Cell, Report, Table};
    let n = opts.runs.unwrap_or(if opts.quick { 40 } else { 1000 });
    let duration = if opts.quick { 20.0 } else { 60.0 };
    let mut report = Report::new(
        "ht-population",
        "seed 000 §II-G: the spread of tracking over novices drawn around Table I (PFPF, MFP, \
         zero delay)",
        "linear loop of the analysis (teleop_sim::scenario_sim::LinearLoop, exact ZOH at 1 ms, \
         Table I's linear environment k_e 10 N/m, b_e 1 N s/m), rayon-parallel",
    );
    report.parameter(
        "novice distribution",
        format!(
            "m_n, b_n, k_n independent log-normal, median Table I (0.02 kg, 0.275 N s/m, 1 N/m), \
             coefficient of variation {DEFAULT_CV}"
        ),
    );
    report.parameter(
        "gains",
        "PFPF k_fo 1, k_pn 2 1/s, k_fn 0.01 m/(N s); MFP k_pn 2 1/s, k_fn 0.01 m/(N s), \
         estimate k_e_hat 10 N/m, b_e_hat 1 N s/m",
    );
    report.parameter(
        "operator",
        "Table I: m_o 0.1 kg, b_o 0.1 N s/m, k_o1 0.01 N/m, k_o2 80 N s/m, k_a 100 N/(m s)",
    );
    report.parameter(
        "trajectory",
        "step-like: levels uniform on +-5 cm, 2 s dwells, 0.5 s minimum-jerk moves, seed 1",
    );
    report.quantities(
        "runs",
        &[
            ("novices", n as f64, ""),
            ("duration", duration, "s"),
            ("seed", opts.seed as f64, ""),
        ],
        "each novice simulated for the duration",
    );
    let archs = ["PFPF", "MFP"];
    let total = n * archs.len();
    let offset = AtomicUsize::new(0);
    let mut drawn: Option<Population> = None;
    let mut missing_notes = Vec::new();
    for (a, arch) in archs.iter().enumerate() {
        if a > 0 && ctl.cancelled() {
            // said, not silently dropped
            report.interrupted = true;
            missing_notes.push(format!(
                "{arch}: not run — the experiment was stopped (--time-limit or Ctrl-C) before it \
                 started; no table."
            ));
            continue;
        }
        let s = table_one_scenario(arch)?;
        let base = offset.load(Ordering::Relaxed);
        let progress = |d: usize, _: usize| (ctl.progress)(base + d, total);
        let sub = Control {
            cancel: ctl.cancel,
            progress: &progress,
        };
        let pop = novice_population(&s, n, DEFAULT_CV, opts.seed, duration, &sub)?;
        offset.store(base + n, Ordering::Relaxed);
        report.interrupted |= pop.interrupted;
        let mut t = Table::new(
            &arch.to_lowercase(),
            &format!(
                "{arch} at zero delay over {} novices: distribution of the metrics (seed 000 \
                 measured: lag 200-350 ms, steady-state error < 3 mm)",
                pop.runs.len()
            ),
            &[
                "metric", "mean", "sd", "p5", "p25", "median", "p75", "p95", "min", "max",
            ],
        );
        let rows: [(&str, Metric); 5] = [
            ("RMS position error (mm)", |r| r.rms_position_error * 1e3),
            ("RMS force error (N)", |r| r.rms_force_error),
            ("steady-state error (mm)", |r| r.steady_state_error * 1e3),
            ("lag (ms)", |r| r.lag * 1e3),
            ("oscillation index", |r| r.oscillation_index),
        ];
        if pop.runs.is_empty() {
            missing_notes.push(format!(
                "{arch}: no run finished before the stop (--time-limit or Ctrl-C), so its \
                 statistics are not computed (-, null in JSON)."
            ));
        }
        for (name, f) in rows {
            let m = pop.summary(f);
            if m.non_finite > 0 {
                missing_notes.push(format!(
                    "{arch}: {} of {} runs gave no finite {name} (a diverged run); the \
                     statistics are over the others.",
                    m.non_finite,
                    pop.runs.len()
                ));
            }
            let mut row = vec![Cell::from(name)];
            for x in [m.mean, m.sd, m.p5, m.p25, m.p50, m.p75, m.p95, m.min, m.max] {
                row.push(significant(x, 4).into());
            }
            t.push(row);
        }
        report.tables.push(t);
        if a == 0 {
            drawn = Some(pop);
        }
        report.interrupted |= ctl.cancelled();
    }
    if let Some(pop) = drawn {
        let mut t = Table::new(
            "novices",
            "the novices drawn (the same for both architectures): realised distribution",
            &[
                "parameter",
                "median (Table I)",
                "mean",
                "sd",
                "sd/mean",
                "p5",
                "p95",
            ],
        );
        let params: [(&str, f64, Metric); 3] = [
            ("m_n (kg)", 0.02, |r| r.novice.m_n),
            ("b_n (N s/m)", 0.275, |r| r.novice.b_n),
            ("k_n (N/m)", 1.0, |r| r.novice.k_n),
        ];
        for (name, median, f) in params {
            let m = pop.summary(f);
            t.push(vec![
                Cell::from(name),
                Cell::Num(median),
                significant(m.mean, 4).into(),
                significant(m.sd, 4).into(),
                significant(m.sd / m.mean, 3).into(),
                significant(m.p5, 4).into(),
                significant(m.p95, 4).into(),
            ]);
        }
        report.tables.push(t);
    }
    report.notes = missing_notes;
    report.notes.extend([
        "Each novice is drawn once and simulated with both architectures (run i uses the \
         generator of seed + i), so the two tables compare the same population."
            .into(),
        "Seed 000's novice model (eq. 1, Table I) lags the operator by milliseconds, not the \
         200-350 ms measured: G_n's zero at k_n/b_n = 3.6 rad/s nearly cancels its poles \
         (|s| = 7.1 rad/s), and the measured lag is the person's reaction, which eq. (1) does not \
         model (docs/seed-notes.md); the RMS and steady-state errors are the model's."
            .into(),
        "The distribution's spread is our choice (the paper gives one parameter set); lags and \
         errors scale with it — rerun with other seeds or --runs to see the sampling error."
            .into(),
    ]);
    Ok(report)
}
