//! The `[uncertainty]` section of a scenario file: which model parameters are uncertain and by
//! how much, and which model transfers carry complex dynamic (multiplicative) uncertainty
//! (documented in `docs/scenario.md`).
//!
//! ```toml
//! [uncertainty]
//! m_n = { percent = 20 }          # m_n = 0.02 kg ± 20 %
//! k_e = { range = [5.0, 20.0] }   # k_e anywhere in [5, 20] N/m (nominal 10 inside)
//!
//! [uncertainty.dynamic.env]       # Z_e = Ẑ_e (1 + W Δ), ‖Δ‖∞ ≤ 1 (seed 003 eq. (5))
//! on = "environment"
//! weight = 0.5                    # 50 % at every frequency
//!
//! [uncertainty.dynamic.nov]       # G_n = Ĝ_n (1 + W Δ)
//! on = "novice"
//! weight = { low = 0.1, high = 0.4, corner_hz = [1.0, 4.0] }
//! ```
//!
//! Each key is a parameter of the scenario's model, named as in its table; the group
//! (operator, novice, environment, devices) is implied by the parameter ([`parameters`]). The
//! nominal value is the one in the model's table. A parameter's range becomes a normalised
//! real scalar δ ∈ [−1, 1] through the bilinear map of [`teleop_robust::uncertain`].
//!
//! `[uncertainty.dynamic.<name>]` declares a complex dynamic block ([`DynamicSpec`]) on one of
//! the model transfers of [`dynamic_targets`] — the novice's G_n, the environment impedance
//! Z_e, the operator's body, the slave device — with a weight W(s) that is a constant, a
//! transfer `{ num = [...], den = [...] }` (stable, proper) or a first-order shelf
//! `{ low, high, corner_hz = [f1, f2] }` ([`teleop_robust::dynamic::shelf_weight`]).
//!
//! Validation (errors name the line and the key `uncertainty.<name>`, or
//! `uncertainty.dynamic.<name>.<key>`): unknown keys inside an entry; a name that is not a
//! parameter of the system kind; both or neither of `percent` and `range`; a percent that is
//! not finite and > 0; a nominal value 0 with a percent; a range that is not finite or does not
//! contain the nominal value strictly inside; for a dynamic block, an `on` that is not a target
//! of the system kind or is taken by another block, an unknown `kind` (or `additive` where
//! the target has no input signal for it), a
//! block name that is not `[A-Za-z0-9_]+` or is a parameter's name, and a weight that is not
//! exactly one of the three forms, not finite, improper, unstable or zero.

use crate::scenario::{line_of, Scenario, ScenarioError, SystemKind};
use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use teleop_lti::Tf;
use teleop_robust::dynamic::{constant_weight, shelf_weight, DynamicKind, UncertainDynamic};
use teleop_robust::UncertainReal;

/// One entry of `[uncertainty]`: exactly one of `percent` and `range`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamSpec {
    /// ± percent of the nominal value (> 0).
    pub percent: Option<f64>,
    /// `[lo, hi]`, containing the nominal value strictly inside.
    pub range: Option<[f64; 2]>,
}

/// The `[uncertainty]` table: parameter name → its variation, and the dynamic blocks of
/// `[uncertainty.dynamic.<name>]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UncertaintySpec {
    /// Uncertain real parameters: name → variation.
    pub params: BTreeMap<String, ParamSpec>,
    /// Complex dynamic blocks: block name → its declaration.
    pub dynamic: BTreeMap<String, DynamicSpec>,
}

impl UncertaintySpec {
    /// Whether the table declares nothing.
    pub fn is_empty(&self) -> bool {
        self.params.is_empty() && self.dynamic.is_empty()
    }
}

impl<'de> Deserialize<'de> for UncertaintySpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = UncertaintySpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a table of uncertain parameters and [uncertainty.dynamic.<name>] blocks",
                )
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = UncertaintySpec::default();
                while let Some(key) = map.next_key::<String>()? {
                    if key == "dynamic" {
                        out.dynamic = map.next_value()?;
                    } else {
                        let v: ParamSpec = map.next_value()?;
                        out.params.insert(key, v);
                    }
                }
                Ok(out)
            }
        }
        d.deserialize_map(V)
    }
}

