//! The human-teleoperation loop closed by its terminations, and its stability at zero delay and
//! independent of delay (seed 000 §II-E and Appendix).
//!
//! The diagram of a [`HumanTeleop`] is terminated on the operator side by the operator model of
//! seed 000 eqs (3)–(6) (state form eq. (40)),
//!
//! ```text
//!   m_o ẍ_o + b_o ẋ_o = f_h + f_o,   f_o = −k_o1 x_o − k_o2 ẋ_o + k_a x_a,   ẋ_a = x_o* − x_o,
//! ```
//!
//! driven by the desired motion x_o* (the loop's only input, `"x_o_star"`), and on the novice
//! side by the environment of eq. (2), `f_n = −(b_e ẋ_n + k_e x_n)`. The result
//! ([`closed_loop`]) is a [`DelaySs`] with the exact channel delays; at τ = 0
//! ([`closed_loop_ss`]) it is an [`Ss`] with six states — the state space of seed 000
//! eq. (44), except that the novice receives the haptic-device force f_h as in eq. (8)
//! (docs/seed-notes.md), not the operator force f_o of eqs (42)–(44).
//!
//! * [`closed_loop_poles`]: eigenvalues at τ = 0 classified as stable / marginal / unstable,
//!   with *neutral modes* (poles on the imaginary axis to a stated tolerance) reported as such:
//!   without local feedback (`k_pn = k_fn = 0`, e.g. PP, PF, M) the virtual tool integrates
//!   ẋ_o, `x_ν − x_o` is conserved and the loop has an exact zero eigenvalue.
//! * [`routh_hurwitz_h21`]: the Routh–Hurwitz condition of seed 000 eq. (35).
//! * [`DelayDifferentialForm`]: the retarded delay-differential equation
//!   `ẋ = A₀ x + Σ_θ A_θ x(t − θ) + …` of any [`DelaySs`] whose delay channels do not loop
//!   through direct feedthrough (seed 000 eq. (46) generalised), and [`delay_independent`],
//!   the sufficient delay-independent test of eq. (47).

use crate::error::{ModelError, Result};
use crate::human::law::gain_block;
use crate::human::HumanTeleop;
use crate::params::{Environment, Novice, Operator};
use faer::Side;
use teleop_lti::{linalg, Complex64, DelaySs, LtiError, Mat, Ss, TimeDomain};

/// The closed loop's external input: the operator's desired position x_o*, m.
pub const CLOSED_LOOP_INPUTS: [&str; 1] = ["x_o_star"];

/// The closed loop's outputs: operator position and velocity (m, m/s), operator force f_o (N),
/// haptic-device force f_h (N), virtual-tool position x_ν (m), novice position and velocity
/// (m, m/s), novice/environment force f_n (N).
pub const CLOSED_LOOP_OUTPUTS: [&str; 8] =
    ["x_o", "v_o", "f_o", "f_h", "x_nu", "x_n", "v_n", "f_n"];

/// The operator model of seed 000 eqs (3)–(6) in the state form of eq. (40): inputs
/// `[f_h, x_o_star]`, states `[x_o, v_o, x_a]`, outputs `[x_o, v_o, f_o]`.
///
/// ```text
///   ẋ_o = v_o,   m_o v̇_o = −k_o1 x_o − (b_o + k_o2) v_o + k_a x_a + f_h,   ẋ_a = x_o* − x_o,
///   f_o = −k_o1 x_o − k_o2 v_o + k_a x_a.
/// ```
///
/// Alone (f_h = 0) its poles are the roots of `m_o s³ + (b_o + k_o2) s² + k_o1 s + k_a` — with
/// seed 000 Table I, `0.1 s³ + 80.1 s² + 0.01 s + 100`, which has a right-half-plane pair
/// (docs/seed-notes.md).
pub fn operator_block(op: &Operator) -> Result<Ss> {
    op.validate("operator")?;
    let m = op.m_o;
    Ok(Ss::from_rows(
        &[
            vec![0.0, 1.0, 0.0],
            vec![-op.k_o1 / m, -(op.b_o + op.k_o2) / m, op.k_a / m],
            vec![-1.0, 0.0, 0.0],
        ],
        &[vec![0.0, 0.0], vec![1.0 / m, 0.0], vec![0.0, 1.0]],
        &[
            vec![1.0, 0.0, 0.0],
            vec![0.0, 1.0, 0.0],
            vec![-op.k_o1, -op.k_o2, op.k_a],
        ],
        &[],
        TimeDomain::Continuous,
    )?
    .with_input_names(&["f_h", "x_o_star"])?
    .with_output_names(&["x_o", "v_o", "f_o"])?
    .with_state_names(&["x_o", "v_o", "x_a"])?)
}

