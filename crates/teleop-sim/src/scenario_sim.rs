//! Simulation of a scenario's loop: the linear core of `teleop simulate`.
//!
//! The loop simulated is the one the analysis studies — the terminated diagram of
//! [`teleop_model::analysis::scenario_closed_loop`] (seed 000 eq. (40) operator, eq. (1) novice,
//! the control law of eqs. (7)–(8) and the environment of eq. (2) for the human kind; seed 002's
//! PEB or direct force reflection terminated by the arm and the environment for the robot kind).
//! It is a [`DelaySs`]: a delay-free inner system `P` with inputs `[u; w]` and outputs `[y; z]`
//! closed through the channel delays `w_i(t) = z_i(t − τ_i)`.
//!
//! ## Discretisation ([`LinearLoop`])
//! The loop is stepped at a fixed step `Δt` as a sampled-data system:
//!
//! * the inner system is discretised exactly for piecewise-constant inputs (ZOH,
//!   `x_{k+1} = e^{AΔt} x_k + ∫₀^{Δt} e^{Aσ} dσ B [u_k; w_k]`);
//! * the external input is sampled and held, `u(t) = u(t_k)` on `[t_k, t_{k+1})`;
//! * each network direction is a packet channel at the step rate: the sample `z_i[k]` sent at
//!   `t_k` is received `j_i = τ_i/Δt` steps later and held, `w_i[k] = z_i[k − j_i]` (zero
//!   before the first arrival). `τ_i` must be a whole number of steps, `j_i ≥ 1`.
//!
//! With no delay (`τ = 0`, no delay channels) the result is exactly the ZOH response of the
//! analysis' closed loop at the sampling instants; with delay it is the exact response of the
//! continuous loop whose network samples and holds at `1/Δt` — the delayed signals differ from
//! the ideal `z(t − τ)` of the analysis by the hold, `O(Δt)`. A sampled loop (sampled PEB) is
//! stepped as it is at its own period.
//!
//! ## Runs ([`simulate`])
//! The input is the scenario's `[simulation.trajectory]`: the desired position `x_o*` (m) of the
//! operator model for the human kind, the operator's active force `f̃_h` (N) for the robot kind
//! (`f̃_e = 0`). A run records time, the input and every loop output, and the energy absorbed
//! by the channel (see [`ChannelPorts`]); [`SimRun::metrics`] computes the tracking metrics.

use crate::error::{positive, whole_steps, Result, SimError};
use crate::metrics::{self, ChannelEnergy, Lag, SteadyState};
use crate::passivity::PassivityObserver;
use crate::plant::DiscretePlant;
use crate::recorder::Recorder;
use crate::trajectory::{Multisine, Samples, Steps, Trajectory};
use serde::{Deserialize, Serialize};
use teleop_lti::{DelaySs, TimeDomain};
use teleop_model::scenario::{Scenario, SystemKind, MAX_SIMULATION_STEPS};

/// A [`DelaySs`] stepped at a fixed step with exact ZOH discretisation and integer-step delay
/// lines (see the [module documentation](self)). The step does not allocate.
#[derive(Debug, Clone)]
pub struct LinearLoop {
    plant: DiscretePlant,
    /// External inputs m, outputs p, delay channels k.
    m: usize,
    p: usize,
    /// Delay of each channel in steps (≥ 1).
    lags: Vec<usize>,
    /// Ring buffers of the sent samples `z_i`, channel i at `ring[offset_i ..][.. lags_i]`.
    ring: Vec<f64>,
    offsets: Vec<usize>,
    /// Step counter.
    k: usize,
    /// Input buffer `[u; w]`.
    v: Vec<f64>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    dt: f64,
}

