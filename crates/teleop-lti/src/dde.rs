//! Characteristic roots and stability of linear delay-differential loops.
//!
//! A [`DelaySs`] whose external inputs are held at zero is the autonomous delay loop
//!
//! ```text
//! x'(t) = A x(t) + B w(t),   z(t) = C x(t) + D w(t),   w_i(t) = z_i(t − τ_i),
//! ```
//!
//! (`A, B, C, D` the state, delay-input, delay-output and delay-feedthrough blocks of the inner
//! system). Its characteristic equation is `det(sI − A − B Δ(s) (I − D Δ(s))⁻¹ C) = 0`, equivalently
//! `det(sI − A) · det(I − M(s) Δ(s)) = 0` with `M(s) = C (sI − A)⁻¹ B + D` and
//! `Δ(s) = diag(e^{−sτ_i})` (Gahinet & Shampine, ACC 2004, eq. (2)).
//!
//! ## Retarded and neutral loops
//!
//! The delayed algebraic part `w_i(t) = C_i x(t − τ_i) + Σ_j D_ij w_j(t − τ_i)` is a difference
//! equation. When the directed graph of `D` (edge `i ← j` when `D_ij ≠ 0`) has no cycle — `D` is
//! permutation-similar to a strictly triangular matrix, so `D Δ(s)` is nilpotent for every `s` —
//! substituting the relation into itself terminates after at most `k` steps and the loop is the
//! *retarded* DDE ([`RetardedDde`])
//!
//! ```text
//! x'(t) = A₀ x(t) + Σ_j A_j x(t − h_j),
//! ```
//!
//! with one term per path `i = j₀ ← j₁ ← … ← j_m` of the graph: `h = τ_{j₀} + … + τ_{j_m}` and
//! `A_term = B_{:,j₀} D_{j₀j₁} ⋯ D_{j_{m−1}j_m} C_{j_m,:}` (terms of equal delay summed). A cycle in
//! the graph makes the loop *neutral*: its spectrum contains an essential part accumulating at
//! the roots of `det(I − D Δ(s)) = 0` (Hale & Verduyn Lunel, *Introduction to Functional
//! Differential Equations*, 1993, ch. 9), which [`RetardedDde::from_delay_ss`] reports as
//! [`LtiError::NeutralLoop`] with the spectral radii `ρ(D)` and `ρ(|D|)`: `ρ(D) ≥ 1` means the
//! difference operator is not stable at all, `ρ(|D|) < 1` that it is strongly stable (which this
//! module still does not handle). Channels with `τ_i = 0` are closed statically first.
//!
//! ## Spectral collocation of the infinitesimal generator
//!
//! The roots of a retarded DDE are the eigenvalues of its infinitesimal generator `𝒜φ = φ'` on
//! `C([−h_max, 0], ℝⁿ)` with domain `φ'(0) = A₀ φ(0) + Σ A_j φ(−h_j)` (D. Breda, S. Maset,
//! R. Vermiglio, *Pseudospectral differencing methods for characteristic roots of delay
//! differential equations*, SIAM J. Sci. Comput. 27(2), 2005, §2). Discretising `φ` by its values
//! on the `N + 1` Chebyshev extremal points `θ_i = h_max (cos(iπ/N) − 1)/2` gives the matrix
//! `𝒜_N` of order `n(N + 1)` (ibid. §3): block row 0 is the domain condition
//! `A₀ e_0ᵀ + Σ_j A_j ℓ(−h_j)ᵀ` (Lagrange basis values by the barycentric formula), block rows
//! `1…N` are `(2/h_max) D_N ⊗ I_n` with `D_N` the Chebyshev differentiation matrix (Trefethen,
//! *Spectral Methods in MATLAB*, 2000, ch. 6, with the differences `x_i − x_j` evaluated by the
//! trigonometric identity of Baltensperger & Trummer 2003). Its rightmost eigenvalues converge to
//! the rightmost characteristic roots with spectral (faster than any power of `1/N`) accuracy
//! (Breda, Maset, Vermiglio 2005, §4; theorem and equation numbers not re-checked here).
//!
//! Each collocation eigenvalue is then refined on the exact characteristic matrix
//! `Δ(s) = sI − A₀ − Σ A_j e^{−s h_j}` by nonlinear inverse iteration (A. Ruhe, *Algorithms for
//! the nonlinear eigenvalue problem*, SIAM J. Numer. Anal. 10, 1973, nonlinear inverse iteration:
//! `x = Δ(s)⁻¹ Δ'(s) v`,
//! `s ← s − uᴴv / uᴴx`), which is Newton's method on `det Δ(s) = 0`, quadratically convergent at
//! simple roots. The order `N` is raised until the collocation values of the reported roots agree
//! with their refined values to `collocation_tol` (the discretisation error is then measured, not
//! assumed); see [`SpectrumOptions`] and the fields of [`DdeSpectrum`].

