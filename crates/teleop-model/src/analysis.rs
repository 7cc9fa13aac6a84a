//! The analysis of a scenario: everything `teleop analyze` reports, computed from the
//! scenario's diagram by the general machinery.
//!
//! For every scenario:
//! - the two-port's hybrid matrix `H(jω)` with exact delays ([`TwoPort::hybrid`]); its
//!   deviation from the ideal `[[0, 1], [−1, 0]]`; the impedance transmitted to the operator for
//!   the scenario's environment `Z_t = (h11 + Δh Z_e)/(1 + h22 Z_e)` (seed 002 eq. (6)); the
//!   Z-width `Z_min = h11`, `Z_max = Δh/h22` (seed 002 eq. (7)); the scattering norm (seed 000
//!   eq. (36)); Llewellyn's absolute stability;
//! - the closed loop with its terminations (operator model or arm impedance, environment): its
//!   poles at zero delay with neutral modes reported as such; with delay, the rightmost
//!   characteristic roots of the delay-differential loop by spectral collocation
//!   ([`teleop_lti::dde`]); the delay margin (the smallest one-way delay that destabilises the
//!   loop, [`teleop_lti::delay_margin`]) and the delay-independent test of seed 000 eq. (47);
//! - for the human kind, the Routh–Hurwitz condition of seed 000 eq. (35);
//! - for sampled PEB, the stability of the sampled loop, the largest stable gain at the period
//!   and the sufficient condition of seed 002 eq. (9).

use crate::closed_loop::{self, ClosedLoopPoles, Condition, Stability, NEUTRAL_RTOL};
use crate::error::{ModelError, Result};
use crate::human::{HumanArchitecture, HumanTeleop};
use crate::lawrence::FourChannel;
use crate::params::HumanImpedance;
use crate::params::{Environment, MasterSlave, PebGains};
use crate::peb::{self, DfrGains};
use crate::sampled::{
    self, Condition9, GainMode, MaxStableGain, MaxStablePeriod, SampledSetup, SampledStability,
};
use crate::scenario::{Scenario, SystemKind, TfSpec};
use crate::twoport::{
    Deviation, HybridResponse, Impedance, Llewellyn, PortNames, Scattering, TwoPort, ZWidth,
};
use num_complex::Complex64 as C64;
use teleop_lti::dde::SpectrumOptions;
use teleop_lti::delay_connect::DelayInterconnect;
use teleop_lti::delay_margin::{DelayMargin, DelayMarginOptions};
use teleop_lti::switching::SwitchingOptions;
use teleop_lti::{DelaySs, Mat, Ss, Tf, TimeDomain};

/// Options of [`analyze`].
#[derive(Debug, Clone, Default)]
#[non_exhaustive]
pub struct AnalysisOptions {
    /// Frequencies (rad/s) replacing the scenario's `[analysis]` grid.
    pub w: Option<Vec<f64>>,
}

/// The closed loop's stability.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopReport {
    /// Zero-delay poles with the verdict and neutral modes ([`ClosedLoopPoles`]); for a sampled
    /// scenario the eigenvalues of the sampled loop are in [`SampledReport`] instead.
    pub zero_delay: ClosedLoopPoles,
    /// The verdict at the scenario's delay.
    pub stability: Stability,
    /// The rightmost characteristic root at the scenario's delay (the largest-real-part pole
    /// when the delay is zero).
    pub rightmost_root: Option<C64>,
    /// The neutral modes at the scenario's delay.
    pub neutral_modes: Vec<C64>,
    /// The rightmost roots with delay by collocation (an estimate): the collocation order and
    /// its measured error, `None` at zero delay (exact eigenvalues).
    pub collocation: Option<CollocationInfo>,
    /// Which method decided [`ClosedLoopReport::stability`], or why nothing did.
    pub basis: VerdictBasis,
}

