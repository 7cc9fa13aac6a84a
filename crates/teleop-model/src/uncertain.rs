//! The scenario loops with their uncertain parameters pulled out as an upper LFT, and their
//! robust stability margins (seed 000 §III-D, Table IV).
//!
//! [`uncertain_loop`] builds the same terminated loop as
//! [`crate::analysis::scenario_closed_loop`] — same laws, same channels, exact delays — from
//! blocks in which every parameter multiplies one signal: a body `m ẍ = Σ f` is two
//! integrators, a division by the (total) mass and one gain per damping and stiffness term.
//! A parameter declared uncertain becomes the block of [`UncertainReal::gain_block`] (or
//! [`divide_block`] for a mass) with the extra input `w_<p>` and output `z_<p>`; the named-signal
//! [`DelayInterconnect`] then gives one [`DelaySs`] from `[w_…, exogenous inputs]` to
//! `[z_…, outputs]` whose w → z part is M(s) of the LFT `w = Δ z`, Δ = diag(δ_p).
//!
//! Blocks, with `p` for a parameter-gain block (seed 000 eqs (1)–(6), (37)–(40); seed 002
//! eq. (2) with the terminations of [`crate::peb`]):
//!
//! ```text
//!   operator:    ẋ_o = v_o, v̇_o = (f_h + f_o − b_o v_o)/m_o, ẋ_a = x_o* − x_o,
//!                f_o = −k_o1 x_o − k_o2 v_o + k_a x_a
//!   novice:      ẋ_ν = ẋ_ν(cmd), ẋ_n = v_n, v̇_n = (k_n (x_ν − x_n) + b_n (ẋ_ν − v_n))/m_n
//!   environment: f_n = −(k_e x_n + b_e v_n)
//!   master:      v̇_h = (f̃_h + u_m − (b_m + b_h) v_h − k_h x_m)/(m_m + m_h)
//!   slave (PEB): v̇_s = (u_s + f̃_e − (b_s + b_e) v_s − k_e x_s)/m_s
//!   slave (DFR): v̇_s = (u_s − f_e − b_s v_s)/m_s,  f_e = b_e v_s + k_e x_s − f̃_e
//! ```
//!
//! **Dynamic blocks** (`[uncertainty.dynamic.<name>]`, [`uncertain_loop_dynamic`]) are wired
//! between a transfer's nominal output ŷ and the signal the rest of the diagram reads, y, with
//! the weight W as a state-space block (see [`teleop_robust::dynamic::DynamicKind`]):
//! multiplicative `z = W ŷ, y = ŷ + w`; inverse-multiplicative `y = ŷ − w, z = W y`; additive
//! `z = W u, y = ŷ + w`. The transfers, seed 000 eqs (1)–(3) and seed 003 eqs (2), (5):
//!
//! ```text
//!   human novice:      ŷ = (x̂_n, v̂_n) of the body, y = (x_n, v_n): the same Δ on both
//!                      (Δ commutes with s), a repeated complex scalar Δ I₂; u = (x_ν, ẋ_ν)
//!   human environment: ŷ = Ẑ_e v_n = k_e x_n + b_e v_n, f_n = −y; u = v_n
//!   human operator:    ŷ = f_h + f_o, the force driving the body 1/(m_o s² + b_o s)
//!   robot environment: ŷ = Ẑ_e v_s = b_e v_s + k_e x_s on the slave; u = v_s
//!   robot slave:       ŷ = the net external force on the slave device 1/(m_s s² + b_s s)
//! ```
//!
//! [`scenario_robstab_dynamic`] computes the margin of [`teleop_robust::robstab_dynamic`] for
//! real parameters and dynamic blocks together, verified by rebuilding the scenario with the
//! perturbed values and each block closed by its realised all-pass Δ(s).
//!
//! [`scenario_robstab`] computes the margin of [`teleop_robust::robstab`] for a subset of the
//! declared parameters and verifies the destabilising values by *rebuilding the scenario* with
//! them ([`crate::uncertainty::set_value`] then `scenario_closed_loop`) and computing its
//! characteristic roots — an independent check of the LFT.

use crate::analysis::scenario_closed_loop;
use crate::error::{ModelError, Result};
use crate::human::law::{
    add_backward_channel, add_forward_channel, novice_law, operator_force_law,
};
use crate::human::model_mediated::local_model;
use crate::human::HumanArchitecture;
use crate::peb::gain_block;
use crate::scenario::{Scenario, SystemKind};
use crate::uncertainty::{nominal_value, set_value};
use teleop_lti::{DelayInterconnect, DelaySs, Mat, Ss, TimeDomain};
use teleop_robust::uncertain::divide_block;
use teleop_robust::{
    robstab_dynamic_with, AllPassDelta, DynamicKind, DynamicRobStab, UncertainDynamic,
};
use teleop_robust::{robstab_with, RobStab, RobStabOptions, UncertainReal};

/// Builder of a diagram in which parameters may be uncertain.
struct Builder<'a> {
    ic: DelayInterconnect,
    unc: &'a [UncertainReal],
    dynamic: &'a [UncertainDynamic],
    /// Δ(s) closed inside the diagram per dynamic block (None: pulled out as channels).
    closed: Option<&'a [AllPassDelta]>,
    s: &'a Scenario,
    used: Vec<String>,
    used_dynamic: Vec<String>,
}

impl<'a> Builder<'a> {
    fn new(s: &'a Scenario, unc: &'a [UncertainReal]) -> Self {
        Builder {
            ic: DelayInterconnect::new(),
            unc,
            dynamic: &[],
            closed: None,
            s,
            used: Vec::new(),
            used_dynamic: Vec::new(),
        }
    }

