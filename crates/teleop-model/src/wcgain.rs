//! Worst-case gain of one transfer of a scenario's loop over its `[uncertainty]` box
//! (`teleop robust --wcgain`): [`scenario_wcgain`] builds the loop with the Δ channels pulled out
//! ([`crate::uncertain::uncertain_loop`]), checks robust stability over the declared ranges
//! ([`crate::uncertain::scenario_robstab`], margin k_lower ≥ 1), and bounds
//! max_{p in the box} |G_{to,from}(jω)| by [`teleop_robust::wcgain::worst_case_gain_with`]
//! (skewed-μ upper bound, Packard & Doyle 1993 §9; achieved-gain lower bound). The worst
//! parameter values are checked by *rebuilding the scenario* with them
//! ([`crate::uncertain::perturbed`], then
//! [`scenario_closed_loop`](crate::analysis::scenario_closed_loop)) and evaluating its
//! frequency response at the critical frequency.
//!
//! The output may be one named output of the loop or the difference of two, `a-b` (e.g. the
//! tracking error `x_o-x_n` of seed 000, operator position minus novice position): the loop
//! then gets the extra output `a − b` (a summing junction on the two signals) and the check
//! evaluates the same difference of the rebuilt loop's responses.

use crate::analysis::scenario_closed_loop;
use crate::error::{ModelError, Result};
use crate::scenario::Scenario;
use crate::uncertain::{perturbed, scenario_robstab, uncertain_loop};
use teleop_lti::{Complex64, DelayInterconnect};
use teleop_robust::wcgain::{require_robust, worst_case_gain_with, WcGain, WcGainOptions};
use teleop_robust::{RobStab, UncertainReal};

/// The worst-case gain with the robust stability margin it rests on.
#[derive(Debug, Clone)]
pub struct ScenarioWcGain {
    /// Input name of the transfer.
    pub from: String,
    /// Output name of the transfer.
    pub to: String,
    /// The bounds, critical frequency, worst values and their check.
    pub gain: WcGain,
    /// The robust stability margin over the declared box (k_lower ≥ 1).
    pub margin: RobStab,
}

/// The exogenous inputs and the outputs of the scenario's loop (the names FROM and TO may
/// take), without the Δ channels.
pub fn signals(s: &Scenario) -> Result<(Vec<String>, Vec<String>)> {
    let sys = uncertain_loop(s, &[])?;
    Ok((sys.input_names().to_vec(), sys.output_names().to_vec()))
}

/// The terms of a performance output `to`: a named output (`x_n` → [(x_n, +1)]) or the
/// difference of two (`x_o-x_n` → [(x_o, +1), (x_n, −1)]), each checked against the loop's
/// outputs `outs` ([`ModelError::Invalid`] naming the offending part and listing them).
pub fn output_terms(to: &str, outs: &[String]) -> Result<Vec<(String, f64)>> {
    let known = |x: &str| -> Result<String> {
        let x = x.trim();
        if outs.iter().any(|o| o == x) {
            Ok(x.to_string())
        } else {
            Err(ModelError::Invalid(format!(
                "{x:?} is not an output of the loop (outputs: {}; or a difference a-b of two)",
                outs.join(", ")
            )))
        }
    };
    match to.split_once('-') {
        None => Ok(vec![(known(to)?, 1.0)]),
        Some((a, b)) => {
            let (a, b) = (known(a)?, known(b)?);
            if a == b {
                return Err(ModelError::Invalid(format!(
                    "{to:?}: the difference of an output with itself is zero"
                )));
            }
            Ok(vec![(a, 1.0), (b, -1.0)])
        }
    }
}

/// The worst-case gain of |G_{to,from}(jω)| over the box of `unc` (a subset of the scenario's
/// `[uncertainty]`, or any parameters) on the grid of `opts`; `to` is an output name or a
/// difference `a-b` of two ([`output_terms`]). Errors: a name that is not an
/// input / output ([`ModelError::Invalid`] listing the available ones), a loop not robustly
/// stable over the box ([`ModelError::Robust`] "not robustly stable over the declared
/// ranges: margin k = …"), an unsupported loop.
pub fn scenario_wcgain(
    s: &Scenario,
    unc: &[UncertainReal],
    from: &str,
    to: &str,
    opts: &WcGainOptions,
) -> Result<ScenarioWcGain> {
    let (ins, outs) = signals(s)?;
    let fi = ins.iter().position(|x| x == from).ok_or_else(|| {
        ModelError::Invalid(format!(
            "{from:?} is not an input of the loop (inputs: {})",
            ins.join(", ")
        ))
    })?;
    let terms = output_terms(to, &outs)?;
    let margin = scenario_robstab(s, unc, &opts.robstab)?;
    require_robust(margin.k_lower, margin.k_upper)?;
    let mut sys = uncertain_loop(s, unc)?;
    let ti = if let [(name, _)] = terms.as_slice() {
        outs.iter().position(|x| x == name).expect("checked")
    } else {
        // the difference as an extra output of the loop, after the Δ channels' and the others
        let signed: Vec<String> = terms
            .iter()
            .map(|(x, sgn)| format!("{}{x}", if *sgn < 0.0 { "-" } else { "+" }))
            .collect();
        let signed: Vec<&str> = signed.iter().map(String::as_str).collect();
        let label = format!("{}_minus_{}", terms[0].0, terms[1].0);
        let ins: Vec<String> = sys.input_names().to_vec();
        let mut all_outs: Vec<String> = sys.output_names().to_vec();
        all_outs.push(label.clone());
        let mut ic = DelayInterconnect::new();
        ic.add(&sys);
        ic.sum(&label, &signed)?;
        let ins: Vec<&str> = ins.iter().map(String::as_str).collect();
        let o: Vec<&str> = all_outs.iter().map(String::as_str).collect();
        sys = ic.build(&ins, &o)?;
        outs.len()
    };
    let names: Vec<String> = unc.iter().map(|p| p.name.clone()).collect();
    let rebuild = |values: &[f64], w: f64| -> teleop_robust::Result<f64> {
        let err = |e: String| teleop_robust::RobustError::Invalid(e);
        let p = perturbed(s, &names, values).map_err(|e| err(e.to_string()))?;
        let cl = scenario_closed_loop(&p)
            .map_err(|e| err(e.to_string()))?
            .ok_or_else(|| err("the scenario has no terminated loop".into()))?;
        let Some(i) = cl.input_names().iter().position(|x| x == from) else {
            return Err(err(format!("the rebuilt loop has no input {from}")));
        };
        let g = cl.eval(Complex64::new(0.0, w))?;
        let mut v = Complex64::new(0.0, 0.0);
        for (name, sgn) in &terms {
            let Some(o) = cl.output_names().iter().position(|x| x == name) else {
                return Err(err(format!("the rebuilt loop has no output {name}")));
            };
            v += g[(o, i)] * *sgn;
        }
        Ok(v.norm())
    };
    let gain = worst_case_gain_with(
        &sys,
        unc,
        fi,
        ti,
        opts,
        Some((&rebuild, "scenario rebuilt with the worst values")),
    )?;
    Ok(ScenarioWcGain {
        from: from.to_string(),
        to: to.to_string(),
        gain,
        margin,
    })
}
