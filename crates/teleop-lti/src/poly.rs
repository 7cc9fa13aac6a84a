//! Real polynomials with coefficients stored highest power first (as MATLAB and python-control).
//!
//! `Poly::new(vec![1.0, 3.0, 2.0])` is `s² + 3s + 2`. Roots come from the eigenvalues of the
//! balanced companion matrix (as MATLAB `roots`); exact zero roots (trailing zero coefficients)
//! are split off first so they come out exactly.

use crate::error::{LtiError, Result};
use crate::linalg;
use faer::Mat;
use num_complex::Complex64 as C64;
use std::fmt;

/// A real polynomial; `coeffs()[0]` multiplies the highest power.
///
/// Leading zeros are removed on construction; the zero polynomial is `[0.0]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Poly {
    c: Vec<f64>,
}

impl Poly {
    /// A polynomial from coefficients, highest power first. Fails on NaN or infinity.
    pub fn new(coeffs: Vec<f64>) -> Result<Self> {
        if coeffs.iter().any(|x| !x.is_finite()) {
            return Err(LtiError::NonFinite {
                what: "polynomial coefficients".into(),
            });
        }
        Ok(Self::from_finite(coeffs))
    }

    fn from_finite(mut c: Vec<f64>) -> Self {
        let first = c.iter().position(|&x| x != 0.0).unwrap_or(c.len());
        c.drain(..first.min(c.len().saturating_sub(1)));
        if c.is_empty() {
            c.push(0.0);
        }
        if c.len() > 1 && c[0] == 0.0 {
            c = vec![0.0];
        }
        Poly { c }
    }

    /// The constant polynomial `k`.
    pub fn constant(k: f64) -> Self {
        Self::from_finite(vec![k])
    }

    /// The monomial `s`.
    pub fn s() -> Self {
        Poly { c: vec![1.0, 0.0] }
    }

    /// The monic polynomial with the given roots; complex roots must come in conjugate pairs for
    /// the result to be real (the imaginary part of the product is discarded).
    pub fn from_roots(roots: &[C64]) -> Self {
        let mut c = vec![C64::new(1.0, 0.0)];
        for &r in roots {
            let mut next = vec![C64::new(0.0, 0.0); c.len() + 1];
            for (i, &ci) in c.iter().enumerate() {
                next[i] += ci;
                next[i + 1] -= ci * r;
            }
            c = next;
        }
        Self::from_finite(c.into_iter().map(|z| z.re).collect())
    }

    /// Coefficients, highest power first.
    pub fn coeffs(&self) -> &[f64] {
        &self.c
    }

    /// Degree (0 for constants, including the zero polynomial).
    pub fn degree(&self) -> usize {
        self.c.len() - 1
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.c.len() == 1 && self.c[0] == 0.0
    }

    /// Leading coefficient.
    pub fn leading(&self) -> f64 {
        self.c[0]
    }

    /// Value at a complex point, by Horner's rule.
    pub fn eval(&self, s: C64) -> C64 {
        self.c
            .iter()
            .fold(C64::new(0.0, 0.0), |acc, &x| acc * s + x)
    }

    /// Value at a real point.
    pub fn eval_real(&self, x: f64) -> f64 {
        self.c.iter().fold(0.0, |acc, &k| acc * x + k)
    }

    /// Sum.
    pub fn add(&self, o: &Poly) -> Poly {
        let n = self.c.len().max(o.c.len());
        let mut c = vec![0.0; n];
        for (i, &x) in self.c.iter().enumerate() {
            c[n - self.c.len() + i] += x;
        }
        for (i, &x) in o.c.iter().enumerate() {
            c[n - o.c.len() + i] += x;
        }
        Self::from_finite(c)
    }

    /// Difference `self − o`.
    pub fn sub(&self, o: &Poly) -> Poly {
        self.add(&o.scale(-1.0))
    }

    /// Product.
    pub fn mul(&self, o: &Poly) -> Poly {
        let mut c = vec![0.0; self.c.len() + o.c.len() - 1];
        for (i, &x) in self.c.iter().enumerate() {
            for (j, &y) in o.c.iter().enumerate() {
                c[i + j] += x * y;
            }
        }
        Self::from_finite(c)
    }

    /// Multiply by a scalar.
    pub fn scale(&self, k: f64) -> Poly {
        Self::from_finite(self.c.iter().map(|x| x * k).collect())
    }

    /// Derivative.
    pub fn derivative(&self) -> Poly {
        let n = self.degree();
        if n == 0 {
            return Poly::constant(0.0);
        }
        Self::from_finite(
            self.c[..n]
                .iter()
                .enumerate()
                .map(|(i, &x)| x * (n - i) as f64)
                .collect(),
        )
    }

    /// The polynomial divided by its leading coefficient (unchanged if zero).
    pub fn monic(&self) -> Poly {
        if self.is_zero() {
            return self.clone();
        }
        self.scale(1.0 / self.c[0])
    }

