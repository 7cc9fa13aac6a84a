//! The scenario file: one teleoperation system, its terminations, channel, sampling and analysis
//! grid, as TOML (schema in `docs/scenario.md`).
//!
//! Parsing is strict: unknown keys, missing required values, wrong types, NaN, negative masses,
//! negative delays and gains that the chosen architecture does not use are errors that name the
//! line (where the file has one) and the key ([`ScenarioError`]). Parameter names follow the
//! papers (seed 000 Table I; seed 002 eq. (2)); units are SI.
//!
//! ```toml
//! system = "human"            # seed 000 human teleoperation
//! architecture = "PFPF"       # PP, PF, PFP, PFPF, M, MP, MFP or general
//!
//! [operator]                  # seed 000 eqs. (3)-(6)
//! m_o = 0.1
//! b_o = 0.1
//! k_o1 = 0.01
//! k_o2 = 80.0
//! k_a = 100.0
//!
//! [novice]                    # seed 000 eq. (1)
//! m_n = 0.02
//! b_n = 0.275
//! k_n = 1.0
//!
//! [environment]               # Z_e = b_e + k_e/s
//! k_e = 10.0
//! b_e = 1.0
//!
//! [gains]                     # eqs. (7)-(8): only the gains the architecture uses
//! k_fo = 1.0
//! k_pn = 2.0
//! k_fn = 0.01
//!
//! [channel]
//! delay = 0.0                 # one-way, s
//! ```

use crate::params::{
    Environment, EnvironmentEstimate, HumanGains, HumanImpedance, MasterSlave, Novice, Operator,
    PebGains,
};
use serde::{Deserialize, Serialize};
use std::fmt;
use teleop_lti::Discretization;

/// A problem with a scenario file: where (line, when known) and which key.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// 1-based line of the offending key or table, when it can be located.
    pub line: Option<usize>,
    /// The dotted key, e.g. `novice.m_n` (empty for a syntax error).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(line) = self.line {
            write!(f, "line {line}: ")?;
        }
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(
                f,
                "{}: {}",
                teleop_lti::message::key(&self.key),
                self.message
            )
        }
    }
}

impl ScenarioError {
    /// The error of a TOML file that does not parse (syntax, types, unknown or missing keys),
    /// with the line and key where the parser stopped and always a reason ([`toml_reason`]).
    pub fn from_toml(src: &str, e: &toml::de::Error) -> ScenarioError {
        let line = toml_position(src, e).map(|(line, _)| line);
        ScenarioError {
            line,
            key: line.map(|l| key_at(src, l)).unwrap_or_default(),
            message: toml_reason(src, e),
        }
    }
}

/// The 1-based line and column (in characters) where the TOML parser reported `e`, if it did.
pub fn toml_position(src: &str, e: &toml::de::Error) -> Option<(usize, usize)> {
    let span = e.span()?;
    let mut start = span.start.min(src.len());
    while !src.is_char_boundary(start) {
        start -= 1;
    }
    let before = &src[..start];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
        .chars()
        .count()
        + 1;
    Some((line, col))
}

/// Why a TOML text did not parse, on one line and never empty: the parser's own message, else
/// a description of what is at the reported position (the end of the file after `=`, a control
/// character, ...) and what TOML allows there.
pub fn toml_reason(src: &str, e: &toml::de::Error) -> String {
    let msg = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    if !msg.is_empty() {
        // serde quotes the key it rejects in backticks: shorten it like every echoed key
        let shortened: Vec<String> = msg
            .split('`')
            .enumerate()
            .map(|(i, part)| {
                if i % 2 == 1 {
                    teleop_lti::message::key(part)
                } else {
                    escape_controls(part)
                }
            })
            .collect();
        return shortened.join("`");
    }
    let at = e.span().map(|sp| sp.start.min(src.len()));
    let rest = at.and_then(|i| src.get(i..)).unwrap_or("");
    match rest.chars().next() {
        None if at.is_some() => {
            "the file ends where a value was expected (after `=` give a number, a string in \
             quotes, true/false, an array [..] or an inline table {..})"
                .to_string()
        }
        Some(c) if c.is_control() && c != '\n' && c != '\t' && c != '\r' => format!(
            "control character U+{:04X} is not allowed in TOML (not even in a comment); \
             remove it",
            c as u32
        ),
        Some('\n' | '\r') => "the line ends where a value was expected (after `=` give a \
             number, a string in quotes, true/false, an array [..] or an inline table {..})"
            .to_string(),
        Some(c) => format!(
            "invalid TOML at {}: expected a key = value pair, a [table] header or a comment",
            escape_controls(&format!("{c:?}"))
        ),
        None => "invalid TOML (the parser gave no position)".to_string(),
    }
}

/// `s` with control characters shown as `\u{..}` escapes, so a message stays on one line.
fn escape_controls(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() {
                format!("\\u{{{:x}}}", c as u32)
            } else {
                c.to_string()
            }
        })
        .collect()
}

impl std::error::Error for ScenarioError {}

/// Which of the papers' system kinds a scenario describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SystemKind {
    /// Human teleoperation (seed 000): an operator with a haptic device drives a virtual tool that
    /// a novice follows.
    Human,
    /// Robotic master/slave teleoperation (seeds 002, 003).
    Robot,
}

impl SystemKind {
    /// The name as written in a scenario file (`human`, `robot`).
    pub fn name(self) -> &'static str {
        match self {
            SystemKind::Human => "human",
            SystemKind::Robot => "robot",
        }
    }
}

/// One compensator of a four-channel architecture, `num(s)/den(s)`, coefficients highest power
/// first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TfSpec {
    /// Numerator coefficients, highest power first.
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power first; `[1.0]` (a static gain) when absent.
    #[serde(default = "unit_den")]
    pub den: Vec<f64>,
}

fn unit_den() -> Vec<f64> {
    vec![1.0]
}

/// Optional gains of seed 000's law as written in a file: which are present matters, because an
/// architecture rejects gains it does not use and requires the ones it does.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsSpec {
    /// k_po, N/m.
    pub k_po: Option<f64>,
    /// k_do, N·s/m.
    pub k_do: Option<f64>,
    /// k_fo, dimensionless.
    pub k_fo: Option<f64>,
    /// k_pn, 1/s.
    pub k_pn: Option<f64>,
    /// k_fn, m/(N·s).
    pub k_fn: Option<f64>,
}