    /// Wire the dynamic block on `target`, if one is declared, between the nominal signals
    /// `nominal[i]` (ŷ_i) and the perturbed ones `perturbed[i]` (y_i); without a block
    /// y_i = ŷ_i. `inputs[i]` (u_i) are the transfer's inputs, needed by the additive kind.
    /// With `self.closed` the block is closed inside by `w_i = Δ(s) z_i`.
    fn perturb(
        &mut self,
        target: &str,
        nominal: &[&str],
        perturbed: &[&str],
        inputs: Option<&[&str]>,
    ) -> Result<()> {
        let Some(i) = self.dynamic.iter().position(|d| d.on == target) else {
            for (y0, y) in nominal.iter().zip(perturbed) {
                self.sum(y, &[&format!("+{y0}")])?;
            }
            return Ok(());
        };
        let d = &self.dynamic[i];
        if d.repeat != nominal.len() {
            return Err(ModelError::Invalid(format!(
                "the dynamic block {} on {target} acts on {} channels, the model has {}",
                d.name,
                d.repeat,
                nominal.len()
            )));
        }
        self.used_dynamic.push(d.name.clone());
        let (ws, zs) = (d.w_names(), d.z_names());
        for (k, (w, z)) in ws.iter().zip(&zs).enumerate() {
            let (y0, y) = (nominal[k], perturbed[k]);
            match d.kind {
                DynamicKind::Multiplicative => {
                    self.ic.add(&d.weight_block(y0, z)?);
                    self.sum(y, &[&format!("+{y0}"), &format!("+{w}")])?;
                }
                DynamicKind::InverseMultiplicative => {
                    self.sum(y, &[&format!("+{y0}"), &format!("-{w}")])?;
                    self.ic.add(&d.weight_block(y, z)?);
                }
                DynamicKind::Additive => {
                    let u = inputs.map(|u| u[k]).ok_or_else(|| {
                        ModelError::Invalid(format!(
                            "additive uncertainty is not supported on {target}"
                        ))
                    })?;
                    self.ic.add(&d.weight_block(u, z)?);
                    self.sum(y, &[&format!("+{y0}"), &format!("+{w}")])?;
                }
            }
            if let Some(c) = self.closed {
                self.ic.add(&c[i].block(z, w)?);
            }
        }
        Ok(())
    }

    fn nominal(&self, name: &str) -> Result<f64> {
        nominal_value(self.s, name)
            .ok_or_else(|| ModelError::Invalid(format!("the scenario has no parameter {name}")))
    }

    fn uncertain(&mut self, name: &str) -> Option<&'a UncertainReal> {
        let p = self.unc.iter().find(|p| p.name == name)?;
        self.used.push(name.to_string());
        Some(p)
    }

    /// `output = p · input`.
    fn gain(&mut self, name: &str, input: &str, output: &str) -> Result<()> {
        let blk = match self.uncertain(name) {
            Some(p) => p.gain_block(input, output)?,
            None => gain_block(
                &[(input, self.nominal(name)?)],
                output,
                TimeDomain::Continuous,
            )?,
        };
        self.ic.add(&blk);
        Ok(())
    }

    /// `output = input / Σ masses`.
    fn divide(&mut self, masses: &[&str], input: &str, output: &str) -> Result<()> {
        let mut m0 = 0.0;
        let mut unc = Vec::new();
        for &m in masses {
            m0 += self.nominal(m)?;
            if let Some(p) = self.uncertain(m) {
                unc.push(p);
            }
        }
        let blk = divide_block(m0, &unc, input, output)?;
        self.ic.add(&blk);
        Ok(())
    }

    /// `ẋ = input`, output and state `output`.
    fn integ(&mut self, input: &str, output: &str) -> Result<()> {
        let i = Ss::from_rows(
            &[vec![0.0]],
            &[vec![1.0]],
            &[vec![1.0]],
            &[],
            TimeDomain::Continuous,
        )?
        .with_input_names(&[input])?
        .with_output_names(&[output])?
        .with_state_names(&[output])?;
        self.ic.add(&i);
        Ok(())
    }

    fn sum(&mut self, output: &str, inputs: &[&str]) -> Result<()> {
        self.ic.sum(output, inputs)?;
        Ok(())
    }

    fn add(&mut self, blk: &Ss) {
        self.ic.add(blk);
    }

    /// Build from `[w_…, inputs]` to `[z_…, outputs]`, checking every uncertain parameter was
    /// placed.
    fn build(self, inputs: &[&str], outputs: &[&str]) -> Result<DelaySs> {
        if let Some(p) = self.unc.iter().find(|p| !self.used.contains(&p.name)) {
            return Err(ModelError::Invalid(format!(
                "parameter {} is not a parameter of the {} {} loop",
                p.name,
                self.s.system.name(),
                self.s.architecture
            )));
        }
        if let Some(d) = self
            .dynamic
            .iter()
            .find(|d| !self.used_dynamic.contains(&d.name))
        {
            return Err(ModelError::Invalid(format!(
                "the dynamic block {} on {} has no place in the {} {} loop",
                d.name,
                d.on,
                self.s.system.name(),
                self.s.architecture
            )));
        }
        let mut ins: Vec<String> = self.unc.iter().map(|p| p.w_name()).collect();
        let mut outs: Vec<String> = self.unc.iter().map(|p| p.z_name()).collect();
        if self.closed.is_none() {
            for d in self.dynamic {
                ins.extend(d.w_names());
                outs.extend(d.z_names());
            }
        }
        ins.extend(inputs.iter().map(|s| s.to_string()));
        outs.extend(outputs.iter().map(|s| s.to_string()));
        let ins: Vec<&str> = ins.iter().map(String::as_str).collect();
        let outs: Vec<&str> = outs.iter().map(String::as_str).collect();
        Ok(self.ic.build(&ins, &outs)?)
    }
}

/// The terminated loop of a validated scenario with the parameters `unc` pulled out (see the
/// [module docs](self)): inputs `[w_<p>…, exogenous]`, outputs `[z_<p>…, outputs]`, the
/// exogenous inputs and outputs being those of
/// [`scenario_closed_loop`](crate::analysis::scenario_closed_loop) (human: `x_o_star` to
/// [`crate::closed_loop::CLOSED_LOOP_OUTPUTS`]; robot: `f_h_star`, `f_e_star` to
/// `v_h, v_s, x_m, x_s, u_m, u_s`). With `unc` empty it is the nominal loop.
///
/// Supported: the human kind (all architectures) and the continuous robot PEB and DFR;
/// sampled and four-channel scenarios are [`ModelError::Invalid`].
pub fn uncertain_loop(s: &Scenario, unc: &[UncertainReal]) -> Result<DelaySs> {
    uncertain_loop_dynamic(s, unc, &[], None)
}