use crate::delay::DelaySs;
use crate::error::{LtiError, Result};
use crate::linalg::{eigenvalues, solve};
use crate::ss::Ss;
use faer::Mat;
use num_complex::Complex64 as C64;

/// One delayed term `A_j x(t − h_j)` of a retarded DDE.
#[derive(Debug, Clone)]
pub struct DelayTerm {
    /// The delay `h_j > 0` (s).
    pub delay: f64,
    /// The coefficient matrix `A_j` (`n × n`).
    pub a: Mat<f64>,
}

/// A linear retarded delay-differential equation `x'(t) = A₀ x(t) + Σ_j A_j x(t − h_j)`
/// (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct RetardedDde {
    a0: Mat<f64>,
    terms: Vec<DelayTerm>,
}

/// The four blocks of an autonomous delay loop: `x' = A x + B w`, `z = C x + D w`.
#[derive(Debug, Clone)]
pub(crate) struct LoopBlocks {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
}

impl LoopBlocks {
    /// The blocks of `sys` with its external inputs and outputs dropped.
    pub fn of(sys: &DelaySs) -> Self {
        let inner = sys.inner();
        let (n, m, p, k) = (sys.nstates(), sys.ninputs(), sys.noutputs(), sys.ndelays());
        LoopBlocks {
            a: inner.a().clone(),
            b: Mat::from_fn(n, k, |i, j| inner.b()[(i, m + j)]),
            c: Mat::from_fn(k, n, |i, j| inner.c()[(p + i, j)]),
            d: Mat::from_fn(k, k, |i, j| inner.d()[(p + i, m + j)]),
        }
    }

    /// Close the channels with `zero[i]` statically (`w_i = z_i`), returning the blocks of the
    /// remaining channels and their indices.
    pub fn close_zero(&self, zero: &[bool]) -> Result<(LoopBlocks, Vec<usize>)> {
        let k = self.d.nrows();
        let n = self.a.nrows();
        let z: Vec<usize> = (0..k).filter(|&i| zero[i]).collect();
        let p: Vec<usize> = (0..k).filter(|&i| !zero[i]).collect();
        if z.is_empty() {
            return Ok((self.clone(), p));
        }
        let nz = z.len();
        // K = (I − D_ZZ)⁻¹ [C_Z, D_ZP]: w_Z = K [x; w_P].
        let i_dzz = Mat::from_fn(nz, nz, |i, j| {
            f64::from(u8::from(i == j)) - self.d[(z[i], z[j])]
        });
        let rhs = Mat::from_fn(nz, n + p.len(), |i, j| {
            if j < n {
                self.c[(z[i], j)]
            } else {
                self.d[(z[i], p[j - n])]
            }
        });
        let kk =
            solve(i_dzz.as_ref(), rhs.as_ref(), "I - D (zero-delay channels)").map_err(|_| {
                LtiError::AlgebraicLoop {
                    signals: "zero-delay channels of the delay loop".into(),
                }
            })?;
        // x' = A x + B_Z w_Z + B_P w_P,  z_P = C_P x + D_PZ w_Z + D_PP w_P.
        let bz_k = |row: &Mat<f64>, r: usize, col: usize| -> f64 {
            (0..nz).map(|q| row[(r, z[q])] * kk[(q, col)]).sum()
        };
        let a = Mat::from_fn(n, n, |i, j| self.a[(i, j)] + bz_k(&self.b, i, j));
        let b = Mat::from_fn(n, p.len(), |i, j| {
            self.b[(i, p[j])] + bz_k(&self.b, i, n + j)
        });
        let c = Mat::from_fn(p.len(), n, |i, j| {
            self.c[(p[i], j)] + bz_k(&self.d, p[i], j)
        });
        let d = Mat::from_fn(p.len(), p.len(), |i, j| {
            self.d[(p[i], p[j])] + bz_k(&self.d, p[i], n + j)
        });
        Ok((LoopBlocks { a, b, c, d }, p))
    }
}

