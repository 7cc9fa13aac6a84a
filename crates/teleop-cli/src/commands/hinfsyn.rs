//! `teleop lti hinfsyn PLANT --nmeas P --ncon M`: H∞ output-feedback synthesis for a generalised
//! plant given as a system file (inputs `[w; u]`, outputs `[z; y]`), by
//! [`teleop_robust::hinfsyn`]. No numerics here.

use crate::error::InputError;
use crate::render::{cjson, complex_list, count, matrix, num};
use crate::sysfile::{self, SystemFile};
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::{json, Value};
use teleop_lti::error::compact;
use teleop_lti::ss::mat_to_rows;
use teleop_lti::Complex64;
use teleop_robust::{hinfsyn as synth, AxisPoles, GenPlant, HinfsynOptions};

/// Arguments of `teleop lti hinfsyn`.
#[derive(Debug, Args)]
pub struct HinfsynArgs {
    /// Generalised plant: a system file (JSON or TOML, `-` for stdin) with inputs [w; u] and
    /// outputs [z; y]
    #[arg(value_name = "PLANT")]
    pub plant: String,
    /// Number of measurements y: the last P outputs of the plant
    #[arg(long, value_name = "P")]
    pub nmeas: usize,
    /// Number of control inputs u: the last M inputs of the plant
    #[arg(long, value_name = "M")]
    pub ncon: usize,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
    /// Relative tolerance of the gamma bisection (0 < TOL < 1)
    #[arg(
        long,
        value_name = "TOL",
        default_value_t = 1e-6,
        allow_hyphen_values = true
    )]
    pub tol: f64,
    /// Design the central controller at this gamma instead of searching for the optimum
    #[arg(long, value_name = "GAMMA", allow_hyphen_values = true)]
    pub gamma: Option<f64>,
    /// Largest gamma tried by the search
    #[arg(
        long,
        value_name = "GAMMA",
        default_value_t = 1e12,
        allow_hyphen_values = true
    )]
    pub gamma_max: f64,
    /// Move plant poles on the imaginary axis (integrators) to lambda - EPS (rad/s) before
    /// synthesis; the shift is reported and the controller checked on the unshifted plant
    #[arg(long, value_name = "EPS", allow_hyphen_values = true)]
    pub shift_axis_poles: Option<f64>,
}

/// A number, or `null` when infinite (JSON has no infinity).
fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn complex_json(v: &[Complex64]) -> Value {
    Value::from(v.iter().map(|&z| cjson(z).to_vec()).collect::<Vec<_>>())
}

/// Check the options, naming the bad one.
fn options(args: &HinfsynArgs) -> Result<HinfsynOptions, InputError> {
    let mut o = HinfsynOptions::default();
    if !(args.tol > 0.0 && args.tol < 1.0) {
        return Err(InputError::new(
            "--tol",
            format!("must lie in (0, 1), got {}", compact(args.tol)),
        ));
    }
    o.rel_tol = args.tol;
    if !(args.gamma_max.is_finite() && args.gamma_max > 0.0) {
        return Err(InputError::new(
            "--gamma-max",
            format!(
                "must be positive and finite, got {}",
                compact(args.gamma_max)
            ),
        ));
    }
    o.gamma_max = args.gamma_max;
    if let Some(g) = args.gamma {
        if !(g.is_finite() && g > 0.0) {
            return Err(InputError::new(
                "--gamma",
                format!("must be positive and finite, got {}", compact(g)),
            ));
        }
        o.gamma = Some(g);
    }
    if let Some(eps) = args.shift_axis_poles {
        if !(eps.is_finite() && eps > 0.0) {
            return Err(InputError::new(
                "--shift-axis-poles",
                format!("must be a positive shift in rad/s, got {}", compact(eps)),
            ));
        }
        o.axis_poles = AxisPoles::Shift { epsilon: eps };
    }
    Ok(o)
}

