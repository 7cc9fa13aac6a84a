//! Seed 000's experiments on the human-teleoperation engine ([`crate::human_loop`]):
//! `ht-architectures` (Table II), `ht-delay` (Figs 9–10), `ht-stiffness` (Table III).
//!
//! ## The protocol
//! The paper's operator "performed arbitrary smooth motions for 1 to 4 minutes", in and out of
//! contact with a virtual surface of 0.4 N/mm (§III, §III-C), and reports RMS and steady-state
//! errors "for step-like motions". Here the operator model of Table I tracks a step-like
//! desired trajectory ([`Steps`]: 2 s dwells, 0.5 s minimum-jerk moves) whose levels are
//! uniform on `[−25, +15]` mm (seed 11) about a wall at `x = 0` occupying `x > 0` — about a
//! third of the time the novice presses into it, by up to 15 mm (6 N at 0.4 N/mm), the others are in free
//! space. The novice is Table I's; the wall's damping is 1 N·s/m. Runs are 60 s (`--quick`:
//! 15 s) at 1 ms. The paper's "zero delay" had a measured round trip of 3.69 ms; its tests
//! at zero delay run here with 2 ms each way ([`NOMINAL_DELAY`]), which also makes the force
//! error of the force-reflecting architectures nonzero (at exactly zero delay `f_h = f_n`).
//!
//! Gains (the paper publishes none; docs/seed-notes.md): force reflection `k_fo = 1`, local
//! position feedback `k_pn = 2` 1/s — those of `examples/human_*.toml` — and local force
//! feedback `k_fn = 0.001` m/(N·s), a tenth of the examples' (with 0.01 MFP is unstable
//! against the wall: [`K_FN`]); the model-mediated architectures render the local plane model at
//! the wall's true position with the true stiffness and damping as a fixed estimate
//! (`k̂_e = k_w`, `b̂_e = 1` N·s/m), MFP with its normal/tangential split (which on one axis
//! leaves the force feedback along the motion). The low-pass of Table III has the paper's 0.1 s
//! time constant.
//!
//! ## Metrics
//! Those of [`RunMetrics`]: RMS position error `x_o − x_n` (`e_p`), mean steady-state error
//! over the dwells (`e_pss`), RMS force error `f_h − f_n` (`e_f`) and its steady state
//! (`e_fss`), the novice's lag `τ` by cross-correlation, and the oscillation index (energy
//! fraction of the position error above 2 Hz). With delay the RMS error mixes shift and shape
//! (the paper: "discussing RMS error is not meaningful"), so `ht-delay` also reports the
//! **aligned** error `min_s RMS(x_o(t − s) − x_n(t))` over shifts `s ∈ [0, τ_round-trip + 1 s]`
//! (10 ms grid): what remains of the error when the delay's shift is taken out.

use crate::error::{Result, SimError};
use crate::experiment::{significant, Cell, Control, Options, Report, Table};
use crate::human_loop::{HumanLoop, HumanLoopConfig};
use crate::rng::Xoshiro256StarStar;
use crate::scenario_sim::{RunMetrics, SimRun};
use crate::trajectory::{Steps, Trajectory};
use teleop_model::params::{EnvironmentEstimate, HumanGains};
use teleop_model::HumanArchitecture;

/// The wall stiffness of the paper's standard tests, N/m (0.4 N/mm).
pub const STANDARD_WALL: f64 = 400.0;
/// The wall damping, N·s/m.
pub const WALL_DAMPING: f64 = 1.0;
/// Table III's low-pass time constant, s.
pub const LOWPASS_TAU: f64 = 0.1;

/// The local force-feedback gain of the protocol, m/(N·s): against the 0.4 N/mm wall the
/// examples' 0.01 makes MFP unstable (`k_fn k_w > k_pn`, docs/seed-notes.md).
pub const K_FN: f64 = 0.001;

/// The one-way delay of the "zero delay" tests, s: the paper measured a round trip of
/// 3.69 ± 2.67 ms (§III-A), about 2 ms each way at the 1 ms step.
pub const NOMINAL_DELAY: f64 = 0.002;

/// The step-like desired trajectory of the protocol covering `duration` s.
pub fn protocol_trajectory(duration: f64) -> Result<Trajectory> {
    let n = (duration / 2.5).ceil() as usize + 1;
    let mut rng = Xoshiro256StarStar::seed_from_u64(11);
    let levels = (0..n)
        .map(|i| {
            if i == 0 {
                -0.01
            } else {
                rng.uniform(-0.025, 0.015)
            }
        })
        .collect();
    Ok(Trajectory::Steps(Steps::new(levels, 2.0, 0.5)?))
}

