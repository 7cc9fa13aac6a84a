//! Position-error-based (PEB) master/slave teleoperation with a hard wall and a weight on the
//! master: the robot side of seed 002 §6.
//!
//! ## The loop
//! Master and slave are seed 002's bodies (eq. (23) read as impedances, docs/seed-notes.md); the
//! master carries the operator's arm `Z_h = m_h s + b_h + k_h/s` (eq. (21)) and, for the
//! hard-contact experiment, a hanging weight of mass `m_w` (seed 002 Fig. 10: "a weight m is
//! connected to the handle of the master robot through a pulley and rope mechanism", so the
//! "operator" force is the same in every run). The weight moves with the handle, so it adds its
//! mass to the master and pulls with `m_w g`:
//!
//! ```text
//!   (m_m + m_h + m_w) ẍ_m + (b_m + b_h) ẋ_m + k_h x_m = f̃_h(t) + m_w g + u_m,
//!   m_s ẍ_s + b_s ẋ_s = u_s − f_e,
//! ```
//!
//! with the PEB controllers on `e = n_p x_m − x_s` (seed 002 eq. (2), velocity form
//! `C = k_v + k_p/s` on `ė`): `u_m = −(k_pm e + k_vm ė)`, `u_s = k_ps e + k_vs ė` —
//! continuous (analog, the FPAA of seed 002) or sampled every `T` with the backward-difference
//! PD of eq. (8), `u[j] = k_p e[j] + k_v (e[j] − e[j−1])/T`, held by a ZOH (eq. (4)).
//!
//! ## Hard contact
//! The wall at `x_w` faces the slave moving in `+x`: penetration `δ = x_s − x_w`, and
//! the Kelvin–Voigt force `f_e = k_w δ + b_w ẋ_s` acts only while `δ > 0` and `f_e > 0`
//! (contact only while penetrating, never pulling; [`crate::nonlinear::VirtualWall`]). In
//! contact the slave is the linear body `m_s ẍ_s + (b_s + b_w) ẋ_s + k_w x_s = u_s + k_w x_w`.
//!
//! ## Stepping
//! The loop is piecewise linear: in each contact mode it is an LTI system in the state
//! `[x_m, v_m, x_s, v_s]`, driven by the held inputs `[u_m, u_s, f̃_h + m_w g, k_w x_w]`
//! (for continuous control the PD is part of the state matrix instead). Each mode is
//! discretised exactly for inputs held over the base step `Δt` (ZOH, [`Ss::c2d`]); the mode is
//! chosen at the start of each step from the current state. Within a mode there is no
//! integration error; the only approximation is the contact switching, detected at the base
//! steps (`O(Δt)` at each impact). Without a wall, or in permanent contact, the run therefore
//! equals the LTI loop of `teleop analyze` ([`teleop_model::peb::peb_closed_loop`],
//! [`teleop_model::peb::sampled_peb_closed_loop`]) to rounding — the test of
//! `tests/robot_loop.rs`. The sampling period must be a whole number of base steps. The step
//! does not allocate.
//!
//! ## Channel delay (sampled control)
//! [`RobotLoop::new_delayed`] delays each direction by `d` whole sampling periods: each side
//! sends its sampled position, which arrives `d` samples later, and each controller acts on its
//! own error, `e_m[j] = n_p x_m[j] − x_s[j − d]` at the master and `e_s[j] = n_p x_m[j − d] −
//! x_s[j]` at the slave (the positions received before the first arrival are those at rest,
//! zero, or the state set by [`RobotLoop::set_state`]), as in
//! [`teleop_model::peb::sampled_peb_closed_loop_delayed`].

use crate::error::{non_negative, positive, whole_steps, Result, SimError};
use crate::recorder::Recorder;
use crate::trajectory::Trajectory;
use teleop_lti::{Discretization, Mat, Ss, TimeDomain};
use teleop_model::params::{HumanImpedance, MasterSlave, PebGains};

/// Standard gravity, m/s² (the weight's force `m_w g`).
pub const G: f64 = 9.806_65;

/// No arm on the master (the hanging weight replaces the operator).
pub const NO_ARM: HumanImpedance = HumanImpedance {
    m_h: 0.0,
    b_h: 0.0,
    k_h: 0.0,
};

/// No operator force: the input of the weight-driven runs.
pub fn no_force() -> Trajectory {
    Trajectory::Sinusoid {
        amplitude: 0.0,
        frequency: 1.0,
        phase: 0.0,
        offset: 0.0,
    }
}