/// Spectral radius of a real square matrix (0 for an empty one).
pub(crate) fn spectral_radius(a: &Mat<f64>) -> Result<f64> {
    Ok(eigenvalues(a.as_ref())?
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max))
}

/// Entries of `d` treated as structurally zero: `|d_ij| ≤ 10⁻¹³ max(1, max|d|)`.
fn structural_tol(d: &Mat<f64>) -> f64 {
    let mut mx: f64 = 1.0;
    for j in 0..d.ncols() {
        for i in 0..d.nrows() {
            mx = mx.max(d[(i, j)].abs());
        }
    }
    1e-13 * mx
}

/// A topological order of the graph of `d` (`i` after every `j` with `d_ij ≠ 0`), or `None`
/// when the graph has a cycle.
fn topological_order(d: &Mat<f64>) -> Option<Vec<usize>> {
    let k = d.nrows();
    let tol = structural_tol(d);
    let mut indeg: Vec<usize> = (0..k)
        .map(|i| (0..k).filter(|&j| d[(i, j)].abs() > tol).count())
        .collect();
    let mut order = Vec::with_capacity(k);
    let mut done = vec![false; k];
    while order.len() < k {
        let next = (0..k).find(|&i| !done[i] && indeg[i] == 0)?;
        done[next] = true;
        order.push(next);
        for (i, deg) in indeg.iter_mut().enumerate() {
            if !done[i] && d[(i, next)].abs() > tol {
                *deg -= 1;
            }
        }
    }
    Some(order)
}

/// Add `a` to the term of delay `h` (delays equal to `10⁻¹²` relative are merged).
fn add_term(terms: &mut Vec<DelayTerm>, h: f64, a: Mat<f64>) {
    for t in terms.iter_mut() {
        if (t.delay - h).abs() <= 1e-12 * h.max(t.delay) {
            t.a += &a;
            return;
        }
    }
    terms.push(DelayTerm { delay: h, a });
}

impl RetardedDde {
    /// The DDE `x' = A₀ x + Σ A_j x(t − h_j)` from its matrices. Errors: [`LtiError::Dimension`]
    /// for non-square or mismatched matrices, [`LtiError::InvalidDelay`] for a delay that is not
    /// positive and finite, [`LtiError::NonFinite`] for non-finite entries.
    pub fn new(a0: Mat<f64>, terms: Vec<DelayTerm>) -> Result<Self> {
        let n = a0.nrows();
        let check = |m: &Mat<f64>, what: &str| -> Result<()> {
            if m.nrows() != n || m.ncols() != n {
                return Err(LtiError::Dimension {
                    what: format!("{what} (must be {n} x {n})"),
                    expected: n,
                    got: if m.nrows() != n { m.nrows() } else { m.ncols() },
                });
            }
            for j in 0..n {
                for i in 0..n {
                    if !m[(i, j)].is_finite() {
                        return Err(LtiError::NonFinite { what: what.into() });
                    }
                }
            }
            Ok(())
        };
        check(&a0, "A0")?;
        let mut merged: Vec<DelayTerm> = Vec::with_capacity(terms.len());
        for (j, t) in terms.into_iter().enumerate() {
            check(&t.a, &format!("A_{}", j + 1))?;
            if !(t.delay.is_finite() && t.delay > 0.0) {
                return Err(LtiError::InvalidDelay(t.delay));
            }
            add_term(&mut merged, t.delay, t.a);
        }
        merged.sort_by(|x, y| x.delay.total_cmp(&y.delay));
        Ok(RetardedDde { a0, terms: merged })
    }

    /// The autonomous loop of `sys` (external inputs at zero, outputs ignored) as a retarded
    /// DDE: zero delays closed statically, then the delayed algebraic loop expanded along the
    /// paths of the graph of `D` (see the [module docs](self)).
    ///
    /// Errors: [`LtiError::WrongDomain`] for a sampled system; [`LtiError::AlgebraicLoop`] when
    /// the zero-delay channels close a singular algebraic loop; [`LtiError::NeutralLoop`] when
    /// the delayed feedthrough `D` has a cycle (a neutral loop).
    pub fn from_delay_ss(sys: &DelaySs) -> Result<Self> {
        Self::from_scaled_delays(sys, sys.delays())
    }

