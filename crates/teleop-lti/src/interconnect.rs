//! Elementary interconnections of state-space systems: block-diagonal append, series, parallel
//! and feedback.
//!
//! Every operation checks that the time domains agree ([`TimeDomain::join`], else
//! [`LtiError::DomainMismatch`]) and that the signal dimensions fit ([`LtiError::Dimension`]).
//! The formulas are the standard ones (e.g. Zhou, Doyle & Glover, *Robust and Optimal Control*,
//! 1996, §3.6); feedback is closed through [`close_static`] so that its algebraic loop is
//! resolved exactly and a singular one is reported as [`LtiError::AlgebraicLoop`].

use crate::connect::close_static;
use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::ss::Ss;
use faer::Mat;

/// Block-diagonal `diag(x₁, x₂, …)` of matrices of any shapes.
pub(crate) fn blkdiag(parts: &[&Mat<f64>]) -> Mat<f64> {
    let r: usize = parts.iter().map(|m| m.nrows()).sum();
    let c: usize = parts.iter().map(|m| m.ncols()).sum();
    let mut out = Mat::zeros(r, c);
    let (mut i, mut j) = (0, 0);
    for m in parts {
        out.as_mut()
            .submatrix_mut(i, j, m.nrows(), m.ncols())
            .copy_from(*m);
        i += m.nrows();
        j += m.ncols();
    }
    out
}

/// `[x₁; x₂]` (stacked rows).
fn vstack(x1: &Mat<f64>, x2: &Mat<f64>) -> Mat<f64> {
    let mut out = Mat::zeros(x1.nrows() + x2.nrows(), x1.ncols());
    out.as_mut().subrows_mut(0, x1.nrows()).copy_from(x1);
    out.as_mut()
        .subrows_mut(x1.nrows(), x2.nrows())
        .copy_from(x2);
    out
}

/// `[x₁ x₂]` (side by side).
fn hstack(x1: &Mat<f64>, x2: &Mat<f64>) -> Mat<f64> {
    vstack(&x1.transpose().to_owned(), &x2.transpose().to_owned())
        .transpose()
        .to_owned()
}

/// The concatenation of name lists when it has no duplicates, else `None`.
pub(crate) fn unique_concat(lists: &[&[String]]) -> Option<Vec<String>> {
    let all: Vec<String> = lists.iter().flat_map(|l| l.iter().cloned()).collect();
    let mut sorted = all.clone();
    sorted.sort();
    sorted.dedup();
    (sorted.len() == all.len()).then_some(all)
}

/// State names for a system made of `parts`: their concatenation when unique, else each name
/// prefixed by the index of its part (`"0.x0"`, `"1.x0"`).
pub(crate) fn joined_state_names(parts: &[&Ss]) -> Vec<String> {
    let lists: Vec<&[String]> = parts.iter().map(|s| s.state_names()).collect();
    unique_concat(&lists).unwrap_or_else(|| {
        parts
            .iter()
            .enumerate()
            .flat_map(|(k, s)| s.state_names().iter().map(move |x| format!("{k}.{x}")))
            .collect()
    })
}

/// Common time domain of all `parts` (continuous when there are none).
pub(crate) fn common_domain(parts: &[&Ss]) -> Result<TimeDomain> {
    let mut it = parts.iter();
    let Some(first) = it.next() else {
        return Ok(TimeDomain::Continuous);
    };
    it.try_fold(first.domain(), |d, s| d.join(s.domain()))
}

/// The block-diagonal system `diag(parts)` with default input and output names (the names of
/// the parts may clash) and joined state names.
pub(crate) fn append_all(parts: &[&Ss]) -> Result<Ss> {
    let domain = common_domain(parts)?;
    let pick = |f: fn(&Ss) -> &Mat<f64>| blkdiag(&parts.iter().map(|s| f(s)).collect::<Vec<_>>());
    let sys = Ss::new(pick(Ss::a), pick(Ss::b), pick(Ss::c), pick(Ss::d), domain)?;
    sys.with_state_names(&joined_state_names(parts))
}

fn require(what: &str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(LtiError::Dimension {
            what: what.into(),
            expected,
            got,
        })
    }
}

impl Ss {
    /// Block-diagonal append: inputs `[u₁; u₂]`, outputs `[y₁; y₂]`, states `[x₁; x₂]`,
    ///
    /// `A = diag(A₁, A₂)`, `B = diag(B₁, B₂)`, `C = diag(C₁, C₂)`, `D = diag(D₁, D₂)`.
    ///
    /// Input (output) names are the concatenation when it has no duplicates, else the defaults
    /// `u0, u1, …` (`y0, …`); state names likewise, else prefixed `"0."`/`"1."`.
    pub fn append(&self, other: &Ss) -> Result<Ss> {
        let sys = append_all(&[self, other])?;
        let sys = match unique_concat(&[self.input_names(), other.input_names()]) {
            Some(n) => sys.with_input_names(&n)?,
            None => sys,
        };
        match unique_concat(&[self.output_names(), other.output_names()]) {
            Some(n) => sys.with_output_names(&n),
            None => Ok(sys),
        }
    }