/// The protocol's gains of an architecture (module docs).
pub fn protocol_gains(arch: HumanArchitecture) -> HumanGains {
    use HumanArchitecture as A;
    let (k_fo, k_pn, k_fn) = match arch {
        A::PF => (1.0, 0.0, 0.0),
        A::PFP => (1.0, 2.0, 0.0),
        A::PFPF => (1.0, 2.0, K_FN),
        A::M => (0.0, 0.0, 0.0),
        A::MP => (0.0, 2.0, 0.0),
        A::MFP => (0.0, 2.0, K_FN),
        _ => (1.0, 2.0, K_FN),
    };
    HumanGains {
        k_fo,
        k_pn,
        k_fn,
        ..HumanGains::default()
    }
}

fn model_mediated(arch: HumanArchitecture) -> bool {
    matches!(
        arch,
        HumanArchitecture::M | HumanArchitecture::MP | HumanArchitecture::MFP
    )
}

/// The engine's configuration for `arch` against a wall of stiffness `k_wall` (N/m) with
/// one-way delay `delay` (s) and the low-pass on the fed-back force when `lowpass`.
pub fn protocol_config(
    arch: HumanArchitecture,
    k_wall: f64,
    delay: f64,
    lowpass: bool,
) -> Result<HumanLoopConfig> {
    let estimate = model_mediated(arch).then_some(EnvironmentEstimate {
        k_e_hat: k_wall,
        b_e_hat: WALL_DAMPING,
    });
    Ok(HumanLoopConfig::new(arch, protocol_gains(arch), estimate)
        .with_delay(delay)
        .with_wall(0.0, k_wall, WALL_DAMPING)?
        .with_lowpass(lowpass.then_some(LOWPASS_TAU)))
}

/// One run of the protocol and its metrics.
#[derive(Debug, Clone)]
pub struct ProtocolRun {
    /// The record.
    pub run: SimRun,
    /// Its metrics.
    pub metrics: RunMetrics,
    /// The oscillation index of the force error `f_h − f_n` (energy fraction above 2 Hz): the
    /// ripple of the fed-back force the operator feels.
    pub force_oscillation: f64,
}

/// Run the protocol for `duration` s.
pub fn run_protocol(cfg: &HumanLoopConfig, duration: f64) -> Result<ProtocolRun> {
    let trajectory = protocol_trajectory(duration)?;
    let run = HumanLoop::new(cfg)?.run(&trajectory, duration)?.run;
    let metrics = run.metrics()?;
    let e_f: Vec<f64> = run
        .column("f_h")?
        .iter()
        .zip(run.column("f_n")?)
        .map(|(a, b)| a - b)
        .collect();
    let force_oscillation = crate::metrics::oscillation_index(
        &e_f,
        run.dt,
        crate::scenario_sim::OSCILLATION_CUTOFF_HZ,
    )?;
    Ok(ProtocolRun {
        run,
        metrics,
        force_oscillation,
    })
}

/// `min_s RMS(x_o(t − s) − x_n(t))` over `s = 0, 10 ms, …, max_shift` (module docs), and the
/// minimising shift (s).
pub fn aligned_error(run: &SimRun, max_shift: f64) -> Result<(f64, f64)> {
    let xo = run.column("x_o")?;
    let xn = run.column("x_n")?;
    let stride = ((0.01 / run.dt).round() as usize).max(1);
    let kmax = (max_shift / run.dt).round() as usize;
    if kmax + 10 >= xo.len() {
        return Err(SimError::Invalid(
            "the run is too short for the alignment search".into(),
        ));
    }
    let mut best = (f64::INFINITY, 0.0);
    let mut k = 0;
    while k <= kmax {
        // compare over the same window for every shift: t ∈ [max_shift, end)
        let s: f64 = (kmax..xo.len())
            .map(|i| {
                let e = xo[i - k] - xn[i];
                e * e
            })
            .sum();
        let rms = (s / (xo.len() - kmax) as f64).sqrt();
        if rms < best.0 {
            best = (rms, k as f64 * run.dt);
        }
        k += stride;
    }
    Ok(best)
}

fn describe(report: &mut Report, quick: bool) -> f64 {
    let duration = if quick { 15.0 } else { 60.0 };
    report.parameter(
        "operator, novice",
        "seed 000 Table I (m_o 0.1 kg, b_o 0.1 N s/m, k_o1 0.01 N/m, k_o2 80 N s/m, k_a 100 \
         N/(m s); m_n 0.02 kg, b_n 0.275 N s/m, k_n 1 N/m)",
    );
    report.parameter(
        "gains",
        "k_fo 1 (P-F architectures), k_pn 2 1/s (…P), k_fn 0.001 m/(N s) (…F); M/MP/MFP: local \
         plane model at the true wall, fixed estimate k_e_hat = wall stiffness, b_e_hat 1 N s/m",
    );
    report.parameter(
        "environment",
        "unilateral wall at x = 0 (occupying x > 0), damping 1 N s/m",
    );
    report.parameter(
        "desired motion",
        "step-like: levels uniform on [-25, +15] mm (seed 11), 2 s dwells, 0.5 s moves",
    );
    report.quantities(
        "runs",
        &[("duration", duration, "s"), ("step", 1e-3, "s")],
        "'zero' delay is the paper's measured 2 ms each way",
    );
    duration
}

