//! Analog PD position controller on an FPAA, sized under op-amp voltage limits (seed 002 §5).
//!
//! # The circuit (seed 002 §4.2.2, Figs. 5–6)
//! A SumDiff CAM forms the position error `e = V_s − V_m` (potentiometer voltages, V); a GainHalf
//! CAM of gain `G` delays it by one clock period `1/F_c`; a SumFilt CAM forms
//! `V_PD = G1 e(t) − G2 G e(t − 1/F_c)`. To first order in `1/F_c`,
//! `e(t − 1/F_c) ≈ e(t) − ė(t)/F_c`, so `V_PD ≈ K_p e + K_d ė` with (seed 002 eq. (10))
//!
//! `K_p = G1 − G G2`,  `K_d = G G2 / F_c`.
//!
//! An op-amp stage of gain `R5/R4` then gives the current set-point `V_ref = (R5/R4) V_PD`, so
//! the controller is `C = (R5/R4)(K_p + s K_d)` (eq. (11)).
//!
//! Given `K_p, K_d, F_c`, eq. (10) fixes `G G2 = K_d F_c` and `G1 = K_p + K_d F_c`; the split of
//! `G G2` is free. [`design`] takes `G` from the file if given, else the smallest `G` that keeps
//! `G2` within the CAM gain range (so the GainHalf output `G e` swings least), else `G = 1`.
//! The exact CAM response `G1 − G G2 e^{−jω/F_c}` is compared with `K_p + jωK_d` at the error
//! frequency and the relative deviation is reported (it grows like `K_d ω²/(2 F_c |K(jω)|)`).
//!
//! # The constraints (seed 002 eqs. (12)–(19)), checked in this order
//! With `e_max` the largest `|V_s − V_m|` (V) and `ω_e` the highest frequency of the error
//! (rad/s; 0 for a quasi-static bound), the peak PD output is
//! `|V_PD| = |K_p + jω_e K_d| e_max` (eq. (13), with `s = jω_e`: exact for a sinusoidal error
//! of amplitude `e_max` at `ω_e`, and the worst case over `[0, ω_e]` since `|K(jω)|` grows with ω).
//!
//! 1. eq. (12): the sensor voltages `|V_m|, |V_s| ≤ V_F` (when the sensor range is given);
//! 2. eq. (14): `max|V_ref| ≤ V_ss`, i.e. the current loop's largest set-point `V_ref,max ≤ V_ss`;
//! 3. eqs. (18), (19c): `(R4/R5) V_ref,max ≤ V_F`, so that the full current range is reachable
//!    before the FPAA output saturates (`R4/R5 ≤ 3.3/7.1` in the paper);
//! 4. the CAM gains `G, G1, G2` within the CAM gain range (when given);
//! 5. eq. (12) inside the FPAA: the GainHalf output `G e_max ≤ V_F`;
//! 6. eqs. (12), (13), (19b): `|V_PD| ≤ V_F`;
//! 7. eqs. (14), (19a): `|V_ref| = (R5/R4)|V_PD| ≤ V_ref,max`.
//!
//! The largest admissible error is `e_allow = min(V_F, (R4/R5) V_ref,max)/|K(jω_e)|` (eq. (17)).
//! The default amplifier ratio is `R5/R4 = V_ref,max / V_F`, the smallest allowed by (3), which
//! makes (7) as loose as (6).
//!
//! # Force capability (seed 002 §5.3)
//! `I_max` is the current at `V_ref,max` (given directly, or as the current loop's gain in A/V
//! times `V_ref,max`); `T_max = η K_g K I_max` with the gear ratio `K_g` (the product of the stage
//! ratios, `5 × 14 = 70` for the SRV-02), the torque constant `K` (N·m/A) and an efficiency `η`
//! (default 1, as in the paper); `F_max = T_max / L` at the lever length `L`. An optional required
//! force is checked against `F_max` (8).
//!
//! # Slips in the paper (the code follows the physics)
//! - Eq. (15) is the reciprocal of the gain it describes (error over set-point, not set-point over
//!   error).
//! - Eq. (16) states a consequence of (14), `|V_PD| ≤ (R4/R5) max V_ref`; the design condition
//!   is `(R4/R5) V_ref,max ≤ V_F`, the third line of (19).
//! - The second line of (19) is implied by the first and the third.
//! - `T_max = 70 × 0.00767 × I_max = 1.2 N·m` does not give `I_max`; 1.2 N·m needs
//!   `I_max ≈ 2.24 A` (`examples/fpaa_seed002.toml` uses that value). "AN23E04" is the AN231E04.