    /// Like [`Self::from_delay_ss`] with the delays of `sys` replaced by `delays`.
    pub(crate) fn from_scaled_delays(sys: &DelaySs, delays: &[f64]) -> Result<Self> {
        if !sys.domain().is_continuous() {
            return Err(LtiError::WrongDomain {
                operation: "characteristic roots of a delay loop".into(),
                expected: "continuous".into(),
                got: sys.domain(),
            });
        }
        Self::from_blocks(&LoopBlocks::of(sys), delays)
    }

    /// The retarded DDE of the loop blocks with channel delays `delays`.
    pub(crate) fn from_blocks(blocks: &LoopBlocks, delays: &[f64]) -> Result<Self> {
        let zero: Vec<bool> = delays.iter().map(|&t| t == 0.0).collect();
        let (bl, kept) = blocks.close_zero(&zero)?;
        let h: Vec<f64> = kept.iter().map(|&i| delays[i]).collect();
        let k = h.len();
        let n = bl.a.nrows();
        let Some(order) = topological_order(&bl.d) else {
            return Err(LtiError::NeutralLoop {
                rho: spectral_radius(&bl.d)?,
                rho_abs: spectral_radius(&Mat::from_fn(k, k, |i, j| bl.d[(i, j)].abs()))?,
            });
        };
        let tol = structural_tol(&bl.d);
        // expansion[i]: w_i(t) = Σ r x(t − delay) over (delay, r).
        let mut expansion: Vec<Vec<(f64, Vec<f64>)>> = vec![Vec::new(); k];
        for &i in &order {
            let mut e = vec![(h[i], (0..n).map(|c| bl.c[(i, c)]).collect::<Vec<f64>>())];
            for (j, ej) in expansion.iter().enumerate() {
                let dij = bl.d[(i, j)];
                if dij.abs() > tol {
                    for (dl, r) in ej {
                        e.push((h[i] + dl, r.iter().map(|v| dij * v).collect()));
                    }
                }
            }
            expansion[i] = e;
        }
        let mut terms = Vec::new();
        for (i, e) in expansion.iter().enumerate() {
            for (dl, r) in e {
                let a = Mat::from_fn(n, n, |p, q| bl.b[(p, i)] * r[q]);
                add_term(&mut terms, *dl, a);
            }
        }
        Self::new(bl.a, terms)
    }

    /// Number of states `n`.
    pub fn nstates(&self) -> usize {
        self.a0.nrows()
    }

    /// The undelayed matrix `A₀`.
    pub fn a0(&self) -> &Mat<f64> {
        &self.a0
    }

    /// The delayed terms, sorted by delay.
    pub fn terms(&self) -> &[DelayTerm] {
        &self.terms
    }

    /// The largest delay `h_max` (0 when there is no delayed term).
    pub fn max_delay(&self) -> f64 {
        self.terms.last().map_or(0.0, |t| t.delay)
    }

    /// The same DDE with every delay multiplied by `scale > 0`.
    pub fn scaled(&self, scale: f64) -> RetardedDde {
        RetardedDde {
            a0: self.a0.clone(),
            terms: self
                .terms
                .iter()
                .map(|t| DelayTerm {
                    delay: t.delay * scale,
                    a: t.a.clone(),
                })
                .collect(),
        }
    }

    /// The delay-free matrix `A₀ + Σ A_j` (all delays set to zero).
    pub fn delay_free(&self) -> Mat<f64> {
        let mut a = self.a0.clone();
        for t in &self.terms {
            a += &t.a;
        }
        a
    }

    /// The characteristic matrix `Δ(s) = sI − A₀ − Σ A_j e^{−s h_j}` and its derivative
    /// `Δ'(s) = I + Σ h_j A_j e^{−s h_j}`.
    pub fn char_matrix(&self, s: C64) -> (Mat<C64>, Mat<C64>) {
        let n = self.nstates();
        let mut m = Mat::from_fn(n, n, |i, j| {
            C64::new(-self.a0[(i, j)], 0.0) + if i == j { s } else { C64::new(0.0, 0.0) }
        });
        let mut dm = Mat::from_fn(n, n, |i, j| C64::new(f64::from(u8::from(i == j)), 0.0));
        for t in &self.terms {
            let e = (-s * t.delay).exp();
            for j in 0..n {
                for i in 0..n {
                    m[(i, j)] -= e * t.a[(i, j)];
                    dm[(i, j)] += e * (t.delay * t.a[(i, j)]);
                }
            }
        }
        (m, dm)
    }