/// How the PEB controllers run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PebControl {
    /// Continuous (analog) PD, seed 002 Fig. 1.
    Continuous,
    /// Backward-difference PD sampled every `period` s with a ZOH, seed 002 Fig. 2, eq. (8).
    Sampled {
        /// The sampling period T, s.
        period: f64,
    },
}

impl PebControl {
    /// A label for tables: `continuous` or the period in ms.
    pub fn label(&self) -> String {
        match self {
            PebControl::Continuous => "continuous".into(),
            PebControl::Sampled { period } => format!("T = {} ms", period * 1e3),
        }
    }
}

/// A stiff wall in front of the slave (see the [module documentation](self#hard-contact)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Surface position x_w, m.
    pub position: f64,
    /// Stiffness k_w, N/m.
    pub stiffness: f64,
    /// Damping b_w, N·s/m.
    pub damping: f64,
}

/// A PEB teleoperation set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSetup {
    /// Master and slave masses and dampings.
    pub robots: MasterSlave,
    /// PD gains (master and slave) and the position ratio.
    pub gains: PebGains,
    /// The operator's arm on the master (all zero when the weight replaces the operator).
    pub arm: HumanImpedance,
    /// The hanging weight's mass m_w, kg (0: none).
    pub weight: f64,
    /// The wall at the slave, if any.
    pub wall: Option<Wall>,
    /// Continuous or sampled control.
    pub control: PebControl,
    /// The base step Δt, s (the sampling period must be a multiple of it).
    pub dt: f64,
}

/// One contact mode, discretised: `x⁺ = A x + B u`, row-major 4 × 4 and 4 × 4.
#[derive(Debug, Clone, Copy)]
struct Mode {
    a: [f64; 16],
    b: [f64; 16],
}

impl Mode {
    fn advance(&self, x: &mut [f64; 4], u: &[f64; 4]) {
        let mut y = [0.0; 4];
        for (i, yi) in y.iter_mut().enumerate() {
            let (ra, rb) = (&self.a[4 * i..4 * i + 4], &self.b[4 * i..4 * i + 4]);
            *yi = ra[0] * x[0] + ra[1] * x[1] + ra[2] * x[2] + ra[3] * x[3];
            *yi += rb[0] * u[0] + rb[1] * u[1] + rb[2] * u[2] + rb[3] * u[3];
        }
        *x = y;
    }
}

/// The PEB loop of a [`RobotSetup`], stepped at its base step (see the
/// [module documentation](self)).
#[derive(Debug, Clone)]
pub struct RobotLoop {
    setup: RobotSetup,
    /// Modes: free, contact.
    modes: [Mode; 2],
    /// Base steps per controller sample (sampled control), else 0.
    ratio: usize,
    /// State `[x_m, v_m, x_s, v_s]`.
    x: [f64; 4],
    /// The held controller forces `u_m`, `u_s` (sampled control).
    held: [f64; 2],
    /// The previous sampled errors `e_m[j − 1]`, `e_s[j − 1]` of the two controllers.
    e_prev: [f64; 2],
    /// The channel delay in sampling periods `d` (sampled control).
    lag: usize,
    /// The positions in flight: `x_m` at `sent[i]`, `x_s` at `sent[lag + i]`, sample `j` in
    /// slot `j mod d`.
    sent: Vec<f64>,
    /// Controller sample counter `j`.
    j: usize,
    k: usize,
}

/// What one step reports: the state at the step's start and the forces applied over it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotSample {
    /// Master position x_m, m.
    pub x_m: f64,
    /// Master velocity v_m, m/s.
    pub v_m: f64,
    /// Slave position x_s, m.
    pub x_s: f64,
    /// Slave velocity v_s, m/s.
    pub v_s: f64,
    /// Controller force on the master u_m, N.
    pub u_m: f64,
    /// Controller force on the slave u_s, N.
    pub u_s: f64,
    /// Force of the slave on the wall f_e, N (0 out of contact).
    pub f_e: f64,
    /// Whether the slave is in contact.
    pub contact: bool,
}