/// [`uncertain_loop`] with complex dynamic blocks (see the [module docs](self) and
/// [`crate::uncertainty::dynamic_targets`]): with `closed = None` each block's channels
/// ([`UncertainDynamic::w_names`], `z_names`) follow the real parameters' in the inputs and
/// outputs, `[w_<p>…, w_<block>…, exogenous]` → `[z_<p>…, z_<block>…, outputs]`; with
/// `closed = Some(Δ)` block j is closed inside the diagram by `Δ[j](s)` (the scenario rebuilt
/// with that transfer replaced by Ĝ(1 + W Δ)) and has no channels.
pub fn uncertain_loop_dynamic(
    s: &Scenario,
    unc: &[UncertainReal],
    dynamic: &[UncertainDynamic],
    closed: Option<&[AllPassDelta]>,
) -> Result<DelaySs> {
    if let Some(c) = closed {
        if c.len() != dynamic.len() {
            return Err(ModelError::Invalid(format!(
                "{} perturbations for {} dynamic blocks",
                c.len(),
                dynamic.len()
            )));
        }
    }
    let mut b = Builder::new(s, unc);
    b.dynamic = dynamic;
    b.closed = closed;
    match s.system {
        SystemKind::Human => human_loop(s, b),
        SystemKind::Robot => robot_loop(s, b),
    }
}

fn human_loop<'a>(s: &'a Scenario, mut b: Builder<'a>) -> Result<DelaySs> {
    let arch: HumanArchitecture = s.architecture.parse()?;
    let gains = s.gains.unwrap_or_default().to_gains();
    let tau = s.channel.delay;
    // the laws and channels, as in HumanTeleop::diagram
    if arch.uses_estimate() {
        let e = s.estimate.ok_or_else(|| {
            ModelError::Invalid("a model-mediated scenario needs [estimate]".into())
        })?;
        b.add(&local_model(&e)?);
        b.add(&novice_law(&gains)?);
        add_forward_channel(&mut b.ic, tau)?;
    } else {
        b.add(&operator_force_law(&gains)?);
        b.add(&novice_law(&gains)?);
        add_forward_channel(&mut b.ic, tau)?;
        add_backward_channel(&mut b.ic, tau)?;
    }
    // novice, seed 000 eq. (1); a dynamic block makes x_n = (1 + WΔ) x̂_n and v_n = (1 + WΔ) v̂_n
    // (the same Δ on the position and its derivative: a repeated complex scalar)
    let nov_dyn = b.dynamic.iter().any(|d| d.on == "novice");
    let (xn, vn) = if nov_dyn {
        ("nov_x", "nov_v")
    } else {
        ("x_n", "v_n")
    };
    b.integ("xdot_nu", "x_nu")?;
    b.integ(vn, xn)?;
    b.integ("nov_acc", vn)?;
    b.sum("nov_ex", &["+x_nu", &format!("-{xn}")])?;
    b.sum("nov_ev", &["+xdot_nu", &format!("-{vn}")])?;
    b.gain("k_n", "nov_ex", "nov_fk")?;
    b.gain("b_n", "nov_ev", "nov_fb")?;
    b.sum("nov_f", &["+nov_fk", "+nov_fb"])?;
    b.divide(&["m_n"], "nov_f", "nov_acc")?;
    if nov_dyn {
        b.perturb(
            "novice",
            &[xn, vn],
            &["x_n", "v_n"],
            Some(&["x_nu", "xdot_nu"]),
        )?;
    }
    // environment, eq. (2); a dynamic block: f_n = −(Ẑ_e v_n + w), z = W Ẑ_e v_n
    b.gain("k_e", "x_n", "env_fk")?;
    b.gain("b_e", "v_n", "env_fb")?;
    b.sum("env_f", &["+env_fk", "+env_fb"])?;
    b.perturb("environment", &["env_f"], &["env_fp"], Some(&["v_n"]))?;
    b.sum("f_n", &["-env_fp"])?;
    // operator, eqs (3)-(6); a dynamic block: the body is driven by (1 + WΔ)(f_h + f_o)
    b.integ("v_o", "x_o")?;
    b.integ("op_acc", "v_o")?;
    b.sum("op_xa_dot", &["+x_o_star", "-x_o"])?;
    b.integ("op_xa_dot", "op_x_a")?;
    b.gain("k_o1", "x_o", "op_f1")?;
    b.gain("k_o2", "v_o", "op_f2")?;
    b.gain("k_a", "op_x_a", "op_fa")?;
    b.sum("f_o", &["-op_f1", "-op_f2", "+op_fa"])?;
    b.gain("b_o", "v_o", "op_fb")?;
    b.sum("op_in", &["+f_h", "+f_o"])?;
    b.perturb("operator", &["op_in"], &["op_inp"], None)?;
    b.sum("op_f", &["+op_inp", "-op_fb"])?;
    b.divide(&["m_o"], "op_f", "op_acc")?;
    b.build(
        &crate::closed_loop::CLOSED_LOOP_INPUTS,
        &crate::closed_loop::CLOSED_LOOP_OUTPUTS,
    )
}

/// Outputs of the robot loops, as in [`crate::peb`].
const ROBOT_OUTPUTS: [&str; 6] = ["v_h", "v_s", "x_m", "x_s", "u_m", "u_s"];

