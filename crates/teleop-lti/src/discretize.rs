//! Discretisation of continuous-time systems (ZOH, Tustin with optional prewarp, backward
//! difference) and the inverse of ZOH.
//!
//! The state-space formulas are those of `scipy.signal.cont2discrete` (SciPy 1.17) and
//! python-control `sample_system` (0.10), so that matrices — not only responses — agree:
//!
//! * **ZOH** (Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed., §4.3.3,
//!   eq. (4.58)): `exp([[A, B], [0, 0]]·T) = [[A_d, B_d], [0, I]]`, `C_d = C`, `D_d = D`; the
//!   exponential by [`crate::expm::expm`].
//! * **Generalised bilinear transform** with `α = ½` (Tustin) or `α = 1` (backward difference),
//!   Zhang, Chen & Wang, *On the generalized bilinear transformation*, 2007, as in SciPy's `gbt`:
//!   `M = I − αTA`, `A_d = M⁻¹(I + (1 − α)TA)`, `B_d = M⁻¹TB`, `C_d = CM⁻¹`,
//!   `D_d = D + αC B_d`. Its transfer function is `G(s)` at
//!   `s = (z − 1)/(αTz + (1 − α)T)`: Tustin `s = (2/T)(z − 1)/(z + 1)`, backward difference
//!   `s = (z − 1)/(Tz)`.
//! * **Prewarped Tustin** (Franklin et al. §6.1.2, eq. (6.8)): `2/T` is replaced by
//!   `ω/tan(ωT/2)`, i.e. the formula is applied with `T_w = 2 tan(ωT/2)/ω`, exactly as
//!   python-control does; the response at `ω` rad/s is then preserved exactly,
//!   `G_d(e^{jωT}) = G(jω)`.
//! * **ZOH d2c**: `[[A, B], [0, 0]]·T = log [[A_d, B_d], [0, I]]` (principal logarithm by
//!   [`crate::expm::logm`]), which exists when `A_d` has no eigenvalue on the closed negative real
//!   axis, and inverts ZOH when the continuous poles satisfy `|Im p| T < π`.

use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::expm::{expm_zoh, logm};
use crate::linalg;
use crate::poly::Poly;
use crate::ss::Ss;
use crate::tf::Tf;
use faer::Mat;
use std::fmt;
use std::str::FromStr;

/// A continuous-to-discrete conversion method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Discretization {
    /// Zero-order hold on the inputs: exact for piecewise-constant inputs.
    Zoh,
    /// Tustin (bilinear) `s = (2/T)(z − 1)/(z + 1)`; with `prewarp: Some(ω)` (rad/s, `0 < ωT < π`)
    /// the scale `2/T` becomes `ω/tan(ωT/2)` so that the response at `ω` is kept exactly.
    Tustin {
        /// Prewarp frequency in rad/s, or `None` for the plain bilinear map.
        prewarp: Option<f64>,
    },
    /// Backward difference (backward Euler) `s = (z − 1)/(Tz)`, SciPy's `backward_diff`.
    Backward,
}

impl Discretization {
    /// The plain Tustin method without prewarping.
    pub const TUSTIN: Discretization = Discretization::Tustin { prewarp: None };
}

const METHOD_NAMES: &str = "zoh, tustin, backward";

impl FromStr for Discretization {
    type Err = LtiError;

    /// Parses `"zoh"`, `"tustin"` (alias `"bilinear"`) or `"backward"` (alias
    /// `"backward_diff"`), case-insensitively; Tustin parses without prewarp.
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "zoh" => Ok(Discretization::Zoh),
            "tustin" | "bilinear" => Ok(Discretization::TUSTIN),
            "backward" | "backward_diff" => Ok(Discretization::Backward),
            other => Err(LtiError::InvalidArgument {
                name: "discretisation method".into(),
                reason: format!("unknown method {other:?}; valid methods: {METHOD_NAMES}"),
            }),
        }
    }
}

impl fmt::Display for Discretization {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Discretization::Zoh => write!(f, "zoh"),
            Discretization::Tustin { prewarp: None } => write!(f, "tustin"),
            Discretization::Tustin { prewarp: Some(w) } => write!(f, "tustin (prewarp {w} rad/s)"),
            Discretization::Backward => write!(f, "backward"),
        }
    }
}

fn check_c2d(domain: TimeDomain, dt: f64, what: &str) -> Result<()> {
    if !domain.is_continuous() {
        return Err(LtiError::WrongDomain {
            operation: what.into(),
            expected: "continuous".into(),
            got: domain,
        });
    }
    TimeDomain::sampled(dt).map(|_| ())
}