impl GainsSpec {
    /// The gains present, by name.
    pub fn present(&self) -> Vec<(&'static str, f64)> {
        [
            ("k_po", self.k_po),
            ("k_do", self.k_do),
            ("k_fo", self.k_fo),
            ("k_pn", self.k_pn),
            ("k_fn", self.k_fn),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, v)))
        .collect()
    }

    /// All five gains, absent ones zero.
    pub fn to_gains(&self) -> HumanGains {
        HumanGains {
            k_po: self.k_po.unwrap_or(0.0),
            k_do: self.k_do.unwrap_or(0.0),
            k_fo: self.k_fo.unwrap_or(0.0),
            k_pn: self.k_pn.unwrap_or(0.0),
            k_fn: self.k_fn.unwrap_or(0.0),
        }
    }
}

/// Direct force reflection (robot kind, architecture `DFR`): the slave follows the master by PD
/// control `C_s = kv_s + kp_s/s` on `n_p x_m − x_s`, and the measured environment force is
/// reflected to the master scaled by `k_f`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceReflectionSpec {
    /// Force-reflection gain k_f, dimensionless.
    pub k_f: f64,
    /// Slave proportional gain kp_s, N/m.
    pub kp_s: f64,
    /// Slave derivative gain kv_s, N·s/m.
    pub kv_s: f64,
    /// Position ratio n_p, dimensionless; 1 by default.
    #[serde(default = "one")]
    pub n_p: f64,
}

fn one() -> f64 {
    1.0
}

/// The compensators of Lawrence's four-channel architecture (robot kind, architecture
/// `four_channel`). Absent channels are zero; `c_m`, `c_s` are the local position controllers
/// (velocity form, force per velocity).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FourChannelSpec {
    /// Master local controller C_m (force per master velocity).
    pub c_m: Option<TfSpec>,
    /// Slave local controller C_s (force per slave velocity).
    pub c_s: Option<TfSpec>,
    /// C1: master velocity to slave.
    pub c1: Option<TfSpec>,
    /// C2: environment force to master.
    pub c2: Option<TfSpec>,
    /// C3: operator force to slave.
    pub c3: Option<TfSpec>,
    /// C4: slave velocity to master.
    pub c4: Option<TfSpec>,
    /// C5: local force feedback at the slave.
    pub c5: Option<TfSpec>,
    /// C6: local force feedback at the master.
    pub c6: Option<TfSpec>,
}

/// The communication channel.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// One-way delay τ in each direction, s (>= 0).
    #[serde(default)]
    pub delay: f64,
}

/// Sampled-data control: the controllers run at period `period` with ZOH outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplingSpec {
    /// Sampling period T, s (> 0).
    pub period: f64,
    /// How the controller's derivative is discretised: `backward` (seed 002 eq. (8)), the
    /// default and for now the only one modelled (others are rejected, not ignored).
    #[serde(default = "backward")]
    pub discretisation: String,
}

fn backward() -> String {
    "backward".to_string()
}

impl SamplingSpec {
    /// The discretisation method.
    pub fn method(&self) -> Result<Discretization, String> {
        self.discretisation
            .parse::<Discretization>()
            .map_err(|e| e.to_string())
    }
}

pub use teleop_lti::limits::MAX_SAMPLED_DELAY_PERIODS;

/// The channel delay `delay` (s) of a sampled scenario as a whole number `d` of sampling
/// periods `period` (s): the sampled loop models it exactly as `z^{−d}` in each direction
/// ([`crate::peb`]). A delay within a relative `10⁻⁹` of `d · period` is taken as `d`
/// periods; any other delay, or more than [`MAX_SAMPLED_DELAY_PERIODS`] periods, is an error
/// whose message gives the nearest allowed delays.
pub fn delay_periods(delay: f64, period: f64) -> Result<usize, String> {
    use teleop_lti::error::compact;
    let ratio = delay / period;
    let max = MAX_SAMPLED_DELAY_PERIODS;
    if !ratio.is_finite() || ratio > max as f64 + 0.5 {
        return Err(format!(
            "{} s is {} sampling periods of {} s: at most {} periods ({} s) are modelled",
            compact(delay),
            compact(ratio),
            compact(period),
            teleop_lti::message::count(max as u64),
            compact(max as f64 * period)
        ));
    }
    let n = ratio.round();
    if (ratio - n).abs() > 1e-9 * n.max(1.0) {
        let (lo, hi) = (ratio.floor(), ratio.ceil());
        return Err(format!(
            "{} s is {} sampling periods of {} s: a sampled scenario's delay must be a whole \
             multiple of sampling.period (nearest: {} s = {} periods, or {} s = {} periods)",
            compact(delay),
            compact(ratio),
            compact(period),
            compact(lo * period),
            compact(lo),
            compact(hi * period),
            compact(hi)
        ));
    }
    Ok(n as usize)
}

/// The analysis frequency grid: an explicit list, or `points` log-spaced values from `w_min` to
/// `w_max` (rad/s). Defaults: 400 points from 0.01 to 1000 rad/s (capped below the Nyquist
/// frequency for sampled scenarios).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// Explicit frequencies, rad/s (> 0, increasing).
    pub w: Option<Vec<f64>>,
    /// Lowest frequency of the log grid, rad/s.
    pub w_min: Option<f64>,
    /// Highest frequency of the log grid, rad/s.
    pub w_max: Option<f64>,
    /// Number of points of the log grid (>= 2).
    pub points: Option<usize>,
}

/// The desired motion of a simulation (`[simulation.trajectory]`): for the human kind the
/// operator's desired position x_o* (m), for the robot kind the operator's active force f̃_h (N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// `steps` (random step-like moves, the default), `sinusoid`, `multisine` (smooth random
    /// motion) or `csv` (a file of `t, x` rows).
    #[serde(default = "steps")]
    pub kind: String,
    /// Amplitude: of the step levels (uniform on ±amplitude), of the sinusoid, or the RMS of the
    /// multisine; m (human) or N (robot). Default 0.05 m (human), 1 N (robot).
    pub amplitude: Option<f64>,
    /// Frequency, Hz: of the sinusoid, or the highest component of the multisine. Default
    /// 0.5 Hz.
    pub frequency: Option<f64>,
    /// Seed of the random levels or phases. Default 1.
    #[serde(default = "seed_one")]
    pub seed: u64,
    /// Dwell time at each step level, s (default 2).
    pub dwell: Option<f64>,
    /// Duration of each smooth move between levels, s (default 0.5).
    pub move_time: Option<f64>,
    /// The CSV file of `kind = "csv"`, relative to the working directory.
    pub file: Option<String>,
}