impl LinearLoop {
    /// Discretise `sys` at step `dt` (s). A continuous system is ZOH-discretised and every delay
    /// must be a whole number ≥ 1 of steps; a sampled system must have period `dt` (its delays
    /// likewise whole numbers of periods).
    ///
    /// Errors: [`SimError::Parameter`] for a bad `dt` or a delay that is not a whole number of
    /// steps; [`SimError::Invalid`] for a sampled system at another period; [`SimError::Lti`]
    /// if the discretisation fails.
    pub fn new(sys: &DelaySs, dt: f64) -> Result<Self> {
        positive("dt", dt)?;
        let inner = sys.inner();
        let plant = match sys.domain() {
            TimeDomain::Continuous => DiscretePlant::from_continuous(inner, dt)?,
            TimeDomain::Discrete(t) => {
                if (t - dt).abs() > 1e-12 * t {
                    return Err(SimError::Invalid(format!(
                        "a system sampled at {t} s cannot be stepped at {dt} s"
                    )));
                }
                DiscretePlant::from_discrete(inner)?
            }
        };
        let mut lags = Vec::with_capacity(sys.ndelays());
        for &tau in sys.delays() {
            let j = whole_steps("channel.delay", tau, dt)?;
            if j == 0 {
                return Err(SimError::Parameter {
                    key: "channel.delay".into(),
                    value: tau,
                    problem: "a delay channel needs at least one step of delay".into(),
                });
            }
            lags.push(j);
        }
        let mut offsets = Vec::with_capacity(lags.len());
        let mut total = 0;
        for &j in &lags {
            offsets.push(total);
            total += j;
        }
        let (m, p) = (sys.ninputs(), sys.noutputs());
        Ok(LinearLoop {
            m,
            p,
            ring: vec![0.0; total],
            offsets,
            k: 0,
            v: vec![0.0; m + lags.len()],
            lags,
            plant,
            inputs: sys.input_names().to_vec(),
            outputs: sys.output_names().to_vec(),
            dt,
        })
    }

    /// The step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Names of the external inputs.
    pub fn input_names(&self) -> &[String] {
        &self.inputs
    }

    /// Names of the external outputs.
    pub fn output_names(&self) -> &[String] {
        &self.outputs
    }

    /// The delays of the channels, in steps.
    pub fn lags(&self) -> &[usize] {
        &self.lags
    }

    /// One step: the outputs `y_k` for the held input `u_k`, then the state advances to
    /// `t_{k+1}`. Panics if `u` has the wrong length (an internal contract).
    #[track_caller]
    pub fn step(&mut self, u: &[f64]) -> &[f64] {
        assert_eq!(u.len(), self.m, "input length");
        self.v[..self.m].copy_from_slice(u);
        // received samples: z_i[k − j_i], stored at slot k mod j_i of channel i
        for (i, (&j, &off)) in self.lags.iter().zip(&self.offsets).enumerate() {
            self.v[self.m + i] = self.ring[off + self.k % j];
        }
        let out = self.plant.output(&self.v);
        for (i, (&j, &off)) in self.lags.iter().zip(&self.offsets).enumerate() {
            self.ring[off + self.k % j] = out[self.p + i];
        }
        self.plant.advance(&self.v);
        self.k += 1;
        &self.plant.last_output()[..self.p]
    }
}

/// Which loop signals form the channel's two ports, with the power into the channel
/// `P = f₁ v₁ + f₂ v₂` (each force the one the channel receives at that port).
///
/// * human kind: the two-port between the operator and the environment (seed 000 §II-C):
///   port 1 receives `−f_h` (f_h is the force the haptic device applies to the operator, eq.
///   (3)) at `v_o`, port 2 receives `f_n` (the environment force on the novice, eq. (2)) at
///   `v_n`;
/// * robot kind: the controllers and the network between the bodies — they apply `u_m` to the
///   master and `u_s` to the slave, so they receive `−u_m` at `v_h` and `−u_s` at `v_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelPorts {
    /// Port 1 force and its sign, velocity.
    pub port1: (&'static str, f64, &'static str),
    /// Port 2 force and its sign, velocity.
    pub port2: (&'static str, f64, &'static str),
}

