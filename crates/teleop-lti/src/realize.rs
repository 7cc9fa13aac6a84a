//! Realisation: transfer function ↔ state space, and minimal realisation.
//!
//! * [`Tf::to_ss`] — controllable canonical (companion) form of a proper transfer function,
//!   diagonally equilibrated by powers of two (exact in floating point).
//! * [`Ss::minreal`] — removes the uncontrollable and then the unobservable states with the
//!   orthogonal *controllability staircase* of Varga (1981) / Van Dooren (1981), the algorithm
//!   of SLICOT `TB01PD` (used by python-control's `minreal`); rank decisions by SVD with a
//!   tolerance relative to the norm of the data.
//! * [`Ss::to_tf`] — SISO transfer function in pole–zero–gain form from the controllable
//!   Hessenberg form of a minimal realisation (Varga & Sima 1981; Misra & Patel 1989), so that
//!   every step is an orthogonal transformation or an eigenvalue problem and the result has no
//!   cancelling pole–zero pairs.
//! * [`Ss::to_tf_matrix`], [`Ss::from_tf_matrix`] — the MIMO versions.
//! * [`Tf::minreal`] — cancellation of (nearly) common roots of numerator and denominator.
//!
//! References:
//! - A. Varga, "Numerically stable algorithm for standard controllability form determination",
//!   Electronics Letters 17(2), 1981, pp. 74–75.
//! - P. Van Dooren, "The generalized eigenstructure problem in linear system theory",
//!   IEEE Trans. Autom. Control 26(1), 1981, pp. 111–129 (staircase form, §III).
//! - A. Varga, V. Sima, "Numerically stable algorithm for transfer function matrix evaluation",
//!   Int. J. Control 33(6), 1981, pp. 1123–1133.
//! - P. Misra, R. V. Patel, "Computation of transfer function matrices of linear multivariable
//!   systems", Automatica 23(5), 1987, pp. 635–640.

use crate::error::{LtiError, Result};
use crate::linalg;
use crate::poly::Poly;
use crate::ss::Ss;
use crate::tf::Tf;
use faer::{Mat, MatRef};
use num_complex::Complex64 as C64;

/// Default relative tolerance of [`Tf::minreal`] when `tol = 0`: √ε ≈ 1.5e-8, the default of
/// MATLAB's `minreal` (a root of multiplicity k is only known to about ε^{1/k}).
pub const DEFAULT_TF_MINREAL_TOL: f64 = 1.490_116_119_384_765_6e-8;

/// Default relative tolerance of the state-space [`Ss::minreal`] and [`Ss::to_tf`] for `n`
/// states: `max(n², 1000)·ε`, SLICOT `TB01PD`'s default `n²ε` floored at `1000ε`.
///
/// Only modes that are uncontrollable or unobservable to round-off are removed: cancellations
/// made by interconnecting systems leave blocks of about `1e-16`–`1e-14` relative to `‖A‖`,
/// while a genuine slow mode of a stiff system (poles from 1e-3 to 1e5) can be coupled at
/// `1e-8` relative — so MATLAB's √ε default would remove real dynamics.
pub fn default_minreal_tol(n: usize) -> f64 {
    ((n * n) as f64).max(1000.0) * f64::EPSILON
}

/// The controllability staircase form of `(A, B, C)` (Van Dooren 1981, eq. 3.3; Varga 1981).
///
/// With the orthogonal `Z`, `Ã = Zᵀ A Z`, `B̃ = Zᵀ B`, `C̃ = C Z`:
///
/// ```text
///        ⎡ A₁₁ A₁₂ … A₁ₖ  *  ⎤        ⎡ B₁ ⎤
///        ⎢ A₂₁ A₂₂ … A₂ₖ  *  ⎥        ⎢ 0  ⎥
///   Ã =  ⎢  0  A₃₂ … A₃ₖ  *  ⎥,  B̃ =  ⎢ ⋮  ⎥
///        ⎢  ⋮       ⋱  ⋮   ⋮  ⎥        ⎢    ⎥
///        ⎣  0   0  …  0   Aᵤ ⎦        ⎣ 0  ⎦
/// ```
///
/// where `B₁` (ρ₁ × m) and each subdiagonal block `Aᵢ₊₁,ᵢ` (ρᵢ₊₁ × ρᵢ) have full row rank and the
/// trailing `Aᵤ` block is the uncontrollable part. The controllable subspace has dimension
/// `ncont = Σ ρᵢ`. For a single input every ρᵢ = 1 and the controllable part is upper Hessenberg
/// with `B̃ = β e₁`.
#[derive(Debug, Clone)]
pub struct Staircase {
    /// `Zᵀ A Z`.
    pub a: Mat<f64>,
    /// `Zᵀ B`.
    pub b: Mat<f64>,
    /// `C Z`.
    pub c: Mat<f64>,
    /// The orthogonal transformation (old coordinates = Z · new coordinates).
    pub z: Mat<f64>,
    /// Dimension of the controllable subspace (the leading states).
    pub ncont: usize,
    /// The block sizes ρ₁, ρ₂, … of the staircase.
    pub blocks: Vec<usize>,
}

fn svd_error(e: impl std::fmt::Debug) -> LtiError {
    LtiError::NoConvergence {
        routine: "SVD".into(),
        reason: format!("{e:?}"),
    }
}

/// Apply the orthogonal `u` (k × k) to the trailing `k` states starting at `r0`:
/// rows of A and B from the left by `uᵀ`, columns of A, C and Z from the right by `u`.
fn apply_trailing(st: &mut Staircase, r0: usize, u: MatRef<'_, f64>) {
    let k = u.nrows();
    let rows = u.transpose() * st.a.as_ref().subrows(r0, k);
    st.a.as_mut().subrows_mut(r0, k).copy_from(&rows);
    let cols = st.a.as_ref().subcols(r0, k) * u;
    st.a.as_mut().subcols_mut(r0, k).copy_from(&cols);
    let rows = u.transpose() * st.b.as_ref().subrows(r0, k);
    st.b.as_mut().subrows_mut(r0, k).copy_from(&rows);
    let cols = st.c.as_ref().subcols(r0, k) * u;
    st.c.as_mut().subcols_mut(r0, k).copy_from(&cols);
    let cols = st.z.as_ref().subcols(r0, k) * u;
    st.z.as_mut().subcols_mut(r0, k).copy_from(&cols);
}