fn steps() -> String {
    "steps".to_string()
}

fn seed_one() -> u64 {
    1
}

impl Default for TrajectorySpec {
    fn default() -> Self {
        TrajectorySpec {
            kind: steps(),
            amplitude: None,
            frequency: None,
            seed: 1,
            dwell: None,
            move_time: None,
            file: None,
        }
    }
}

/// The trajectory kinds of [`TrajectorySpec::kind`].
pub const TRAJECTORY_KINDS: [&str; 4] = ["steps", "sinusoid", "multisine", "csv"];

pub use teleop_lti::limits::MAX_SIMULATION_STEPS;

/// Time-domain simulation options (`[simulation]`, used by `teleop simulate`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Simulated time, s (default 10).
    pub duration: Option<f64>,
    /// Fixed step, s (default 0.001; a sampled scenario steps at its sampling period). The
    /// channel delay must be a whole number of steps.
    pub dt: Option<f64>,
    /// The desired motion.
    #[serde(default)]
    pub trajectory: TrajectorySpec,
    /// Number of Cartesian axes of the human-loop engine, 1–3 (default 1).
    pub axes: Option<usize>,
    /// Environment of the human-loop engine: `linear`, `free` or `wall` (default `linear`).
    pub environment: Option<String>,
    /// Direction of the desired motion, a vector of `axes` entries (default the first axis).
    pub direction: Option<Vec<f64>>,
    /// The wall ([`crate::sim_spec::WallSpec`]).
    pub wall: Option<crate::sim_spec::WallSpec>,
    /// Rendering details and controller rates ([`crate::sim_spec::RenderingSpec`]).
    pub rendering: Option<crate::sim_spec::RenderingSpec>,
    /// Network jitter and loss ([`crate::sim_spec::NetworkSpec`]).
    pub network: Option<crate::sim_spec::NetworkSpec>,
    /// Local model and estimator of model-mediated teleoperation
    /// ([`crate::sim_spec::ModelSpec`]).
    pub model: Option<crate::sim_spec::ModelSpec>,
    /// Time-domain passivity control ([`crate::sim_spec::PassivitySpec`]).
    pub passivity: Option<crate::sim_spec::PassivitySpec>,
    /// Force-sensor noise ([`crate::sim_spec::SensorSpec`]).
    pub sensor: Option<crate::sim_spec::SensorSpec>,
}

impl SimulationSpec {
    /// Simulated time, s.
    pub fn duration(&self) -> f64 {
        self.duration.unwrap_or(10.0)
    }

    /// The step, s: the sampling period of a sampled scenario, else `dt` or 1 ms.
    pub fn step(&self, sampling: Option<&SamplingSpec>) -> f64 {
        match sampling {
            Some(s) => s.period,
            None => self.dt.unwrap_or(1e-3),
        }
    }
}

/// The file as written, before the architecture-dependent checks of [`Scenario::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A free-text name for reports.
    #[serde(default)]
    pub name: Option<String>,
    /// `human` (seed 000) or `robot` (seeds 002/003).
    pub system: SystemKind,
    /// Architecture name: for `human` one of PP, PF, PFP, PFPF, M, MP, MFP, general; for `robot`
    /// one of PEB, DFR, four_channel.
    pub architecture: String,
    /// Operator model (human kind), seed 000 eqs. (3)–(6).
    pub operator: Option<Operator>,
    /// Novice model (human kind), seed 000 eq. (1).
    pub novice: Option<Novice>,
    /// Environment impedance Z_e = b_e + k_e/s (both kinds).
    pub environment: Option<Environment>,
    /// Gains of seed 000 eqs. (7)–(8) (human kind).
    pub gains: Option<GainsSpec>,
    /// Environment estimate of model-mediated teleoperation (human kind, M/MP/MFP).
    pub estimate: Option<EnvironmentEstimate>,
    /// Master and slave robots (robot kind).
    pub master_slave: Option<MasterSlave>,
    /// PEB controller gains (robot kind, PEB and DFR).
    pub peb: Option<PebGains>,
    /// Force reflection (robot kind, DFR).
    pub force_reflection: Option<ForceReflectionSpec>,
    /// Four-channel compensators (robot kind, four_channel).
    pub four_channel: Option<FourChannelSpec>,
    /// The operator's arm impedance terminating the master (robot kind).
    pub human: Option<HumanImpedance>,
    /// The network.
    #[serde(default)]
    pub channel: Channel,
    /// Sampled-data control, when present.
    pub sampling: Option<SamplingSpec>,
    /// The frequency grid.
    #[serde(default)]
    pub analysis: AnalysisSpec,
    /// Time-domain simulation options.
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// Uncertain parameters and their ranges, for robust stability margins
    /// ([`crate::uncertainty`]).
    #[serde(default)]
    pub uncertainty: Option<crate::uncertainty::UncertaintySpec>,
}

/// The dotted key at the 1-based line `line` of a TOML source (`table.key`, `[table]` for a
/// header line, `key` at the top level), by a plain scan: the last table header before the line
/// and the left-hand side of its `=`. Empty when the line has neither.
pub fn key_at(src: &str, line: usize) -> String {
    let mut table = String::new();
    for (i, raw) in src.lines().enumerate() {
        let l = raw.trim();
        if let Some(h) = l.strip_prefix('[') {
            table = h
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string();
            if i + 1 == line {
                return format!("[{table}]");
            }
            continue;
        }
        if i + 1 == line {
            let Some((lhs, _)) = l.split_once('=') else {
                return String::new();
            };
            let k = lhs.trim().trim_matches('"');
            return if table.is_empty() {
                k.to_string()
            } else {
                format!("{table}.{k}")
            };
        }
    }
    String::new()
}