impl RobotSetup {
    /// Check every parameter; errors name the key.
    pub fn validate(&self) -> Result<()> {
        let model = |e: teleop_model::ModelError| SimError::Invalid(e.to_string());
        self.robots.validate("master_slave").map_err(model)?;
        self.gains.validate("peb").map_err(model)?;
        self.arm.validate("human").map_err(model)?;
        non_negative("weight", self.weight)?;
        positive("dt", self.dt)?;
        if let Some(w) = &self.wall {
            if !w.position.is_finite() {
                return Err(SimError::Parameter {
                    key: "wall.position".into(),
                    value: w.position,
                    problem: "must be finite".into(),
                });
            }
            non_negative("wall.stiffness", w.stiffness)?;
            non_negative("wall.damping", w.damping)?;
        }
        if let PebControl::Sampled { period } = self.control {
            positive("sampling.period", period)?;
            whole_steps("sampling.period", period, self.dt)?;
        }
        Ok(())
    }

    /// The master body's mass, damping and stiffness with the arm and the weight merged.
    pub fn master_body(&self) -> (f64, f64, f64) {
        (
            self.robots.m_m + self.arm.m_h + self.weight,
            self.robots.b_m + self.arm.b_h,
            self.arm.k_h,
        )
    }

    /// The continuous state matrix and input matrix of one contact mode: state
    /// `[x_m, v_m, x_s, v_s]`, inputs `[u_m, u_s, f, w]` (`f` on the master, `w = k_w x_w` on
    /// the slave in contact); for continuous control the PD is closed into `A` (and `u_m`,
    /// `u_s` are unused).
    fn continuous_mode(&self, contact: bool) -> (Mat<f64>, Mat<f64>) {
        let (mm, bm, km) = self.master_body();
        let (ms, mut bs, mut ks) = (self.robots.m_s, self.robots.b_s, 0.0);
        let mut w_gain = 0.0;
        if let (true, Some(w)) = (contact, &self.wall) {
            bs += w.damping;
            ks += w.stiffness;
            w_gain = 1.0;
        }
        let mut a = Mat::<f64>::zeros(4, 4);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -km / mm;
        a[(1, 1)] = -bm / mm;
        a[(2, 3)] = 1.0;
        a[(3, 2)] = -ks / ms;
        a[(3, 3)] = -bs / ms;
        if self.control == PebControl::Continuous {
            // e = n_p x_m − x_s, ė = n_p v_m − v_s; u_m = −(kp_m e + kv_m ė), u_s = kp_s e + kv_s ė
            let g = &self.gains;
            // ∂e/∂x and ∂ė/∂x for x = [x_m, v_m, x_s, v_s]
            let e_x = [g.n_p, 0.0, -1.0, 0.0];
            let e_v = [0.0, g.n_p, 0.0, -1.0];
            for (j, (ex, ev)) in e_x.iter().zip(&e_v).enumerate() {
                a[(1, j)] -= (g.kp_m * ex + g.kv_m * ev) / mm;
                a[(3, j)] += (g.kp_s * ex + g.kv_s * ev) / ms;
            }
        }
        let mut b = Mat::<f64>::zeros(4, 4);
        if self.control != PebControl::Continuous {
            b[(1, 0)] = 1.0 / mm;
            b[(3, 1)] = 1.0 / ms;
        }
        b[(1, 2)] = 1.0 / mm;
        b[(3, 3)] = w_gain / ms;
        (a, b)
    }
}

fn row_major(m: &Mat<f64>) -> [f64; 16] {
    let mut out = [0.0; 16];
    for i in 0..4 {
        for j in 0..4 {
            out[4 * i + j] = m[(i, j)];
        }
    }
    out
}

impl RobotLoop {
    /// Build the loop at rest at the origin (`x_m = x_s = 0`).
    ///
    /// Errors: a parameter out of range (naming it), a sampling period that is not a whole
    /// number of base steps, a failed discretisation.
    pub fn new(setup: &RobotSetup) -> Result<Self> {
        Self::new_delayed(setup, 0)
    }

