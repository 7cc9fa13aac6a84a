//! The system-file format (see `docs/system-file.md`).
//!
//! A system file is JSON or TOML and holds one linear time-invariant system, either in state
//! space or as a SISO transfer function:
//!
//! ```json
//! {"a": [[0, 1], [-4, -0.4]], "b": [[0], [1]], "c": [[1, 0]], "d": [[0]]}
//! {"num": [1, 2], "den": [1, 3, 2], "dt": 0.01}
//! {"num": [1], "den": [0.5, 1], "delay": 0.05}
//! ```
//!
//! Keys: `a`, `b`, `c`, `d` (matrices as lists of rows; `d` may be omitted for zero feedthrough;
//! an empty `a` with a `d` is a static gain), or `num`, `den` (polynomial coefficients, highest
//! power first); `dt` (sampling period in s, absent means continuous time); `delay` (s, an input
//! delay of a continuous-time SISO system); `inputs`, `outputs`, `states` (signal names). Any
//! other key is an error, so a misspelt key never passes silently.
//!
//! The file format lives here, not in `teleop-lti`, which keeps file formats out of the numerical
//! core.

use crate::error::InputError;
use crate::render::count;
use serde::{Deserialize, Serialize};
use teleop_lti::ss::{mat_from_rows, mat_to_rows};
use teleop_lti::{Ss, Tf, TimeDomain};

/// The contents of a system file, as written on disk. Every key is optional at this level; the
/// combinations are checked by [`SystemFile::into_system`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemFile {
    /// State matrix A (n × n), as rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<Vec<f64>>>,
    /// Input matrix B (n × m), as rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Vec<Vec<f64>>>,
    /// Output matrix C (p × n), as rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c: Option<Vec<Vec<f64>>>,
    /// Feedthrough matrix D (p × m), as rows; absent or empty means zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<Vec<Vec<f64>>>,
    /// Transfer-function numerator, highest power first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub num: Option<Vec<f64>>,
    /// Transfer-function denominator, highest power first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub den: Option<Vec<f64>>,
    /// Sampling period in seconds; absent means continuous time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Input delay in seconds (continuous-time SISO systems only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<f64>,
    /// Input signal names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<String>>,
    /// Output signal names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
    /// State names (state space only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub states: Option<Vec<String>>,
}

/// The two ways a system file can describe the delay-free part of a system.
#[derive(Debug, Clone)]
pub enum Model {
    /// State space.
    Ss(Ss),
    /// SISO transfer function, with its input and output names.
    Tf {
        /// The transfer function.
        tf: Tf,
        /// Input name.
        input: String,
        /// Output name.
        output: String,
    },
}

/// A validated system read from a file.
#[derive(Debug, Clone)]
pub struct System {
    /// Where it came from (a path, or `<stdin>`), for error messages.
    pub source: String,
    /// The delay-free part.
    pub model: Model,
    /// Input delay in seconds, if any (continuous-time SISO only).
    pub delay: Option<f64>,
}

/// File syntax.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// JSON.
    Json,
    /// TOML.
    Toml,
}

impl Format {
    /// The syntax of a file: by extension (`.json`, `.toml`), else by content (JSON starts with
    /// `{`, anything else is read as TOML).
    pub fn detect(path: &str, text: &str) -> Format {
        let lower = path.to_ascii_lowercase();
        if lower.ends_with(".json") {
            Format::Json
        } else if lower.ends_with(".toml") {
            Format::Toml
        } else if text.trim_start().starts_with('{') {
            Format::Json
        } else {
            Format::Toml
        }
    }
}

/// The name used for standard input in messages.
pub const STDIN_NAME: &str = "<stdin>";

/// Read and validate a system file; `-` reads standard input.
pub fn load(path: &str) -> Result<System, InputError> {
    let (source, text) = read_source(path)?;
    parse(&text, Format::detect(path, &text), &source)
}

