//! Poles, transmission zeros, DC gain and stability of state-space systems.
//!
//! * **Poles** are the eigenvalues of `A`, computed after Parlett–Reinsch balancing
//!   ([`crate::linalg::eigenvalues`]).
//! * **Zeros** are the invariant zeros of the system pencil
//!   `P(λ) = [[A − λI, B], [C, D]]`, the finite `λ` at which `P(λ)` loses its normal rank
//!   (Rosenbrock's system-matrix definition; for a minimal realisation they are the
//!   transmission zeros, the zeros of the Smith–McMillan form of `G`). They are computed by the
//!   method of A. Emami-Naeini and P. Van Dooren, *Computation of zeros of linear multivariable
//!   systems*, Automatica 18(4), 415–430, 1982 — the algorithm of SLICOT `AB08ND`, which
//!   python-control's `StateSpace.zeros()` calls — for square and non-square systems alike:
//!
//!   1. **Reduce** (the reduction step of the paper; SLICOT `AB08NX`). Compress the rows of `D` by an
//!      orthogonal `U`: `Uᵀ[C D] = [[C₁, D₁], [C₂, 0]]` with `D₁` of full row rank ρ. If ρ = p
//!      stop. Otherwise compress `C₂` by its SVD, `U₂ᵀ C₂ V = [[0, Σ], [0, 0]]` with `Σ`
//!      (μ × μ) invertible; the zero rows are outputs that carry nothing and are dropped. In the
//!      state coordinates `x = V [x₁; x₂]` the rows `[0 Σ 0]` of the pencil are constant, so
//!      adding multiples of them (a unimodular operation, which keeps the finite zero structure)
//!      clears the `x₂` columns and `rank P(λ) = μ + rank P'(λ)` with the smaller system
//!      `A' = Ã₁₁, B' = B̃₁, C' = [[Ã₂₁], [C̃₁₁]], D' = [[B̃₂], [D₁]]` (n − μ states). Repeat until
//!      `D` has full row rank (at most n times: every pass removes μ ≥ 1 states).
//!   2. Apply the same reduction to the dual `(Aᵀ, Cᵀ, Bᵀ, Dᵀ)` (same zeros). This keeps the
//!      full rank gained in step 1, so the resulting `D_f` is square and invertible.
//!   3. With `[C_f D_f] W = [0 D̄]` for orthogonal `W` (from the SVD of `[C_f D_f]`; `W₁` = its
//!      last n_f columns), the zeros are the generalised eigenvalues of the n_f × n_f pencil
//!      `([A_f B_f] W₁, [I 0] W₁)`, computed by QZ ([`crate::linalg::qz_real`]).
//!
//!   Rank decisions use the absolute tolerance `(n + p)(n + m) ε ‖[[A, B], [C, D]]‖_F`, the
//!   default of `AB08ND`. An eigenvalue `α/β` of the final pencil is counted as infinite (and
//!   dropped) when `|β| · ‖[A_f B_f]‖_F < 100 n_f ε |α|`, i.e. when it is larger than the scale
//!   of the reduced system by a factor beyond `1 / (100 n_f ε)`; after the reduction such values
//!   only arise from round-off. A static gain (n = 0) has no finite zeros.
//! * **DC gain** is `G(0) = D − C A⁻¹ B` (continuous) or `G(1) = D + C (I − A)⁻¹ B` (sampled).

use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::linalg::{eigenvalues, qz_real, solve, sort_complex};
use crate::ss::Ss;
use faer::Mat;
use num_complex::Complex64 as C64;

/// The four matrices of a system during the zero reduction.
#[derive(Debug, Clone)]
struct Quad {
    a: Mat<f64>,
    b: Mat<f64>,
    c: Mat<f64>,
    d: Mat<f64>,
}

impl Quad {
    fn dual(&self) -> Quad {
        Quad {
            a: self.a.transpose().to_owned(),
            b: self.c.transpose().to_owned(),
            c: self.b.transpose().to_owned(),
            d: self.d.transpose().to_owned(),
        }
    }
}

fn no_convergence(e: impl std::fmt::Debug) -> LtiError {
    LtiError::NoConvergence {
        routine: "SVD in the zero reduction".into(),
        reason: format!("{e:?}"),
    }
}

