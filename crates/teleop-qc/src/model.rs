//! The generalised plant of seed 003 (Figs 1, 3, 4) for one sensory configuration and one pair
//! of gear ratios, built as a named-signal diagram with [`teleop_lti::Interconnect`].
//!
//! # The diagram
//!
//! Each manipulator (seed 003 eqs. (1)–(2), Fig. 3) is a nominal model `P̂` from force to
//! position with an optional multiplicative uncertainty `W_p Δ_p`. Its actuator works through a
//! gear of ratio `N`: the actuator force `u` reaches the end point as `N u`. Fig. 3 is not in
//! the paper's text, so where the other elements sit is a choice per [`Manipulator`]:
//!
//! * friction `d₁ = W_d1 d̂₁` behind the gear (`N (u + d₁)` at the end point) or at the end
//!   point (`N u + d₁`) — [`Manipulator::friction_at_actuator`];
//! * the encoder behind the gear, reading `N x + d₂` (end-point resolution `d₂/N`), or at the
//!   end point, `x + d₂` — [`Manipulator::sensor_at_actuator`];
//! * the uncertainty on the actuator's force, `f_a (1 + W_p Δ_p)` with `f_a` the drive's force
//!   at the end point, or on the net force into the mechanism, `P̂ (1 + W_p Δ_p)(f_a + τ)` —
//!   [`Manipulator::uncertainty_at_actuator`];
//! * the mechanism `P̂` at every gear ratio, or `P̂/N²` when `P̂` is the unit-gear model of a
//!   mechanism whose inertia and damping sit on the motor (`J θ̈ + b θ̇ = u + τ/N`, `x = θ/N`) —
//!   [`Manipulator::reflected_inertia`].
//!
//! A larger `N` gives more end-point force per unit of penalised actuator effort and (encoder
//! behind the gear) a finer end-point resolution, but (friction behind the gear) more friction
//! and (reflected inertia) a heavier device at the end point — the trade-offs of seed 003
//! §IV-C.
//!
//! The human (eq. (4), Fig. 4) pushes the master with `τ_h = τ_ha + τ_hp`, the active force
//! `τ_ha = W_τh τ̂_ha` (eq. (6)) and the passive reaction `τ_hp = −Z_h x_m` with
//! `Z_h = Ẑ_h (1 + W_zh Δ_zh)`; the environment (eq. (5)) reacts with `τ_e = Z_e x_s`. As an LFT
//! (eq. (15)): `z_zh = W̃_zh Ẑ_h x_m`, `τ_h = τ_ha − Ẑ_h x_m − w_zh`,
//! `z_ze = W̃_ze Ẑ_e x_s`, `τ_e = Ẑ_e x_s + w_ze`, with `w = Δ z` and the sizes `β_zh`, `β_ze`
//! applied by [`QcPlant::scaled`]. Master and slave then obey
//!
//! ```text
//!   x_m = P_m (N_m (u_m + d₁) + τ_h),        x_s = P_s (N_s (u_s + d₃) − τ_e),
//!   y_m = N_m x_m + d₂,   y_s = N_s x_s + d₄,   y_τh = τ_h + d_τh,   y_τe = τ_e + d_τe
//! ```
//!
//! with everything behind the gear, no uncertainty and `P_m = P̂_m` (or `P̂_m/N_m²`).
//!
//! Impedances map position to force and may be improper (`Ẑ_h = 1.51 (0.05e-3 s² + 0.0219 s + 1)`
//! in Table III): the manipulator blocks therefore output position, velocity and acceleration
//! (`s x`, `s² x`, exact for a `P̂` of relative degree ≥ 2) and an impedance is its polynomial part
//! applied to those plus a strictly proper remainder, so every block is proper; the algebraic loop
//! through the human's mass is resolved by the interconnection.
//!
//! The performance outputs (eq. (8)) are `e = [W₁ e_f, W₂ e_p, W₃ u_m, W₄ u_s]` with the force
//! error `e_f = τ_h − τ_e` (the second form of §II-C; [`ForceError::Actuator`] gives the first,
//! `N_m u_m − τ_e`, the actuator force at the end point) and the position error
//! `e_p = x_m − x_s` (eq. (7), rigid master). `W₁ = β₁ W̃₁`, `W₂ = β₂ W̃₂`.
//!
//! The generalised plant (Fig. 1) has the exogenous inputs
//! `w = [w_zh, w_ze, (w_pm, w_ps), τ̂_ha, d̂₁, d̂₂, d̂₃, d̂₄, (d̂_τh), (d̂_τe)]`, the control inputs
//! `u = [u_m, u_s]`, the outputs `z = [z_zh, z_ze, (z_pm, z_ps), W₁e_f, W₂e_p, W₃u_m, W₄u_s]` and
//! the measurements `y = [y_m, y_s, (y_τh), (y_τe)]`: the force sensors present depend on the
//! sensory configuration [`Config`] (§IV-A). A force sensor's noise input exists only with the
//! sensor. The μ block structure ([`QcPlant::blocks`]) is one complex scalar per uncertainty and
//! a full complex performance block `Δ_f` from `e` to the disturbances (§III-A, eq. (10)).

