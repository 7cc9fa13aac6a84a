//! The human-teleoperation loop of seed 000 with its nonlinear and networked details: the engine
//! behind `teleop simulate` for human scenarios that ask for more than the linear loop.
//!
//! ## The loop
//! On each of `axes` (1–3) Cartesian axes, with the same parameters on every axis (seed 000
//! §II-B: "minimal coupling between axes"):
//!
//! * the **operator** of seed 000 eqs (3)–(6) (state form eq. (40)) tracking the desired
//!   position `x_o*(t) = trajectory(t)·direction`, pushed by the haptic-device force f_h;
//! * the **novice** of eq. (1) following the virtual tool x_ν, whose velocity is the novice-side
//!   law;
//! * the **environment** acting on the novice: `linear` — seed 000 eq. (2),
//!   `f_n = −k_e x_n − b_e ẋ_n` always (the analysis' environment); `free` — `f_n = 0`;
//!   `wall` — a unilateral [`PlaneWall`], force only while penetrating;
//! * the **control law** eqs (7)–(12) with f_h sent to the novice (docs/seed-notes.md):
//!   ```text
//!   f_h  = k_fo LP(f_n(t−τ)) + k_po (x_n(t−τ) − x_o) + k_do (ẋ_n(t−τ) − ẋ_o)         (general, PP, PF, PFP, PFPF)
//!   f_h  = −k̂_e x_o − b̂_e ẋ_o        or the plane model n̂·max(0, k̂_e δ_o + b̂_e δ̇_o)  (M, MP, MFP, eq. (26))
//!   ẋ_ν  = ẋ_o(t−τ) + k_pn P_t DB(x_o(t−τ) − x_n) + k_fn P_n (f_h(t−τ) − f_n),
//!   x_ν  kept within d_max of x_o(t−τ),
//!   ```
//!   with the deadband `DB` of half-width d_err, the single-pole low-pass `LP` (time constant
//!   `lowpass`), and for MFP with the split the projections `P_n = n nᵀ` (force feedback normal
//!   to the surface) and `P_t = I − n nᵀ` (position feedback tangential), seed 000 §II-G; without
//!   the split `P_n = P_t = I`;
//! * the **network** in both directions as a packet [`Channel`] (constant delay τ, jitter, loss,
//!   hold-last-value, stale packets rejected by sequence number): operator→novice carries
//!   `x_o, ẋ_o, f_h` and the energy that entered at the operator port; novice→operator carries
//!   `x_n, ẋ_n, f_n`, the estimates `k̂_e, b̂_e` and the energy that entered at the novice port;
//! * **model-mediated** M/MP/MFP: the operator side renders the local plane model (the wall's
//!   plane shifted by `surface_offset`) with the estimate — fixed, or identified online on the
//!   novice side by recursive least squares ([`Rls`]) from the penetration, its rate and the
//!   normal force, and sent back over the channel;
//! * the novice-side **force sensor** with optional white Gaussian noise (`force_noise`): the
//!   laws, the channel, the estimator and the novice-side passivity controller see the
//!   measured force, the environment acts with the true one (noise makes both laws sampled);
//! * the **time-domain passivity controller** (switchable) on the channel's two ports, in the
//!   per-direction form of [`PassivityController::channel_port`]: at the operator port
//!   (impedance causality, input ẋ_o, output the force `−f_h` the operator applies to the
//!   channel) a series damper `f_h ← f_h − α ẋ_o` keeps the energy flowing out to the operator
//!   below the energy that has entered at the novice port; at the novice port (admittance
//!   causality, input f_n, output the commanded velocity ẋ_ν) a parallel element
//!   `ẋ_ν ← ẋ_ν + β f_n` keeps the energy flowing out there below the energy that has entered at
//!   the operator port (received over the channel, so delayed). Vector ports use the power
//!   `f·v` and apply the scalar gain along the port's input vector.
//!
//! ## Stepping: exact where linear, sampled where not
//! The engine steps at the base step `dt`. Every block that is linear and continuous in the
//! configuration — operator, novice and virtual-tool integrator always; the environment when
//! `linear` or `free`; the operator-side law unless it is sampled (`operator_period`), low-pass
//! filtered, passivity-controlled or model-mediated with an online estimate or a plane model;
//! the novice-side law unless it is sampled (`novice_period`), has a deadband, an offset limit,
//! passivity control or the MFP split; the ideal wire of a direction without delay — is
//! assembled *from seed 000's diagram blocks* (`teleop_model::human::law`,
//! `teleop_model::closed_loop::operator_block`) into one continuous system per axis (the
//! **core**) and discretised exactly for piecewise-constant inputs (ZOH,
//! [`DiscretePlant`](crate::DiscretePlant)'s method). Every other block is evaluated at the
//! sampling instants `t_k` and its output held over the step (or over its own period) as an
//! input of the core; a channel's received values are held inputs too.
//!
//! So with every nonlinear feature off and an ideal network the core *is* the analysis' closed
//! loop (`teleop_model::closed_loop::closed_loop`) and the engine reproduces it exactly; with
//! delay it is [`LinearLoop`](crate::scenario_sim::LinearLoop) (received samples held)
//! — `tests/human_loop.rs` checks both to 1e-6 relative for every seed 000 architecture.
//!
//! Within a step the order is causal: measure the core's state outputs at `t_k`, environment
//! force, estimator, receive from the novice→operator channel, operator-side law and its PC,
//! receive from the operator→novice channel, novice-side law and its PC, advance the core,
//! apply the offset limit to the virtual tool, queue this step's packets (a packet of step `k`
//! enters the channel at step `k + 1` with one step less of delay, so a delay of `d` steps
//! delivers `z[k − d]` at step `k`, as `LinearLoop` does).
//!
//! The step allocates nothing (`tests/alloc.rs`); a [`HumanLoop`] is `Send` and `Clone`, so a
//! sweep can run many in parallel.

use crate::error::{positive, whole_steps, Result, SimError};
use crate::estimator::Rls;
use crate::network::{Channel, ChannelConfig, LossModel};
use crate::nonlinear::{Deadband, DeadbandKind, LowPass};
use crate::passivity::{Causality, PassivityController, PassivityObserver};
use crate::plane::{self, dot, PlaneWall, Vec3};
use crate::recorder::Recorder;
use crate::scenario_sim::{check_duration, trajectory_of, RunMetrics, SimRun};
use crate::trajectory::Trajectory;
use teleop_lti::connect::Interconnect;
use teleop_lti::discretize::Discretization;
use teleop_lti::Ss;
use teleop_model::closed_loop::{environment_block, operator_block};
use teleop_model::human::law::{gain_block, novice_block, novice_law, operator_force_law};
use teleop_model::human::model_mediated::local_model;
use teleop_model::params::{Environment, EnvironmentEstimate, HumanGains, Novice, Operator};
use teleop_model::scenario::{Scenario, SystemKind};
use teleop_model::HumanArchitecture;