/// The environment of seed 000 eq. (2), `f_n = −(b_e ẋ_n + k_e x_n)`: a gain block from
/// `[x_n, v_n]` to `f_n`.
pub fn environment_block(env: &Environment) -> Result<Ss> {
    env.validate("environment")?;
    gain_block("f_n", &[("x_n", -env.k_e), ("v_n", -env.b_e)])
}

/// The loop of `sys` terminated by the operator model and the environment, with the exact
/// channel delays: a [`DelaySs`] from [`CLOSED_LOOP_INPUTS`] to [`CLOSED_LOOP_OUTPUTS`]. For
/// `sys.tau() = 0` it has no delay channels.
pub fn closed_loop(sys: &HumanTeleop, op: &Operator, env: &Environment) -> Result<DelaySs> {
    let mut ic = sys.diagram()?;
    ic.add(&operator_block(op)?).add(&environment_block(env)?);
    Ok(ic.build(&CLOSED_LOOP_INPUTS, &CLOSED_LOOP_OUTPUTS)?)
}

/// The loop at zero delay as a state space (six states: `x_o, v_o, x_a` of the operator,
/// `x_nu, x_n, v_n` of the virtual tool and the novice) whatever `sys.tau()` is.
pub fn closed_loop_ss(sys: &HumanTeleop, op: &Operator, env: &Environment) -> Result<Ss> {
    let cl = closed_loop(&sys.with_delay(0.0)?, op, env)?;
    debug_assert_eq!(cl.ndelays(), 0);
    Ok(cl.into_parts().0)
}

/// Stability verdict of a set of poles (continuous time).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stability {
    /// Every pole has `Re λ < −tol`.
    Stable,
    /// No pole has `Re λ > tol`, and at least one is neutral (`|Re λ| ≤ tol`).
    Marginal,
    /// Some pole has `Re λ > tol`.
    Unstable,
}

impl std::fmt::Display for Stability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stability::Stable => "stable",
            Stability::Marginal => "marginal",
            Stability::Unstable => "unstable",
        })
    }
}

/// Default relative tolerance of neutral modes: a pole is neutral when
/// `|Re λ| ≤ 1e-8 · max(1, max_k |λ_k|)`. Rounding in the eigenvalues of a loop with poles up
/// to ~10³ (seed 000 Table I: −801) is ~10⁻¹³; the Table I operator's own right-half-plane
/// pair (Re ≈ 7·10⁻⁴) is far above the tolerance.
pub const NEUTRAL_RTOL: f64 = 1e-8;

/// Closed-loop poles with their stability verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopPoles {
    /// All poles, sorted by real part then imaginary part.
    pub poles: Vec<Complex64>,
    /// The verdict; a loop whose only non-stable poles are neutral is [`Stability::Marginal`].
    pub stable: Stability,
    /// The poles with `|Re λ| ≤ tolerance` (e.g. the exact zero eigenvalue of a loop without
    /// local feedback).
    pub neutral_modes: Vec<Complex64>,
    /// The absolute tolerance on `Re λ` used: `rtol · max(1, max |λ|)`.
    pub tolerance: f64,
}