/// The period `T_w` used in the bilinear formula: `T`, or `2 tan(ωT/2)/ω` with prewarp `ω`.
fn tustin_period(dt: f64, prewarp: Option<f64>) -> Result<f64> {
    match prewarp {
        None => Ok(dt),
        Some(w) => {
            if !(w.is_finite() && w > 0.0 && w * dt < std::f64::consts::PI) {
                return Err(LtiError::InvalidArgument {
                    name: "prewarp".into(),
                    reason: format!(
                        "prewarp frequency must be positive and below the Nyquist frequency \
                         π/T = {} rad/s, got {w}",
                        std::f64::consts::PI / dt
                    ),
                });
            }
            Ok(2.0 * (w * dt / 2.0).tan() / w)
        }
    }
}

/// Copy the signal names of `from` onto `to` (same counts).
fn with_names_of(to: Ss, from: &Ss) -> Result<Ss> {
    to.with_input_names(from.input_names())?
        .with_output_names(from.output_names())?
        .with_state_names(from.state_names())
}

/// State-space matrices `(A, B, C, D)`, as [`Ss::into_matrices`] returns them.
pub(crate) type SsMatrices = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// Generalised bilinear transform of `(A, B, C, D)` with parameter `alpha` and period `t`
/// (SciPy `cont2discrete(..., method='gbt', alpha)`).
fn gbt(sys: &Ss, t: f64, alpha: f64) -> Result<SsMatrices> {
    let n = sys.nstates();
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let mut ima = faer::Scale(-alpha * t) * a;
    let mut ipa = faer::Scale((1.0 - alpha) * t) * a;
    for i in 0..n {
        ima[(i, i)] += 1.0;
        ipa[(i, i)] += 1.0;
    }
    let what = if alpha == 0.5 {
        "I − (T/2)A (A has an eigenvalue at s = 2/T, which Tustin maps to z = ∞)"
    } else {
        "I − T·A (A has an eigenvalue at s = 1/T, which backward difference maps to z = ∞)"
    };
    let ad = linalg::solve(ima.as_ref(), ipa.as_ref(), what)?;
    let bt = faer::Scale(t) * b;
    let bd = linalg::solve(ima.as_ref(), bt.as_ref(), what)?;
    let cd = linalg::solve(ima.transpose(), c.transpose(), what)?
        .transpose()
        .to_owned();
    let dd = d + faer::Scale(alpha) * (c * &bd);
    Ok((ad, bd, cd, dd))
}