use crate::error::{IdentError, Result};
use num_complex::Complex64;
use teleop_lti::error::compact;

/// The gear train: one ratio, or the ratios of the stages (multiplied).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(untagged))]
pub enum Gear {
    /// The overall ratio `K_g`.
    Ratio(f64),
    /// The stage ratios; `K_g` is their product.
    Stages(Vec<f64>),
}

/// The controller section: desired gains and the FPAA clock.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Controller {
    /// Proportional gain `K_p` of the FPAA stage, V/V.
    pub kp: f64,
    /// Derivative gain `K_d` of the FPAA stage, V/(V/s) = s.
    pub kd: f64,
    /// CAM clock frequency `F_c`, Hz.
    pub clock_hz: f64,
    /// The allowed range `[min, max]` of a CAM gain (AnadigmDesigner shows it per CAM); unchecked
    /// when absent. A gain of 0 (an unused input) is always allowed.
    #[cfg_attr(
        feature = "serde",
        serde(default, deserialize_with = "teleop_lti::fixed::option_array")
    )]
    pub gain_range: Option<[f64; 2]>,
    /// The GainHalf gain `G`, if fixed; else chosen (module docs).
    #[cfg_attr(feature = "serde", serde(default))]
    pub gainhalf: Option<f64>,
}

/// Voltage limits.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Rails {
    /// FPAA input/output saturation `V_F`, V (3.3 on the AN231E04 board).
    pub v_f: f64,
    /// Op-amp supply `V_ss`, V (12 in the paper).
    pub v_ss: f64,
    /// Largest current set-point `V_ref,max` the current loop takes, V (7.1 in the paper).
    pub v_ref_max: f64,
}

/// The position-error signal.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Signals {
    /// Largest `|V_s − V_m|`, V (robots at opposite ends of the workspace, or a closed-loop bound).
    pub max_error: f64,
    /// Highest frequency of the error, rad/s (default 0: quasi-static).
    #[cfg_attr(feature = "serde", serde(default))]
    pub error_frequency: f64,
    /// Potentiometer voltage range `[min, max]`, V (checked against `V_F` when given).
    #[cfg_attr(
        feature = "serde",
        serde(default, deserialize_with = "teleop_lti::fixed::option_array")
    )]
    pub sensor_range: Option<[f64; 2]>,
}

/// The op-amp amplifier after the FPAA.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Amplifier {
    /// `R5/R4`; default `V_ref,max / V_F`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub ratio: Option<f64>,
}

/// The motor and its linkage.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Motor {
    /// Torque constant `K`, N·m/A.
    pub torque_constant: f64,
    /// Gear ratio `K_g` or its stages.
    pub gear: Gear,
    /// Motor current at `V_ref,max`, A (give this or `current_gain`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub max_current: Option<f64>,
    /// Current-loop gain, A/V: `I_max = current_gain · V_ref,max` (give this or `max_current`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub current_gain: Option<f64>,
    /// Lever (bar) length `L`, m.
    pub lever_length: f64,
    /// Drive efficiency `η` in (0, 1], default 1.
    #[cfg_attr(feature = "serde", serde(default))]
    pub efficiency: Option<f64>,
    /// Force the task needs at the lever tip, N (checked against `F_max` when given).
    #[cfg_attr(feature = "serde", serde(default))]
    pub required_force: Option<f64>,
}

/// A design problem (the `DESIGN.toml` of `teleop fpaa`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FpaaDesign {
    /// Desired gains and clock.
    pub controller: Controller,
    /// Voltage limits.
    pub rails: Rails,
    /// The error signal.
    pub signals: Signals,
    /// The amplifier (optional section).
    #[cfg_attr(feature = "serde", serde(default))]
    pub amplifier: Amplifier,
    /// The motor.
    pub motor: Motor,
}

/// One checked inequality `value ≤ limit`.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// What is checked, with the seed equation, e.g. `seed 002 eq. (19a): |V_ref| <= V_ref,max`.
    pub name: String,
    /// Left-hand side.
    pub value: f64,
    /// Right-hand side.
    pub limit: f64,
    /// Unit of both.
    pub unit: String,
    /// `value ≤ limit`.
    pub ok: bool,
}