/// Locate the 1-based line of `key` in the table `table` of a TOML source by a plain scan: the
/// line of `key =` after the header `[table]`, else the header line. Good enough for the files
/// this schema allows (no inline tables for parameter blocks); `None` when not found.
pub fn line_of(src: &str, table: Option<&str>, key: Option<&str>) -> Option<usize> {
    let mut in_table = table.is_none();
    let mut header_line = None;
    for (i, raw) in src.lines().enumerate() {
        let line = raw.trim();
        if let Some(h) = line.strip_prefix('[') {
            let name = h.split(']').next().unwrap_or("").trim();
            in_table = Some(name) == table;
            if in_table {
                header_line = Some(i + 1);
            }
            continue;
        }
        if in_table {
            if let Some(k) = key {
                let lhs = line
                    .split('=')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .trim_matches('"');
                if line.contains('=') && lhs == k {
                    return Some(i + 1);
                }
            }
        }
    }
    if key.is_none() || table.is_some() {
        header_line
    } else {
        None
    }
}

impl Scenario {
    /// Parse a scenario from TOML text (syntax, types, unknown and missing keys). Follow with
    /// [`Scenario::validate`] for the checks that need the whole file.
    pub fn from_toml(src: &str) -> Result<Scenario, ScenarioError> {
        toml::from_str::<Scenario>(src).map_err(|e| ScenarioError::from_toml(src, &e))
    }

    /// The scenario's `name`, else its system and architecture (e.g. `human pfpf`).
    pub fn title(&self) -> String {
        self.name.clone().unwrap_or_else(|| {
            format!("{} {}", self.system.name(), self.architecture).to_lowercase()
        })
    }

    /// Parse and validate everything, `[simulation]` included (what `teleop simulate` reads).
    pub fn parse(src: &str) -> Result<Scenario, ScenarioError> {
        let s = Scenario::from_toml(src)?;
        s.validate(src)?;
        Ok(s)
    }

    /// Parse and validate for the commands that do not simulate (`teleop analyze`, `teleop
    /// robust`): as [`Scenario::parse`] but the values of `[simulation]` are not checked. The
    /// same file serves `teleop simulate`, which checks them ([`Scenario::validate_simulation`]);
    /// unknown keys and wrong types there are still errors (the file must parse).
    pub fn parse_model(src: &str) -> Result<Scenario, ScenarioError> {
        let s = Scenario::from_toml(src)?;
        s.validate_model(src)?;
        Ok(s)
    }

    /// The channel delay of a sampled scenario in whole sampling periods ([`delay_periods`]);
    /// `None` for a continuous scenario. Errors as [`delay_periods`] (a validated scenario has
    /// none).
    pub fn sampled_lag(&self) -> Result<Option<usize>, String> {
        match &self.sampling {
            Some(s) => delay_periods(self.channel.delay, s.period).map(Some),
            None => Ok(None),
        }
    }

    /// The frequency grid of the analysis, rad/s.
    pub fn grid(&self) -> Vec<f64> {
        if let Some(w) = &self.analysis.w {
            return w.clone();
        }
        let lo = self.analysis.w_min.unwrap_or(1e-2);
        let mut hi = self.analysis.w_max.unwrap_or(1e3);
        if let Some(s) = &self.sampling {
            if self.analysis.w_max.is_none() {
                hi = hi.min(0.999 * std::f64::consts::PI / s.period);
            }
        }
        let n = self.analysis.points.unwrap_or(400);
        log_grid(lo, hi, n)
    }

    /// Whole-file checks: [`Scenario::validate_model`] and [`Scenario::validate_simulation`].
    pub fn validate(&self, src: &str) -> Result<(), ScenarioError> {
        self.validate_model(src)?;
        self.validate_simulation(src)
    }

    /// The checks of `[simulation]` (read by `teleop simulate` only): ranges, the step and
    /// duration, the trajectory, and the human-loop engine's options. `src` is the file text,
    /// for line numbers.
    pub fn validate_simulation(&self, src: &str) -> Result<(), ScenarioError> {
        self.validate_linear_simulation(src)?;
        crate::sim_spec::validate_human_sim(self, src)
    }

