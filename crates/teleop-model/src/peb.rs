//! Seed 002's master/slave architectures as named-signal diagrams: position-error-based (PEB)
//! control, continuous and sampled, and direct force reflection (DFR).
//!
//! ## Bodies
//! Master and slave are masses with viscous damping (seed 002 eq. (23), read as the impedances
//! `Z_m = m_m s + b_m`, `Z_s = m_s s + b_s`; docs/seed-notes.md). A termination merges into the
//! body it touches: the operator's arm `Z_h = m_h s + b_h + k_h/s` (`f_h = f̃_h − Z_h v_h`, seed
//! 002 eq. (21)) adds mass, damping and stiffness to the master, the environment
//! `Z_e = b_e + k_e/s` (`f_e = Z_e v_s − f̃_e`, the environment pushing back with `−f_e`) adds
//! damping and stiffness to the slave. Each body is `m ẍ + b ẋ + k x = Σ forces`, states
//! `[x, v]`.
//!
//! ## Continuous PEB (seed 002 Fig. 1, eq. (2))
//! With the position error `e = n_p x_m − x_s` and velocity-form PD controllers
//! `C = k_v + k_p/s` acting on `ė = n_p v_h − v_s`:
//!
//! ```text
//!   Z_m v_h = f_h − C_m (n_p v_h − v_s),      Z_s v_s = C_s (n_p v_h − v_s) − f_e,
//! ```
//!
//! the master seeing the slave's position and velocity delayed by the one-way delay `τ`, the
//! slave the master's. The diagram is admittance-causal (inputs `f_h`, `f_e`; outputs `v_h`,
//! `v_s`), as a robot master must be ([`crate::twoport`]); its hybrid matrix is derived from it
//! by [`TwoPort::hybrid`]. At `τ = 0`, `n_p = 1` it is seed 002 eq. (2), a test.
//!
//! ## Direct force reflection
//! The slave is PD position-controlled towards `n_p x_m` (as in PEB); the master is driven by
//! the measured environment force scaled by `k_f`: `Z_m v_h = f_h − k_f f_e(t − τ)`.
//!
//! ## Sampled PEB (seed 002 Fig. 2, eqs. (3), (4), (8), (24))
//! The bodies stay continuous; the controllers sample `x_m`, `x_s` with period `T`, compute the
//! backward-difference PD `C(z) = k_v (z − 1)/(T z) + k_p` on `e[k] = n_p x_m[k] − x_s[k]`
//! (eq. (8)) and drive the bodies through zero-order holds: `F_m = −C_m(z) e`,
//! `F_s = C_s(z) e` (eq. (24)). Because the bodies' inputs are piecewise constant, the ZOH
//! discretisation of the bodies (with their terminations and with the exogenous forces also
//! held) is exact at the sampling instants, so the sampled closed loop is an ordinary discrete
//! system: its stability is that of the sampled-data loop ([`crate::sampled`]).
//!
//! ## Sampled PEB with a channel delay
//! A one-way delay of `d` whole sampling periods (`τ = d T`) is exact in the sampled loop:
//! each direction is the shift `z^{−d}` on the sampled position sent, and each controller acts
//! on its own error, its local position undelayed and the remote one delayed:
//!
//! ```text
//!   e_m[k] = n_p x_m[k] − x_s[k − d],   u_m = −C_m(z) e_m,
//!   e_s[k] = n_p x_m[k − d] − x_s[k],   u_s =  C_s(z) e_s,
//! ```
//!
//! (the sampled counterpart of the continuous diagram's delays, seed 002 Fig. 1 with Fig. 2).
//! Each delay line is a shift register of `d` states, so the sampled loop gains `2 d` states
//! (`x_m_d1 … x_m_d{d}`, `x_s_d1 … x_s_d{d}`); the output `e` stays the undelayed tracking error
//! `n_p x_m − x_s`. At `d = 0` the diagram is the undelayed one, both controllers acting on `e`.

use crate::error::Result;
use crate::params::{Environment, HumanImpedance, MasterSlave, PebGains};
use crate::twoport::TwoPort;
use teleop_lti::{
    delay_connect::DelayInterconnect, Discretization, Interconnect, Mat, Ss, Tf, TimeDomain,
};

/// A mass on a damper and a spring to ground, `m ẍ + b ẋ + k x = f` (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Mass m, kg (> 0).
    pub m: f64,
    /// Damping b, N·s/m.
    pub b: f64,
    /// Stiffness to ground k, N/m.
    pub k: f64,
}

