//! H∞ output-feedback synthesis by γ-iteration on two Riccati equations.
//!
//! For a continuous-time generalised plant [`GenPlant`] `P: (w, u) → (z, y)`, [`hinfsyn`] finds
//! (to a relative tolerance) the smallest γ for which a controller `u = K y` exists that
//! stabilises the loop and makes `‖F_l(P, K)‖∞ < γ`, and returns the *central* controller at
//! that γ, with the Riccati solutions and diagnostics.
//!
//! # Method
//!
//! 1. **Imaginary-axis poles** (optional, [`AxisPoles::Shift`]): the eigenvalues of `A` on the
//!    imaginary axis are moved to `λ − ε` ([`crate::assumptions`]); reported in
//!    [`HinfDiagnostics::pole_shift`], and the returned controller is checked on the plant as
//!    given ([`HinfDiagnostics::closed_loop_poles`]).
//! 2. **Assumptions** (A1)–(A4) of Glover & Doyle (1988), each failure a typed error naming it
//!    ([`crate::assumptions`], [`crate::loopshift`]).
//! 3. **Loop shifting and scaling** (Safonov, Limebeer & Chiang 1989): `D22` is removed and
//!    `D12 = [0; I]`, `D21 = [0 I]` by the SVDs ([`crate::loopshift`]).
//! 4. **Feasibility at γ** — Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996,
//!    Theorem 17.1 (the general-`D11` formulae of Glover & Doyle 1988; for `D11 = 0` they reduce
//!    to Doyle, Glover, Khargonekar & Francis, "State-space solutions to standard H2 and H∞
//!    control problems", *IEEE TAC* 34(8), 1989, Theorem 3 — "DGKF"). With `D1• = [D11 D12]`,
//!    `D•1 = [D11; D21]`, `B = [B1 B2]`, `C = [C1; C2]` and the partition
//!    `D11 = [D1111 D1112; D1121 D1122]` (rows `p1 − m2, m2`, columns `m1 − p2, p2`):
//!
//!    ```text
//!      R  = D1•ᵀ D1• − diag(γ² I_m1, 0),      R̃ = D•1 D•1ᵀ − diag(γ² I_p1, 0),
//!      X∞: Aᵀ X + X A + C1ᵀC1 − (X B + C1ᵀ D1•) R⁻¹ (Bᵀ X + D1•ᵀ C1) = 0,
//!      Y∞: A Y + Y Aᵀ + B1B1ᵀ − (Y Cᵀ + B1 D•1ᵀ) R̃⁻¹ (C Y + D•1 B1ᵀ) = 0,
//!    ```
//!
//!    each the stabilising solution of the Hamiltonian `H∞`/`J∞` of the theorem. Its quadratic
//!    term `B R⁻¹ Bᵀ` is *indefinite* (R has the negative block `D11ᵀD11 − γ²I`); the Schur
//!    method of [`teleop_lti::care`] only needs `R` symmetric and invertible, forms
//!    `[Ã −G; −Q̃ −Ãᵀ]` with `G = B R⁻¹ Bᵀ` of any sign, and checks the stable subspace
//!    (Lagrangian, `U₁₁` invertible) and that `A − B K` is Hurwitz, which is exactly
//!    `H∞ ∈ dom(Ric)` with the stabilising property. γ is **feasible** iff
//!
//!    (i)  `γ > γ_D = max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ])`,
//!    (ii) `X∞` exists and `X∞ ⪰ 0`, (iii) `Y∞` exists and `Y∞ ⪰ 0`,
//!    (iv) `ρ(X∞ Y∞) < γ²`.
//!
//!    Feasibility is monotone in γ, so the optimum is bracketed (doubling/halving from
//!    `max(1, 2γ_D)`) and then bisected geometrically until `(γ_hi − γ_lo) ≤ rel_tol · γ_hi`;
//!    the reported γ is the smallest feasible one found, `γ_hi`.
//! 5. **Central controller** at γ (ZDG Theorem 17.1(b) with `Q = 0`): with
//!    `F = −R⁻¹(D1•ᵀC1 + BᵀX∞) = [F11; F12; F2]` (rows `m1 − p2, p2, m2`),
//!    `L = −(B1D•1ᵀ + Y∞Cᵀ) R̃⁻¹ = [L11 L12 L2]` (columns `p1 − m2, m2, p2`),
//!    `Z∞ = (I − γ⁻² Y∞ X∞)⁻¹`,
//!
//!    ```text
//!      D̂11 = −D1121 D1111ᵀ (γ²I − D1111 D1111ᵀ)⁻¹ D1112 − D1122,
//!      D̂12 D̂12ᵀ = I − D1121 (γ²I − D1111ᵀ D1111)⁻¹ D1121ᵀ,    (Cholesky)
//!      D̂21ᵀ D̂21 = I − D1112ᵀ (γ²I − D1111 D1111ᵀ)⁻¹ D1112,    (Cholesky)
//!      B̂2 = Z∞ (B2 + L12) D̂12,        Ĉ2 = −D̂21 (C2 + F12),
//!      B̂1 = −Z∞ L2 + B̂2 D̂12⁻¹ D̂11,   Ĉ1 = F2 + D̂11 D̂21⁻¹ Ĉ2,
//!      Â  = A + B F + B̂1 D̂21⁻¹ Ĉ2,     K̃ = [Â, B̂1; Ĉ1, D̂11],
//!    ```
//!
//!    then unscaled and loop-shifted back ([`crate::loopshift`]). At the optimum itself the
//!    central controller degenerates (`Z∞` singular), so it is built at
//!    `γ = γ_opt (1 + backoff)` ([`HinfsynOptions::backoff`], default 1e-4) and its closed loop
//!    is checked (stable, `‖T_zw‖∞ ≤ γ(1 + 1e-7)` by [`Ss::hinf_norm`]); a failure, from
//!    round-off on an ill-conditioned problem, multiplies the backoff by 10 (at most 6 times),
//!    visible in [`HinfSolution::gamma`] and [`HinfDiagnostics::steps`].
//!
//! The closed-loop norm satisfies `‖F_l(P, K)‖∞ < γ` in exact arithmetic; the tests check it
//! with [`teleop_lti::Ss::hinf_norm`] of an independently built closed loop.