/// `teleop lti hinfsyn`.
pub fn hinfsyn(args: &HinfsynArgs) -> Result<Output> {
    let opts = options(args)?;
    let system = sysfile::load(&args.plant)?;
    let src = system.source.clone();
    if system.delay.is_some_and(|t| t > 0.0) {
        return Err(InputError::new(
            src.as_str(),
            "hinfsyn needs a delay-free plant (replace the delay by a Pade approximation)",
        )
        .into());
    }
    if !system.domain().is_continuous() {
        return Err(InputError::new(
            src.as_str(),
            format!(
                "hinfsyn needs a continuous-time plant, this one is {}",
                system.domain()
            ),
        )
        .into());
    }
    check_partition(
        &src,
        system.ninputs(),
        system.noutputs(),
        args.ncon,
        args.nmeas,
    )?;
    let ss = system.to_ss()?;
    let plant = GenPlant::new(ss, args.nmeas, args.ncon)?;
    let sol = synth(&plant, &opts)?;
    let d = &sol.diagnostics;
    if !d.closed_loop_hinf.is_finite() {
        // a controller whose closed loop cannot be checked is not a result (e.g. a feedthrough
        // near the top of the f64 range makes the closed-loop norm overflow)
        anyhow::bail!(
            "a controller was found at gamma = {}, but its closed-loop H-infinity norm \
             is beyond the f64 range and cannot be checked against gamma; rescale the plant",
            num(sol.gamma)
        );
    }
    let file = SystemFile::from_ss(&sol.controller);
    let shift_json = match &d.pole_shift {
        Some(s) => json!({"epsilon": s.epsilon, "poles": complex_json(&s.poles)}),
        None => Value::Null,
    };
    let json = json!({
        "gamma": sol.gamma,
        "controller": serde_json::to_value(&file)?,
        "diagnostics": {
            "gamma_opt": d.gamma_opt,
            "gamma_lower": d.gamma_lower,
            "gamma_d": d.gamma_d,
            "iterations": d.steps.len(),
            "spectral_radius_xy": d.spectral_radius,
            "x_residual": d.x_residual,
            "y_residual": d.y_residual,
            "closed_loop_hinf": finite(d.closed_loop_hinf),
            "closed_loop_stable": d.closed_loop_stable,
            "closed_loop_poles": complex_json(&d.closed_loop_poles),
            "pole_shift": shift_json,
            "original_closed_loop_hinf": d.original_closed_loop_hinf.map_or(Value::Null, finite),
        },
    });
    let mut text = format!(
        "{src}: generalised plant, {}, w {}, u {}, z {}, y {}\n",
        count(plant.nstates(), "state"),
        plant.nw(),
        plant.nu(),
        plant.nz(),
        plant.ny()
    );
    if let Some(s) = &d.pole_shift {
        text.push_str(&format!(
            "imaginary-axis poles shifted left by {} rad/s before synthesis:\n{}",
            num(s.epsilon),
            complex_list(&s.poles)
        ));
    }
    match opts.gamma {
        Some(_) => text.push_str(&format!(
            "gamma = {} (fixed; central controller)\n",
            num(sol.gamma)
        )),
        None => text.push_str(&format!(
            "gamma = {} (the controller's level; optimum in ({}, {}], {} gamma values tried)\n",
            num(sol.gamma),
            num(d.gamma_lower),
            num(d.gamma_opt),
            d.steps.len()
        )),
    }
    text.push_str(&format!(
        "closed-loop H-infinity norm: {}\n",
        num(d.closed_loop_hinf)
    ));
    if let Some(h) = d.original_closed_loop_hinf {
        text.push_str(&format!(
            "closed-loop H-infinity norm with the unshifted plant: {}\n",
            num(h)
        ));
    }
    text.push_str(&format!(
        "central controller ({}, inputs y, outputs u):\n",
        count(sol.controller.nstates(), "state")
    ));
    for (name, mat) in [
        ("A", sol.controller.a()),
        ("B", sol.controller.b()),
        ("C", sol.controller.c()),
        ("D", sol.controller.d()),
    ] {
        text.push_str(&format!("{name} =\n{}", matrix(&mat_to_rows(mat))));
    }
    text.push_str(&format!(
        "closed loop: {}\n",
        if d.closed_loop_stable {
            "asymptotically stable"
        } else {
            "NOT stable"
        }
    ));
    Ok(Output { json, text })
}

/// Check `--ncon` against the plant's `inputs` and `--nmeas` against its `outputs`: each
/// must leave at least one exogenous input w / performance output z (shared by `hinfsyn` and
/// `musyn`).
pub(crate) fn check_partition(
    src: &str,
    inputs: usize,
    outputs: usize,
    ncon: usize,
    nmeas: usize,
) -> Result<(), InputError> {
    for (flag, k, total, what) in [
        ("--ncon", ncon, inputs, "inputs"),
        ("--nmeas", nmeas, outputs, "outputs"),
    ] {
        if k == 0 || k >= total {
            return Err(InputError::new(
                flag,
                format!(
                    "must lie between 1 and {} (the plant {src} has {total} {what}, and at least \
                     one must remain for w or z), got {k}",
                    total.saturating_sub(1)
                ),
            ));
        }
    }
    Ok(())
}