impl Body {
    /// The body as a continuous state space: states `[x, v]`, one input per `(name, sign)`
    /// (`f = Σ signᵢ inputᵢ`), outputs named `x_name`, `v_name`.
    pub fn to_ss(&self, inputs: &[(&str, f64)], x_name: &str, v_name: &str) -> Result<Ss> {
        crate::error::positive("body.m", self.m)?;
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => 1.0,
            (1, 0) => -self.k / self.m,
            (1, 1) => -self.b / self.m,
            _ => 0.0,
        });
        let b = Mat::from_fn(2, inputs.len(), |i, j| {
            if i == 1 {
                inputs[j].1 / self.m
            } else {
                0.0
            }
        });
        let names: Vec<&str> = inputs.iter().map(|(n, _)| *n).collect();
        Ok(Ss::new(
            a,
            b,
            Mat::identity(2, 2),
            Mat::zeros(2, inputs.len()),
            TimeDomain::Continuous,
        )?
        .with_input_names(&names)?
        .with_output_names(&[x_name, v_name])?
        .with_state_names(&[x_name, v_name])?)
    }
}

/// The bare master and slave bodies (no terminations).
pub fn bare_bodies(robots: &MasterSlave) -> Result<(Body, Body)> {
    robots.validate("robots")?;
    Ok((
        Body {
            m: robots.m_m,
            b: robots.b_m,
            k: 0.0,
        },
        Body {
            m: robots.m_s,
            b: robots.b_s,
            k: 0.0,
        },
    ))
}

/// Master and slave bodies with the operator's arm merged into the master and the environment
/// into the slave (see the [module documentation](self)).
pub fn terminated_bodies(
    robots: &MasterSlave,
    human: &HumanImpedance,
    env: &Environment,
) -> Result<(Body, Body)> {
    human.validate("human")?;
    env.validate("environment")?;
    let (m, s) = bare_bodies(robots)?;
    Ok((
        Body {
            m: m.m + human.m_h,
            b: m.b + human.b_h,
            k: human.k_h,
        },
        Body {
            m: s.m,
            b: s.b + env.b_e,
            k: env.k_e,
        },
    ))
}

/// A static gain block `out = Σ kᵢ inᵢ`.
pub(crate) fn gain_block(inputs: &[(&str, f64)], out: &str, domain: TimeDomain) -> Result<Ss> {
    let d = Mat::from_fn(1, inputs.len(), |_, j| inputs[j].1);
    let names: Vec<&str> = inputs.iter().map(|(n, _)| *n).collect();
    Ok(Ss::gain(d, domain)?
        .with_input_names(&names)?
        .with_output_names(&[out])?)
}

/// The slave's continuous PD towards the master's delayed position,
/// `u_s = C_s (n_p x_m(t − τ) − x_s)` with `C_s = k_v + k_p/s` in velocity form.
fn slave_pd(kp: f64, kv: f64, np: f64) -> Result<Ss> {
    gain_block(
        &[
            ("x_m_d", np * kp),
            ("v_h_d", np * kv),
            ("x_s", -kp),
            ("v_s", -kv),
        ],
        "u_s",
        TimeDomain::Continuous,
    )
}

fn check_tau(tau: f64) -> Result<()> {
    crate::error::non_negative("channel.tau", tau)
}

/// The continuous PEB diagram over the given bodies (inputs `f_h` into the master, `f_e` out
/// of the slave; signals `x_m`, `v_h`, `x_s`, `v_s`, controller forces `u_m`, `u_s`).
fn peb_diagram(master: Body, slave: Body, g: &PebGains, tau: f64) -> Result<DelayInterconnect> {
    g.validate("gains")?;
    check_tau(tau)?;
    let c = TimeDomain::Continuous;
    let np = g.n_p;
    let mut ic = DelayInterconnect::new();
    ic.add(&master.to_ss(&[("f_h", 1.0), ("u_m", 1.0)], "x_m", "v_h")?)
        .add(&slave.to_ss(&[("u_s", 1.0), ("f_e", -1.0)], "x_s", "v_s")?)
        .add(&gain_block(
            &[
                ("x_m", -np * g.kp_m),
                ("v_h", -np * g.kv_m),
                ("x_s_d", g.kp_m),
                ("v_s_d", g.kv_m),
            ],
            "u_m",
            c,
        )?)
        .add(&slave_pd(g.kp_s, g.kv_s, np)?)
        .delay("x_m", "x_m_d", tau)?
        .delay("v_h", "v_h_d", tau)?
        .delay("x_s", "x_s_d", tau)?
        .delay("v_s", "v_s_d", tau)?;
    Ok(ic)
}