impl ChannelPorts {
    /// The ports of a loop with outputs `outputs`: [`ChannelPorts::of`] the kind, except for a
    /// robot loop without controller forces (`u_m`, `u_s`) — Lawrence's four-channel loop —
    /// whose channel is the whole teleoperator between the port forces: it receives `f_h` at
    /// `v_h` and `−f_e` at `v_s` (`f_e` is the force the slave applies to the environment,
    /// [`teleop_model::lawrence`]), so the energy includes the bodies' own dissipation.
    pub fn of_outputs(kind: SystemKind, outputs: &[String]) -> Self {
        if kind == SystemKind::Robot && !outputs.iter().any(|o| o == "u_m") {
            ChannelPorts {
                port1: ("f_h", 1.0, "v_h"),
                port2: ("f_e", -1.0, "v_s"),
            }
        } else {
            Self::of(kind)
        }
    }

    /// The ports of the scenario kind.
    pub fn of(kind: SystemKind) -> Self {
        match kind {
            SystemKind::Human => ChannelPorts {
                port1: ("f_h", -1.0, "v_o"),
                port2: ("f_n", 1.0, "v_n"),
            },
            SystemKind::Robot => ChannelPorts {
                port1: ("u_m", -1.0, "v_h"),
                port2: ("u_s", -1.0, "v_s"),
            },
        }
    }
}