/// The environment of the novice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnvironmentModel {
    /// Seed 000 eq. (2), `f_n = −k_e x_n − b_e ẋ_n` on every axis at all times (linear; the
    /// analysis' environment).
    Linear(Environment),
    /// Free space, `f_n = 0`.
    Free,
    /// A unilateral plane wall (contact only while penetrating).
    Wall(PlaneWall),
}

/// The environment estimator of the model-mediated architectures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimator {
    /// The initial estimate throughout.
    Fixed,
    /// Recursive least squares with forgetting factor `forgetting` and initial covariance
    /// `p0·I` ([`Rls`]).
    Rls {
        /// λ ∈ (0, 1].
        forgetting: f64,
        /// Initial covariance scale.
        p0: f64,
    },
}

/// Seed 000's rendering details and the controller rates (all off by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rendering {
    /// Deadband on the k_pn position error (half-width d_err, m; 0 = off).
    pub deadband: Deadband,
    /// Offset limit of the virtual tool from the received operator position, m
    /// (`f64::INFINITY` = off).
    pub d_max: f64,
    /// Time constant of the low-pass on the fed-back force, s (`None` = off).
    pub lowpass: Option<f64>,
    /// Period of the operator-side controller, s (`None` = continuous).
    pub operator_period: Option<f64>,
    /// Period of the novice-side law, s (`None` = continuous).
    pub novice_period: Option<f64>,
}

impl Default for Rendering {
    fn default() -> Self {
        Rendering {
            deadband: Deadband {
                width: 0.0,
                kind: DeadbandKind::Continuous,
            },
            d_max: f64::INFINITY,
            lowpass: None,
            operator_period: None,
            novice_period: None,
        }
    }
}

/// Everything a [`HumanLoop`] is built from. Construct with [`HumanLoopConfig::new`] (Table I
/// defaults, no nonlinear feature) or [`HumanLoopConfig::from_scenario`], then set fields.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct HumanLoopConfig {
    /// The architecture (seed 000 §II-D).
    pub architecture: HumanArchitecture,
    /// The operator model (eqs (3)–(6)).
    pub operator: Operator,
    /// The novice model (eq. (1)).
    pub novice: Novice,
    /// The gains of eqs (7)–(8); those the architecture does not use must be zero.
    pub gains: HumanGains,
    /// The (initial) environment estimate of M, MP, MFP; `None` for the others.
    pub estimate: Option<EnvironmentEstimate>,
    /// The environment.
    pub environment: EnvironmentModel,
    /// Number of axes, 1–3.
    pub axes: usize,
    /// Unit direction of the desired motion (first `axes` entries used).
    pub direction: Vec3,
    /// Unit surface normal used by the MFP split and the local plane model when the environment
    /// is not a wall (default `[−1, 0, 0]`; a wall's own normal otherwise).
    pub surface_normal: Vec3,
    /// Base step, s.
    pub dt: f64,
    /// One-way delay τ of each direction, s, a whole number of steps.
    pub delay: f64,
    /// Largest jitter, s, a whole number of steps (needs `delay ≥ dt`).
    pub jitter: f64,
    /// Packet loss of each direction (needs `delay ≥ dt`).
    pub loss: LossModel,
    /// Seed of the operator→novice channel; the other direction uses `seed + 1`.
    pub seed: u64,
    /// Rendering details and controller rates.
    pub rendering: Rendering,
    /// The estimator of M, MP, MFP.
    pub estimator: Estimator,
    /// Shift of the local plane model along its normal, m (model error; M, MP, MFP with a wall).
    pub surface_offset: f64,
    /// MFP's normal/tangential split (`None`: on for 2–3 axes, off for 1).
    pub split: Option<bool>,
    /// Passivity control on the channel's ports.
    pub passivity: bool,
    /// Standard deviation of the white Gaussian noise of the novice-side force sensor on each
    /// axis, N (0 = exact): the laws, the channel, the estimator and the novice-side passivity
    /// controller see `f_n + noise`, the environment acts with `f_n`.
    pub force_noise: f64,
    /// Seed of the force-sensor noise.
    pub noise_seed: u64,
}

impl HumanLoopConfig {
    /// Seed 000 Table I operator, novice and environment (linear, k_e 10, b_e 1), one axis,
    /// 1 ms step, no delay and no nonlinear feature. `estimate` must be given exactly for M, MP,
    /// MFP (checked by [`HumanLoop::new`]).
    pub fn new(
        architecture: HumanArchitecture,
        gains: HumanGains,
        estimate: Option<EnvironmentEstimate>,
    ) -> Self {
        HumanLoopConfig {
            architecture,
            operator: Operator::default(),
            novice: Novice::default(),
            gains,
            estimate,
            environment: EnvironmentModel::Linear(Environment::default()),
            axes: 1,
            direction: [1.0, 0.0, 0.0],
            surface_normal: [-1.0, 0.0, 0.0],
            dt: 1e-3,
            delay: 0.0,
            jitter: 0.0,
            loss: LossModel::None,
            seed: 1,
            rendering: Rendering::default(),
            estimator: Estimator::Fixed,
            surface_offset: 0.0,
            split: None,
            passivity: false,
            force_noise: 0.0,
            noise_seed: 1,
        }
    }

    /// With a one-way delay τ (s).
    pub fn with_delay(mut self, delay: f64) -> Self {
        self.delay = delay;
        self
    }

    /// With a wall of stiffness `k` (N/m) and damping `b` (N·s/m) through `point` along the
    /// surface normal (one axis: the wall occupies `x > point`).
    pub fn with_wall(mut self, point: f64, k: f64, b: f64) -> Result<Self> {
        let n = self.surface_normal;
        let p = [-n[0] * point, -n[1] * point, -n[2] * point];
        self.environment = EnvironmentModel::Wall(PlaneWall::new(p, n, k, b)?);
        Ok(self)
    }