impl Serialize for UncertaintySpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let extra = usize::from(!self.dynamic.is_empty());
        let mut m = s.serialize_map(Some(self.params.len() + extra))?;
        for (k, v) in &self.params {
            m.serialize_entry(k, v)?;
        }
        if !self.dynamic.is_empty() {
            m.serialize_entry("dynamic", &self.dynamic)?;
        }
        m.end()
    }
}

/// One `[uncertainty.dynamic.<name>]` block: `G = Ĝ (1 + W Δ)`, ‖Δ‖∞ ≤ 1, on the transfer `on`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicSpec {
    /// The model transfer it is on ([`dynamic_targets`]).
    pub on: String,
    /// `multiplicative` (the default; G = Ĝ(1 + WΔ), for SISO transfers input and output
    /// multiplicative are the same set), `inverse_multiplicative` (G = Ĝ(1 + WΔ)⁻¹) or
    /// `additive` (G = Ĝ + WΔ; on the targets with [`DynamicTarget::additive`]).
    #[serde(default)]
    pub kind: Option<String>,
    /// The weight W(s).
    pub weight: WeightSpec,
}

/// The weight of a dynamic block: a constant (`weight = 0.5`) or a table
/// (`{ num, den }` or `{ low, high, corner_hz }`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum WeightSpec {
    /// W = constant.
    Constant(f64),
    /// A transfer or a shelf.
    Table(WeightTable),
}

/// The table form of a weight: exactly one of `{ num, den }` (coefficients highest power
/// first) and `{ low, high, corner_hz }`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightTable {
    /// Numerator of W(s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub num: Option<Vec<f64>>,
    /// Denominator of W(s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub den: Option<Vec<f64>>,
    /// The shelf's low-frequency level.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub low: Option<f64>,
    /// The shelf's high-frequency level (= low·f2/f1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub high: Option<f64>,
    /// The shelf's corner frequencies [f1, f2], Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corner_hz: Option<[f64; 2]>,
}