    /// Whole-file checks but `[simulation]`: values in range, the tables that the system kind
    /// and architecture need present and the ones they do not use absent. `src` is the file
    /// text, for line numbers.
    pub fn validate_model(&self, src: &str) -> Result<(), ScenarioError> {
        let err = |table: Option<&str>, key: Option<&str>, message: String| {
            let dotted = match (table, key) {
                (Some(t), Some(k)) => format!("{t}.{k}"),
                (Some(t), None) => format!("[{t}]"),
                (None, Some(k)) => k.to_string(),
                (None, None) => String::new(),
            };
            ScenarioError {
                line: line_of(src, table, key),
                key: dotted,
                message,
            }
        };
        // parameter ranges, with the key located
        let param = |e: crate::ModelError| match e {
            crate::ModelError::Parameter {
                key,
                value,
                problem,
            } => {
                let (t, k) = key.split_once('.').unwrap_or(("", key.as_str()));
                err(Some(t), Some(k), format!("{value} {problem}"))
            }
            other => err(None, None, other.to_string()),
        };
        let arch = self.architecture.as_str();
        let needs = |present: bool, table: &str| -> Result<(), ScenarioError> {
            if present {
                Ok(())
            } else {
                Err(err(
                    None,
                    Some("architecture"),
                    format!(
                        "the system = \"{}\" scenario with architecture {arch} needs a [{table}] table",
                        self.system.name()
                    ),
                ))
            }
        };
        let unused = |present: bool, table: &str| -> Result<(), ScenarioError> {
            if present {
                Err(err(
                    Some(table),
                    None,
                    format!(
                        "table [{table}] is not used by the {:?} system with architecture {arch}",
                        self.system.name()
                    ),
                ))
            } else {
                Ok(())
            }
        };
        match self.system {
            SystemKind::Human => {
                let spec = human_architecture_spec(arch).ok_or_else(|| {
                    err(
                        None,
                        Some("architecture"),
                        format!(
                            "unknown architecture {arch:?} for system \"human\" (expected one of {})",
                            HUMAN_ARCHITECTURES.join(", ")
                        ),
                    )
                })?;
                needs(self.operator.is_some(), "operator")?;
                needs(self.novice.is_some(), "novice")?;
                needs(self.environment.is_some(), "environment")?;
                for (present, table) in [
                    (self.master_slave.is_some(), "master_slave"),
                    (self.peb.is_some(), "peb"),
                    (self.force_reflection.is_some(), "force_reflection"),
                    (self.four_channel.is_some(), "four_channel"),
                    (self.human.is_some(), "human"),
                ] {
                    unused(present, table)?;
                }
                if let Some(o) = &self.operator {
                    o.validate("operator").map_err(param)?;
                }
                if let Some(n) = &self.novice {
                    n.validate("novice").map_err(param)?;
                }
                if let Some(e) = &self.environment {
                    e.validate("environment").map_err(param)?;
                }
                if spec.model_mediated {
                    needs(self.estimate.is_some(), "estimate")?;
                    if let Some(e) = &self.estimate {
                        e.validate("estimate").map_err(param)?;
                    }
                } else {
                    unused(self.estimate.is_some(), "estimate")?;
                }
                let gains = self.gains.unwrap_or_default();
                if !spec.gains.is_empty() {
                    needs(self.gains.is_some(), "gains")?;
                }
                for (k, v) in gains.present() {
                    if !spec.gains.contains(&k) {
                        return Err(err(
                            Some("gains"),
                            Some(k),
                            format!(
                                "is not used by architecture {arch} (it uses {})",
                                if spec.gains.is_empty() {
                                    "no gains".to_string()
                                } else {
                                    spec.gains.join(", ")
                                }
                            ),
                        ));
                    }
                    if !v.is_finite() || v < 0.0 {
                        return Err(err(
                            Some("gains"),
                            Some(k),
                            format!("{v} must be a finite number >= 0"),
                        ));
                    }
                }
                let present: Vec<&str> = gains.present().iter().map(|(k, _)| *k).collect();
                for k in spec.gains {
                    if !present.contains(k) {
                        return Err(err(
                            Some("gains"),
                            None,
                            format!("architecture {arch} needs the gain {k}"),
                        ));
                    }
                }
            }
            SystemKind::Robot => {
                if !ROBOT_ARCHITECTURES.contains(&arch) {
                    return Err(err(
                        None,
                        Some("architecture"),
                        format!(
                            "unknown architecture {arch:?} for system \"robot\" (expected one of {})",
                            ROBOT_ARCHITECTURES.join(", ")
                        ),
                    ));
                }
                needs(self.master_slave.is_some(), "master_slave")?;
                needs(self.human.is_some(), "human")?;
                needs(self.environment.is_some(), "environment")?;
                for (present, table) in [
                    (self.operator.is_some(), "operator"),
                    (self.novice.is_some(), "novice"),
                    (self.gains.is_some(), "gains"),
                    (self.estimate.is_some(), "estimate"),
                ] {
                    unused(present, table)?;
                }
                if let Some(m) = &self.master_slave {
                    m.validate("master_slave").map_err(param)?;
                }
                if let Some(h) = &self.human {
                    h.validate("human").map_err(param)?;
                }
                if let Some(e) = &self.environment {
                    e.validate("environment").map_err(param)?;
                }
                match arch {
                    "PEB" => {
                        needs(self.peb.is_some(), "peb")?;
                        unused(self.four_channel.is_some(), "four_channel")?;
                        unused(self.force_reflection.is_some(), "force_reflection")?;
                        if let Some(p) = &self.peb {
                            p.validate("peb").map_err(param)?;
                        }
                    }
                    "DFR" => {
                        needs(self.force_reflection.is_some(), "force_reflection")?;
                        unused(self.four_channel.is_some(), "four_channel")?;
                        unused(self.peb.is_some(), "peb")?;
                        if let Some(f) = &self.force_reflection {
                            use crate::error::{non_negative, positive};
                            non_negative("force_reflection.k_f", f.k_f).map_err(param)?;
                            non_negative("force_reflection.kp_s", f.kp_s).map_err(param)?;
                            non_negative("force_reflection.kv_s", f.kv_s).map_err(param)?;
                            positive("force_reflection.n_p", f.n_p).map_err(param)?;
                        }
                    }
                    _ => {
                        needs(self.four_channel.is_some(), "four_channel")?;
                        unused(self.peb.is_some(), "peb")?;
                        unused(self.force_reflection.is_some(), "force_reflection")?;
                        if let Some(fc) = &self.four_channel {
                            for (name, tf) in fc.channels() {
                                if let Some(tf) = tf {
                                    // velocity compensators (force per velocity) may be improper
                                    // by one degree, force compensators must be proper
                                    let excess = match name {
                                        "c_m" | "c_s" | "c1" | "c4" => 1,
                                        _ => 0,
                                    };
                                    check_tf(tf, excess)
                                        .map_err(|m| err(Some("four_channel"), Some(name), m))?;
                                }
                            }
                        }
                    }
                }
            }
        }
        let d = self.channel.delay;
        if !d.is_finite() || d < 0.0 {
            return Err(err(
                Some("channel"),
                Some("delay"),
                format!("{d} must be a finite number of seconds >= 0"),
            ));
        }
        if let Some(s) = &self.sampling {
            if !s.period.is_finite() || s.period <= 0.0 {
                return Err(err(
                    Some("sampling"),
                    Some("period"),
                    format!("{} must be a finite number of seconds > 0", s.period),
                ));
            }
            let method = s
                .method()
                .map_err(|m| err(Some("sampling"), Some("discretisation"), m))?;
            if method != Discretization::Backward {
                return Err(err(
                    Some("sampling"),
                    Some("discretisation"),
                    format!(
                        "{method} is not modelled for the sampled PD: only \"backward\" (seed 002 \
                         eq. (8)) is"
                    ),
                ));
            }
            if let Some(p) = &self.peb {
                // the sampled gain limit and eq. (9) are for equal master and slave controllers
                if p.kp_s != p.kp_m || p.kv_s != p.kv_m {
                    return Err(err(
                        Some("peb"),
                        Some(if p.kp_s != p.kp_m { "kp_s" } else { "kv_s" }),
                        "sampled PEB is analysed with equal master and slave gains \
                         (kp_s = kp_m, kv_s = kv_m), as seed 002 eq. (9) assumes"
                            .to_string(),
                    ));
                }
            }
            if !(self.system == SystemKind::Robot && arch == "PEB") {
                return Err(err(
                    Some("sampling"),
                    None,
                    format!(
                        "sampled control is modelled for the robot PEB architecture only, not {} {arch}",
                        self.system.name()
                    ),
                ));
            }
            delay_periods(d, s.period).map_err(|m| err(Some("channel"), Some("delay"), m))?;
        }
        self.validate_grid(src)?;
        crate::uncertainty::validate_uncertainty(self, src)
    }