use crate::error::{invalid, Result};
use serde::{Deserialize, Serialize};
use std::fmt;
use teleop_lti::{Interconnect, Mat, Poly, Ss, Tf, TimeDomain};
use teleop_robust::{Block, BlockStructure, GenPlant};

/// Which force sensors the controller reads (seed 003 §IV-A). Position sensors are always read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Config {
    /// A force sensor at the slave only.
    FSlave,
    /// Force sensors at master and slave.
    FBoth,
    /// No force sensor.
    FNone,
    /// A force sensor at the master only.
    FMaster,
}

impl Config {
    /// The four configurations in the paper's order (Figs 6–9: FSLAVE, FBOTH, FNONE, FMASTER).
    pub const ALL: [Config; 4] = [
        Config::FSlave,
        Config::FBoth,
        Config::FNone,
        Config::FMaster,
    ];

    /// Whether the master's force sensor (`y_τh`) is read.
    pub fn master_force(self) -> bool {
        matches!(self, Config::FBoth | Config::FMaster)
    }

    /// Whether the slave's force sensor (`y_τe`) is read.
    pub fn slave_force(self) -> bool {
        matches!(self, Config::FBoth | Config::FSlave)
    }

    /// The paper's name (`"FSLAVE"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Config::FSlave => "FSLAVE",
            Config::FBoth => "FBOTH",
            Config::FNone => "FNONE",
            Config::FMaster => "FMASTER",
        }
    }

    /// The configuration of a name, case-insensitive.
    pub fn parse(name: &str) -> Option<Config> {
        Config::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(name.trim()))
    }
}