use crate::assumptions::{check_a1, check_a3_a4, shift_axis_poles};
use crate::error::{Result, RobustError};
use crate::loopshift::{cols, normalise, remove_d22, rows, Quad, Scaled};
use crate::plant::{block, stack2, GenPlant};
use faer::{Mat, Side};
use num_complex::Complex64 as C64;
use teleop_lti::{care, linalg, Ss};

/// What to do with eigenvalues of `A` on the imaginary axis (integrators, undamped modes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum AxisPoles {
    /// Leave `A` as it is. An axis pole that `w` does not drive or `z` does not see then fails
    /// (A3)/(A4) with [`RobustError::ImaginaryAxisZero`] (`plant_pole: true`).
    #[default]
    Keep,
    /// Move every eigenvalue `λ` of `A` with `|Re λ| ≤ axis_tol·max(1, |λ|)` to `λ − epsilon`
    /// (`epsilon > 0`, rad/s) before synthesis; the other eigenvalues are unchanged
    /// ([`crate::assumptions`]). The shift is reported in [`HinfDiagnostics::pole_shift`] and
    /// the controller is checked on the unshifted plant
    /// ([`HinfDiagnostics::original_closed_loop_hinf`]). Choose ε small against every other
    /// pole of plant and weights (the PHANTOM test uses ε = 1e-5 with a weight pole at 0.05:
    /// the real loop's norm is then within 0.1 % of γ, while ε = 1e-2 gives a loop 40 times
    /// worse than γ).
    Shift {
        /// The shift ε > 0, rad/s.
        epsilon: f64,
    },
}

/// Options of [`hinfsyn`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct HinfsynOptions {
    /// Relative tolerance of the γ bisection: stop when `γ_hi − γ_lo ≤ rel_tol·γ_hi`.
    /// Default 1e-6; must lie in (0, 1).
    pub rel_tol: f64,
    /// Largest γ tried before giving up with [`RobustError::NoHinfSolution`]. Default 1e12.
    pub gamma_max: f64,
    /// Design at this γ only (no iteration): [`RobustError::HinfInfeasible`] if it is not
    /// feasible. Default `None` (γ-iteration).
    pub gamma: Option<f64>,
    /// Treatment of imaginary-axis poles. Default [`AxisPoles::Keep`].
    pub axis_poles: AxisPoles,
    /// Relative tolerance for "on the imaginary axis": `|Re λ| ≤ axis_tol·max(1, |λ|)`, for
    /// zeros in (A3)/(A4), poles in (A1) and the shift. Default 1e-8.
    pub axis_tol: f64,
    /// Relative rank tolerance: `D12`, `D21` must have `σ_min/σ_max > rank_tol`; the PBH
    /// tests use `σ_min([A − λI, B2]) > rank_tol·max(1, ‖[A B2]‖_F)`. Default `√ε ≈ 1.5e-8`
    /// (SLICOT SB10AD's tolerance for D12 and D21).
    pub rank_tol: f64,
    /// The controller is built at `γ = γ_opt (1 + backoff)`, where `γ_opt` is the smallest
    /// feasible γ found: at the optimum the central controller degenerates (`Z∞` singular,
    /// poles at infinity) and the closed-loop norm becomes extremely sensitive to round-off.
    /// If the closed loop then fails `‖T_zw‖∞ ≤ γ (1 + 1e-7)` (by [`Ss::hinf_norm`]) the
    /// backoff is multiplied by 10, at most 6 times. Default 1e-4; ignored for a fixed γ.
    pub backoff: f64,
}