impl ClosedLoopPoles {
    /// Classify `poles` with the relative tolerance `rtol` (see [`NEUTRAL_RTOL`]).
    pub fn classify(mut poles: Vec<Complex64>, rtol: f64) -> Self {
        linalg::sort_complex(&mut poles);
        // a sampled pole at z = 0 maps to Re s = −∞ (decaying in one step): it is stable and
        // does not set the scale of the tolerance
        let scale = poles
            .iter()
            .map(|p| p.norm())
            .filter(|r| r.is_finite())
            .fold(1.0, f64::max);
        let tolerance = rtol * scale;
        let neutral_modes: Vec<Complex64> = poles
            .iter()
            .copied()
            .filter(|p| p.re.abs() <= tolerance)
            .collect();
        let stable = if poles.iter().any(|p| p.re > tolerance) {
            Stability::Unstable
        } else if neutral_modes.is_empty() {
            Stability::Stable
        } else {
            Stability::Marginal
        };
        ClosedLoopPoles {
            poles,
            stable,
            neutral_modes,
            tolerance,
        }
    }
}

/// The poles of the loop at τ = 0 ([`closed_loop_ss`]) classified with [`NEUTRAL_RTOL`].
pub fn closed_loop_poles(
    sys: &HumanTeleop,
    op: &Operator,
    env: &Environment,
) -> Result<ClosedLoopPoles> {
    let cl = closed_loop_ss(sys, op, env)?;
    Ok(ClosedLoopPoles::classify(cl.poles()?, NEUTRAL_RTOL))
}

/// The value of a stability condition and whether it holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// The condition's left-hand side (it holds when positive, resp. negative, as documented).
    pub value: f64,
    /// Whether it holds.
    pub holds: bool,
}

/// The Routh–Hurwitz condition of seed 000 eq. (35) for h21 of the PFPF architecture at τ = 0:
/// `value = b_n (k_n + k_pn b_n) − m_n k_pn k_n`, holding when `value > 0`.
///
/// h21's denominator is `G_n⁻¹ s + k_pn`, i.e. the cubic
/// `m_n s³ + b_n s² + (k_n + k_pn b_n) s + k_pn k_n` (over `b_n s + k_n`); with `m_n, k_n > 0`
/// and `k_pn ≥ 0` its coefficients are non-negative and Routh–Hurwitz for a cubic
/// (`a₂ a₁ > a₃ a₀`) is eq. (35). For `k_pn = 0` the cubic's root at `s = 0` cancels with
/// h21's numerator and eq. (35) reads `b_n k_n > 0`, the stability of G_n. The condition does
/// not involve k_fn: at τ = 0 the PFPF denominator does not contain it.
pub fn routh_hurwitz_h21(novice: &Novice, k_pn: f64) -> Result<Condition> {
    novice.validate("novice")?;
    crate::error::non_negative("gains.k_pn", k_pn)?;
    let value = novice.b_n * (novice.k_n + k_pn * novice.b_n) - novice.m_n * k_pn * novice.k_n;
    Ok(Condition {
        value,
        holds: value > 0.0,
    })
}

/// One delayed term `θ` of a [`DelayDifferentialForm`].
#[derive(Debug, Clone)]
pub struct DelayTerm {
    /// The delay θ, s (a sum of channel delays).
    pub delay: f64,
    /// `A_θ` (n × n), coefficient of `x(t − θ)` in `ẋ`.
    pub a: Mat<f64>,
    /// `B_θ` (n × m), coefficient of `u(t − θ)` in `ẋ`.
    pub b: Mat<f64>,
    /// `C_θ` (p × n), coefficient of `x(t − θ)` in `y`.
    pub c: Mat<f64>,
    /// `D_θ` (p × m), coefficient of `u(t − θ)` in `y`.
    pub d: Mat<f64>,
}

