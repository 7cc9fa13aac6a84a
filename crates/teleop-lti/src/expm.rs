//! Matrix exponential and principal matrix logarithm of real matrices.
//!
//! * [`expm`]: scaling and squaring with Padé approximants of degree 3, 5, 7, 9 or 13 chosen
//!   by the 1-norm, exactly Algorithm 2.3 of N. J. Higham, *The scaling and squaring method
//!   for the matrix exponential revisited*, SIAM J. Matrix Anal. Appl. 26(4):1179–1193, 2005
//!   (the same algorithm as MATLAB `expm` before R2015 and SciPy's `expm` without the
//!   refinements of Al-Mohy & Higham 2009).
//! * [`logm`]: inverse scaling and squaring — repeated square roots by the scaled product form
//!   of the Denman–Beavers iteration, then the `[m/m]` Padé approximant of `log(I + X)` in
//!   partial fractions (Gauss–Legendre quadrature), as Algorithm 11.10 of N. J. Higham,
//!   *Functions of Matrices: Theory and Computation*, SIAM 2008, ch. 11 (square roots by
//!   eq. (6.29), Padé in partial fractions eq. (11.18)).
//!
//! Both work in real arithmetic throughout. They are used by ZOH discretisation
//! ([`crate::discretize`]): `Ss::c2d` takes the exponential of the augmented matrix
//! `[[A, B], [0, 0]]·T`, `Ss::d2c_zoh` the logarithm of `[[A_d, B_d], [0, I]]`.

use crate::error::{LtiError, Result};
use crate::linalg;
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, MatRef};

/// Maximum absolute column sum `‖A‖₁`.
pub(crate) fn norm1(a: MatRef<'_, f64>) -> f64 {
    let mut best = 0.0f64;
    for j in 0..a.ncols() {
        let mut s = 0.0;
        for i in 0..a.nrows() {
            s += a[(i, j)].abs();
        }
        best = best.max(s);
    }
    best
}

fn check_square_finite(a: MatRef<'_, f64>, what: &str) -> Result<usize> {
    if a.nrows() != a.ncols() {
        return Err(LtiError::Dimension {
            what: format!("columns of {what} (must be square)"),
            expected: a.nrows(),
            got: a.ncols(),
        });
    }
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(LtiError::NonFinite {
                    what: format!("argument of {what}"),
                });
            }
        }
    }
    Ok(a.nrows())
}

/// Padé coefficients `b_0 … b_m` of `r_m(x) = p_m(x)/p_m(−x) ≈ e^x`, Higham (2005) eq. (2.2),
/// `b_j = (2m − j)! m! / ((2m)! j! (m − j)!)`, scaled to integers as in Higham's
/// reference implementation.
const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// `θ_m` of Higham (2005) Table 2.3: the largest `‖A‖₁` for which the backward error of the
/// degree-`m` Padé approximant is below the unit roundoff `u = 2⁻⁵³`.
const THETA3: f64 = 1.495585217958292e-2;
const THETA5: f64 = 2.53939833006323e-1;
const THETA7: f64 = 9.504178996162932e-1;
const THETA9: f64 = 2.097847961257068e0;
const THETA13: f64 = 5.371920351148152e0;

/// `Σ_k c_k M_k` for a list of matrices of equal size.
fn lincomb(n: usize, terms: &[(f64, &Mat<f64>)], identity_coef: f64) -> Mat<f64> {
    let mut out = Mat::<f64>::zeros(n, n);
    for &(c, m) in terms {
        out += faer::Scale(c) * m;
    }
    for i in 0..n {
        out[(i, i)] += identity_coef;
    }
    out
}