impl Default for HinfsynOptions {
    fn default() -> Self {
        HinfsynOptions {
            rel_tol: 1e-6,
            gamma_max: 1e12,
            gamma: None,
            axis_poles: AxisPoles::Keep,
            axis_tol: 1e-8,
            rank_tol: f64::EPSILON.sqrt(),
            backoff: 1e-4,
        }
    }
}

/// One γ tried by the iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct GammaStep {
    /// The γ tried.
    pub gamma: f64,
    /// Whether conditions (i)–(iv) held.
    pub feasible: bool,
    /// Which condition failed, when not feasible.
    pub reason: Option<String>,
}

/// The imaginary-axis pole shift applied before synthesis ([`AxisPoles::Shift`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PoleShift {
    /// The shift ε (rad/s): each listed pole λ became λ − ε.
    pub epsilon: f64,
    /// The plant poles on the imaginary axis that were shifted (rad/s).
    pub poles: Vec<C64>,
}

/// Diagnostics of a synthesis.
#[derive(Debug, Clone)]
pub struct HinfDiagnostics {
    /// The largest γ found infeasible (or γ_D): the optimum lies in `(gamma_lower, gamma_opt]`.
    /// Equal to `gamma` for a fixed-γ design.
    pub gamma_lower: f64,
    /// The smallest feasible γ found by the bisection (the optimum lies in
    /// `(gamma_lower, gamma_opt]`); the controller is built at `gamma ≥ gamma_opt`.
    pub gamma_opt: f64,
    /// The lower bound `γ_D = max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ])` of condition (i).
    pub gamma_d: f64,
    /// Every γ tried, in order.
    pub steps: Vec<GammaStep>,
    /// Relative residual of the X∞ equation at the final γ ([`teleop_lti::RiccatiSolution`]).
    pub x_residual: f64,
    /// Relative residual of the Y∞ equation at the final γ.
    pub y_residual: f64,
    /// `ρ(X∞ Y∞)` at the final γ (condition (iv): `< γ²`).
    pub spectral_radius: f64,
    /// Reciprocal condition number (σ_min/σ_max) of `I − γ⁻² Y∞ X∞`; small when γ is close to
    /// a coupling-limited optimum, and the controller then has very fast poles.
    pub z_rcond: f64,
    /// σ_max/σ_min of D12 (the scaling of the control inputs).
    pub d12_cond: f64,
    /// σ_max/σ_min of D21 (the scaling of the measurements).
    pub d21_cond: f64,
    /// `‖F_l(P, K)‖∞` on the design plant (shifted, if a pole shift was applied), by
    /// [`Ss::hinf_norm`]; `≤ gamma (1 + 1e-7)` unless the backoff was exhausted (∞ if unstable).
    pub closed_loop_hinf: f64,
    /// Poles of the closed loop `F_l(P, K)` with the plant *as given* (unshifted), sorted.
    pub closed_loop_poles: Vec<C64>,
    /// Whether all of `closed_loop_poles` have negative real part.
    pub closed_loop_stable: bool,
    /// With a pole shift: `‖F_l(P, K)‖∞` with the plant as given (∞ if that loop is
    /// unstable). It approaches `gamma` as ε → 0 but can be far above it when ε is not small
    /// against the other poles of plant and weights; `None` without a shift.
    pub original_closed_loop_hinf: Option<f64>,
    /// The imaginary-axis pole shift, if one was applied.
    pub pole_shift: Option<PoleShift>,
}