/// A retarded delay-differential system
///
/// ```text
///   ẋ(t) = A₀ x(t) + Σ_θ A_θ x(t − θ) + B₀ u(t) + Σ_θ B_θ u(t − θ),
///   y(t) = C₀ x(t) + Σ_θ C_θ x(t − θ) + D₀ u(t) + Σ_θ D_θ u(t − θ),
/// ```
///
/// seed 000 eq. (46) generalised to any delays. Built from a [`DelaySs`] by
/// [`Self::from_delay_ss`].
#[derive(Debug, Clone)]
pub struct DelayDifferentialForm {
    /// `A₀` (n × n).
    pub a0: Mat<f64>,
    /// `B₀` (n × m).
    pub b0: Mat<f64>,
    /// `C₀` (p × n).
    pub c0: Mat<f64>,
    /// `D₀` (p × m).
    pub d0: Mat<f64>,
    /// The delayed terms, by increasing delay; terms whose four matrices are all zero are
    /// omitted.
    pub terms: Vec<DelayTerm>,
}

/// The resolved part of the delay-channel signals at one delay θ: `(W_θ, V_θ)` with
/// `w(t) ∋ W_θ x(t − θ) + V_θ u(t − θ)`.
type Resolved = (Mat<f64>, Mat<f64>);

/// Relative tolerance under which two sums of channel delays are the same delay.
const DELAY_MERGE_RTOL: f64 = 1e-12;

fn same_delay(a: f64, b: f64) -> bool {
    (a - b).abs() <= DELAY_MERGE_RTOL * a.abs().max(b.abs())
}

/// Index of the entry of `list` with delay `theta`, inserting `make()` if none.
fn slot<T>(list: &mut Vec<(f64, T)>, theta: f64, make: impl FnOnce() -> T) -> usize {
    match list.iter().position(|(t, _)| same_delay(*t, theta)) {
        Some(i) => i,
        None => {
            list.push((theta, make()));
            list.len() - 1
        }
    }
}