/// Read a file's text (`-` for standard input), at most
/// [`teleop_lti::limits::MAX_INPUT_BYTES`]; returns the display name and the text.
pub fn read_source(path: &str) -> Result<(String, String), InputError> {
    use teleop_lti::limits::read_text;
    if path == "-" {
        let text = read_text(std::io::stdin().lock())
            .map_err(|e| InputError::new(STDIN_NAME, format!("cannot read: {e}")))?;
        Ok((STDIN_NAME.to_string(), text))
    } else {
        let text = std::fs::File::open(path)
            .and_then(read_text)
            .map_err(|e| InputError::new(path, format!("cannot read: {e}")))?;
        Ok((path.to_string(), text))
    }
}

/// Parse and validate the text of a system file; `source` names it in error messages.
pub fn parse(text: &str, format: Format, source: &str) -> Result<System, InputError> {
    let file: SystemFile = match format {
        Format::Json => serde_json::from_str(text).map_err(|e| {
            let hint = if text.contains("NaN") || text.contains("Infinity") {
                " (JSON has no NaN or Infinity: every entry must be a finite number)"
            } else {
                ""
            };
            InputError::new(source, format!("invalid JSON system file: {e}{hint}"))
        })?,
        Format::Toml => toml::from_str(text)
            .map_err(|e| InputError::new(source, toml_error("TOML system file", text, &e)))?,
    };
    file.into_system(source)
}

/// A TOML error on one line: "line L, column C: reason".
pub fn toml_error(what: &str, text: &str, e: &toml::de::Error) -> String {
    use teleop_model::scenario::{key_at, toml_position, toml_reason};
    let reason = toml_reason(text, e);
    match toml_position(text, e) {
        Some((line, col)) => {
            // the key of that line, e.g. `controller.gain_range` for a list of the wrong length
            let key = key_at(text, line);
            let key = if key.is_empty() || key.starts_with('[') {
                String::new()
            } else {
                format!("{}: ", teleop_lti::message::key(&key))
            };
            format!("invalid {what} at line {line}, column {col}: {key}{reason}")
        }
        None => format!("invalid {what}: {reason}"),
    }
}