/// The result of [`hinfsyn`].
#[derive(Debug, Clone)]
pub struct HinfSolution {
    /// The central controller `u = K y` (n states; inputs named as the plant's `y`, outputs
    /// as its `u`).
    pub controller: Ss,
    /// The γ the controller was made for, `gamma_opt (1 + backoff)`: `‖F_l(P, K)‖∞ < γ`, and γ
    /// is within `rel_tol + backoff` of the optimum (of the shifted plant when a pole shift
    /// was applied).
    pub gamma: f64,
    /// X∞ (n×n, ⪰ 0) at `gamma`, for the scaled plant (same state coordinates as the plant).
    pub x: Mat<f64>,
    /// Y∞ (n×n, ⪰ 0) at `gamma`.
    pub y: Mat<f64>,
    /// How the result was obtained and checked.
    pub diagnostics: HinfDiagnostics,
}

/// The solutions at a feasible γ.
struct Feasible {
    x: Mat<f64>,
    y: Mat<f64>,
    f: Mat<f64>,
    l: Mat<f64>,
    x_res: f64,
    y_res: f64,
    rho: f64,
}

/// Sizes of the scaled problem.
#[derive(Clone, Copy)]
struct Dims {
    m1: usize,
    m2: usize,
    p1: usize,
    p2: usize,
}

fn sym(m: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

fn hstack(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    stack2(a, b, &Mat::zeros(0, a.ncols()), &Mat::zeros(0, b.ncols()))
}

fn vstack(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    stack2(a, &Mat::zeros(a.nrows(), 0), b, &Mat::zeros(b.nrows(), 0))
}

fn sigma_max(m: &Mat<f64>) -> Result<f64> {
    if m.nrows() == 0 || m.ncols() == 0 {
        return Ok(0.0);
    }
    let s = m
        .singular_values()
        .map_err(|e| RobustError::Invalid(format!("SVD did not converge: {e:?}")))?;
    Ok(s[0])
}

/// Tolerance of the test `X ⪰ 0`: `1e-9 ‖X‖_F + 1e-12 (1 + ‖Q‖_F + ‖S‖_F)`. The absolute part
/// keeps a solution that is zero in exact arithmetic (round-off of order `ε ‖H‖`, e.g. Y∞ = 0
/// when `w` reaches `y` only through `D21`) from being called indefinite.
fn psd_tol(x: &Mat<f64>, q: &Mat<f64>, s: &Mat<f64>) -> f64 {
    1e-9 * x.norm_l2() + 1e-12 * (1.0 + q.norm_l2() + s.norm_l2())
}

/// Smallest eigenvalue of a symmetric matrix (∞ when empty).
fn min_eig(m: &Mat<f64>) -> std::result::Result<f64, String> {
    if m.nrows() == 0 {
        return Ok(f64::INFINITY);
    }
    let e = sym(m)
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|e| format!("eigenvalues did not converge: {e:?}"))?;
    Ok(e[0])
}

impl Scaled {
    fn dims(&self) -> Dims {
        Dims {
            m1: self.b1.ncols(),
            m2: self.b2.ncols(),
            p1: self.c1.nrows(),
            p2: self.c2.nrows(),
        }
    }

    /// The four blocks of D11: (D1111, D1112, D1121, D1122).
    fn d11_blocks(&self) -> Quad {
        let Dims { m1, m2, p1, p2 } = self.dims();
        let (r, c) = (p1 - m2, m1 - p2);
        (
            block(&self.d11, 0, 0, r, c),
            block(&self.d11, 0, c, r, p2),
            block(&self.d11, r, 0, m2, c),
            block(&self.d11, r, c, m2, p2),
        )
    }

    /// γ_D of condition (i).
    fn gamma_d(&self) -> Result<f64> {
        let Dims { m1, m2, p1, p2 } = self.dims();
        let top = rows(&self.d11, 0, p1 - m2);
        let left = cols(&self.d11, 0, m1 - p2);
        Ok(sigma_max(&top)?.max(sigma_max(&left)?))
    }