fn robot_loop<'a>(s: &'a Scenario, mut b: Builder<'a>) -> Result<DelaySs> {
    if s.sampling.is_some() {
        return Err(ModelError::Invalid(
            "robust margins of sampled scenarios are not supported (continuous loops only)".into(),
        ));
    }
    let tau = s.channel.delay;
    let c = TimeDomain::Continuous;
    // master with the operator's arm merged (crate::peb::terminated_bodies)
    b.integ("v_h", "x_m")?;
    b.integ("m_acc", "v_h")?;
    b.gain("b_m", "v_h", "m_fbm")?;
    b.gain("b_h", "v_h", "m_fbh")?;
    b.gain("k_h", "x_m", "m_fkh")?;
    b.sum("m_f", &["+f_h_star", "+u_m", "-m_fbm", "-m_fbh", "-m_fkh"])?;
    b.divide(&["m_m", "m_h"], "m_f", "m_acc")?;
    // slave
    b.integ("v_s", "x_s")?;
    b.integ("s_acc", "v_s")?;
    b.gain("b_s", "v_s", "s_fbs")?;
    b.gain("b_e", "v_s", "s_fbe")?;
    b.gain("k_e", "x_s", "s_fke")?;
    b.divide(&["m_s"], "s_f", "s_acc")?;
    match s.architecture.as_str() {
        "PEB" => {
            let g = s
                .peb
                .ok_or_else(|| ModelError::Invalid("PEB needs [peb]".into()))?;
            let np = g.n_p;
            // environment force Ẑ_e v_s (+ w of a dynamic block), force on the slave device
            // (× (1 + WΔ) with a dynamic block on the slave)
            b.sum("s_fenv0", &["+s_fbe", "+s_fke"])?;
            b.perturb("environment", &["s_fenv0"], &["s_fenv"], Some(&["v_s"]))?;
            b.sum("s_in", &["+u_s", "+f_e_star", "-s_fenv"])?;
            slave_device(&mut b)?;
            b.add(&gain_block(
                &[
                    ("x_m", -np * g.kp_m),
                    ("v_h", -np * g.kv_m),
                    ("x_s_d", g.kp_m),
                    ("v_s_d", g.kv_m),
                ],
                "u_m",
                c,
            )?);
            b.add(&gain_block(
                &[
                    ("x_m_d", np * g.kp_s),
                    ("v_h_d", np * g.kv_s),
                    ("x_s", -g.kp_s),
                    ("v_s", -g.kv_s),
                ],
                "u_s",
                c,
            )?);
            b.ic.delay("x_m", "x_m_d", tau)?
                .delay("v_h", "v_h_d", tau)?
                .delay("x_s", "x_s_d", tau)?
                .delay("v_s", "v_s_d", tau)?;
        }
        "DFR" => {
            let f = s
                .force_reflection
                .ok_or_else(|| ModelError::Invalid("DFR needs [force_reflection]".into()))?;
            let np = f.n_p;
            b.sum("s_fenv0", &["+s_fbe", "+s_fke"])?;
            b.perturb("environment", &["s_fenv0"], &["s_fenv"], Some(&["v_s"]))?;
            b.sum("f_e", &["+s_fenv", "-f_e_star"])?;
            b.sum("s_in", &["+u_s", "-f_e"])?;
            slave_device(&mut b)?;
            b.add(&gain_block(&[("f_e_d", -f.k_f)], "u_m", c)?);
            b.add(&gain_block(
                &[
                    ("x_m_d", np * f.kp_s),
                    ("v_h_d", np * f.kv_s),
                    ("x_s", -f.kp_s),
                    ("v_s", -f.kv_s),
                ],
                "u_s",
                c,
            )?);
            b.ic.delay("x_m", "x_m_d", tau)?
                .delay("v_h", "v_h_d", tau)?
                .delay("f_e", "f_e_d", tau)?;
        }
        other => {
            return Err(ModelError::Invalid(format!(
                "robust margins of the robot architecture {other} are not supported (PEB and \
                 DFR are)"
            )))
        }
    }
    b.build(&["f_h_star", "f_e_star"], &ROBOT_OUTPUTS)
}

/// The net force on the slave device: `s_f = s_in (+ w) − b_s v_s`, with a dynamic block on
/// the slave making P_s (1 + WΔ) (input multiplicative, z = W s_in).
fn slave_device(b: &mut Builder<'_>) -> Result<()> {
    b.perturb("slave", &["s_in"], &["s_inp"], None)?;
    b.sum("s_f", &["+s_inp", "-s_fbs"])
}

/// The scenario with the parameters `names` set to `values`.
pub fn perturbed(s: &Scenario, names: &[String], values: &[f64]) -> Result<Scenario> {
    let mut p = s.clone();
    for (n, &v) in names.iter().zip(values) {
        if !set_value(&mut p, n, v) {
            return Err(ModelError::Invalid(format!(
                "the scenario has no parameter {n}"
            )));
        }
    }
    Ok(p)
}

/// The robust stability margin of a validated scenario for the uncertain parameters `unc`
/// (a subset of its `[uncertainty]`, or any), with the destabilising values verified by
/// rebuilding the scenario ([`perturbed`] then `scenario_closed_loop`) and computing its
/// characteristic roots.
pub fn scenario_robstab(
    s: &Scenario,
    unc: &[UncertainReal],
    opts: &RobStabOptions,
) -> Result<RobStab> {
    let sys = uncertain_loop(s, unc)?;
    let names: Vec<String> = unc.iter().map(|p| p.name.clone()).collect();
    let rebuild = |values: &[f64]| -> teleop_robust::Result<DelaySs> {
        let p = perturbed(s, &names, values)
            .map_err(|e| teleop_robust::RobustError::Invalid(e.to_string()))?;
        match scenario_closed_loop(&p) {
            Ok(Some(cl)) => Ok(cl),
            Ok(None) => Err(teleop_robust::RobustError::Invalid(
                "the scenario has no terminated loop".into(),
            )),
            Err(e) => Err(teleop_robust::RobustError::Invalid(e.to_string())),
        }
    };
    Ok(robstab_with(
        &sys,
        unc,
        opts,
        Some((&rebuild, "scenario rebuilt with the perturbed values")),
    )?)
}

/// The robust stability margin of a validated scenario for the real parameters `unc` and the
/// dynamic blocks `dynamic` ([`teleop_robust::dynamic::robstab_dynamic`]), with the destabilising
/// perturbation verified by rebuilding the scenario: the real parameters set to their values
/// ([`perturbed`]) and each dynamic block's transfer replaced by Ĝ(1 + W Δ_j(s)) with the
/// realised all-pass Δ_j ([`uncertain_loop_dynamic`] with `closed`), then its characteristic
/// roots.
pub fn scenario_robstab_dynamic(
    s: &Scenario,
    unc: &[UncertainReal],
    dynamic: &[UncertainDynamic],
    opts: &RobStabOptions,
) -> Result<DynamicRobStab> {
    let sys = uncertain_loop_dynamic(s, unc, dynamic, None)?;
    let names: Vec<String> = unc.iter().map(|p| p.name.clone()).collect();
    let rebuild = |values: &[f64], deltas: &[AllPassDelta]| -> teleop_robust::Result<DelaySs> {
        let p = perturbed(s, &names, values)
            .map_err(|e| teleop_robust::RobustError::Invalid(e.to_string()))?;
        uncertain_loop_dynamic(&p, &[], dynamic, Some(deltas))
            .map_err(|e| teleop_robust::RobustError::Invalid(e.to_string()))
    };
    Ok(robstab_dynamic_with(
        &sys,
        unc,
        dynamic,
        opts,
        Some((
            &rebuild,
            "scenario rebuilt with the perturbed values and transfers",
        )),
    )?)
}