    /// Roots, from the eigenvalues of the balanced companion matrix; zero roots from trailing
    /// zero coefficients are exact. The zero polynomial has no roots by convention.
    pub fn roots(&self) -> Result<Vec<C64>> {
        if self.degree() == 0 {
            return Ok(vec![]);
        }
        let mut c = self.c.clone();
        let mut zeros = 0;
        while c.len() > 1 && *c.last().unwrap() == 0.0 {
            c.pop();
            zeros += 1;
        }
        let n = c.len() - 1;
        let mut out = vec![C64::new(0.0, 0.0); zeros];
        if n > 0 {
            let lead = c[0];
            if let Some(k) = (1..=n).find(|&k| !(c[k] / lead).is_finite()) {
                return Err(leading_overflow("polynomial", lead, "coefficient", k, c[k]));
            }
            let comp = Mat::from_fn(n, n, |i, j| {
                if i == 0 {
                    -c[j + 1] / lead
                } else if i == j + 1 {
                    1.0
                } else {
                    0.0
                }
            });
            out.extend(linalg::eigenvalues(comp.as_ref())?);
        }
        linalg::sort_complex(&mut out);
        Ok(out)
    }
}

impl fmt::Display for Poly {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.degree();
        let mut first = true;
        for (i, &x) in self.c.iter().enumerate() {
            let p = n - i;
            if x == 0.0 && !(first && p == 0) {
                continue;
            }
            let sign = if x < 0.0 { "-" } else { "+" };
            if first {
                if x < 0.0 {
                    write!(f, "-")?;
                }
            } else {
                write!(f, " {sign} ")?;
            }
            let a = x.abs();
            match p {
                0 => write!(f, "{a}")?,
                _ => {
                    if a != 1.0 {
                        write!(f, "{a} ")?;
                    }
                    if p == 1 {
                        write!(f, "s")?
                    } else {
                        write!(f, "s^{p}")?
                    }
                }
            }
            first = false;
        }
        Ok(())
    }
}

/// The error for a leading coefficient so small that dividing `which[k] = c` by it overflows:
/// the polynomial has a root (or the transfer function a gain) beyond the f64 range, e.g.
/// `1e-320 s² + s + 1` with a root near −1e320. `what` names the argument (`den`, ...).
pub(crate) fn leading_overflow(what: &str, lead: f64, which: &str, k: usize, c: f64) -> LtiError {
    LtiError::InvalidArgument {
        name: what.into(),
        reason: format!(
            "the leading coefficient {} is so small against {which}[{k}] = {} that the \
             normalised coefficients overflow (a root or gain beyond the floating-point range, \
             about 1.8e308); rescale the coefficients, or drop the leading term if it is meant \
             to be 0",
            crate::error::compact(lead),
            crate::error::compact(c)
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trims_and_degrees() {
        let p = Poly::new(vec![0.0, 0.0, 1.0, 2.0]).unwrap();
        assert_eq!(p.coeffs(), &[1.0, 2.0]);
        assert_eq!(p.degree(), 1);
        assert!(Poly::new(vec![0.0, 0.0]).unwrap().is_zero());
        assert!(Poly::new(vec![1.0, f64::NAN]).is_err());
    }

    #[test]
    fn arithmetic() {
        let a = Poly::new(vec![1.0, 1.0]).unwrap();
        let b = Poly::new(vec![1.0, 2.0]).unwrap();
        assert_eq!(a.mul(&b).coeffs(), &[1.0, 3.0, 2.0]);
        assert_eq!(a.add(&b).coeffs(), &[2.0, 3.0]);
        assert_eq!(a.sub(&a).coeffs(), &[0.0]);
        assert_eq!(a.mul(&b).derivative().coeffs(), &[2.0, 3.0]);
        assert_eq!(a.mul(&b).to_string(), "s^2 + 3 s + 2");
    }

    #[test]
    fn roots_and_back() {
        let r = [
            C64::new(-1.0, 2.0),
            C64::new(-1.0, -2.0),
            C64::new(-3.0, 0.0),
            C64::new(0.0, 0.0),
        ];
        let p = Poly::from_roots(&r);
        let got = p.roots().unwrap();
        assert_eq!(got.len(), 4);
        let mut want = r.to_vec();
        linalg::sort_complex(&mut want);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() < 1e-12, "{g} vs {w}");
        }
        assert_eq!(got[3], C64::new(0.0, 0.0));
    }

    #[test]
    fn wide_range_roots() {
        // roots from 1e-3 to 1e4: balancing keeps them accurate
        let r: Vec<C64> = [-1e-3, -1e-1, -10.0, -1e4]
            .iter()
            .map(|&x| C64::new(x, 0.0))
            .collect();
        let p = Poly::from_roots(&r);
        let got = p.roots().unwrap();
        for (g, w) in got.iter().zip([-1e4, -10.0, -1e-1, -1e-3]) {
            assert!(((g.re - w) / w).abs() < 1e-9, "{g} vs {w}");
        }
    }
}