impl fmt::Display for Config {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which force error `e_f` the first performance output weighs (seed 003 §II-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ForceError {
    /// `e_f2 = τ_h − τ_e`: the human feels the environment force (the paper's eq. (12)).
    #[default]
    Human,
    /// `e_f1 = N_m u_m − τ_e`: the master's actuator force at the end point tracks `τ_e`.
    Actuator,
}

/// One manipulator (master or slave) of seed 003 Fig. 3 with its weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Manipulator {
    /// Nominal `P̂` from end-point force (N) to end-point position at gear ratio 1; strictly
    /// proper with relative degree ≥ 2 (a mechanism with mass).
    pub plant: Tf,
    /// Input-multiplicative uncertainty weight `W_p` of eqs. (1)–(2); `None` for none.
    pub uncertainty: Option<Tf>,
    /// Friction weight `W_d1` (master) or `W_d3` (slave), force at the actuator (N).
    pub friction: Tf,
    /// Position-sensor noise weight `W_d2` / `W_d4` (actuator-side position units).
    pub position_noise: Tf,
    /// Force-sensor noise weight `W_dτh` / `W_dτe` (N); used only when the sensor is read.
    pub force_noise: Tf,
    /// Control-effort weight `W₃` / `W₄` on the actuator force (1/N).
    pub control_weight: Tf,
    /// Where the position sensor is: behind the gear at the actuator (`true`, an encoder on the
    /// motor: reads `N x`, so its noise is `d/N` at the end point) or at the end point
    /// (`false`: reads `x`, noise `d` whatever the gear).
    pub sensor_at_actuator: bool,
    /// Where the friction acts: at the actuator (`true`: `d₁` adds to `u` before the gear and
    /// reaches the end point as `N d₁`) or at the end point (`false`: `d₁` whatever the gear).
    pub friction_at_actuator: bool,
    /// Where the multiplicative uncertainty `W_p Δ_p` of eqs. (1)–(2) acts: on the actuator's
    /// force at the end point, `N (u + d₁)(1 + W_p Δ_p)` (`true`), or on the net force into the
    /// mechanism, `P̂ (1 + W_p Δ_p)(N (u + d₁) + τ)` (`false`, eq. (1) read literally with `τ`
    /// the human's or the environment's force).
    pub uncertainty_at_actuator: bool,
    /// How the gear changes the mechanism: `false` — `P̂` is the end-point model at every gear
    /// ratio; `true` — `P̂` is the model at `N = 1` of a mechanism whose inertia and damping sit
    /// on the motor side, so at the end point it is `P̂ / N²` (the motor's inertia reflected
    /// through the gear: `J θ̈ + b θ̇ = u + τ/N`, `x = θ/N`).
    pub reflected_inertia: bool,
}

/// A human or environment impedance (position to force) with its uncertainty, eqs. (4)–(5).
#[derive(Debug, Clone, PartialEq)]
pub struct Impedance {
    /// Nominal `Ẑ` (force per position); at most two more zeros than poles.
    pub nominal: Tf,
    /// Unit-size uncertainty shape `W̃` (the size β is a TDPO parameter).
    pub uncertainty: Tf,
}

/// A bilateral teleoperation system for the QC framework: devices, terminations and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct QcSystem {
    /// The master device.
    pub master: Manipulator,
    /// The slave manipulator.
    pub slave: Manipulator,
    /// The human operator's impedance `Z_h`.
    pub human: Impedance,
    /// The environment's impedance `Z_e`.
    pub environment: Impedance,
    /// `W_τh`: shape of the human's active force `τ_ha = W_τh τ̂_ha` (eq. (6)).
    pub human_force: Tf,
    /// `W̃₁`: unit-size force-error weight (`W₁ = β₁ W̃₁`).
    pub force_weight: Tf,
    /// `W̃₂`: unit-size position-error weight (`W₂ = β₂ W̃₂`).
    pub position_weight: Tf,
    /// Which force error is weighted.
    pub force_error: ForceError,
}

/// Gear ratios `(N_m, N_s)` of master and slave actuators.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gears {
    /// Master gear ratio `N_m` (> 0).
    pub nm: f64,
    /// Slave gear ratio `N_s` (> 0).
    pub ns: f64,
}

/// The four TDPO scalings `β₁, β₂, β_zh, β_ze` (seed 003 eqs. (12)–(15)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Betas {
    /// Force-tracking weight size: the force error is bounded by `1/β₁`.
    pub b1: f64,
    /// Position-tracking weight size: the position error is bounded by `1/β₂`.
    pub b2: f64,
    /// Size of the human-impedance uncertainty.
    pub bzh: f64,
    /// Size of the environment-impedance uncertainty.
    pub bze: f64,
}

/// The generalised plant of one configuration and gear pair at unit β, with what is needed to
/// scale it by the TDPO and to analyse its closed loops.
#[derive(Debug, Clone)]
pub struct QcPlant {
    plant: GenPlant,
    blocks: BlockStructure,
    config: Config,
    gears: Gears,
    /// Rows of z scaled by β₁, β₂, β_zh, β_ze.
    rows: [usize; 4],
}

impl QcPlant {
    /// The plant at `β = 1` (all four): inputs `[w; u]`, outputs `[z; y]` (module docs).
    pub fn unit(&self) -> &GenPlant {
        &self.plant
    }

    /// The μ block structure of the closed loop `F_l(P, K)`: complex scalars for the
    /// uncertainties, then the full performance block.
    pub fn blocks(&self) -> &BlockStructure {
        &self.blocks
    }

    /// The sensory configuration.
    pub fn config(&self) -> Config {
        self.config
    }

    /// The gear ratios.
    pub fn gears(&self) -> Gears {
        self.gears
    }