    /// With (or without) the low-pass on the fed-back force, time constant `tau` s.
    pub fn with_lowpass(mut self, tau: Option<f64>) -> Self {
        self.rendering.lowpass = tau;
        self
    }

    /// The configuration of a validated human scenario (its `[simulation]` options included).
    ///
    /// Errors: not a human scenario; an unknown architecture; a bad vector.
    pub fn from_scenario(s: &Scenario) -> Result<Self> {
        if s.system != SystemKind::Human {
            return Err(SimError::Invalid(
                "the human-loop engine simulates system = \"human\" scenarios".into(),
            ));
        }
        let architecture: HumanArchitecture = s
            .architecture
            .parse()
            .map_err(|e: teleop_model::ModelError| SimError::Invalid(e.to_string()))?;
        let missing = |t: &str| SimError::Invalid(format!("the scenario has no [{t}] table"));
        let sim = &s.simulation;
        let axes = sim.axes.unwrap_or(1);
        let mut c = HumanLoopConfig::new(
            architecture,
            s.gains.unwrap_or_default().to_gains(),
            s.estimate,
        );
        c.operator = s.operator.ok_or_else(|| missing("operator"))?;
        c.novice = s.novice.ok_or_else(|| missing("novice"))?;
        let env = s.environment.ok_or_else(|| missing("environment"))?;
        c.axes = axes;
        c.dt = sim.step(s.sampling.as_ref());
        c.delay = s.channel.delay;
        let first_axis = |sign: f64| {
            let mut v = vec![0.0; axes];
            v[0] = sign;
            v
        };
        c.direction = plane::unit(
            sim.direction.as_deref().unwrap_or(&first_axis(1.0)),
            axes,
            "simulation.direction",
        )?;
        let wall = sim.wall.clone().unwrap_or_default();
        c.surface_normal = plane::unit(
            wall.normal.as_deref().unwrap_or(&first_axis(-1.0)),
            axes,
            "simulation.wall.normal",
        )?;
        c.environment = match sim.environment.as_deref().unwrap_or("linear") {
            "free" => EnvironmentModel::Free,
            "wall" => {
                let mut p = [0.0; 3];
                if let Some(pt) = &wall.point {
                    p[..axes].copy_from_slice(&pt[..axes.min(pt.len())]);
                }
                EnvironmentModel::Wall(PlaneWall::new(
                    p,
                    c.surface_normal,
                    wall.stiffness.unwrap_or(env.k_e),
                    wall.damping.unwrap_or(env.b_e),
                )?)
            }
            _ => EnvironmentModel::Linear(env),
        };
        if let Some(r) = &sim.rendering {
            let d = r.d_err.unwrap_or(0.0);
            c.rendering.deadband = if r.deadband.as_deref() == Some("threshold") {
                Deadband::threshold(d)?
            } else {
                Deadband::new(d)?
            };
            c.rendering.d_max = r.d_max.unwrap_or(f64::INFINITY);
            c.rendering.lowpass = r.lowpass;
            c.rendering.operator_period = r.operator_period;
            c.rendering.novice_period = r.novice_period;
        }
        if let Some(n) = &sim.network {
            c.jitter = n.jitter.unwrap_or(0.0);
            c.seed = n.seed.unwrap_or(1);
            c.loss = match n.loss.as_deref().unwrap_or("none") {
                "bernoulli" => LossModel::Bernoulli {
                    p: n.p.unwrap_or(0.0),
                },
                "gilbert_elliott" => LossModel::GilbertElliott {
                    p: n.p.unwrap_or(0.0),
                    r: n.r.unwrap_or(1.0),
                    loss_good: n.loss_good.unwrap_or(0.0),
                    loss_bad: n.loss_bad.unwrap_or(1.0),
                },
                _ => LossModel::None,
            };
        }
        if let Some(m) = &sim.model {
            if m.estimator.as_deref() == Some("rls") {
                c.estimator = Estimator::Rls {
                    forgetting: m.forgetting.unwrap_or(0.999),
                    p0: m.p0.unwrap_or(1e6),
                };
            }
            c.surface_offset = m.surface_offset.unwrap_or(0.0);
            c.split = m.split;
        }
        c.passivity = sim.passivity.as_ref().is_some_and(|p| p.enabled);
        if let Some(n) = &sim.sensor {
            c.force_noise = n.force_noise.unwrap_or(0.0);
            c.noise_seed = n.seed.unwrap_or(1);
        }
        Ok(c)
    }

    /// Whether MFP's normal/tangential split is active.
    pub fn split_active(&self) -> bool {
        self.architecture == HumanArchitecture::MFP && self.split.unwrap_or(self.axes > 1)
    }

    /// The unit surface normal: the wall's, else [`Self::surface_normal`].
    pub fn normal(&self) -> Vec3 {
        match &self.environment {
            EnvironmentModel::Wall(w) => w.normal,
            _ => self.surface_normal,
        }
    }
}

/// Which blocks are in the continuous core (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Structure {
    op_discrete: bool,
    nov_discrete: bool,
    env_discrete: bool,
    channel: bool,
    mm: bool,
}

/// The continuous core of one axis discretised exactly (ZOH), row-major, with the states of
/// every axis.
#[derive(Debug, Clone)]
struct Core {
    ad: Vec<f64>,
    bd: Vec<f64>,
    c: Vec<f64>,
    n: usize,
    m: usize,
    x: Vec<f64>,
    x_next: Vec<f64>,
    v: Vec<f64>,
    /// Index in the core input vector of each [`INPUTS`] entry (usize::MAX: absent).
    input_index: [usize; NINPUTS],
    /// Index of the state `x_nu` (for the offset limit).
    x_nu_state: usize,
}

const NINPUTS: usize = 10;
/// The possible core inputs, in this order.
const INPUTS: [&str; NINPUTS] = [
    "x_o_star", "f_h", "xdot_nu", "f_n", "x_n_d", "v_n_d", "f_n_d", "x_o_d", "v_o_d", "f_h_d",
];
/// The core outputs (all functions of the state only).
const OUTPUTS: [&str; 6] = ["x_o", "v_o", "f_o", "x_nu", "x_n", "v_n"];

fn row_major(m: &teleop_lti::Mat<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.nrows() * m.ncols());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