    /// Upper bound on the modulus of every characteristic root with `Re s ≥ γ`:
    /// `|s| ≤ ‖A₀‖_F + Σ ‖A_j‖_F e^{−γ h_j}` (from `s v = (A₀ + Σ A_j e^{−s h_j}) v`).
    pub fn root_bound(&self, gamma: f64) -> f64 {
        let f = |m: &Mat<f64>| m.norm_l2();
        f(&self.a0)
            + self
                .terms
                .iter()
                .map(|t| f(&t.a) * (-gamma * t.delay).exp())
                .sum::<f64>()
    }

    /// The collocation matrix `𝒜_N` of order `n(N + 1)` (Breda, Maset, Vermiglio 2005, §3; see
    /// the [module docs](self)). For a DDE without delays this is `A₀` whatever `N`.
    pub fn collocation_matrix(&self, order: usize) -> Mat<f64> {
        let n = self.nstates();
        let hmax = self.max_delay();
        if self.terms.is_empty() || order == 0 {
            return self.delay_free();
        }
        let nn = order;
        let x = cheb_points(nn);
        let dmat = cheb_diff(nn);
        let size = n * (nn + 1);
        let mut m = Mat::zeros(size, size);
        for j in 0..n {
            for i in 0..n {
                m[(i, j)] = self.a0[(i, j)];
            }
        }
        for t in &self.terms {
            let xt = 1.0 - 2.0 * t.delay / hmax;
            let l = lagrange_values(&x, xt);
            for (kc, &lk) in l.iter().enumerate() {
                if lk == 0.0 {
                    continue;
                }
                for j in 0..n {
                    for i in 0..n {
                        m[(i, kc * n + j)] += lk * t.a[(i, j)];
                    }
                }
            }
        }
        let scale = 2.0 / hmax;
        for r in 1..=nn {
            for kc in 0..=nn {
                let v = scale * dmat[(r, kc)];
                for i in 0..n {
                    m[(r * n + i, kc * n + i)] = v;
                }
            }
        }
        m
    }