/// `(U, V)` with `r_m(A) = (V − U)⁻¹ (V + U)` for `m ∈ {3, 5, 7, 9}`, Higham (2005) eq. (2.11):
/// `U = A Σ_{k odd} b_k A^{k−1}`, `V = Σ_{k even} b_k A^k`.
fn pade_uv_low(a: &Mat<f64>, b: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let m = b.len() - 1;
    let a2 = a * a;
    // even powers A^2, A^4, ...
    let mut pows: Vec<Mat<f64>> = vec![a2.clone()];
    while 2 * (pows.len() + 1) < m {
        let next = pows.last().map(|p| p * &a2).unwrap_or_else(|| a2.clone());
        pows.push(next);
    }
    // U = A (b1 I + b3 A^2 + b5 A^4 + ...), V = b0 I + b2 A^2 + ...
    let uterms: Vec<(f64, &Mat<f64>)> = (1..=(m - 1) / 2)
        .map(|k| (b[2 * k + 1], &pows[k - 1]))
        .collect();
    let vterms: Vec<(f64, &Mat<f64>)> = (1..=(m - 1) / 2)
        .map(|k| (b[2 * k], &pows[k - 1]))
        .collect();
    let inner = lincomb(n, &uterms, b[1]);
    let u = a * &inner;
    let v = lincomb(n, &vterms, b[0]);
    (u, v)
}

/// `(U, V)` for `m = 13`, Higham (2005) eqs. (2.12)–(2.13), using only `A², A⁴, A⁶` (six
/// matrix products in total):
/// `U = A [A⁶(b₁₃A⁶ + b₁₁A⁴ + b₉A²) + b₇A⁶ + b₅A⁴ + b₃A² + b₁I]`,
/// `V = A⁶(b₁₂A⁶ + b₁₀A⁴ + b₈A²) + b₆A⁶ + b₄A⁴ + b₂A² + b₀I`.
fn pade_uv13(a: &Mat<f64>) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let b = &B13;
    let a2 = a * a;
    let a4 = &a2 * &a2;
    let a6 = &a2 * &a4;
    let u1 = lincomb(n, &[(b[13], &a6), (b[11], &a4), (b[9], &a2)], 0.0);
    let u2 = lincomb(n, &[(b[7], &a6), (b[5], &a4), (b[3], &a2)], b[1]);
    let u = a * (&a6 * &u1 + &u2);
    let v1 = lincomb(n, &[(b[12], &a6), (b[10], &a4), (b[8], &a2)], 0.0);
    let v2 = lincomb(n, &[(b[6], &a6), (b[4], &a4), (b[2], &a2)], b[0]);
    let v = &a6 * &v1 + &v2;
    (u, v)
}

/// Matrix exponential `e^A` of a real square matrix.
///
/// Scaling and squaring, Higham (2005) Algorithm 2.3: if `‖A‖₁ ≤ θ_m` for `m ∈ {3, 5, 7, 9}`
/// (Table 2.3) the diagonal Padé approximant `r_m(A) = (V − U)⁻¹(V + U)` is returned directly;
/// otherwise `A` is scaled by `2⁻ˢ` with `s = ⌈log₂(‖A‖₁/θ₁₃)⌉`, `r₁₃(A/2ˢ)` is formed by
/// eqs. (2.12)–(2.14) and squared `s` times. The backward error is below the unit roundoff
/// in exact arithmetic; the forward error follows the conditioning of `e^A`.
///
/// Errors: [`LtiError::Dimension`] for a non-square argument, [`LtiError::NonFinite`] for NaN
/// or infinite entries.
///
/// ```
/// use teleop_lti::expm::expm;
/// use faer::Mat;
/// let a = Mat::from_fn(2, 2, |i, j| if i == 0 && j == 1 { 1.0 } else { 0.0 });
/// let e = expm(a.as_ref()).unwrap(); // nilpotent: e^A = I + A
/// assert_eq!(e[(0, 1)], 1.0);
/// ```
pub fn expm(a: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let n = check_square_finite(a, "expm")?;
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let (mut r, s) = scaled_pade(a.to_owned())?;
    for _ in 0..s {
        r = &r * &r;
    }
    if !r.as_ref().is_all_finite() {
        return Err(overflow());
    }
    Ok(r)
}