impl<'de> Deserialize<'de> for WeightSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = WeightSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a number or a table { num = [...], den = [...] } or { low, high, corner_hz }",
                )
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<WeightSpec, E> {
                Ok(WeightSpec::Constant(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<WeightSpec, E> {
                Ok(WeightSpec::Constant(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<WeightSpec, E> {
                Ok(WeightSpec::Constant(v as f64))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<WeightSpec, A::Error> {
                WeightTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(WeightSpec::Table)
            }
        }
        d.deserialize_any(V)
    }
}

impl WeightSpec {
    /// The weight as a checked transfer function (errors say what is wrong).
    pub fn to_tf(&self) -> Result<Tf, String> {
        let w = match self {
            WeightSpec::Constant(v) => constant_weight(*v).map_err(|e| e.to_string())?,
            WeightSpec::Table(t) => match t {
                WeightTable {
                    num: Some(n),
                    den: Some(d),
                    low: None,
                    high: None,
                    corner_hz: None,
                } => {
                    teleop_lti::limits::check_coefficients(n.len().max(d.len()))
                        .map_err(|e| format!("num or den has {e}"))?;
                    let w = Tf::continuous(n, d).map_err(|e| {
                        format!("num = {n:?}, den = {d:?} is not a transfer function: {e}")
                    })?;
                    teleop_robust::dynamic::check_weight(&w).map_err(|e| e.to_string())?;
                    w
                }
                WeightTable {
                    num: None,
                    den: None,
                    low: Some(lo),
                    high: Some(hi),
                    corner_hz: Some(c),
                } => shelf_weight(*lo, *hi, *c).map_err(|e| e.to_string())?,
                _ => {
                    return Err(
                        "give a number, { num = [...], den = [...] } or { low = L, high = H, \
                         corner_hz = [f1, f2] } (exactly the keys of one form)"
                            .into(),
                    )
                }
            },
        };
        Ok(w)
    }
}

/// A model transfer that may carry a dynamic block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DynamicTarget {
    /// Its name, the value of `on`.
    pub name: &'static str,
    /// The group it belongs to.
    pub group: ParamGroup,
    /// The transfer, for documentation and reports.
    pub transfer: &'static str,
    /// How many channels the scalar Δ acts on in the pulled-out loop (2: a position and its
    /// velocity).
    pub repeat: usize,
    /// Whether the additive kind is available (it needs the transfer's input as a signal of
    /// the diagram: not on a body's position output, whose velocity would need ẇ).
    pub additive: bool,
}

/// The dynamic-block targets of the human kind (seed 000 eqs (1)–(3)).
pub const HUMAN_DYNAMIC: [DynamicTarget; 3] = [
    DynamicTarget {
        name: "operator",
        group: ParamGroup::Operator,
        transfer: "P_o = 1/(m_o s^2 + b_o s), force f_h + f_o -> x_o (seed 000 eq. (3))",
        repeat: 1,
        additive: false,
    },
    DynamicTarget {
        name: "novice",
        group: ParamGroup::Novice,
        transfer: "G_n = (b_n s + k_n)/(m_n s^2 + b_n s + k_n), x_nu -> x_n (seed 000 eq. (1))",
        repeat: 2,
        additive: true,
    },
    DynamicTarget {
        name: "environment",
        group: ParamGroup::Environment,
        transfer: "Z_e = b_e + k_e/s, v_n -> -f_n (seed 000 eq. (2))",
        repeat: 1,
        additive: true,
    },
];

/// The dynamic-block targets of the robot kind (PEB, DFR; seed 003 eqs (2), (5)).
pub const ROBOT_DYNAMIC: [DynamicTarget; 2] = [
    DynamicTarget {
        name: "slave",
        group: ParamGroup::Devices,
        transfer: "P_s = 1/(m_s s^2 + b_s s), force on the slave -> x_s (seed 003 eq. (2))",
        repeat: 1,
        additive: false,
    },
    DynamicTarget {
        name: "environment",
        group: ParamGroup::Environment,
        transfer: "Z_e = b_e + k_e/s, v_s -> environment force (seed 003 eq. (5))",
        repeat: 1,
        additive: true,
    },
];

/// The transfers of a system kind that may carry a dynamic block.
pub fn dynamic_targets(kind: SystemKind) -> &'static [DynamicTarget] {
    match kind {
        SystemKind::Human => &HUMAN_DYNAMIC,
        SystemKind::Robot => &ROBOT_DYNAMIC,
    }
}

/// The target `on` of a system kind.
pub fn dynamic_target(kind: SystemKind, on: &str) -> Option<DynamicTarget> {
    dynamic_targets(kind).iter().copied().find(|t| t.name == on)
}

/// The declared dynamic blocks of a validated scenario, in the order of
/// [`dynamic_targets`] (empty without `[uncertainty.dynamic]`).
pub fn uncertain_dynamics(s: &Scenario) -> Result<Vec<UncertainDynamic>, String> {
    let Some(spec) = &s.uncertainty else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for t in dynamic_targets(s.system) {
        for (name, d) in &spec.dynamic {
            if d.on == t.name {
                let w = d.weight.to_tf()?;
                let kind = d
                    .kind
                    .as_deref()
                    .map_or(Some(DynamicKind::Multiplicative), DynamicKind::parse)
                    .ok_or_else(|| format!("unknown kind {:?}", d.kind))?;
                out.push(
                    UncertainDynamic::new(name, t.name, w)
                        .map_err(|e| e.to_string())?
                        .with_repeat(t.repeat)
                        .with_kind(kind),
                );
            }
        }
    }
    Ok(out)
}

fn validate_dynamic(s: &Scenario, src: &str, spec: &UncertaintySpec) -> Result<(), ScenarioError> {
    let mut taken: BTreeMap<&str, &str> = BTreeMap::new();
    for (name, d) in &spec.dynamic {
        let table = format!("uncertainty.dynamic.{name}");
        let err = |key: &str, message: String| ScenarioError {
            line: line_of(src, Some(&table), Some(key))
                .or_else(|| line_of(src, Some("uncertainty.dynamic"), Some(name))),
            key: format!("{table}.{key}"),
            message,
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(ScenarioError {
                line: line_of(src, Some(&table), None),
                key: format!("[{table}]"),
                message: "a block name is letters, digits and _ only".into(),
            });
        }
        if parameter(s.system, name).is_some() {
            return Err(ScenarioError {
                line: line_of(src, Some(&table), None),
                key: format!("[{table}]"),
                message: format!(
                    "{name} is a parameter's name; name the dynamic block differently (its Δ \
                     channels are w_{name}, z_{name})"
                ),
            });
        }
        let Some(t) = dynamic_target(s.system, &d.on) else {
            let known: Vec<&str> = dynamic_targets(s.system).iter().map(|t| t.name).collect();
            return Err(err(
                "on",
                format!(
                    "{:?} is not a transfer that can carry dynamic uncertainty for system \
                     \"{}\" (expected one of {})",
                    d.on,
                    s.system.name(),
                    known.join(", ")
                ),
            ));
        };
        if let Some(other) = taken.insert(t.name, name) {
            return Err(err(
                "on",
                format!(
                    "the block {other} is already on {}: one block per transfer",
                    t.name
                ),
            ));
        }
        if let Some(k) = &d.kind {
            match DynamicKind::parse(k) {
                None => {
                    return Err(err(
                        "kind",
                        format!(
                            "unknown kind {k:?} (expected \"multiplicative\", \
                             \"inverse_multiplicative\" or \"additive\")"
                        ),
                    ))
                }
                Some(DynamicKind::Additive) if !t.additive => {
                    return Err(err(
                        "kind",
                        format!(
                            "additive uncertainty is not available on {} (use multiplicative or \
                             inverse_multiplicative)",
                            t.name
                        ),
                    ))
                }
                Some(_) => {}
            }
        }
        d.weight.to_tf().map_err(|m| err("weight", m))?;
    }
    Ok(())
}

/// The group of an uncertain parameter (the columns of seed 000 Table IV).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamGroup {
    /// The operator (seed 000 eqs (3)–(6)) or, robot kind, the operator's arm Z_h.
    Operator,
    /// The novice (seed 000 eq. (1)).
    Novice,
    /// The environment Z_e.
    Environment,
    /// The master and slave devices (robot kind).
    Devices,
}

impl ParamGroup {
    /// The name as printed (`operator`, `novice`, `environment`, `devices`).
    pub fn name(self) -> &'static str {
        match self {
            ParamGroup::Operator => "operator",
            ParamGroup::Novice => "novice",
            ParamGroup::Environment => "environment",
            ParamGroup::Devices => "devices",
        }
    }
}