impl Ss {
    /// Discretise a continuous-time system with sampling period `dt` seconds.
    ///
    /// See the [module documentation](crate::discretize) for the formulas; they are those of
    /// `scipy.signal.cont2discrete` (`'zoh'`, `'bilinear'`, `'backward_diff'`) and, with prewarp,
    /// python-control `sample_system(sys, dt, 'tustin', prewarp_frequency=ω)`, so the matrices
    /// agree with those tools. Signal and state names are kept.
    ///
    /// Errors: [`LtiError::WrongDomain`] for a sampled system, [`LtiError::InvalidSamplingPeriod`]
    /// for `dt ≤ 0` or non-finite, [`LtiError::InvalidArgument`] for a prewarp frequency outside
    /// `(0, π/dt)`, [`LtiError::Singular`] when Tustin/backward meet a pole at `2/dt` / `1/dt`,
    /// [`LtiError::OutOfRange`] when `AT`, `e^{AT}` or `B_d` overflows (an unstable system over a
    /// long period, an integrator whose `B_d = T·B` is beyond the `f64` range). ZOH squares
    /// the exponential by blocks ([`crate::expm::expm_zoh`]), so `B_d` keeps the DC gain of a
    /// stable system at any period (`T` of 1e300 included).
    ///
    /// ```
    /// use teleop_lti::{Ss, TimeDomain, discretize::Discretization};
    /// let g = Ss::from_rows(&[vec![-2.0]], &[vec![2.0]], &[vec![1.0]], &[], TimeDomain::Continuous).unwrap();
    /// let gd = g.c2d(0.1, Discretization::Zoh).unwrap();
    /// assert!((gd.a()[(0, 0)] - (-0.2f64).exp()).abs() < 1e-15);
    /// assert!((gd.b()[(0, 0)] - (1.0 - (-0.2f64).exp())).abs() < 1e-15);
    /// ```
    pub fn c2d(&self, dt: f64, method: Discretization) -> Result<Ss> {
        check_c2d(self.domain(), dt, "c2d")?;
        let domain = TimeDomain::sampled(dt)?;
        let (n, m) = (self.nstates(), self.ninputs());
        let (ad, bd, cd, dd) = match method {
            Discretization::Zoh => {
                // The top-right block of exp([[A T, B T], [0, 0]]) is linear in B, so B is
                // scaled by 1/β before the exponential and B_d by β after: a large ‖B‖ would
                // otherwise dominate the norm and over-scale the squaring (and lose A_d).
                let norm1 = |rows: usize, cols: usize, f: &dyn Fn(usize, usize) -> f64| {
                    (0..cols)
                        .map(|j| (0..rows).map(|i| f(i, j).abs()).sum::<f64>())
                        .fold(0.0f64, f64::max)
                };
                let na = norm1(n, n, &|i, j| self.a()[(i, j)] * dt);
                let nb = norm1(n, m, &|i, j| self.b()[(i, j)] * dt);
                let beta = if nb > na.max(1.0) {
                    nb / na.max(1.0)
                } else {
                    1.0
                };
                let at = Mat::from_fn(n, n, |i, j| self.a()[(i, j)] * dt);
                let bt = Mat::from_fn(n, m, |i, j| self.b()[(i, j)] * dt / beta);
                // A dt or B dt beyond the range (then B_d may be too, and e^(A dt) is not
                // formed): an error that says so, never a silent 0 or inf
                let out_of_range = || LtiError::OutOfRange {
                    what: format!(
                        "the ZOH discretisation at dt = {} s",
                        crate::error::compact(dt)
                    ),
                    reason: "A dt, B dt, e^(A dt) or B_d (the integral of e^(A t) over the \
                             period, times B) overflows"
                        .into(),
                };
                if !(beta.is_finite() && at.as_ref().is_all_finite() && bt.as_ref().is_all_finite())
                {
                    return Err(out_of_range());
                }
                let (ad, f) = expm_zoh(at.as_ref(), bt.as_ref()).map_err(|e| match e {
                    LtiError::NonFinite { .. } => out_of_range(),
                    e => e,
                })?;
                let bd = Mat::from_fn(n, m, |i, j| f[(i, j)] * beta);
                if !bd.as_ref().is_all_finite() {
                    return Err(out_of_range());
                }
                (ad, bd, self.c().clone(), self.d().clone())
            }
            Discretization::Tustin { prewarp } => gbt(self, tustin_period(dt, prewarp)?, 0.5)?,
            Discretization::Backward => gbt(self, dt, 1.0)?,
        };
        with_names_of(Ss::new(ad, bd, cd, dd, domain)?, self)
    }

    /// The continuous-time system whose ZOH discretisation is `self` (MATLAB `d2c(sys, 'zoh')`).
    ///
    /// `[[A, B], [0, 0]] = log([[A_d, B_d], [0, I]]) / T` with the principal matrix logarithm
    /// ([`crate::expm::logm`]); `C` and `D` are unchanged. `sys.c2d(T, Zoh)?.d2c_zoh()` returns
    /// `sys` when its poles satisfy `|Im p|·T < π` (no aliasing).
    ///
    /// Errors: [`LtiError::WrongDomain`] for a continuous system; [`LtiError::InvalidArgument`]
    /// when `A_d` is singular or has a real negative eigenvalue (no real continuous system has
    /// this ZOH equivalent).
    pub fn d2c_zoh(&self) -> Result<Ss> {
        let dt = match self.domain() {
            TimeDomain::Discrete(dt) => dt,
            d => {
                return Err(LtiError::WrongDomain {
                    operation: "d2c_zoh".into(),
                    expected: "sampled".into(),
                    got: d,
                })
            }
        };
        let (n, m) = (self.nstates(), self.ninputs());
        let mut em = Mat::<f64>::zeros(n + m, n + m);
        em.as_mut().submatrix_mut(0, 0, n, n).copy_from(self.a());
        em.as_mut().submatrix_mut(0, n, n, m).copy_from(self.b());
        for i in 0..m {
            em[(n + i, n + i)] = 1.0;
        }
        let l = logm(em.as_ref()).map_err(|e| match e {
            LtiError::InvalidArgument { reason, .. } => LtiError::InvalidArgument {
                name: "d2c_zoh system".into(),
                reason: format!(
                    "no continuous-time system has this ZOH equivalent: A_d {}",
                    reason.trim_start_matches("the matrix ")
                ),
            },
            other => other,
        })?;
        let a = Mat::from_fn(n, n, |i, j| l[(i, j)] / dt);
        let b = Mat::from_fn(n, m, |i, j| l[(i, n + j)] / dt);
        let sys = Ss::new(
            a,
            b,
            self.c().clone(),
            self.d().clone(),
            TimeDomain::Continuous,
        )?;
        with_names_of(sys, self)
    }
}