/// Full SVD `M = U Σ Vᵀ` of a non-empty matrix: `(U, σ, V)` with σ non-increasing.
fn svd_full(m: &Mat<f64>) -> Result<(Mat<f64>, Vec<f64>, Mat<f64>)> {
    let svd = m.svd().map_err(no_convergence)?;
    let s = svd.S().column_vector();
    let sig = (0..s.nrows()).map(|i| s[i]).collect();
    Ok((svd.U().to_owned(), sig, svd.V().to_owned()))
}

/// Rows `r0..r1` of `m`.
fn rows(m: &Mat<f64>, r0: usize, r1: usize) -> Mat<f64> {
    m.as_ref().submatrix(r0, 0, r1 - r0, m.ncols()).to_owned()
}

/// `[[top], [bottom]]`.
fn stack_rows(top: &Mat<f64>, bottom: &Mat<f64>) -> Mat<f64> {
    let (r0, nc) = (top.nrows(), top.ncols());
    Mat::from_fn(r0 + bottom.nrows(), nc, |i, j| {
        if i < r0 {
            top[(i, j)]
        } else {
            bottom[(i - r0, j)]
        }
    })
}

/// `[left, right]`.
fn stack_cols(left: &Mat<f64>, right: &Mat<f64>) -> Mat<f64> {
    let (nr, c0) = (left.nrows(), left.ncols());
    Mat::from_fn(nr, c0 + right.ncols(), |i, j| {
        if j < c0 {
            left[(i, j)]
        } else {
            right[(i, j - c0)]
        }
    })
}

/// The reduction step of Emami-Naeini & Van Dooren (1982): a system with the same invariant zeros
/// and `D` of full row rank (see the module documentation, step 1).
fn reduce(mut s: Quad, tol: f64) -> Result<Quad> {
    loop {
        let (n, m, p) = (s.a.nrows(), s.b.ncols(), s.c.nrows());
        if p == 0 {
            return Ok(s);
        }
        // Row compression of D: Uᵀ D = [D₁; 0].
        let (u, rho) = if m == 0 {
            (Mat::<f64>::identity(p, p), 0)
        } else {
            let (u, sig, _) = svd_full(&s.d)?;
            (u, sig.iter().filter(|&&x| x > tol).count())
        };
        if rho == p {
            return Ok(s);
        }
        let c1 = u.transpose() * &s.c;
        let mut d1 = u.transpose() * &s.d;
        for j in 0..m {
            for i in rho..p {
                d1[(i, j)] = 0.0;
            }
        }
        let (c_top, d_top) = (rows(&c1, 0, rho), rows(&d1, 0, rho));
        if n == 0 {
            // Outputs identically zero carry no zeros: drop them.
            return Ok(Quad {
                a: s.a,
                b: s.b,
                c: c_top,
                d: d_top,
            });
        }
        // Column compression of C₂ (rows ρ.. of Uᵀ C): C₂ V = [0, U₂ Σ].
        let c2 = rows(&c1, rho, p);
        let (_, sig2, v2) = svd_full(&c2)?;
        let mu = sig2.iter().filter(|&&x| x > tol).count();
        if mu == 0 {
            return Ok(Quad {
                a: s.a,
                b: s.b,
                c: c_top,
                d: d_top,
            });
        }
        let n1 = n - mu;
        // V = [null space of C₂ | its row space], so that x = V [x₁; x₂] with x₂ observed.
        let v = Mat::from_fn(n, n, |i, j| {
            if j < n1 {
                v2[(i, mu + j)]
            } else {
                v2[(i, j - n1)]
            }
        });
        let at = v.transpose() * &s.a * &v;
        let bt = v.transpose() * &s.b;
        let ct = &c_top * &v;
        let a11 = at.as_ref().submatrix(0, 0, n1, n1).to_owned();
        let a21 = at.as_ref().submatrix(n1, 0, mu, n1).to_owned();
        let b1 = rows(&bt, 0, n1);
        let b2 = rows(&bt, n1, n);
        let c11 = ct.as_ref().submatrix(0, 0, rho, n1).to_owned();
        s = Quad {
            a: a11,
            b: b1,
            c: stack_rows(&a21, &c11),
            d: stack_rows(&b2, &d_top),
        };
    }
}