impl SystemFile {
    /// Check the combination of keys and build the system.
    pub fn into_system(self, source: &str) -> Result<System, InputError> {
        let bad = |msg: String| InputError::new(source, msg);
        let lti = |e: teleop_lti::LtiError| InputError::new(source, e.to_string());
        let has_ss = self.a.is_some() || self.b.is_some() || self.c.is_some() || self.d.is_some();
        let has_tf = self.num.is_some() || self.den.is_some();
        let domain = match self.dt {
            None => TimeDomain::Continuous,
            Some(dt) => TimeDomain::sampled(dt).map_err(|_| {
                bad(format!(
                    "dt must be a positive sampling period in s, got {}",
                    teleop_lti::error::compact(dt)
                ))
            })?,
        };
        if let Some(tau) = self.delay {
            if !(tau.is_finite() && tau >= 0.0) {
                return Err(bad(format!(
                    "delay must be a non-negative number of seconds, got {}",
                    teleop_lti::error::compact(tau)
                )));
            }
            if self.dt.is_some() {
                return Err(bad(
                    "delay is supported for continuous-time systems only (for a sampled system \
                     multiply den by z^k)"
                        .into(),
                ));
            }
        }
        let model = match (has_ss, has_tf) {
            (true, true) => return Err(bad(
                "give either a, b, c, d (state space) or num, den (transfer function), not both"
                    .into(),
            )),
            (false, false) => {
                return Err(bad("no system: give a, b, c (and d) or num and den".into()))
            }
            (false, true) => {
                if self.states.is_some() {
                    return Err(bad("states names need a state-space system".into()));
                }
                let num = self
                    .num
                    .ok_or_else(|| bad("num is missing (den is given)".into()))?;
                let den = self
                    .den
                    .ok_or_else(|| bad("den is missing (num is given)".into()))?;
                if num.is_empty() || den.is_empty() {
                    return Err(bad("num and den must have at least one coefficient".into()));
                }
                teleop_lti::limits::check_coefficients(num.len().max(den.len()))
                    .map_err(|e| bad(format!("num or den has {e}")))?;
                if num.iter().chain(&den).any(|x| !x.is_finite()) {
                    return Err(bad(
                        "num or den contains a non-finite value (NaN or infinity)".into(),
                    ));
                }
                let tf = match domain {
                    TimeDomain::Continuous => Tf::continuous(&num, &den),
                    TimeDomain::Discrete(dt) => Tf::discrete(&num, &den, dt),
                }
                .map_err(lti)?;
                let one = |names: Option<Vec<String>>, role: &str, default: &str| match names {
                    None => Ok(default.to_string()),
                    Some(v) if v.len() == 1 => Ok(v[0].clone()),
                    Some(v) => Err(bad(format!(
                        "a transfer function has one {role}, but {} names are given",
                        v.len()
                    ))),
                };
                Model::Tf {
                    tf,
                    input: one(self.inputs, "input", "u0")?,
                    output: one(self.outputs, "output", "y0")?,
                }
            }
            (true, false) => {
                let a = self.a.ok_or_else(|| bad("a is missing".into()))?;
                let b = self.b.unwrap_or_default();
                let c = self.c.unwrap_or_default();
                let d = self.d.unwrap_or_default();
                let max = teleop_lti::limits::MAX_ORDER;
                let width = |m: &[Vec<f64>]| m.iter().map(Vec::len).max().unwrap_or(0);
                for (what, n) in [
                    ("states (rows of a)", a.len()),
                    ("inputs (columns of b or d)", width(&b).max(width(&d))),
                    ("outputs (rows of c or d)", c.len().max(d.len())),
                ] {
                    if n > max {
                        return Err(bad(format!("{n} {what}; at most {max} are allowed")));
                    }
                }
                // a static gain: no states, so b has no rows and c's rows are empty
                let no_states = |m: &[Vec<f64>]| m.iter().all(|r| r.is_empty());
                let ss = if a.is_empty() && b.is_empty() && no_states(&c) {
                    if d.is_empty() {
                        return Err(bad("a static gain (empty a) needs a non-empty d".into()));
                    }
                    Ss::gain(mat_from_rows(&d, "D", 0).map_err(lti)?, domain).map_err(lti)?
                } else {
                    if b.is_empty() || c.is_empty() {
                        return Err(bad(format!(
                            "{} is missing or empty (a has {})",
                            if b.is_empty() { "b" } else { "c" },
                            count(a.len(), "row")
                        )));
                    }
                    Ss::from_rows(&a, &b, &c, &d, domain).map_err(lti)?
                };
                let ss = match self.inputs {
                    Some(names) => ss.with_input_names(&names).map_err(lti)?,
                    None => ss,
                };
                let ss = match self.outputs {
                    Some(names) => ss.with_output_names(&names).map_err(lti)?,
                    None => ss,
                };
                let ss = match self.states {
                    Some(names) => ss.with_state_names(&names).map_err(lti)?,
                    None => ss,
                };
                Model::Ss(ss)
            }
        };
        let system = System {
            source: source.to_string(),
            model,
            delay: self.delay,
        };
        if system.ninputs() == 0 || system.noutputs() == 0 {
            return Err(bad(format!(
                "a system needs at least one input and one output; this one has {} and {}",
                count(system.ninputs(), "input"),
                count(system.noutputs(), "output")
            )));
        }
        if system.delay.is_some() && (system.ninputs() != 1 || system.noutputs() != 1) {
            return Err(bad(format!(
                "delay is an input delay of a SISO system; this system has {} and {}",
                count(system.ninputs(), "input"),
                count(system.noutputs(), "output")
            )));
        }
        Ok(system)
    }