/// The method that decided the verdict at the scenario's delay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VerdictMethod {
    /// The exact eigenvalues of the loop (zero delay, or the sampled loop).
    Eigenvalues,
    /// The stability-switching argument ([`teleop_lti::switching`]): the zero-delay root count
    /// and every imaginary-axis crossing below the delay, with its direction.
    StabilitySwitching,
    /// Spectral collocation that resolved the whole region of the right half-plane that can
    /// hold roots.
    Collocation,
}

/// How far the verdict at the scenario's delay can be trusted.
#[derive(Debug, Clone, PartialEq)]
pub struct VerdictBasis {
    /// The method the verdict rests on; `None` when no method decided (the verdict is
    /// unverified and [`ClosedLoopReport::stability`] is the collocation's estimate).
    pub method: Option<VerdictMethod>,
    /// Why stability switching did not decide (also when collocation then did).
    pub reason: Option<String>,
    /// `U(0)`: roots in the open right half-plane at zero delay (stability switching).
    pub unstable_at_zero: Option<usize>,
    /// A root at `s = 0` at every delay (stability switching).
    pub zero_root: bool,
    /// The crossings below the delay, `(τ, ω, Re ds/dτ)` (stability switching).
    pub crossings_below: Vec<(f64, f64, f64)>,
    /// The first crossing at or above the delay, `(τ, ω, Re ds/dτ)`.
    pub next_crossing: Option<(f64, f64, f64)>,
}

impl VerdictBasis {
    fn exact() -> Self {
        VerdictBasis {
            method: Some(VerdictMethod::Eigenvalues),
            reason: None,
            unstable_at_zero: None,
            zero_root: false,
            crossings_below: vec![],
            next_crossing: None,
        }
    }

    /// Whether the verdict is a result (some method decided it).
    pub fn proved(&self) -> bool {
        self.method.is_some()
    }
}

/// The verdict at the scenario's delay `tau` (the delays of `unit` scaled by it): stability
/// switching first, its crossings checked against the delay margin's sweep; where it cannot
/// decide, collocation when it resolved the right half-plane; otherwise unverified with the
/// reason. A collocation estimate with converged roots that contradicts a switching verdict
/// withdraws it.
fn delayed_verdict(
    unit: Option<&DelaySs>,
    tau: f64,
    margin: Option<&DelayMargin>,
    spec: &teleop_lti::DdeSpectrum,
) -> Result<(Stability, VerdictBasis)> {
    let estimate = verdict(spec.verdict);
    let mut basis = VerdictBasis {
        method: None,
        reason: None,
        unstable_at_zero: None,
        zero_root: false,
        crossings_below: vec![],
        next_crossing: None,
    };
    let switched = match unit {
        None => Err("the loop has no delay-scaled form".to_string()),
        Some(u) => match u.stability_at_delay(tau, &SwitchingOptions::default()) {
            Ok(v) => Ok(match margin {
                Some(m) => v.confirm_sweep(&m.crossings),
                None => v,
            }),
            Err(e @ teleop_lti::LtiError::NeutralLoop { .. }) => Err(e.to_string()),
            Err(e) => return Err(e.into()),
        },
    };
    match switched {
        Ok(v) => {
            let triple = |c: &teleop_lti::delay_margin::Crossing| (c.tau, c.frequency, c.direction);
            basis.unstable_at_zero = Some(v.unstable_at_zero);
            basis.zero_root = v.zero_root;
            basis.crossings_below = v.crossings_below.iter().map(triple).collect();
            basis.next_crossing = v.next_crossing.as_ref().map(triple);
            match v.verdict.map(verdict) {
                Some(proved) if spec.converged && proved != estimate => {
                    basis.reason = Some(format!(
                        "stability switching says {proved:?}, the converged collocation roots                          say {estimate:?}"
                    ).to_lowercase());
                }
                Some(proved) => {
                    basis.method = Some(VerdictMethod::StabilitySwitching);
                    return Ok((proved, basis));
                }
                None => basis.reason = v.undecided,
            }
        }
        Err(why) => basis.reason = Some(why),
    }
    if spec.complete() {
        basis.method = Some(VerdictMethod::Collocation);
    }
    Ok((estimate, basis))
}

