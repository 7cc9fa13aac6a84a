//! The error type of `teleop-sim`.
//!
//! Each variant carries the offending key, value or line so that a caller (the CLI) can say what
//! is wrong without re-deriving it.

use std::fmt;

/// Errors of the simulation crate.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// An error of the linear-systems core (discretisation, sizes, domains).
    Lti(teleop_lti::LtiError),
    /// A parameter is out of its valid range.
    Parameter {
        /// The parameter's name, e.g. `network.delay`.
        key: String,
        /// The offending value.
        value: f64,
        /// What is wrong, e.g. "must be >= 0".
        problem: String,
    },
    /// A structural problem (mismatched lengths, unknown column, ...).
    Invalid(String),
    /// A malformed CSV file; `line` is 1-based (the header is line 1).
    Csv {
        /// The file, or `<input>` for a reader without a name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong on that line.
        problem: String,
    },
    /// A file could not be read or written.
    Io {
        /// The file.
        file: String,
        /// The operating-system message.
        message: String,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Lti(e) => write!(f, "{e}"),
            SimError::Parameter {
                key,
                value,
                problem,
            } => write!(
                f,
                "{} = {}: {problem}",
                teleop_lti::message::key(key),
                teleop_lti::error::compact(*value)
            ),
            SimError::Invalid(s) => write!(f, "{s}"),
            SimError::Csv {
                file,
                line,
                problem,
            } => write!(f, "{file}:{line}: {problem}"),
            SimError::Io { file, message } => write!(f, "{file}: {message}"),
        }
    }
}

impl std::error::Error for SimError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SimError::Lti(e) => Some(e),
            _ => None,
        }
    }
}

impl From<teleop_lti::LtiError> for SimError {
    fn from(e: teleop_lti::LtiError) -> Self {
        SimError::Lti(e)
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, SimError>;

/// Check that `value` is finite and satisfies `ok`; `problem` says what was required.
pub(crate) fn check(key: &str, value: f64, ok: bool, problem: &str) -> Result<()> {
    let problem = if !value.is_finite() {
        "must be a finite number"
    } else if !ok {
        problem
    } else {
        return Ok(());
    };
    Err(SimError::Parameter {
        key: key.to_string(),
        value,
        problem: problem.to_string(),
    })
}

/// `value` must be finite and > 0.
pub(crate) fn positive(key: &str, value: f64) -> Result<()> {
    check(key, value, value > 0.0, "must be > 0")
}

/// `value` must be finite and >= 0.
pub(crate) fn non_negative(key: &str, value: f64) -> Result<()> {
    check(key, value, value >= 0.0, "must be >= 0")
}

/// `value` must be a probability in [0, 1].
pub(crate) fn probability(key: &str, value: f64) -> Result<()> {
    check(
        key,
        value,
        (0.0..=1.0).contains(&value),
        "must be a probability in [0, 1]",
    )
}

/// The number of whole steps of `dt` in `duration`, failing unless `duration` is a multiple of
/// `dt` to 1e-9 relative (a delay that is not a whole number of steps cannot be exact).
///
/// The count is checked against [`MAX_DELAY_STEPS`](teleop_lti::limits::MAX_DELAY_STEPS) before
/// anything is sized by it (a delay line holds one packet per step).
pub(crate) fn whole_steps(key: &str, duration: f64, dt: f64) -> Result<usize> {
    non_negative(key, duration)?;
    let ratio = duration / dt;
    let limit = teleop_lti::limits::MAX_DELAY_STEPS;
    if teleop_lti::limits::steps(ratio, limit).is_none() {
        return Err(SimError::Parameter {
            key: key.to_string(),
            value: duration,
            problem: teleop_lti::limits::steps_message(duration, dt, limit),
        });
    }
    let n = ratio.round();
    if (ratio - n).abs() > 1e-9 * ratio.abs().max(1.0) {
        return Err(SimError::Parameter {
            key: key.to_string(),
            value: duration,
            problem: format!(
                "must be a whole number of steps of {} s (it is {} steps)",
                teleop_lti::error::compact(dt),
                teleop_lti::error::compact(ratio)
            ),
        });
    }
    Ok(n as usize)
}