    /// The plant `T(β₁, β₂, β_zh, β_ze)` of §III: the rows `W₁e_f`, `W₂e_p`, `z_zh`, `z_ze` of
    /// `C` and `D` multiplied by `β₁`, `β₂`, `β_zh`, `β_ze`.
    ///
    /// Errors: [`crate::QcError::Invalid`] for a negative or non-finite β.
    pub fn scaled(&self, b: &Betas) -> Result<GenPlant> {
        let vals = [b.b1, b.b2, b.bzh, b.bze];
        for (v, name) in vals.iter().zip(["beta1", "beta2", "beta_zh", "beta_ze"]) {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(invalid(
                    name,
                    format!(
                        "must be finite and >= 0, got {}",
                        teleop_lti::error::compact(*v)
                    ),
                ));
            }
        }
        let sys = self.plant.system();
        let mut c = sys.c().clone();
        let mut d = sys.d().clone();
        for (&r, &k) in self.rows.iter().zip(vals.iter()) {
            for j in 0..c.ncols() {
                c[(r, j)] *= k;
            }
            for j in 0..d.ncols() {
                d[(r, j)] *= k;
            }
        }
        let scaled = Ss::new(sys.a().clone(), sys.b().clone(), c, d, sys.domain())?
            .with_input_names(sys.input_names())?
            .with_output_names(sys.output_names())?
            .with_state_names(sys.state_names())?;
        Ok(GenPlant::new(scaled, self.plant.ny(), self.plant.nu())?)
    }
}

/// `tf` as a named block; an improper `tf` is bad input naming `field`.
fn block(tf: &Tf, u: &str, y: &str, field: &str) -> Result<Ss> {
    if !tf.is_proper() {
        return Err(invalid(
            field,
            format!(
                "must be proper (numerator degree {} > denominator degree {})",
                tf.num().degree(),
                tf.den().degree()
            ),
        ));
    }
    Ok(tf
        .to_ss()?
        .with_input_names(&[u])?
        .with_output_names(&[y])?)
}

fn gain(k: f64, u: &str, y: &str) -> Result<Ss> {
    Ok(
        Ss::gain(Mat::from_fn(1, 1, |_, _| k), TimeDomain::Continuous)?
            .with_input_names(&[u])?
            .with_output_names(&[y])?,
    )
}

/// A manipulator `P̂` (relative degree ≥ 2) with outputs `[x, s x, s² x]`: from its realisation
/// `(A, B, C, 0)` with `C B = 0`, `s x = C A ξ` and `s² x = C A² ξ + C A B F`.
fn manipulator_block(p: &Tf, input: &str, outs: [&str; 3], field: &str) -> Result<Ss> {
    if p.num().is_zero() || p.den().degree() < p.num().degree() + 2 {
        return Err(invalid(
            field,
            format!(
                "must be strictly proper with at least two more poles than zeros (a mechanism \
                 with mass), got numerator degree {} and denominator degree {}",
                p.num().degree(),
                p.den().degree()
            ),
        ));
    }
    let ss = p.to_ss()?;
    let (a, b, c) = (ss.a(), ss.b(), ss.c());
    let ca = c * a;
    let ca2 = &ca * a;
    let cab = (&ca * b)[(0, 0)];
    let n = ss.nstates();
    let cc = Mat::from_fn(3, n, |i, j| match i {
        0 => c[(0, j)],
        1 => ca[(0, j)],
        _ => ca2[(0, j)],
    });
    let dd = Mat::from_fn(3, 1, |i, _| if i == 2 { cab } else { 0.0 });
    Ok(
        Ss::new(a.clone(), b.clone(), cc, dd, TimeDomain::Continuous)?
            .with_input_names(&[input])?
            .with_output_names(&outs)?
            .with_state_names(
                &(0..n)
                    .map(|i| format!("{}{i}", outs[0]))
                    .collect::<Vec<_>>(),
            )?,
    )
}