    /// Conditions (ii)–(iv) at γ (γ > γ_D assumed); `Err(reason)` when infeasible.
    fn try_gamma(&self, gamma: f64) -> std::result::Result<Feasible, String> {
        let Dims {
            m1,
            m2: _,
            p1,
            p2: _,
        } = self.dims();
        let n = self.a.nrows();
        let g2 = gamma * gamma;
        // Both CAREs are solved after the congruence T = diag(I/γ, I) on the w (z) side:
        // B → BT, S → ST, R → TRT leaves X unchanged and maps K to T⁻¹K. The weight then
        // reads diag(D11ᵀD11/γ² − I, ·) instead of diag(D11ᵀD11 − γ²I, ·), whose condition
        // grows as γ²: without it a large γ (1e10) failed as "R is singular" although every
        // γ above the optimum is feasible.
        let inv = 1.0 / gamma;
        let over_gamma = |m: &Mat<f64>, cols: usize| {
            Mat::from_fn(m.nrows(), m.ncols(), |i, j| {
                if j < cols {
                    m[(i, j)] * inv
                } else {
                    m[(i, j)]
                }
            })
        };
        let b = hstack(&(&self.b1 * faer::Scale(inv)), &self.b2);
        let c = vstack(&(&self.c1 * faer::Scale(inv)), &self.c2);
        let d1dot = hstack(
            &self.d11,
            &vstack(
                &Mat::zeros(p1 - self.b2.ncols(), self.b2.ncols()),
                &Mat::identity(self.b2.ncols(), self.b2.ncols()),
            ),
        );
        let ddot1 = vstack(
            &self.d11,
            &hstack(
                &Mat::zeros(self.c2.nrows(), m1 - self.c2.nrows()),
                &Mat::identity(self.c2.nrows(), self.c2.nrows()),
            ),
        );
        // X∞
        let d1dot = over_gamma(&d1dot, m1);
        let mut r = d1dot.transpose() * &d1dot;
        for i in 0..m1 {
            r[(i, i)] -= 1.0;
        }
        let r = sym(&r);
        let q = sym(&(self.c1.transpose() * &self.c1));
        let s = self.c1.transpose() * &d1dot;
        let mut xs =
            care(&self.a, &b, &q, &r, Some(&s)).map_err(|e| format!("X-Riccati equation: {e}"))?;
        unscale_gain_rows(&mut xs.k, m1, inv);
        let xmin = min_eig(&xs.x)?;
        if xmin < -psd_tol(&xs.x, &q, &s) {
            return Err(format!(
                "X-Riccati solution is not positive semidefinite (smallest eigenvalue {xmin:.3e})"
            ));
        }
        // Y∞ (dual)
        let ddot1 = over_gamma(&ddot1.transpose().to_owned(), p1)
            .transpose()
            .to_owned();
        let mut rt = &ddot1 * ddot1.transpose();
        for i in 0..p1 {
            rt[(i, i)] -= 1.0;
        }
        let rt = sym(&rt);
        let qt = sym(&(&self.b1 * self.b1.transpose()));
        let st = &self.b1 * ddot1.transpose();
        let mut ys = care(
            &self.a.transpose().to_owned(),
            &c.transpose().to_owned(),
            &qt,
            &rt,
            Some(&st),
        )
        .map_err(|e| format!("Y-Riccati equation: {e}"))?;
        unscale_gain_rows(&mut ys.k, p1, inv);
        let ymin = min_eig(&ys.x)?;
        if ymin < -psd_tol(&ys.x, &qt, &st) {
            return Err(format!(
                "Y-Riccati solution is not positive semidefinite (smallest eigenvalue {ymin:.3e})"
            ));
        }
        let rho = if n == 0 {
            0.0
        } else {
            let xy = &xs.x * &ys.x;
            linalg::eigenvalues(xy.as_ref())
                .map_err(|e| format!("eigenvalues of X Y: {e}"))?
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max)
        };
        if rho.is_nan() || rho >= g2 {
            return Err(format!(
                "coupling condition fails: rho(X Y) = {rho:.6e} >= gamma^2 = {g2:.6e}"
            ));
        }
        Ok(Feasible {
            f: -&xs.k,
            l: -ys.k.transpose().to_owned(),
            x: xs.x,
            y: ys.x,
            x_res: xs.residual,
            y_res: ys.residual,
            rho,
        })
    }

    /// The central controller of the scaled plant at a feasible γ (module docs, step 5), and
    /// `rcond(I − γ⁻² Y X)`.
    fn central(&self, gamma: f64, sol: &Feasible) -> Result<(Quad, f64)> {
        let Dims { m1, m2, p1, p2 } = self.dims();
        let n = self.a.nrows();
        let g2 = gamma * gamma;
        let (d1111, d1112, d1121, d1122) = self.d11_blocks();
        let inv = |m: &Mat<f64>, what: &str| -> Result<Mat<f64>> {
            Ok(linalg::solve(
                m.as_ref(),
                Mat::<f64>::identity(m.nrows(), m.nrows()).as_ref(),
                what,
            )?)
        };
        let w1 = Mat::<f64>::identity(p1 - m2, p1 - m2) * g2 - &d1111 * d1111.transpose();
        let w2 = Mat::<f64>::identity(m1 - p2, m1 - p2) * g2 - d1111.transpose() * &d1111;
        let w1i = inv(&w1, "gamma^2 I - D1111 D1111^T")?;
        let w2i = inv(&w2, "gamma^2 I - D1111^T D1111")?;
        let dh11 = -(&d1121 * d1111.transpose() * &w1i * &d1112) - &d1122;
        let m12 = Mat::<f64>::identity(m2, m2) - &d1121 * &w2i * d1121.transpose();
        let m21 = Mat::<f64>::identity(p2, p2) - d1112.transpose() * &w1i * &d1112;
        let chol = |m: &Mat<f64>, what: &str| -> Result<Mat<f64>> {
            let l = sym(m).llt(Side::Lower).map_err(|e| {
                RobustError::Invalid(format!(
                    "{what} is not positive definite ({e:?}): gamma is too close to gamma_D"
                ))
            })?;
            Ok(l.L().to_owned())
        };
        let dh12 = chol(&m12, "I - D1121 (gamma^2 I - D1111^T D1111)^-1 D1121^T")?;
        let dh21 = chol(&m21, "I - D1112^T (gamma^2 I - D1111 D1111^T)^-1 D1112")?
            .transpose()
            .to_owned();
        let f12 = rows(&sol.f, m1 - p2, p2);
        let f2 = rows(&sol.f, m1, m2);
        let l12 = cols(&sol.l, p1 - m2, m2);
        let l2 = cols(&sol.l, p1, p2);
        let zmat = Mat::<f64>::identity(n, n) - &sol.y * &sol.x * (1.0 / g2);
        let z_rcond = if n == 0 {
            1.0
        } else {
            let s = zmat
                .singular_values()
                .map_err(|e| RobustError::Invalid(format!("SVD did not converge: {e:?}")))?;
            s[n - 1] / s[0]
        };
        let zi = inv(&zmat, "I - gamma^-2 Y X")?;
        let dh12i = inv(&dh12, "D^12")?;
        let dh21i = inv(&dh21, "D^21")?;
        let bh2 = &zi * (&self.b2 + &l12) * &dh12;
        let ch2 = -(&dh21 * (&self.c2 + &f12));
        let bh1 = -(&zi * &l2) + &bh2 * &dh12i * &dh11;
        let ch1 = &f2 + &dh11 * &dh21i * &ch2;
        let b = hstack(&self.b1, &self.b2);
        let ah = &self.a + &b * &sol.f + &bh1 * &dh21i * &ch2;
        Ok(((ah, bh1, ch1, dh11), z_rcond))
    }
}

