//! Exact power-of-two scalings that bring a system to unit size before a norm is computed.
//!
//! The system norms are homogeneous in the gain and covariant under a change of time unit:
//! for `α, λ > 0` and `Ĝ(s) = G(λs)/α`, realised by
//!
//! ```text
//! Â = A/λ,   B̂ = B/(λβ),   Ĉ = Cβ/α,   D̂ = D/α        (β > 0 balances B̂ against Ĉ)
//! ```
//!
//! one has `‖G‖∞ = α‖Ĝ‖∞` with the peak at `ω = λω̂`, and `‖G‖₂ = α√λ ‖Ĝ‖₂` (continuous
//! time: `∫|G(jλω)|² dω = ∫|G(jω)|² dω / λ`). Sampled systems keep their period (`λ = 1`), so
//! there `‖G‖₂ = α‖Ĝ‖₂`. With `α, β, λ` powers of two the scaled matrices are exact (barring
//! subnormal results), and the stability of every pole is unchanged (`λ > 0`).
//!
//! The scales are chosen from the largest entries: `λ ≈ max|a_ij|`,
//! `α ≈ max(max|b|/λ · max|c|, max|d|)` and `β ≈ max|b|/λ`, times the square root of `α`'s
//! excess over the strictly proper part's size, so that `Â`, `D̂` have entries of order one
//! and `B̂`, `Ĉ` at most of order one.
//! Without this, a norm of order 1e160 squares to infinity in the Hamiltonian of the H∞ test,
//! and poles of order 1e-200 fall below every absolute tolerance.

use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::ss::Ss;
use faer::Mat;

/// `x · 2^e` without overflow or underflow of the factor itself (the product may still
/// overflow to ±∞ or round to a subnormal or 0).
pub fn ldexp(x: f64, e: i32) -> f64 {
    // 2^±1000 are representable; at most three steps for |e| ≤ 3000
    let mut y = x;
    let mut e = e;
    while e != 0 {
        let step = e.clamp(-1000, 1000);
        y *= 2f64.powi(step);
        e -= step;
    }
    y
}

/// `⌊log₂ max|m_ij|⌉` rounded to the nearest integer, `None` for a zero (or empty) matrix.
fn log2_size(m: &Mat<f64>) -> Option<f64> {
    let mut big = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            big = big.max(m[(i, j)].abs());
        }
    }
    (big > 0.0).then(|| big.log2())
}

/// A system scaled as in the [module documentation](self), with the exponents that undo it.
pub(crate) struct Scaled {
    /// `Ĝ`.
    pub sys: Ss,
    /// `α = 2^gain`.
    pub gain: i32,
    /// `λ = 2^time` (even, so that `√λ` is a power of two, and within `2^±1022` so that `λ`
    /// itself is a normal number; 0 for sampled systems).
    pub time: i32,
}

impl Scaled {
    /// `Ĝ(s) = G(λs)/α` for `sys` (exact power-of-two scales).
    pub fn new(sys: &Ss) -> Result<Scaled> {
        let time = match (sys.domain(), log2_size(sys.a())) {
            (TimeDomain::Continuous, Some(la)) => 2 * ((la / 2.0).round() as i32).clamp(-511, 511),
            _ => 0,
        };
        // B/λ and C to unit size each; then α (the larger of the strictly proper part's size
        // and D's), its part beyond the strictly proper one shared between B̂ and Ĉ
        let rb = log2_size(sys.b()).map(|l| l.round() as i32 - time);
        let rc = log2_size(sys.c()).map(|l| l.round() as i32);
        let ld = log2_size(sys.d()).map(|l| l.round() as i32);
        let sp = rb.zip(rc).map(|(b, c)| b + c);
        let gain = match (sp, ld) {
            (Some(x), Some(y)) => x.max(y),
            (Some(x), None) | (None, Some(x)) => x,
            (None, None) => 0,
        };
        let extra = sp.map_or(0, |x| gain - x);
        let eb = -time - rb.unwrap_or(0) - extra / 2;
        let ec = -rc.unwrap_or(0) - (extra - extra / 2);
        let scale =
            |m: &Mat<f64>, e: i32| Mat::from_fn(m.nrows(), m.ncols(), |i, j| ldexp(m[(i, j)], e));
        let scaled = Ss::new(
            scale(sys.a(), -time),
            scale(sys.b(), eb),
            scale(sys.c(), ec),
            scale(sys.d(), -gain),
            sys.domain(),
        )?;
        Ok(Scaled {
            sys: scaled,
            gain,
            time,
        })
    }