/// The signals compared by the tracking metrics: leader and follower positions, the force felt
/// by the operator and the force at the environment (each with a sign).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingPairs {
    /// Leader position (operator x_o, master x_m).
    pub leader: &'static str,
    /// Follower position (novice x_n, slave x_s).
    pub follower: &'static str,
    /// Force felt by the operator, with its sign.
    pub felt: (&'static str, f64),
    /// Force at the environment, with its sign.
    pub environment: (&'static str, f64),
}

impl TrackingPairs {
    /// The pairs of a loop with outputs `outputs`: [`TrackingPairs::of`] the kind, except for a
    /// robot loop without controller forces (the four-channel loop), which compares the port
    /// forces `f_h` (felt by the operator) and `f_e` (applied to the environment), as
    /// Lawrence's transparency does (`f_h = f_e` and `x_m = x_s`).
    pub fn of_outputs(kind: SystemKind, outputs: &[String]) -> Self {
        if kind == SystemKind::Robot && !outputs.iter().any(|o| o == "u_m") {
            TrackingPairs {
                leader: "x_m",
                follower: "x_s",
                felt: ("f_h", 1.0),
                environment: ("f_e", 1.0),
            }
        } else {
            Self::of(kind)
        }
    }

    /// The pairs of the scenario kind: human `x_o − x_n` and `f_h − f_n` (seed 000 §III);
    /// robot `x_m − x_s` and `(−u_m) − u_s` (the controller force the operator feels against
    /// the force the slave controller applies, equal to the contact force at rest).
    pub fn of(kind: SystemKind) -> Self {
        match kind {
            SystemKind::Human => TrackingPairs {
                leader: "x_o",
                follower: "x_n",
                felt: ("f_h", 1.0),
                environment: ("f_n", 1.0),
            },
            SystemKind::Robot => TrackingPairs {
                leader: "x_m",
                follower: "x_s",
                felt: ("u_m", -1.0),
                environment: ("u_s", 1.0),
            },
        }
    }
}

/// The input trajectory of a scenario's `[simulation.trajectory]`, for a run of `duration` s
/// (the step-like kind gets enough levels to cover it). Default amplitude 0.05 m (human) or
/// 1 N (robot), frequency 0.5 Hz, dwell 2 s, move 0.5 s; the multisine has 8 components
/// between 0.05 Hz and `frequency`.
///
/// Errors: a parameter out of range; an unreadable or malformed CSV file.
pub fn trajectory_of(s: &Scenario, duration: f64) -> Result<Trajectory> {
    let tr = &s.simulation.trajectory;
    let amplitude = tr.amplitude.unwrap_or(match s.system {
        SystemKind::Human => 0.05,
        SystemKind::Robot => 1.0,
    });
    let frequency = tr.frequency.unwrap_or(0.5);
    Ok(match tr.kind.as_str() {
        "sinusoid" => Trajectory::Sinusoid {
            amplitude,
            frequency,
            phase: 0.0,
            offset: 0.0,
        },
        "multisine" => {
            let f_lo = 0.05f64.min(0.5 * frequency);
            Trajectory::Multisine(Multisine::random(tr.seed, amplitude, f_lo, frequency, 8)?)
        }
        "csv" => {
            let file = tr.file.as_deref().ok_or_else(|| {
                SimError::Invalid("simulation.trajectory: a csv trajectory needs a file".into())
            })?;
            Trajectory::Samples(Samples::from_csv_file(std::path::Path::new(file))?)
        }
        _ => {
            let dwell = tr.dwell.unwrap_or(2.0);
            let move_time = tr.move_time.unwrap_or(0.5);
            positive("simulation.trajectory.dwell", dwell)?;
            positive("simulation.trajectory.move_time", move_time)?;
            // one target per segment, sized before anything is allocated
            let segments = (duration / (dwell + move_time)).ceil();
            let n = teleop_lti::limits::steps(segments, MAX_SIMULATION_STEPS).ok_or_else(|| {
                SimError::Parameter {
                    key: "simulation.trajectory.dwell".into(),
                    value: dwell,
                    problem: format!(
                        "{} s of dwell and move make {} segments in {} s; at most {} are allowed",
                        teleop_lti::error::compact(dwell + move_time),
                        teleop_lti::error::compact(segments),
                        teleop_lti::error::compact(duration),
                        teleop_lti::error::compact(MAX_SIMULATION_STEPS)
                    ),
                }
            })? + 1;
            Trajectory::Steps(Steps::random(tr.seed, n, amplitude, dwell, move_time)?)
        }
    })
}

/// A simulated run.
#[derive(Debug, Clone)]
pub struct SimRun {
    /// The columns: `t`, the input (`x_o_star` or `f_h_star`), the loop's outputs by name, and
    /// `energy`, the energy absorbed by the channel so far (J, [`ChannelPorts`]).
    pub record: Recorder,
    /// The step, s.
    pub dt: f64,
    /// The input trajectory.
    pub trajectory: Trajectory,
    /// The system kind (selects [`ChannelPorts`] and [`TrackingPairs`]).
    pub kind: SystemKind,
}

/// Metrics of a run (seed 000 §III's measures).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// RMS of the position tracking error leader − follower, m.
    pub rms_position_error: f64,
    /// RMS of the force tracking error felt − environment, N.
    pub rms_force_error: f64,
    /// Position error over the last half of each dwell of a step-like trajectory.
    pub steady_state_position: SteadyState,
    /// Force error over the last half of each dwell.
    pub steady_state_force: SteadyState,
    /// Lag of the follower behind the leader by cross-correlation (search ±2 s, or a third of
    /// the run if shorter); `None` when it cannot be computed (a constant signal, a short run).
    pub lag: Option<Lag>,
    /// Why `lag` is `None` (absent when it is computed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lag_reason: Option<String>,
    /// Fraction of the position error's energy above 2 Hz ([`metrics::oscillation_index`]).
    pub oscillation_index: f64,
    /// The channel's energy balance.
    pub channel_energy: ChannelEnergy,
    /// Largest |follower position|, m (a divergence indicator).
    pub max_follower: f64,
}

/// The magnitude beyond which a recorded signal counts as diverged ([`SimRun::divergence`]):
/// 10⁵⁰ (m, N, J — far beyond anything physical). Below it every metric of [`RunMetrics`] is a
/// finite number: the largest intermediate, the product of two sums of 2·10⁶ squares in the
/// lag's correlation, stays below 10²¹⁴.
pub const DIVERGENCE_BOUND: f64 = 1e50;