/// A model parameter that may be declared uncertain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamInfo {
    /// Its name, as in its table.
    pub name: &'static str,
    /// The table it lives in.
    pub table: &'static str,
    /// Its group.
    pub group: ParamGroup,
}

const fn info(name: &'static str, table: &'static str, group: ParamGroup) -> ParamInfo {
    ParamInfo { name, table, group }
}

/// The parameters of the human kind (seed 000 Table I), in the order of Table IV.
pub const HUMAN_PARAMETERS: [ParamInfo; 10] = [
    info("k_e", "environment", ParamGroup::Environment),
    info("b_e", "environment", ParamGroup::Environment),
    info("k_n", "novice", ParamGroup::Novice),
    info("b_n", "novice", ParamGroup::Novice),
    info("m_n", "novice", ParamGroup::Novice),
    info("m_o", "operator", ParamGroup::Operator),
    info("b_o", "operator", ParamGroup::Operator),
    info("k_a", "operator", ParamGroup::Operator),
    info("k_o1", "operator", ParamGroup::Operator),
    info("k_o2", "operator", ParamGroup::Operator),
];

/// The parameters of the robot kind (PEB, DFR).
pub const ROBOT_PARAMETERS: [ParamInfo; 9] = [
    info("k_e", "environment", ParamGroup::Environment),
    info("b_e", "environment", ParamGroup::Environment),
    info("m_m", "master_slave", ParamGroup::Devices),
    info("b_m", "master_slave", ParamGroup::Devices),
    info("m_s", "master_slave", ParamGroup::Devices),
    info("b_s", "master_slave", ParamGroup::Devices),
    info("m_h", "human", ParamGroup::Operator),
    info("b_h", "human", ParamGroup::Operator),
    info("k_h", "human", ParamGroup::Operator),
];