impl Core {
    fn build(cfg: &HumanLoopConfig, st: Structure) -> Result<Core> {
        let model = |e: teleop_model::ModelError| SimError::Invalid(e.to_string());
        let g = &cfg.gains;
        let mut ic = Interconnect::new();
        ic.add(&operator_block(&cfg.operator).map_err(model)?)
            .add(&novice_block(&cfg.novice).map_err(model)?);
        let mut inputs: Vec<&str> = vec!["x_o_star"];
        let wire = |to: &str, from: &str| gain_block(to, &[(from, 1.0)]).map_err(model);
        if st.env_discrete {
            // consumed by the continuous laws only (wire to the operator law, novice law)
            if (!st.op_discrete && !st.mm && !st.channel) || !st.nov_discrete {
                inputs.push("f_n");
            }
        } else {
            let env = match cfg.environment {
                EnvironmentModel::Linear(e) => e,
                _ => Environment { k_e: 0.0, b_e: 0.0 },
            };
            ic.add(&environment_block(&env).map_err(model)?);
        }
        if st.op_discrete {
            inputs.push("f_h");
        } else if st.mm {
            let e = cfg.estimate.ok_or_else(|| {
                SimError::Invalid("a model-mediated architecture needs an estimate".into())
            })?;
            ic.add(&local_model(&e).map_err(model)?);
        } else {
            ic.add(&operator_force_law(g).map_err(model)?);
            if st.channel {
                inputs.extend(["x_n_d", "v_n_d", "f_n_d"]);
            } else {
                ic.add(&wire("x_n_d", "x_n")?)
                    .add(&wire("v_n_d", "v_n")?)
                    .add(&wire("f_n_d", "f_n")?);
            }
        }
        if st.nov_discrete {
            inputs.push("xdot_nu");
        } else {
            ic.add(&novice_law(g).map_err(model)?);
            if st.channel {
                inputs.extend(["x_o_d", "v_o_d", "f_h_d"]);
            } else {
                ic.add(&wire("x_o_d", "x_o")?)
                    .add(&wire("v_o_d", "v_o")?)
                    .add(&wire("f_h_d", "f_h")?);
            }
        }
        let sys: Ss = ic.build(&inputs, &OUTPUTS)?;
        let d = sys.d();
        for i in 0..d.nrows() {
            for j in 0..d.ncols() {
                assert!(
                    d[(i, j)] == 0.0,
                    "core output {} has feedthrough from {}",
                    OUTPUTS[i],
                    inputs[j]
                );
            }
        }
        let sd = sys.c2d(cfg.dt, Discretization::Zoh)?;
        let mut input_index = [usize::MAX; NINPUTS];
        for (j, name) in inputs.iter().enumerate() {
            let i = INPUTS.iter().position(|x| x == name).expect("known input");
            input_index[i] = j;
        }
        let x_nu_state = sys
            .state_names()
            .iter()
            .position(|s| s == "x_nu")
            .ok_or_else(|| SimError::Invalid("the core has no state x_nu".into()))?;
        let (n, m) = (sys.nstates(), sys.ninputs());
        Ok(Core {
            ad: row_major(sd.a()),
            bd: row_major(sd.b()),
            c: row_major(sd.c()),
            n,
            m,
            x: vec![0.0; n * cfg.axes],
            x_next: vec![0.0; n],
            v: vec![0.0; m],
            input_index,
            x_nu_state,
        })
    }

    /// The outputs ([`OUTPUTS`]) of axis `a` at the current state.
    #[inline]
    fn outputs(&self, a: usize, out: &mut [f64; 6]) {
        let x = &self.x[a * self.n..(a + 1) * self.n];
        for (i, o) in out.iter_mut().enumerate() {
            let row = &self.c[i * self.n..(i + 1) * self.n];
            *o = row.iter().zip(x).map(|(c, x)| c * x).sum();
        }
    }

    /// Advance axis `a` with the inputs `u` (indexed like [`INPUTS`]).
    #[inline]
    fn advance(&mut self, a: usize, u: &[f64; NINPUTS]) {
        for (i, &j) in self.input_index.iter().enumerate() {
            if j != usize::MAX {
                self.v[j] = u[i];
            }
        }
        let (n, m) = (self.n, self.m);
        let x = &self.x[a * n..(a + 1) * n];
        for i in 0..n {
            let ra = &self.ad[i * n..(i + 1) * n];
            let rb = &self.bd[i * m..(i + 1) * m];
            let mut acc = 0.0;
            for (p, q) in ra.iter().zip(x) {
                acc += p * q;
            }
            for (p, q) in rb.iter().zip(&self.v) {
                acc += p * q;
            }
            self.x_next[i] = acc;
        }
        self.x[a * n..(a + 1) * n].copy_from_slice(&self.x_next);
    }
}

/// The signals of one step, at `t_k` (vectors have `axes` meaningful entries).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HumanSample {
    /// Time t_k, s.
    pub t: f64,
    /// Desired operator position x_o*, m.
    pub x_o_star: Vec3,
    /// Operator position x_o, m.
    pub x_o: Vec3,
    /// Operator velocity ẋ_o, m/s.
    pub v_o: Vec3,
    /// Operator force f_o, N (eq. (4)).
    pub f_o: Vec3,
    /// Haptic-device force on the operator f_h, N (after the passivity controller).
    pub f_h: Vec3,
    /// Virtual tool x_ν, m.
    pub x_nu: Vec3,
    /// Commanded virtual-tool velocity ẋ_ν, m/s.
    pub xdot_nu: Vec3,
    /// Novice position x_n, m.
    pub x_n: Vec3,
    /// Novice velocity ẋ_n, m/s.
    pub v_n: Vec3,
    /// Environment force on the novice f_n, N.
    pub f_n: Vec3,
    /// Whether the novice penetrates the wall (always false for `linear` and `free`).
    pub contact: bool,
    /// The normal contact force magnitude, N (0 out of contact or without a wall).
    pub contact_force: f64,
    /// The estimate used by the operator side `[k̂_e, b̂_e]` (as received; zero for the
    /// architectures without estimate).
    pub estimate: [f64; 2],
    /// Energy absorbed by the channel two-port so far, `∫ (−f_h·ẋ_o + f_n·ẋ_n) dt`, J.
    pub energy: f64,
    /// Energy observed by the passivity observers on the controlled ports so far
    /// (`−f_h·ẋ_o` at the operator, `f_n·ẋ_ν` at the novice), J.
    pub energy_observed: f64,
    /// Energy dissipated by the passivity controllers so far, J.
    pub dissipated: f64,
}

