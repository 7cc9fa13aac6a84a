//! The error type of `teleop-lti`.
//!
//! Every fallible operation returns [`LtiError`]; each variant carries the offending values so a
//! caller (for example the CLI) can print a message that says what is wrong without re-deriving it.

use crate::domain::TimeDomain;

/// Errors of the linear-systems core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LtiError {
    /// A matrix or vector has the wrong size.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    Dimension {
        /// Which object or relation failed, e.g. "rows of B vs rows of A".
        what: String,
        /// The expected size.
        expected: usize,
        /// The size found.
        got: usize,
    },
    /// A matrix given as nested rows has rows of different lengths.
    #[error("{what} is ragged: row {row} has {got} entries, row 0 has {expected}")]
    Ragged {
        /// Which matrix.
        what: String,
        /// The first offending row.
        row: usize,
        /// Length of row 0.
        expected: usize,
        /// Length of the offending row.
        got: usize,
    },
    /// A value is NaN or infinite where a finite number is required.
    #[error("{what} contains a non-finite value (NaN or infinity)")]
    NonFinite {
        /// Which input.
        what: String,
    },
    /// A result exists but lies beyond the double-precision range (about 1.8e308), or
    /// would be rounded to nothing.
    #[error("{what} is beyond the double-precision range: {reason}")]
    OutOfRange {
        /// The quantity.
        what: String,
        /// Why, with the magnitudes involved.
        reason: String,
    },
    /// Two systems with different time domains were combined.
    #[error("cannot combine a {left} system with a {right} system")]
    DomainMismatch {
        /// Time domain of the left operand.
        left: TimeDomain,
        /// Time domain of the right operand.
        right: TimeDomain,
    },
    /// A sampling period is not a positive finite number.
    #[error("sampling period must be positive and finite, got {}", compact(*.0))]
    InvalidSamplingPeriod(f64),
    /// The operation needs a continuous-time system (or a sampled one) and got the other.
    #[error("{operation} needs a {expected} system, got a {got} one")]
    WrongDomain {
        /// The operation attempted.
        operation: String,
        /// "continuous" or "sampled".
        expected: String,
        /// The system's time domain.
        got: TimeDomain,
    },
    /// An argument is outside its valid range.
    #[error("invalid argument {name}: {reason}")]
    InvalidArgument {
        /// Argument name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A transfer function with a zero (or all-zero) denominator.
    #[error("denominator polynomial is zero")]
    ZeroDenominator,
    /// A transfer function whose numerator degree exceeds its denominator degree.
    #[error("transfer function is improper (numerator degree {num} > denominator degree {den})")]
    Improper {
        /// Numerator degree.
        num: usize,
        /// Denominator degree.
        den: usize,
    },
    /// An operation needs an asymptotically stable system.
    #[error(
        "{operation} needs a stable system; the pole {} is not stable",
        compact_complex(*pole_re, *pole_im)
    )]
    Unstable {
        /// The operation attempted.
        operation: String,
        /// Real part of an offending pole.
        pole_re: f64,
        /// Imaginary part of an offending pole.
        pole_im: f64,
    },
    /// A quantity is infinite (e.g. H2 norm with a direct feedthrough).
    #[error("{what} is infinite: {reason}")]
    Infinite {
        /// The quantity.
        what: String,
        /// Why.
        reason: String,
    },
    /// A matrix that must be invertible is (numerically) singular.
    #[error("{what} is singular (reciprocal condition estimate {rcond:e})")]
    Singular {
        /// Which matrix.
        what: String,
        /// Reciprocal condition estimate (0 when exactly singular).
        rcond: f64,
    },
    /// A Riccati equation has no stabilising solution.
    #[error("{equation} has no stabilising solution: {reason}")]
    NoStabilisingSolution {
        /// "CARE" or "DARE".
        equation: String,
        /// Why (eigenvalues on the stability boundary, singular U11, ...).
        reason: String,
    },
    /// A Lyapunov or Sylvester equation is singular (λᵢ + λⱼ = 0, or λᵢλⱼ = 1 for discrete).
    #[error("{equation} is singular: eigenvalues {lambda_i} and {lambda_j} are reflected")]
    SingularLyapunov {
        /// Which equation.
        equation: String,
        /// One eigenvalue, as text.
        lambda_i: String,
        /// The other eigenvalue, as text.
        lambda_j: String,
    },
    /// An iterative or direct numerical routine failed to converge.
    #[error("{routine} did not converge: {reason}")]
    NoConvergence {
        /// The routine.
        routine: String,
        /// Details.
        reason: String,
    },
    /// A signal name used twice where names must be unique.
    #[error("duplicate signal name {name:?} among {role}")]
    DuplicateSignal {
        /// The name.
        name: String,
        /// "inputs", "outputs", "external inputs", ...
        role: String,
    },
    /// A signal name that no system provides.
    #[error("unknown signal {name:?} (known: {known})")]
    UnknownSignal {
        /// The name.
        name: String,
        /// Comma-separated list of names that exist.
        known: String,
    },
    /// A named interconnection contains an algebraic loop (I − D·K singular).
    #[error("algebraic loop through signals {signals}: the feedthrough loop I - D K is singular")]
    AlgebraicLoop {
        /// The signals on the loop, comma-separated.
        signals: String,
    },
    /// A delay is negative or not finite.
    #[error("delay must be non-negative and finite, got {0}")]
    InvalidDelay(f64),
    /// A delay loop whose delayed feedthrough has a cycle: a neutral delay-differential
    /// equation, whose essential spectrum (roots of `det(I − D e^{−sτ}) = 0`) is not handled.
    #[error("neutral delay loop: the delay-to-delay feedthrough D has a cycle (spectral radius of D {rho}, of |D| {rho_abs}); {}", if *rho >= 1.0 { "rho(D) >= 1: the difference operator is not stable, the loop has roots accumulating at or right of the imaginary axis" } else { "the essential spectrum of neutral loops is not analysed" })]
    NeutralLoop {
        /// Spectral radius `ρ(D)` of the delayed feedthrough (of the delay channels).
        rho: f64,
        /// Spectral radius `ρ(|D|)` of its entrywise modulus (`< 1`: strongly stable).
        rho_abs: f64,
    },
}