    /// Refine an approximate characteristic root `s0` by nonlinear inverse iteration (Ruhe 1973;
    /// Newton on `det Δ(s) = 0`). Returns the refined root with its normwise backward error
    /// `‖Δ(s)v‖ / ((|s| + ‖A₀‖_F + Σ ‖A_j‖_F |e^{−s h_j}|) ‖v‖)` and the size of the last Newton
    /// step.
    pub fn refine_root(&self, s0: C64) -> Result<CharRoot> {
        let n = self.nstates();
        let mut s = s0;
        let u: Vec<C64> = (0..n)
            .map(|i| C64::new(1.0 + 0.37 * i as f64, 0.11 * i as f64))
            .collect();
        let (m0, _) = self.char_matrix(s);
        let rhs = Mat::from_fn(n, 1, |i, _| u[i]);
        let mut v = match crate::linalg::solve_complex(m0.as_ref(), rhs.as_ref(), "Delta(s)") {
            Ok(v) => v,
            Err(_) => rhs.clone(),
        };
        normalise(&mut v);
        let mut step = f64::INFINITY;
        for _ in 0..60 {
            let (m, dm) = self.char_matrix(s);
            let dv = &dm * &v;
            let x = match crate::linalg::solve_complex(m.as_ref(), dv.as_ref(), "Delta(s)") {
                Ok(x) => x,
                Err(_) => {
                    step = 0.0; // s is a root to working precision
                    break;
                }
            };
            let (mut num, mut den) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0));
            for i in 0..n {
                num += u[i].conj() * v[(i, 0)];
                den += u[i].conj() * x[(i, 0)];
            }
            if den.norm() == 0.0 || !den.is_finite() {
                step = 0.0;
                break;
            }
            let delta = num / den;
            s -= delta;
            v = x;
            normalise(&mut v);
            step = delta.norm();
            if !s.is_finite() {
                return Err(LtiError::NoConvergence {
                    routine: "nonlinear inverse iteration on the characteristic matrix".into(),
                    reason: format!("diverged from {s0}"),
                });
            }
            if step <= 4.0 * f64::EPSILON * s.norm().max(1.0) {
                break;
            }
        }
        let (m, _) = self.char_matrix(s);
        let r = &m * &v;
        let scale = s.norm()
            + self.a0.norm_l2()
            + self
                .terms
                .iter()
                .map(|t| t.a.norm_l2() * (-s.re * t.delay).exp())
                .sum::<f64>();
        let residual = r.norm_l2() / (scale.max(f64::MIN_POSITIVE) * v.norm_l2());
        Ok(CharRoot {
            s,
            collocation: s0,
            residual,
            newton_step: step,
        })
    }

    /// The rightmost characteristic roots, with a stability verdict (see [`SpectrumOptions`],
    /// [`DdeSpectrum`]).
    ///
    /// The order starts at `options.min_order` and grows by half (capped by
    /// `options.max_size`) until the collocation values of the reported roots agree with their
    /// refined values to `options.collocation_tol`. [`DdeSpectrum::complete`] then says whether
    /// the final order also resolves every root the bound [`Self::root_bound`] allows in the
    /// closed right half-plane (for stiff loops it often does not; the rightmost roots are still
    /// converged, which is what the flag `converged` certifies).
    pub fn spectrum(&self, options: &SpectrumOptions) -> Result<DdeSpectrum> {
        let n = self.nstates();
        let hmax = self.max_delay();
        let rhp_bound = self.root_bound(0.0);
        if n == 0 {
            return Ok(DdeSpectrum::assemble(
                vec![],
                0,
                true,
                0.0,
                rhp_bound,
                f64::INFINITY,
                options,
            ));
        }
        if self.terms.is_empty() {
            let ev = eigenvalues(self.a0.as_ref())?;
            let roots = ev
                .into_iter()
                .map(|s| CharRoot {
                    s,
                    collocation: s,
                    residual: 0.0,
                    newton_step: 0.0,
                })
                .collect();
            return Ok(DdeSpectrum::assemble(
                roots,
                0,
                true,
                0.0,
                rhp_bound,
                f64::INFINITY,
                options,
            ));
        }
        let cap = (options.max_size / n).saturating_sub(1).max(4);
        let mut order = options.min_order.max(4).min(cap);
        loop {
            let ev = eigenvalues(self.collocation_matrix(order).as_ref())?;
            let (roots, err) = self.refine_rightmost(&ev, options)?;
            let converged = err <= options.collocation_tol;
            if converged || order >= cap {
                let resolved = resolved_radius(order, hmax);
                return Ok(DdeSpectrum::assemble(
                    roots, order, converged, err, rhp_bound, resolved, options,
                ));
            }
            order = (order + order / 2 + 2).min(cap);
        }
    }

    /// Refine the rightmost collocation eigenvalues; returns the roots (conjugates added) and
    /// the largest relative collocation error among them.
    fn refine_rightmost(
        &self,
        ev: &[C64],
        options: &SpectrumOptions,
    ) -> Result<(Vec<CharRoot>, f64)> {
        // One of each conjugate pair (and every real eigenvalue, even with a rounding-level
        // imaginary part); duplicates that refine to the same root are dropped below.
        let mut cand: Vec<C64> = ev
            .iter()
            .copied()
            .filter(|e| e.im >= -1e-12 * e.norm().max(1.0))
            .collect();
        cand.sort_by(|a, b| b.re.total_cmp(&a.re));
        let mut roots: Vec<CharRoot> = Vec::new();
        let mut err: f64 = 0.0;
        let mut count = 0;
        for s0 in cand {
            if count >= options.max_roots {
                break;
            }
            let mut r = self.refine_root(s0)?;
            let scale = r.s.norm().max(1.0);
            if r.s.im.abs() <= 1e-12 * scale {
                r.s.im = 0.0;
            }
            let e = (r.s - s0).norm() / scale;
            // A refined root already found from another collocation value: either a multiple
            // root (both collocation values close to it) or Newton jumped (not converged).
            let dup = roots.iter().any(|q| (q.s - r.s).norm() <= 1e-8 * scale);
            err = err.max(e);
            if dup {
                continue;
            }
            count += 1;
            if r.s.im < 0.0 {
                r.s = r.s.conj();
            }
            if r.s.im != 0.0 {
                let mut c = r;
                c.s = c.s.conj();
                c.collocation = c.collocation.conj();
                roots.push(r);
                roots.push(c);
                count += 1;
            } else {
                roots.push(r);
            }
        }
        roots.sort_by(|a, b| b.s.re.total_cmp(&a.s.re).then(b.s.im.total_cmp(&a.s.im)));
        roots.truncate(options.max_roots.max(1));
        Ok((roots, err))
    }
}

fn normalise(v: &mut Mat<C64>) {
    let nrm = v.norm_l2();
    if nrm > 0.0 && nrm.is_finite() {
        for i in 0..v.nrows() {
            v[(i, 0)] /= nrm;
        }
    }
}