/// The Padé step of Higham (2005) Algorithm 2.3: `(r_m(2⁻ˢA), s)`, so that
/// `e^A = r_m(2⁻ˢA)^{2ˢ}`.
fn scaled_pade(a: Mat<f64>) -> Result<(Mat<f64>, i32)> {
    let norm = norm1(a.as_ref());
    let low: [(f64, &[f64]); 4] = [(THETA3, &B3), (THETA5, &B5), (THETA7, &B7), (THETA9, &B9)];
    for (theta, b) in low {
        if norm <= theta {
            let (u, v) = pade_uv_low(&a, b);
            return Ok((pade_solve(&u, &v)?, 0));
        }
    }
    let s = if norm > THETA13 {
        (norm / THETA13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let scaled = faer::Scale(2f64.powi(-s)) * &a;
    let (u, v) = pade_uv13(&scaled);
    Ok((pade_solve(&u, &v)?, s))
}

/// `(e^{AT}, ∫₀ᵀ e^{Aτ} dτ B)` from `AT` (n × n) and `BT` (n × m): the blocks of
/// `exp([[AT, BT], [0, 0]]) = [[E, F], [0, I]]` (Franklin, Powell & Workman §4.3.3).
///
/// The Padé step is that of [`expm`] on the augmented matrix, but the squarings are done by
/// blocks, `E ← E², F ← EF + F`, with the identity block kept exact. Squaring the whole
/// augmented matrix instead multiplies `F` by its computed corner `1 ± u` at every step, i.e.
/// by `(1 ± u)^{2ˢ}` in all: for `T` of 1e20 (s ≈ 67) that is `e^{−2e4}`, and `B_d` came out 0.
///
/// Errors: [`LtiError::NonFinite`] for non-finite arguments or when `E` or `F` overflows (an
/// unstable `A` over a long period, or a `∫e^{Aτ}dτ B` beyond the `f64` range).
pub fn expm_zoh(at: MatRef<'_, f64>, bt: MatRef<'_, f64>) -> Result<(Mat<f64>, Mat<f64>)> {
    let n = check_square_finite(at, "expm_zoh")?;
    let m = bt.ncols();
    if bt.nrows() != n {
        return Err(LtiError::Dimension {
            what: "rows of B·T (must match A·T)".into(),
            expected: n,
            got: bt.nrows(),
        });
    }
    if !bt.is_all_finite() {
        return Err(LtiError::NonFinite {
            what: "argument of expm_zoh".into(),
        });
    }
    let mut aug = Mat::<f64>::zeros(n + m, n + m);
    aug.as_mut().submatrix_mut(0, 0, n, n).copy_from(at);
    aug.as_mut().submatrix_mut(0, n, n, m).copy_from(bt);
    let (r, s) = scaled_pade(aug)?;
    let mut e = r.as_ref().submatrix(0, 0, n, n).to_owned();
    let mut f = r.as_ref().submatrix(0, n, n, m).to_owned();
    for _ in 0..s {
        f = &e * &f + &f;
        e = &e * &e;
        if !(e.as_ref().is_all_finite() && f.as_ref().is_all_finite()) {
            return Err(overflow());
        }
    }
    Ok((e, f))
}

/// Solve `(V − U) R = V + U` (Higham 2005 eq. (2.14)); `V − U = p_m(−A)` is well conditioned
/// for `‖A‖₁ ≤ θ_m`, so a partial-pivoting LU suffices.
fn pade_solve(u: &Mat<f64>, v: &Mat<f64>) -> Result<Mat<f64>> {
    let q = v - u;
    let p = v + u;
    let r = q.partial_piv_lu().solve(&p);
    if !r.as_ref().is_all_finite() {
        return Err(overflow());
    }
    Ok(r)
}

fn overflow() -> LtiError {
    LtiError::NonFinite {
        what: "matrix exponential (overflow: the argument is too large)".into(),
    }
}

/// `θ_m`, `m = 1 … 16`: the largest `‖X‖` for which the `[m/m]` Padé approximant `r_m` of
/// `log(1 + x)` satisfies `|r_m(−θ) − log(1 − θ)| ≤ u |log(1 − θ)|`, `u = 2⁻⁵³`. This is the
/// bound behind Higham, *Functions of Matrices*, Table 11.1 (which uses the absolute error; the
/// relative criterion used here is slightly more conservative for `m ≤ 4` and agrees to two
/// digits for `m ≥ 6`), computed in 40-digit arithmetic with mpmath by bisection.
const LOG_THETA: [f64; 16] = [
    3.65002e-8, 3.75914e-4, 8.19677e-3, 3.78354e-2, 9.29084e-2, 1.65637e-1, 2.45728e-1, 3.25305e-1,
    3.99760e-1, 4.66996e-1, 5.26474e-1, 5.78489e-1, 6.23718e-1, 6.62962e-1, 6.97023e-1, 7.26634e-1,
];

/// Principal logarithm `log A` of a real square matrix with no eigenvalue on the closed
/// negative real axis (the unique real `X` with `e^X = A` and eigenvalues of imaginary part in
/// `(−π, π)`).
///
/// Inverse scaling and squaring, Higham, *Functions of Matrices* (2008) Algorithm 11.10: take
/// square roots `A ← A^{1/2}` (scaled product Denman–Beavers iteration, eq. (6.29)) until
/// `‖A − I‖₁ ≤ θ_m` (Table 11.1, see `LOG_THETA`) with the degree `m` chosen so that one more
/// square root would not save more Padé terms than it costs; then
/// `log A ≈ 2ᵏ r_m(A − I)` with the Padé approximant in partial fractions, eq. (11.18):
/// `r_m(X) = Σⱼ wⱼ (I + xⱼX)⁻¹ X`, `(xⱼ, wⱼ)` the `m`-point Gauss–Legendre rule on `[0, 1]`.
///
/// Errors: [`LtiError::InvalidArgument`] when `A` is singular or has a real negative
/// eigenvalue (no real principal logarithm exists), [`LtiError::NoConvergence`] if the square
/// root iteration stalls, [`LtiError::Dimension`] / [`LtiError::NonFinite`] for bad input.
pub fn logm(a: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let n = check_square_finite(a, "logm")?;
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    check_log_exists(a)?;
    let mut x = a.to_owned();
    let mut k = 0u32;
    let mut p = 0;
    let mut last_iterations = 5usize; // it_0 of Algorithm 11.10
    let m = loop {
        let tau = norm1((&x - Mat::<f64>::identity(n, n)).as_ref());
        if tau < LOG_THETA[15] {
            p += 1;
            let j1 = LOG_THETA.iter().position(|&t| tau <= t).unwrap_or(15) + 1;
            let j2 = LOG_THETA.iter().position(|&t| tau / 2.0 <= t).unwrap_or(15) + 1;
            if 2 * (j1 - j2) < 3 * last_iterations || p == 2 {
                break j1;
            }
        }
        if k > 64 {
            return Err(LtiError::NoConvergence {
                routine: "inverse scaling and squaring (logm)".into(),
                reason: "more than 64 square roots did not bring the matrix near the identity"
                    .into(),
            });
        }
        let (root, its) = sqrtm_db(&x)?;
        x = root;
        last_iterations = its;
        k += 1;
    };
    let mut xm = x;
    for i in 0..n {
        xm[(i, i)] -= 1.0;
    }
    let (nodes, weights) = gauss_legendre01(m);
    let mut out = Mat::<f64>::zeros(n, n);
    for (&t, &w) in nodes.iter().zip(&weights) {
        let mut lhs = faer::Scale(t) * &xm;
        for i in 0..n {
            lhs[(i, i)] += 1.0;
        }
        let term = lhs.partial_piv_lu().solve(&xm);
        out += faer::Scale(w) * &term;
    }
    Ok(faer::Scale(2f64.powi(k as i32)) * &out)
}

/// Fail unless every eigenvalue of `a` is off the closed negative real axis.
fn check_log_exists(a: MatRef<'_, f64>) -> Result<()> {
    let scale = linalg::max_abs(a).max(f64::MIN_POSITIVE);
    let n = a.nrows() as f64;
    for l in linalg::eigenvalues(a)? {
        let r = l.norm();
        if r <= n * f64::EPSILON * scale {
            return Err(LtiError::InvalidArgument {
                name: "logm argument".into(),
                reason: "the matrix is singular (eigenvalue 0): it has no logarithm".into(),
            });
        }
        if l.re < 0.0 && l.im.abs() <= 1e-10 * r {
            return Err(LtiError::InvalidArgument {
                name: "logm argument".into(),
                reason: format!(
                    "eigenvalue {:.6e}{:+.3e}j lies on the negative real axis: no real principal logarithm",
                    l.re, l.im
                ),
            });
        }
    }
    Ok(())
}

/// Principal square root `A^{1/2}` by the scaled product form of the Denman–Beavers
/// iteration, Higham (2008) eq. (6.29):
/// `M_{k+1} = ½(I + (μ²M_k + μ⁻²M_k⁻¹)/2)`, `X_{k+1} = ½ μ X_k (I + μ⁻²M_k⁻¹)`,
/// `M₀ = X₀ = A`, with determinantal scaling `μ = |det M_k|^{−1/(2n)}` while `‖M_k − I‖₁ > 10⁻²`.
/// `X_k → A^{1/2}`, `M_k → I`. Returns the root and the number of iterations.
fn sqrtm_db(a: &Mat<f64>) -> Result<(Mat<f64>, usize)> {
    let n = a.nrows();
    let id = Mat::<f64>::identity(n, n);
    let mut m = a.clone();
    let mut x = a.clone();
    let tol = (n as f64).sqrt() * f64::EPSILON;
    for it in 1..=100 {
        let dist = norm1((&m - &id).as_ref());
        let lu = m.partial_piv_lu();
        let mu = if dist > 1e-2 {
            let u = lu.U();
            let logdet: f64 = (0..n).map(|i| u[(i, i)].abs().ln()).sum();
            let mu = (-logdet / (2.0 * n as f64)).exp();
            if mu.is_finite() && mu > 0.0 {
                mu
            } else {
                1.0
            }
        } else {
            1.0
        };
        let minv = lu.inverse();
        if !minv.as_ref().is_all_finite() {
            return Err(LtiError::InvalidArgument {
                name: "logm argument".into(),
                reason: "square-root iteration met a singular matrix".into(),
            });
        }
        let mu2 = mu * mu;
        let mut factor = faer::Scale(1.0 / mu2) * &minv;
        for i in 0..n {
            factor[(i, i)] += 1.0;
        }
        x = faer::Scale(0.5 * mu) * (&x * &factor);
        let mut next = faer::Scale(0.25 * mu2) * &m + faer::Scale(0.25 / mu2) * &minv;
        for i in 0..n {
            next[(i, i)] += 0.5;
        }
        let step = norm1((&next - &m).as_ref());
        m = next;
        if dist <= tol || step <= tol * norm1(m.as_ref()) {
            return Ok((x, it));
        }
    }
    Err(LtiError::NoConvergence {
        routine: "Denman–Beavers square root".into(),
        reason: "100 iterations without convergence".into(),
    })
}

/// `(P_m(x), P_{m−1}(x))` by the three-term recurrence `k P_k = (2k − 1) x P_{k−1} − (k − 1) P_{k−2}`.
fn legendre(m: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=m {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, p0)
}

/// Nodes and weights of the `m`-point Gauss–Legendre rule on `[0, 1]` (`m ≥ 1`), by Newton's
/// method on the Legendre polynomial `P_m` from the initial guesses `cos(π(i − ¼)/(m + ½))`;
/// weights `2/((1 − x²) P_m'(x)²)` on `[−1, 1]`, halved for `[0, 1]`.
fn gauss_legendre01(m: usize) -> (Vec<f64>, Vec<f64>) {
    let deriv = |x: f64| {
        let (pm, pm1) = legendre(m, x);
        (pm, m as f64 * (x * pm - pm1) / (x * x - 1.0))
    };
    let mut nodes = Vec::with_capacity(m);
    let mut weights = Vec::with_capacity(m);
    for i in 1..=m {
        let mut x = (std::f64::consts::PI * (i as f64 - 0.25) / (m as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (pm, dp) = deriv(x);
            let dx = pm / dp;
            x -= dx;
            if dx.abs() <= 1e-16 {
                break;
            }
        }
        let (_, dp) = deriv(x);
        nodes.push((x + 1.0) / 2.0);
        weights.push(1.0 / ((1.0 - x * x) * dp * dp));
    }
    (nodes, weights)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
        linalg::max_abs((a - b).as_ref())
    }

    #[test]
    fn rotation_generator() {
        for w in [0.3, 2.0, 17.0, 1e3] {
            let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
                (0, 1) => w,
                (1, 0) => -w,
                _ => 0.0,
            });
            let e = expm(a.as_ref()).unwrap();
            let want = Mat::from_fn(2, 2, |i, j| match (i, j) {
                (0, 0) | (1, 1) => w.cos(),
                (0, 1) => w.sin(),
                _ => -w.sin(),
            });
            // forward error of a norm-w problem: about w·ε
            assert!(
                err(&e, &want) < 1e-15 * w.max(1.0) * 20.0,
                "w={w} err={}",
                err(&e, &want)
            );
        }
    }

    #[test]
    fn nilpotent_is_a_finite_series() {
        // strictly upper triangular N with N^4 = 0: e^N = I + N + N²/2 + N³/6
        let n = Mat::from_fn(4, 4, |i, j| if j > i { (i + 2 * j) as f64 } else { 0.0 });
        let e = expm(n.as_ref()).unwrap();
        let n2 = &n * &n;
        let n3 = &n2 * &n;
        let want =
            Mat::<f64>::identity(4, 4) + &n + faer::Scale(0.5) * &n2 + faer::Scale(1.0 / 6.0) * &n3;
        assert!(
            err(&e, &want) < 1e-12 * linalg::max_abs(want.as_ref()),
            "{}",
            err(&e, &want)
        );
    }

    #[test]
    fn diagonalisable_with_known_eigenvectors() {
        // A = V diag(λ) V⁻¹ with V = [[1, 1, 0], [0, 1, 1], [1, 0, 1]]
        let v = Mat::from_fn(3, 3, |i, j| {
            [[1.0, 1.0, 0.0], [0.0, 1.0, 1.0], [1.0, 0.0, 1.0]][i][j]
        });
        let vinv = linalg::solve(v.as_ref(), Mat::<f64>::identity(3, 3).as_ref(), "V").unwrap();
        for lams in [[-1.0, 0.5, 2.0], [-0.01, -3.0, -7.5]] {
            let d = Mat::from_fn(3, 3, |i, j| if i == j { lams[i] } else { 0.0 });
            let a = &v * &d * &vinv;
            let ed = Mat::from_fn(3, 3, |i, j| if i == j { lams[i].exp() } else { 0.0 });
            let want = &v * &ed * &vinv;
            let e = expm(a.as_ref()).unwrap();
            assert!(err(&e, &want) < 1e-14 * linalg::max_abs(want.as_ref()) * 10.0);
        }
    }

    #[test]
    fn large_norm_is_scaled() {
        // A = V diag(−1000, −1) V⁻¹ = [[−1000, 999], [0, −1]], ‖A‖₁ = 1000: s = 8 squarings
        let v = Mat::from_fn(2, 2, |i, j| [[1.0, 1.0], [0.0, 1.0]][i][j]);
        let vinv = Mat::from_fn(2, 2, |i, j| [[1.0, -1.0], [0.0, 1.0]][i][j]);
        let d = Mat::from_fn(2, 2, |i, j| if i == j { [-1000.0, -1.0][i] } else { 0.0 });
        let a = &v * &d * &vinv;
        assert!(norm1(a.as_ref()) >= 1e3);
        let e = expm(a.as_ref()).unwrap();
        let ed = Mat::from_fn(2, 2, |i, j| {
            if i == j {
                [-1000.0f64, -1.0][i].exp()
            } else {
                0.0
            }
        });
        let want = &v * &ed * &vinv;
        assert!(err(&e, &want) < 1e-13, "{}", err(&e, &want));
        // and a growing exponential, relative
        let a = Mat::from_fn(1, 1, |_, _| 700.0);
        let e = expm(a.as_ref()).unwrap();
        assert!((e[(0, 0)] / 700f64.exp() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn every_pade_degree_is_exercised() {
        // norms in each θ band: 3, 5, 7, 9 and 13 without scaling
        for s in [1e-3, 0.1, 0.5, 1.5, 4.0] {
            let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
                (0, 0) => -s,
                (1, 1) => 0.5 * s,
                _ => 0.0,
            });
            let e = expm(a.as_ref()).unwrap();
            assert!((e[(0, 0)] - (-s).exp()).abs() < 2e-16 * 4.0);
            assert!((e[(1, 1)] - (0.5 * s).exp()).abs() < 2e-16 * 8.0);
            assert_eq!(e[(0, 1)], 0.0);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(
            expm(Mat::<f64>::zeros(2, 3).as_ref()),
            Err(LtiError::Dimension { .. })
        ));
        let a = Mat::from_fn(1, 1, |_, _| f64::NAN);
        assert!(matches!(expm(a.as_ref()), Err(LtiError::NonFinite { .. })));
        assert_eq!(expm(Mat::<f64>::zeros(0, 0).as_ref()).unwrap().nrows(), 0);
        let a = Mat::from_fn(1, 1, |_, _| 1e6);
        assert!(expm(a.as_ref()).is_err());
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        for m in 1..=16 {
            let (x, w) = gauss_legendre01(m);
            // exact for degree 2m − 1: ∫₀¹ t^(2m−1) dt = 1/(2m)
            let q: f64 = x
                .iter()
                .zip(&w)
                .map(|(t, w)| w * t.powi(2 * m as i32 - 1))
                .sum();
            assert!((q - 1.0 / (2 * m) as f64).abs() < 1e-14, "m={m}");
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn logm_inverts_expm() {
        let cases = [
            Mat::from_fn(3, 3, |i, j| {
                [[-1.0, 2.0, 0.0], [-2.0, -1.0, 0.5], [0.0, 0.3, -4.0]][i][j]
            }),
            Mat::from_fn(2, 2, |i, j| [[0.0, 3.0], [-3.0, 0.0]][i][j]), // rotation by 3 rad < π
            Mat::from_fn(2, 2, |i, j| [[1e-3, 1.0], [0.0, 1e-3]][i][j]), // Jordan block
        ];
        for x in cases {
            let a = expm(x.as_ref()).unwrap();
            let l = logm(a.as_ref()).unwrap();
            assert!(
                err(&l, &x) < 1e-12 * linalg::max_abs(x.as_ref()).max(1.0) * 10.0,
                "{}",
                err(&l, &x)
            );
        }
        // log I = 0, log(e·I) = I
        let l = logm(Mat::<f64>::identity(3, 3).as_ref()).unwrap();
        assert!(linalg::max_abs(l.as_ref()) < 1e-15);
        let e = faer::Scale(std::f64::consts::E) * Mat::<f64>::identity(2, 2);
        let l = logm(e.as_ref()).unwrap();
        assert!(err(&l, &Mat::<f64>::identity(2, 2)) < 1e-15);
    }

    #[test]
    fn logm_rejects_negative_and_zero_eigenvalues() {
        let a = Mat::from_fn(2, 2, |i, j| [[-0.5, 1.0], [0.0, 2.0]][i][j]);
        let e = logm(a.as_ref()).unwrap_err();
        assert!(matches!(e, LtiError::InvalidArgument { .. }));
        assert!(e.to_string().contains("negative real axis"), "{e}");
        let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [0.0, 2.0]][i][j]);
        assert!(logm(a.as_ref())
            .unwrap_err()
            .to_string()
            .contains("singular"));
    }
}
