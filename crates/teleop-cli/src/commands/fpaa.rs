//! `teleop fpaa DESIGN.toml`: size an analog PD position controller on an FPAA under op-amp
//! voltage limits and check the motor's force capability (seed 002 §5). Numerics in
//! `teleop_ident::fpaa`.

use crate::commands::register::ident_error;
use crate::error::InputError;
use crate::render::{num, table};
use crate::sysfile::read_source;
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::json;
use teleop_ident::fpaa::{design, FpaaDesign, FpaaSolution};

/// Arguments of `teleop fpaa`.
#[derive(Debug, Args)]
pub struct FpaaArgs {
    /// Design file (TOML, `-` for stdin): sections [controller], [rails], [signals], [motor],
    /// optionally [amplifier]; see docs/commands/fpaa.md
    #[arg(value_name = "DESIGN.toml")]
    pub design: String,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
}

/// A TOML error with its line and column.
fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let msg = teleop_lti::message::syntax_reason(e.message(), text, e.span().map(|s| s.start));
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("invalid design file at line {line}, column {col}: {msg}")
        }
        None => format!("invalid design file: {msg}"),
    }
}

/// `teleop fpaa`.
pub fn fpaa(a: &FpaaArgs) -> Result<Output> {
    let (source, text) = read_source(&a.design)?;
    let d: FpaaDesign =
        toml::from_str(&text).map_err(|e| InputError::new(&source, toml_message(&text, &e)))?;
    let s = design(&d).map_err(|e| ident_error(&source, e))?;
    Ok(Output {
        json: to_json(&d, &s),
        text: to_text(&source, &d, &s),
    })
}

fn to_json(d: &FpaaDesign, s: &FpaaSolution) -> serde_json::Value {
    let checks: Vec<_> = s
        .checks
        .iter()
        .map(|c| json!({"name": c.name, "value": c.value, "limit": c.limit, "unit": c.unit, "ok": c.ok}))
        .collect();
    json!({
        "kp": d.controller.kp,
        "kd": d.controller.kd,
        "clock_hz": d.controller.clock_hz,
        "g": s.g,
        "g1": s.g1,
        "g2": s.g2,
        "amplifier_ratio": s.amplifier_ratio,
        "r4_over_r5": 1.0 / s.amplifier_ratio,
        "v_pd_peak": s.v_pd_peak,
        "v_ref_peak": s.v_ref_peak,
        "max_error_allowed": s.max_error_allowed,
        "cam_deviation": s.cam_deviation,
        "gear_ratio": s.gear_ratio,
        "max_current": s.max_current,
        "max_torque": s.max_torque,
        "max_force": s.max_force,
        "checks": checks,
    })
}

fn to_text(source: &str, d: &FpaaDesign, s: &FpaaSolution) -> String {
    let c = &d.controller;
    let mut t = format!(
        "{source}: PD controller K_p = {}, K_d = {} s on a {} Hz CAM clock: feasible\n",
        num(c.kp),
        num(c.kd),
        num(c.clock_hz)
    );
    t.push_str(&format!(
        "CAM gains (seed 002 eq. 10): G = {}, G1 = {}, G2 = {}\n",
        num(s.g),
        num(s.g1),
        num(s.g2)
    ));
    t.push_str(&format!(
        "amplifier: R5/R4 = {} (R4/R5 = {})\n",
        num(s.amplifier_ratio),
        num(1.0 / s.amplifier_ratio)
    ));
    t.push_str(&format!(
        "peaks: |V_PD| = {} V, |V_ref| = {} V; largest admissible |V_s - V_m| = {} V\n",
        num(s.v_pd_peak),
        num(s.v_ref_peak),
        num(s.max_error_allowed)
    ));
    t.push_str(&format!(
        "CAM response vs ideal PD at {} rad/s: relative deviation {}\n",
        num(d.signals.error_frequency),
        num(s.cam_deviation)
    ));
    t.push_str(&format!(
        "force capability: K_g = {}, I_max = {} A, T_max = {} N m, F_max = {} N at {} m\n",
        num(s.gear_ratio),
        num(s.max_current),
        num(s.max_torque),
        num(s.max_force),
        num(d.motor.lever_length)
    ));
    let rows: Vec<Vec<String>> = s
        .checks
        .iter()
        .map(|c| {
            vec![
                c.name.clone(),
                num(c.value),
                num(c.limit),
                c.unit.clone(),
                if c.ok { "ok" } else { "VIOLATED" }.into(),
            ]
        })
        .collect();
    t.push_str("checks (value <= limit):\n");
    t.push_str(&table(
        &["constraint", "value", "limit", "unit", ""].map(String::from),
        &rows,
    ));
    t
}