impl DelayDifferentialForm {
    /// The delay-differential form of `sys`, the LFT `F_l(P, diag(e^{−sτ_i}))` of its inner
    /// system `P`:
    ///
    /// ```text
    ///   ẋ = A x + B₁ u + B₂ w,   y = C₁ x + D₁₁ u + D₁₂ w,   z = C₂ x + D₂₁ u + D₂₂ w,
    ///   w_i(t) = z_i(t − τ_i).
    /// ```
    ///
    /// The delay-to-delay feedthrough is expanded: `w(t)` is written as
    /// `Σ_θ (W_θ x(t − θ) + V_θ u(t − θ))` by substituting `w_j(t − θ) = C₂ⱼ x(t − θ − τ_j) +
    /// D₂₁ⱼ u(…) + D₂₂ⱼ w(t − θ − τ_j)` until no `w` remains, merging equal delays (to 10⁻¹²
    /// relative). This terminates after at most k substitutions (k channels) exactly when the
    /// channels do not form a loop through D₂₂; otherwise the system is of neutral type (or has
    /// an algebraic loop through zero delays) and has no retarded form:
    /// [`ModelError::Invalid`]. Then `A₀ = A + B₂ W₀`, `A_θ = B₂ W_θ`, and likewise for
    /// `B, C, D`. For the loop of seed 000 this is eq. (46) with the delays of eqs (11)–(12):
    /// novice signals reach the operator after τ, operator signals the novice after τ, and the
    /// haptic force f_h — itself made of delayed novice signals — after τ and 2τ.
    ///
    /// Sampled systems are rejected ([`ModelError::Lti`] with [`LtiError::WrongDomain`]).
    pub fn from_delay_ss(sys: &DelaySs) -> Result<Self> {
        if !sys.domain().is_continuous() {
            return Err(LtiError::WrongDomain {
                operation: "delay-differential form".into(),
                expected: "continuous".into(),
                got: sys.domain(),
            }
            .into());
        }
        let p = sys.inner();
        let (n, m, q, k) = (sys.nstates(), sys.ninputs(), sys.noutputs(), sys.ndelays());
        let (a, b, c, d) = (p.a(), p.b(), p.c(), p.d());
        let taus = sys.delays();
        // partitions of the inner system
        let b1 = b.as_ref().subcols(0, m).to_owned();
        let b2 = b.as_ref().subcols(m, k).to_owned();
        let c1 = c.as_ref().subrows(0, q).to_owned();
        let c2 = c.as_ref().subrows(q, k).to_owned();
        let d11 = d.as_ref().submatrix(0, 0, q, m).to_owned();
        let d12 = d.as_ref().submatrix(0, m, q, k).to_owned();
        let d21 = d.as_ref().submatrix(q, 0, k, m).to_owned();
        let d22 = d.as_ref().submatrix(q, m, k, k).to_owned();

        // resolved: θ → (W_θ (k × n), V_θ (k × m)); pending: θ → M_θ (k × k), w(t) = … + M w(t−θ)
        let mut resolved: Vec<(f64, Resolved)> = Vec::new();
        let mut pending: Vec<(f64, Mat<f64>)> = vec![(0.0, Mat::identity(k, k))];
        let mut level = 0;
        while !pending.is_empty() {
            if level > k {
                return Err(ModelError::Invalid(
                    "the delay channels loop through direct feedthrough (a system of neutral \
                     type, or an algebraic loop through zero delays): no retarded \
                     delay-differential form exists"
                        .into(),
                ));
            }
            let mut next: Vec<(f64, Mat<f64>)> = Vec::new();
            for (theta, mm) in &pending {
                for j in 0..k {
                    let col = mm.as_ref().col(j);
                    if col.iter().all(|v| *v == 0.0) {
                        continue;
                    }
                    let th = theta + taus[j];
                    let i = slot(&mut resolved, th, || (Mat::zeros(k, n), Mat::zeros(k, m)));
                    let (wx, wu) = &mut resolved[i].1;
                    for r in 0..k {
                        let cr = col[r];
                        if cr == 0.0 {
                            continue;
                        }
                        for s in 0..n {
                            wx[(r, s)] += cr * c2[(j, s)];
                        }
                        for s in 0..m {
                            wu[(r, s)] += cr * d21[(j, s)];
                        }
                    }
                    if (0..k).all(|l| d22[(j, l)] == 0.0) {
                        continue;
                    }
                    let i = slot(&mut next, th, || Mat::zeros(k, k));
                    let nm = &mut next[i].1;
                    for r in 0..k {
                        for l in 0..k {
                            nm[(r, l)] += col[r] * d22[(j, l)];
                        }
                    }
                }
            }
            next.retain(|(_, mm)| linalg::max_abs(mm.as_ref()) > 0.0);
            pending = next;
            level += 1;
        }

        let mut form = DelayDifferentialForm {
            a0: a.clone(),
            b0: b1,
            c0: c1,
            d0: d11,
            terms: Vec::new(),
        };
        resolved.sort_by(|x, y| x.0.total_cmp(&y.0));
        for (theta, (wx, wu)) in resolved {
            let (ta, tb, tc, td) = (&b2 * &wx, &b2 * &wu, &d12 * &wx, &d12 * &wu);
            if theta == 0.0 {
                form.a0 += ta;
                form.b0 += tb;
                form.c0 += tc;
                form.d0 += td;
                continue;
            }
            let zero = [&ta, &tb, &tc, &td]
                .iter()
                .all(|x| linalg::max_abs(x.as_ref()) == 0.0);
            if !zero {
                form.terms.push(DelayTerm {
                    delay: theta,
                    a: ta,
                    b: tb,
                    c: tc,
                    d: td,
                });
            }
        }
        Ok(form)
    }

    /// Number of states n.
    pub fn nstates(&self) -> usize {
        self.a0.nrows()
    }