/// The engine (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct HumanLoop {
    cfg: HumanLoopConfig,
    st: Structure,
    core: Core,
    fwd: Option<Channel>,
    bwd: Option<Channel>,
    fwd_packet: Vec<f64>,
    bwd_packet: Vec<f64>,
    lowpass: Option<[LowPass; 3]>,
    rls: Option<Rls>,
    pc_op: PassivityController,
    pc_nov: PassivityController,
    observer: PassivityObserver,
    op_ratio: u64,
    nov_ratio: u64,
    held_f_h: Vec3,
    held_xdot: Vec3,
    normal: Vec3,
    model_plane: Option<PlaneWall>,
    noise: crate::rng::Xoshiro256StarStar,
    k: u64,
    sample: HumanSample,
}

const W_F: usize = 10; // x_o, v_o, f_h (3 each), energy in at the operator port
const W_B: usize = 12; // x_n, v_n, f_n, k̂, b̂, energy in at the novice port

impl HumanLoop {
    /// Build the engine: validate the configuration, assemble and discretise the core, create
    /// the channels, filters, estimator and passivity controllers. Zero initial state.
    ///
    /// Errors: invalid parameters or gains for the architecture (naming the key), a delay,
    /// jitter or controller period that is not a whole number of steps, jitter or loss without
    /// delay, a low-pass on a model-mediated architecture (it feeds no force back), `axes`
    /// outside 1–3.
    pub fn new(cfg: &HumanLoopConfig) -> Result<Self> {
        let model = |e: teleop_model::ModelError| SimError::Invalid(e.to_string());
        positive("dt", cfg.dt)?;
        if !(1..=3).contains(&cfg.axes) {
            return Err(SimError::Parameter {
                key: "simulation.axes".into(),
                value: cfg.axes as f64,
                problem: "must be 1, 2 or 3".into(),
            });
        }
        cfg.operator.validate("operator").map_err(model)?;
        cfg.novice.validate("novice").map_err(model)?;
        cfg.architecture
            .check(&cfg.gains, cfg.estimate.as_ref(), "gains")
            .map_err(model)?;
        if let EnvironmentModel::Linear(e) = cfg.environment {
            e.validate("environment").map_err(model)?;
        }
        let mm = cfg.architecture.uses_estimate();
        if mm && cfg.rendering.lowpass.is_some() {
            return Err(SimError::Invalid(format!(
                "the low-pass filters the fed-back force; {} feeds no force back (it renders \
                 its local model)",
                cfg.architecture
            )));
        }
        let delay_steps = whole_steps("channel.delay", cfg.delay, cfg.dt)?;
        let lossy = cfg.jitter > 0.0 || cfg.loss != LossModel::None;
        if lossy && delay_steps == 0 {
            return Err(SimError::Parameter {
                key: "channel.delay".into(),
                value: cfg.delay,
                problem: "jitter and loss need a packet channel with a delay of at least one step"
                    .into(),
            });
        }
        let ratio = |key: &str, p: Option<f64>| -> Result<u64> {
            match p {
                None => Ok(1),
                Some(p) => {
                    positive(key, p)?;
                    let n = whole_steps(key, p, cfg.dt)?;
                    if n == 0 {
                        return Err(SimError::Parameter {
                            key: key.into(),
                            value: p,
                            problem: "must be at least one step".into(),
                        });
                    }
                    Ok(n as u64)
                }
            }
        };
        let op_ratio = ratio("rendering.operator_period", cfg.rendering.operator_period)?;
        let nov_ratio = ratio("rendering.novice_period", cfg.rendering.novice_period)?;
        let wall = matches!(cfg.environment, EnvironmentModel::Wall(_));
        let rls = matches!(cfg.estimator, Estimator::Rls { .. });
        if rls && !mm {
            return Err(SimError::Invalid(format!(
                "an online estimator is used by M, MP, MFP only, not {}",
                cfg.architecture
            )));
        }
        crate::error::non_negative("sensor.force_noise", cfg.force_noise)?;
        let noisy = cfg.force_noise > 0.0;
        let st = Structure {
            op_discrete: (noisy && !mm)
                || cfg.rendering.operator_period.is_some()
                || cfg.rendering.lowpass.is_some()
                || cfg.passivity
                || (mm && (rls || wall)),
            nov_discrete: noisy
                || cfg.rendering.novice_period.is_some()
                || cfg.rendering.deadband.width > 0.0
                || cfg.rendering.d_max.is_finite()
                || cfg.passivity
                || cfg.split_active(),
            env_discrete: wall,
            channel: delay_steps > 0,
            mm,
        };
        let core = Core::build(cfg, st)?;
        let (fwd, bwd) = if st.channel {
            let c = ChannelConfig {
                delay: (delay_steps - 1) as f64 * cfg.dt,
                jitter: cfg.jitter,
                loss: cfg.loss,
                seed: cfg.seed,
            };
            let back = ChannelConfig {
                seed: cfg.seed.wrapping_add(1),
                ..c
            };
            let mut init_b = [0.0; W_B];
            if let Some(e) = cfg.estimate {
                init_b[9] = e.k_e_hat;
                init_b[10] = e.b_e_hat;
            }
            (
                Some(Channel::new(&c, cfg.dt, W_F, &[0.0; W_F])?),
                Some(Channel::new(&back, cfg.dt, W_B, &init_b)?),
            )
        } else {
            (None, None)
        };
        let op_dt = cfg.dt * op_ratio as f64;
        let nov_dt = cfg.dt * nov_ratio as f64;
        let lowpass = match cfg.rendering.lowpass {
            Some(tau) => {
                let lp = LowPass::new(tau, op_dt, 0.0)?;
                Some([lp; 3])
            }
            None => None,
        };
        let est = cfg.estimate.unwrap_or(EnvironmentEstimate {
            k_e_hat: 0.0,
            b_e_hat: 0.0,
        });
        let rls = match cfg.estimator {
            Estimator::Rls { forgetting, p0 } => {
                Some(Rls::new(est.k_e_hat, est.b_e_hat, p0, forgetting)?)
            }
            Estimator::Fixed => None,
        };
        let mut pc_op = PassivityController::new(op_dt, Causality::Impedance)?;
        let mut pc_nov = PassivityController::new(nov_dt, Causality::Admittance)?;
        pc_op.enabled = cfg.passivity;
        pc_nov.enabled = cfg.passivity;
        let normal = cfg.normal();
        let model_plane = match (&cfg.environment, mm) {
            (EnvironmentModel::Wall(w), true) => {
                let s = cfg.surface_offset;
                let p = [
                    w.point[0] + s * w.normal[0],
                    w.point[1] + s * w.normal[1],
                    w.point[2] + s * w.normal[2],
                ];
                Some(PlaneWall::new(p, w.normal, est.k_e_hat, est.b_e_hat)?)
            }
            _ => None,
        };
        let mut fwd_packet = Vec::with_capacity(W_F);
        fwd_packet.resize(W_F, 0.0);
        let mut bwd_packet = Vec::with_capacity(W_B);
        bwd_packet.resize(W_B, 0.0);
        Ok(HumanLoop {
            cfg: cfg.clone(),
            st,
            core,
            fwd,
            bwd,
            fwd_packet,
            bwd_packet,
            lowpass,
            rls,
            pc_op,
            pc_nov,
            observer: PassivityObserver::new(cfg.dt)?,
            op_ratio,
            nov_ratio,
            held_f_h: [0.0; 3],
            held_xdot: [0.0; 3],
            normal,
            model_plane,
            noise: crate::rng::Xoshiro256StarStar::seed_from_u64(cfg.noise_seed),
            k: 0,
            sample: HumanSample {
                estimate: [est.k_e_hat, est.b_e_hat],
                ..HumanSample::default()
            },
        })
    }