/// Reduce `(A, B, C)` to the controllability staircase form (see [`Staircase`]).
///
/// At step i the block below the part found so far (`B` at the first step, then the block of `A`
/// in the rows not yet reached and the columns of the last block) is factored by an SVD
/// `X = U Σ Vᵀ`; its numerical rank ρᵢ is the number of singular values above the threshold
/// (`tol·‖B‖_F` for the block of `B`, `tol·‖A‖_F` for the blocks of `A`: `tol` is relative, and
/// the decisions do not change when the input or the time is scaled), the rows are rotated by
/// `Uᵀ` (the states by `U`), and the rows beyond ρᵢ of the block — of norm at most the threshold
/// — are set to exactly zero. The process stops when a block has rank zero or all states are
/// reached. Every transformation is orthogonal, so the computed form is exact for a system
/// within `O(ε + tol)·‖[A B]‖` of the given one (Van Dooren 1981, §III).
pub fn controllability_staircase(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    tol: f64,
) -> Result<Staircase> {
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n || c.ncols() != n {
        return Err(LtiError::Dimension {
            what: "staircase: A must be n×n, B n×m and C p×n".into(),
            expected: n,
            got: if a.ncols() != n {
                a.ncols()
            } else if b.nrows() != n {
                b.nrows()
            } else {
                c.ncols()
            },
        });
    }
    let mut st = Staircase {
        a: a.to_owned(),
        b: b.to_owned(),
        c: c.to_owned(),
        z: Mat::identity(n, n),
        ncont: 0,
        blocks: Vec::new(),
    };
    let mut r0 = 0; // first state not yet in the controllable part
    let mut col0 = 0; // first column of the last block (in A)
    let mut width = b.ncols(); // width of the block X
    let mut first = true;
    let (tol_a, tol_b) = (tol * a.norm_l2(), tol * b.norm_l2());
    while r0 < n && width > 0 {
        let k = n - r0;
        let x = if first {
            st.b.as_ref().subrows(r0, k).to_owned()
        } else {
            st.a.as_ref().submatrix(r0, col0, k, width).to_owned()
        };
        let svd = x.svd().map_err(svd_error)?;
        let s = svd.S().column_vector();
        let thr = if first { tol_b } else { tol_a };
        let rho = (0..s.nrows()).filter(|&i| s[i] > thr).count();
        if rho > 0 {
            let u = svd.U().to_owned();
            apply_trailing(&mut st, r0, u.as_ref());
        }
        // The rows beyond rho of the block are below the tolerance: make them exact zeros.
        let mut blk = if first {
            st.b.as_mut().subrows_mut(r0 + rho, k - rho)
        } else {
            st.a.as_mut().submatrix_mut(r0 + rho, col0, k - rho, width)
        };
        blk.fill(0.0);
        if rho == 0 {
            break;
        }
        st.blocks.push(rho);
        col0 = r0;
        width = rho;
        r0 += rho;
        first = false;
    }
    st.ncont = r0;
    Ok(st)
}

/// Diagonal state scaling by powers of two (exact) that balances the rows and columns of the
/// system matrix `[A B; C 0]` over the states only, as SLICOT `TB01ID`: Parlett–Reinsch
/// balancing of the bordered matrix, whose input rows and output columns are zero and therefore
/// never scaled. Returns `(S⁻¹AS, S⁻¹B, CS)`; the transfer function is unchanged.
pub(crate) fn equilibrate(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
    let big = Mat::from_fn(n + m + p, n + m + p, |i, j| {
        if i < n && j < n {
            a[(i, j)]
        } else if i < n && j >= n && j < n + m {
            b[(i, j - n)]
        } else if i >= n + m && j < n {
            c[(i - n - m, j)]
        } else {
            0.0
        }
    });
    let (bal, _) = linalg::balance(big.as_ref());
    (
        bal.as_ref().submatrix(0, 0, n, n).to_owned(),
        bal.as_ref().submatrix(0, n, n, m).to_owned(),
        bal.as_ref().submatrix(n + m, 0, p, n).to_owned(),
    )
}

/// Give `sys` the input and output names of `like` (same counts), with default state names.
pub(crate) fn with_io_names_of(sys: Ss, like: &Ss) -> Result<Ss> {
    sys.with_input_names(like.input_names())?
        .with_output_names(like.output_names())
}

/// Validate a relative tolerance; `0` selects `default`.
fn check_tol(tol: f64, default: f64) -> Result<f64> {
    if !tol.is_finite() || tol < 0.0 {
        return Err(LtiError::InvalidArgument {
            name: "tol".into(),
            reason: format!(
                "tolerance must be finite and non-negative, got {}",
                crate::error::compact(tol)
            ),
        });
    }
    Ok(if tol == 0.0 { default } else { tol })
}

fn leading(m: &Mat<f64>, r: usize, c: usize) -> Mat<f64> {
    m.as_ref().submatrix(0, 0, r, c).to_owned()
}