/// Polynomial division `n = q d + r` (coefficients highest power first); `q` is returned lowest
/// power first (`q₀, q₁, q₂`), `r` highest first with `deg r < deg d`.
fn divide(n: &Poly, d: &Poly) -> (Vec<f64>, Vec<f64>) {
    let dc = d.coeffs();
    let mut r: Vec<f64> = n.coeffs().to_vec();
    let dd = dc.len() - 1;
    if r.len() <= dd {
        return (vec![], r);
    }
    let nq = r.len() - dd;
    let mut q = vec![0.0; nq];
    for i in 0..nq {
        let k = r[i] / dc[0];
        q[i] = k;
        for (j, &dj) in dc.iter().enumerate() {
            r[i + j] -= k * dj;
        }
    }
    q.reverse();
    (q, r[nq..].to_vec())
}

/// An impedance `Z = n/d` (deg n ≤ deg d + 2) as a proper block from `[x, s x, s² x]` to force:
/// its polynomial part on the derivatives and its strictly proper remainder on `x`.
fn impedance_block(z: &Tf, ins: [&str; 3], out: &str, field: &str) -> Result<Ss> {
    if z.num().degree() > z.den().degree() + 2 {
        return Err(invalid(
            field,
            format!(
                "may have at most two more zeros than poles (mass, damping, stiffness), got \
                 numerator degree {} and denominator degree {}",
                z.num().degree(),
                z.den().degree()
            ),
        ));
    }
    let (q, r) = divide(z.num(), z.den());
    let mut dq = [0.0; 3];
    for (i, v) in q.iter().enumerate() {
        dq[i] = *v;
    }
    let rem = Tf::new(
        Poly::new(if r.is_empty() { vec![0.0] } else { r })?,
        z.den().clone(),
        TimeDomain::Continuous,
    )?
    .to_ss()?;
    let n = rem.nstates();
    let b = Mat::from_fn(n, 3, |i, j| if j == 0 { rem.b()[(i, 0)] } else { 0.0 });
    let d = Mat::from_fn(1, 3, |_, j| {
        dq[j] + if j == 0 { rem.d()[(0, 0)] } else { 0.0 }
    });
    Ok(Ss::new(
        rem.a().clone(),
        b,
        rem.c().clone(),
        d,
        TimeDomain::Continuous,
    )?
    .with_input_names(&ins)?
    .with_output_names(&[out])?
    .with_state_names(&(0..n).map(|i| format!("{out}{i}")).collect::<Vec<_>>())?)
}