/// Chebyshev extremal points `x_i = cos(iπ/N)`, `i = 0…N` (`x_0 = 1`).
fn cheb_points(n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| (std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect()
}

/// The Chebyshev differentiation matrix on `x_i = cos(iπ/N)` (Trefethen 2000, `cheb.m`), with
/// `x_i − x_j = −2 sin((i+j)π/2N) sin((i−j)π/2N)` and the diagonal by the negative-sum trick.
fn cheb_diff(n: usize) -> Mat<f64> {
    let c = |i: usize| -> f64 {
        let s = if i.is_multiple_of(2) { 1.0 } else { -1.0 };
        if i == 0 || i == n {
            2.0 * s
        } else {
            s
        }
    };
    let h = std::f64::consts::PI / (2.0 * n as f64);
    let mut d = Mat::zeros(n + 1, n + 1);
    for i in 0..=n {
        let mut sum = 0.0;
        for j in 0..=n {
            if i != j {
                let dx =
                    -2.0 * (((i + j) as f64) * h).sin() * (((i as f64) - (j as f64)) * h).sin();
                let v = c(i) / c(j) / dx;
                d[(i, j)] = v;
                sum += v;
            }
        }
        d[(i, i)] = -sum;
    }
    d
}

/// Values at `x` of the Lagrange basis on the nodes `nodes` (Chebyshev extremal points),
/// by the second barycentric formula with weights `(−1)^k`, halved at the ends.
fn lagrange_values(nodes: &[f64], x: f64) -> Vec<f64> {
    let nn = nodes.len() - 1;
    if let Some(k) = nodes.iter().position(|&xk| (x - xk).abs() <= 1e-15) {
        let mut l = vec![0.0; nn + 1];
        l[k] = 1.0;
        return l;
    }
    let w: Vec<f64> = (0..=nn)
        .map(|k| {
            let s = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            if k == 0 || k == nn {
                0.5 * s
            } else {
                s
            }
        })
        .collect();
    let terms: Vec<f64> = (0..=nn).map(|k| w[k] / (x - nodes[k])).collect();
    let total: f64 = terms.iter().sum();
    terms.into_iter().map(|t| t / total).collect()
}

/// The modulus `|s|` up to which order `N` resolves `e^{sθ}` on `[−h_max, 0]` to `10⁻⁸`: the
/// Chebyshev interpolation error of `e^{ρx}` on `[−1, 1]`, `ρ = |s| h_max / 2`, is about
/// `(e ρ / 2(N+1))^{N+1}` (the coefficients decay as `I_k(ρ) ≈ (ρ/2)^k / k!`).
fn resolved_radius(n: usize, hmax: f64) -> f64 {
    let np1 = (n + 1) as f64;
    let rho = 2.0 * np1 / std::f64::consts::E * 10f64.powf(-8.0 / np1);
    2.0 * rho / hmax
}

/// Options of [`RetardedDde::spectrum`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct SpectrumOptions {
    /// Number of rightmost roots reported (conjugates counted separately). Default 12.
    pub max_roots: usize,
    /// Smallest collocation order `N`. Default 16.
    pub min_order: usize,
    /// Largest collocation matrix order `n(N + 1)` (caps `N`). Default 720.
    pub max_size: usize,
    /// Accepted relative discretisation error `|s_N − s| / max(1, |s|)` of the reported roots
    /// (`s_N` the collocation eigenvalue, `s` the refined root). Default `10⁻⁶`.
    pub collocation_tol: f64,
    /// A root is on the imaginary axis (a neutral mode) when `|Re s| ≤ axis_tol · max(1, |s|)`.
    /// Default `10⁻⁸`.
    pub axis_tol: f64,
}

impl Default for SpectrumOptions {
    fn default() -> Self {
        SpectrumOptions {
            max_roots: 12,
            min_order: 16,
            max_size: 720,
            collocation_tol: 1e-6,
            axis_tol: 1e-8,
        }
    }
}

/// A refined characteristic root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CharRoot {
    /// The root `s` (1/s).
    pub s: C64,
    /// The collocation eigenvalue it was refined from.
    pub collocation: C64,
    /// Normwise backward error `‖Δ(s)v‖ / ((|s| + ‖A₀‖_F + Σ ‖A_j‖_F |e^{−s h_j}|) ‖v‖)` of the
    /// refined root and its null vector `v` (a relative perturbation of the coefficients of
    /// this size makes `s` an exact root).
    pub residual: f64,
    /// Modulus of the last Newton step (an estimate of the error before that step; the error
    /// after it is of the order of its square at a simple root).
    pub newton_step: f64,
}