impl Tf {
    /// State-space realisation of a proper transfer function.
    ///
    /// With the denominator made monic, `G(s) = D + (c₁sⁿ⁻¹ + … + cₙ)/(sⁿ + a₁sⁿ⁻¹ + … + aₙ)`
    /// (D is the ratio of the leading coefficients when deg num = deg den, so a biproper `G`
    /// gives `D ≠ 0`), and the controllable canonical form is
    ///
    /// ```text
    ///   A = ⎡ −a₁ −a₂ … −aₙ ⎤    B = e₁,   C = [c₁ … cₙ],   D.
    ///       ⎢  1   0  …  0  ⎥
    ///       ⎢      ⋱  ⋱  ⋮  ⎥
    ///       ⎣  0   …  1  0  ⎦
    /// ```
    ///
    /// (Kailath, *Linear Systems*, 1980, §2.1, eq. 2.1.13.) The states are then scaled by powers
    /// of two to balance `[A B; C 0]` (exact, see SLICOT `TB01ID`), which keeps companion
    /// matrices of widely spread poles well scaled. The time domain is kept; the realisation is
    /// minimal iff numerator and denominator are coprime (see [`Tf::minreal`], [`Ss::minreal`]).
    ///
    /// Fails with [`LtiError::Improper`] when deg num > deg den, and with
    /// [`LtiError::InvalidArgument`] when a coefficient divided by the leading one of `den`
    /// overflows (e.g. `den = [1e-320, 1, 1]`: a pole near −1e320, beyond the f64 range).
    pub fn to_ss(&self) -> Result<Ss> {
        if !self.is_proper() {
            return Err(LtiError::Improper {
                num: self.num().degree(),
                den: self.den().degree(),
            });
        }
        let den = self.den().coeffs();
        let lead = den[0];
        let n = den.len() - 1;
        let mut num = vec![0.0; n + 1];
        if !self.num().is_zero() {
            let nc = self.num().coeffs();
            num[n + 1 - nc.len()..].copy_from_slice(nc);
        }
        // a leading coefficient so small that den/lead overflows puts a pole beyond the f64
        // range: say so (the companion matrix would only report "a non-finite value")
        if let Some(k) = (1..=n)
            .find(|&k| !(den[k] / lead).is_finite() || !(num[k] / lead).is_finite())
            .or_else(|| (!(num[0] / lead).is_finite()).then_some(0))
        {
            let (which, c) = if (den[k] / lead).is_finite() {
                ("num", num[k])
            } else {
                ("den", den[k])
            };
            return Err(crate::poly::leading_overflow("den", lead, which, k, c));
        }
        let d = num[0] / lead;
        if n == 0 {
            return Ss::gain(Mat::from_fn(1, 1, |_, _| d), self.domain());
        }
        let a = Mat::from_fn(n, n, |i, j| {
            if i == 0 {
                -den[j + 1] / lead
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        let b = Mat::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
        let c = Mat::from_fn(1, n, |_, j| num[j + 1] / lead - d * den[j + 1] / lead);
        let (a, b, c) = equilibrate(a.as_ref(), b.as_ref(), c.as_ref());
        Ss::new(a, b, c, Mat::from_fn(1, 1, |_, _| d), self.domain())
    }

    /// Cancel the (nearly) common roots of numerator and denominator.
    ///
    /// A zero `z` and a pole `p` cancel when `|z − p| ≤ tol·max(|z|, |p|)`; real roots cancel
    /// only real roots and complex roots only complex ones (a conjugate pair cancels as a
    /// pair), matched greedily by distance. `tol = 0` selects [`DEFAULT_TF_MINREAL_TOL`] (√ε, as
    /// MATLAB's `minreal`). The result is rebuilt from the remaining roots and the gain
    /// `lead(num)/lead(den)`, with a monic denominator; a zero numerator gives `0/1`.
    pub fn minreal(&self, tol: f64) -> Result<Tf> {
        let tol = check_tol(tol, DEFAULT_TF_MINREAL_TOL)?;
        if self.num().is_zero() {
            return Tf::new(Poly::constant(0.0), Poly::constant(1.0), self.domain());
        }
        let gain = self.num().leading() / self.den().leading();
        let (mut zr, mut zc) = split_roots(self.zeros()?);
        let (mut pr, mut pc) = split_roots(self.poles()?);
        cancel_close(&mut zr, &mut pr, tol);
        cancel_close(&mut zc, &mut pc, tol);
        let num = Poly::from_roots(&with_conjugates(&zr, &zc)).scale(gain);
        let den = Poly::from_roots(&with_conjugates(&pr, &pc));
        Tf::new(num, den, self.domain())
    }
}

/// Split roots into the real ones and the upper half of the conjugate pairs.
fn split_roots(roots: Vec<C64>) -> (Vec<C64>, Vec<C64>) {
    let real = roots.iter().copied().filter(|r| r.im == 0.0).collect();
    let upper = roots.iter().copied().filter(|r| r.im > 0.0).collect();
    (real, upper)
}

fn with_conjugates(real: &[C64], upper: &[C64]) -> Vec<C64> {
    let mut v = real.to_vec();
    for &u in upper {
        v.push(u);
        v.push(u.conj());
    }
    v
}

/// Remove pairs (z, p), closest first, with `|z − p| ≤ tol·max(|z|, |p|)`.
fn cancel_close(z: &mut Vec<C64>, p: &mut Vec<C64>, tol: f64) {
    loop {
        let mut best: Option<(usize, usize, f64)> = None;
        for (i, zi) in z.iter().enumerate() {
            for (j, pj) in p.iter().enumerate() {
                let dist = (zi - pj).norm();
                if dist <= tol * zi.norm().max(pj.norm()) && best.is_none_or(|b| dist < b.2) {
                    best = Some((i, j, dist));
                }
            }
        }
        match best {
            Some((i, j, _)) => {
                z.swap_remove(i);
                p.swap_remove(j);
            }
            None => return,
        }
    }
}

/// Characteristic polynomial `det(sI − H)` of an upper Hessenberg matrix, by expanding along
/// the last column (the recurrence behind Hyman's method; Wilkinson, *The Algebraic Eigenvalue
/// Problem*, 1965, ch. 7): with `p₀ = 1` and `p_k = det(sI − H_{1:k,1:k})`,
///
/// ```text
///   p_k(s) = (s − h_kk) p_{k−1}(s) − Σ_{i<k} h_ik (h_{i+1,i} ⋯ h_{k,k−1}) p_{i−1}(s).
/// ```
///
/// `O(n³)` flops. The entries below the subdiagonal are ignored (they must be zero). When the
/// coefficients overflow (very high orders) the polynomial is formed from the eigenvalues of the
/// balanced matrix instead.
pub fn hessenberg_charpoly(h: MatRef<'_, f64>) -> Result<Poly> {
    let n = h.nrows();
    if h.ncols() != n {
        return Err(LtiError::Dimension {
            what: "columns of the Hessenberg matrix (must be square)".into(),
            expected: n,
            got: h.ncols(),
        });
    }
    let mut p: Vec<Poly> = vec![Poly::constant(1.0)];
    for k in 0..n {
        let mut pk = Poly::new(vec![1.0, -h[(k, k)]])?.mul(&p[k]);
        let mut prod = 1.0;
        for i in (0..k).rev() {
            prod *= h[(i + 1, i)];
            pk = pk.sub(&p[i].scale(h[(i, k)] * prod));
        }
        p.push(pk);
    }
    let out = p.pop().unwrap_or_else(|| Poly::constant(1.0));
    if out.coeffs().iter().all(|x| x.is_finite()) {
        Ok(out)
    } else {
        Ok(Poly::from_roots(&linalg::eigenvalues(h)?))
    }
}

impl Ss {
    /// Minimal realisation: remove the uncontrollable, then the unobservable states.
    ///
    /// The states are first scaled by powers of two (balancing `[A B; C 0]` over the states, as
    /// SLICOT `TB01ID`). Then the controllability staircase ([`controllability_staircase`],
    /// Varga 1981) of `(A, B, C)` keeps the controllable part, and the staircase of the dual
    /// `(Aᵀ, Cᵀ, Bᵀ)` keeps its observable part (which stays controllable: a Kalman
    /// decomposition argument, Kailath 1980 §2.4). Rank decisions are relative: a block of `B`
    /// (`C`) counts singular values above `tol·‖B‖_F` (`tol·‖C‖_F`), a block of `A` those above
    /// `tol·‖A‖_F`. This is the algorithm of SLICOT `TB01PD` (python-control `minreal`).
    /// `tol = 0` selects [`default_minreal_tol`] (`max(n², 1000)·ε`); MATLAB's default is √ε.
    /// The transfer matrix changes by about `tol` relative to the data; input and output names
    /// are kept, states get default names.
    pub fn minreal(&self, tol: f64) -> Result<Ss> {
        let tol = check_tol(tol, default_minreal_tol(self.nstates()))?;
        self.minreal_rel(tol)
    }

    fn minreal_rel(&self, tol: f64) -> Result<Ss> {
        let n = self.nstates();
        let (a, b, c) = equilibrate(self.a().as_ref(), self.b().as_ref(), self.c().as_ref());
        let st = controllability_staircase(a.as_ref(), b.as_ref(), c.as_ref(), tol)?;
        let nc = st.ncont;
        let (a1, b1, c1) = if nc < n {
            (leading(&st.a, nc, nc), leading(&st.b, nc, b.ncols()), {
                st.c.as_ref().subcols(0, nc).to_owned()
            })
        } else {
            (a, b, c)
        };
        let du = controllability_staircase(a1.transpose(), c1.transpose(), b1.transpose(), tol)?;
        let no = du.ncont;
        let (a2, b2, c2) = if no < nc {
            (
                leading(&du.a, no, no).transpose().to_owned(),
                du.c.as_ref().subcols(0, no).transpose().to_owned(),
                du.b.as_ref().subrows(0, no).transpose().to_owned(),
            )
        } else {
            (a1, b1, c1)
        };
        let sys = Ss::new(a2, b2, c2, self.d().clone(), self.domain())?;
        with_io_names_of(sys, self)
    }

    /// SISO transfer function of the system, with no cancelling pole–zero pairs.
    ///
    /// Same as [`Ss::to_tf_with_tol`] with `tol = 0` ([`default_minreal_tol`]), so only modes
    /// that are uncontrollable or unobservable to round-off are removed. Fails with
    /// [`LtiError::Dimension`] unless the system has one input and one output (see
    /// [`Ss::to_tf_matrix`]).
    pub fn to_tf(&self) -> Result<Tf> {
        self.to_tf_with_tol(0.0)
    }

    /// SISO transfer function after a minimal realisation with relative tolerance `tol`.
    ///
    /// Algorithm (Varga & Sima 1981; Misra & Patel 1987): take the minimal realisation
    /// ([`Ss::minreal`]) and its controllability staircase, which for one input is upper
    /// Hessenberg `A` with nonzero subdiagonal `hᵢ = a_{i+1,i}` and `b = β e₁`. Then
    ///
    /// * the denominator is `det(sI − A)`;
    /// * the relative degree is `r = q + 1` where `c_q` is the first entry of `c` above round-off
    ///   (`8nε‖c‖`): `c A^k b = β c_{k+1} h₁⋯h_k + (terms in c₁…c_k)`, so `c_1 = … = c_{r−1} = 0`;
    /// * the gain is the first nonzero Markov parameter `k = c A^{r−1} b = β c_r h₁⋯h_{r−1}`,
    ///   a product of computed entries (relative accuracy O(nε), no cancellation);
    /// * the monic numerator of the strictly proper part is `det(sI − X)` with the
    ///   `(n−r)×(n−r)` upper Hessenberg `X = Â − (h_r / c_r) e₁ c̄`, where `Â` is the trailing
    ///   block of `A` and `c̄ = [c_{r+1} … c_n]`: expanding `det [sI − A, −b; c, 0]` along the
    ///   column of `b` and the `r − 1` leading columns (one nonzero each, `h_i`) leaves
    ///   `det [c_r, c̄; −h_r e₁, sI − Â]`, whose Schur complement is
    ///   `c_r det(sI − Â + (h_r/c_r) e₁ c̄)`.
    ///
    /// Both determinants of Hessenberg matrices are expanded into coefficients by the
    /// recurrence of [`hessenberg_charpoly`], which needs no eigenvalues: the coefficients are
    /// polynomials in the entries, so clustered poles or zeros lose no accuracy (computing
    /// roots and multiplying them out does: a cluster of k roots costs a factor ε^{1/k}).
    /// Every step before is an orthogonal transformation. The result is
    /// `G(s) = D + k det(sI − X)/det(sI − A)`, with a monic denominator. `tol = 0` selects
    /// [`default_minreal_tol`].
    ///
    /// Limit: the algorithm is stable, but the coefficient representation itself is not. The
    /// response of the coefficients degrades with the order and with the spread of the poles
    /// (the coefficients of `Π (s − pᵢ)` span more decades than `f64` resolves). On random
    /// stable systems with real parts of the poles in [−4, −0.2] and imaginary parts up to 5
    /// (test `to_tf_error_estimate_tracks_the_order`) the median relative response error is
    /// 2e-15 at n = 6, 2e-14 at 10, 2e-13 at 20, 8e-12 at 30, 1e-9 at 40, 1e-6 at 60 and O(1)
    /// at 100; with poles spread over decades it is lost far sooner (the ZOH-sampled stiff
    /// case of the reference data, 7 states with sampled poles within 1e-6 of z = 1, is wrong
    /// by O(1)). Use [`Ss::to_tf_checked`] to get an estimate of the error with the result, and
    /// stay in state space where it is large (`teleop lti c2d` does).
    pub fn to_tf_with_tol(&self, tol: f64) -> Result<Tf> {
        if self.ninputs() != 1 || self.noutputs() != 1 {
            return Err(LtiError::Dimension {
                what: format!(
                    "to_tf needs a SISO system (got {} outputs × {} inputs); number of inputs",
                    self.noutputs(),
                    self.ninputs()
                ),
                expected: 1,
                got: self.ninputs(),
            });
        }
        let tol = check_tol(tol, default_minreal_tol(self.nstates()))?;
        let d = self.d()[(0, 0)];
        let min = self.minreal_rel(tol)?;
        let st =
            controllability_staircase(min.a().as_ref(), min.b().as_ref(), min.c().as_ref(), tol)?;
        let n = st.ncont;
        let dgain = || Tf::gain(d, self.domain());
        if n == 0 {
            return dgain();
        }
        let a = leading(&st.a, n, n);
        let c: Vec<f64> = (0..n).map(|j| st.c[(0, j)]).collect();
        let beta = st.b[(0, 0)];
        let cnorm = c.iter().map(|x| x * x).sum::<f64>().sqrt();
        let tol_c = 8.0 * n as f64 * f64::EPSILON * cnorm;
        let Some(q) = c.iter().position(|x| x.abs() > tol_c) else {
            return dgain();
        };
        let k = beta * c[q] * (0..q).map(|i| a[(i + 1, i)]).product::<f64>();
        let nz = n - 1 - q;
        let h = if nz > 0 { a[(q + 1, q)] / c[q] } else { 0.0 };
        let x = Mat::from_fn(nz, nz, |i, j| {
            a[(q + 1 + i, q + 1 + j)] - if i == 0 { h * c[q + 1 + j] } else { 0.0 }
        });
        let den = hessenberg_charpoly(a.as_ref())?;
        let num = hessenberg_charpoly(x.as_ref())?.scale(k).add(&den.scale(d));
        Tf::new(num, den, self.domain())
    }

    /// [`Ss::to_tf`] with an estimate of its relative error: `(tf, err)` where `err` is
    /// [`Ss::tf_error_estimate`] of the result.
    ///
    /// The coefficient representation of a transfer function is ill-conditioned for high
    /// orders and for poles clustered relative to their distance from the frequency axis (the
    /// sampled poles `e^{pT}` of a stiff system, all within `1e-6` of `z = 1`): rounding the
    /// exact coefficients to `f64` can change the response by `O(1)`. `err` measures that for
    /// the computed coefficients. A caller that needs accuracy `tol` should keep the state
    /// space when `err > tol`; `err ≥ 1` means the transfer function is meaningless.
    pub fn to_tf_checked(&self) -> Result<(Tf, f64)> {
        let tf = self.to_tf()?;
        let err = self.tf_error_estimate(&tf)?;
        Ok((tf, err))
    }

    /// Estimated relative error of the SISO transfer function `tf` as a representation of
    /// `self`: the largest over a test grid of `|g_tf(jω) − g_ss(jω)| / max(|g_ss(jω)|, φ)`,
    /// `φ = 1e-12·max_ω |g_ss|`, with `g_ss` the state-space response by the Hessenberg method
    /// ([`FreqResp`](crate::freq::FreqResp), backward stable) and `g_tf` the overflow-free
    /// [`Tf::eval`].
    ///
    /// The grid is where the response changes: 60 points log-spaced over
    /// `[ω_min/10, 10 ω_max]`, where `ω_min`, `ω_max` are the least and largest pole moduli
    /// above `1e-10 ω_max` (for a sampled system those of `ln(z)/T`, and the upper end is
    /// capped at `0.999π/T`), plus each such pole's modulus and each resonance `|Im p|`. Points where the state
    /// space itself is singular (a pole on the frequency axis) are skipped. A non-finite
    /// transfer-function value where the state space is finite gives `∞`.
    ///
    /// Fails with [`LtiError::Dimension`] for a non-SISO system and
    /// [`LtiError::DomainMismatch`] when the domains differ.
    pub fn tf_error_estimate(&self, tf: &Tf) -> Result<f64> {
        if self.ninputs() != 1 || self.noutputs() != 1 {
            return Err(LtiError::Dimension {
                what: "tf_error_estimate needs a SISO system; number of inputs".into(),
                expected: 1,
                got: self.ninputs(),
            });
        }
        let domain = self.domain().join(tf.domain())?;
        let nyquist = domain.dt().map(|dt| 0.999 * std::f64::consts::PI / dt);
        let poles: Vec<C64> = self
            .poles()?
            .into_iter()
            .map(|p| match domain.dt() {
                None => p,
                Some(dt) => p.ln() / dt,
            })
            .filter(|s| s.is_finite())
            .collect();
        // a pole at the origin (an integrator, z = 1) to round-off is no mark: at ω of that
        // size the response is decided by the round-off of that pole alone
        let biggest = poles.iter().fold(0.0f64, |m, s| m.max(s.norm()));
        let mut marks = Vec::new();
        for s in poles {
            if s.norm() > 1e-10 * biggest {
                marks.push(s.norm());
                if s.im.abs() > 1e-10 * biggest {
                    marks.push(s.im.abs());
                }
            }
        }
        let lo = marks.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = marks.iter().copied().fold(0.0f64, f64::max);
        let (lo, hi) = if marks.is_empty() {
            (1e-3, 1e3)
        } else {
            (lo / 10.0, hi * 10.0)
        };
        let hi = nyquist.map_or(hi, |ny| hi.min(ny));
        let lo = lo.min(hi / 10.0);
        let npts = 60;
        let mut w: Vec<f64> = (0..npts)
            .map(|k| lo * (hi / lo).powf(k as f64 / (npts - 1) as f64))
            .collect();
        w.extend(marks.iter().copied().filter(|&x| x <= hi));
        let mut ws = crate::freq::FreqResp::new(self)?;
        let mut g = ws.new_output();
        let mut pairs = Vec::with_capacity(w.len());
        for &wk in &w {
            if ws.freq_into(wk, &mut g).is_ok() {
                pairs.push((g[(0, 0)], tf.eval(domain.frequency_point(wk))));
            }
        }
        let peak = pairs.iter().fold(0.0f64, |m, (gs, _)| m.max(gs.norm()));
        let floor = (1e-12 * peak).max(f64::MIN_POSITIVE);
        Ok(pairs.iter().fold(0.0f64, |worst, (gs, gt)| {
            let e = if gt.is_finite() {
                (gt - gs).norm() / gs.norm().max(floor)
            } else {
                f64::INFINITY
            };
            worst.max(e)
        }))
    }

    /// The transfer matrix as `p` rows × `m` columns of SISO transfer functions, entry `[i][j]`
    /// from input `j` to output `i`, each computed by [`Ss::to_tf`] on the subsystem (so each
    /// entry is in lowest terms).
    pub fn to_tf_matrix(&self) -> Result<Vec<Vec<Tf>>> {
        (0..self.noutputs())
            .map(|i| {
                (0..self.ninputs())
                    .map(|j| self.select(&[j], &[i])?.to_tf())
                    .collect()
            })
            .collect()
    }

    /// Minimal realisation of a transfer matrix given as `p` rows × `m` columns.
    ///
    /// Each entry is realised by [`Tf::to_ss`]; the entry realisations are placed block-
    /// diagonally in `A` with entry `(i, j)` driven by input `j` and read by output `i` (the
    /// stacking of column realisations), and the result is reduced by [`Ss::minreal`] with the
    /// default tolerance. Fails on an empty or ragged matrix, improper entries or mixed
    /// domains.
    pub fn from_tf_matrix(g: &[Vec<Tf>]) -> Result<Ss> {
        let p = g.len();
        let m = g.first().map_or(0, |r| r.len());
        if p == 0 || m == 0 {
            return Err(LtiError::InvalidArgument {
                name: "transfer matrix".into(),
                reason: "needs at least one row and one column".into(),
            });
        }
        if let Some((row, r)) = g.iter().enumerate().find(|(_, r)| r.len() != m) {
            return Err(LtiError::Ragged {
                what: "transfer matrix".into(),
                row,
                expected: m,
                got: r.len(),
            });
        }
        let mut domain = g[0][0].domain();
        let mut parts = Vec::with_capacity(p * m);
        for (i, row) in g.iter().enumerate() {
            for (j, t) in row.iter().enumerate() {
                domain = domain.join(t.domain())?;
                parts.push((i, j, t.to_ss()?));
            }
        }
        let n: usize = parts.iter().map(|(_, _, s)| s.nstates()).sum();
        let (mut a, mut b) = (Mat::zeros(n, n), Mat::zeros(n, m));
        let (mut c, mut d) = (Mat::zeros(p, n), Mat::zeros(p, m));
        let mut off = 0;
        for (i, j, s) in &parts {
            let k = s.nstates();
            a.as_mut().submatrix_mut(off, off, k, k).copy_from(s.a());
            b.as_mut().submatrix_mut(off, *j, k, 1).copy_from(s.b());
            c.as_mut().submatrix_mut(*i, off, 1, k).copy_from(s.c());
            d[(*i, *j)] = s.d()[(0, 0)];
            off += k;
        }
        Ss::new(a, b, c, d, domain)?.minreal(0.0)
    }

    /// State transformation `x = T x̃`: returns `(T⁻¹ A T, T⁻¹ B, C T, D)`, the same transfer
    /// matrix. Fails with [`LtiError::Singular`] when `T` is (numerically) singular and
    /// [`LtiError::Dimension`] when it is not n × n. Names are kept, states get default names.
    pub fn similarity(&self, t: &Mat<f64>) -> Result<Ss> {
        let n = self.nstates();
        if t.nrows() != n || t.ncols() != n {
            return Err(LtiError::Dimension {
                what: "similarity transform T (must be n×n)".into(),
                expected: n,
                got: if t.nrows() != n { t.nrows() } else { t.ncols() },
            });
        }
        let at = self.a() * t;
        let a = linalg::solve(t.as_ref(), at.as_ref(), "similarity transform T")?;
        let b = linalg::solve(t.as_ref(), self.b().as_ref(), "similarity transform T")?;
        let c = self.c() * t;
        let sys = Ss::new(a, b, c, self.d().clone(), self.domain())?;
        with_io_names_of(sys, self)
    }
}

/// Shared test helpers: a dense evaluator of `C (sI − A)⁻¹ B + D` and random stable systems
/// from a seeded generator.
#[cfg(test)]
pub(crate) mod testutil {
    use super::*;
    use crate::domain::TimeDomain;

    /// `C (sI − A)⁻¹ B + D` by a dense complex solve.
    pub fn eval(sys: &Ss, s: C64) -> Mat<C64> {
        let n = sys.nstates();
        let si = Mat::from_fn(n, n, |i, j| {
            let v = C64::new(-sys.a()[(i, j)], 0.0);
            if i == j {
                v + s
            } else {
                v
            }
        });
        let b = linalg::to_complex(sys.b().as_ref());
        let x = linalg::solve_complex(si.as_ref(), b.as_ref(), "sI - A").unwrap();
        let c = linalg::to_complex(sys.c().as_ref());
        let d = linalg::to_complex(sys.d().as_ref());
        &c * &x + &d
    }

    /// A SISO realisation of `t` with input `u` and output `y`.
    pub fn named(t: &Tf, u: &str, y: &str) -> Ss {
        t.to_ss()
            .unwrap()
            .with_input_names(&[u])
            .unwrap()
            .with_output_names(&[y])
            .unwrap()
    }

    /// The continuous static gain `y = k u`.
    pub fn static_gain(k: f64, u: &str, y: &str) -> Ss {
        named(&Tf::gain(k, TimeDomain::Continuous).unwrap(), u, y)
    }

    /// The SISO value `G(s)`.
    pub fn eval1(sys: &Ss, s: C64) -> C64 {
        eval(sys, s)[(0, 0)]
    }

    /// Complex test points: a few on the imaginary axis and some off it.
    pub fn points() -> Vec<C64> {
        vec![
            C64::new(0.0, 0.1),
            C64::new(0.0, 1.0),
            C64::new(0.0, 7.0),
            C64::new(0.3, -2.0),
            C64::new(-0.05, 0.5),
            C64::new(1.5, 30.0),
        ]
    }

    /// `|x − y| / max(|y|, floor)`.
    pub fn rel(x: C64, y: C64, floor: f64) -> f64 {
        (x - y).norm() / y.norm().max(floor)
    }

    pub use crate::testgen::Rng as SeededRng;

    /// Roots for a real polynomial of degree `n`: conjugate pairs and real roots with real parts
    /// in [−re_max, −re_min] (so stable when used as poles).
    pub fn stable_roots(rng: &mut SeededRng, n: usize, re_min: f64, re_max: f64) -> Vec<C64> {
        let mut r = Vec::with_capacity(n);
        while r.len() < n {
            let re = -rng.range(re_min, re_max);
            if n - r.len() >= 2 && rng.uniform() < 0.5 {
                let im = rng.range(0.1, 5.0);
                r.push(C64::new(re, im));
                r.push(C64::new(re, -im));
            } else {
                r.push(C64::new(re, 0.0));
            }
        }
        r
    }

    /// A random stable proper tf of degree `n` with `nz ≤ n` zeros (anywhere in the left or
    /// right half plane) and gain in [0.5, 2).
    pub fn random_tf(rng: &mut SeededRng, n: usize, nz: usize) -> Tf {
        let poles = stable_roots(rng, n, 0.1, 5.0);
        let mut zeros = stable_roots(rng, nz, -3.0, 3.0);
        for z in &mut zeros {
            if z.re.abs() < 0.05 {
                z.re += 0.2;
            }
        }
        let k = rng.range(0.5, 2.0);
        let num = Poly::from_roots(&zeros).scale(k);
        Tf::new(num, Poly::from_roots(&poles), TimeDomain::Continuous).unwrap()
    }

    /// A random stable state-space system of order `n` (real block-diagonal modal form rotated by
    /// a random orthogonal-ish transform), `m` inputs, `p` outputs.
    pub fn random_ss(rng: &mut SeededRng, n: usize, m: usize, p: usize) -> Ss {
        let poles = stable_roots(rng, n, 0.2, 4.0);
        let mut a = Mat::<f64>::zeros(n, n);
        let mut i = 0;
        while i < n {
            let pl = poles[i];
            if pl.im != 0.0 {
                a[(i, i)] = pl.re;
                a[(i + 1, i + 1)] = pl.re;
                a[(i, i + 1)] = pl.im;
                a[(i + 1, i)] = -pl.im;
                i += 2;
            } else {
                a[(i, i)] = pl.re;
                i += 1;
            }
        }
        let t = Mat::from_fn(n, n, |i, j| {
            rng.range(-1.0, 1.0) + if i == j { 2.0 } else { 0.0 }
        });
        let b = Mat::from_fn(n, m, |_, _| rng.range(-1.0, 1.0));
        let c = Mat::from_fn(p, n, |_, _| rng.range(-1.0, 1.0));
        let d = Mat::from_fn(p, m, |_, _| rng.range(-0.5, 0.5));
        Ss::new(a, b, c, d, TimeDomain::Continuous)
            .unwrap()
            .similarity(&t)
            .unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::testutil::*;
    use super::*;
    use crate::domain::TimeDomain;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    fn tf(num: &[f64], den: &[f64]) -> Tf {
        Tf::continuous(num, den).unwrap()
    }

    /// Regression (issue 14, class 8): `den = [1e-320, 1, 1]` (finite, but a pole near −1e320)
    /// was reported as "matrix A contains a non-finite value".
    #[test]
    fn hardening_class8_tiny_leading_coefficient_says_why() {
        let e = tf(&[1.0], &[1e-320, 1.0, 1.0])
            .to_ss()
            .unwrap_err()
            .to_string();
        assert!(e.contains("leading coefficient 9.99"), "{e}");
        assert!(e.contains("den[1] = 1"), "{e}");
        assert!(!e.contains("non-finite value"), "{e}");
        // the numerator overflowing alone is named too
        let e = tf(&[1e300, 0.0], &[1e-300, 1.0])
            .to_ss()
            .unwrap_err()
            .to_string();
        assert!(e.contains("num[0] = 1e300") || e.contains("num["), "{e}");
        // and the roots of the denominator (`lti poles`) say the same
        let e = tf(&[1.0], &[1e-320, 1.0, 1.0])
            .poles()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("leading coefficient") && e.contains("overflow"),
            "{e}"
        );
    }

    #[test]
    fn to_ss_companion_matches_response() {
        // (2s² + 3s + 1)/(s³ + 4s² + 6s + 4): strictly proper
        let g = tf(&[2.0, 3.0, 1.0], &[1.0, 4.0, 6.0, 4.0]);
        let s = g.to_ss().unwrap();
        assert_eq!(s.nstates(), 3);
        assert_eq!(s.d()[(0, 0)], 0.0);
        for p in points() {
            assert!(rel(eval1(&s, p), g.eval(p), 1e-12) < 1e-13);
        }
        // a non-monic biproper tf gives D = ratio of leading coefficients
        let g = tf(&[3.0, 1.0], &[2.0, 4.0]);
        let s = g.to_ss().unwrap();
        assert_eq!(s.d()[(0, 0)], 1.5);
        for p in points() {
            assert!(rel(eval1(&s, p), g.eval(p), 1e-12) < 1e-14);
        }
        // a static gain has no states; a sampled tf keeps its domain
        let s = tf(&[6.0], &[3.0]).to_ss().unwrap();
        assert_eq!((s.nstates(), s.d()[(0, 0)]), (0, 2.0));
        let h = Tf::discrete(&[1.0, 0.5], &[1.0, -0.5, 0.1], 0.01).unwrap();
        assert_eq!(h.to_ss().unwrap().domain(), TimeDomain::Discrete(0.01));
    }

    #[test]
    fn to_ss_rejects_improper() {
        let g = tf(&[1.0, 0.0, 1.0], &[1.0, 1.0]);
        assert_eq!(
            g.to_ss().unwrap_err(),
            LtiError::Improper { num: 2, den: 1 }
        );
    }

    #[test]
    fn to_tf_of_known_system() {
        // A = [[0, 1], [-2, -3]], B = [0; 1], C = [1, 0]: G = 1/(s² + 3s + 2)
        let s = Ss::from_rows(
            &[vec![0.0, 1.0], vec![-2.0, -3.0]],
            &[vec![0.0], vec![1.0]],
            &[vec![1.0, 0.0]],
            &[vec![0.5]],
            TimeDomain::Continuous,
        )
        .unwrap();
        let g = s.to_tf().unwrap();
        // 1/(s²+3s+2) + 0.5 = (0.5 s² + 1.5 s + 2)/(s² + 3 s + 2)
        let want_num = [0.5, 1.5, 2.0];
        let want_den = [1.0, 3.0, 2.0];
        for (x, y) in g.num().coeffs().iter().zip(want_num) {
            assert!((x - y).abs() < 1e-14, "{g}");
        }
        for (x, y) in g.den().coeffs().iter().zip(want_den) {
            assert!((x - y).abs() < 1e-14, "{g}");
        }
        assert!(Ss::gain(Mat::zeros(2, 1), TimeDomain::Continuous)
            .unwrap()
            .to_tf()
            .is_err());
    }

    #[test]
    fn to_tf_relative_degree_three() {
        // (s + 4)/((s+1)(s+2)(s+3)(s+5)): relative degree 3, gain 1, one zero at −4
        let g = Tf::new(
            Poly::from_roots(&[C64::new(-4.0, 0.0)]),
            Poly::from_roots(&[-1.0, -2.0, -3.0, -5.0].map(|x| C64::new(x, 0.0))),
            TimeDomain::Continuous,
        )
        .unwrap();
        let back = g.to_ss().unwrap().to_tf().unwrap();
        assert_eq!(back.num().degree(), 1, "{back}");
        assert_eq!(back.den().degree(), 4);
        let z = back.zeros().unwrap();
        assert!((z[0] - C64::new(-4.0, 0.0)).norm() < 1e-12);
        for p in points() {
            assert!(rel(back.eval(p), g.eval(p), 1e-12) < 1e-12);
        }
    }

    #[test]
    fn minreal_removes_cancelling_pair_and_keeps_response() {
        // (s + 1)/((s + 1)(s + 2)) realised in companion form: 2 states, one unobservable
        let g = tf(&[1.0, 1.0], &[1.0, 3.0, 2.0]);
        let s = g.to_ss().unwrap();
        let m = s.minreal(0.0).unwrap();
        assert_eq!(m.nstates(), 1);
        for p in points() {
            assert!(rel(eval1(&m, p), g.eval(p), 1e-12) < 1e-12);
        }
        // to_tf gives 1/(s + 2) with no cancelling pair
        let t = s.to_tf().unwrap();
        assert_eq!((t.num().degree(), t.den().degree()), (0, 1), "{t}");
        assert!((t.den().coeffs()[1] - 2.0).abs() < 1e-12);
        // and an uncontrollable mode: parallel copy of a state not driven by u
        let s = Ss::from_rows(
            &[vec![-1.0, 0.0], vec![0.0, -3.0]],
            &[vec![1.0], vec![0.0]],
            &[vec![1.0, 1.0]],
            &[],
            TimeDomain::Continuous,
        )
        .unwrap()
        .with_input_names(&["f"])
        .unwrap();
        let m = s.minreal(0.0).unwrap();
        assert_eq!(m.nstates(), 1);
        assert_eq!(m.input_names(), &["f".to_string()]);
        assert!((m.a()[(0, 0)] + 1.0).abs() < 1e-14);
    }

    #[test]
    fn minreal_keeps_minimal_mimo_order() {
        let mut rng = SeededRng::new(7);
        for (n, m, p) in [(1, 1, 1), (4, 2, 3), (8, 3, 2), (12, 2, 2)] {
            let s = random_ss(&mut rng, n, m, p);
            let r = s.minreal(0.0).unwrap();
            assert_eq!(r.nstates(), n, "n={n}");
            for pt in points() {
                let (x, y) = (eval(&r, pt), eval(&s, pt));
                for i in 0..p {
                    for j in 0..m {
                        assert!(rel(x[(i, j)], y[(i, j)], 1e-3) < 1e-11);
                    }
                }
            }
        }
    }

    #[test]
    fn minreal_of_redundant_mimo_append() {
        // the same 3-state system twice in parallel realises a 3-state transfer matrix
        let mut rng = SeededRng::new(11);
        let s = random_ss(&mut rng, 3, 2, 2);
        let two = s.parallel(&s).unwrap();
        assert_eq!(two.nstates(), 6);
        let r = two.minreal(0.0).unwrap();
        assert_eq!(r.nstates(), 3);
        for pt in points() {
            let (x, y) = (eval(&r, pt), eval(&two, pt));
            for i in 0..2 {
                for j in 0..2 {
                    assert!(rel(x[(i, j)], y[(i, j)], 1e-3) < 1e-10);
                }
            }
        }
    }

    #[test]
    fn staircase_is_orthogonal_similarity() {
        let mut rng = SeededRng::new(3);
        let s = random_ss(&mut rng, 6, 2, 2);
        let st = controllability_staircase(s.a().as_ref(), s.b().as_ref(), s.c().as_ref(), 1e-12)
            .unwrap();
        assert_eq!(st.ncont, 6);
        assert_eq!(st.blocks, vec![2, 2, 2]);
        let rec = &st.z * &st.a * st.z.transpose();
        assert!(linalg::max_abs((&rec - s.a()).as_ref()) < 1e-12);
        let orth = st.z.transpose() * &st.z - Mat::<f64>::identity(6, 6);
        assert!(linalg::max_abs(orth.as_ref()) < 1e-13);
        for i in 2..6 {
            assert_eq!(st.b[(i, 0)], 0.0);
            assert_eq!(st.b[(i, 1)], 0.0);
        }
        for j in 0..2 {
            for i in 4..6 {
                assert_eq!(st.a[(i, j)], 0.0);
            }
        }
    }

    #[test]
    fn tf_minreal_cancels_near_common_roots() {
        // (s+1)(s+3)/((s+1+1e-12)(s+2)(s² + 2s + 5)) · (s² + 2s + 5)/(s² + 2s + 5)
        let z = [-1.0, -3.0].map(|x| C64::new(x, 0.0));
        let mut zz = z.to_vec();
        zz.extend([C64::new(-1.0, 2.0), C64::new(-1.0, -2.0)]);
        let p = [
            C64::new(-1.0 - 1e-12, 0.0),
            C64::new(-2.0, 0.0),
            C64::new(-1.0, 2.0),
            C64::new(-1.0, -2.0),
        ];
        let g = Tf::new(
            Poly::from_roots(&zz).scale(3.0),
            Poly::from_roots(&p),
            TimeDomain::Continuous,
        )
        .unwrap();
        let r = g.minreal(0.0).unwrap();
        assert_eq!((r.num().degree(), r.den().degree()), (1, 1), "{r}");
        assert!((r.num().coeffs()[0] - 3.0).abs() < 1e-9);
        assert!((r.num().coeffs()[1] - 9.0).abs() < 1e-8);
        assert!((r.den().coeffs()[1] - 2.0).abs() < 1e-8);
        // nothing to cancel: unchanged response
        let h = tf(&[1.0, 5.0], &[1.0, 3.0, 2.0]);
        let hr = h.minreal(0.0).unwrap();
        assert_eq!(hr.den().degree(), 2);
        for pt in points() {
            assert!(rel(hr.eval(pt), h.eval(pt), 1e-12) < 1e-13);
        }
        assert!(h.minreal(-1.0).is_err());
        assert!(h.minreal(f64::NAN).is_err());
    }

    #[test]
    fn tf_matrix_round_trip() {
        let g = vec![
            vec![tf(&[1.0], &[1.0, 1.0]), tf(&[2.0], &[1.0, 2.0])],
            vec![tf(&[1.0, 0.0], &[1.0, 1.0]), tf(&[0.0], &[1.0])],
            vec![tf(&[1.0], &[1.0, 3.0, 2.0]), tf(&[1.0], &[1.0, 2.0])],
        ];
        let s = Ss::from_tf_matrix(&g).unwrap();
        assert_eq!((s.noutputs(), s.ninputs()), (3, 2));
        // 6 entry states; McMillan degree 3 (residue at −1 has rank 1, at −2 rank 2)
        assert_eq!(s.nstates(), 3);
        let back = s.to_tf_matrix().unwrap();
        for pt in points() {
            let h = eval(&s, pt);
            for i in 0..3 {
                for j in 0..2 {
                    let want = g[i][j].eval(pt);
                    assert!((h[(i, j)] - want).norm() < 1e-12 * want.norm().max(1.0));
                    assert!((back[i][j].eval(pt) - want).norm() < 1e-11 * want.norm().max(1.0));
                }
            }
        }
        assert_eq!(back[1][1].num().coeffs(), &[0.0]);
        let ragged = vec![vec![tf(&[1.0], &[1.0, 1.0])], vec![]];
        assert!(matches!(
            Ss::from_tf_matrix(&ragged),
            Err(LtiError::Ragged { row: 1, .. })
        ));
        let mixed = vec![vec![
            tf(&[1.0], &[1.0, 1.0]),
            Tf::discrete(&[1.0], &[1.0, 0.5], 0.1).unwrap(),
        ]];
        assert!(matches!(
            Ss::from_tf_matrix(&mixed),
            Err(LtiError::DomainMismatch { .. })
        ));
    }

    #[test]
    fn similarity_keeps_response() {
        let mut rng = SeededRng::new(5);
        let s = random_ss(&mut rng, 4, 1, 1);
        let t = Mat::from_fn(4, 4, |i, j| if i <= j { 1.0 + j as f64 } else { 0.0 });
        let s2 = s.similarity(&t).unwrap();
        for pt in points() {
            assert!(rel(eval1(&s2, pt), eval1(&s, pt), 1e-6) < 1e-12);
        }
        assert!(matches!(
            s.similarity(&Mat::zeros(4, 4)),
            Err(LtiError::Singular { .. })
        ));
        assert!(s.similarity(&Mat::identity(3, 3)).is_err());
    }

    #[test]
    fn sampled_round_trip_keeps_domain() {
        let h = Tf::discrete(&[0.2, 0.1], &[1.0, -1.1, 0.3], 0.05).unwrap();
        let back = h.to_ss().unwrap().to_tf().unwrap();
        assert_eq!(back.domain(), TimeDomain::Discrete(0.05));
        for w in [0.1, 1.0, 10.0] {
            let z = h.domain().frequency_point(w);
            assert!(rel(back.eval(z), h.eval(z), 1e-12) < 1e-13);
        }
    }

    #[test]
    fn hessenberg_charpoly_matches_roots() {
        let h = Mat::from_fn(4, 4, |i, j| {
            if j + 1 >= i {
                ((i * 3 + j * 5) % 7) as f64 - 3.0 + if i == j + 1 { 4.0 } else { 0.0 }
            } else {
                0.0
            }
        });
        let p = hessenberg_charpoly(h.as_ref()).unwrap();
        assert_eq!(p.degree(), 4);
        for l in linalg::eigenvalues(h.as_ref()).unwrap() {
            assert!(p.eval(l).norm() < 1e-11 * (1.0 + l.norm()).powi(4), "{l}");
        }
        assert_eq!(
            hessenberg_charpoly(Mat::<f64>::zeros(0, 0).as_ref())
                .unwrap()
                .coeffs(),
            &[1.0]
        );
    }

    /// Regression: balancing the companion form of poles 1e-3 … 1e5 scales `B` down to 2⁻³⁰
    /// while ‖A‖ ≈ 2e5; a tolerance relative to max(‖A‖, ‖B‖) then judged `B` zero and removed
    /// every state (the `B` block is now judged relative to ‖B‖), and a √ε default removed the
    /// slow mode, observable at 8e-9 relative to ‖A‖ (the default is now `max(n², 1000)ε`).
    #[test]
    fn regression_stiff_companion_not_reduced_to_nothing() {
        let poles = [-1e-3, -2e-3, -1e4, -2e4, -5e4, -1e5].map(|x| C64::new(x, 0.0));
        let zeros = [-1.5e-3, 3e4].map(|x| C64::new(x, 0.0));
        let g = Tf::new(
            Poly::from_roots(&zeros),
            Poly::from_roots(&poles),
            TimeDomain::Continuous,
        )
        .unwrap();
        let s = g.to_ss().unwrap();
        assert_eq!(s.minreal(0.0).unwrap().nstates(), 6);
        let back = s.to_tf().unwrap();
        assert_eq!((back.num().degree(), back.den().degree()), (2, 6));
        for w in [1e-4, 1e-3, 1e-2, 1.0, 1e2, 1e4, 1e5, 1e6] {
            let p = C64::new(0.0, w);
            assert!(rel(eval1(&s, p), g.eval(p), 1e-300) < 1e-13, "ss at {w}");
            assert!(rel(back.eval(p), g.eval(p), 1e-300) < 1e-13, "tf at {w}");
        }
    }

    /// Clustered roots (a triple zero and a quadruple pole) survive the round trip: the
    /// coefficients come from a determinant recurrence, not from the (ill-conditioned) roots.
    #[test]
    fn clustered_roots_round_trip() {
        let poles = [-1.0, -1.0, -1.0, -1.0, -2.0, -2.0].map(|x| C64::new(x, 0.0));
        let zeros = [-1.5, -1.5, -1.5].map(|x| C64::new(x, 0.0));
        let g = Tf::new(
            Poly::from_roots(&zeros).scale(2.0),
            Poly::from_roots(&poles),
            TimeDomain::Continuous,
        )
        .unwrap();
        let back = g.to_ss().unwrap().to_tf().unwrap();
        for (x, y) in back.den().coeffs().iter().zip(g.den().coeffs()) {
            assert!((x - y).abs() < 1e-12 * y.abs().max(1.0), "{back}");
        }
        for (x, y) in back.num().coeffs().iter().zip(g.num().coeffs()) {
            assert!((x - y).abs() < 1e-12 * y.abs().max(1.0), "{back}");
        }
    }

    proptest! {
        #![proptest_config(Config {
            cases: 96,
            rng_seed: RngSeed::Fixed(20261213),
            failure_persistence: None,
            ..Config::default()
        })]

        /// tf → ss → tf keeps the frequency response (random stable tfs of degree 1–8, seeded).
        #[test]
        fn tf_ss_tf_keeps_response(seed in 1u64..u64::MAX, n in 1usize..=8, dz in 0usize..=8,
                                   biproper in proptest::bool::ANY) {
            let mut rng = SeededRng::new(seed);
            let nz = if biproper { n } else { n.saturating_sub(1).min(dz) };
            let g = random_tf(&mut rng, n, nz);
            let s = g.to_ss().unwrap();
            prop_assert_eq!(s.nstates(), n);
            let back = s.to_tf().unwrap();
            prop_assert_eq!(back.den().degree(), n);
            for w in [0.01, 0.3, 1.0, 3.0, 10.0, 100.0] {
                let p = C64::new(0.0, w);
                let want = g.eval(p);
                // errors relative to the response magnitude, floored by the size of the
                // numerator terms (zeros near the axis make |G| small without making it exact)
                let scale = (g.num().coeffs().iter().map(|x| x.abs()).sum::<f64>()
                    * w.max(1.0).powi(n as i32)) / g.den().eval(p).norm();
                let tolr = 1e-8 * want.norm().max(1e-6 * scale);
                prop_assert!((eval1(&s, p) - want).norm() <= tolr,
                    "ss at w={}: {} vs {} ({})", w, eval1(&s, p), want, g);
                prop_assert!((back.eval(p) - want).norm() <= tolr,
                    "tf at w={}: {} vs {} ({} → {})", w, back.eval(p), want, g, back);
            }
        }
    }
}