/// The signal names of one manipulator in the diagram.
struct SideNames {
    key: &'static str,
    u: &'static str,
    d_hat: &'static str,
    d: &'static str,
    act: &'static str,
    cmd: &'static str,
    f_act: &'static str,
    f: &'static str,
    f_in: &'static str,
    ext: &'static str,
    x: [&'static str; 3],
    q: &'static str,
    n_hat: &'static str,
    n: &'static str,
    y: &'static str,
    w_p: &'static str,
    z_p: &'static str,
}

const MASTER: SideNames = SideNames {
    key: "master",
    u: "u_m",
    d_hat: "d1_hat",
    d: "d1",
    act: "um_act",
    cmd: "fm_cmd",
    f_act: "fm_act",
    f: "fm",
    f_in: "fm_in",
    ext: "+tau_h",
    x: ["xm", "vm", "am"],
    q: "qm",
    n_hat: "d2_hat",
    n: "d2",
    y: "y_m",
    w_p: "w_pm",
    z_p: "z_pm",
};

const SLAVE: SideNames = SideNames {
    key: "slave",
    u: "u_s",
    d_hat: "d3_hat",
    d: "d3",
    act: "us_act",
    cmd: "fs_cmd",
    f_act: "fs_act",
    f: "fs",
    f_in: "fs_in",
    ext: "-tau_e",
    x: ["xs", "vs", "as"],
    q: "qs",
    n_hat: "d4_hat",
    n: "d4",
    y: "y_s",
    w_p: "w_ps",
    z_p: "z_ps",
};

/// One manipulator of Fig. 3 with gear ratio `n`: the commanded end-point force `N u`
/// (`cmd`), the actuator's force with friction `f_act` (`N (u + d)` or `N u + d`), the
/// uncertainty (on `f_act` or on the net force), the mechanism `P̂` or `P̂/N²` from the net force
/// `f_act + ext` to `[x, s x, s² x]`, and the encoder `y = N x + d₂` or `x + d₂`.
fn add_manipulator(ic: &mut Interconnect, m: &Manipulator, n: f64, k: &SideNames) -> Result<()> {
    let field = |f: &str| format!("{}.{f}", k.key);
    ic.add(&block(&m.friction, k.d_hat, k.d, &field("friction"))?)
        .add(&gain(n, k.u, k.cmd)?);
    if m.friction_at_actuator {
        ic.sum(k.act, &[&format!("+{}", k.u), &format!("+{}", k.d)])?
            .add(&gain(n, k.act, k.f_act)?);
    } else {
        ic.sum(k.f_act, &[&format!("+{}", k.cmd), &format!("+{}", k.d)])?;
    }
    let f_act = format!("+{}", k.f_act);
    let input = match (&m.uncertainty, m.uncertainty_at_actuator) {
        (None, _) => {
            ic.sum(k.f, &[&f_act, k.ext])?;
            k.f
        }
        (Some(wp), true) => {
            ic.add(&block(wp, k.f_act, k.z_p, &field("uncertainty"))?)
                .sum(k.f, &[&f_act, &format!("+{}", k.w_p), k.ext])?;
            k.f
        }
        (Some(wp), false) => {
            ic.sum(k.f, &[&f_act, k.ext])?
                .add(&block(wp, k.f, k.z_p, &field("uncertainty"))?)
                .sum(k.f_in, &[&format!("+{}", k.f), &format!("+{}", k.w_p)])?;
            k.f_in
        }
    };
    let plant = if m.reflected_inertia {
        let num: Vec<f64> = m.plant.num().coeffs().iter().map(|c| c / (n * n)).collect();
        Tf::new(
            Poly::new(num)?,
            m.plant.den().clone(),
            TimeDomain::Continuous,
        )?
    } else {
        m.plant.clone()
    };
    ic.add(&manipulator_block(&plant, input, k.x, &field("plant"))?)
        .add(&gain(
            if m.sensor_at_actuator { n } else { 1.0 },
            k.x[0],
            k.q,
        )?)
        .add(&block(
            &m.position_noise,
            k.n_hat,
            k.n,
            &field("position_noise"),
        )?)
        .sum(k.y, &[&format!("+{}", k.q), &format!("+{}", k.n)])?;
    Ok(())
}

impl QcSystem {
    /// The generalised plant for `config` at gear ratios `gears`, at unit β (module docs).
    ///
    /// Errors: [`crate::QcError::Invalid`] naming the field for an improper weight, a
    /// manipulator of relative degree < 2, an impedance with more than two excess zeros, or a
    /// gear ratio that is not positive; [`crate::QcError::Lti`] if the diagram is ill-posed.
    pub fn plant(&self, config: Config, gears: Gears) -> Result<QcPlant> {
        for (v, f) in [(gears.nm, "gears.nm"), (gears.ns, "gears.ns")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(
                    f,
                    format!(
                        "must be positive and finite, got {}",
                        teleop_lti::error::compact(v)
                    ),
                ));
            }
        }
        let (m, s) = (&self.master, &self.slave);
        let mut ic = Interconnect::new();
        // human (Fig. 4): τ_h = W_τh τ̂_ha − Ẑ_h x_m − w_zh
        ic.add(&block(
            &self.human_force,
            "tha_hat",
            "tau_ha",
            "human_force",
        )?)
        .add(&impedance_block(
            &self.human.nominal,
            ["xm", "vm", "am"],
            "fh",
            "human.nominal",
        )?)
        .add(&block(
            &self.human.uncertainty,
            "fh",
            "z_zh",
            "human.uncertainty",
        )?)
        .sum("tau_h", &["+tau_ha", "-fh", "-w_zh"])?;
        // environment: τ_e = Ẑ_e x_s + w_ze
        ic.add(&impedance_block(
            &self.environment.nominal,
            ["xs", "vs", "as"],
            "fe",
            "environment.nominal",
        )?)
        .add(&block(
            &self.environment.uncertainty,
            "fe",
            "z_ze",
            "environment.uncertainty",
        )?)
        .sum("tau_e", &["+fe", "+w_ze"])?;
        // the manipulators (Fig. 3)
        add_manipulator(&mut ic, m, gears.nm, &MASTER)?;
        add_manipulator(&mut ic, s, gears.ns, &SLAVE)?;
        // force sensors
        if config.master_force() {
            ic.add(&block(
                &m.force_noise,
                "dth_hat",
                "dth",
                "master.force_noise",
            )?)
            .sum("y_th", &["+tau_h", "+dth"])?;
        }
        if config.slave_force() {
            ic.add(&block(
                &s.force_noise,
                "dte_hat",
                "dte",
                "slave.force_noise",
            )?)
            .sum("y_te", &["+tau_e", "+dte"])?;
        }
        // performance outputs, eq. (8)
        match self.force_error {
            ForceError::Human => ic.sum("e_f", &["+tau_h", "-tau_e"])?,
            ForceError::Actuator => ic.sum("e_f", &["+fm_cmd", "-tau_e"])?,
        };
        ic.add(&block(&self.force_weight, "e_f", "z_f", "force_weight")?)
            .sum("e_p", &["+xm", "-xs"])?
            .add(&block(
                &self.position_weight,
                "e_p",
                "z_p",
                "position_weight",
            )?)
            .add(&block(
                &m.control_weight,
                "u_m",
                "z_um",
                "master.control_weight",
            )?)
            .add(&block(
                &s.control_weight,
                "u_s",
                "z_us",
                "slave.control_weight",
            )?);