/// A feasible design.
#[derive(Debug, Clone, PartialEq)]
pub struct FpaaSolution {
    /// GainHalf gain `G`.
    pub g: f64,
    /// SumFilt input gain `G1`.
    pub g1: f64,
    /// SumFilt input gain `G2`.
    pub g2: f64,
    /// Amplifier ratio `R5/R4`.
    pub amplifier_ratio: f64,
    /// Peak PD output `|V_PD|`, V.
    pub v_pd_peak: f64,
    /// Peak set-point `|V_ref|`, V.
    pub v_ref_peak: f64,
    /// Largest admissible `|V_s − V_m|` for these gains (eq. (17)), V.
    pub max_error_allowed: f64,
    /// `|G1 − G G2 e^{−jω/F_c} − (K_p + jωK_d)| / |K_p + jωK_d|` at the error frequency.
    pub cam_deviation: f64,
    /// Gear ratio `K_g`.
    pub gear_ratio: f64,
    /// Motor current at `V_ref,max`, A.
    pub max_current: f64,
    /// Largest torque `T_max`, N·m.
    pub max_torque: f64,
    /// Largest force at the lever tip `F_max`, N.
    pub max_force: f64,
    /// Every check, in the order of the module docs (all passed).
    pub checks: Vec<Check>,
}

fn positive(name: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(IdentError::Invalid(format!(
            "{name} must be a positive number, got {x}"
        )))
    }
}

fn non_negative(name: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(IdentError::Invalid(format!(
            "{name} must be a non-negative number, got {x}"
        )))
    }
}