/// Result alias for this crate.
pub type Result<T> = std::result::Result<T, LtiError>;

/// A number for a message: at most 10 significant digits (the shortest form that rounds to
/// them), fixed notation for magnitudes in [1e-5, 1e10), exponent notation otherwise, so a value
/// such as 1e-300 prints as `1e-300` and not with 300 digits. `inf`, `-inf`, `nan` as such.
pub fn compact(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return if x.is_nan() {
            "nan".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    // round to 10 significant digits first, so the exponent is that of the rounded value
    let sci = format!("{x:.9e}");
    let (mantissa, e) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = e.parse().unwrap_or(0);
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if (-5..10).contains(&exp) {
        let decimals = (9 - exp).max(0) as usize;
        trim(format!("{x:.decimals$}"))
    } else {
        format!("{}e{exp}", trim(mantissa.to_string()))
    }
}

/// A complex number for a message, `re+imj` with both parts [`compact`] (`-1e-300+2j`).
pub fn compact_complex(re: f64, im: f64) -> String {
    let im_s = compact(im);
    let sign = if im_s.starts_with('-') { "" } else { "+" };
    format!("{}{sign}{im_s}j", compact(re))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (review of issue 2): messages printed poles with ~300 digits.
    #[test]
    fn messages_print_numbers_compactly() {
        assert_eq!(compact(1e-300), "1e-300");
        assert_eq!(compact(-2.5e12), "-2.5e12");
        assert_eq!(compact(1.0 / 3.0), "0.3333333333");
        assert_eq!(compact(9.9999999999e9), "1e10");
        assert_eq!(compact(12345.678), "12345.678");
        assert_eq!(compact(0.0), "0");
        assert_eq!(compact(f64::NEG_INFINITY), "-inf");
        assert_eq!(compact_complex(1e-300, -2.0), "1e-300-2j");
        let e = LtiError::Unstable {
            operation: "h2_norm".into(),
            pole_re: 1e-300,
            pole_im: 0.0,
        };
        assert_eq!(
            e.to_string(),
            "h2_norm needs a stable system; the pole 1e-300+0j is not stable"
        );
    }
}