    /// Series connection `next ∘ self`: `u → self → next → y` (the product `G_next · G_self`).
    ///
    /// With states `[x₁; x₂]` (x₁ of `self`):
    /// `A = [A₁ 0; B₂C₁ A₂]`, `B = [B₁; B₂D₁]`, `C = [D₂C₁ C₂]`, `D = D₂D₁`.
    /// Needs `next.ninputs() == self.noutputs()`. Inputs named as `self`'s, outputs as `next`'s.
    pub fn series(&self, next: &Ss) -> Result<Ss> {
        let domain = self.domain().join(next.domain())?;
        require(
            "series: inputs of next (must equal outputs of self)",
            self.noutputs(),
            next.ninputs(),
        )?;
        let (n1, n2) = (self.nstates(), next.nstates());
        let mut a = blkdiag(&[self.a(), next.a()]);
        a.as_mut()
            .submatrix_mut(n1, 0, n2, n1)
            .copy_from(next.b() * self.c());
        let b = vstack(self.b(), &(next.b() * self.d()));
        let c = hstack(&(next.d() * self.c()), next.c());
        let d = next.d() * self.d();
        Ss::new(a, b, c, d, domain)?
            .with_input_names(self.input_names())?
            .with_output_names(next.output_names())?
            .with_state_names(&joined_state_names(&[self, next]))
    }

    /// Parallel connection `self + other`: the same input drives both, the outputs add.
    ///
    /// `A = diag(A₁, A₂)`, `B = [B₁; B₂]`, `C = [C₁ C₂]`, `D = D₁ + D₂`. Needs equal input and
    /// output counts; names are `self`'s.
    pub fn parallel(&self, other: &Ss) -> Result<Ss> {
        let domain = self.domain().join(other.domain())?;
        require(
            "parallel: inputs of other (must equal inputs of self)",
            self.ninputs(),
            other.ninputs(),
        )?;
        require(
            "parallel: outputs of other (must equal outputs of self)",
            self.noutputs(),
            other.noutputs(),
        )?;
        let a = blkdiag(&[self.a(), other.a()]);
        let b = vstack(self.b(), other.b());
        let c = hstack(self.c(), other.c());
        let d = self.d() + other.d();
        Ss::new(a, b, c, d, domain)?
            .with_input_names(self.input_names())?
            .with_output_names(self.output_names())?
            .with_state_names(&joined_state_names(&[self, other]))
    }

    /// Feedback loop: `self` (G, input u, output y) in the forward path and `k` (K, input y,
    /// output w) in the feedback path, `u = r + sign·w`; returns the map `r → y`.
    ///
    /// `sign = −1.0` is negative feedback, `G (I + K G)⁻¹`; `+1.0` positive feedback. With the
    /// appended system `diag(G, K)` and the interconnection `[u; y_K] = [0 sign·I; I 0] [y; w] +
    /// [I; 0] r`, the loop is closed by [`close_static`]; it is well posed iff
    /// `I − sign·D_G D_K` is invertible, else [`LtiError::AlgebraicLoop`]. Needs
    /// `k.ninputs() == self.noutputs()` and `k.noutputs() == self.ninputs()`. Names are
    /// `self`'s.
    pub fn feedback(&self, k: &Ss, sign: f64) -> Result<Ss> {
        if !sign.is_finite() {
            return Err(LtiError::InvalidArgument {
                name: "sign".into(),
                reason: format!(
                    "feedback sign must be finite (usually -1 or +1), got {}",
                    crate::error::compact(sign)
                ),
            });
        }
        self.domain().join(k.domain())?;
        let (m, p) = (self.ninputs(), self.noutputs());
        require(
            "feedback: inputs of the feedback system (must equal outputs of the forward system)",
            p,
            k.ninputs(),
        )?;
        require(
            "feedback: outputs of the feedback system (must equal inputs of the forward system)",
            m,
            k.noutputs(),
        )?;
        let app = self.append(k)?;
        // appended inputs [u (m); y_K (p)], outputs [y (p); w (m)]
        let kmat = Mat::from_fn(m + p, p + m, |i, j| {
            if i < m && j == p + i {
                sign
            } else if i >= m && j == i - m {
                1.0
            } else {
                0.0
            }
        });
        let e = Mat::from_fn(m + p, m, |i, j| if i == j { 1.0 } else { 0.0 });
        let f = Mat::from_fn(p, p + m, |i, j| if i == j { 1.0 } else { 0.0 });
        let g = Mat::zeros(p, m);
        close_static(&app, &kmat, &e, &f, &g)?
            .with_input_names(self.input_names())?
            .with_output_names(self.output_names())
    }
}

#[cfg(test)]
mod tests {
    use crate::realize::testutil::*;
    use crate::{LtiError, Ss, Tf, TimeDomain};
    use num_complex::Complex64 as C64;

    fn tf(num: &[f64], den: &[f64]) -> Tf {
        Tf::continuous(num, den).unwrap()
    }