/// Outputs of the continuous diagrams.
const OUTPUTS: [&str; 6] = ["v_h", "v_s", "x_m", "x_s", "u_m", "u_s"];

/// The continuous PEB teleoperator as an admittance-causal two-port (inputs `f_h`, `f_e`;
/// outputs `v_h`, `v_s`, `x_m`, `x_s`, `u_m`, `u_s`) with one-way delay `tau` (s) on the
/// positions and velocities exchanged (seed 002 Fig. 1; see the [module documentation](self)).
///
/// Errors: invalid parameters (naming the key), a negative delay.
pub fn peb_two_port(robots: &MasterSlave, gains: &PebGains, tau: f64) -> Result<TwoPort> {
    let (m, s) = bare_bodies(robots)?;
    let sys = peb_diagram(m, s, gains, tau)?.build(&["f_h", "f_e"], &OUTPUTS)?;
    TwoPort::new(sys)
}

/// Adds the exogenous inputs of a terminated loop: `f_h = f̃_h` (the arm's impedance is merged
/// into the master) and `f_e = −f̃_e` (the environment's impedance is merged into the slave).
fn add_exogenous(ic: &mut DelayInterconnect) -> Result<()> {
    ic.connect("f_h_star", "f_h").sum("f_e", &["-f_e_star"])?;
    Ok(())
}

/// The continuous PEB loop terminated by the operator's arm and the environment, from the
/// exogenous forces `f_h_star` (`f̃_h`, the operator's active force) and `f_e_star` (`f̃_e`, an
/// active force of the environment on the slave) to `v_h`, `v_s`, `x_m`, `x_s`, `u_m`, `u_s`.
/// Its poles (with `τ = 0`: `DelaySs::pade(0)`) are the closed-loop poles; with `k_h = k_e = 0`
/// it has a neutral mode at `s = 0` (both robots drifting together).
pub fn peb_closed_loop(
    robots: &MasterSlave,
    gains: &PebGains,
    tau: f64,
    human: &HumanImpedance,
    env: &Environment,
) -> Result<teleop_lti::DelaySs> {
    let (m, s) = terminated_bodies(robots, human, env)?;
    let mut ic = peb_diagram(m, s, gains, tau)?;
    add_exogenous(&mut ic)?;
    Ok(ic.build(&["f_h_star", "f_e_star"], &OUTPUTS)?)
}

/// Gains of direct force reflection: slave PD position control towards `n_p x_m`, master driven
/// by the scaled environment force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DfrGains {
    /// Slave proportional gain kp_s, N/m.
    pub kp_s: f64,
    /// Slave derivative gain kv_s, N·s/m.
    pub kv_s: f64,
    /// Force-scaling gain k_f (master force per environment force), dimensionless.
    pub k_f: f64,
    /// Position ratio n_p, dimensionless.
    pub n_p: f64,
}

impl DfrGains {
    /// Check kp_s, kv_s, k_f >= 0 and n_p > 0; `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        crate::error::non_negative(&format!("{prefix}.kp_s"), self.kp_s)?;
        crate::error::non_negative(&format!("{prefix}.kv_s"), self.kv_s)?;
        crate::error::non_negative(&format!("{prefix}.k_f"), self.k_f)?;
        crate::error::positive(&format!("{prefix}.n_p"), self.n_p)
    }
}

/// The direct-force-reflection teleoperator as an admittance-causal two-port (inputs `f_h`,
/// `f_e`; outputs `v_h`, `v_s`, `x_m`, `x_s`, `u_m`, `u_s`): `Z_m v_h = f_h − k_f f_e(t − τ)`,
/// `Z_s v_s = C_s(n_p v_h(t − τ) − v_s) − f_e` with `C_s = kv_s + kp_s/s`.
pub fn dfr_two_port(robots: &MasterSlave, gains: &DfrGains, tau: f64) -> Result<TwoPort> {
    gains.validate("gains")?;
    check_tau(tau)?;
    let (master, slave) = bare_bodies(robots)?;
    let c = TimeDomain::Continuous;
    let np = gains.n_p;
    let mut ic = DelayInterconnect::new();
    ic.add(&master.to_ss(&[("f_h", 1.0), ("u_m", 1.0)], "x_m", "v_h")?)
        .add(&slave.to_ss(&[("u_s", 1.0), ("f_e", -1.0)], "x_s", "v_s")?)
        .add(&gain_block(&[("f_e_d", -gains.k_f)], "u_m", c)?)
        .add(&slave_pd(gains.kp_s, gains.kv_s, np)?)
        .delay("x_m", "x_m_d", tau)?
        .delay("v_h", "v_h_d", tau)?
        .delay("f_e", "f_e_d", tau)?;
    TwoPort::new(ic.build(&["f_h", "f_e"], &OUTPUTS)?)
}