    fn validate_linear_simulation(&self, src: &str) -> Result<(), ScenarioError> {
        let sim = &self.simulation;
        let err = |table: &str, key: &str, message: String| ScenarioError {
            line: line_of(src, Some(table), Some(key)),
            key: format!("{table}.{key}"),
            message,
        };
        const S: &str = "simulation";
        const T: &str = "simulation.trajectory";
        let dur = sim.duration();
        if !dur.is_finite() || dur <= 0.0 {
            return Err(err(
                S,
                "duration",
                format!("{dur} must be a finite number of seconds > 0"),
            ));
        }
        if let Some(dt) = sim.dt {
            if !dt.is_finite() || dt <= 0.0 {
                return Err(err(
                    S,
                    "dt",
                    format!("{dt} must be a finite number of seconds > 0"),
                ));
            }
            if let Some(s) = &self.sampling {
                if (dt - s.period).abs() > 1e-12 * s.period {
                    return Err(err(
                        S,
                        "dt",
                        format!("{dt} differs from the sampling period {}: a sampled scenario steps at its period (omit dt)", s.period),
                    ));
                }
            }
        }
        let dt = sim.step(self.sampling.as_ref());
        let steps = dur / dt;
        if steps > MAX_SIMULATION_STEPS {
            return Err(err(
                S,
                "duration",
                format!("{dur} s at a step of {dt} s is {steps:.3e} steps (at most {MAX_SIMULATION_STEPS:.0e}: every sample of every signal is kept)"),
            ));
        }
        let tr = &sim.trajectory;
        if !TRAJECTORY_KINDS.contains(&tr.kind.as_str()) {
            return Err(err(
                T,
                "kind",
                format!(
                    "unknown trajectory {:?} (expected one of {})",
                    tr.kind,
                    TRAJECTORY_KINDS.join(", ")
                ),
            ));
        }
        for (key, v, positive) in [
            ("amplitude", tr.amplitude, false),
            ("frequency", tr.frequency, true),
            ("dwell", tr.dwell, true),
            ("move_time", tr.move_time, true),
        ] {
            if let Some(v) = v {
                if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
                    let bound = if positive { "> 0" } else { ">= 0" };
                    return Err(err(T, key, format!("{v} must be finite and {bound}")));
                }
            }
        }
        match (tr.kind.as_str(), &tr.file) {
            ("csv", None) => Err(err(T, "kind", "a csv trajectory needs a file".to_string())),
            ("csv", Some(_)) => Ok(()),
            (_, Some(_)) => Err(err(
                T,
                "file",
                format!("a file is only read by kind = \"csv\", not {:?}", tr.kind),
            )),
            _ => Ok(()),
        }
    }

    fn validate_grid(&self, src: &str) -> Result<(), ScenarioError> {
        let a = &self.analysis;
        let err = |key: &str, message: String| ScenarioError {
            line: line_of(src, Some("analysis"), Some(key)),
            key: format!("analysis.{key}"),
            message,
        };
        if let Some(w) = &a.w {
            if a.w_min.is_some() || a.w_max.is_some() || a.points.is_some() {
                return Err(err(
                    "w",
                    "give either w or w_min/w_max/points, not both".to_string(),
                ));
            }
            if w.is_empty() {
                return Err(err("w", "the frequency list is empty".to_string()));
            }
            for (i, &x) in w.iter().enumerate() {
                if !x.is_finite() || x <= 0.0 {
                    return Err(err(
                        "w",
                        format!("entry {i} = {x} must be a finite frequency > 0"),
                    ));
                }
                if i > 0 && x <= w[i - 1] {
                    return Err(err(
                        "w",
                        format!(
                            "entry {i} = {} does not exceed entry {} = {}: the frequencies must \
                             be strictly increasing",
                            teleop_lti::error::compact(x),
                            i - 1,
                            teleop_lti::error::compact(w[i - 1])
                        ),
                    ));
                }
            }
        }
        let lo = a.w_min.unwrap_or(1e-2);
        let hi = a.w_max.unwrap_or(1e3);
        for (k, v) in [("w_min", lo), ("w_max", hi)] {
            if !v.is_finite() || v <= 0.0 {
                return Err(err(k, format!("{v} must be a finite frequency > 0")));
            }
        }
        if lo >= hi {
            return Err(err("w_max", format!("{hi} must exceed w_min = {lo}")));
        }
        if let Some(n) = a.points {
            if !(2..=MAX_GRID_POINTS).contains(&n) {
                return Err(err(
                    "points",
                    format!("{n} must be between 2 and {MAX_GRID_POINTS}"),
                ));
            }
        }
        // A sampled loop's response is periodic in ω with period 2π/T: frequencies at or above
        // the Nyquist frequency π/T alias onto lower ones and are not a new measurement.
        if let Some(s) = &self.sampling {
            let nyquist = std::f64::consts::PI / s.period;
            let above = |x: f64| x >= nyquist;
            if let Some((i, &x)) = a.w.iter().flatten().enumerate().find(|(_, &x)| above(x)) {
                return Err(err(
                    "w",
                    format!(
                        "entry {i} = {x} rad/s is at or above the Nyquist frequency π/T = {nyquist} rad/s of the sampling period T = {} s",
                        s.period
                    ),
                ));
            }
            if let Some(x) = a.w_max.filter(|&x| above(x)) {
                return Err(err(
                    "w_max",
                    format!(
                        "{x} rad/s is at or above the Nyquist frequency π/T = {nyquist} rad/s of the sampling period T = {} s",
                        s.period
                    ),
                ));
            }
            if a.w_max.is_none() && lo >= 0.999 * nyquist {
                return Err(err(
                    "w_min",
                    format!(
                        "{lo} rad/s leaves no grid below the Nyquist frequency π/T = {nyquist} rad/s"
                    ),
                ));
            }
        }
        if let Some(w) = &a.w {
            if w.len() > MAX_GRID_POINTS {
                return Err(err(
                    "w",
                    format!("{} frequencies: at most {MAX_GRID_POINTS}", w.len()),
                ));
            }
        }
        Ok(())
    }
}