    /// The file of a state-space system (names included when they are not the defaults). A
    /// static gain (no states) is written as `a = []` and `d` alone, the form
    /// [`SystemFile::into_system`] reads back (an n × m `b` with n = 0 has no rows to carry m).
    pub fn from_ss(ss: &Ss) -> SystemFile {
        let named = |names: &[String], prefix: &str| {
            let default = names
                .iter()
                .enumerate()
                .all(|(i, n)| *n == format!("{prefix}{i}"));
            (!default).then(|| names.to_vec())
        };
        let states = ss.nstates() > 0;
        SystemFile {
            a: Some(mat_to_rows(ss.a())),
            b: states.then(|| mat_to_rows(ss.b())),
            c: states.then(|| mat_to_rows(ss.c())),
            d: Some(mat_to_rows(ss.d())),
            dt: ss.domain().dt(),
            inputs: named(ss.input_names(), "u"),
            outputs: named(ss.output_names(), "y"),
            states: named(ss.state_names(), "x"),
            ..SystemFile::default()
        }
    }

    /// The file of a SISO transfer function.
    pub fn from_tf(tf: &Tf) -> SystemFile {
        SystemFile {
            num: Some(tf.num().coeffs().to_vec()),
            den: Some(tf.den().coeffs().to_vec()),
            dt: tf.domain().dt(),
            ..SystemFile::default()
        }
    }
}

impl System {
    /// Time domain of the system.
    pub fn domain(&self) -> TimeDomain {
        match &self.model {
            Model::Ss(ss) => ss.domain(),
            Model::Tf { tf, .. } => tf.domain(),
        }
    }

    /// Number of inputs.
    pub fn ninputs(&self) -> usize {
        match &self.model {
            Model::Ss(ss) => ss.ninputs(),
            Model::Tf { .. } => 1,
        }
    }

    /// Number of outputs.
    pub fn noutputs(&self) -> usize {
        match &self.model {
            Model::Ss(ss) => ss.noutputs(),
            Model::Tf { .. } => 1,
        }
    }

    /// Input names.
    pub fn input_names(&self) -> Vec<String> {
        match &self.model {
            Model::Ss(ss) => ss.input_names().to_vec(),
            Model::Tf { input, .. } => vec![input.clone()],
        }
    }

    /// Output names.
    pub fn output_names(&self) -> Vec<String> {
        match &self.model {
            Model::Ss(ss) => ss.output_names().to_vec(),
            Model::Tf { output, .. } => vec![output.clone()],
        }
    }