/// The backward-difference PD of seed 002 eq. (8), `C(z) = k_v (z − 1)/(T z) + k_p
/// = ((k_p T + k_v) z − k_v)/(T z)`, times `sign`.
pub fn backward_pd(kp: f64, kv: f64, dt: f64, sign: f64) -> Result<Tf> {
    Ok(Tf::discrete(
        &[sign * (kp * dt + kv), -sign * kv],
        &[dt, 0.0],
        dt,
    )?)
}

/// The ZOH-discretised bodies and the sampled position error `e = n_p x_m − x_s` of the sampled
/// PEB diagram (seed 002 Fig. 2), with the controller forces `u_m`, `u_s` as open inputs.
fn sampled_plant(master: Body, slave: Body, n_p: f64, dt: f64) -> Result<Interconnect> {
    crate::error::positive("sampling.dt", dt)?;
    crate::error::positive("gains.n_p", n_p)?;
    let zoh = Discretization::Zoh;
    let d = TimeDomain::sampled(dt)?;
    let mut ic = Interconnect::new();
    ic.add(
        &master
            .to_ss(&[("f_h", 1.0), ("u_m", 1.0)], "x_m", "v_h")?
            .c2d(dt, zoh)?,
    )
    .add(
        &slave
            .to_ss(&[("u_s", 1.0), ("f_e", -1.0)], "x_s", "v_s")?
            .c2d(dt, zoh)?,
    )
    .add(&gain_block(&[("x_m", n_p), ("x_s", -1.0)], "e", d)?);
    Ok(ic)
}