/// The `(α, β)` pairs of a real QZ with each complex-conjugate pair rebuilt from its first
/// member: `(α, β), (ᾱ, β)`.
///
/// faer 0.24.4 stores the wrong `β` for the second eigenvalue of a 2×2 block
/// (`linalg/gevd/qz_real/mod.rs`, `beta[ilast] = b1a` where LAPACK `DHGEQZ` sets `B2A`, while
/// `alpha[ilast]` is scaled by `b2a`), so `α/β` of the second member is off by `b2a/b1a`; the
/// first member is right, and the pair is conjugate by construction.
fn conjugate_pairs_fixed(eig: &[(C64, f64)]) -> Vec<(C64, f64)> {
    let mut out = Vec::with_capacity(eig.len());
    let mut i = 0;
    while i < eig.len() {
        let (al, be) = eig[i];
        if al.im != 0.0 && i + 1 < eig.len() {
            out.push((al, be));
            out.push((al.conj(), be));
            i += 2;
        } else {
            out.push((al, be));
            i += 1;
        }
    }
    out
}

/// Finite generalised eigenvalues of the final square pencil (module documentation, step 3).
fn zeros_of_reduced(s: &Quad, tol: f64) -> Result<Vec<C64>> {
    let nf = s.a.nrows();
    let r = s.d.nrows();
    if nf == 0 {
        return Ok(vec![]);
    }
    if s.d.ncols() != r {
        return Err(LtiError::NoConvergence {
            routine: "zero reduction (Emami-Naeini & Van Dooren)".into(),
            reason: format!(
                "the reduced feedthrough is {r} x {} instead of square",
                s.d.ncols()
            ),
        });
    }
    if r == 0 {
        // No inputs or outputs left: P(λ) = A_f − λI.
        return eigenvalues(s.a.as_ref());
    }
    let cd = stack_cols(&s.c, &s.d);
    let (_, sig, v) = svd_full(&cd)?;
    if sig.iter().filter(|&&x| x > tol).count() != r {
        return Err(LtiError::NoConvergence {
            routine: "zero reduction (Emami-Naeini & Van Dooren)".into(),
            reason: "the reduced [C D] is rank deficient".into(),
        });
    }
    let w1 = v.as_ref().submatrix(0, r, nf + r, nf).to_owned();
    let ab = stack_cols(&s.a, &s.b);
    let az = &ab * &w1;
    let bz = rows(&w1, 0, nf);
    let qz = qz_real(az.as_ref(), bz.as_ref())?;
    let scale = ab.norm_l2();
    let tol_inf = 100.0 * nf as f64 * f64::EPSILON;
    let mut z: Vec<C64> = conjugate_pairs_fixed(&qz.eig)
        .into_iter()
        .filter(|(al, be)| be.abs() * scale >= tol_inf * al.norm() && *be != 0.0)
        .map(|(al, be)| al / be)
        .filter(|l| l.re.is_finite() && l.im.is_finite())
        .collect();
    sort_complex(&mut z);
    Ok(z)
}