impl FourChannelSpec {
    /// The compensators by name.
    pub fn channels(&self) -> [(&'static str, Option<&TfSpec>); 8] {
        [
            ("c_m", self.c_m.as_ref()),
            ("c_s", self.c_s.as_ref()),
            ("c1", self.c1.as_ref()),
            ("c2", self.c2.as_ref()),
            ("c3", self.c3.as_ref()),
            ("c4", self.c4.as_ref()),
            ("c5", self.c5.as_ref()),
            ("c6", self.c6.as_ref()),
        ]
    }
}

/// Finite, non-empty coefficients, a non-zero denominator, and a relative degree
/// `deg num − deg den` of at most `max_excess`.
fn check_tf(tf: &TfSpec, max_excess: usize) -> Result<(), String> {
    if tf.num.is_empty() || tf.den.is_empty() {
        return Err("num and den must not be empty".to_string());
    }
    teleop_lti::limits::check_coefficients(tf.num.len().max(tf.den.len()))
        .map_err(|e| format!("num or den has {e}"))?;
    if tf.num.iter().chain(&tf.den).any(|x| !x.is_finite()) {
        return Err("coefficients must be finite".to_string());
    }
    if tf.den.iter().all(|&x| x == 0.0) {
        return Err("den is zero".to_string());
    }
    let degree = |c: &[f64]| {
        let first = c.iter().position(|&x| x != 0.0).unwrap_or(c.len() - 1);
        c.len() - 1 - first
    };
    let (dn, dd) = (degree(&tf.num), degree(&tf.den));
    if dn > dd + max_excess {
        return Err(format!(
            "num has degree {dn} and den {dd}: {}",
            if max_excess == 0 {
                "a force compensator must be proper".to_string()
            } else {
                format!("a velocity compensator may exceed den's degree by at most {max_excess}")
            }
        ));
    }
    Ok(())
}

/// `n` log-spaced points from `lo` to `hi` (inclusive).
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![lo];
    }
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
        .collect()
}

/// What an architecture of the human kind needs from the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HumanArchitectureSpec {
    /// The gains of seed 000 eqs. (7)–(8) it uses (others must be absent).
    pub gains: &'static [&'static str],
    /// Whether it is model-mediated (needs `[estimate]`).
    pub model_mediated: bool,
}

pub use teleop_lti::limits::MAX_GRID_POINTS;

/// The human-kind architecture names.
pub const HUMAN_ARCHITECTURES: [&str; 8] = ["PP", "PF", "PFP", "PFPF", "M", "MP", "MFP", "general"];

/// The robot-kind architecture names.
pub const ROBOT_ARCHITECTURES: [&str; 3] = ["PEB", "DFR", "four_channel"];