/// How far the delayed verdict can be trusted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollocationInfo {
    /// The Chebyshev collocation order N.
    pub order: usize,
    /// The largest relative discretisation error of the reported roots.
    pub error: f64,
    /// Whether the right half-plane region that can contain roots was fully resolved.
    pub complete: bool,
    /// Whether the reported roots met the collocation tolerance (when not, the roots are rough
    /// estimates; the verdict rests on [`ClosedLoopReport::basis`] either way).
    pub converged: bool,
}

/// The sampled-data analysis of a sampled PEB scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledReport {
    /// Sampling period T, s.
    pub period: f64,
    /// The channel delay in whole periods `d` (each direction, exact as `z^{−d}` in the loop).
    pub lag: usize,
    /// Stability of the sampled loop at the scenario's gains.
    pub stability: SampledStability,
    /// The largest stable common gain factor K (both controllers scaled by K) at this period.
    pub max_stable_gain: Option<MaxStableGain>,
    /// The longest stable sampling period at the scenario's gains
    /// ([`sampled::max_stable_period`]); `None` when it cannot be computed (the loop unstable
    /// already at `T = 10⁻⁶` s).
    pub max_stable_period: Option<MaxStablePeriod>,
    /// Why [`SampledReport::max_stable_gain`] is `None` (the search's error), else `None`.
    pub max_stable_gain_error: Option<String>,
    /// Why [`SampledReport::max_stable_period`] is `None` (the search's error), else `None`.
    pub max_stable_period_error: Option<String>,
    /// Seed 002 eq. (9) at the scenario's gains (equal master and slave gains assumed: the
    /// master's are used).
    pub condition9: Condition9,
}

/// Everything `teleop analyze` reports.
#[derive(Debug, Clone)]
pub struct Report {
    /// The scenario's name, or its kind and architecture.
    pub title: String,
    /// The system kind.
    pub system: SystemKind,
    /// The architecture name.
    pub architecture: String,
    /// One-way delay, s.
    pub delay: f64,
    /// The hybrid matrix over the grid.
    pub hybrid: HybridResponse,
    /// Deviation from the ideal hybrid matrix.
    pub deviation: Deviation,
    /// The environment impedance `Z_e(jω)` over the grid.
    pub z_e: Vec<C64>,
    /// The impedance transmitted to the operator for `Z_e`.
    pub transmitted: Vec<C64>,
    /// The Z-width.
    pub z_width: ZWidth,
    /// Scattering norm over frequency.
    pub scattering: Scattering,
    /// Llewellyn's absolute stability.
    pub llewellyn: Llewellyn,
    /// The terminated loop (every continuous or sampled architecture has one).
    pub closed_loop: Option<ClosedLoopReport>,
    /// The delay margin (`None` when the loop is stable for every delay or when it does not apply,
    /// as for sampled scenarios).
    pub delay_margin: Option<DelayMargin>,
    /// Seed 000 eq. (47): `μ₂(A₀) + Σ‖A_k‖₂ < 0` (sufficient for stability at every delay).
    pub delay_independent: Option<Condition>,
    /// Seed 000 eq. (35) (human kind).
    pub routh_hurwitz: Option<Condition>,
    /// Sampled-data results (sampled PEB).
    pub sampled: Option<SampledReport>,
    /// Why the delay margin and the delay-independent test are absent for a continuous loop:
    /// its delayed form is of neutral type (a loop through the channels with direct
    /// feedthrough, as in the transparent four-channel architecture, whose `C1` and `C4` carry
    /// accelerations), which [`teleop_lti::delay_margin`] does not analyse. `None` otherwise.
    pub delay_not_analysed: Option<String>,
}