    /// [`RobotLoop::new`] with a channel delay of `lag` sampling periods in each direction (see
    /// the [module documentation](self#channel-delay-sampled-control)).
    ///
    /// Errors: as [`RobotLoop::new`]; a delay with continuous control or of more than
    /// [`teleop_model::scenario::MAX_SAMPLED_DELAY_PERIODS`] periods.
    pub fn new_delayed(setup: &RobotSetup, lag: usize) -> Result<Self> {
        setup.validate()?;
        let max = teleop_model::scenario::MAX_SAMPLED_DELAY_PERIODS;
        if lag > 0 && setup.control == PebControl::Continuous {
            return Err(SimError::Invalid(
                "a channel delay in sampling periods needs sampled control".into(),
            ));
        }
        if lag > max {
            return Err(SimError::Invalid(format!(
                "a channel delay of {} sampling periods: at most {} are modelled",
                teleop_lti::message::count(lag as u64),
                teleop_lti::message::count(max as u64)
            )));
        }
        let mut modes = [Mode {
            a: [0.0; 16],
            b: [0.0; 16],
        }; 2];
        for (i, contact) in [false, true].into_iter().enumerate() {
            let (a, b) = setup.continuous_mode(contact);
            let ss = Ss::new(
                a,
                b,
                Mat::identity(4, 4),
                Mat::zeros(4, 4),
                TimeDomain::Continuous,
            )?;
            let d = ss.c2d(setup.dt, Discretization::Zoh)?;
            modes[i] = Mode {
                a: row_major(d.a()),
                b: row_major(d.b()),
            };
        }
        let ratio = match setup.control {
            PebControl::Continuous => 0,
            PebControl::Sampled { period } => whole_steps("sampling.period", period, setup.dt)?,
        };
        Ok(RobotLoop {
            setup: setup.clone(),
            modes,
            ratio,
            x: [0.0; 4],
            held: [0.0; 2],
            e_prev: [0.0; 2],
            lag,
            sent: vec![0.0; 2 * lag],
            j: 0,
            k: 0,
        })
    }

    /// The set-up.
    pub fn setup(&self) -> &RobotSetup {
        &self.setup
    }

    /// The state `[x_m, v_m, x_s, v_s]`.
    pub fn state(&self) -> [f64; 4] {
        self.x
    }

    /// Set the state `[x_m, v_m, x_s, v_s]` (the controller memories `e[j−1]` are set to the
    /// state's error and the positions in flight to the state's, as if at rest there, so a set
    /// state does not kick the derivative term).
    pub fn set_state(&mut self, x: [f64; 4]) {
        self.x = x;
        let e = self.setup.gains.n_p * x[0] - x[2];
        self.e_prev = [e, e];
        let (m, s) = self.sent.split_at_mut(self.lag);
        m.fill(x[0]);
        s.fill(x[2]);
    }

    /// The wall force and contact flag at the current state.
    fn contact(&self) -> (f64, bool) {
        match &self.setup.wall {
            Some(w) => {
                let delta = self.x[2] - w.position;
                let f = w.stiffness * delta + w.damping * self.x[3];
                if delta > 0.0 && f > 0.0 {
                    (f, true)
                } else {
                    (0.0, false)
                }
            }
            None => (0.0, false),
        }
    }

    /// One base step with the operator's active force `f_star` (N) held over it; returns the
    /// state at the step's start and the forces applied over the step.
    pub fn step(&mut self, f_star: f64) -> RobotSample {
        let g = self.setup.gains;
        let e = g.n_p * self.x[0] - self.x[2];
        let (u_m, u_s) = match self.setup.control {
            PebControl::Continuous => {
                let de = g.n_p * self.x[1] - self.x[3];
                (-(g.kp_m * e + g.kv_m * de), g.kp_s * e + g.kv_s * de)
            }
            PebControl::Sampled { period } => {
                if self.k.is_multiple_of(self.ratio) {
                    let (e_m, e_s) = if self.lag == 0 {
                        (e, e)
                    } else {
                        // x_m[j − d], x_s[j − d] arrive; x_m[j], x_s[j] are sent
                        let slot = self.j % self.lag;
                        let (xm_d, xs_d) = (self.sent[slot], self.sent[self.lag + slot]);
                        self.sent[slot] = self.x[0];
                        self.sent[self.lag + slot] = self.x[2];
                        (g.n_p * self.x[0] - xs_d, g.n_p * xm_d - self.x[2])
                    };
                    let de_m = (e_m - self.e_prev[0]) / period;
                    let de_s = (e_s - self.e_prev[1]) / period;
                    self.held = [
                        -(g.kp_m * e_m + g.kv_m * de_m),
                        g.kp_s * e_s + g.kv_s * de_s,
                    ];
                    self.e_prev = [e_m, e_s];
                    self.j += 1;
                }
                (self.held[0], self.held[1])
            }
        };
        let (f_e, contact) = self.contact();
        let sample = RobotSample {
            x_m: self.x[0],
            v_m: self.x[1],
            x_s: self.x[2],
            v_s: self.x[3],
            u_m,
            u_s,
            f_e,
            contact,
        };
        let wall_term = self.setup.wall.map_or(0.0, |w| w.stiffness * w.position);
        let u = [u_m, u_s, f_star + self.setup.weight * G, wall_term];
        self.modes[usize::from(contact)].advance(&mut self.x, &u);
        self.k += 1;
        sample
    }
}