/// Stability verdict of a delay loop from its rightmost characteristic roots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stability {
    /// Every root has `Re s < 0` (beyond the axis tolerance): exponentially stable.
    Stable,
    /// Some root has `Re s > 0`.
    Unstable,
    /// No root to the right of the imaginary axis, some on it (within tolerance): neutral modes
    /// (e.g. the exact zero eigenvalue of a conserved quantity, docs/seed-notes.md), neither
    /// asymptotically stable nor growing exponentially.
    Marginal,
}

/// Rightmost characteristic roots of a delay loop, with how far they can be trusted.
#[derive(Debug, Clone)]
pub struct DdeSpectrum {
    /// The rightmost roots, sorted by decreasing real part.
    pub roots: Vec<CharRoot>,
    /// The verdict.
    pub verdict: Stability,
    /// The roots on the imaginary axis (within `axis_tol`): the neutral modes.
    pub neutral_modes: Vec<C64>,
    /// The collocation order `N` used (0 for a delay-free loop, solved exactly).
    pub order: usize,
    /// Whether the reported roots met `collocation_tol` at that order.
    pub converged: bool,
    /// The largest relative collocation error `|s_N − s| / max(1, |s|)` among the reported roots.
    pub collocation_error: f64,
    /// Every root with `Re s ≥ 0` has `|s| ≤ rhp_bound` ([`RetardedDde::root_bound`]).
    pub rhp_bound: f64,
    /// The modulus up to which order `N` resolves the eigenfunctions `e^{sθ}` to `10⁻⁸`; when it
    /// is at least `rhp_bound`, no root in the right half-plane can have been missed.
    pub resolved_radius: f64,
}

impl DdeSpectrum {
    fn assemble(
        roots: Vec<CharRoot>,
        order: usize,
        converged: bool,
        collocation_error: f64,
        rhp_bound: f64,
        resolved_radius: f64,
        options: &SpectrumOptions,
    ) -> Self {
        let mut roots = roots;
        roots.sort_by(|a, b| b.s.re.total_cmp(&a.s.re).then(b.s.im.total_cmp(&a.s.im)));
        let on_axis = |s: C64| s.re.abs() <= options.axis_tol * s.norm().max(1.0);
        let neutral_modes: Vec<C64> = roots.iter().map(|r| r.s).filter(|&s| on_axis(s)).collect();
        let verdict = if roots.iter().any(|r| r.s.re > 0.0 && !on_axis(r.s)) {
            Stability::Unstable
        } else if neutral_modes.is_empty() {
            Stability::Stable
        } else {
            Stability::Marginal
        };
        DdeSpectrum {
            roots,
            verdict,
            neutral_modes,
            order,
            converged,
            collocation_error,
            rhp_bound,
            resolved_radius,
        }
    }

    /// The rightmost root (`None` for a system without states).
    pub fn rightmost(&self) -> Option<&CharRoot> {
        self.roots.first()
    }

    /// Whether the region `|s| ≤ rhp_bound` is resolved, so that the verdict cannot have missed
    /// a root in the closed right half-plane.
    pub fn complete(&self) -> bool {
        self.converged && self.resolved_radius >= self.rhp_bound
    }
}

impl DelaySs {
    /// Rightmost characteristic roots and stability of the autonomous loop of a continuous
    /// delay system (external inputs at zero): [`RetardedDde::from_delay_ss`] then
    /// [`RetardedDde::spectrum`].
    pub fn loop_spectrum(&self, options: &SpectrumOptions) -> Result<DdeSpectrum> {
        RetardedDde::from_delay_ss(self)?.spectrum(options)
    }

    /// The delay-free closure of the loop (all delays set to zero) as a state space with no
    /// inputs or outputs; its poles are the characteristic roots at `τ = 0`.
    pub fn delay_free_loop(&self) -> Result<Ss> {
        let zeros = vec![0.0; self.ndelays()];
        let dde = RetardedDde::from_blocks(&LoopBlocks::of(self), &zeros)?;
        let n = dde.nstates();
        Ss::new(
            dde.a0.clone(),
            Mat::zeros(n, 0),
            Mat::zeros(0, n),
            Mat::zeros(0, 0),
            self.domain(),
        )
    }
}