    fn check(sys: &Ss, want: &Tf) {
        for p in points() {
            let (x, y) = (eval1(sys, p), want.eval(p));
            assert!(rel(x, y, 1e-9) < 1e-12, "at {p}: {x} vs {y}");
        }
    }

    fn pair() -> (Tf, Tf) {
        (
            tf(&[1.0, 2.0], &[1.0, 0.4, 4.0]),
            tf(&[0.5, 0.0, 3.0], &[1.0, 6.0, 1.0]),
        )
    }

    #[test]
    fn series_parallel_feedback_match_tf_algebra() {
        let (g, k) = pair();
        let (gs, ks) = (g.to_ss().unwrap(), k.to_ss().unwrap());
        check(&gs.series(&ks).unwrap(), &g.series(&k).unwrap());
        check(&gs.parallel(&ks).unwrap(), &g.parallel(&k).unwrap());
        check(&gs.feedback(&ks, -1.0).unwrap(), &g.feedback(&k).unwrap());
        // positive feedback = negative feedback with −K
        let mk = Tf::new(k.num().scale(-1.0), k.den().clone(), TimeDomain::Continuous).unwrap();
        check(&gs.feedback(&ks, 1.0).unwrap(), &g.feedback(&mk).unwrap());
        // with a biproper G (D ≠ 0) in both places: well-posed algebraic loop
        let gb = tf(&[2.0, 1.0], &[1.0, 3.0]);
        let gbs = gb.to_ss().unwrap();
        check(&gbs.feedback(&ks, -1.0).unwrap(), &gb.feedback(&k).unwrap());
        check(&gbs.series(&gbs).unwrap(), &gb.series(&gb).unwrap());
    }

    #[test]
    fn feedback_algebraic_loop_rejected() {
        let one = Ss::gain(faer::Mat::from_fn(1, 1, |_, _| 1.0), TimeDomain::Continuous).unwrap();
        let half = Ss::gain(faer::Mat::from_fn(1, 1, |_, _| 0.5), TimeDomain::Continuous).unwrap();
        let two = Ss::gain(faer::Mat::from_fn(1, 1, |_, _| 2.0), TimeDomain::Continuous).unwrap();
        // 1 − (+1)(0.5)(2) = 0
        assert!(matches!(
            half.feedback(&two, 1.0),
            Err(LtiError::AlgebraicLoop { .. })
        ));
        // negative unit feedback of 1: y = u/(1 + 1) = 0.5
        let cl = one.feedback(&one, -1.0).unwrap();
        assert!((cl.d()[(0, 0)] - 0.5).abs() < 1e-15);
        assert!(one.feedback(&one, f64::NAN).is_err());
    }

    #[test]
    fn mimo_series_and_append() {
        let mut rng = SeededRng::new(21);
        let g1 = random_ss(&mut rng, 3, 2, 3);
        let g2 = random_ss(&mut rng, 2, 3, 1);
        let s = g1.series(&g2).unwrap();
        assert_eq!((s.noutputs(), s.ninputs(), s.nstates()), (1, 2, 5));
        for p in points() {
            let want = eval(&g2, p) * eval(&g1, p);
            let got = eval(&s, p);
            for j in 0..2 {
                assert!(rel(got[(0, j)], want[(0, j)], 1e-6) < 1e-11);
            }
        }
        let ap = g1.append(&g2).unwrap();
        assert_eq!((ap.noutputs(), ap.ninputs(), ap.nstates()), (4, 5, 5));
        // names clash (both default) → defaults; states prefixed
        assert_eq!(ap.input_names()[4], "u4");
        assert_eq!(ap.state_names()[3], "1.x0");
        let h = eval(&ap, C64::new(0.0, 1.0));
        assert_eq!(h[(3, 0)], C64::new(0.0, 0.0));
        assert!(g1.series(&g1).is_err());
        assert!(g1.parallel(&g2).is_err());
    }

    #[test]
    fn mixed_domains_rejected() {
        let g = tf(&[1.0], &[1.0, 1.0]).to_ss().unwrap();
        let h = Tf::discrete(&[1.0], &[1.0, -0.5], 0.1)
            .unwrap()
            .to_ss()
            .unwrap();
        for r in [
            g.series(&h),
            g.parallel(&h),
            g.feedback(&h, -1.0),
            g.append(&h),
        ] {
            assert!(matches!(r, Err(LtiError::DomainMismatch { .. })));
        }
    }

    #[test]
    fn names_follow_the_signal_path() {
        let g = named(&tf(&[1.0], &[1.0, 1.0]), "f", "v");
        let k = named(&tf(&[2.0], &[1.0, 3.0]), "v", "x");
        let s = g.series(&k).unwrap();
        assert_eq!(s.input_names(), &["f".to_string()]);
        assert_eq!(s.output_names(), &["x".to_string()]);
        let cl = g.feedback(&k, -1.0).unwrap();
        assert_eq!(cl.output_names(), &["v".to_string()]);
        let ap = g.append(&k).unwrap();
        assert_eq!(ap.input_names(), &["f".to_string(), "v".to_string()]);
    }
}
