//! The error type of `teleop-robust`.
//!
//! Each variant carries the offending values so that a caller can say what is wrong.

/// Errors of the robustness crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RobustError {
    /// An error of the linear-systems core.
    #[error(transparent)]
    Lti(#[from] teleop_lti::LtiError),
    /// The input is malformed: wrong size, non-finite, inconsistent block structure.
    #[error("{0}")]
    Invalid(String),
    /// H∞ synthesis assumption (A1) fails: a mode of `A` with `Re λ ≥ 0` is not controllable
    /// from the control input `u` (`rank [A − λI, B2] < n`), so no controller stabilises the plant.
    #[error(
        "(A, B2) is not stabilisable: the mode {re:.6e}{im:+.6e}j of A is not controllable \
         from the control inputs u (rank [A - lambda I, B2] < n)"
    )]
    NotStabilisable {
        /// Real part of the uncontrollable mode (rad/s).
        re: f64,
        /// Imaginary part of the uncontrollable mode (rad/s).
        im: f64,
    },
    /// H∞ synthesis assumption (A1) fails: a mode of `A` with `Re λ ≥ 0` is not observable from
    /// the measurement `y` (`rank [A − λI; C2] < n`).
    #[error(
        "(C2, A) is not detectable: the mode {re:.6e}{im:+.6e}j of A is not observable from \
         the measurements y (rank [A - lambda I; C2] < n)"
    )]
    NotDetectable {
        /// Real part of the unobservable mode (rad/s).
        re: f64,
        /// Imaginary part of the unobservable mode (rad/s).
        im: f64,
    },
    /// H∞ synthesis assumption (A2) fails: `D12` (z × u) does not have full column rank, i.e.
    /// some control direction is not penalised at high frequency (a singular problem).
    #[error(
        "D12 ({rows}x{cols}, from u to z) does not have full column rank (smallest/largest \
         singular value {ratio:.2e}): every control input must be weighted in z"
    )]
    D12RankDeficient {
        /// Rows of D12 (number of performance outputs z).
        rows: usize,
        /// Columns of D12 (number of control inputs u).
        cols: usize,
        /// σ_min(D12)/σ_max(D12) (0 when D12 is zero or too short).
        ratio: f64,
    },
    /// H∞ synthesis assumption (A2) fails: `D21` (y × w) does not have full row rank, i.e.
    /// some measurement is free of noise (a singular problem).
    #[error(
        "D21 ({rows}x{cols}, from w to y) does not have full row rank (smallest/largest \
         singular value {ratio:.2e}): every measurement must be corrupted by some w"
    )]
    D21RankDeficient {
        /// Rows of D21 (number of measurements y).
        rows: usize,
        /// Columns of D21 (number of exogenous inputs w).
        cols: usize,
        /// σ_min(D21)/σ_max(D21) (0 when D21 is zero or too wide).
        ratio: f64,
    },
    /// H∞ synthesis assumption (A3) or (A4) fails: `[A − jωI, B2; C1, D12]` loses column rank,
    /// or `[A − jωI, B1; C2, D21]` loses row rank, at the reported ω.
    #[error(
        "{pencil} loses rank at s = j*{omega:.6e} rad/s: an imaginary-axis zero{}",
        axis_hint(*.plant_pole)
    )]
    ImaginaryAxisZero {
        /// Which pencil: `"[A - jwI, B2; C1, D12] (P12)"` or `"[A - jwI, B1; C2, D21] (P21)"`.
        pencil: String,
        /// The frequency ω ≥ 0 (rad/s) of the zero.
        omega: f64,
        /// Whether jω is also a pole of the plant (e.g. an integrator not driven by w or not
        /// seen in z), which `AxisPoles::Shift` treats.
        plant_pole: bool,
    },
    /// No γ up to the search bound admits a stabilising controller with `‖T_zw‖∞ < γ`.
    #[error(
        "no stabilising H-infinity controller for any gamma <= {gamma_max:e} (last attempt: \
         {reason})"
    )]
    NoHinfSolution {
        /// The largest γ tried.
        gamma_max: f64,
        /// Why the last γ failed (which Riccati equation or the coupling condition).
        reason: String,
    },
    /// H∞ synthesis at a fixed γ is infeasible.
    #[error("no stabilising H-infinity controller with gain below gamma = {gamma}: {reason}")]
    HinfInfeasible {
        /// The requested γ.
        gamma: f64,
        /// Which condition failed.
        reason: String,
    },
    /// A robust stability margin was asked of a loop that is not stable nominally (a root
    /// with Re s ≥ 0, a neutral mode included): the margin is undefined.
    #[error(
        "the nominal loop is not stable (rightmost characteristic root {re:.6e}{im:+.6e}j): \
         a robust stability margin needs a stable nominal loop"
    )]
    NominalUnstable {
        /// Real part of the rightmost root, 1/s.
        re: f64,
        /// Imaginary part of the rightmost root, 1/s.
        im: f64,
    },
    /// A numerical computation failed where the input was valid (e.g. no upper bound of μ
    /// could be certified because Mᴴ D M overflows).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// The hint appended to [`RobustError::ImaginaryAxisZero`].
fn axis_hint(plant_pole: bool) -> &'static str {
    if plant_pole {
        " at a pole of the plant (a mode on the imaginary axis, e.g. an integrator, that w does \
         not drive or z does not see): shift it with AxisPoles::Shift (CLI --shift-axis-poles \
         EPS) or change the weights"
    } else {
        " of the plant (change the weights)"
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, RobustError>;
