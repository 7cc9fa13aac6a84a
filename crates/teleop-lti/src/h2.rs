//! The H2 norm of a stable system.
//!
//! For a continuous system `G(s) = C (sI − A)⁻¹ B` with `A` Hurwitz and `D = 0`,
//!
//! ```text
//!     ‖G‖₂² = (1/2π) ∫ trace G(jω)ᴴ G(jω) dω = ∫₀^∞ trace(g(t)ᵀ g(t)) dt = trace(C Wc Cᵀ)
//!           = trace(Bᵀ Wo B),
//! ```
//!
//! and for a sampled system `G(z) = C (zI − A)⁻¹ B + D` with `A` Schur-stable,
//! `‖G‖₂² = Σₖ trace(gₖᵀ gₖ) = trace(C Wc Cᵀ + D Dᵀ)`, with the gramians of
//! [`crate::gramian`] (Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, Lemma 4.4 and
//! §21.1). A continuous system with `D ≠ 0` has an infinite H2 norm. The sampled norm carries no
//! factor of the sampling period (the MATLAB `norm(sys)` and python-control convention).

use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::gramian::{unstable_pole, GramianKind};
use crate::linalg;
use crate::scale::Scaled;
use crate::ss::Ss;

impl Ss {
    /// The H2 norm `‖G‖₂` (see the module documentation): `sqrt(trace(C Wc Cᵀ))` for continuous
    /// time, `sqrt(trace(C Wc Cᵀ + D Dᵀ))` for sampled, in output units per input unit (per
    /// √(rad/s) for continuous time).
    ///
    /// Errors: [`LtiError::Unstable`] when a pole is unstable or on the stability boundary;
    /// [`LtiError::Infinite`] for a continuous system with a nonzero feedthrough `D` (and stable
    /// poles). A system without states has norm `0` (continuous, `D = 0`) or `‖D‖_F` (sampled).
    ///
    /// Computed on the exactly scaled system of [`crate::scale`] and scaled back
    /// (`‖G‖₂ = α√λ‖Ĝ‖₂`), so that it is right across the whole `f64` range (a feedthrough of
    /// 1e-200 is still nonzero); a norm beyond that range is [`LtiError::OutOfRange`].
    pub fn h2_norm(&self) -> Result<f64> {
        let scaled = Scaled::new(self)?;
        match scaled.sys.h2_norm_unscaled() {
            Ok(v) => scaled.h2_of(v, "H2 norm"),
            Err(e) => Err(scaled.error_of(e)),
        }
    }