/// The parameters that can be uncertain for a system kind.
pub fn parameters(kind: SystemKind) -> &'static [ParamInfo] {
    match kind {
        SystemKind::Human => &HUMAN_PARAMETERS,
        SystemKind::Robot => &ROBOT_PARAMETERS,
    }
}

/// The parameter `name` of a system kind.
pub fn parameter(kind: SystemKind, name: &str) -> Option<ParamInfo> {
    parameters(kind).iter().copied().find(|p| p.name == name)
}

/// The value of parameter `name` in the scenario's tables (`None` if the table is absent or
/// the name unknown).
pub fn nominal_value(s: &Scenario, name: &str) -> Option<f64> {
    let op = s.operator;
    let nov = s.novice;
    let env = s.environment;
    let ms = s.master_slave;
    let h = s.human;
    Some(match name {
        "m_o" => op?.m_o,
        "b_o" => op?.b_o,
        "k_o1" => op?.k_o1,
        "k_o2" => op?.k_o2,
        "k_a" => op?.k_a,
        "m_n" => nov?.m_n,
        "b_n" => nov?.b_n,
        "k_n" => nov?.k_n,
        "k_e" => env?.k_e,
        "b_e" => env?.b_e,
        "m_m" => ms?.m_m,
        "b_m" => ms?.b_m,
        "m_s" => ms?.m_s,
        "b_s" => ms?.b_s,
        "m_h" => h?.m_h,
        "b_h" => h?.b_h,
        "k_h" => h?.k_h,
        _ => return None,
    })
}

/// Set parameter `name` to `value` in the scenario's tables; false if it has no such
/// parameter.
pub fn set_value(s: &mut Scenario, name: &str, value: f64) -> bool {
    macro_rules! set {
        ($table:ident . $field:ident) => {
            match s.$table.as_mut() {
                Some(t) => {
                    t.$field = value;
                    true
                }
                None => false,
            }
        };
    }
    match name {
        "m_o" => set!(operator.m_o),
        "b_o" => set!(operator.b_o),
        "k_o1" => set!(operator.k_o1),
        "k_o2" => set!(operator.k_o2),
        "k_a" => set!(operator.k_a),
        "m_n" => set!(novice.m_n),
        "b_n" => set!(novice.b_n),
        "k_n" => set!(novice.k_n),
        "k_e" => set!(environment.k_e),
        "b_e" => set!(environment.b_e),
        "m_m" => set!(master_slave.m_m),
        "b_m" => set!(master_slave.b_m),
        "m_s" => set!(master_slave.m_s),
        "b_s" => set!(master_slave.b_s),
        "m_h" => set!(human.m_h),
        "b_h" => set!(human.b_h),
        "k_h" => set!(human.k_h),
        _ => false,
    }
}

/// The declared uncertain parameters of a validated scenario, in the order of
/// [`parameters`] (empty without `[uncertainty]`).
pub fn uncertain_parameters(s: &Scenario) -> Result<Vec<UncertainReal>, String> {
    let Some(spec) = &s.uncertainty else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for p in parameters(s.system) {
        if let Some(e) = spec.params.get(p.name) {
            out.push(to_uncertain(s, p.name, e)?);
        }
    }
    Ok(out)
}

fn to_uncertain(s: &Scenario, name: &str, e: &ParamSpec) -> Result<UncertainReal, String> {
    let nominal = nominal_value(s, name).ok_or_else(|| {
        let table = parameter(s.system, name).map_or("?", |p| p.table);
        format!("the scenario has no [{table}] table to take the nominal {name} from")
    })?;
    let r = match (e.percent, e.range) {
        (Some(p), None) => UncertainReal::percent(name, nominal, p),
        (None, Some([lo, hi])) => UncertainReal::range(name, nominal, lo, hi),
        (Some(_), Some(_)) => return Err("give either percent or range, not both".into()),
        (None, None) => return Err("give percent = P or range = [lo, hi]".into()),
    };
    r.map_err(|e| {
        let m = e.to_string();
        m.strip_prefix(&format!("{name}: "))
            .unwrap_or(&m)
            .to_string()
    })
}