fn mm(x: f64) -> Cell {
    significant(x * 1e3, 4).into()
}

fn num(x: f64) -> Cell {
    significant(x, 4).into()
}

fn lag_cell(m: &RunMetrics) -> Cell {
    m.lag
        .map_or(Cell::from("n/a"), |l| significant(l.lag * 1e3, 4).into())
}

/// `ht-architectures`: seed 000 Table II.
pub fn architectures(opts: &Options, ctl: &Control<'_>) -> Result<Report> {
    use HumanArchitecture as A;
    let mut report = Report::new(
        "ht-architectures",
        "seed 000 Table II: teleoperation performance of six architectures at zero delay",
        ENGINE,
    );
    let duration = describe(&mut report, opts.quick);
    report.parameter("wall", "0.4 N/mm (400 N/m)");
    let mut t = Table::new(
        "table_ii",
        "Table II: RMS position error e_p, steady-state position error e_pss, RMS force error \
         e_f, steady-state force error e_fss, novice lag tau, oscillation index of the position \
         and force errors (paper's values in the last columns)",
        &[
            "architecture",
            "e_p (mm)",
            "e_pss (mm)",
            "e_f (N)",
            "e_fss (N)",
            "tau (ms)",
            "oscillation x",
            "oscillation f",
            "paper e_p (mm)",
            "paper tau (ms)",
        ],
    );
    let paper: [(A, &str, f64, f64); 6] = [
        (A::PF, "PF", 7.92, 440.0),
        (A::PFP, "PFP", 5.91, 38.0),
        (A::PFPF, "PFPF", 6.18, 48.0),
        (A::M, "M", 6.75, 254.0),
        (A::MP, "MP", f64::NAN, f64::NAN),
        (A::MFP, "MFP", 3.86, 36.0),
    ];
    for (i, (arch, name, p_ep, p_tau)) in paper.iter().enumerate() {
        if ctl.cancelled() {
            report.interrupted = true;
            break;
        }
        let r = run_protocol(
            &protocol_config(*arch, STANDARD_WALL, NOMINAL_DELAY, false)?,
            duration,
        )?;
        let m = &r.metrics;
        let paper_cell = |x: f64| {
            if x.is_nan() {
                Cell::from("(MF in the paper)")
            } else {
                Cell::Num(x)
            }
        };
        t.push(vec![
            Cell::from(*name),
            mm(m.rms_position_error),
            mm(m.steady_state_position.mean_abs),
            num(m.rms_force_error),
            num(m.steady_state_force.mean_abs),
            lag_cell(m),
            num(m.oscillation_index),
            num(r.force_oscillation),
            paper_cell(*p_ep),
            paper_cell(*p_tau),
        ]);
        (ctl.progress)(i + 1, paper.len());
    }
    report.tables.push(t);
    report.notes = vec![
        "The paper's table has an MF row where the MP architecture belongs; MP is shown (the paper's MF row: e_p \
         6.91 mm, tau 284 ms)."
            .into(),
        "The paper's lags (36-440 ms) include the person's reaction; the model's novice (eq. 1) \
         has none, so tau here is the loop's own lag (docs/seed-notes.md)."
            .into(),
    ];
    Ok(report)
}

/// The delays of Figs 9–10, s.
/// The first is the paper's nominal zero ([`NOMINAL_DELAY`]).
pub const DELAYS: [f64; 5] = [NOMINAL_DELAY, 0.05, 0.25, 0.5, 1.0];

