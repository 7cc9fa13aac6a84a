//! The QC scenario file: a user's teleoperation system, TDPO and gear grid as TOML (schema in
//! `docs/commands/qc.md`, example `examples/qc_phantom.toml`).
//!
//! Parsing is strict: unknown keys, missing values, wrong types, non-finite numbers, zero
//! denominators, improper weights, manipulators without mass and non-positive gear ratios or
//! bounds are errors naming the line (where it can be found) and the dotted key
//! ([`teleop_model::scenario::ScenarioError`], the error type of the other scenario files).
//! Units are the user's but must be consistent: forces in N, positions in one length unit (the
//! case study uses mm), time in s.
//!
//! A transfer function is a number (a static gain) or a table `{ num = [...], den = [...] }`
//! (coefficients highest power first, `den` defaults to `[1]`).

use crate::error::QcError;
use crate::model::{Config, ForceError, Gears, Impedance, Manipulator, QcSystem};
use crate::sweep::Grid;
use crate::tdpo::{Measure, Tdpo};
use serde::Deserialize;
use teleop_lti::Tf;
use teleop_model::scenario::line_of;
pub use teleop_model::scenario::ScenarioError;

/// A transfer function as written in the file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum TfValue {
    /// A static gain.
    Gain(f64),
    /// `num/den`, highest power first.
    Tf(TfFields),
}

/// The table form of a transfer function, `{ num = [..], den = [..] }`; any other key (a
/// misspelt `den`, say) is an error rather than a silently static gain.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TfFields {
    /// Numerator.
    pub num: Vec<f64>,
    /// Denominator (`[1]` when absent).
    pub den: Option<Vec<f64>>,
}

/// `[master]` / `[slave]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeviceSpec {
    /// Nominal model, end-point force to position, at gear ratio 1.
    pub plant: TfValue,
    /// Multiplicative uncertainty weight (optional).
    pub uncertainty: Option<TfValue>,
    /// Friction weight at the actuator, N.
    pub friction: TfValue,
    /// Position-sensor noise weight (length unit).
    pub position_noise: TfValue,
    /// Force-sensor noise weight, N (used when the configuration reads the sensor).
    pub force_noise: TfValue,
    /// Control-effort weight, 1/N.
    pub control_weight: TfValue,
    /// `"actuator"` (default: an encoder behind the gear) or `"endpoint"`.
    pub sensor: Option<String>,
    /// Where the friction acts: `"actuator"` (default: `N d₁` at the end point) or
    /// `"endpoint"` (`d₁`).
    pub friction_at: Option<String>,
    /// Where the uncertainty acts: `"net"` (default: on the net force into the mechanism, eq.
    /// (1) read literally) or `"actuator"` (on the actuator's force).
    pub uncertainty_at: Option<String>,
    /// `true`: `plant` is the model at gear ratio 1 with its inertia on the motor side, so the
    /// end-point model is `plant / N²`; `false` (default): `plant` is the end-point model at
    /// every gear ratio.
    pub reflected_inertia: Option<bool>,
}

/// `[human]` / `[environment]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceSpec {
    /// Nominal impedance, force per position.
    pub impedance: TfValue,
    /// Unit-size uncertainty shape (default 1).
    pub uncertainty: Option<TfValue>,
}

/// `[weights]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsSpec {
    /// `W_τh`, the human's active force shape, N.
    pub human_force: TfValue,
    /// `W̃₁`, unit-size force-error weight.
    pub force: TfValue,
    /// `W̃₂`, unit-size position-error weight.
    pub position: TfValue,
    /// `"human"` (τ_h − τ_e, default) or `"actuator"` (N_m u_m − τ_e).
    pub force_error: Option<String>,
}

/// `[tdpo]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TdpoSpec {
    /// β′₁.
    pub beta1: f64,
    /// β′₂.
    pub beta2: f64,
    /// β′_zh.
    pub beta_zh: f64,
    /// β′_ze.
    pub beta_ze: f64,
    /// Priority order (default `["force", "position"]`).
    pub priority: Option<Vec<String>>,
}

/// `[grid]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Master gear ratios.
    pub nm: Vec<f64>,
    /// Slave gear ratios.
    pub ns: Vec<f64>,
    /// Configurations (default all four).
    pub configs: Option<Vec<String>>,
}

/// The file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QcScenarioFile {
    /// Free text.
    pub name: Option<String>,
    /// The master device.
    pub master: DeviceSpec,
    /// The slave manipulator.
    pub slave: DeviceSpec,
    /// The human.
    pub human: ImpedanceSpec,
    /// The environment.
    pub environment: ImpedanceSpec,
    /// The weights.
    pub weights: WeightsSpec,
    /// The TDPO.
    pub tdpo: TdpoSpec,
    /// The grid (default: N_m = N_s = 1, all configurations).
    pub grid: Option<GridSpec>,
}