/// The two-port and terminated loops of a scenario.
struct Diagrams {
    two_port: TwoPort,
    /// The loop at the scenario's delay (`None` where the architecture has no terminated
    /// form; every architecture has one now).
    closed: Option<DelaySs>,
    /// The loop built with a one-way delay of 1 s on every channel, for the delay margin
    /// (the margin scales the delays) — `None` for sampled scenarios.
    unit_delay: Option<DelaySs>,
    z_e: Impedance,
}

fn tf_of(spec: Option<&TfSpec>) -> Result<Tf> {
    match spec {
        Some(t) => Ok(Tf::continuous(&t.num, &t.den)?),
        None => Ok(Tf::gain(0.0, TimeDomain::Continuous)?),
    }
}

fn missing(table: &str) -> ModelError {
    ModelError::Invalid(format!("the scenario has no [{table}] table"))
}

fn human_diagrams(s: &Scenario) -> Result<(Diagrams, HumanTeleop)> {
    let arch: HumanArchitecture = s.architecture.parse()?;
    let novice = s.novice.ok_or_else(|| missing("novice"))?;
    let op = s.operator.ok_or_else(|| missing("operator"))?;
    let env = s.environment.ok_or_else(|| missing("environment"))?;
    let gains = s.gains.unwrap_or_default().to_gains();
    let sys = HumanTeleop::new(arch, novice, gains, s.estimate, s.channel.delay)?;
    let ports = PortNames {
        f_h: "f_h".into(),
        v_h: "v_o".into(),
        f_e: "f_n".into(),
        v_s: "v_n".into(),
    };
    let two_port = TwoPort::with_ports(sys.two_port()?, ports)?;
    let closed = closed_loop::closed_loop(&sys, &op, &env)?;
    let unit_delay = closed_loop::closed_loop(&sys.with_delay(1.0)?, &op, &env)?;
    Ok((
        Diagrams {
            two_port,
            closed: Some(closed),
            unit_delay: Some(unit_delay),
            z_e: Impedance::environment(&env)?,
        },
        sys,
    ))
}

/// The channel delay of a sampled scenario in whole periods (exact in the sampled loop).
fn sampled_lag(s: &Scenario) -> Result<usize> {
    Ok(s.sampled_lag()
        .map_err(|m| ModelError::Invalid(format!("channel.delay: {m}")))?
        .unwrap_or(0))
}