fn check_options(opts: &HinfsynOptions) -> Result<()> {
    let bad = |what: &str| Err(RobustError::Invalid(format!("hinfsyn options: {what}")));
    if !(opts.rel_tol > 0.0 && opts.rel_tol < 1.0) {
        return bad(&format!("rel_tol must lie in (0, 1), got {}", opts.rel_tol));
    }
    if !(opts.gamma_max.is_finite() && opts.gamma_max > 0.0) {
        return bad(&format!(
            "gamma_max must be positive and finite, got {}",
            opts.gamma_max
        ));
    }
    if let Some(g) = opts.gamma {
        if !(g.is_finite() && g > 0.0) {
            return bad(&format!("gamma must be positive and finite, got {g}"));
        }
    }
    if let AxisPoles::Shift { epsilon } = opts.axis_poles {
        if !(epsilon.is_finite() && epsilon > 0.0) {
            return bad(&format!(
                "the axis-pole shift epsilon must be positive, got {epsilon}"
            ));
        }
    }
    if !(opts.axis_tol >= 0.0 && opts.axis_tol < 1.0) {
        return bad(&format!(
            "axis_tol must lie in [0, 1), got {}",
            opts.axis_tol
        ));
    }
    if !(opts.backoff >= 0.0 && opts.backoff < 1.0) {
        return bad(&format!("backoff must lie in [0, 1), got {}", opts.backoff));
    }
    if !(opts.rank_tol >= 0.0 && opts.rank_tol < 1.0) {
        return bad(&format!(
            "rank_tol must lie in [0, 1), got {}",
            opts.rank_tol
        ));
    }
    Ok(())
}

/// `K = T K'` for `T = diag(I_rows · scale, I)`: the gain of a CARE solved after the
/// congruence of `try_gamma` (its first `rows` rows carry the factor).
fn unscale_gain_rows(k: &mut Mat<f64>, rows: usize, scale: f64) {
    for j in 0..k.ncols() {
        for i in 0..rows.min(k.nrows()) {
            k[(i, j)] *= scale;
        }
    }
}