/// Where a run diverged: the first sample at which a recorded signal is not finite or exceeds
/// [`DIVERGENCE_BOUND`] in magnitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// The time of that sample, s.
    pub time: f64,
    /// The signal (a column of the record).
    pub signal: String,
    /// Its value there (may be infinite or NaN).
    pub value: f64,
    /// The samples before it, all within the bound.
    pub finite_samples: usize,
}

/// The cut-off of the oscillation index, Hz: above the operator's voluntary bandwidth.
pub const OSCILLATION_CUTOFF_HZ: f64 = 2.0;

fn model_err(e: teleop_model::ModelError) -> SimError {
    SimError::Invalid(e.to_string())
}

/// A run of `duration` s (> 0) at step `dt` takes at most [`MAX_SIMULATION_STEPS`] steps.
pub(crate) fn check_duration(duration: f64, dt: f64) -> Result<()> {
    positive("simulation.duration", duration)?;
    if teleop_lti::limits::steps(duration / dt, MAX_SIMULATION_STEPS).is_none() {
        return Err(SimError::Parameter {
            key: "simulation.duration".into(),
            value: duration,
            problem: teleop_lti::limits::steps_message(duration, dt, MAX_SIMULATION_STEPS),
        });
    }
    Ok(())
}

/// Simulate a validated scenario with its `[simulation]` options (see the
/// [module documentation](self)).
///
/// Every architecture simulates, Lawrence's four-channel one included (its loop
/// [`teleop_model::lawrence::FourChannel::closed_loop`] has the bodies' forces `f_h`, `f_e` as
/// outputs instead of controller forces: [`ChannelPorts::of_outputs`]).
///
/// Errors: a delay that is not a whole number of steps, more than [`MAX_SIMULATION_STEPS`]
/// steps, a bad trajectory, a failed discretisation.
pub fn simulate(s: &Scenario) -> Result<SimRun> {
    let duration = s.simulation.duration();
    let dt = s.simulation.step(s.sampling.as_ref());
    check_duration(duration, dt)?;
    let trajectory = trajectory_of(s, duration)?;
    let sys = teleop_model::analysis::scenario_closed_loop(s)
        .map_err(model_err)?
        .ok_or_else(|| {
            SimError::Invalid(format!(
                "the {} architecture has no terminated loop to simulate yet",
                s.architecture
            ))
        })?;
    simulate_loop(&sys, s.system, &trajectory, duration, dt)
}

/// Simulate the loop `sys` (a [`DelaySs`] whose first input is driven by `trajectory`, others
/// zero) for `duration` s at step `dt`, recording as [`SimRun`].
pub fn simulate_loop(
    sys: &DelaySs,
    kind: SystemKind,
    trajectory: &Trajectory,
    duration: f64,
    dt: f64,
) -> Result<SimRun> {
    positive("simulation.duration", duration)?;
    let mut lp = LinearLoop::new(sys, dt)?;
    let n = (duration / dt).round() as usize + 1;
    let mut names: Vec<String> = vec!["t".into(), lp.input_names()[0].clone()];
    names.extend(lp.output_names().iter().cloned());
    names.push("energy".into());
    let mut record = Recorder::new(&names, n)?;
    let ports = ChannelPorts::of_outputs(kind, lp.output_names());
    let idx = |name: &str| -> Result<usize> {
        lp.output_names()
            .iter()
            .position(|s| s == name)
            .ok_or_else(|| SimError::Invalid(format!("the loop has no output {name:?}")))
    };
    let (f1, v1, f2, v2) = (
        idx(ports.port1.0)?,
        idx(ports.port1.2)?,
        idx(ports.port2.0)?,
        idx(ports.port2.2)?,
    );
    let mut observer = PassivityObserver::new(dt)?;
    let mut u = vec![0.0; lp.input_names().len()];
    let mut row = vec![0.0; names.len()];
    let p = lp.output_names().len();
    for k in 0..n {
        let t = k as f64 * dt;
        u[0] = trajectory.position(t);
        let y = lp.step(&u);
        observer.observe(ports.port1.1 * y[f1], y[v1]);
        let e = observer.observe(ports.port2.1 * y[f2], y[v2]);
        row[0] = t;
        row[1] = u[0];
        row[2..2 + p].copy_from_slice(y);
        row[2 + p] = e;
        record.push(&row);
    }
    Ok(SimRun {
        record,
        dt,
        trajectory: trajectory.clone(),
        kind,
    })
}