/// The shift register `out[k] = in[k − lag]` (`lag ≥ 1` states `{out}{i}`, `i = 1 … lag`, the
/// `i`-th holding `in[k − i]`), period `dt` s.
fn shift_register(lag: usize, dt: f64, input: &str, output: &str) -> Result<Ss> {
    let d = TimeDomain::sampled(dt)?;
    let a = Mat::from_fn(lag, lag, |i, j| if i == j + 1 { 1.0 } else { 0.0 });
    let b = Mat::from_fn(lag, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
    let c = Mat::from_fn(1, lag, |_, j| if j + 1 == lag { 1.0 } else { 0.0 });
    let names: Vec<String> = (1..=lag).map(|i| format!("{output}{i}")).collect();
    Ok(Ss::new(a, b, c, Mat::zeros(1, 1), d)?
        .with_input_names(&[input])?
        .with_output_names(&[output])?
        .with_state_names(&names)?)
}

/// The sampled PEB diagram with its two controllers `u_m = −C_m(z) e_m`, `u_s = C_s(z) e_s`
/// and a channel delay of `lag` periods each way (see the [module documentation](self)); at
/// `lag = 0` both controllers act on `e`.
fn sampled_peb(
    master: Body,
    slave: Body,
    g: &PebGains,
    dt: f64,
    lag: usize,
) -> Result<Interconnect> {
    g.validate("gains")?;
    let mut ic = sampled_plant(master, slave, g.n_p, dt)?;
    let (e_m, e_s) = if lag == 0 {
        ("e", "e")
    } else {
        let d = TimeDomain::sampled(dt)?;
        ic.add(&shift_register(lag, dt, "x_m", "x_m_d")?)
            .add(&shift_register(lag, dt, "x_s", "x_s_d")?)
            .add(&gain_block(&[("x_m", g.n_p), ("x_s_d", -1.0)], "e_m", d)?)
            .add(&gain_block(&[("x_m_d", g.n_p), ("x_s", -1.0)], "e_s", d)?);
        ("e_m", "e_s")
    };
    let cm = backward_pd(g.kp_m, g.kv_m, dt, -1.0)?.to_ss()?;
    let cs = backward_pd(g.kp_s, g.kv_s, dt, 1.0)?.to_ss()?;
    ic.add(
        &cm.with_input_names(&[e_m])?
            .with_output_names(&["u_m"])?
            .with_state_names(&["e_prev_m"])?,
    )
    .add(
        &cs.with_input_names(&[e_s])?
            .with_output_names(&["u_s"])?
            .with_state_names(&["e_prev_s"])?,
    );
    Ok(ic)
}

/// Outputs of the sampled diagrams.
const SAMPLED_OUTPUTS: [&str; 7] = ["v_h", "v_s", "x_m", "x_s", "e", "u_m", "u_s"];

/// The sampled PEB loop terminated by the operator's arm and the environment (period `dt` s),
/// exact at the sampling instants: a discrete system from the held exogenous forces
/// `f_h_star`, `f_e_star` to the sampled `v_h`, `v_s`, `x_m`, `x_s`, `e`, `u_m`, `u_s`, with
/// states `x_m, v_h, x_s, v_s` and the controllers' memories `e_prev_m`, `e_prev_s`.
pub fn sampled_peb_closed_loop(
    robots: &MasterSlave,
    gains: &PebGains,
    dt: f64,
    human: &HumanImpedance,
    env: &Environment,
) -> Result<Ss> {
    sampled_peb_closed_loop_delayed(robots, gains, dt, 0, human, env)
}

/// [`sampled_peb_closed_loop`] with a one-way channel delay of `lag` whole periods in each
/// direction (`τ = lag · dt`), exact: `2 lag` more states, the delay lines (see the
/// [module documentation](self#sampled-peb-with-a-channel-delay)). `lag = 0` is
/// [`sampled_peb_closed_loop`].
pub fn sampled_peb_closed_loop_delayed(
    robots: &MasterSlave,
    gains: &PebGains,
    dt: f64,
    lag: usize,
    human: &HumanImpedance,
    env: &Environment,
) -> Result<Ss> {
    let (m, s) = terminated_bodies(robots, human, env)?;
    let mut ic = sampled_peb(m, s, gains, dt, lag)?;
    ic.connect("f_h_star", "f_h").sum("f_e", &["-f_e_star"])?;
    Ok(ic.build(&["f_h_star", "f_e_star"], &SAMPLED_OUTPUTS)?)
}

/// The sampled PEB teleoperator as a discrete admittance two-port (period `dt` s): the port
/// forces `f_h`, `f_e` held over each period, the velocities `v_h`, `v_s` sampled. Its
/// response at `e^{jωT}` is the hybrid matrix of the sampled teleoperator for piecewise-constant
/// port forces — a discrete-time equivalent, meaningful below the Nyquist frequency `π/T`; the
/// continuous-time port behaviour between samples is not represented.
pub fn sampled_peb_two_port(robots: &MasterSlave, gains: &PebGains, dt: f64) -> Result<TwoPort> {
    sampled_peb_two_port_delayed(robots, gains, dt, 0)
}

/// [`sampled_peb_two_port`] with a one-way channel delay of `lag` whole periods in each
/// direction (exact, `z^{−lag}` on the positions exchanged).
pub fn sampled_peb_two_port_delayed(
    robots: &MasterSlave,
    gains: &PebGains,
    dt: f64,
    lag: usize,
) -> Result<TwoPort> {
    let (m, s) = bare_bodies(robots)?;
    let sys = sampled_peb(m, s, gains, dt, lag)?.build(&["f_h", "f_e"], &SAMPLED_OUTPUTS)?;
    TwoPort::new(sys)
}

/// The open sampled loop of PEB with equal master and slave controllers: from the controller
/// output `c` (applied as `u_m = −c`, `u_s = c`) to the sampled error `e`, with the
/// terminations merged. With `C(z)` the common controller the loop closes as `c = C(z) e`,
/// and the closed-loop characteristic equation is `1 − C(z) P(z) = 0`, `P = e/c`.
pub fn sampled_peb_loop(
    robots: &MasterSlave,
    n_p: f64,
    dt: f64,
    human: &HumanImpedance,
    env: &Environment,
) -> Result<Ss> {
    let (m, s) = terminated_bodies(robots, human, env)?;
    let mut ic = sampled_plant(m, s, n_p, dt)?;
    ic.sum("u_m", &["-c"])?.sum("u_s", &["+c"])?;
    ic.sum("f_h", &["+f_h_star"])?.sum("f_e", &["-f_e_star"])?;
    let sys = ic.build(&["c", "f_h_star", "f_e_star"], &["e"])?;
    Ok(sys.select(&[0], &[0])?)
}