    /// The configuration.
    pub fn config(&self) -> &HumanLoopConfig {
        &self.cfg
    }

    /// The base step, s.
    pub fn dt(&self) -> f64 {
        self.cfg.dt
    }

    /// Whether the operator-side law is evaluated at sampling instants and held (else it is
    /// part of the exactly discretised continuous core).
    pub fn operator_law_sampled(&self) -> bool {
        self.st.op_discrete
    }

    /// Whether the novice-side law is evaluated at sampling instants and held.
    pub fn novice_law_sampled(&self) -> bool {
        self.st.nov_discrete
    }

    /// The current estimator (M, MP, MFP with `Estimator::Rls`).
    pub fn estimator(&self) -> Option<&Rls> {
        self.rls.as_ref()
    }

    /// Packet counters of the operator→novice and novice→operator channels (`None` without
    /// delay).
    pub fn channel_stats(&self) -> Option<(crate::ChannelStats, crate::ChannelStats)> {
        match (&self.fwd, &self.bwd) {
            (Some(f), Some(b)) => Some((f.stats(), b.stats())),
            _ => None,
        }
    }

    /// The last sample (the one returned by the last [`step`](Self::step)).
    pub fn sample(&self) -> &HumanSample {
        &self.sample
    }

    /// One step with the desired operator position `x_o_star` (m, `axes` entries used): the
    /// signals at `t_k` are returned, then the loop advances to `t_{k+1}`.
    // the per-axis loops index several vectors at once
    #[allow(clippy::needless_range_loop)]
    pub fn step(&mut self, x_o_star: &Vec3) -> &HumanSample {
        let axes = self.cfg.axes;
        let g = self.cfg.gains;
        let dt = self.cfg.dt;
        let mut s = HumanSample {
            t: self.k as f64 * dt,
            x_o_star: *x_o_star,
            ..HumanSample::default()
        };
        // 1. state outputs
        let mut y = [0.0; 6];
        for a in 0..axes {
            self.core.outputs(a, &mut y);
            s.x_o[a] = y[0];
            s.v_o[a] = y[1];
            s.f_o[a] = y[2];
            s.x_nu[a] = y[3];
            s.x_n[a] = y[4];
            s.v_n[a] = y[5];
        }
        // 2. environment
        let (mut delta, mut delta_dot, mut y_normal) = (0.0, 0.0, 0.0);
        match &self.cfg.environment {
            EnvironmentModel::Linear(e) => {
                for a in 0..axes {
                    s.f_n[a] = -e.k_e * s.x_n[a] - e.b_e * s.v_n[a];
                }
                let n = &self.normal;
                delta = -dot(n, &s.x_n);
                delta_dot = -dot(n, &s.v_n);
                y_normal = dot(n, &s.f_n);
            }
            EnvironmentModel::Free => {}
            EnvironmentModel::Wall(w) => {
                let c = w.contact(&s.x_n, &s.v_n);
                s.f_n = c.force;
                s.contact = c.in_contact();
                s.contact_force = c.magnitude;
                if s.contact {
                    delta = c.penetration;
                    delta_dot = c.rate;
                    y_normal = c.magnitude;
                }
            }
        }
        // the force sensor: f_m = f_n + noise
        let mut f_m = s.f_n;
        if self.cfg.force_noise > 0.0 {
            for a in 0..axes {
                f_m[a] += self.cfg.force_noise * self.noise.normal();
            }
            // the measured normal force (y = n·f for both the wall and the linear environment)
            y_normal += dot(&self.normal, &f_m) - dot(&self.normal, &s.f_n);
        }
        // 3. estimator (novice side)
        let mut est = self.sample.estimate;
        if let Some(r) = &mut self.rls {
            r.update(delta, delta_dot, y_normal);
            est = r.estimate();
        } else if let Some(e) = self.cfg.estimate {
            est = [e.k_e_hat, e.b_e_hat];
        }
        // 4. receive at the operator: x_n, v_n, f_n, estimate, novice-port energy in
        let (mut x_n_d, mut v_n_d, mut f_n_d) = (s.x_n, s.v_n, f_m);
        let mut est_d = est;
        let mut e_in_nov_d = self.pc_nov.observer().energy_in();
        if let Some(ch) = &mut self.bwd {
            let r = exchange(ch, self.k, &self.bwd_packet);
            x_n_d.copy_from_slice(&r[0..3]);
            v_n_d.copy_from_slice(&r[3..6]);
            f_n_d.copy_from_slice(&r[6..9]);
            est_d = [r[9], r[10]];
            e_in_nov_d = r[11];
        }
        s.estimate = est_d;
        // 5. operator-side law (its value at t_k, held between its samples)
        if self.k.is_multiple_of(self.op_ratio) {
            let mut f_h = [0.0; 3];
            if self.st.mm {
                match &mut self.model_plane {
                    Some(p) => {
                        p.stiffness = est_d[0];
                        p.damping = est_d[1];
                        f_h = p.contact(&s.x_o, &s.v_o).force;
                    }
                    None => {
                        for a in 0..axes {
                            f_h[a] = -est_d[0] * s.x_o[a] - est_d[1] * s.v_o[a];
                        }
                    }
                }
            } else {
                for a in 0..axes {
                    let fb = match &mut self.lowpass {
                        Some(lp) => lp[a].step(f_n_d[a]),
                        None => f_n_d[a],
                    };
                    f_h[a] = g.k_fo * fb
                        + g.k_po * (x_n_d[a] - s.x_o[a])
                        + g.k_do * (v_n_d[a] - s.v_o[a]);
                }
            }
            // passivity controller at the operator port: output −f_h, input v_o
            let speed = plane::norm(&s.v_o);
            let power = -dot(&f_h, &s.v_o);
            let out = if speed > 0.0 { power / speed } else { 0.0 };
            let pc = self.pc_op.channel_port(speed, out, e_in_nov_d);
            if pc.gain != 0.0 {
                for a in 0..axes {
                    f_h[a] -= pc.gain * s.v_o[a];
                }
            }
            self.held_f_h = f_h;
        }
        s.f_h = self.held_f_h;
        // 6. receive at the novice: x_o, v_o, f_h, operator-port energy in
        let (mut x_o_d, mut v_o_d, mut f_h_d) = (s.x_o, s.v_o, s.f_h);
        let mut e_in_op_d = self.pc_op.observer().energy_in();
        if let Some(ch) = &mut self.fwd {
            let r = exchange(ch, self.k, &self.fwd_packet);
            x_o_d.copy_from_slice(&r[0..3]);
            v_o_d.copy_from_slice(&r[3..6]);
            f_h_d.copy_from_slice(&r[6..9]);
            e_in_op_d = r[9];
        }
        // 7. novice-side law
        if self.k.is_multiple_of(self.nov_ratio) {
            let mut e = [0.0; 3];
            let mut fe = [0.0; 3];
            for a in 0..axes {
                e[a] = x_o_d[a] - s.x_n[a];
                fe[a] = f_h_d[a] - f_m[a];
            }
            if self.cfg.split_active() {
                e = plane::tangential_part(&self.normal, &e);
                fe = plane::normal_part(&self.normal, &fe);
            }
            let e = plane::deadband(&self.cfg.rendering.deadband, &e);
            let mut xdot = [0.0; 3];
            for a in 0..axes {
                xdot[a] = v_o_d[a] + g.k_pn * e[a] + g.k_fn * fe[a];
            }
            // passivity controller at the novice port: input f_n, output ẋ_ν
            let fmag = plane::norm(&f_m);
            let power = dot(&f_m, &xdot);
            let out = if fmag > 0.0 { power / fmag } else { 0.0 };
            let pc = self.pc_nov.channel_port(fmag, out, e_in_op_d);
            if pc.gain != 0.0 {
                for a in 0..axes {
                    xdot[a] += pc.gain * f_m[a];
                }
            }
            self.held_xdot = xdot;
        }
        s.xdot_nu = self.held_xdot;
        // 8. advance the core
        for a in 0..axes {
            let u = [
                x_o_star[a],
                s.f_h[a],
                s.xdot_nu[a],
                s.f_n[a],
                x_n_d[a],
                v_n_d[a],
                f_n_d[a],
                x_o_d[a],
                v_o_d[a],
                f_h_d[a],
            ];
            self.core.advance(a, &u);
        }
        // 9. offset limit of the virtual tool about the received operator position
        let d_max = self.cfg.rendering.d_max;
        if d_max.is_finite() {
            let n = self.core.n;
            let j = self.core.x_nu_state;
            let mut x_nu = [0.0; 3];
            for (a, x) in x_nu.iter_mut().enumerate().take(axes) {
                *x = self.core.x[a * n + j];
            }
            let lim = plane::limit_offset(&x_nu, &x_o_d, d_max);
            for (a, x) in lim.iter().enumerate().take(axes) {
                self.core.x[a * n + j] = *x;
            }
        }
        // 10. this step's packets (sent at the next step, see the module docs)
        self.fwd_packet[0..3].copy_from_slice(&s.x_o);
        self.fwd_packet[3..6].copy_from_slice(&s.v_o);
        self.fwd_packet[6..9].copy_from_slice(&s.f_h);
        self.fwd_packet[9] = self.pc_op.observer().energy_in();
        self.bwd_packet[0..3].copy_from_slice(&s.x_n);
        self.bwd_packet[3..6].copy_from_slice(&s.v_n);
        self.bwd_packet[6..9].copy_from_slice(&f_m);
        self.bwd_packet[9] = est[0];
        self.bwd_packet[10] = est[1];
        self.bwd_packet[11] = self.pc_nov.observer().energy_in();
        // 11. energies
        self.observer
            .observe(1.0, -dot(&s.f_h, &s.v_o) + dot(&s.f_n, &s.v_n));
        s.energy = self.observer.energy();
        s.energy_observed = self.pc_op.observer().energy() + self.pc_nov.observer().energy();
        s.dissipated = self.pc_op.dissipated() + self.pc_nov.dissipated();
        self.k += 1;
        self.sample = s;
        &self.sample
    }

