//! The error type of `teleop-ident`.
//!
//! Each variant carries the offending values so that a caller can say what is wrong.

/// Errors of the identification crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentError {
    /// An error of the linear-systems core.
    #[error(transparent)]
    Lti(#[from] teleop_lti::LtiError),
    /// The input is malformed: wrong size, non-finite, inconsistent block structure.
    #[error("{0}")]
    Invalid(String),
    /// A CSV log is malformed: `line` is 1-based, `column` names the column when one is at fault.
    #[error("line {line}{}: {message}", column.as_ref().map(|c| format!(", column `{c}`")).unwrap_or_default())]
    Csv {
        /// 1-based line number in the file.
        line: usize,
        /// The column at fault, if any.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A log lacks a column the analysis needs.
    #[error("missing column `{name}` (the log has: {available})")]
    MissingColumn {
        /// The column asked for.
        name: String,
        /// The columns the log has, comma-separated.
        available: String,
    },
    /// The data do not determine the answer (collinear points, too few samples, no excitation).
    #[error("{0}")]
    Degenerate(String),
    /// A design violates a constraint: `constraint` names it (with the seed equation), `value`
    /// and `limit` are the two sides of the violated inequality `value <= limit`.
    #[error("infeasible: {constraint}: {} > {} {unit} ({})", compact(*value), compact(*limit), excess(*value, *limit))]
    Infeasible {
        /// The constraint, e.g. `seed 002 eq. (19a) V_ref`.
        constraint: String,
        /// The left-hand side.
        value: f64,
        /// The bound it exceeds.
        limit: f64,
        /// The unit of both sides.
        unit: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, IdentError>;

use teleop_lti::error::compact;

/// How far `value` exceeds `limit`, for a message: in percent of the limit when that is a
/// finite number (`over by 12.5%`), else as the difference (a limit of 0 gave "over by inf%").
fn excess(value: f64, limit: f64) -> String {
    let pct = 100.0 * (value - limit) / limit.abs();
    if limit != 0.0 && pct.is_finite() {
        // four significant digits are enough for a percentage (7.576%, not 7.575757576%)
        let rounded: f64 = format!("{pct:.3e}").parse().unwrap_or(pct);
        format!("over by {}%", compact(rounded))
    } else {
        format!("over by {}", compact(value - limit))
    }
}