/// Size the controller (module docs) and check every constraint.
///
/// Errors: [`IdentError::Invalid`] for a malformed problem (non-positive clock, rail, length;
/// negative gain; both or neither of `max_current` and `current_gain`, ...);
/// [`IdentError::Infeasible`] naming the first violated constraint, its two sides and the excess.
pub fn design(d: &FpaaDesign) -> Result<FpaaSolution> {
    let c = &d.controller;
    let kp = non_negative("controller.kp", c.kp)?;
    let kd = non_negative("controller.kd", c.kd)?;
    if kp + kd == 0.0 {
        return Err(IdentError::Invalid(
            "controller.kp and controller.kd are both 0: no controller to design".into(),
        ));
    }
    let fc = positive("controller.clock_hz", c.clock_hz)?;
    let v_f = positive("rails.v_f", d.rails.v_f)?;
    let v_ss = positive("rails.v_ss", d.rails.v_ss)?;
    let v_ref_max = positive("rails.v_ref_max", d.rails.v_ref_max)?;
    let e_max = positive("signals.max_error", d.signals.max_error)?;
    let w_e = non_negative("signals.error_frequency", d.signals.error_frequency)?;
    let range = match c.gain_range {
        Some([lo, hi]) => {
            positive("controller.gain_range[0]", lo)?;
            if !(hi.is_finite() && hi >= lo) {
                return Err(IdentError::Invalid(format!(
                    "controller.gain_range must be [min, max] with min <= max, got [{}, {}]",
                    compact(lo),
                    compact(hi)
                )));
            }
            Some((lo, hi))
        }
        None => None,
    };
    let m = &d.motor;
    let k_t = positive("motor.torque_constant", m.torque_constant)?;
    let gear_ratio = match &m.gear {
        Gear::Ratio(r) => positive("motor.gear", *r)?,
        Gear::Stages(s) if s.is_empty() => {
            return Err(IdentError::Invalid(
                "motor.gear has no stages (give a ratio or a list of stage ratios)".into(),
            ))
        }
        Gear::Stages(s) => s
            .iter()
            .enumerate()
            .map(|(i, &r)| positive(&format!("motor.gear[{i}]"), r))
            .product::<Result<f64>>()?,
    };
    let max_current = match (m.max_current, m.current_gain) {
        (Some(i), None) => positive("motor.max_current", i)?,
        (None, Some(g)) => positive("motor.current_gain", g)? * v_ref_max,
        _ => {
            return Err(IdentError::Invalid(
                "give exactly one of motor.max_current (A) and motor.current_gain (A/V)".into(),
            ))
        }
    };
    let lever = positive("motor.lever_length", m.lever_length)?;
    let eta = match m.efficiency {
        Some(e) if e.is_finite() && e > 0.0 && e <= 1.0 => e,
        Some(e) => {
            return Err(IdentError::Invalid(format!(
                "motor.efficiency must be in (0, 1], got {e}"
            )))
        }
        None => 1.0,
    };
    let ratio = match d.amplifier.ratio {
        Some(r) => positive("amplifier.ratio", r)?,
        None => v_ref_max / v_f,
    };

    // eq. (10)
    let prod = kd * fc;
    let g1 = kp + prod;
    let g = match c.gainhalf {
        Some(g) => positive("controller.gainhalf", g)?,
        None => match range {
            Some((lo, hi)) => (prod / hi).max(lo),
            None => 1.0,
        },
    };
    let g2 = prod / g;

    let k_mag = Complex64::new(kp, w_e * kd).norm();
    let cam = Complex64::new(g1, 0.0) - g * g2 * Complex64::from_polar(1.0, -w_e / fc);
    let cam_deviation = (cam - Complex64::new(kp, w_e * kd)).norm() / k_mag;
    let v_pd = k_mag * e_max;
    let v_ref = ratio * v_pd;

    let mut checks = Vec::new();
    let mut check = |name: String, value: f64, limit: f64, unit: &str| {
        checks.push(Check {
            name,
            value,
            limit,
            unit: unit.into(),
            ok: value <= limit * (1.0 + 1e-12),
        });
    };
    if let Some([lo, hi]) = d.signals.sensor_range {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(IdentError::Invalid(format!(
                "signals.sensor_range must be [min, max] with min <= max, got [{}, {}]",
                compact(lo),
                compact(hi)
            )));
        }
        check(
            "seed 002 eq. (12): sensor voltage |V_m|, |V_s| <= V_F".into(),
            lo.abs().max(hi.abs()),
            v_f,
            "V",
        );
    }
    check(
        "seed 002 eq. (14): V_ref,max <= V_ss".into(),
        v_ref_max,
        v_ss,
        "V",
    );
    check(
        "seed 002 eqs. (18), (19c): (R4/R5) V_ref,max <= V_F".into(),
        v_ref_max / ratio,
        v_f,
        "V",
    );
    if let Some((lo, hi)) = range {
        for (name, x) in [("G", g), ("G1", g1), ("G2", g2)] {
            if x != 0.0 {
                check(format!("CAM gain {name} <= the range maximum"), x, hi, "");
                check(
                    format!("the CAM range minimum <= CAM gain {name}"),
                    lo,
                    x,
                    "",
                );
            }
        }
    }
    check(
        "seed 002 eq. (12): GainHalf output |G e| <= V_F".into(),
        g * e_max,
        v_f,
        "V",
    );
    check(
        "seed 002 eqs. (12), (13), (19b): |V_PD| = |K_p + jw K_d| e_max <= V_F".into(),
        v_pd,
        v_f,
        "V",
    );
    check(
        "seed 002 eqs. (14), (19a): |V_ref| = (R5/R4) |V_PD| <= V_ref,max".into(),
        v_ref,
        v_ref_max,
        "V",
    );
    let max_torque = eta * gear_ratio * k_t * max_current;
    let max_force = max_torque / lever;
    if !(max_torque.is_finite() && max_force.is_finite()) {
        // each input is finite, their product is not: no capability to print
        let shown = |x: f64| {
            if x.is_finite() {
                teleop_lti::error::compact(x)
            } else {
                "more than 1.8e308".into()
            }
        };
        return Err(IdentError::Invalid(format!(
            "the force capability overflows: T_max = eta K_g K I_max = {} N m, F_max = T_max / L \
             = {} N at L = {} m (the motor's numbers are beyond any physical drive)",
            shown(max_torque),
            shown(max_force),
            teleop_lti::error::compact(lever)
        )));
    }
    if let Some(f) = m.required_force {
        let f = positive("motor.required_force", f)?;
        check(
            "seed 002 §5.3 force capability: required force <= F_max".into(),
            f,
            max_force,
            "N",
        );
    }
    if let Some(bad) = checks.iter().find(|c| !c.ok) {
        return Err(IdentError::Infeasible {
            constraint: bad.name.clone(),
            value: bad.value,
            limit: bad.limit,
            unit: bad.unit.clone(),
        });
    }
    Ok(FpaaSolution {
        g,
        g1,
        g2,
        amplifier_ratio: ratio,
        v_pd_peak: v_pd,
        v_ref_peak: v_ref,
        max_error_allowed: v_f.min(v_ref_max / ratio) / k_mag,
        cam_deviation,
        gear_ratio,
        max_current,
        max_torque,
        max_force,
        checks,
    })
}