    /// The column names of [`Self::run`]'s record: `t`, `x_o_star`, the closed-loop outputs
    /// of the analysis (`x_o, v_o, f_o, f_h, x_nu, x_n, v_n, f_n`, components along the
    /// motion direction), `xdot_nu`, `energy` (channel two-port, J), `energy_observed` (the
    /// passivity observers', J), `dissipated` (J), `contact` (0/1), `contact_force` (N),
    /// `k_e_hat`, `b_e_hat` (the estimate the operator side uses), and for 2–3 axes every
    /// vector signal per axis with the suffix `_x`, `_y`, `_z`.
    pub fn column_names(&self) -> Vec<String> {
        let mut names: Vec<String> = [
            "t",
            "x_o_star",
            "x_o",
            "v_o",
            "f_o",
            "f_h",
            "x_nu",
            "x_n",
            "v_n",
            "f_n",
            "xdot_nu",
            "energy",
            "energy_observed",
            "dissipated",
            "contact",
            "contact_force",
            "k_e_hat",
            "b_e_hat",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        if self.cfg.axes > 1 {
            for v in VECTOR_COLUMNS {
                for ax in &AXIS_NAMES[..self.cfg.axes] {
                    names.push(format!("{v}_{ax}"));
                }
            }
        }
        names
    }

    /// Run from the current state for `duration` s (`round(duration/dt) + 1` samples, from
    /// t = 0 if the loop is new) driven by `trajectory` along the motion direction, recording
    /// every sample ([`Self::column_names`]). The recording loop does not allocate.
    ///
    /// Errors: `duration ≤ 0` or more than
    /// [`MAX_SIMULATION_STEPS`](teleop_model::scenario::MAX_SIMULATION_STEPS) steps.
    pub fn run(&mut self, trajectory: &Trajectory, duration: f64) -> Result<HumanRun> {
        let dt = self.cfg.dt;
        check_duration(duration, dt)?;
        let n = (duration / dt).round() as usize + 1;
        let names = self.column_names();
        let mut record = Recorder::new(&names, n)?;
        let mut row = vec![0.0; names.len()];
        let d = self.cfg.direction;
        let axes = self.cfg.axes;
        for _ in 0..n {
            let t = self.k as f64 * dt;
            let xd = trajectory.position(t);
            let s = *self.step(&[xd * d[0], xd * d[1], xd * d[2]]);
            fill_row(&mut row, &s, &d, axes);
            record.push(&row);
        }
        Ok(HumanRun {
            run: SimRun {
                record,
                dt,
                trajectory: trajectory.clone(),
                kind: SystemKind::Human,
            },
            channel_stats: self.channel_stats(),
            final_estimate: self.sample.estimate,
        })
    }
}

/// Advance a channel at step `k`: send the previous step's `packet` (nothing at `k = 0`), then
/// return the receiver's held values.
#[inline]
fn exchange<'a>(ch: &'a mut Channel, k: u64, packet: &[f64]) -> &'a [f64] {
    ch.step((k > 0).then_some(packet));
    ch.output()
}