/// The columns of a [`RobotRun`].
pub const ROBOT_COLUMNS: [&str; 10] = [
    "t", "f_h_star", "x_m", "v_m", "x_s", "v_s", "u_m", "u_s", "f_e", "contact",
];

/// A recorded run.
#[derive(Debug, Clone)]
pub struct RobotRun {
    /// Columns [`ROBOT_COLUMNS`], one row per base step.
    pub record: Recorder,
    /// The base step, s.
    pub dt: f64,
}

/// Metrics of a [`RobotRun`] (seed 002 §6's measures).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RobotMetrics {
    /// RMS of the position error `x_m − x_s` (n_p = 1) or `n_p x_m − x_s`, m.
    pub rms_error: f64,
    /// The Euclidean norm `√(Σ_k e_k²)` of the error samples taken every 10 ms (seed 002 Figs
    /// 8–9 report Euclidean norms of the tracking errors; the 10 ms spacing makes it comparable
    /// between base steps), m.
    pub euclidean_norm: f64,
    /// Mean `|e|` over the last 20 % of the run (the steady-state error against the wall), m.
    pub final_error: f64,
    /// Largest |x_m| or |x_s|, m (a divergence indicator).
    pub max_position: f64,
    /// Largest |v_s| over the last 20 % of the run, m/s (a persistent-oscillation indicator).
    pub final_speed: f64,
    /// Fraction of the run in contact.
    pub contact_fraction: f64,
}

/// Run `setup` for `duration` s with the operator's active force `force(t)` (N) and record
/// every base step.
///
/// Errors: as [`RobotLoop::new`]; a non-positive duration.
pub fn run(setup: &RobotSetup, force: &Trajectory, duration: f64) -> Result<RobotRun> {
    positive("duration", duration)?;
    let mut lp = RobotLoop::new(setup)?;
    let n = (duration / setup.dt).round() as usize + 1;
    let mut record = Recorder::new(&ROBOT_COLUMNS, n)?;
    for k in 0..n {
        let t = k as f64 * setup.dt;
        let f = force.position(t);
        let s = lp.step(f);
        record.push(&[
            t,
            f,
            s.x_m,
            s.v_m,
            s.x_s,
            s.v_s,
            s.u_m,
            s.u_s,
            s.f_e,
            f64::from(u8::from(s.contact)),
        ]);
    }
    Ok(RobotRun {
        record,
        dt: setup.dt,
    })
}

impl RobotRun {
    /// The metrics of the run for the position ratio `n_p`.
    pub fn metrics(&self, n_p: f64) -> Result<RobotMetrics> {
        let xm = self.record.column("x_m")?;
        let xs = self.record.column("x_s")?;
        let vs = self.record.column("v_s")?;
        let contact = self.record.column("contact")?;
        let n = xm.len();
        let e: Vec<f64> = xm.iter().zip(xs).map(|(a, b)| n_p * a - b).collect();
        let stride = ((0.01 / self.dt).round() as usize).max(1);
        let euclidean_norm = e.iter().step_by(stride).map(|x| x * x).sum::<f64>().sqrt();
        let tail = n - n / 5;
        let final_error = e[tail..].iter().map(|x| x.abs()).sum::<f64>() / (n - tail).max(1) as f64;
        let max_position = xm.iter().chain(xs).fold(0.0f64, |m, x| {
            if x.is_finite() {
                m.max(x.abs())
            } else {
                f64::INFINITY
            }
        });
        let final_speed = vs[tail..].iter().fold(0.0f64, |m, v| {
            if v.is_finite() {
                m.max(v.abs())
            } else {
                f64::INFINITY
            }
        });
        Ok(RobotMetrics {
            rms_error: crate::metrics::rms(&e),
            euclidean_norm,
            final_error,
            max_position,
            final_speed,
            contact_fraction: contact.iter().sum::<f64>() / n as f64,
        })
    }
}