fn robot_diagrams(s: &Scenario) -> Result<Diagrams> {
    let robots: MasterSlave = s.master_slave.ok_or_else(|| missing("master_slave"))?;
    let human = s.human.ok_or_else(|| missing("human"))?;
    let env: Environment = s.environment.ok_or_else(|| missing("environment"))?;
    let tau = s.channel.delay;
    let z_e = Impedance::environment(&env)?;
    match s.architecture.as_str() {
        "PEB" => {
            let gains: PebGains = s.peb.ok_or_else(|| missing("peb"))?;
            if let Some(sampling) = &s.sampling {
                let lag = sampled_lag(s)?;
                let two_port =
                    peb::sampled_peb_two_port_delayed(&robots, &gains, sampling.period, lag)?;
                let closed = peb::sampled_peb_closed_loop_delayed(
                    &robots,
                    &gains,
                    sampling.period,
                    lag,
                    &human,
                    &env,
                )?;
                return Ok(Diagrams {
                    two_port,
                    closed: Some(closed.into()),
                    unit_delay: None,
                    z_e,
                });
            }
            Ok(Diagrams {
                two_port: peb::peb_two_port(&robots, &gains, tau)?,
                closed: Some(peb::peb_closed_loop(&robots, &gains, tau, &human, &env)?),
                unit_delay: Some(peb::peb_closed_loop(&robots, &gains, 1.0, &human, &env)?),
                z_e,
            })
        }
        "DFR" => {
            let f = s
                .force_reflection
                .ok_or_else(|| missing("force_reflection"))?;
            let gains = DfrGains {
                kp_s: f.kp_s,
                kv_s: f.kv_s,
                k_f: f.k_f,
                n_p: f.n_p,
            };
            // the arm's mass merges into the master, the rest of the terminations closes
            // through velocities and positions (see [`terminate_admittance`])
            let merged = merge_terminations(&robots, &human);
            let build = |tau: f64| -> Result<DelaySs> {
                let tp = peb::dfr_two_port(&merged, &gains, tau)?;
                terminate_admittance(tp.system(), &human, &env)
            };
            Ok(Diagrams {
                two_port: peb::dfr_two_port(&robots, &gains, tau)?,
                closed: Some(build(tau)?),
                unit_delay: Some(build(1.0)?),
                z_e,
            })
        }
        _ => {
            let fc = s
                .four_channel
                .clone()
                .ok_or_else(|| missing("four_channel"))?;
            let sys = FourChannel {
                robots,
                c_m: tf_of(fc.c_m.as_ref())?,
                c_s: tf_of(fc.c_s.as_ref())?,
                c1: tf_of(fc.c1.as_ref())?,
                c2: tf_of(fc.c2.as_ref())?,
                c3: tf_of(fc.c3.as_ref())?,
                c4: tf_of(fc.c4.as_ref())?,
                c5: tf_of(fc.c5.as_ref())?,
                c6: tf_of(fc.c6.as_ref())?,
                tau,
            };
            let unit = FourChannel {
                tau: 1.0,
                ..sys.clone()
            };
            Ok(Diagrams {
                two_port: sys.two_port()?,
                closed: Some(sys.closed_loop(&human, &env)?),
                unit_delay: Some(unit.closed_loop(&human, &env)?),
                z_e,
            })
        }
    }
}

/// The robots with the operator arm's mass added to the master (`m_m + m_h`): an acceleration
/// cannot be fed back through a proper diagram, and the diagrams of this module do not measure
/// the operator's force, so merging it does not change what the controllers see.
fn merge_terminations(r: &MasterSlave, h: &HumanImpedance) -> MasterSlave {
    MasterSlave {
        m_m: r.m_m + h.m_h,
        ..*r
    }
}

/// Close an admittance-causal diagram (inputs `f_h`, `f_e`; outputs including `v_h`, `v_s`,
/// `x_m`, `x_s`) whose master already carries the arm's mass ([`merge_terminations`]) through
/// the rest of the terminations: `f_h = f̃_h − b_h v_h − k_h x_m` (seed 002 eq. (21)) and
/// `f_e = b_e v_s + k_e x_s − f̃_e` (the force the slave applies to the environment, which a
/// force-reflecting controller measures in full). Inputs `f_h_star`, `f_e_star`; outputs those
/// of the diagram.
fn terminate_admittance(sys: &DelaySs, h: &HumanImpedance, e: &Environment) -> Result<DelaySs> {
    let c = TimeDomain::Continuous;
    let gain = |inputs: &[(&str, f64)], out: &str| -> Result<Ss> {
        let d = Mat::from_fn(1, inputs.len(), |_, j| inputs[j].1);
        let names: Vec<&str> = inputs.iter().map(|(n, _)| *n).collect();
        Ok(Ss::gain(d, c)?
            .with_input_names(&names)?
            .with_output_names(&[out])?)
    };
    let mut ic = DelayInterconnect::new();
    ic.add(sys)
        .add(&gain(
            &[("f_h_star", 1.0), ("v_h", -h.b_h), ("x_m", -h.k_h)],
            "f_h",
        )?)
        .add(&gain(
            &[("v_s", e.b_e), ("x_s", e.k_e), ("f_e_star", -1.0)],
            "f_e",
        )?);
    let outputs: Vec<&str> = sys.output_names().iter().map(String::as_str).collect();
    Ok(ic.build(&["f_h_star", "f_e_star"], &outputs)?)
}