    /// The delay-free part in state space (a transfer function is realised by `Tf::to_ss`).
    pub fn to_ss(&self) -> teleop_lti::Result<Ss> {
        match &self.model {
            Model::Ss(ss) => Ok(ss.clone()),
            Model::Tf { tf, input, output } => tf
                .to_ss()?
                .with_input_names(&[input])?
                .with_output_names(&[output]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json(text: &str) -> Result<System, InputError> {
        parse(text, Format::Json, "t.json")
    }

    #[test]
    fn state_space_and_tf_parse() {
        let s = json(r#"{"a":[[0,1],[-2,-3]],"b":[[0],[1]],"c":[[1,0]],"d":[[0]]}"#).unwrap();
        assert!(matches!(s.model, Model::Ss(ref ss) if ss.nstates() == 2));
        assert_eq!(s.domain(), TimeDomain::Continuous);
        let s = json(r#"{"num":[1],"den":[1,1],"dt":0.1}"#).unwrap();
        assert_eq!(s.domain(), TimeDomain::Discrete(0.1));
        let s = parse(
            "num = [1]\nden = [1, 1]\ndelay = 0.5\n",
            Format::Toml,
            "t.toml",
        )
        .unwrap();
        assert_eq!(s.delay, Some(0.5));
        let s = json(r#"{"a":[],"d":[[2]]}"#).unwrap();
        assert_eq!((s.ninputs(), s.noutputs()), (1, 1));
    }

    #[test]
    fn bad_files_name_the_problem() {
        let cases = [
            (r#"{"a":[[0,1],[2]],"b":[[0],[1]],"c":[[1,0]]}"#, "ragged"),
            (
                r#"{"a":[[0,1],[2,3]],"b":[[0],[1],[2]],"c":[[1,0]]}"#,
                "rows of B",
            ),
            (r#"{"num":[1],"den":[1,1],"dt":0}"#, "dt must be"),
            (r#"{"num":[1],"den":[1,1],"dt":-1}"#, "dt must be"),
            (
                r#"{"num":[1],"den":[1,1],"gain":3}"#,
                "unknown field `gain`",
            ),
            (r#"{"num":[1]}"#, "den is missing"),
            (r#"{"num":[1],"den":[0]}"#, "denominator"),
            (r#"{"num":[1],"den":[1,1],"a":[[1]]}"#, "not both"),
            (r#"{}"#, "no system"),
            (r#"{"a":[[1]],"b":[[1,1]],"c":[[1]],"delay":0.1}"#, "SISO"),
            (r#"{"num":[1],"den":[1,1],"delay":-0.1}"#, "non-negative"),
            (
                r#"{"num":[1],"den":[1,1],"dt":0.1,"delay":0.1}"#,
                "continuous-time",
            ),
            (
                r#"{"a":[[1]],"b":[[1]],"c":[[1]],"inputs":["u","v"]}"#,
                "names",
            ),
            (r#"{"a":[[1]],"b":[[1]]"#, "invalid JSON"),
            (r#"{"a":[[1]],"b":[[]],"c":[[1]]}"#, "at least one input"),
            (r#"{"a":[],"d":[[]]}"#, "at least one input"),
        ];
        for (text, want) in cases {
            let e = json(text).unwrap_err().to_string();
            assert!(e.starts_with("t.json: "), "{e}");
            assert!(e.contains(want), "{text}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        let e = parse(
            "a = [[nan]]\nb = [[1]]\nc = [[1]]\n",
            Format::Toml,
            "t.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("non-finite"), "{e}");
        let e = parse("a = [[1]\n", Format::Toml, "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && !e.contains('\n'), "{e}");
    }

    #[test]
    fn format_detection() {
        assert_eq!(Format::detect("x.JSON", ""), Format::Json);
        assert_eq!(Format::detect("x.toml", "{"), Format::Toml);
        assert_eq!(Format::detect("-", "  {\"a\":1}"), Format::Json);
        assert_eq!(Format::detect("-", "a = 1"), Format::Toml);
    }

    #[test]
    fn round_trip_through_the_file() {
        let s = json(
            r#"{"a":[[0,1],[-2,-3]],"b":[[0],[1]],"c":[[1,0]],"d":[[0.5]],"dt":0.1,
                "inputs":["f"],"outputs":["x"]}"#,
        )
        .unwrap();
        let Model::Ss(ss) = &s.model else {
            panic!("state space expected")
        };
        let f = SystemFile::from_ss(ss);
        assert_eq!(f.dt, Some(0.1));
        assert_eq!(f.inputs, Some(vec!["f".to_string()]));
        assert_eq!(f.states, None);
        let back = f.into_system("again").unwrap();
        assert_eq!(back.output_names(), vec!["x".to_string()]);
    }

    /// Regression (review of issue 2): the file of a static gain (0 states, e.g. c2d of one)
    /// did not read back.
    #[test]
    fn static_gain_round_trip() {
        let d = teleop_lti::Mat::from_fn(2, 3, |i, j| (i * 3 + j) as f64 - 2.0);
        let ss = Ss::gain(d.clone(), TimeDomain::Discrete(0.1)).unwrap();
        let f = SystemFile::from_ss(&ss);
        let text = serde_json::to_string(&f).unwrap();
        let back = json(&text).unwrap();
        let Model::Ss(ss2) = &back.model else {
            panic!("state space expected")
        };
        assert_eq!((ss2.nstates(), ss2.noutputs(), ss2.ninputs()), (0, 2, 3));
        assert_eq!(ss2.d(), &d);
        assert_eq!(back.domain(), TimeDomain::Discrete(0.1));
        // the form an older writer produced (c with empty rows) reads too
        let s = json(r#"{"a":[],"b":[],"c":[[],[]],"d":[[1],[2]]}"#).unwrap();
        assert_eq!((s.noutputs(), s.ninputs()), (2, 1));
    }
}