/// H∞ output-feedback synthesis: the γ-iteration and central controller of the
/// [module documentation](self).
///
/// Errors (each names the failed assumption): [`RobustError::Invalid`] for a sampled plant, no
/// control input or measurement, or bad options; [`RobustError::D12RankDeficient`],
/// [`RobustError::D21RankDeficient`] (A2); [`RobustError::NotStabilisable`],
/// [`RobustError::NotDetectable`] (A1); [`RobustError::ImaginaryAxisZero`] (A3)/(A4) with the
/// frequency; [`RobustError::NoHinfSolution`] when no γ ≤ `gamma_max` is feasible;
/// [`RobustError::HinfInfeasible`] for an infeasible fixed γ.
///
/// ```
/// use teleop_robust::{hinfsyn, GenPlant, HinfsynOptions};
/// use teleop_lti::{Ss, TimeDomain};
/// # fn main() -> teleop_robust::Result<()> {
/// // x' = w1 + u, z = [x; u], y = x + w2: the optimal gamma is sqrt(2)
/// let sys = Ss::from_rows(
///     &[vec![0.0]],
///     &[vec![1.0, 0.0, 1.0]],
///     &[vec![1.0], vec![0.0], vec![1.0]],
///     &[vec![0.0, 0.0, 0.0], vec![0.0, 0.0, 1.0], vec![0.0, 1.0, 0.0]],
///     TimeDomain::Continuous,
/// )?;
/// let sol = hinfsyn(&GenPlant::new(sys, 1, 1)?, &HinfsynOptions::default())?;
/// assert!((sol.diagnostics.gamma_opt - 2f64.sqrt()).abs() < 1e-5);
/// // the controller is built at gamma_opt (1 + 1e-4) and achieves it
/// assert!(sol.diagnostics.closed_loop_hinf <= sol.gamma);
/// assert!(sol.diagnostics.closed_loop_stable);
/// # Ok(()) }
/// ```
pub fn hinfsyn(plant: &GenPlant, opts: &HinfsynOptions) -> Result<HinfSolution> {
    check_options(opts)?;
    if !plant.is_continuous() {
        return Err(RobustError::Invalid(
            "hinfsyn needs a continuous-time plant (got a sampled one)".into(),
        ));
    }
    if plant.nu() == 0 || plant.ny() == 0 {
        return Err(RobustError::Invalid(format!(
            "hinfsyn needs at least one control input and one measurement (got {} and {})",
            plant.nu(),
            plant.ny()
        )));
    }
    // 1. imaginary-axis poles
    let (a, pole_shift) = match opts.axis_poles {
        AxisPoles::Keep => (plant.a().clone(), None),
        AxisPoles::Shift { epsilon } => {
            let (a, moved) = shift_axis_poles(plant.a(), epsilon, opts.axis_tol)?;
            let shift = (!moved.is_empty()).then_some(PoleShift {
                epsilon,
                poles: moved,
            });
            (a, shift)
        }
    };
    let design = plant.with_a(a.clone())?;
    // 2.–3. assumptions, scaling
    let scaled = normalise(&design, &a, opts.rank_tol)?;
    check_a1(&a, &design.b2(), &design.c2(), opts.axis_tol, opts.rank_tol)?;
    check_a3_a4(&design, &a, opts.axis_tol)?;
    let gamma_d = scaled.gamma_d()?;
    let mut steps = Vec::new();
    let attempt = |g: f64, steps: &mut Vec<GammaStep>| -> std::result::Result<Feasible, String> {
        let out = if g <= gamma_d * (1.0 + 1e-12) {
            Err(format!(
                "gamma = {g:.6e} <= gamma_D = {gamma_d:.6e} (the D11 bound of condition (i))"
            ))
        } else {
            scaled.try_gamma(g)
        };
        steps.push(GammaStep {
            gamma: g,
            feasible: out.is_ok(),
            reason: out.as_ref().err().cloned(),
        });
        out
    };
    // 4. γ-iteration
    let (mut gamma, lower, mut sol) = match opts.gamma {
        Some(g) => match attempt(g, &mut steps) {
            Ok(s) => (g, g, s),
            Err(reason) => return Err(RobustError::HinfInfeasible { gamma: g, reason }),
        },
        None => {
            let (mut lo, mut hi, mut best);
            let mut g = (2.0 * gamma_d).max(1.0).min(opts.gamma_max);
            match attempt(g, &mut steps) {
                Ok(s) => {
                    hi = g;
                    best = s;
                    lo = gamma_d;
                    // halve until infeasible
                    let floor = 1e-12 * hi;
                    loop {
                        let next = g / 2.0;
                        if next <= gamma_d || next < floor {
                            break;
                        }
                        match attempt(next, &mut steps) {
                            Ok(s) => {
                                hi = next;
                                best = s;
                                g = next;
                            }
                            Err(_) => {
                                lo = next;
                                break;
                            }
                        }
                    }
                }
                Err(mut reason) => {
                    lo = g;
                    loop {
                        if g >= opts.gamma_max {
                            return Err(RobustError::NoHinfSolution {
                                gamma_max: g,
                                reason,
                            });
                        }
                        g = (2.0 * g).min(opts.gamma_max);
                        match attempt(g, &mut steps) {
                            Ok(s) => {
                                hi = g;
                                best = s;
                                break;
                            }
                            Err(r) => {
                                lo = g;
                                reason = r;
                            }
                        }
                    }
                }
            }
            let mut iters = 0;
            while hi - lo > opts.rel_tol * hi && iters < 200 {
                iters += 1;
                let mid = if lo > 0.0 { (lo * hi).sqrt() } else { 0.5 * hi };
                match attempt(mid, &mut steps) {
                    Ok(s) => {
                        hi = mid;
                        best = s;
                    }
                    Err(_) => lo = mid,
                }
            }
            (hi, lo, best)
        }
    };
    // 5. central controller at γ(1 + backoff), checked on the design plant: stable and
    //    ‖T_zw‖∞ ≤ γ(1 + 1e-7) by teleop_lti's H∞ norm; else the backoff grows tenfold.
    let gamma_opt = gamma;
    let mut backoff = if opts.gamma.is_some() {
        0.0
    } else {
        opts.backoff
    };
    let mut tries = 0;
    loop {
        let g = gamma_opt * (1.0 + backoff);
        if g != gamma {
            match attempt(g, &mut steps) {
                Ok(s) => {
                    gamma = g;
                    sol = s;
                }
                Err(reason) => {
                    return Err(RobustError::Invalid(format!(
                        "gamma = {g:e} became infeasible after {gamma:e} was feasible ({reason}): \
                         the problem is numerically ill-conditioned"
                    )))
                }
            }
        }
        let (kq, z_rcond) = scaled.central(gamma, &sol)?;
        let k0 = scaled.unscale(kq);
        let (ak, bk, ck, dk) = remove_d22(k0, &design.d22())?;
        let nk = ak.nrows();
        let controller = Ss::new(ak, bk, ck, dk, plant.system().domain())?
            .with_input_names(plant.y_names())?
            .with_output_names(plant.u_names())?
            .with_state_names(&(0..nk).map(|i| format!("xk{i}")).collect::<Vec<_>>())?;
        let design_cl = design.lower_lft(&controller)?;
        let closed_loop_hinf = if design_cl.is_stable()? {
            design_cl
                .hinf_norm()
                .map(|h| h.value)
                .unwrap_or(f64::INFINITY)
        } else {
            f64::INFINITY
        };
        let ok = closed_loop_hinf <= gamma * (1.0 + 1e-7);
        if ok || tries >= 6 || opts.gamma.is_some() {
            let cl = plant.lower_lft(&controller)?;
            let mut poles = cl.poles()?;
            linalg::sort_complex(&mut poles);
            let closed_loop_stable = poles.iter().all(|p| p.re < 0.0);
            let original_closed_loop_hinf = match (&pole_shift, closed_loop_stable) {
                (None, _) => None,
                (Some(_), true) => Some(cl.hinf_norm().map(|h| h.value).unwrap_or(f64::INFINITY)),
                (Some(_), false) => Some(f64::INFINITY),
            };
            return Ok(HinfSolution {
                controller,
                gamma,
                x: sol.x.clone(),
                y: sol.y.clone(),
                diagnostics: HinfDiagnostics {
                    gamma_lower: lower,
                    gamma_opt,
                    gamma_d,
                    steps,
                    x_residual: sol.x_res,
                    y_residual: sol.y_res,
                    spectral_radius: sol.rho,
                    z_rcond,
                    d12_cond: scaled.d12_cond,
                    d21_cond: scaled.d21_cond,
                    closed_loop_hinf,
                    closed_loop_poles: poles,
                    closed_loop_stable,
                    original_closed_loop_hinf,
                    pole_shift,
                },
            });
        }
        tries += 1;
        backoff = if backoff == 0.0 { 1e-6 } else { backoff * 10.0 };
    }
}