/// Which gains and tables a human-kind architecture uses, from
/// [`HumanArchitecture::gain_names`](crate::human::HumanArchitecture::gain_names) (seed 000
/// §II-D); `None` for an unknown name.
pub fn human_architecture_spec(name: &str) -> Option<HumanArchitectureSpec> {
    let arch: crate::human::HumanArchitecture = name.parse().ok()?;
    Some(HumanArchitectureSpec {
        gains: arch.gain_names(),
        model_mediated: arch.uses_estimate(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PFPF: &str = r#"
system = "human"
architecture = "PFPF"

[operator]
m_o = 0.1
b_o = 0.1
k_o1 = 0.01
k_o2 = 80.0
k_a = 100.0

[novice]
m_n = 0.02
b_n = 0.275
k_n = 1.0

[environment]
k_e = 10.0
b_e = 1.0

[gains]
k_fo = 1.0
k_pn = 2.0
k_fn = 0.01

[channel]
delay = 0.05
"#;

    #[test]
    fn a_complete_scenario_parses() {
        let s = Scenario::parse(PFPF).unwrap();
        assert_eq!(s.system, SystemKind::Human);
        assert_eq!(s.novice.unwrap().m_n, 0.02);
        assert_eq!(s.gains.unwrap().to_gains().k_po, 0.0);
        assert_eq!(s.channel.delay, 0.05);
        let w = s.grid();
        assert_eq!(w.len(), 400);
        assert!((w[0] - 0.01).abs() < 1e-15 && (w[399] - 1000.0).abs() < 1e-9);
    }

    #[test]
    fn unknown_key_names_its_line() {
        let src = PFPF.replace("k_n = 1.0", "k_n = 1.0\nk_x = 2.0");
        let e = Scenario::parse(&src).unwrap_err();
        assert_eq!(e.line, Some(16), "{e}");
        assert!(e.message.contains("k_x"), "{e}");
    }

    #[test]
    fn type_and_unknown_key_errors_name_the_dotted_key() {
        let e = Scenario::parse(&PFPF.replace("m_o = 0.1", "m_o = \"0.1\"")).unwrap_err();
        assert_eq!((e.line, e.key.as_str()), (Some(6), "operator.m_o"), "{e}");
        let e = Scenario::parse(&PFPF.replace("k_fo = 1.0", "k_f0 = 1.0")).unwrap_err();
        assert_eq!(e.key, "gains.k_f0", "{e}");
        assert!(e.to_string().contains("gains.k_f0"), "{e}");
    }

    #[test]
    fn negative_mass_names_key_and_line() {
        let src = PFPF.replace("m_n = 0.02", "m_n = -0.02");
        let e = Scenario::parse(&src).unwrap_err();
        assert_eq!(e.key, "novice.m_n");
        assert_eq!(e.line, Some(13));
        assert!(e.message.contains("> 0"), "{e}");
    }

    #[test]
    fn nan_and_negative_delay_are_rejected() {
        let e = Scenario::parse(&PFPF.replace("k_e = 10.0", "k_e = nan")).unwrap_err();
        assert_eq!(e.key, "environment.k_e");
        assert!(e.message.contains("finite"), "{e}");
        let e = Scenario::parse(&PFPF.replace("delay = 0.05", "delay = -0.05")).unwrap_err();
        assert_eq!(e.key, "channel.delay");
        assert_eq!(e.line, Some(27));
    }

    #[test]
    fn missing_and_unused_gains_are_rejected() {
        let e = Scenario::parse(&PFPF.replace("k_fn = 0.01\n", "")).unwrap_err();
        assert!(e.message.contains("needs the gain k_fn"), "{e}");
        let e =
            Scenario::parse(&PFPF.replace("k_fn = 0.01", "k_fn = 0.01\nk_po = 3.0")).unwrap_err();
        assert_eq!(e.key, "gains.k_po");
        assert!(e.message.contains("not used by architecture PFPF"), "{e}");
    }

    #[test]
    fn unknown_architecture_lists_the_known_ones() {
        let e = Scenario::parse(&PFPF.replace("\"PFPF\"", "\"PPF\"")).unwrap_err();
        assert_eq!(e.key, "architecture");
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("PP, PF, PFP, PFPF"), "{e}");
    }

    #[test]
    fn missing_table_and_wrong_type_are_rejected() {
        let start = PFPF.find("[novice]").unwrap();
        let end = PFPF.find("[environment]").unwrap();
        let src = format!("{}{}", &PFPF[..start], &PFPF[end..]);
        let e = Scenario::parse(&src).unwrap_err();
        assert!(e.message.contains("[novice]"), "{e}");
        let e = Scenario::parse(&PFPF.replace("m_o = 0.1", "m_o = \"heavy\"")).unwrap_err();
        assert_eq!(e.line, Some(6), "{e}");
    }

    #[test]
    fn robot_tables_are_not_allowed_in_a_human_scenario() {
        let src = format!("{PFPF}\n[peb]\nkp_m = 1.0\nkv_m = 1.0\nkp_s = 1.0\nkv_s = 1.0\n");
        let e = Scenario::parse(&src).unwrap_err();
        assert_eq!(e.key, "[peb]");
        assert!(e.message.contains("not used"), "{e}");
    }

    #[test]
    fn an_unmodelled_discretisation_is_rejected_not_ignored() {
        let robot = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/robot_peb_sampled.toml"
        ))
        .unwrap();
        Scenario::parse(&robot).unwrap();
        let e = Scenario::parse(&robot.replace("\"backward\"", "\"tustin\"")).unwrap_err();
        assert_eq!(e.key, "sampling.discretisation");
        assert!(e.message.contains("only \"backward\""), "{e}");
    }

    #[test]
    fn a_sampled_grid_above_nyquist_is_rejected() {
        let robot = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/robot_peb_sampled.toml"
        ))
        .unwrap();
        let sc = Scenario::parse(&robot).unwrap();
        let nyquist = std::f64::consts::PI / sc.sampling.as_ref().unwrap().period;
        // the default grid stops below π/T
        assert!(sc.grid().iter().all(|&w| w < nyquist));
        for (table, key) in [
            (format!("w = [1.0, {}]", 2.0 * nyquist), "analysis.w"),
            (format!("w_max = {nyquist}"), "analysis.w_max"),
        ] {
            let e = Scenario::parse(&format!("{robot}\n[analysis]\n{table}\n")).unwrap_err();
            assert_eq!(e.key, key, "{e}");
            assert!(e.message.contains("Nyquist") && e.line.is_some(), "{e}");
        }
        // at 10 ms π/T ≈ 314 rad/s lies below the default w_max: a w_min above it leaves no grid
        let slow = robot.replace("period = 0.001", "period = 0.01");
        assert_ne!(slow, robot);
        {
            let (table, key) = ("w_min = 400.0", "analysis.w_min");
            let e = Scenario::parse(&format!("{slow}\n[analysis]\n{table}\n")).unwrap_err();
            assert_eq!(e.key, key, "{e}");
            assert!(e.message.contains("Nyquist") && e.line.is_some(), "{e}");
        }
        // just below is fine
        let ok = format!("{robot}\n[analysis]\nw_max = {}\n", 0.99 * nyquist);
        Scenario::parse(&ok).unwrap();
    }

    #[test]
    fn an_improper_force_compensator_is_bad_input_with_its_line() {
        let src = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/robot_four_channel.toml"
        ))
        .unwrap();
        Scenario::parse(&src).unwrap();
        let bad = src.replace("c2 = { num = [1.0] }", "c2 = { num = [1.0, 2.0, 3.0] }");
        let e = Scenario::parse(&bad).unwrap_err();
        assert_eq!(e.key, "four_channel.c2", "{e}");
        assert!(e.line.is_some() && e.message.contains("proper"), "{e}");
    }

    #[test]
    fn grid_options_are_checked() {
        let src = format!("{PFPF}\n[analysis]\nw_min = 10.0\nw_max = 1.0\n");
        let e = Scenario::parse(&src).unwrap_err();
        assert_eq!(e.key, "analysis.w_max");
        let src = format!("{PFPF}\n[analysis]\nw = [1.0, -2.0]\n");
        let e = Scenario::parse(&src).unwrap_err();
        assert!(e.message.contains("entry 1"), "{e}");
    }

    #[test]
    fn every_human_architecture_has_a_spec() {
        for a in HUMAN_ARCHITECTURES {
            assert!(human_architecture_spec(a).is_some(), "{a}");
        }
        assert!(human_architecture_spec("PPF").is_none());
        let pfpf = human_architecture_spec("PFPF").unwrap();
        assert_eq!(pfpf.gains, &["k_fo", "k_pn", "k_fn"]);
        assert!(!pfpf.model_mediated && human_architecture_spec("MP").unwrap().model_mediated);
    }

    #[test]
    fn simulation_options_default_and_are_checked() {
        let s = Scenario::parse(PFPF).unwrap();
        assert_eq!(s.simulation.duration(), 10.0);
        assert_eq!(s.simulation.step(None), 1e-3);
        assert_eq!(s.simulation.trajectory.kind, "steps");
        let src = format!("{PFPF}\n[simulation]\nduration = 5.0\ndt = 0.002\n[simulation.trajectory]\nkind = \"sinusoid\"\nfrequency = 2.0\n");
        let s = Scenario::parse(&src).unwrap();
        assert_eq!(
            (s.simulation.duration(), s.simulation.step(None)),
            (5.0, 0.002)
        );
        assert_eq!(s.simulation.trajectory.frequency, Some(2.0));
        let e = Scenario::parse(&format!("{PFPF}\n[simulation]\ndt = -1.0\n")).unwrap_err();
        assert_eq!(e.key, "simulation.dt");
        let e = Scenario::parse(&format!(
            "{PFPF}\n[simulation.trajectory]\nkind = \"csv\"\n"
        ))
        .unwrap_err();
        assert!(e.message.contains("needs a file"), "{e}");
        let e = Scenario::parse(&format!(
            "{PFPF}\n[simulation.trajectory]\nfrequency = 0.0\n"
        ))
        .unwrap_err();
        assert_eq!(e.key, "simulation.trajectory.frequency");
        assert_eq!(e.line, Some(PFPF.lines().count() + 3), "{e}");
    }
}