    /// `α·v`, or [`LtiError::OutOfRange`] naming `what` when it exceeds the `f64` range.
    pub fn gain_of(&self, v: f64, what: &str) -> Result<f64> {
        self.unscale(v, self.gain, what)
    }

    /// `α√λ·v` (the H2 norm of `G` from that of `Ĝ`).
    pub fn h2_of(&self, v: f64, what: &str) -> Result<f64> {
        self.unscale(v, self.gain + self.time / 2, what)
    }

    /// `λ·ω` (a frequency of `G` from one of `Ĝ`); infinite stays infinite.
    pub fn frequency_of(&self, w: f64) -> f64 {
        ldexp(w, self.time)
    }

    /// An error of the scaled system as one of `G`: the pole of [`LtiError::Unstable`] is
    /// mapped back (`p = λp̂`); other errors are unchanged.
    pub fn error_of(&self, e: LtiError) -> LtiError {
        match e {
            LtiError::Unstable {
                operation,
                pole_re,
                pole_im,
            } => LtiError::Unstable {
                operation,
                pole_re: self.frequency_of(pole_re),
                pole_im: self.frequency_of(pole_im),
            },
            e => e,
        }
    }

    fn unscale(&self, v: f64, e: i32, what: &str) -> Result<f64> {
        let out = ldexp(v, e);
        if v.is_finite() && !out.is_finite() {
            return Err(LtiError::OutOfRange {
                what: what.into(),
                reason: format!("it is about 2^{}", v.log2().round() as i64 + i64::from(e)),
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldexp_reaches_the_whole_range() {
        assert_eq!(ldexp(1.0, 1023), 2f64.powi(1023));
        assert_eq!(ldexp(2f64.powi(1023), -2097), f64::from_bits(1)); // 2^-1074, subnormal
        assert_eq!(
            ldexp(1e-300, 1900).log2().round(),
            (1e-300f64.log2() + 1900.0).round()
        );
        assert_eq!(ldexp(3.0, 0), 3.0);
        assert!(ldexp(1.0, 1024).is_infinite());
    }

    #[test]
    fn scaled_system_has_unit_entries_and_the_same_response() {
        let g = Ss::from_rows(
            &[vec![-3e-200, 1e-200], vec![0.0, -2e-200]],
            &[vec![1e40], vec![2e40]],
            &[vec![1e50, 0.0]],
            &[vec![1e300]],
            TimeDomain::Continuous,
        )
        .unwrap();
        let s = Scaled::new(&g).unwrap();
        for m in [s.sys.a(), s.sys.b(), s.sys.c(), s.sys.d()] {
            let big = log2_size(m).unwrap();
            assert!(big.abs() < 1100.0);
        }
        assert!(log2_size(s.sys.a()).unwrap().abs() <= 1.0);
        // Ĝ(s) = G(λs)/α at one point, from the definitions (A is triangular: exact inverse)
        let w = 1.0;
        let lam = ldexp(1.0, s.time);
        let eval = |sys: &Ss, sv: f64| {
            // strictly proper part of a 2-state system with upper-triangular A at real s
            let a = sys.a();
            let (p, q, r) = (sv - a[(0, 0)], -a[(0, 1)], sv - a[(1, 1)]);
            let x1 = sys.b()[(1, 0)] / r;
            let x0 = (sys.b()[(0, 0)] - q * x1) / p;
            sys.c()[(0, 0)] * x0 + sys.c()[(0, 1)] * x1
        };
        let ghat = eval(&s.sys, w);
        let g_at = eval(&g, lam * w);
        let rel = (s.gain_of(ghat, "test").unwrap() - g_at).abs() / g_at.abs();
        assert!(rel < 1e-14, "{rel}");
    }
}