/// The frequency response of the nominal part (exogenous → outputs) of an LFT loop with
/// `n` Δ channels at `w` rad/s: the bottom-right block.
pub fn nominal_block(sys: &DelaySs, n: usize, w: f64) -> Result<Mat<teleop_lti::Complex64>> {
    let g = sys.eval(teleop_lti::Complex64::new(0.0, w))?;
    Ok(g.as_ref()
        .submatrix(n, n, g.nrows() - n, g.ncols() - n)
        .to_owned())
}

/// One robust stability margin of a [`MarginTable`].
#[derive(Debug, Clone)]
pub struct Margin {
    /// What is uncertain: a group name (`operator`, `novice`, `environment`, `devices`),
    /// `all`, or a single parameter's name.
    pub label: String,
    /// The uncertain parameters of this margin.
    pub params: Vec<UncertainReal>,
    /// The dynamic blocks of this margin (empty for real parameters only).
    pub dynamic: Vec<UncertainDynamic>,
    /// The margin with its bounds, critical frequency, destabilising values and check (the
    /// real part of the destabilising perturbation).
    pub result: RobStab,
    /// The destabilising Δ_j(s) of each dynamic block, in the order of `dynamic` (empty when
    /// none was found or there is no dynamic block).
    pub dynamic_delta: Vec<AllPassDelta>,
}

/// Seed 000 Table IV for a scenario: the margin with uncertainty on each group of the declared
/// parameters, on all of them, and on each parameter alone.
#[derive(Debug, Clone)]
pub struct MarginTable {
    /// The declared uncertain parameters, in the order of [`crate::uncertainty::parameters`].
    pub params: Vec<UncertainReal>,
    /// The group of each declared parameter.
    pub groups: Vec<crate::uncertainty::ParamGroup>,
    /// The declared dynamic blocks, in the order of [`crate::uncertainty::dynamic_targets`].
    pub dynamic: Vec<UncertainDynamic>,
    /// Margins per group (in the order operator, novice, environment, devices, then `dynamic`
    /// — all dynamic blocks together — when any is declared), then `all` (every parameter and
    /// block).
    pub group_margins: Vec<Margin>,
    /// Margins per parameter alone (same order as `params`), then per dynamic block alone;
    /// empty if not asked for.
    pub single_margins: Vec<Margin>,
}

impl MarginTable {
    /// The acceptable variation in percent of the nominal of `param` under the margin `m`
    /// (`k_lower` of the margin, [`UncertainReal::percent_at`]); `None` if `param` is not
    /// uncertain in `m`.
    pub fn percent(m: &Margin, param: &str) -> Option<f64> {
        if let Some(d) = m.dynamic.iter().find(|d| d.name == param) {
            // a dynamic block: the relative model error 100 k ‖W‖ it tolerates at its peak
            return Some(100.0 * m.result.k_lower * d.weight_peak());
        }
        m.params
            .iter()
            .find(|p| p.name == param)
            .map(|p| p.percent_at(m.result.k_lower))
    }

    /// The mean over the declared parameters of the acceptable variation under the `all`
    /// margin, each capped at 100 % as seed 000 Table IV prints "100%+" (the paper's "on
    /// average … approximately 37 %"): `(capped, uncapped)`.
    pub fn average_all(&self) -> Option<(f64, f64)> {
        let all = self.group_margins.iter().find(|m| m.label == "all")?;
        let v: Vec<f64> = self
            .params
            .iter()
            .filter_map(|p| Self::percent(all, &p.name))
            .collect();
        if v.is_empty() {
            return None;
        }
        let n = v.len() as f64;
        Some((
            v.iter().map(|x| x.min(100.0)).sum::<f64>() / n,
            v.iter().sum::<f64>() / n,
        ))
    }
}

/// Which margins [`margin_table`] computes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MarginSelection {
    /// Every group with a declared parameter, `all`, and each parameter alone (Table IV).
    Table,
    /// One group (`operator`, `novice`, `environment`, `devices`) or `all`.
    Group(String),
}

/// The margins of a validated scenario's `[uncertainty]` (see [`MarginTable`]). Errors: no
/// `[uncertainty]`, an unknown or empty group, an unsupported loop, a nominal loop that is not
/// stable ([`teleop_robust::RobustError::NominalUnstable`] inside [`ModelError::Robust`]).
pub fn margin_table(
    s: &Scenario,
    selection: &MarginSelection,
    opts: &RobStabOptions,
) -> Result<MarginTable> {
    margin_table_with_progress(s, selection, opts, &|_, _| {})
}