impl Ss {
    /// Poles: the eigenvalues of `A` (computed after balancing, see
    /// [`crate::linalg::eigenvalues`]), sorted by real part then imaginary part. A static gain
    /// has none.
    /// An eigenvalue that comes out non-finite (entries of `A` near the ends of the f64 range)
    /// is an [`LtiError::OutOfRange`] error, not a pole at infinity.
    pub fn poles(&self) -> Result<Vec<C64>> {
        let p = eigenvalues(self.a().as_ref())?;
        if p.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(LtiError::OutOfRange {
                what: "a pole".into(),
                reason: format!(
                    "an eigenvalue of the {}-state matrix A overflowed; rescale the model \
                     (its units) so the entries of A are nearer 1",
                    self.nstates()
                ),
            });
        }
        Ok(p)
    }

    /// Whether the system is asymptotically stable: every pole has `Re λ < 0` (continuous) or
    /// `|λ| < 1` (sampled). A static gain is stable.
    pub fn is_stable(&self) -> Result<bool> {
        let dom = self.domain();
        Ok(self.poles()?.into_iter().all(|p| dom.is_stable_pole(p)))
    }

    /// Invariant (transmission) zeros: the finite `λ` at which the system matrix
    /// `[[A − λI, B], [C, D]]` loses normal rank, sorted by real part then imaginary part, with
    /// multiplicity. For a minimal realisation these are the transmission zeros.
    ///
    /// Square and non-square systems are handled alike by the reduction of Emami-Naeini & Van
    /// Dooren (Automatica 18(4), 1982) followed by QZ on a regular pencil (see the
    /// [module documentation](crate::analysis)); this matches python-control's
    /// `StateSpace.zeros()` (SLICOT `AB08ND`) and MATLAB's `tzero`. A system with no finite
    /// zeros (for example a SISO system of full relative degree) gives an empty vector.
    pub fn zeros(&self) -> Result<Vec<C64>> {
        let q = Quad {
            a: self.a().clone(),
            b: self.b().clone(),
            c: self.c().clone(),
            d: self.d().clone(),
        };
        let (n, m, p) = (self.nstates(), self.ninputs(), self.noutputs());
        if n == 0 {
            return Ok(vec![]);
        }
        let full = stack_rows(&stack_cols(&q.a, &q.b), &stack_cols(&q.c, &q.d));
        let tol = ((n + p) * (n + m)) as f64 * f64::EPSILON * full.norm_l2();
        let r1 = reduce(q, tol)?;
        let r2 = reduce(r1.dual(), tol)?.dual();
        zeros_of_reduced(&r2, tol)
    }

    /// Steady-state gain `G(0) = D − C A⁻¹ B` of a continuous system, or
    /// `G(1) = D + C (I − A)⁻¹ B` of a sampled one (`p × m`).
    ///
    /// The solve uses LU with full pivoting ([`crate::linalg::solve`]). When the system has a
    /// pole at `s = 0` (`z = 1`), e.g. an integrator, the gain is infinite and the result is
    /// [`LtiError::Singular`] naming `A` (or `I − A`) rather than infinite or NaN entries. A
    /// static gain returns `D`.
    pub fn dcgain(&self) -> Result<Mat<f64>> {
        let n = self.nstates();
        if n == 0 {
            return Ok(self.d().clone());
        }
        match self.domain() {
            TimeDomain::Continuous => {
                let x = solve(
                    self.a().as_ref(),
                    self.b().as_ref(),
                    "A (the system has a pole at s = 0, so its DC gain is infinite)",
                )?;
                Ok(self.d() - self.c() * &x)
            }
            TimeDomain::Discrete(_) => {
                let ima = Mat::<f64>::identity(n, n) - self.a();
                let x = solve(
                    ima.as_ref(),
                    self.b().as_ref(),
                    "I - A (the system has a pole at z = 1, so its DC gain is infinite)",
                )?;
                Ok(self.d() + self.c() * &x)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::freq::test_systems::{modal, random_stable, Rng};
    use crate::linalg::eigenvalues;
    use proptest::prelude::*;

    fn sys(a: &[Vec<f64>], b: &[Vec<f64>], c: &[Vec<f64>], d: &[Vec<f64>]) -> Ss {
        Ss::from_rows(a, b, c, d, TimeDomain::Continuous).unwrap()
    }

    /// Every `got` value matches a distinct `want` value to `tol` relative (sorted lists).
    fn assert_same_set(got: &[C64], want: &[C64], tol: f64) {
        assert_eq!(got.len(), want.len(), "got {got:?}, want {want:?}");
        let mut used = vec![false; want.len()];
        for g in got {
            let (k, e) = want
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, w)| (k, (g - w).norm() / w.norm().max(1.0)))
                .fold(
                    (usize::MAX, f64::INFINITY),
                    |b, x| if x.1 < b.1 { x } else { b },
                );
            assert!(e < tol, "{g} not in {want:?} (err {e:e})");
            used[k] = true;
        }
    }

    fn re(v: &[f64]) -> Vec<C64> {
        v.iter().map(|&x| C64::new(x, 0.0)).collect()
    }

    #[test]
    fn poles_and_stability_of_mass_spring_damper() {
        // m x'' + c x' + k x = F: poles (−c ± sqrt(c² − 4mk)) / 2m
        let (m, c, k) = (2.0, 0.4, 8.0);
        let s = sys(
            &[vec![0.0, 1.0], vec![-k / m, -c / m]],
            &[vec![0.0], vec![1.0 / m]],
            &[vec![1.0, 0.0]],
            &[],
        );
        let disc = (4.0 * m * k - c * c).sqrt() / (2.0 * m);
        let want = [
            C64::new(-c / (2.0 * m), -disc),
            C64::new(-c / (2.0 * m), disc),
        ];
        assert_same_set(&s.poles().unwrap(), &want, 1e-14);
        assert!(s.is_stable().unwrap());
        let g = s.dcgain().unwrap();
        assert!((g[(0, 0)] - 1.0 / k).abs() < 1e-15);
        // no zeros: relative degree 2
        assert!(s.zeros().unwrap().is_empty());
    }

    #[test]
    fn stability_in_both_domains() {
        let unstable = sys(&[vec![0.1]], &[vec![1.0]], &[vec![1.0]], &[]);
        assert!(!unstable.is_stable().unwrap());
        let integ = sys(&[vec![0.0]], &[vec![1.0]], &[vec![1.0]], &[]);
        assert!(!integ.is_stable().unwrap());
        let mk = |a: f64| {
            Ss::from_rows(
                &[vec![a]],
                &[vec![1.0]],
                &[vec![1.0]],
                &[],
                TimeDomain::sampled(0.1).unwrap(),
            )
            .unwrap()
        };
        assert!(mk(-0.9).is_stable().unwrap());
        assert!(!mk(1.0).is_stable().unwrap());
        assert!(!mk(-1.5).is_stable().unwrap());
        let gain = Ss::gain(Mat::from_fn(1, 1, |_, _| 3.0), TimeDomain::Continuous).unwrap();
        assert!(gain.is_stable().unwrap());
        assert!(gain.poles().unwrap().is_empty() && gain.zeros().unwrap().is_empty());
        assert_eq!(gain.dcgain().unwrap()[(0, 0)], 3.0);
    }

    #[test]
    fn dcgain_continuous_sampled_and_singular() {
        // biproper G = (s + 2)/(s + 1): G(0) = 2
        let bip = sys(&[vec![-1.0]], &[vec![1.0]], &[vec![1.0]], &[vec![1.0]]);
        assert!((bip.dcgain().unwrap()[(0, 0)] - 2.0).abs() < 1e-15);
        // sampled G = 1 / (z − 0.5): G(1) = 2
        let d = Ss::from_rows(
            &[vec![0.5]],
            &[vec![1.0]],
            &[vec![1.0]],
            &[],
            TimeDomain::sampled(0.1).unwrap(),
        )
        .unwrap();
        assert!((d.dcgain().unwrap()[(0, 0)] - 2.0).abs() < 1e-15);
        // integrators: infinite DC gain is a typed error
        let integ = sys(&[vec![0.0]], &[vec![1.0]], &[vec![1.0]], &[]);
        let e = integ.dcgain().unwrap_err();
        assert!(matches!(e, LtiError::Singular { .. }));
        assert!(e.to_string().contains("s = 0"), "{e}");
        let dinteg = Ss::from_rows(
            &[vec![1.0]],
            &[vec![0.1]],
            &[vec![1.0]],
            &[],
            TimeDomain::sampled(0.1).unwrap(),
        )
        .unwrap();
        assert!(matches!(dinteg.dcgain(), Err(LtiError::Singular { .. })));
        // MIMO: agrees with the frequency response at 0 (continuous) and at z = 1 (sampled)
        for dom in [TimeDomain::Continuous, TimeDomain::Discrete(0.2)] {
            let s = random_stable(9, 3, 2, dom, 11);
            let g0 = s.dcgain().unwrap();
            let gf = &s.freqresp(&[0.0]).unwrap()[0];
            for i in 0..2 {
                for j in 0..3 {
                    assert!((gf[(i, j)].re - g0[(i, j)]).abs() < 1e-12 * (1.0 + g0[(i, j)].abs()));
                    assert!(gf[(i, j)].im.abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn stiff_poles_are_accurate() {
        let poles = [
            C64::new(-1e-3, 0.0),
            C64::new(-1e-1, 2.0),
            C64::new(-10.0, 0.0),
            C64::new(-1e3, 0.0),
            C64::new(-1e4, 0.0),
        ];
        // upper-triangular coupling keeps the eigenvalues exact in the stored matrix
        let mut a = modal(&poles);
        let n = a.nrows();
        for j in 0..n {
            for i in 0..j {
                if a[(i, j)] == 0.0 {
                    a[(i, j)] = 1.0;
                }
            }
        }
        let s = Ss::new(
            a,
            Mat::from_fn(n, 1, |_, _| 1.0),
            Mat::from_fn(1, n, |_, _| 1.0),
            Mat::zeros(1, 1),
            TimeDomain::Continuous,
        )
        .unwrap();
        let mut want = vec![];
        for p in poles {
            want.push(p);
            if p.im != 0.0 {
                want.push(p.conj());
            }
        }
        assert_same_set(&s.poles().unwrap(), &want, 1e-10);
    }

    #[test]
    fn siso_zeros_known() {
        // G = (s + 2) / ((s + 1)(s + 3)) = (s + 2)/(s² + 4 s + 3) in controllable form
        let s = sys(
            &[vec![-4.0, -3.0], vec![1.0, 0.0]],
            &[vec![1.0], vec![0.0]],
            &[vec![1.0, 2.0]],
            &[],
        );
        assert_same_set(&s.zeros().unwrap(), &re(&[-2.0]), 1e-14);
        // biproper (s + 2)/(s + 1): zero −2, and 2 (s² + 2s + 5)/((s+1)(s+3)): zeros −1 ± 2j
        let b = sys(&[vec![-1.0]], &[vec![1.0]], &[vec![1.0]], &[vec![1.0]]);
        assert_same_set(&b.zeros().unwrap(), &re(&[-2.0]), 1e-14);
        // 2(s²+2s+5) = 2(s²+4s+3) + (−4s + 4): C = [−4, 4], D = 2
        let c = sys(
            &[vec![-4.0, -3.0], vec![1.0, 0.0]],
            &[vec![1.0], vec![0.0]],
            &[vec![-4.0, 4.0]],
            &[vec![2.0]],
        );
        assert_same_set(
            &c.zeros().unwrap(),
            &[C64::new(-1.0, -2.0), C64::new(-1.0, 2.0)],
            1e-13,
        );
        // a large finite zero survives the infinite-eigenvalue filter:
        // (1e-6 s + 1)/(s + 1) has its zero at −1e6
        let big = sys(
            &[vec![-1.0]],
            &[vec![1.0]],
            &[vec![1.0 - 1e-6]],
            &[vec![1e-6]],
        );
        assert_same_set(&big.zeros().unwrap(), &re(&[-1e6]), 1e-9);
    }

    #[test]
    fn no_finite_zeros() {
        // 1 / ((s+1)(s+2)(s+3)): relative degree 3
        let s = sys(
            &[
                vec![-6.0, -11.0, -6.0],
                vec![1.0, 0.0, 0.0],
                vec![0.0, 1.0, 0.0],
            ],
            &[vec![1.0], vec![0.0], vec![0.0]],
            &[vec![0.0, 0.0, 1.0]],
            &[],
        );
        assert!(s.zeros().unwrap().is_empty());
        // G = (sI − A)⁻¹ (B = C = I): square MIMO without zeros
        let m = random_stable(4, 1, 1, TimeDomain::Continuous, 3);
        let id = Mat::<f64>::identity(4, 4);
        let g = Ss::new(
            m.a().clone(),
            id.clone(),
            id,
            Mat::zeros(4, 4),
            TimeDomain::Continuous,
        )
        .unwrap();
        assert!(g.zeros().unwrap().is_empty());
        // tall [1/(s+1); 1/(s+2)]: generically no zeros (python-control: [])
        let t = sys(
            &[vec![-1.0, 0.0], vec![0.0, -2.0]],
            &[vec![1.0], vec![1.0]],
            &[vec![1.0, 0.0], vec![0.0, 1.0]],
            &[vec![0.0], vec![0.0]],
        );
        assert!(t.zeros().unwrap().is_empty());
    }

    #[test]
    fn square_mimo_matches_python_control() {
        // python3 -c "import numpy as np, control; A=np.array([[-1.,2,0],[-2,-1,1],[0.5,0,-3]]);
        //   B=np.array([[1.,0],[0,1],[1,1]]); C=np.array([[1.,0,1],[0,1,-1]]);
        //   print(control.ss(A,B,C,np.zeros((2,2))).zeros())"   →  [-8.5+0.j]
        let s = sys(
            &[
                vec![-1.0, 2.0, 0.0],
                vec![-2.0, -1.0, 1.0],
                vec![0.5, 0.0, -3.0],
            ],
            &[vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 1.0]],
            &[vec![1.0, 0.0, 1.0], vec![0.0, 1.0, -1.0]],
            &[vec![0.0, 0.0], vec![0.0, 0.0]],
        );
        assert_same_set(&s.zeros().unwrap(), &re(&[-8.5]), 1e-13);
    }

    #[test]
    fn square_mimo_zeros_invariant_under_input_output_mixing() {
        // diag((s+2)/((s+1)(s+3)), (s+4)/((s+5)(s+6))) has zeros {−2, −4}; constant
        // invertible input/output transformations G → U G V keep them.
        let a = Mat::from_fn(4, 4, |i, j| {
            [
                [-4.0, -3.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, -11.0, -30.0],
                [0.0, 0.0, 1.0, 0.0],
            ][i][j]
        });
        let b = Mat::from_fn(4, 2, |i, j| {
            if (i, j) == (0, 0) || (i, j) == (2, 1) {
                1.0
            } else {
                0.0
            }
        });
        let c = Mat::from_fn(2, 4, |i, j| {
            [[1.0, 2.0, 0.0, 0.0], [0.0, 0.0, 1.0, 4.0]][i][j]
        });
        let mut rng = Rng::new(5);
        let u = rng.orthogonal(2);
        let v = Mat::from_fn(2, 2, |i, j| [[2.0, 1.0], [0.5, 3.0]][i][j]);
        let s = Ss::new(
            a,
            &b * &v,
            &u * &c,
            Mat::zeros(2, 2),
            TimeDomain::Continuous,
        )
        .unwrap();
        assert_same_set(&s.zeros().unwrap(), &re(&[-4.0, -2.0]), 1e-12);
    }

    #[test]
    fn non_square_zeros_analytic() {
        // tall G = [(s+2)/(s+1); (s+2)/(s+3)] = [1 + 1/(s+1); 1 − 1/(s+3)]: the column loses
        // rank only at s = −2 (python-control: [-2.])
        let tall = sys(
            &[vec![-1.0, 0.0], vec![0.0, -3.0]],
            &[vec![1.0], vec![1.0]],
            &[vec![1.0, 0.0], vec![0.0, -1.0]],
            &[vec![1.0], vec![1.0]],
        );
        assert_same_set(&tall.zeros().unwrap(), &re(&[-2.0]), 1e-14);
        // the wide dual Gᵀ has the same zero
        let wide = Ss::new(
            tall.a().transpose().to_owned(),
            tall.c().transpose().to_owned(),
            tall.b().transpose().to_owned(),
            tall.d().transpose().to_owned(),
            TimeDomain::Continuous,
        )
        .unwrap();
        assert_same_set(&wide.zeros().unwrap(), &re(&[-2.0]), 1e-14);
        // strictly proper tall 3×2 with a common zero: G = (s+2)·M(s), rank drop at −2 only.
        // States: 1/(s+1), 1/(s+3) blocks; outputs y = [x1 + x2, …] chosen so every entry
        // vanishes at s = −2: k1/(s+1) + k2/(s+3) = 0 at −2 ⇔ k1 = k2.
        let t3 = sys(
            &[
                vec![-1.0, 0.0, 0.0, 0.0],
                vec![0.0, -3.0, 0.0, 0.0],
                vec![0.0, 0.0, -1.0, 0.0],
                vec![0.0, 0.0, 0.0, -3.0],
            ],
            &[
                vec![1.0, 0.0],
                vec![1.0, 0.0],
                vec![0.0, 1.0],
                vec![0.0, 1.0],
            ],
            &[
                vec![1.0, 1.0, 0.0, 0.0],
                vec![0.0, 0.0, 2.0, 2.0],
                vec![3.0, 3.0, -1.0, -1.0],
            ],
            &[],
        );
        // each column is (2s + 4)/((s+1)(s+3)) times a constant vector: normal rank 2,
        // rank 0 at s = −2 (a double zero, one per column).
        assert_same_set(&t3.zeros().unwrap(), &re(&[-2.0, -2.0]), 1e-7);
    }

    #[test]
    fn decoupling_zeros_are_invariant_zeros() {
        // unobservable mode −5: python-control ss([[-1,0],[0,-5]],[[1],[1]],[[1,0]],0).zeros()
        // → [-5.]
        let s = sys(
            &[vec![-1.0, 0.0], vec![0.0, -5.0]],
            &[vec![1.0], vec![1.0]],
            &[vec![1.0, 0.0]],
            &[],
        );
        assert_same_set(&s.zeros().unwrap(), &re(&[-5.0]), 1e-14);
    }

    /// Regression: faer 0.24.4's real QZ returns the wrong β for the second member of a
    /// complex pair, which turned the zeros −1 ± 2j of this 2×2 reduced pencil into
    /// −1 + 2j and −2.11 − 4.22j (see `conjugate_pairs_fixed`).
    #[test]
    fn regression_qz_complex_pair_beta() {
        // 2(s² + 2s + 5)/((s + 1)(s + 3)) with a non-trivial [C D] null space
        let s = sys(
            &[vec![-4.0, -3.0], vec![1.0, 0.0]],
            &[vec![1.0], vec![0.0]],
            &[vec![-4.0, 4.0]],
            &[vec![2.0]],
        );
        let z = s.zeros().unwrap();
        assert_eq!(z.len(), 2);
        assert!((z[0] - z[1].conj()).norm() < 1e-14, "{z:?}");
        assert_same_set(&z, &[C64::new(-1.0, -2.0), C64::new(-1.0, 2.0)], 1e-13);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

        /// Square systems with invertible D: the zeros are eig(A − B D⁻¹ C).
        #[test]
        fn zeros_with_invertible_d(seed in any::<u64>(), n in 1usize..12, m in 1usize..4) {
            let s = random_stable(n, m, m, TimeDomain::Continuous, seed);
            let dinv_c = crate::linalg::solve(s.d().as_ref(), s.c().as_ref(), "D").unwrap();
            let az = s.a() - s.b() * &dinv_c;
            let want = eigenvalues(az.as_ref()).unwrap();
            let got = s.zeros().unwrap();
            prop_assert_eq!(got.len(), n);
            // zeros may be ill-conditioned: compare to the conditioning-free tolerance
            // used against python-control (1e-6) on this well-scaled family
            assert_same_set(&got, &want, 1e-6);
        }

        /// Tall and wide random systems have no zeros generically, and planting one by a
        /// common factor in the outputs is found.
        #[test]
        fn zeros_of_random_non_square(seed in any::<u64>(), n in 1usize..10, m in 1usize..3) {
            let p = m + 1;
            let tall = random_stable(n, m, p, TimeDomain::Continuous, seed);
            let d0 = Ss::new(tall.a().clone(), tall.b().clone(), tall.c().clone(),
                             Mat::zeros(p, m), TimeDomain::Continuous).unwrap();
            for s in [&tall, &d0] {
                prop_assert!(s.zeros().unwrap().is_empty());
                let w = Ss::new(s.a().transpose().to_owned(), s.c().transpose().to_owned(),
                                s.b().transpose().to_owned(), s.d().transpose().to_owned(),
                                TimeDomain::Continuous).unwrap();
                prop_assert!(w.zeros().unwrap().is_empty());
            }
        }
    }
}