/// `Σ_k q_k · (z − 1)^k · r(z)^{n − k}`: the numerator or denominator `q(s)` (degree ≤ n) after
/// the substitution `s = (z − 1)/r(z)` and multiplication by `r(z)^n`.
fn substitute(q: &Poly, n: usize, scale: f64, r: &Poly) -> Poly {
    let zm1 = Poly::s().sub(&Poly::constant(1.0));
    let c = q.coeffs();
    let deg = q.degree();
    let mut out = Poly::constant(0.0);
    let mut pw_zm1 = Poly::constant(1.0); // (z − 1)^k · scale^k
    for k in 0..=n {
        let qk = if k <= deg { c[deg - k] } else { 0.0 };
        if qk != 0.0 {
            let mut term = pw_zm1.scale(qk);
            for _ in 0..n - k {
                term = term.mul(r);
            }
            out = out.add(&term);
        }
        pw_zm1 = pw_zm1.mul(&zm1).scale(scale);
    }
    out
}

impl Tf {
    /// Discretise a continuous-time transfer function with period `dt` seconds.
    ///
    /// Tustin and backward difference are exact polynomial substitutions (no state space):
    /// with `n = max(deg num, deg den)`, `G(s)` at `s = c(z − 1)/(z + 1)` (`c = 2/T`, or
    /// `ω/tan(ωT/2)` with prewarp) is `Σ q_k c^k (z − 1)^k (z + 1)^{n−k}` over the same sum of the
    /// denominator, and at `s = (z − 1)/(Tz)` likewise with `(Tz)^{n−k}`. ZOH goes through the
    /// equilibrated controllable canonical realisation [`Tf::to_ss`], [`Ss::c2d`] and back by
    /// [`Ss::to_tf`] (poles and zeros from eigenvalue problems of orthogonally reduced matrices),
    /// so the result is in lowest terms: a pole–zero pair that cancels in `self` (a mode made
    /// unobservable or uncontrollable) is dropped, where `scipy.signal.cont2discrete` and
    /// python-control `sample_system` keep it; the response is the same. The result has a monic
    /// denominator.
    ///
    /// Accuracy: the sampled response of this route was compared with a 120-digit reference
    /// (`mpmath` ZOH of the same coefficients) against the textbook route (canonical form
    /// without equilibration and `ss2tf`'s `det(zI − A + BC) + (D − 1) det(zI − A)`): on 40
    /// random systems per class the worst relative errors were 2e-6 vs 7e-6 (orders 2–6),
    /// 8e-9 vs 2e-8 (lightly damped), 8 vs 90 (orders 10–12) and 1 vs 1e5 (poles from 1e-3 to
    /// 1e4, T = 1e-3). The errors that remain are those of the coefficient representation itself
    /// (rounding the exact sampled coefficients to `f64` gives errors of the same size); use
    /// [`Ss::c2d`] when the response matters.
    ///
    /// Errors: as [`Ss::c2d`]; ZOH of an improper transfer function is [`LtiError::Improper`].
    pub fn c2d(&self, dt: f64, method: Discretization) -> Result<Tf> {
        check_c2d(self.domain(), dt, "c2d")?;
        let domain = TimeDomain::sampled(dt)?;
        let n = self.num().degree().max(self.den().degree());
        let (scale, r) = match method {
            Discretization::Zoh => {
                let sd = self.to_ss()?.c2d(dt, Discretization::Zoh)?;
                return Ok(sd.to_tf()?.normalized());
            }
            Discretization::Tustin { prewarp } => {
                let tw = tustin_period(dt, prewarp)?;
                (2.0 / tw, Poly::new(vec![1.0, 1.0])?)
            }
            Discretization::Backward => (1.0, Poly::new(vec![dt, 0.0])?),
        };
        let num = substitute(self.num(), n, scale, &r);
        let den = substitute(self.den(), n, scale, &r);
        if den.is_zero() {
            return Err(LtiError::ZeroDenominator);
        }
        Ok(Tf::new(num, den, domain)?.normalized())
    }
}

#[cfg(test)]
mod tests {