    /// The characteristic matrix `Δ(s) = s I − A₀ − Σ_θ A_θ e^{−sθ}`; the characteristic roots
    /// (poles of the delay system) are the zeros of `det Δ(s)`.
    pub fn characteristic_matrix(&self, s: Complex64) -> Mat<Complex64> {
        let n = self.nstates();
        let mut out = Mat::from_fn(n, n, |i, j| {
            let diag = if i == j { s } else { Complex64::new(0.0, 0.0) };
            diag - self.a0[(i, j)]
        });
        for t in &self.terms {
            let e = (-s * t.delay).exp();
            for j in 0..n {
                for i in 0..n {
                    out[(i, j)] -= e * t.a[(i, j)];
                }
            }
        }
        out
    }

    /// The transfer matrix `Y(s)/U(s) = C(s) Δ(s)⁻¹ B(s) + D(s)` with `B(s) = B₀ + Σ B_θ e^{−sθ}`
    /// and likewise `C(s)`, `D(s)`; equal to the delay system's response (used to check the
    /// expansion). [`LtiError::Singular`] at a characteristic root.
    pub fn eval(&self, s: Complex64) -> Result<Mat<Complex64>> {
        let cx = |m: &Mat<f64>| linalg::to_complex(m.as_ref());
        let (mut b, mut c, mut d) = (cx(&self.b0), cx(&self.c0), cx(&self.d0));
        for t in &self.terms {
            let e = (-s * t.delay).exp();
            b += cx(&t.b) * faer::Scale(e);
            c += cx(&t.c) * faer::Scale(e);
            d += cx(&t.d) * faer::Scale(e);
        }
        let x = linalg::solve_complex(
            self.characteristic_matrix(s).as_ref(),
            b.as_ref(),
            "characteristic matrix s I − A(s)",
        )?;
        Ok(c * x + d)
    }
}

/// The delay-independent stability test of seed 000 eq. (47) (Mori & Kuwahara 1981; Cheres,
/// Palmor & Gutman 1989): the retarded system `ẋ = A₀ x + Σ_θ A_θ x(t − θ)` is asymptotically
/// stable for every value of the delays if
///
/// ```text
///   μ₂(A₀) + Σ_θ ‖A_θ‖₂ < 0,   μ₂(A) = λ_max((A + Aᵀ)/2),
/// ```
///
/// μ₂ the matrix measure (logarithmic norm) induced by the 2-norm. Returns the left-hand side
/// as `value` and `holds = value < 0`. Sufficient only: it fails whenever A₀ has an eigenvalue
/// with `Re λ ≥ 0` or the loop has a neutral mode, and is conservative (seed 000 Appendix).
pub fn delay_independent(form: &DelayDifferentialForm) -> Result<Condition> {
    let mut value = log_norm_2(&form.a0)?;
    for t in &form.terms {
        value += spectral_norm(&t.a)?;
    }
    Ok(Condition {
        value,
        holds: value < 0.0,
    })
}

/// The logarithmic norm `μ₂(A) = λ_max((A + Aᵀ)/2)` of a square matrix (`−∞` for 0 × 0).
pub fn log_norm_2(a: &Mat<f64>) -> Result<f64> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(LtiError::Dimension {
            what: "columns of the matrix of a logarithmic norm (must be square)".into(),
            expected: n,
            got: a.ncols(),
        }
        .into());
    }
    if n == 0 {
        return Ok(f64::NEG_INFINITY);
    }
    let sym = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let ev = sym
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|e| LtiError::NoConvergence {
            routine: "symmetric eigenvalues".into(),
            reason: format!("{e:?}"),
        })?;
    Ok(ev.into_iter().fold(f64::NEG_INFINITY, f64::max))
}

/// The spectral norm `‖A‖₂ = σ_max(A)` (0 for an empty matrix).
pub fn spectral_norm(a: &Mat<f64>) -> Result<f64> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(0.0);
    }
    let sv = a.singular_values().map_err(|e| LtiError::NoConvergence {
        routine: "singular values".into(),
        reason: format!("{e:?}"),
    })?;
    Ok(sv.into_iter().fold(0.0, f64::max))
}