impl SimRun {
    /// A recorded column by name.
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        self.record.column(name)
    }

    /// The first sample at which any recorded signal is not finite or larger in magnitude than
    /// [`DIVERGENCE_BOUND`] (signals in column order at that sample), `None` if the whole run
    /// stays within it. The metrics of a diverged run are those of
    /// [`SimRun::truncated`]`(finite_samples)`.
    pub fn divergence(&self) -> Option<Divergence> {
        let names = self.record.names();
        let t = self.record.column_at(0);
        let first = (0..names.len())
            .filter_map(|j| {
                let c = self.record.column_at(j);
                c.iter()
                    .position(|x| x.is_nan() || x.abs() > DIVERGENCE_BOUND)
                    .map(|k| (k, j))
            })
            .min()?;
        let (k, j) = first;
        Some(Divergence {
            time: t.get(k).copied().unwrap_or(k as f64 * self.dt),
            signal: names[j].clone(),
            value: self.record.column_at(j)[k],
            finite_samples: k,
        })
    }

    /// The run cut to its first `samples` samples.
    pub fn truncated(&self, samples: usize) -> SimRun {
        SimRun {
            record: self.record.truncated(samples),
            dt: self.dt,
            trajectory: self.trajectory.clone(),
            kind: self.kind,
        }
    }

    /// The metrics of the run ([`RunMetrics`]).
    pub fn metrics(&self) -> Result<RunMetrics> {
        let pairs = TrackingPairs::of_outputs(self.kind, self.record.names());
        let lead = self.column(pairs.leader)?;
        let follow = self.column(pairs.follower)?;
        let felt = self.column(pairs.felt.0)?;
        let env = self.column(pairs.environment.0)?;
        let e_x: Vec<f64> = lead.iter().zip(follow).map(|(a, b)| a - b).collect();
        let e_f: Vec<f64> = felt
            .iter()
            .zip(env)
            .map(|(a, b)| pairs.felt.1 * a - pairs.environment.1 * b)
            .collect();
        let segments = self.trajectory.segments();
        let steady_state_position = metrics::steady_state_error(&e_x, 0.0, self.dt, segments, 0.5)?;
        let steady_state_force = metrics::steady_state_error(&e_f, 0.0, self.dt, segments, 0.5)?;
        let span = self.dt * lead.len() as f64;
        let (lag, lag_reason) = match metrics::lag(lead, follow, self.dt, 2.0f64.min(span / 3.0)) {
            Ok(l) => (Some(l), None),
            Err(e) => (None, Some(e.to_string())),
        };
        let oscillation_index = metrics::oscillation_index(&e_x, self.dt, OSCILLATION_CUTOFF_HZ)?;
        let ports = ChannelPorts::of_outputs(self.kind, self.record.names());
        let f1: Vec<f64> = self
            .column(ports.port1.0)?
            .iter()
            .map(|f| ports.port1.1 * f)
            .collect();
        let f2: Vec<f64> = self
            .column(ports.port2.0)?
            .iter()
            .map(|f| ports.port2.1 * f)
            .collect();
        let channel_energy = metrics::channel_energy(
            self.dt,
            &f1,
            self.column(ports.port1.2)?,
            &f2,
            self.column(ports.port2.2)?,
        )?;
        Ok(RunMetrics {
            rms_position_error: metrics::rms(&e_x),
            rms_force_error: metrics::rms(&e_f),
            steady_state_position,
            steady_state_force,
            lag,
            lag_reason,
            oscillation_index,
            channel_energy,
            max_follower: follow.iter().fold(0.0, |m, x| m.max(x.abs())),
        })
    }
}