    /// Regression (review of issue 2): ZOH with ‖B‖ ≫ ‖A‖ returned A_d = 0, B_d = 0.
    #[test]
    fn zoh_with_huge_b_keeps_ad() {
        let g = Ss::from_rows(
            &[vec![-1.0]],
            &[vec![1e30]],
            &[vec![1.0]],
            &[],
            TimeDomain::Continuous,
        )
        .unwrap();
        let gd = g.c2d(0.1, Discretization::Zoh).unwrap();
        let ad = (-0.1f64).exp();
        assert!((gd.a()[(0, 0)] - ad).abs() < 1e-14, "{}", gd.a()[(0, 0)]);
        let bd = 1e30 * (1.0 - ad);
        assert!(
            ((gd.b()[(0, 0)] - bd) / bd).abs() < 1e-13,
            "{}",
            gd.b()[(0, 0)]
        );
    }
    use super::*;
    use num_complex::Complex64 as C64;
    use proptest::prelude::*;

    use crate::testgen::Rng;

    /// A random stable continuous system with 1–6 states, 1–3 inputs and outputs, built as
    /// `A = V Λ V⁻¹` with `Λ` block diagonal (real poles in [−5, −0.05], complex pairs with real
    /// part in [−3, −0.05] and imaginary part at most `max_im`) and `V = I + 0.4·R`, R uniform in
    /// [−1, 1]/√n (well conditioned).
    fn random_stable(seed: u64, max_im: f64) -> Ss {
        let mut g = Rng::new(seed);
        let n = 1 + g.below(6);
        let m = 1 + g.below(3);
        let p = 1 + g.below(3);
        let mut lam = Mat::<f64>::zeros(n, n);
        let mut i = 0;
        while i < n {
            if i + 1 < n && g.below(2) == 0 {
                let (s, w) = (g.range(-3.0, -0.05), g.range(0.1, max_im));
                lam[(i, i)] = s;
                lam[(i + 1, i + 1)] = s;
                lam[(i, i + 1)] = w;
                lam[(i + 1, i)] = -w;
                i += 2;
            } else {
                lam[(i, i)] = g.range(-5.0, -0.05);
                i += 1;
            }
        }
        let sc = 0.4 / (n as f64).sqrt();
        let v = Mat::from_fn(n, n, |i, j| {
            (if i == j { 1.0 } else { 0.0 }) + sc * g.range(-1.0, 1.0)
        });
        let vinv = linalg::solve(v.as_ref(), Mat::<f64>::identity(n, n).as_ref(), "V")
            .expect("V = I + small is invertible");
        let a = &v * &lam * &vinv;
        let b = Mat::from_fn(n, m, |_, _| g.range(-1.0, 1.0));
        let c = Mat::from_fn(p, n, |_, _| g.range(-1.0, 1.0));
        let d = Mat::from_fn(p, m, |_, _| g.range(-1.0, 1.0));
        Ss::new(a, b, c, d, TimeDomain::Continuous).expect("finite random system")
    }

    fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
        linalg::max_abs((a - b).as_ref())
    }

    fn ss_eval(sys: &Ss, s: C64) -> Mat<C64> {
        sys.eval(s).unwrap()
    }

    fn siso(a: f64, b: f64, c: f64, d: f64) -> Ss {
        Ss::from_rows(
            &[vec![a]],
            &[vec![b]],
            &[vec![c]],
            &[vec![d]],
            TimeDomain::Continuous,
        )
        .unwrap()
    }

    fn example() -> Ss {
        Ss::from_rows(
            &[vec![0.0, 1.0], vec![-2.0, -3.0]],
            &[vec![0.0], vec![1.0]],
            &[vec![1.0, 0.0]],
            &[vec![0.5]],
            TimeDomain::Continuous,
        )
        .unwrap()
    }

    fn assert_mats(got: &Ss, want: [&[&[f64]]; 4], tol: f64) {
        for (m, w) in [got.a(), got.b(), got.c(), got.d()].iter().zip(want) {
            for (i, row) in w.iter().enumerate() {
                for (j, &x) in row.iter().enumerate() {
                    assert!(
                        (m[(i, j)] - x).abs() <= tol * x.abs().max(1.0),
                        "({i},{j}): {} vs {x}",
                        m[(i, j)]
                    );
                }
            }
        }
    }

    #[test]
    fn zoh_of_first_order_lag() {
        // a/(s + a) → (1 − e^{−aT})/(z − e^{−aT})
        for (a, t) in [(2.0, 0.1), (0.01, 3.0), (1e3, 1e-2)] {
            let gd = siso(-a, a, 1.0, 0.0).c2d(t, Discretization::Zoh).unwrap();
            let e = (-a * t).exp();
            assert!((gd.a()[(0, 0)] - e).abs() < 1e-15, "{a} {t}");
            assert!((gd.b()[(0, 0)] - (1.0 - e)).abs() < 1e-14);
            assert_eq!(gd.domain(), TimeDomain::Discrete(t));
            let h = Tf::continuous(&[a], &[1.0, a])
                .unwrap()
                .c2d(t, Discretization::Zoh)
                .unwrap();
            assert!((h.num().coeffs()[0] - (1.0 - e)).abs() < 1e-14);
            assert!((h.den().coeffs()[1] + e).abs() < 1e-15);
        }
    }

    #[test]
    fn matrices_match_scipy() {
        // scipy.signal.cont2discrete((A, B, C, D), 0.1, method=m) for
        // A = [[0, 1], [-2, -3]], B = [[0], [1]], C = [[1, 0]], D = [[0.5]] (SciPy 1.17.1)
        let sys = example();
        assert_mats(
            &sys.c2d(0.1, Discretization::Zoh).unwrap(),
            [
                &[
                    &[0.9909440829939373, 0.0861066649579777],
                    &[-0.17221332991595545, 0.7326240881200041],
                ],
                &[&[0.004527958503031356], &[0.08610666495797772]],
                &[&[1.0, 0.0]],
                &[&[0.5]],
            ],
            1e-14,
        );
        // method='bilinear'
        assert_mats(
            &sys.c2d(0.1, Discretization::TUSTIN).unwrap(),
            [
                &[
                    &[0.9913419913419913, 0.08658008658008659],
                    &[-0.17316017316017318, 0.7316017316017317],
                ],
                &[&[0.004329004329004331], &[0.0865800865800866]],
                &[&[0.9956709956709957, 0.0432900432900433]],
                &[&[0.5021645021645021]],
            ],
            1e-14,
        );
        // method='backward_diff'
        assert_mats(
            &sys.c2d(0.1, Discretization::Backward).unwrap(),
            [
                &[
                    &[0.9848484848484849, 0.07575757575757576],
                    &[-0.15151515151515152, 0.7575757575757576],
                ],
                &[&[0.007575757575757576], &[0.07575757575757576]],
                &[&[0.9848484848484849, 0.07575757575757576]],
                &[&[0.5075757575757576]],
            ],
            1e-14,
        );
        // control.sample_system(control.ss(A, B, C, D), 0.1, 'tustin', prewarp_frequency=5.0)
        assert_mats(
            &sys.c2d(0.1, Discretization::Tustin { prewarp: Some(5.0) })
                .unwrap(),
            [
                &[
                    &[0.9909947087764986, 0.08816894598072977],
                    &[-0.17633789196145952, 0.7264878708343093],
                ],
                &[&[0.004502645611750661], &[0.08816894598072977]],
                &[&[0.9954973543882494, 0.04408447299036489]],
                &[&[0.5022513228058754]],
            ],
            1e-14,
        );
    }

    #[test]
    fn tf_matches_python_control() {
        // g = control.tf([1, 3], [1, 3, 2]); control.sample_system(g, 0.1, 'zoh')
        let g = Tf::continuous(&[1.0, 3.0], &[1.0, 3.0, 2.0]).unwrap();
        let h = g.c2d(0.1, Discretization::Zoh).unwrap();
        let close = |got: &[f64], want: &[f64]| {
            assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
            for (x, y) in got.iter().zip(want) {
                assert!((x - y).abs() < 1e-13, "{got:?} vs {want:?}");
            }
        };
        close(
            h.num().coeffs(),
            &[0.0996905404670716, -0.07381546611540701],
        );
        close(
            h.den().coeffs(),
            &[1.0, -1.7235681711139414, 0.7408182206817179],
        );
        // (s + 2)/(s² + 3s + 2) = 1/(s + 1): python-control keeps the cancelling pair,
        // control.sample_system(control.tf([1, 2], [1, 3, 2]), 0.1, 'zoh') ->
        // ([0.09516258196404026, -0.07791253239626383], [1.0, -1.7235681711139414, 0.7408182206817179]);
        // the result here is in lowest terms, that of
        // control.sample_system(control.tf([1], [1, 1]), 0.1, 'zoh')
        let g = Tf::continuous(&[1.0, 2.0], &[1.0, 3.0, 2.0]).unwrap();
        let h = g.c2d(0.1, Discretization::Zoh).unwrap();
        close(h.num().coeffs(), &[0.09516258196404048]);
        close(h.den().coeffs(), &[1.0, -0.9048374180359595]);
        // control.sample_system(g, 0.1, 'tustin', prewarp_frequency=5.0)
        let h = g
            .c2d(0.1, Discretization::Tustin { prewarp: Some(5.0) })
            .unwrap();
        close(
            h.num().coeffs(),
            &[
                0.04858711860211551,
                0.00900529122350147,
                -0.03958182737861415,
            ],
        );
        close(
            h.den().coeffs(),
            &[1.0, -1.7174825796108082, 0.7354931620578107],
        );
    }

    #[test]
    fn tustin_keeps_the_response_at_the_prewarp_frequency() {
        let sys = example();
        let g = Tf::continuous(&[1.0, 0.5, 4.0], &[1.0, 0.2, 9.0]).unwrap();
        for (t, w) in [(0.1, 5.0), (0.05, 3.0), (0.5, 6.0)] {
            let sd = sys
                .c2d(t, Discretization::Tustin { prewarp: Some(w) })
                .unwrap();
            let want = ss_eval(&sys, C64::new(0.0, w));
            let got = ss_eval(&sd, C64::from_polar(1.0, w * t));
            assert!((got[(0, 0)] - want[(0, 0)]).norm() < 1e-13 * want[(0, 0)].norm());
            let gd = g
                .c2d(t, Discretization::Tustin { prewarp: Some(w) })
                .unwrap();
            let (a, b) = (
                g.eval(C64::new(0.0, w)),
                gd.eval(C64::from_polar(1.0, w * t)),
            );
            assert!((a - b).norm() < 1e-11 * a.norm(), "{a} vs {b}");
        }
        // without prewarp the frequency is warped: G_d(e^{jωT}) = G(j (2/T) tan(ωT/2))
        let (t, w) = (0.2, 4.0);
        let sd = sys.c2d(t, Discretization::TUSTIN).unwrap();
        let warped = 2.0 / t * (w * t / 2.0).tan();
        let want = ss_eval(&sys, C64::new(0.0, warped))[(0, 0)];
        let got = ss_eval(&sd, C64::from_polar(1.0, w * t))[(0, 0)];
        assert!((got - want).norm() < 1e-13);
    }

    #[test]
    fn backward_difference_analytic() {
        // 1/(s + a) at s = (z − 1)/(Tz): T z / ((1 + aT) z − 1)
        let (a, t) = (3.0, 0.2);
        let h = Tf::continuous(&[1.0], &[1.0, a])
            .unwrap()
            .c2d(t, Discretization::Backward)
            .unwrap();
        let k = 1.0 + a * t;
        assert!((h.num().coeffs()[0] - t / k).abs() < 1e-15);
        assert_eq!(h.num().coeffs()[1], 0.0);
        assert!((h.den().coeffs()[1] + 1.0 / k).abs() < 1e-15);
        let sd = siso(-a, 1.0, 1.0, 0.0)
            .c2d(t, Discretization::Backward)
            .unwrap();
        assert!((sd.a()[(0, 0)] - 1.0 / k).abs() < 1e-15);
        for w in [0.1, 1.0, 7.0] {
            let z = C64::from_polar(1.0, w * t);
            assert!((ss_eval(&sd, z)[(0, 0)] - h.eval(z)).norm() < 1e-14);
        }
    }

    #[test]
    fn tf_and_ss_paths_agree() {
        let g = Tf::continuous(&[2.0, 1.0, 3.0], &[1.0, 0.4, 4.0, 1.0]).unwrap();
        let s = g.to_ss().unwrap();
        for method in [
            Discretization::Zoh,
            Discretization::TUSTIN,
            Discretization::Backward,
        ] {
            let gd = g.c2d(0.05, method).unwrap();
            let sd = s.c2d(0.05, method).unwrap();
            for w in [0.1, 2.0, 30.0] {
                let z = C64::from_polar(1.0, w * 0.05);
                let (a, b) = (gd.eval(z), ss_eval(&sd, z)[(0, 0)]);
                assert!((a - b).norm() < 1e-10 * b.norm(), "{method}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn errors() {
        let sys = example();
        assert!(matches!(
            sys.c2d(0.0, Discretization::Zoh),
            Err(LtiError::InvalidSamplingPeriod(_))
        ));
        assert!(matches!(
            sys.c2d(-1.0, Discretization::TUSTIN),
            Err(LtiError::InvalidSamplingPeriod(_))
        ));
        assert!(sys.c2d(f64::NAN, Discretization::Backward).is_err());
        let sd = sys.c2d(0.1, Discretization::Zoh).unwrap();
        assert!(matches!(
            sd.c2d(0.1, Discretization::Zoh),
            Err(LtiError::WrongDomain { .. })
        ));
        assert!(matches!(sys.d2c_zoh(), Err(LtiError::WrongDomain { .. })));
        for bad in [0.0, -1.0, 40.0, f64::NAN] {
            let r = sys.c2d(0.1, Discretization::Tustin { prewarp: Some(bad) });
            assert!(matches!(r, Err(LtiError::InvalidArgument { .. })), "{bad}");
        }
        // pole at 2/T: Tustin is singular
        let r = siso(20.0, 1.0, 1.0, 0.0).c2d(0.1, Discretization::TUSTIN);
        assert!(matches!(r, Err(LtiError::Singular { .. })));
        let e = "foh".parse::<Discretization>().unwrap_err().to_string();
        assert!(e.contains("zoh, tustin, backward"), "{e}");
        assert_eq!(
            "ZOH".parse::<Discretization>().unwrap(),
            Discretization::Zoh
        );
        assert_eq!(
            "tustin".parse::<Discretization>().unwrap(),
            Discretization::TUSTIN
        );
        assert_eq!(
            "backward".parse::<Discretization>().unwrap(),
            Discretization::Backward
        );
        let g = Tf::continuous(&[1.0, 0.0, 0.0], &[1.0, 1.0]).unwrap();
        assert!(matches!(
            g.c2d(0.1, Discretization::Zoh),
            Err(LtiError::Improper { .. })
        ));
        assert!(g.c2d(0.1, Discretization::TUSTIN).is_ok());
        // a sampled negative real pole has no continuous ZOH preimage
        let neg = Ss::from_rows(
            &[vec![-0.5]],
            &[vec![1.0]],
            &[vec![1.0]],
            &[],
            TimeDomain::Discrete(0.1),
        )
        .unwrap();
        let e = neg.d2c_zoh().unwrap_err().to_string();
        assert!(e.contains("no continuous-time system"), "{e}");
    }

    #[test]
    fn names_survive() {
        let sys = example()
            .with_input_names(&["f"])
            .unwrap()
            .with_output_names(&["v"])
            .unwrap();
        let sd = sys.c2d(0.1, Discretization::TUSTIN).unwrap();
        assert_eq!(sd.input_names(), &["f".to_string()]);
        assert_eq!(sd.d2c_zoh().unwrap().output_names(), &["v".to_string()]);
    }

    #[test]
    fn stiff_zoh_round_trip() {
        // poles from 1e-3 to 1e4 with T = 1e-3
        let a = Mat::from_fn(3, 3, |i, j| match (i, j) {
            (0, 0) => -1e-3,
            (1, 1) => -10.0,
            (2, 2) => -1e4,
            (0, 1) => 1.0,
            (1, 2) => 100.0,
            _ => 0.0,
        });
        let sys = Ss::new(
            a,
            Mat::from_fn(3, 1, |_, _| 1.0),
            Mat::from_fn(1, 3, |_, _| 1.0),
            Mat::zeros(1, 1),
            TimeDomain::Continuous,
        )
        .unwrap();
        let back = sys
            .c2d(1e-3, Discretization::Zoh)
            .unwrap()
            .d2c_zoh()
            .unwrap();
        let rel = max_diff(back.a(), sys.a()) / linalg::max_abs(sys.a().as_ref());
        assert!(rel < 1e-9, "A relative error {rel}");
        assert!(max_diff(back.b(), sys.b()) < 1e-9);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

        #[test]
        fn zoh_then_d2c_returns_the_system(seed in any::<u64>(), t in 0.01f64..0.5) {
            // |Im p| ≤ 5, T ≤ 0.5: |Im p| T < π, no aliasing
            let sys = random_stable(seed, 5.0);
            let back = sys.c2d(t, Discretization::Zoh).unwrap().d2c_zoh().unwrap();
            let scale = linalg::max_abs(sys.a().as_ref()).max(1.0);
            prop_assert!(max_diff(back.a(), sys.a()) < 1e-9 * scale, "A: {}", max_diff(back.a(), sys.a()));
            prop_assert!(max_diff(back.b(), sys.b()) < 1e-9 * scale, "B: {}", max_diff(back.b(), sys.b()));
            prop_assert_eq!(back.c(), sys.c());
            prop_assert_eq!(back.domain(), TimeDomain::Continuous);
        }

        #[test]
        fn zoh_is_exact_for_the_step_response(seed in any::<u64>(), t in 0.01f64..1.0) {
            // A_d = e^{AT} and B_d = ∫₀ᵀ e^{Aτ}dτ B satisfy A B_d = (A_d − I) B
            let sys = random_stable(seed, 5.0);
            let sd = sys.c2d(t, Discretization::Zoh).unwrap();
            let n = sys.nstates();
            let lhs = sys.a() * sd.b();
            let rhs = (sd.a() - Mat::<f64>::identity(n, n)) * sys.b();
            prop_assert!(max_diff(&lhs, &rhs) < 1e-12 * linalg::max_abs(sys.a().as_ref()).max(1.0));
        }
    }
}