const VECTOR_COLUMNS: [&str; 8] = ["x_o_star", "x_o", "v_o", "f_h", "x_nu", "x_n", "v_n", "f_n"];
const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

fn fill_row(row: &mut [f64], s: &HumanSample, d: &Vec3, axes: usize) {
    let along = |v: &Vec3| dot(v, d);
    let head = [
        s.t,
        along(&s.x_o_star),
        along(&s.x_o),
        along(&s.v_o),
        along(&s.f_o),
        along(&s.f_h),
        along(&s.x_nu),
        along(&s.x_n),
        along(&s.v_n),
        along(&s.f_n),
        along(&s.xdot_nu),
        s.energy,
        s.energy_observed,
        s.dissipated,
        if s.contact { 1.0 } else { 0.0 },
        s.contact_force,
        s.estimate[0],
        s.estimate[1],
    ];
    row[..head.len()].copy_from_slice(&head);
    if axes > 1 {
        let mut i = head.len();
        for v in [
            &s.x_o_star,
            &s.x_o,
            &s.v_o,
            &s.f_h,
            &s.x_nu,
            &s.x_n,
            &s.v_n,
            &s.f_n,
        ] {
            row[i..i + axes].copy_from_slice(&v[..axes]);
            i += axes;
        }
    }
}

/// A recorded run of the engine.
#[derive(Debug, Clone)]
pub struct HumanRun {
    /// The record and what [`SimRun::metrics`] needs (its `energy` column is the channel
    /// two-port's).
    pub run: SimRun,
    /// Packet counters (operator→novice, novice→operator), `None` without delay.
    pub channel_stats: Option<(crate::ChannelStats, crate::ChannelStats)>,
    /// The estimate `[k̂_e, b̂_e]` at the end (as the operator side received it).
    pub final_estimate: [f64; 2],
}

/// Simulate a validated human scenario with the engine: [`HumanLoopConfig::from_scenario`],
/// the scenario's trajectory and duration.
pub fn simulate_human(s: &Scenario) -> Result<HumanRun> {
    let cfg = HumanLoopConfig::from_scenario(s)?;
    let duration = s.simulation.duration();
    check_duration(duration, cfg.dt)?;
    let trajectory = trajectory_of(s, duration)?;
    HumanLoop::new(&cfg)?.run(&trajectory, duration)
}

/// The metrics of an engine run: those of the linear loop ([`RunMetrics`]) and the engine's
/// own.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HumanMetrics {
    /// RMS and steady-state errors, lag and oscillation along the motion direction; the
    /// channel energy of the `energy` column (the vector ports' power).
    #[serde(flatten)]
    pub base: RunMetrics,
    /// Least energy observed by the passivity observers on the controlled ports, J (≥ 0 within
    /// rounding when the passivity controllers are on).
    pub min_observed_energy: f64,
    /// Energy dissipated by the passivity controllers over the run, J.
    pub dissipated: f64,
    /// Fraction of the samples in contact with the wall.
    pub contact_fraction: f64,
    /// Largest normal contact force, N.
    pub max_contact_force: f64,
    /// The final estimate `[k̂_e, b̂_e]` (model-mediated architectures), N/m and N·s/m.
    pub final_estimate: Option<[f64; 2]>,
    /// Packets lost (operator→novice, novice→operator).
    pub packets_lost: Option<[u64; 2]>,
}

impl HumanRun {
    /// The metrics ([`HumanMetrics`]); `model_mediated` selects whether the final estimate is
    /// reported.
    pub fn metrics(&self, model_mediated: bool) -> Result<HumanMetrics> {
        let mut base = self.run.metrics()?;
        let col = |n: &str| self.run.column(n);
        // the channel energy from the engine's own vector power (the base metric reads the
        // components along the motion direction, exact for one axis only)
        let energy = col("energy")?;
        let absorbed = energy.last().copied().unwrap_or(0.0);
        base.channel_energy = crate::metrics::ChannelEnergy {
            absorbed,
            net_produced: -absorbed,
            min_absorbed: energy.iter().fold(0.0f64, |m, &x| m.min(x)),
        };
        let observed = col("energy_observed")?;
        let contact = col("contact")?;
        let n = contact.len().max(1) as f64;
        Ok(HumanMetrics {
            base,
            min_observed_energy: observed.iter().fold(0.0f64, |m, &x| m.min(x)),
            dissipated: col("dissipated")?.last().copied().unwrap_or(0.0),
            contact_fraction: contact.iter().sum::<f64>() / n,
            max_contact_force: col("contact_force")?.iter().fold(0.0f64, |m, &x| m.max(x)),
            final_estimate: model_mediated.then_some(self.final_estimate),
            packets_lost: self.channel_stats.map(|(f, b)| [f.lost, b.lost]),
        })
    }
}