        let mut w = vec!["w_zh", "w_ze"];
        let mut z = vec!["z_zh", "z_ze"];
        let mut blocks = vec![Block::complex(1), Block::complex(1)];
        if m.uncertainty.is_some() {
            w.push("w_pm");
            z.push("z_pm");
            blocks.push(Block::complex(1));
        }
        if s.uncertainty.is_some() {
            w.push("w_ps");
            z.push("z_ps");
            blocks.push(Block::complex(1));
        }
        let nunc = w.len();
        w.extend(["tha_hat", "d1_hat", "d2_hat", "d3_hat", "d4_hat"]);
        if config.master_force() {
            w.push("dth_hat");
        }
        if config.slave_force() {
            w.push("dte_hat");
        }
        z.extend(["z_f", "z_p", "z_um", "z_us"]);
        blocks.push(Block::full(w.len() - nunc, 4));
        let mut y = vec!["y_m", "y_s"];
        if config.master_force() {
            y.push("y_th");
        }
        if config.slave_force() {
            y.push("y_te");
        }
        let inputs: Vec<&str> = w.iter().copied().chain(["u_m", "u_s"]).collect();
        let outputs: Vec<&str> = z.iter().chain(y.iter()).copied().collect();
        let sys = ic.build(&inputs, &outputs)?;
        let plant = GenPlant::new(sys, y.len(), 2)?;
        Ok(QcPlant {
            plant,
            blocks: BlockStructure::new(blocks)?,
            config,
            gears,
            rows: [nunc, nunc + 1, 0, 1],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn division_splits_polynomial_and_remainder() {
        // (2 s³ + 3 s² + 4 s + 5) / (s + 1) = 2 s² + s + 3, remainder 2
        let n = Poly::new(vec![2.0, 3.0, 4.0, 5.0]).unwrap();
        let d = Poly::new(vec![1.0, 1.0]).unwrap();
        let (q, r) = divide(&n, &d);
        assert_eq!(q, vec![3.0, 1.0, 2.0]);
        assert_eq!(r, vec![2.0]);
        let (q, r) = divide(&Poly::new(vec![1.0]).unwrap(), &d);
        assert!(q.is_empty());
        assert_eq!(r, vec![1.0]);
    }

    #[test]
    fn config_names_round_trip() {
        for c in Config::ALL {
            assert_eq!(Config::parse(&c.name().to_lowercase()), Some(c));
        }
        assert_eq!(Config::parse("fboth "), Some(Config::FBoth));
        assert_eq!(Config::parse("both"), None);
        assert!(Config::FBoth.master_force() && Config::FBoth.slave_force());
        assert!(!Config::FNone.master_force() && !Config::FNone.slave_force());
        assert!(Config::FMaster.master_force() && !Config::FMaster.slave_force());
        assert!(!Config::FSlave.master_force() && Config::FSlave.slave_force());
    }
}