/// `ht-delay`: seed 000 Figs 9–10.
pub fn delay(opts: &Options, ctl: &Control<'_>) -> Result<Report> {
    use HumanArchitecture as A;
    let mut report = Report::new(
        "ht-delay",
        "seed 000 Figs 9-10: PFPF and MFP with one-way delays of 0, 50, 250, 500, 1000 ms",
        ENGINE,
    );
    let duration = describe(&mut report, opts.quick);
    report.parameter("wall", "0.4 N/mm (400 N/m)");
    let mut t = Table::new(
        "delay",
        "tracking against one-way delay: RMS error, aligned error (the error left when the \
         best shift is taken out) and that shift, oscillation index, channel energy produced",
        &[
            "architecture",
            "delay (ms)",
            "e_p (mm)",
            "aligned e_p (mm)",
            "shift (ms)",
            "e_f (N)",
            "oscillation f",
            "max |x_n| (mm)",
        ],
    );
    let total = 2 * DELAYS.len();
    let mut done = 0;
    for arch in [A::PFPF, A::MFP] {
        for &d in &DELAYS {
            if ctl.cancelled() {
                report.interrupted = true;
                break;
            }
            let r = run_protocol(&protocol_config(arch, STANDARD_WALL, d, false)?, duration)?;
            let (aligned, shift) = aligned_error(&r.run, 2.0 * d + 1.0)?;
            let m = &r.metrics;
            t.push(vec![
                Cell::from(format!("{arch:?}")),
                Cell::Num(d * 1e3),
                mm(m.rms_position_error),
                mm(aligned),
                Cell::Num((shift * 1e3).round()),
                num(m.rms_force_error),
                num(r.force_oscillation),
                mm(m.max_follower),
            ]);
            done += 1;
            (ctl.progress)(done, total);
        }
    }
    report.tables.push(t);
    report.notes = vec![
        "Delay 2 ms is the paper's nominal zero (measured round trip 3.69 ms). The aligned error \
         is what the delay's shift does not explain: MFP's stays at its zero-delay value (its \
         tracking is only shifted, Fig. 9), PFPF's grows with the delay as the wave reflections \
         distort and then destabilise it (Fig. 10: unstable at 250 ms in intermittent contact)."
            .into(),
        "The paper's operator changed strategy above about 500 ms (moving slowly, so PFPF's \
         oscillation ceased); the operator model does not adapt, so the table shows the loop \
         with the same operator at every delay."
            .into(),
    ];
    Ok(report)
}

/// The stiffnesses of Table III, N/m (0.2, 0.4, 0.8 N/mm).
pub const STIFFNESSES: [f64; 3] = [200.0, 400.0, 800.0];

/// `ht-stiffness`: seed 000 Table III.
pub fn stiffness(opts: &Options, ctl: &Control<'_>) -> Result<Report> {
    use HumanArchitecture as A;
    let mut report = Report::new(
        "ht-stiffness",
        "seed 000 Table III: PFPF with and without low-pass filtering of the fed-back force at \
         0.2, 0.4, 0.8 N/mm",
        ENGINE,
    );
    let duration = describe(&mut report, opts.quick);
    report.quantities(
        "low-pass",
        &[("time constant", LOWPASS_TAU, "s")],
        "single pole",
    );
    let mut t = Table::new(
        "table_iii",
        "Table III: RMS position tracking error (mm) and oscillation index of the position (x) \
         and force (f) errors, at the nominal 2 ms delay; the paper's RMS in the last columns",
        &[
            "stiffness (N/mm)",
            "PFPF e_p (mm)",
            "PFPF + LP e_p (mm)",
            "PFPF oscillation x",
            "PFPF + LP oscillation x",
            "PFPF oscillation f",
            "PFPF + LP oscillation f",
            "paper PFPF (mm)",
            "paper PFPF + LP (mm)",
        ],
    );
    let paper = [(6.48, 5.04), (6.18, 4.78), (7.53, 6.31)];
    for (i, &k) in STIFFNESSES.iter().enumerate() {
        if ctl.cancelled() {
            report.interrupted = true;
            break;
        }
        let plain = run_protocol(
            &protocol_config(A::PFPF, k, NOMINAL_DELAY, false)?,
            duration,
        )?;
        let lp = run_protocol(&protocol_config(A::PFPF, k, NOMINAL_DELAY, true)?, duration)?;
        t.push(vec![
            Cell::Num(k / 1e3),
            mm(plain.metrics.rms_position_error),
            mm(lp.metrics.rms_position_error),
            num(plain.metrics.oscillation_index),
            num(lp.metrics.oscillation_index),
            num(plain.force_oscillation),
            num(lp.force_oscillation),
            Cell::Num(paper[i].0),
            Cell::Num(paper[i].1),
        ]);
        (ctl.progress)(i + 1, STIFFNESSES.len());
    }
    report.tables.push(t);
    report.notes = vec![
        "As in the paper the oscillation grows with stiffness and the low-pass strongly reduces \
         the ripple of the fed-back force (oscillation f). Unlike the paper it raises the RMS \
         position error: the model's novice (eq. 1) tracks without reaction lag or jerk, so there \
         is little oscillation for the filter to remove, and its 0.1 s lag lets the operator \
         press deeper before feeling the wall (docs/seed-notes.md)."
            .into(),
    ];
    Ok(report)
}

const ENGINE: &str = "human-teleoperation engine (teleop_sim::human_loop): Table I operator and \
                      novice, unilateral wall, packet channel, exact ZOH core at 1 ms";