/// A parsed and validated QC scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct QcScenario {
    /// Free text.
    pub name: String,
    /// The system.
    pub system: QcSystem,
    /// The TDPO.
    pub tdpo: Tdpo,
    /// The priority order.
    pub priority: Vec<Measure>,
    /// The grid.
    pub grid: Grid,
}

struct Ctx<'a> {
    src: &'a str,
}

impl Ctx<'_> {
    fn err(&self, table: &str, key: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            line: line_of(self.src, Some(table), Some(key)),
            key: format!("{table}.{key}"),
            message: message.into(),
        }
    }

    fn tf(&self, table: &str, key: &str, v: &TfValue) -> Result<Tf, ScenarioError> {
        let (num, den) = match v {
            TfValue::Gain(k) => (vec![*k], vec![1.0]),
            TfValue::Tf(TfFields { num, den }) => {
                (num.clone(), den.clone().unwrap_or_else(|| vec![1.0]))
            }
        };
        if num.is_empty() || den.is_empty() {
            return Err(self.err(table, key, "num and den need at least one coefficient"));
        }
        if num.iter().chain(den.iter()).any(|x| !x.is_finite()) {
            return Err(self.err(table, key, "coefficients must be finite numbers"));
        }
        Tf::continuous(&num, &den).map_err(|e| self.err(table, key, e.to_string()))
    }

    fn device(&self, table: &str, d: &DeviceSpec) -> Result<Manipulator, ScenarioError> {
        let place = |key: &str, v: Option<&str>, default: bool, other: &str| match v {
            None => Ok(default),
            Some("actuator") => Ok(true),
            Some(o) if o == other => Ok(false),
            Some(o) => Err(self.err(
                table,
                key,
                format!("must be \"actuator\" or \"{other}\", got {o:?}"),
            )),
        };
        let sensor_at_actuator = place("sensor", d.sensor.as_deref(), true, "endpoint")?;
        let friction_at_actuator =
            place("friction_at", d.friction_at.as_deref(), true, "endpoint")?;
        let uncertainty_at_actuator =
            place("uncertainty_at", d.uncertainty_at.as_deref(), false, "net")?;
        Ok(Manipulator {
            plant: self.tf(table, "plant", &d.plant)?,
            uncertainty: d
                .uncertainty
                .as_ref()
                .map(|u| self.tf(table, "uncertainty", u))
                .transpose()?,
            friction: self.tf(table, "friction", &d.friction)?,
            position_noise: self.tf(table, "position_noise", &d.position_noise)?,
            force_noise: self.tf(table, "force_noise", &d.force_noise)?,
            control_weight: self.tf(table, "control_weight", &d.control_weight)?,
            sensor_at_actuator,
            friction_at_actuator,
            uncertainty_at_actuator,
            reflected_inertia: d.reflected_inertia.unwrap_or(false),
        })
    }

    fn impedance(&self, table: &str, z: &ImpedanceSpec) -> Result<Impedance, ScenarioError> {
        Ok(Impedance {
            nominal: self.tf(table, "impedance", &z.impedance)?,
            uncertainty: match &z.uncertainty {
                Some(u) => self.tf(table, "uncertainty", u)?,
                None => Tf::continuous(&[1.0], &[1.0]).expect("unit gain"),
            },
        })
    }
}

/// Where a model error's field lives in the file: `master.plant` → (`master`, `plant`).
fn field_location(field: &str) -> (&'static str, &'static str) {
    const MAP: [(&str, &str, &str); 15] = [
        ("master.plant", "master", "plant"),
        ("master.uncertainty", "master", "uncertainty"),
        ("master.friction", "master", "friction"),
        ("master.position_noise", "master", "position_noise"),
        ("master.force_noise", "master", "force_noise"),
        ("master.control_weight", "master", "control_weight"),
        ("slave.plant", "slave", "plant"),
        ("slave.uncertainty", "slave", "uncertainty"),
        ("slave.friction", "slave", "friction"),
        ("slave.position_noise", "slave", "position_noise"),
        ("slave.force_noise", "slave", "force_noise"),
        ("slave.control_weight", "slave", "control_weight"),
        ("human.nominal", "human", "impedance"),
        ("environment.nominal", "environment", "impedance"),
        ("force_weight", "weights", "force"),
    ];
    for (f, t, k) in MAP {
        if f == field {
            return (t, k);
        }
    }
    match field {
        "position_weight" => ("weights", "position"),
        "human_force" => ("weights", "human_force"),
        "human.uncertainty" => ("human", "uncertainty"),
        "environment.uncertainty" => ("environment", "uncertainty"),
        _ => ("", ""),
    }
}