/// [`margin_table`], calling `progress(done, total)` before the first margin and after each
/// (each is one robust-stability analysis, seconds on a loop with delay).
pub fn margin_table_with_progress(
    s: &Scenario,
    selection: &MarginSelection,
    opts: &RobStabOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<MarginTable> {
    use crate::uncertainty::{parameter, uncertain_dynamics, uncertain_parameters, ParamGroup};
    let params = uncertain_parameters(s).map_err(ModelError::Invalid)?;
    let dynamic = uncertain_dynamics(s).map_err(ModelError::Invalid)?;
    if params.is_empty() && dynamic.is_empty() {
        return Err(ModelError::Invalid(
            "the scenario declares no uncertain parameter or dynamic block ([uncertainty] \
             section)"
                .into(),
        ));
    }
    let groups: Vec<ParamGroup> = params
        .iter()
        .map(|p| parameter(s.system, &p.name).expect("validated").group)
        .collect();
    let mut wanted: Vec<(String, Vec<UncertainReal>, Vec<UncertainDynamic>)> = Vec::new();
    let order = [
        ParamGroup::Operator,
        ParamGroup::Novice,
        ParamGroup::Environment,
        ParamGroup::Devices,
    ];
    let of_group = |g: ParamGroup| -> Vec<UncertainReal> {
        params
            .iter()
            .zip(&groups)
            .filter(|(_, &pg)| pg == g)
            .map(|(p, _)| p.clone())
            .collect()
    };
    match selection {
        MarginSelection::Table => {
            for g in order {
                let ps = of_group(g);
                if !ps.is_empty() {
                    wanted.push((g.name().to_string(), ps, Vec::new()));
                }
            }
            if !dynamic.is_empty() && !params.is_empty() {
                wanted.push(("dynamic".to_string(), Vec::new(), dynamic.clone()));
            }
            wanted.push(("all".to_string(), params.clone(), dynamic.clone()));
        }
        MarginSelection::Group(name) if name == "all" => {
            wanted.push(("all".to_string(), params.clone(), dynamic.clone()));
        }
        MarginSelection::Group(name) if name == "dynamic" => {
            if dynamic.is_empty() {
                return Err(ModelError::Invalid(
                    "the scenario declares no dynamic block ([uncertainty.dynamic.<name>])".into(),
                ));
            }
            wanted.push(("dynamic".to_string(), Vec::new(), dynamic.clone()));
        }
        MarginSelection::Group(name) => {
            let g = order
                .into_iter()
                .find(|g| g.name() == name)
                .ok_or_else(|| {
                    ModelError::Invalid(format!(
                        "unknown group {name:?} (expected operator, novice, environment, devices, \
                     dynamic or all)"
                    ))
                })?;
            let ps = of_group(g);
            if ps.is_empty() {
                return Err(ModelError::Invalid(format!(
                    "no declared uncertain parameter is in the group {name}"
                )));
            }
            wanted.push((name.clone(), ps, Vec::new()));
        }
    }
    let run =
        |label: String, ps: Vec<UncertainReal>, ds: Vec<UncertainDynamic>| -> Result<Margin> {
            if ds.is_empty() {
                let result = scenario_robstab(s, &ps, opts)?;
                return Ok(Margin {
                    label,
                    params: ps,
                    dynamic: ds,
                    result,
                    dynamic_delta: Vec::new(),
                });
            }
            let r = scenario_robstab_dynamic(s, &ps, &ds, opts)?;
            Ok(Margin {
                label,
                params: ps,
                dynamic: ds,
                result: r.result,
                dynamic_delta: r.dynamic_delta,
            })
        };
    let singles = *selection == MarginSelection::Table && params.len() + dynamic.len() > 1;
    let total = wanted.len()
        + if singles {
            params.len() + dynamic.len()
        } else {
            0
        };
    let mut done = 0;
    progress(done, total);
    let mut step = |m: Result<Margin>| -> Result<Margin> {
        done += 1;
        progress(done, total);
        m
    };
    let mut group_margins = Vec::new();
    for (label, ps, ds) in wanted {
        group_margins.push(step(run(label, ps, ds))?);
    }
    let mut single_margins = Vec::new();
    if singles {
        for p in &params {
            single_margins.push(step(run(p.name.clone(), vec![p.clone()], Vec::new()))?);
        }
        for d in &dynamic {
            single_margins.push(step(run(d.name.clone(), Vec::new(), vec![d.clone()]))?);
        }
    }
    Ok(MarginTable {
        params,
        groups,
        dynamic,
        group_margins,
        single_margins,
    })
}

#[cfg(test)]
mod tests {
    //! The dynamic blocks' pull-out against rebuilding the loop with the block's transfer
    //! replaced by Ĝ(1 + W Δ) as a transfer function, from the model's own law, novice,
    //! operator and environment blocks (not this module's builder).
    use super::*;
    use crate::closed_loop::{
        environment_block, operator_block, CLOSED_LOOP_INPUTS, CLOSED_LOOP_OUTPUTS,
    };
    use crate::human::law::{gain_block as law_gain, novice_block};
    use crate::uncertainty::uncertain_dynamics;
    use teleop_lti::{Complex64 as C, Tf};
    use teleop_robust::dynamic::{close_dynamic, constant_weight, shelf_weight};

    fn pfpf(file: &str) -> Scenario {
        Scenario::parse(
            &std::fs::read_to_string(format!(
                "{}/../../examples/{file}",
                env!("CARGO_MANIFEST_DIR")
            ))
            .unwrap(),
        )
        .unwrap()
    }

    /// 1 + W Δ as a transfer function.
    fn one_plus(w: &Tf, d: &AllPassDelta) -> Tf {
        Tf::continuous(&[1.0], &[1.0])
            .unwrap()
            .parallel(&w.series(&d.tf().unwrap()).unwrap())
            .unwrap()
    }

    fn tf_block(t: &Tf, input: &str, output: &str) -> Ss {
        t.to_ss()
            .unwrap()
            .with_input_names(&[input])
            .unwrap()
            .with_output_names(&[output])
            .unwrap()
    }

    /// The human loop with the novice's G_n and/or the environment's Z_e replaced by
    /// transfers times (1 + W Δ).
    /// 1/(1 + W Δ).
    fn inv_one_plus(w: &Tf, d: &AllPassDelta) -> Tf {
        let t = one_plus(w, d);
        Tf::new(t.den().clone(), t.num().clone(), t.domain()).unwrap()
    }

    fn wd(w: &Tf, d: &AllPassDelta) -> Tf {
        w.series(&d.tf().unwrap()).unwrap()
    }

    /// The perturbed G_n and the (A, B) of f_n = −(A · Ẑ_e v_n + B · v_n) for a kind.
    fn replaced(
        kind: DynamicKind,
        gn: &Tf,
        (wn, dn): (&Tf, &AllPassDelta),
        (we, de): (&Tf, &AllPassDelta),
    ) -> (Tf, (Tf, Option<Tf>)) {
        let one = Tf::continuous(&[1.0], &[1.0]).unwrap();
        match kind {
            DynamicKind::Multiplicative => (
                gn.series(&one_plus(wn, dn)).unwrap(),
                (one_plus(we, de), None),
            ),
            DynamicKind::InverseMultiplicative => (
                gn.series(&inv_one_plus(wn, dn)).unwrap(),
                (inv_one_plus(we, de), None),
            ),
            DynamicKind::Additive => (gn.parallel(&wd(wn, dn)).unwrap(), (one, Some(wd(we, de)))),
        }
    }

    /// The human loop with the novice's G_n replaced by `novice` and f_n = −(A · Ẑ_e v_n + B ·
    /// v_n) for `env = (A, B)`.
    fn human_rebuilt(s: &Scenario, novice: Option<&Tf>, env: Option<&(Tf, Option<Tf>)>) -> DelaySs {
        let gains = s.gains.unwrap().to_gains();
        let n = s.novice.unwrap();
        let mut ic = DelayInterconnect::new();
        ic.add(&operator_force_law(&gains).unwrap());
        ic.add(&novice_law(&gains).unwrap());
        add_forward_channel(&mut ic, s.channel.delay).unwrap();
        add_backward_channel(&mut ic, s.channel.delay).unwrap();
        match novice {
            None => {
                ic.add(&novice_block(&n).unwrap());
            }
            Some(g) => {
                // X_n = G X_ν with X_ν = ẋ_ν / s; V_n = s X_n
                let integ = Tf::continuous(&[1.0], &[1.0, 0.0]).unwrap();
                ic.add(&tf_block(&g.series(&integ).unwrap(), "xdot_nu", "x_n"));
                ic.add(&tf_block(g, "xdot_nu", "v_n"));
                ic.add(&tf_block(&integ, "xdot_nu", "x_nu"));
            }
        }
        ic.add(&operator_block(&s.operator.unwrap()).unwrap());
        let e = s.environment.unwrap();
        match env {
            None => {
                ic.add(&environment_block(&e).unwrap());
            }
            Some((a, b)) => {
                ic.add(&law_gain("env_y0", &[("x_n", e.k_e), ("v_n", e.b_e)]).unwrap());
                ic.add(&tf_block(a, "env_y0", "env_y"));
                match b {
                    Some(b) => {
                        ic.add(&tf_block(b, "v_n", "env_add"));
                        ic.sum("f_n", &["-env_y", "-env_add"]).unwrap();
                    }
                    None => {
                        ic.sum("f_n", &["-env_y"]).unwrap();
                    }
                }
            }
        }
        ic.build(&CLOSED_LOOP_INPUTS, &CLOSED_LOOP_OUTPUTS).unwrap()
    }

    fn max_rel(a: &DelaySs, b: &DelaySs) -> f64 {
        let mut worst = 0.0f64;
        for s in [
            C::new(0.0, 0.05),
            C::new(0.0, 1.1),
            C::new(0.0, 7.0),
            C::new(0.0, 300.0),
            C::new(0.4, 2.0),
            C::new(-0.3, 0.7),
        ] {
            let (ga, gb) = (a.eval(s).unwrap(), b.eval(s).unwrap());
            for i in 0..ga.nrows() {
                for j in 0..ga.ncols() {
                    let d = (ga[(i, j)] - gb[(i, j)]).norm() / gb[(i, j)].norm().max(1e-3);
                    worst = worst.max(d);
                }
            }
        }
        worst
    }

    fn sorted_poles(sys: &DelaySs) -> Vec<C> {
        assert_eq!(sys.ndelays(), 0);
        let mut p = sys.inner().poles().unwrap();
        p.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        p
    }

    #[test]
    fn closing_a_dynamic_delta_is_replacing_the_transfer() {
        let d_env = AllPassDelta::matching(C::from_polar(0.8, -2.0), 1.1).unwrap();
        let d_nov = AllPassDelta::matching(C::from_polar(0.6, 1.2), 4.0).unwrap();
        let w_env = constant_weight(0.5).unwrap();
        let w_nov = shelf_weight(0.1, 0.4, [1.0, 4.0]).unwrap();
        let kinds = [
            DynamicKind::Multiplicative,
            DynamicKind::InverseMultiplicative,
            DynamicKind::Additive,
        ];
        for (file, kind) in [
            ("human_pfpf.toml", kinds[0]),
            ("human_pfpf_delay.toml", kinds[0]),
            ("human_pfpf_delay.toml", kinds[1]),
            // (additive on the novice with a biproper weight feeds ẋ_ν straight into v_n: with
            // a delay the loop is then of neutral type, and its spectrum is refused)
            ("human_pfpf.toml", kinds[2]),
        ] {
            let s = pfpf(file);
            let n = s.novice.unwrap();
            let gn = Tf::continuous(&[n.b_n, n.k_n], &[n.m_n, n.b_n, n.k_n]).unwrap();
            let (g_rep, e_rep) = replaced(kind, &gn, (&w_nov, &d_nov), (&w_env, &d_env));
            let env = UncertainDynamic::new("env", "environment", w_env.clone())
                .unwrap()
                .with_kind(kind);
            let nov = UncertainDynamic::new("nov", "novice", w_nov.clone())
                .unwrap()
                .with_repeat(2)
                .with_kind(kind);
            // environment alone: responses and (delay-free) poles
            let lft = uncertain_loop_dynamic(&s, &[], std::slice::from_ref(&env), None).unwrap();
            assert_eq!(lft.input_names()[0], "w_env");
            let closed = close_dynamic(&lft, &[], &[(&env, d_env)]).unwrap();
            let inside =
                uncertain_loop_dynamic(&s, &[], std::slice::from_ref(&env), Some(&[d_env]))
                    .unwrap();
            let rebuilt = human_rebuilt(&s, None, Some(&e_rep));
            let tag = format!("{file} {kind:?}");
            assert!(
                max_rel(&closed, &rebuilt) < 1e-9,
                "{tag}: {}",
                max_rel(&closed, &rebuilt)
            );
            assert!(max_rel(&inside, &rebuilt) < 1e-9, "{tag}");
            if closed.ndelays() == 0 {
                let (a, b) = (sorted_poles(&closed), sorted_poles(&rebuilt));
                assert_eq!(a.len(), b.len(), "{tag}");
                for (x, y) in a.iter().zip(&b) {
                    assert!(
                        (x - y).norm() < 1e-9 * y.norm().max(1.0),
                        "{tag}: {x} vs {y}"
                    );
                }
            }
            // both blocks: responses, and the rightmost characteristic root
            let both = [nov.clone(), env.clone()];
            let lft = uncertain_loop_dynamic(&s, &[], &both, None).unwrap();
            assert_eq!(lft.input_names()[..3], ["w_nov_1", "w_nov_2", "w_env"]);
            let closed = close_dynamic(&lft, &[], &[(&nov, d_nov), (&env, d_env)]).unwrap();
            let rebuilt = human_rebuilt(&s, Some(&g_rep), Some(&e_rep));
            assert!(
                max_rel(&closed, &rebuilt) < 1e-9,
                "{tag}: {}",
                max_rel(&closed, &rebuilt)
            );
            let opts = teleop_lti::dde::SpectrumOptions::default();
            // (the rebuilt realisation is not minimal: its separate integrators for x_ν and
            // x_n add a hidden mode at s = 0, so compare the LFT's rightmost root with the
            // nearest of the rebuilt loop's roots)
            let ra = closed.loop_spectrum(&opts).unwrap().rightmost().unwrap().s;
            let near = rebuilt
                .loop_spectrum(&opts)
                .unwrap()
                .roots
                .iter()
                .map(|r| (r.s - ra).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(near < 1e-8 * ra.norm().max(1.0), "{tag} {ra}: {near}");
        }
    }

    /// The robot PEB loop with Z_e replaced by Ẑ_e (1 + WΔ), Ẑ_e/(1 + WΔ) or Ẑ_e + WΔ,
    /// rebuilt from the model's own PEB loop without environment (`crate::peb::peb_closed_loop`
    /// with k_e = b_e = 0) and the environment force fed back through `f_e_star`.
    #[test]
    fn robot_environment_blocks_match_the_rebuilt_peb_loop() {
        let s = pfpf("robot_peb_delay.toml");
        let e = s.environment.unwrap();
        let bare = crate::params::Environment { k_e: 0.0, b_e: 0.0 };
        let inner = crate::peb::peb_closed_loop(
            &s.master_slave.unwrap(),
            &s.peb.unwrap(),
            s.channel.delay,
            &s.human.unwrap(),
            &bare,
        )
        .unwrap()
        .with_input_names(&["f_h_star", "f_e_in"])
        .unwrap();
        let w = shelf_weight(0.2, 0.4, [5.0, 10.0]).unwrap();
        let d = AllPassDelta::matching(C::from_polar(0.7, -2.5), 30.0).unwrap();
        let one = Tf::continuous(&[1.0], &[1.0]).unwrap();
        for kind in [
            DynamicKind::Multiplicative,
            DynamicKind::InverseMultiplicative,
            DynamicKind::Additive,
        ] {
            let (a, b) = match kind {
                DynamicKind::Multiplicative => (one_plus(&w, &d), None),
                DynamicKind::InverseMultiplicative => (inv_one_plus(&w, &d), None),
                DynamicKind::Additive => (one.clone(), Some(wd(&w, &d))),
            };
            let mut ic = DelayInterconnect::new();
            ic.add(&inner);
            ic.add(&law_gain("env_y0", &[("x_s", e.k_e), ("v_s", e.b_e)]).unwrap());
            ic.add(&tf_block(&a, "env_y0", "env_y"));
            match b {
                Some(b) => {
                    ic.add(&tf_block(&b, "v_s", "env_add"));
                    ic.sum("f_e_in", &["+f_e_star", "-env_y", "-env_add"])
                        .unwrap();
                }
                None => {
                    ic.sum("f_e_in", &["+f_e_star", "-env_y"]).unwrap();
                }
            }
            let rebuilt = ic.build(&["f_h_star", "f_e_star"], &ROBOT_OUTPUTS).unwrap();
            let blk = UncertainDynamic::new("env", "environment", w.clone())
                .unwrap()
                .with_kind(kind);
            let lft = uncertain_loop_dynamic(&s, &[], std::slice::from_ref(&blk), None).unwrap();
            let closed = close_dynamic(&lft, &[], &[(&blk, d)]).unwrap();
            assert!(
                max_rel(&closed, &rebuilt) < 1e-9,
                "{kind:?}: {}",
                max_rel(&closed, &rebuilt)
            );
        }
    }

    #[test]
    fn the_dynamic_lft_at_zero_is_the_nominal_loop_for_every_target() {
        let cases = [
            (
                "human_pfpf_delay.toml",
                ["operator", "novice", "environment"].as_slice(),
            ),
            ("robot_peb_delay.toml", ["slave", "environment"].as_slice()),
            ("robot_dfr.toml", ["slave", "environment"].as_slice()),
        ];
        for (file, targets) in cases {
            let s = pfpf(file);
            let blocks: Vec<UncertainDynamic> = targets
                .iter()
                .map(|t| {
                    let r = crate::uncertainty::dynamic_target(s.system, t)
                        .unwrap()
                        .repeat;
                    let tgt = crate::uncertainty::dynamic_target(s.system, t).unwrap();
                    let kind = if tgt.additive {
                        DynamicKind::Additive
                    } else {
                        DynamicKind::InverseMultiplicative
                    };
                    UncertainDynamic::new(&format!("d_{t}"), t, constant_weight(0.3).unwrap())
                        .unwrap()
                        .with_repeat(r)
                        .with_kind(kind)
                })
                .collect();
            let lft = uncertain_loop_dynamic(&s, &[], &blocks, None).unwrap();
            let k: usize = blocks.iter().map(|b| b.repeat).sum();
            let nominal = scenario_closed_loop(&s).unwrap().unwrap();
            let zero: Vec<AllPassDelta> = blocks
                .iter()
                .map(|_| AllPassDelta::matching(C::new(0.0, 0.0), 1.0).unwrap())
                .collect();
            let inside = uncertain_loop_dynamic(&s, &[], &blocks, Some(&zero)).unwrap();
            for w in [0.01, 0.7, 3.0, 40.0] {
                let g = nominal_block(&lft, k, w).unwrap();
                let want = nominal.eval(C::new(0.0, w)).unwrap();
                let got = inside.eval(C::new(0.0, w)).unwrap();
                for i in 0..want.nrows() {
                    for j in 0..want.ncols() {
                        let tol = 1e-9 * want[(i, j)].norm().max(1e-6);
                        assert!((g[(i, j)] - want[(i, j)]).norm() < tol, "{file} {w}");
                        assert!((got[(i, j)] - want[(i, j)]).norm() < tol, "{file} {w}");
                    }
                }
            }
            // a perturbation changes the loop (the block is wired in)
            let pert: Vec<AllPassDelta> = blocks
                .iter()
                .map(|_| AllPassDelta::matching(C::from_polar(0.9, -1.0), 2.0).unwrap())
                .collect();
            let p = uncertain_loop_dynamic(&s, &[], &blocks, Some(&pert)).unwrap();
            let closed = close_dynamic(
                &lft,
                &[],
                &blocks.iter().zip(pert.iter().copied()).collect::<Vec<_>>(),
            )
            .unwrap();
            assert!(max_rel(&closed, &p) < 1e-9, "{file}");
            assert!(
                max_rel(&p, &nominal) > 1e-3,
                "{file}: the blocks do nothing"
            );
        }
        let _ = uncertain_dynamics;
    }
}