#[cfg(test)]
mod accuracy_limit {
    use super::testutil::*;

    /// Regression (review of issue 2): `Ss::to_tf` loses accuracy above ~30 states with no
    /// warning. `to_tf_checked` reports the loss: its estimate bounds the error seen at other
    /// points (dense solve), is small for small systems, and says "meaningless" (≥ 1e-2) for
    /// large ones. The numbers in the doc of `Ss::to_tf_with_tol` are the medians printed here.
    #[test]
    fn to_tf_error_estimate_tracks_the_order() {
        let mut rng = SeededRng::new(42);
        for n in [6usize, 10, 20, 30, 40, 60, 100] {
            let mut worst_est = Vec::new();
            for _ in 0..5 {
                let sys = random_ss(&mut rng, n, 1, 1);
                let (tf, est) = sys.to_tf_checked().unwrap();
                // the error at points off the estimate's grid, by a dense solve
                let mut actual: f64 = 0.0;
                for s in points() {
                    let want = eval1(&sys, s);
                    actual = actual.max(rel(tf.eval(s), want, 1e-300));
                }
                assert!(
                    actual <= 10.0 * est + 1e-12,
                    "n = {n}: error {actual:e} off the grid, estimate {est:e}"
                );
                worst_est.push(est);
            }
            worst_est.sort_by(f64::total_cmp);
            let median = worst_est[2];
            println!("n = {n}: median estimate {median:.1e}");
            if n <= 10 {
                assert!(median < 1e-10, "n = {n}: {median:e}");
            }
            if n >= 100 {
                assert!(median > 1e-2, "n = {n}: {median:e}");
            }
        }
    }
}