impl QcScenario {
    /// Parse and validate a QC scenario from TOML text.
    pub fn parse(src: &str) -> Result<QcScenario, ScenarioError> {
        let f: QcScenarioFile =
            toml::from_str(src).map_err(|e| ScenarioError::from_toml(src, &e))?;
        let cx = Ctx { src };
        let force_error = match f.weights.force_error.as_deref() {
            None | Some("human") => ForceError::Human,
            Some("actuator") => ForceError::Actuator,
            Some(o) => {
                return Err(cx.err(
                    "weights",
                    "force_error",
                    format!("must be \"human\" or \"actuator\", got {o:?}"),
                ))
            }
        };
        let system = QcSystem {
            master: cx.device("master", &f.master)?,
            slave: cx.device("slave", &f.slave)?,
            human: cx.impedance("human", &f.human)?,
            environment: cx.impedance("environment", &f.environment)?,
            human_force: cx.tf("weights", "human_force", &f.weights.human_force)?,
            force_weight: cx.tf("weights", "force", &f.weights.force)?,
            position_weight: cx.tf("weights", "position", &f.weights.position)?,
            force_error,
        };
        let t = &f.tdpo;
        for (v, k) in [
            (t.beta1, "beta1"),
            (t.beta2, "beta2"),
            (t.beta_zh, "beta_zh"),
            (t.beta_ze, "beta_ze"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(cx.err(
                    "tdpo",
                    k,
                    format!(
                        "must be positive and finite, got {}",
                        teleop_lti::error::compact(v)
                    ),
                ));
            }
        }
        let tdpo = Tdpo {
            b1: t.beta1,
            b2: t.beta2,
            bzh: t.beta_zh,
            bze: t.beta_ze,
        };
        let priority = match &t.priority {
            None => vec![Measure::Force, Measure::Position],
            Some(list) => {
                let mut out = Vec::new();
                for name in list {
                    let m = Measure::parse(name).ok_or_else(|| {
                        cx.err(
                            "tdpo",
                            "priority",
                            format!(
                                "unknown measure {name:?} (known: force, position, human, \
                                 environment)"
                            ),
                        )
                    })?;
                    if out.contains(&m) {
                        return Err(cx.err("tdpo", "priority", format!("{name:?} listed twice")));
                    }
                    out.push(m);
                }
                if out.is_empty() {
                    return Err(cx.err("tdpo", "priority", "needs at least one measure"));
                }
                out
            }
        };
        let grid = match &f.grid {
            None => Grid {
                configs: Config::ALL.to_vec(),
                nm: vec![1.0],
                ns: vec![1.0],
            },
            Some(g) => {
                for (list, k) in [(&g.nm, "nm"), (&g.ns, "ns")] {
                    if list.is_empty() {
                        return Err(cx.err("grid", k, "needs at least one gear ratio"));
                    }
                    if let Some(bad) = list.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                        return Err(cx.err(
                            "grid",
                            k,
                            format!(
                                "gear ratios must be positive and finite, got {}",
                                teleop_lti::error::compact(*bad)
                            ),
                        ));
                    }
                    // a repeated ratio is the same cell (and the same cell file) twice
                    if let Some(dup) = list
                        .iter()
                        .enumerate()
                        .find(|&(i, x)| list[..i].contains(x))
                    {
                        return Err(cx.err(
                            "grid",
                            k,
                            format!(
                                "gear ratio {} is listed twice: each ratio must appear once",
                                teleop_lti::error::compact(*dup.1)
                            ),
                        ));
                    }
                }
                let configs = match &g.configs {
                    None => Config::ALL.to_vec(),
                    Some(names) => names
                        .iter()
                        .map(|n| {
                            Config::parse(n).ok_or_else(|| {
                                cx.err(
                                    "grid",
                                    "configs",
                                    format!(
                                        "unknown configuration {n:?} (known: FSLAVE, FBOTH, \
                                         FNONE, FMASTER)"
                                    ),
                                )
                            })
                        })
                        .collect::<Result<Vec<_>, _>>()?,
                };
                if configs.is_empty() {
                    return Err(cx.err("grid", "configs", "needs at least one configuration"));
                }
                Grid {
                    configs,
                    nm: g.nm.clone(),
                    ns: g.ns.clone(),
                }
            }
        };
        // the model's own checks (properness, relative degree), with the key's line
        system
            .plant(
                Config::FBoth,
                Gears {
                    nm: grid.nm[0],
                    ns: grid.ns[0],
                },
            )
            .map_err(|e| match &e {
                QcError::Invalid { field, reason } => {
                    let (t, k) = field_location(field);
                    if t.is_empty() {
                        ScenarioError {
                            line: None,
                            key: field.clone(),
                            message: reason.clone(),
                        }
                    } else {
                        cx.err(t, k, reason.clone())
                    }
                }
                other => ScenarioError {
                    line: None,
                    key: String::new(),
                    message: format!("the system cannot be built: {other}"),
                },
            })?;
        Ok(QcScenario {
            name: f.name.unwrap_or_default(),
            system,
            tdpo,
            priority,
            grid,
        })
    }
}