/// The checks of `[uncertainty]` against the rest of the scenario (called from
/// [`Scenario::validate`]); `src` is the file text, for line numbers.
pub fn validate_uncertainty(s: &Scenario, src: &str) -> Result<(), ScenarioError> {
    let Some(spec) = &s.uncertainty else {
        return Ok(());
    };
    let err = |key: &str, message: String| ScenarioError {
        line: line_of(src, Some("uncertainty"), Some(key)),
        key: format!("uncertainty.{key}"),
        message,
    };
    if spec.is_empty() {
        return Err(ScenarioError {
            line: line_of(src, Some("uncertainty"), None),
            key: "[uncertainty]".into(),
            message: "the table names no parameter and no dynamic block".into(),
        });
    }
    validate_dynamic(s, src, spec)?;
    for (name, e) in &spec.params {
        if parameter(s.system, name).is_none() {
            let known: Vec<&str> = parameters(s.system).iter().map(|p| p.name).collect();
            return Err(err(
                name,
                format!(
                    "unknown parameter for system \"{}\" (expected one of {})",
                    s.system.name(),
                    known.join(", ")
                ),
            ));
        }
        to_uncertain(s, name, e).map_err(|m| err(name, m))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example Table I PFPF scenario (`examples/human_pfpf.toml`) with an uncertainty section.
    fn base() -> String {
        format!(
            "{}\n[uncertainty]\nm_n = {{ percent = 20 }}\nk_e = {{ range = [5.0, 20.0] }}\n",
            include_str!("../../../examples/human_pfpf.toml")
        )
    }

    #[test]
    fn a_declared_uncertainty_parses_in_model_order() {
        let s = Scenario::parse(&base()).unwrap();
        let u = uncertain_parameters(&s).unwrap();
        assert_eq!(u.len(), 2);
        assert_eq!((u[0].name.as_str(), u[0].lo, u[0].hi), ("k_e", 5.0, 20.0));
        assert_eq!(u[1].name, "m_n");
        assert!((u[1].hi - 0.024).abs() < 1e-15 && u[1].percent == Some(20.0));
        assert_eq!(
            parameter(SystemKind::Human, "m_n").unwrap().group,
            ParamGroup::Novice
        );
    }

    fn bad(replace: (&str, &str)) -> ScenarioError {
        Scenario::parse(&base().replace(replace.0, replace.1)).unwrap_err()
    }

    #[test]
    fn errors_name_the_line_and_the_key() {
        let line = base()
            .lines()
            .position(|l| l.starts_with("k_e = {"))
            .unwrap()
            + 1;
        let e = bad((
            "k_e = { range = [5.0, 20.0] }",
            "k_e = { range = [11.0, 20.0] }",
        ));
        assert_eq!(
            (e.line, e.key.as_str()),
            (Some(line), "uncertainty.k_e"),
            "{e}"
        );
        assert!(e.message.contains("contain the nominal value 10"), "{e}");
        let e = bad(("m_n = { percent = 20 }", "m_n = { percent = -5 }"));
        assert_eq!(e.key, "uncertainty.m_n");
        assert!(e.message.contains("> 0"), "{e}");
        let e = bad(("m_n = { percent = 20 }", "m_x = { percent = 5 }"));
        assert_eq!(e.key, "uncertainty.m_x");
        assert!(
            e.message.contains("unknown parameter") && e.message.contains("m_n"),
            "{e}"
        );
        let e = bad((
            "m_n = { percent = 20 }",
            "m_n = { percent = 5, range = [0.01, 0.03] }",
        ));
        assert!(e.message.contains("not both"), "{e}");
        let e = bad(("m_n = { percent = 20 }", "m_n = { pct = 5 }"));
        assert!(e.message.contains("pct"), "{e}");
        assert!(e.line.is_some(), "{e}");
        let e = bad(("m_n = { percent = 20 }", "m_n = {}"));
        assert!(e.message.contains("percent = P or range"), "{e}");
        // a robot parameter in a human scenario
        let e = bad(("m_n = { percent = 20 }", "m_h = { percent = 5 }"));
        assert!(e.message.contains("unknown parameter"), "{e}");
    }
}