    fn h2_norm_unscaled(&self) -> Result<f64> {
        let d = self.d();
        let dd: f64 = (0..d.ncols())
            .flat_map(|j| (0..d.nrows()).map(move |i| d[(i, j)] * d[(i, j)]))
            .sum();
        // (any nonzero entry: a feedthrough of 1e-200 squares to 0)
        let d_nonzero = (0..d.ncols()).any(|j| (0..d.nrows()).any(|i| d[(i, j)] != 0.0));
        if self.domain().is_continuous() && d_nonzero {
            // Report instability first: it is the more basic reason for an infinite norm.
            let eig = linalg::eigenvalues(self.a().as_ref())?;
            if let Some(p) = unstable_pole(TimeDomain::Continuous, &eig, self.a().norm_l2()) {
                return Err(LtiError::Unstable {
                    operation: "the H2 norm".into(),
                    pole_re: p.re,
                    pole_im: p.im,
                });
            }
            return Err(LtiError::Infinite {
                what: "the H2 norm".into(),
                reason: "a continuous-time system with nonzero feedthrough D".into(),
            });
        }
        let c = self.c();
        let wc = self
            .gramian(GramianKind::Controllability)
            .map_err(|e| match e {
                LtiError::Unstable {
                    pole_re, pole_im, ..
                } => LtiError::Unstable {
                    operation: "the H2 norm".into(),
                    pole_re,
                    pole_im,
                },
                e => e,
            })?;
        let cw = c * &wc;
        let mut tr = dd;
        for j in 0..c.ncols() {
            for i in 0..c.nrows() {
                tr += cw[(i, j)] * c[(i, j)];
            }
        }
        if !tr.is_finite() {
            return Err(LtiError::NonFinite {
                what: "H2 norm (trace of C Wc Cᵀ overflowed)".into(),
            });
        }
        Ok(tr.max(0.0).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lyap::testgen::*;
    use faer::Mat;
    use proptest::prelude::*;

    fn first_order(a: f64, d: f64, domain: TimeDomain) -> Ss {
        let m = |v: f64| Mat::from_fn(1, 1, |_, _| v);
        Ss::new(m(a), m(1.0), m(1.0), m(d), domain).unwrap()
    }

    #[test]
    fn analytic_first_order() {
        // 1/(s + a): ‖G‖₂ = 1/√(2a).
        for a in [1e-3, 0.5, 2.0, 1e4] {
            let h = first_order(-a, 0.0, TimeDomain::Continuous)
                .h2_norm()
                .unwrap();
            let want = 1.0 / (2.0 * a).sqrt();
            assert!((h - want).abs() < 1e-14 * want, "a={a}: {h} vs {want}");
        }
        // x⁺ = a x + u, y = x + d u: ‖G‖₂² = 1/(1 − a²) + d².
        let h = first_order(0.5, 0.3, TimeDomain::sampled(0.1).unwrap())
            .h2_norm()
            .unwrap();
        assert!((h - (1.0 / 0.75 + 0.09f64).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn second_order_closed_form() {
        // ωn²/(s² + 2ζωn s + ωn²): ‖G‖₂² = ωn / (4ζ).
        let (wn, zeta) = (3.0, 0.05);
        let a = Mat::from_fn(2, 2, |i, j| {
            [[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]][i][j]
        });
        let b = Mat::from_fn(2, 1, |i, _| [0.0, wn * wn][i]);
        let c = Mat::from_fn(1, 2, |_, j| [1.0, 0.0][j]);
        let s = Ss::new(a, b, c, Mat::zeros(1, 1), TimeDomain::Continuous).unwrap();
        let want = (wn / (4.0 * zeta)).sqrt();
        let h = s.h2_norm().unwrap();
        assert!((h - want).abs() < 1e-13 * want, "{h} vs {want}");
    }

    #[test]
    fn matches_python_control() {
        // python-control 0.10.2:
        //   control.norm(control.ss([[-1,2,0],[-2,-1,1],[0,0,-3]], [[1,0],[0,1],[1,1]],
        //                [[1,0,1],[0,1,0]], 0), 2)
        let a = Mat::from_fn(3, 3, |i, j| {
            [[-1.0, 2.0, 0.0], [-2.0, -1.0, 1.0], [0.0, 0.0, -3.0]][i][j]
        });
        let b = Mat::from_fn(3, 2, |i, j| [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]][i][j]);
        let c = Mat::from_fn(2, 3, |i, j| [[1.0, 0.0, 1.0], [0.0, 1.0, 0.0]][i][j]);
        let s = Ss::new(a, b, c, Mat::zeros(2, 2), TimeDomain::Continuous).unwrap();
        let want = PY_H2;
        let h = s.h2_norm().unwrap();
        assert!((h - want).abs() < 1e-13 * want, "{h} vs {want}");
    }

    const PY_H2: f64 = 1.4719601443879748;

    #[test]
    fn infinite_and_unstable_cases() {
        let e = first_order(-1.0, 0.5, TimeDomain::Continuous)
            .h2_norm()
            .unwrap_err();
        assert!(matches!(e, LtiError::Infinite { .. }), "{e}");
        let e = first_order(1.0, 0.5, TimeDomain::Continuous)
            .h2_norm()
            .unwrap_err();
        assert!(matches!(e, LtiError::Unstable { .. }), "{e}");
        let e = first_order(0.0, 0.0, TimeDomain::Continuous)
            .h2_norm()
            .unwrap_err();
        assert!(matches!(e, LtiError::Unstable { .. }), "{e}");
        let e = first_order(1.5, 0.0, TimeDomain::sampled(1.0).unwrap())
            .h2_norm()
            .unwrap_err();
        assert!(e.to_string().contains("H2"), "{e}");
        let g = Ss::gain(
            Mat::from_fn(1, 2, |_, j| [3.0, 4.0][j]),
            TimeDomain::sampled(1.0).unwrap(),
        )
        .unwrap();
        assert!((g.h2_norm().unwrap() - 5.0).abs() < 1e-15);
        let g = Ss::gain(Mat::zeros(1, 1), TimeDomain::Continuous).unwrap();
        assert_eq!(g.h2_norm().unwrap(), 0.0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        #[test]
        fn h2_agrees_with_the_observability_formula(seed in any::<u64>(), n in 1usize..12, sampled in any::<bool>()) {
            let mut rng = SysRng::new(seed);
            let a = if sampled { schur_stable(&mut rng, n, 0.8) } else { stable(&mut rng, n, 0.2) };
            let b = rng.mat(n, 2);
            let c = rng.mat(2, n);
            let (domain, d) = if sampled {
                (TimeDomain::sampled(0.05).unwrap(), rng.mat(2, 2))
            } else {
                (TimeDomain::Continuous, Mat::zeros(2, 2))
            };
            let s = Ss::new(a, b.clone(), c, d.clone(), domain).unwrap();
            let h = s.h2_norm().unwrap();
            let wo = s.gramian(GramianKind::Observability).unwrap();
            let mut t = fro(&d).powi(2);
            for i in 0..2 {
                t += (b.transpose() * &wo * &b)[(i, i)];
            }
            let h2 = t.sqrt();
            prop_assert!((h - h2).abs() <= 1e-11 * h, "{} vs {}", h, h2);
        }
    }
}