/// Convert the delay-differential verdict to the model's [`Stability`].
fn verdict(v: teleop_lti::dde::Stability) -> Stability {
    match v {
        teleop_lti::dde::Stability::Stable => Stability::Stable,
        teleop_lti::dde::Stability::Unstable => Stability::Unstable,
        teleop_lti::dde::Stability::Marginal => Stability::Marginal,
    }
}

/// The zero-delay poles of a continuous loop: its delay channels closed statically.
fn zero_delay_poles(closed: &DelaySs) -> Result<ClosedLoopPoles> {
    let ss = closed.delay_free_loop()?;
    Ok(ClosedLoopPoles::classify(ss.poles()?, NEUTRAL_RTOL))
}

/// Analyse a validated scenario.
///
/// Errors: a grid the scenario or `options` gives that is empty or not finite; a computation
/// that fails (a grid frequency at a pole of the two-port, a neutral delay loop).
pub fn analyze(s: &Scenario, options: &AnalysisOptions) -> Result<Report> {
    let w = options.w.clone().unwrap_or_else(|| s.grid());
    let (d, human) = match s.system {
        SystemKind::Human => {
            let (d, h) = human_diagrams(s)?;
            (d, Some(h))
        }
        SystemKind::Robot => (robot_diagrams(s)?, None),
    };
    let hybrid = d.two_port.hybrid(&w)?;
    let z_e: Vec<C64> = w
        .iter()
        // the environment is continuous: its impedance at the physical frequency, also for
        // a sampled teleoperator
        .map(|&wk| d.z_e.at_frequency(wk))
        .collect();
    let transmitted = hybrid.transmitted_impedance(&z_e)?;
    let deviation = hybrid.deviation();
    let z_width = hybrid.z_width();
    let scattering = hybrid.scattering()?;
    let llewellyn = hybrid.llewellyn();

    let mut sampled_report = None;
    let mut delay_not_analysed = None;
    let (closed_loop, delay_margin, delay_independent) = if let Some(sampling) = &s.sampling {
        // sampled PEB: the discrete loop's eigenvalues
        let robots = s.master_slave.ok_or_else(|| missing("master_slave"))?;
        let gains = s.peb.ok_or_else(|| missing("peb"))?;
        let setup = SampledSetup {
            robots,
            human: s.human.ok_or_else(|| missing("human"))?,
            env: s.environment.ok_or_else(|| missing("environment"))?,
            n_p: gains.n_p,
            dt: sampling.period,
            lag: sampled_lag(s)?,
        };
        let stability = sampled::sampled_stability(&setup, &gains)?;
        let max_gain = sampled::max_stable_gain(
            &setup,
            GainMode::Scale {
                kp: gains.kp_m,
                kv: gains.kv_m,
            },
        );
        let max_period = sampled::max_stable_period(&setup, &gains);
        let condition9 = sampled::condition9(&robots, gains.kp_m, gains.kv_m, sampling.period)?;
        // poles in the z-plane mapped to s = ln(z)/T for a common report
        let to_s = |z: &C64| z.ln() / sampling.period;
        let mut poles: Vec<C64> = stability.eigenvalues.iter().map(to_s).collect();
        poles.extend(stability.neutral_modes.iter().map(to_s));
        let zero_delay = ClosedLoopPoles::classify(poles, NEUTRAL_RTOL);
        let stab = if !stability.stable {
            Stability::Unstable
        } else if stability.neutral_modes.is_empty() {
            Stability::Stable
        } else {
            Stability::Marginal
        };
        let rightmost = zero_delay
            .poles
            .iter()
            .copied()
            .max_by(|a, b| a.re.total_cmp(&b.re));
        let report = ClosedLoopReport {
            neutral_modes: zero_delay.neutral_modes.clone(),
            zero_delay,
            stability: stab,
            rightmost_root: rightmost,
            collocation: None,
            basis: VerdictBasis::exact(),
        };
        sampled_report = Some(SampledReport {
            period: sampling.period,
            lag: setup.lag,
            stability,
            max_stable_gain_error: max_gain.as_ref().err().map(|e| e.to_string()),
            max_stable_period_error: max_period.as_ref().err().map(|e| e.to_string()),
            max_stable_gain: max_gain.ok(),
            max_stable_period: max_period.ok(),
            condition9,
        });
        (Some(report), None, None)
    } else if let Some(closed) = &d.closed {
        let zero_delay = zero_delay_poles(closed)?;
        let (margin, independent) = match &d.unit_delay {
            Some(unit) => match unit.delay_margin(&DelayMarginOptions::default()) {
                Ok(margin) => {
                    let form = closed_loop::DelayDifferentialForm::from_delay_ss(unit)?;
                    (Some(margin), Some(closed_loop::delay_independent(&form)?))
                }
                // a loop of neutral type (acceleration terms in both C1 and C4): the delay
                // machinery handles retarded loops only
                Err(e @ teleop_lti::LtiError::NeutralLoop { .. }) => {
                    delay_not_analysed = Some(e.to_string());
                    (None, None)
                }
                Err(e) => return Err(e.into()),
            },
            None => (None, None),
        };
        let report = if s.channel.delay == 0.0 {
            let rightmost = zero_delay
                .poles
                .iter()
                .copied()
                .max_by(|a, b| a.re.total_cmp(&b.re));
            ClosedLoopReport {
                stability: zero_delay.stable,
                neutral_modes: zero_delay.neutral_modes.clone(),
                rightmost_root: rightmost,
                zero_delay,
                collocation: None,
                basis: VerdictBasis::exact(),
            }
        } else {
            let spec = closed.loop_spectrum(&SpectrumOptions::default())?;
            let (stability, basis) = delayed_verdict(
                d.unit_delay.as_ref(),
                s.channel.delay,
                margin.as_ref(),
                &spec,
            )?;
            ClosedLoopReport {
                stability,
                neutral_modes: spec.neutral_modes.clone(),
                rightmost_root: spec.rightmost().map(|r| r.s),
                zero_delay,
                collocation: Some(CollocationInfo {
                    order: spec.order,
                    error: spec.collocation_error,
                    complete: spec.complete(),
                    converged: spec.converged,
                }),
                basis,
            }
        };
        (Some(report), margin, independent)
    } else {
        (None, None, None)
    };

    let routh_hurwitz = match &human {
        Some(h) => Some(closed_loop::routh_hurwitz_h21(h.novice(), h.gains().k_pn)?),
        None => None,
    };
    let title = s.title();
    Ok(Report {
        title,
        system: s.system,
        architecture: s.architecture.clone(),
        delay: s.channel.delay,
        hybrid,
        deviation,
        z_e,
        transmitted,
        z_width,
        scattering,
        llewellyn,
        closed_loop,
        delay_margin,
        delay_independent,
        routh_hurwitz,
        sampled: sampled_report,
        delay_not_analysed,
    })
}

/// The terminated loop of a validated scenario, exactly as [`analyze`] builds it: for the human
/// kind [`closed_loop::closed_loop`] (input `x_o_star`), for robot PEB and DFR the loop from the
/// exogenous forces `f_h_star`, `f_e_star` (continuous with the channel delays, or the sampled
/// PEB loop as a discrete system). `None` for the four-channel architecture, whose terminated
/// form is not built yet.
pub fn scenario_closed_loop(s: &Scenario) -> Result<Option<DelaySs>> {
    Ok(match s.system {
        SystemKind::Human => human_diagrams(s)?.0.closed,
        SystemKind::Robot => robot_diagrams(s)?.closed,
    })
}
