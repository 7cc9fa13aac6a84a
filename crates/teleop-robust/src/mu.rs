//! Bounds on the structured singular value μ_Δ(M) of a complex matrix.
//!
//! For a block structure Δ (see [`crate::blocks`]),
//!
//! ```text
//! μ_Δ(M) = 1 / min{ σ̄(Δ) : Δ ∈ Δ, det(I − M Δ) = 0 }      (0 if no such Δ)
//! ```
//!
//! (Doyle 1982, "Analysis of feedback systems with structured uncertainties", IEE Proc. D
//! 129(6); Packard & Doyle 1993, Automatica 29(1), the definition of μ). μ is not computable in
//! general, so [`mu`] returns an upper and a lower bound, each with its certificate:
//!
//! * **Upper bound** (D,G scalings): if Hermitian D ≻ 0 commuting with Δ and Hermitian G
//!   (nonzero on real blocks only) satisfy
//!   `Mᴴ D_z M + j(G̃M − MᴴG̃ᴴ) − β² D_w ⪯ 0` then μ ≤ β (Fan, Tits & Doyle 1991, IEEE TAC
//!   36(1), the main upper-bound theorem; LMI form as in Young, Newlin & Doyle 1995, IJRNC 5;
//!   for complex structures G = 0 and this is inf_D σ̄(D^{1/2} M D^{-1/2}), the D-scaling
//!   bound of Packard & Doyle 1993). Derivation, for checking: if z = Mw, w = Δz with
//!   σ̄(Δ) ≤ 1/β then w_i = Δ_i z_i gives wᴴD_w w ≤ zᴴD_z z/β² and, δ_i real,
//!   wᴴG̃z − zᴴG̃ᴴw = 0, so wᴴ F w ≥ 0 contradicts F ≺ 0.
//!   The start is Osborne's balancing of the block-norm matrix (Osborne 1960, J. ACM 7), then
//!   the smallest β is found by bisection on the feasibility of the LMI, decided by the barrier
//!   method of the private `lmi` module. Every candidate (D, G) is re-checked: the reported `upper` is the
//!   β for which the largest eigenvalue of the inequality, recomputed from the returned
//!   scalings, is below −(rounding margin); see [`verify_scalings`].
//! * **Lower bound** (power iteration): Packard & Doyle's power algorithm for complex blocks
//!   (Packard & Doyle 1993, the section on the power algorithm: alignment conditions b = Qa, z = Qᴴw)
//!   extended to real blocks in the manner of Young & Doyle 1997 ("A lower bound for the mixed
//!   μ problem", IEEE TAC 42(1)): a real q_i ∈ [−1, 1] is moved by Re(w_iᴴ a_i), which is zero
//!   at an interior stationary point and has the sign of q_i at a vertex. Each iterate gives a
//!   structured Q; an eigenvalue λ of MQ (real if there are real blocks) gives
//!   Δ = Q e^{−j arg λ}/|λ| with det(I − MΔ) = 0, so μ ≥ 1/σ̄(Δ). The returned Δ is checked:
//!   `residual` = σ_min(I − MΔ).

use crate::blocks::{BlockKind, BlockStructure};
use crate::error::{Result, RobustError};
use crate::herm::{chol, congruence, fro, lambda_max, scaled, sigma_max, sigma_min};
use crate::lmi::{lmi_pair, Feasibility, Lmi};
use crate::mu_fast::fast_complex_upper;
use faer::{Mat, MatRef};
use num_complex::Complex64 as C64;
use teleop_lti::scale::ldexp;

/// Options of [`mu`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MuOptions {
    /// Relative tolerance of the bisection on the upper bound: stop when
    /// (β_hi − β_lo) ≤ tol · β_hi, where β_lo is the best lower bound on the LMI optimum.
    pub tol: f64,
    /// Optimise the D,G scalings (true) or stop at Osborne balancing (false; cheaper, looser).
    pub optimise_upper: bool,
    /// Use G scalings for real blocks (the mixed bound); false gives the complex bound.
    pub use_g: bool,
    /// Number of starts of the power iteration.
    pub lower_starts: usize,
    /// Iterations per start of the power iteration.
    pub lower_iterations: usize,
    /// Newton steps allowed per feasibility test of the LMI.
    pub max_newton: usize,
    /// Minimise σ̄(D^{1/2} M D^{-1/2}) by BFGS (the private `mu_fast` module) before, or for a
    /// structure without G scalings instead of, the LMI bisection. Default true; false runs
    /// the barrier LMI from the Osborne start (the reference method, much slower).
    pub fast_complex: bool,
    /// BFGS iterations allowed to the fast complex bound.
    pub fast_iterations: usize,
    /// The fast complex bound stops once it is within this relative distance of the lower
    /// bound (then it is within as much of μ itself). Default 1e-5.
    pub fast_tol: f64,
}

impl Default for MuOptions {
    fn default() -> Self {
        MuOptions {
            tol: 1e-6,
            optimise_upper: true,
            use_g: true,
            lower_starts: 4,
            lower_iterations: 200,
            max_newton: 400,
            fast_complex: true,
            fast_iterations: 200,
            fast_tol: 1e-5,
        }
    }
}

/// The scalings of an upper bound: per block, D_i (Hermitian r_i × r_i positive definite for a
/// repeated scalar, 1 × 1 positive for a full block) and G_i (Hermitian r_i × r_i for a real
/// block, 0 × 0 otherwise). They certify `Mᴴ D_z M + j(G̃M − MᴴG̃ᴴ) − upper² D_w ⪯ 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scalings {
    /// D_i per block.
    pub d: Vec<Mat<C64>>,
    /// G_i per block (empty for complex blocks).
    pub g: Vec<Mat<C64>>,
}

/// An upper bound with its certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct UpperBound {
    /// μ ≤ value.
    pub value: f64,
    /// The D,G scalings that prove it.
    pub scalings: Scalings,
    /// Largest eigenvalue of `Mᴴ D_z M + j(G̃M − MᴴG̃ᴴ) − value² D_w` (≤ 0), recomputed from
    /// `scalings`, relative to the Frobenius norm of its terms.
    pub lmi_max_eig: f64,
    /// Osborne-balanced bound σ̄(D M D⁻¹) before optimisation.
    pub osborne: f64,
}

/// A lower bound with the destabilising perturbation.
#[derive(Debug, Clone, PartialEq)]
pub struct LowerBound {
    /// μ ≥ value.
    pub value: f64,
    /// Δ in the block structure (Σp × Σq) with σ̄(Δ) = 1/value and det(I − MΔ) ≈ 0; `None`
    /// when no destabilising Δ was found (value 0).
    pub delta: Option<Mat<C64>>,
    /// σ_min(I − MΔ) (0 for an exact singular Δ); NaN without Δ.
    pub residual: f64,
}

/// Both bounds of μ.
#[derive(Debug, Clone, PartialEq)]
pub struct MuBounds {
    /// μ ≤ upper.
    pub upper: f64,
    /// μ ≥ lower.
    pub lower: f64,
    /// The upper bound's certificate.
    pub upper_bound: UpperBound,
    /// The lower bound's perturbation.
    pub lower_bound: LowerBound,
}

impl MuBounds {
    /// upper − lower (≥ 0).
    pub fn gap(&self) -> f64 {
        (self.upper - self.lower).max(0.0)
    }

    /// (upper − lower)/upper, 0 when upper = 0.
    pub fn relative_gap(&self) -> f64 {
        if self.upper > 0.0 {
            self.gap() / self.upper
        } else {
            0.0
        }
    }
}

fn check_input(m: MatRef<'_, C64>, s: &BlockStructure) -> Result<()> {
    s.check_matrix(m.nrows(), m.ncols())?;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !(v.re.is_finite() && v.im.is_finite()) {
                return Err(RobustError::Invalid(format!(
                    "matrix entry ({}, {}) is not finite",
                    i + 1,
                    j + 1
                )));
            }
        }
    }
    Ok(())
}

/// Upper and lower bounds of μ_Δ(M). `m` is (Σ q_i) × (Σ p_i) for the structure `s`.
pub fn mu(m: MatRef<'_, C64>, s: &BlockStructure, opts: &MuOptions) -> Result<MuBounds> {
    mu_from(m, s, opts, None)
}

/// The upper bound alone (see the module docs).
pub fn upper_bound(m: MatRef<'_, C64>, s: &BlockStructure, opts: &MuOptions) -> Result<UpperBound> {
    check_input(m, s)?;
    let k = entry_exponent(m);
    upper_bound_unchecked(ldexp_mat(m, -k).as_ref(), s, opts, 0.0, None, None)?.gain_scaled(k)
}

/// The lower bound alone (see the module docs).
pub fn lower_bound(m: MatRef<'_, C64>, s: &BlockStructure, opts: &MuOptions) -> Result<LowerBound> {
    check_input(m, s)?;
    Ok(lower_bound_unchecked(m, s, opts).0)
}

/// The smallest β (up to a rounding margin) for which the given scalings satisfy
/// `Mᴴ D_z M + j(G̃M − MᴴG̃ᴴ) − β² D_w ⪯ 0`, with the largest eigenvalue of that matrix
/// (relative to the size of its terms). `None` if D_w is not positive definite.
///
/// β² is the largest eigenvalue of L⁻¹ A L⁻ᴴ with D_w = L Lᴴ; β is then raised until the
/// inequality, formed and diagonalised afresh, has its largest eigenvalue below
/// −16 n ε (‖A‖_F + β²‖D_w‖_F), so that the certificate survives the rounding of its own
/// check.
pub fn verify_scalings(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    sc: &Scalings,
) -> Option<(f64, f64)> {
    let (a, b) = lmi_pair(m, s, &sc.d, &sc.g);
    let l = chol(b.as_ref())?;
    for (i, blk) in s.blocks().iter().enumerate() {
        if blk.is_scalar() {
            chol(sc.d[i].as_ref())?;
        } else if sc.d[i][(0, 0)].re.is_nan() || sc.d[i][(0, 0)].re <= 0.0 {
            return None;
        }
    }
    let lam = lambda_max(congruence(&l, a.as_ref()).as_ref());
    if !lam.is_finite() {
        return None;
    }
    // the exact β almost never passes the margin below: start just above it (1e-12 relative,
    // then 4×, 16×, … until the check passes)
    let mut beta = lam.max(0.0).sqrt() * (1.0 + 1e-12);
    let n = a.nrows() as f64;
    let (na, nb) = (fro(a.as_ref()), fro(b.as_ref()));
    let mut bump = 4e-12;
    for _ in 0..80 {
        let f = &a - scaled(&b, C64::new(beta * beta, 0.0));
        let e = lambda_max(f.as_ref());
        let margin = 16.0 * n * f64::EPSILON * (na + beta * beta * nb);
        if e <= -margin {
            return Some((beta, e / (na + beta * beta * nb).max(f64::MIN_POSITIVE)));
        }
        beta = if beta > 0.0 {
            beta * (1.0 + bump)
        } else {
            (margin / nb.max(f64::MIN_POSITIVE))
                .sqrt()
                .max(f64::MIN_POSITIVE)
        };
        bump *= 4.0;
    }
    None
}

/// Norm of block (i, j) of M: rows of z-block i, columns of w-block j.
fn block_norms(m: MatRef<'_, C64>, s: &BlockStructure) -> Vec<Vec<f64>> {
    let k = s.len();
    let mut out = vec![vec![0.0; k]; k];
    for (i, bi) in s.blocks().iter().enumerate() {
        for (j, bj) in s.blocks().iter().enumerate() {
            let sub = m.submatrix(s.z_offset(i), s.w_offset(j), bi.cols, bj.rows);
            out[i][j] = fro(sub);
        }
    }
    out
}

/// Osborne balancing of the block-norm matrix: scalars d_i minimising Σ (d_i/d_j)² ‖M_ij‖²
/// (Osborne 1960), by the cyclic update d_i⁴ = Σ_j ‖M_ji‖² d_j² / Σ_j ‖M_ij‖² d_j⁻².
/// Returns the LMI scalings D_i = d_i² I.
fn osborne(m: MatRef<'_, C64>, s: &BlockStructure) -> Vec<Mat<C64>> {
    let b = block_norms(m, s);
    let k = s.len();
    let mut d = vec![1.0f64; k];
    for _ in 0..100 {
        let mut change = 0.0f64;
        for i in 0..k {
            let (mut num, mut den) = (0.0, 0.0);
            for j in 0..k {
                if j != i {
                    num += b[j][i] * b[j][i] * d[j] * d[j];
                    den += b[i][j] * b[i][j] / (d[j] * d[j]);
                }
            }
            if num > 0.0 && den > 0.0 {
                let new = (num / den).powf(0.25).clamp(1e-8, 1e8);
                change = change.max((new / d[i]).ln().abs());
                d[i] = new;
            }
        }
        // keep the geometric mean at 1
        let g = (d.iter().map(|v| v.ln()).sum::<f64>() / k as f64).exp();
        d.iter_mut().for_each(|v| *v /= g);
        if change < 1e-6 {
            break;
        }
    }
    s.blocks()
        .iter()
        .zip(&d)
        .map(|(blk, &di)| {
            let r = if blk.is_scalar() { blk.rows } else { 1 };
            Mat::from_fn(r, r, |a, c| {
                C64::new(if a == c { di * di } else { 0.0 }, 0.0)
            })
        })
        .collect()
}

fn empty_g(s: &BlockStructure) -> Vec<Mat<C64>> {
    vec![Mat::<C64>::zeros(0, 0); s.len()]
}

/// Both bounds, the upper bound's search started from the better (by σ̄) of Osborne's
/// balancing and the scalings `start` (e.g. those of a neighbouring frequency).
pub(crate) fn mu_from(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    opts: &MuOptions,
    start: Option<&Scalings>,
) -> Result<MuBounds> {
    check_input(m, s)?;
    let k = entry_exponent(m);
    if k == 0 {
        return mu_unit(m, s, opts, start);
    }
    let start = start.map(|st| st.gain_scaled(-k));
    let r = mu_unit(ldexp_mat(m, -k).as_ref(), s, opts, start.as_ref())?;
    let lower_bound = r.lower_bound.gain_scaled(m, k);
    let upper_bound = r.upper_bound.gain_scaled(k)?;
    Ok(MuBounds {
        upper: upper_bound.value,
        lower: lower_bound.value.min(upper_bound.value),
        upper_bound,
        lower_bound,
    })
}

/// The exponent `k` of the exact scale `2^k ≈ max |m_ij|` (0 for a zero matrix, or when the
/// entries are already of order one).
///
/// μ is homogeneous, `μ(αM) = αμ(M)` (Packard & Doyle 1993, the definition: `Δ` for `αM` is
/// `Δ/α`), so [`mu`] and [`upper_bound`] work on `2^{−k}M`, whose entries are of order one,
/// and scale back: bounds by `2^k`, `Δ` by `2^{−k}`, `G` by `2^k`, `D` unchanged. The
/// tolerances inside (the LMI, the eigenvalue check's margin) are then relative, and neither
/// a matrix of size 1e-200 (whose squares underflow) nor one of size 1e200 loses its bounds.
fn entry_exponent(m: MatRef<'_, C64>) -> i32 {
    let amax = (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| m[(i, j)].re.abs().max(m[(i, j)].im.abs()))
        .fold(0.0f64, f64::max);
    if amax > 0.0 && !(0.25..=4.0).contains(&amax) {
        amax.log2().round() as i32
    } else {
        0
    }
}

/// `2^e M`, exactly (barring subnormal entries).
fn ldexp_mat(m: MatRef<'_, C64>, e: i32) -> Mat<C64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| {
        let v = m[(i, j)];
        C64::new(ldexp(v.re, e), ldexp(v.im, e))
    })
}

impl Scalings {
    /// The scalings of `2^e M` from those of `M`: D unchanged, G times `2^e`.
    fn gain_scaled(&self, e: i32) -> Scalings {
        Scalings {
            d: self.d.clone(),
            g: self.g.iter().map(|g| ldexp_mat(g.as_ref(), e)).collect(),
        }
    }
}

impl UpperBound {
    /// The bound of `2^e M` from that of `M`; an error when it leaves the `f64` range.
    fn gain_scaled(self, e: i32) -> Result<UpperBound> {
        let value = ldexp(self.value, e);
        if !value.is_finite() {
            return Err(RobustError::Numerical(format!(
                "the upper bound of mu is about 2^{}, beyond the double-precision range",
                self.value.log2().round() as i64 + i64::from(e)
            )));
        }
        Ok(UpperBound {
            value,
            scalings: self.scalings.gain_scaled(e),
            lmi_max_eig: self.lmi_max_eig,
            osborne: ldexp(self.osborne, e),
        })
    }
}

impl LowerBound {
    /// The bound of `m = 2^e M` from that of `M` (Δ divided by `2^e`; the residual recomputed
    /// with `m`).
    fn gain_scaled(self, m: MatRef<'_, C64>, e: i32) -> LowerBound {
        let delta = self.delta.map(|d| ldexp_mat(d.as_ref(), -e));
        let residual = match &delta {
            Some(d) => residual(m, d),
            None => self.residual,
        };
        LowerBound {
            value: ldexp(self.value, e),
            delta,
            residual,
        }
    }
}

/// [`mu_from`] for a checked matrix of entries of order one.
fn mu_unit(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    opts: &MuOptions,
    start: Option<&Scalings>,
) -> Result<MuBounds> {
    let (lower, sigma_m) = lower_bound_unchecked(m, s, opts);
    let upper = upper_bound_unchecked(m, s, opts, lower.value, start, sigma_m)?;
    Ok(MuBounds {
        upper: upper.value,
        lower: lower.value.min(upper.value),
        upper_bound: upper,
        lower_bound: lower,
    })
}

/// The certificate of μ ≤ σ̄(M): D_i = I for every block (no G), with its verified bound and
/// relative eigenvalue, or `None` if it does not verify (Mᴴ M overflows).
fn identity_certificate(m: MatRef<'_, C64>, s: &BlockStructure) -> Option<(Scalings, f64, f64)> {
    let d = s
        .blocks()
        .iter()
        .map(|b| {
            let r = if b.is_scalar() { b.rows } else { 1 };
            Mat::from_fn(r, r, |a, c| C64::new(if a == c { 1.0 } else { 0.0 }, 0.0))
        })
        .collect();
    let eye = Scalings { d, g: empty_g(s) };
    verify_scalings(m, s, &eye).map(|(b, e)| (eye, b, e))
}

/// The upper bound. `sigma_m`: σ̄(M) if the caller has it (else it is computed when needed):
/// the result never exceeds the verified bound of D = I, σ̄(M) up to the verification's
/// rounding margin (about 1e-12 relative).
fn upper_bound_unchecked(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    opts: &MuOptions,
    lower_hint: f64,
    start: Option<&Scalings>,
    sigma_m: Option<f64>,
) -> Result<UpperBound> {
    let ub = upper_bound_search(m, s, opts, lower_hint, start)?;
    // D = I is always a candidate: keep the bound at or below the certified σ̄(M)
    let sm = sigma_m.unwrap_or_else(|| sigma_max(m));
    // (also when σ̄(M) is NaN: an SVD that failed)
    if ub.value > sm || sm.is_nan() {
        if let Some((eye, b, e)) = identity_certificate(m, s) {
            if b < ub.value {
                return Ok(UpperBound {
                    value: b,
                    scalings: eye,
                    lmi_max_eig: e,
                    osborne: ub.osborne,
                });
            }
        }
    }
    Ok(ub)
}

/// The verified bound of Osborne's scalings `d0`, or of D = I if those do not verify; an error
/// if neither does (which needs an overflow in Mᴴ D M: the entries of M are finite).
fn verified_start(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    d0: Vec<Mat<C64>>,
) -> Result<(Scalings, f64, f64)> {
    let osb = Scalings {
        d: d0,
        g: empty_g(s),
    };
    if let Some((b, e)) = verify_scalings(m, s, &osb) {
        return Ok((osb, b, e));
    }
    identity_certificate(m, s).ok_or_else(|| {
        RobustError::Numerical(
            "no upper bound of mu could be certified: neither Osborne's scalings nor D = I \
             passed the eigenvalue check (M^H M overflows or the eigenvalue solver failed)"
                .into(),
        )
    })
}

fn upper_bound_search(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    opts: &MuOptions,
    lower_hint: f64,
    start: Option<&Scalings>,
) -> Result<UpperBound> {
    let d0 = osborne(m, s);
    let use_g = opts.use_g && s.has_real();
    // (scalings, verified bound, relative eigenvalue, σ̄ at Osborne's scalings)
    let mut fast_done: Option<(Scalings, f64, f64, f64)> = None;
    let mut fast_fallback: Option<(Scalings, f64, f64)> = None;
    if opts.optimise_upper && opts.fast_complex {
        let warm = start
            .filter(|st| st.d.len() == s.len())
            .map(|st| st.d.as_slice());
        let stop_at = lower_hint * (1.0 + opts.fast_tol.max(opts.tol));
        // σ̄ at Osborne's scalings is evaluated by the fast bound itself; Osborne's
        // certificate is formed only when the optimised one does not beat that σ̄
        let fast = fast_complex_upper(m, s, &d0, warm, opts.fast_iterations, stop_at, None);
        if let Some(fu) = fast {
            let cand = Scalings {
                d: fu.d,
                g: empty_g(s),
            };
            if let Some((b, e)) = verify_scalings(m, s, &cand) {
                if !fu.improved {
                    // the candidate is Osborne's D itself (through θ and back)
                    fast_done = Some((cand, b, e, b));
                } else if b <= fu.sigma0 {
                    fast_done = Some((cand, b, e, fu.sigma0));
                } else {
                    fast_fallback = Some((cand, b, e));
                }
            }
        }
    }
    let (mut best, mut hi, mut eig, osb) = match fast_done {
        Some(x) => x,
        None => {
            let (sc, b, e) = verified_start(m, s, d0)?;
            match fast_fallback {
                Some((c, bf, ef)) if bf < b => (c, bf, ef, b),
                _ => (sc, b, e, b),
            }
        }
    };
    if opts.optimise_upper && opts.fast_complex && !use_g {
        return Ok(UpperBound {
            value: hi,
            scalings: best,
            lmi_max_eig: eig,
            osborne: osb,
        });
    }
    let scale = hi;
    if !opts.optimise_upper || hi == 0.0 || hi - lower_hint <= opts.tol * hi {
        return Ok(UpperBound {
            value: hi,
            scalings: best,
            lmi_max_eig: eig,
            osborne: osb,
        });
    }
    // work on M / scale so that the bounds are O(1); G scales with the matrix
    let mn = Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] / scale);
    let lmi = Lmi::new(mn.as_ref(), s, use_g);
    let mut x = lmi.unknowns_of(&best.d);
    let mut lo = (lower_hint / scale).clamp(0.0, 1.0);
    let mut hi_n = 1.0f64;
    let mut iters = 0;
    while hi_n - lo > opts.tol * hi_n && iters < 60 {
        iters += 1;
        let mid = 0.5 * (lo + hi_n);
        match lmi.feasibility(mid * mid, &x, opts.max_newton) {
            Feasibility::Feasible(xf) => {
                let (d, g) = lmi.scalings(&xf, s.len());
                let g = g
                    .into_iter()
                    .map(|gi| scaled(&gi, C64::new(scale, 0.0)))
                    .collect();
                let cand = Scalings { d, g };
                // only the re-verified value counts as a bound
                if let Some((b, e)) = verify_scalings(m, s, &cand) {
                    if b < hi {
                        hi = b;
                        eig = e;
                        best = cand;
                    }
                }
                x = xf;
                hi_n = hi_n.min(mid).min(hi / scale);
            }
            Feasibility::Infeasible | Feasibility::Undecided => lo = mid,
        }
    }
    Ok(UpperBound {
        value: hi,
        scalings: best,
        lmi_max_eig: eig,
        osborne: osb,
    })
}

/// Deterministic pseudo-random numbers in [−1, 1) (a 64-bit LCG), for the starts of the
/// power iteration.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn norm(v: &[C64]) -> f64 {
    v.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt()
}

fn dot(a: &[C64], b: &[C64]) -> C64 {
    // aᴴ b
    a.iter().zip(b).map(|(x, y)| x.conj() * y).sum()
}

/// y = M x into a buffer.
fn matvec_into(m: MatRef<'_, C64>, x: &[C64], y: &mut [C64]) {
    y.iter_mut().for_each(|v| *v = C64::new(0.0, 0.0));
    for (j, &xj) in x.iter().enumerate() {
        let col = m.col(j);
        for (i, yi) in y.iter_mut().enumerate() {
            *yi += col[i] * xj;
        }
    }
}

/// y = Mᴴ x into a buffer.
fn matvec_h_into(m: MatRef<'_, C64>, x: &[C64], y: &mut [C64]) {
    for (j, yj) in y.iter_mut().enumerate() {
        let col = m.col(j);
        *yj = (0..x.len()).map(|i| col[i].conj() * x[i]).sum();
    }
}

/// The structured Q of [`build_q`] aligned with (a, w) applied block by block without forming
/// it: `adjoint` gives z = Qᴴ w (a full block a_i ‖w_i‖/‖a_i‖, a complex scalar conj(φ_i) w_i, a
/// real q_i w_i; into the z-space), otherwise b = Q a (w_i ‖a_i‖/‖w_i‖, φ_i a_i, q_i a_i; into
/// the w-space), with φ_i = a_iᴴw_i/|a_iᴴw_i|.
fn apply_aligned(
    s: &BlockStructure,
    a: &[C64],
    w: &[C64],
    q: &[f64],
    adjoint: bool,
    out: &mut [C64],
) {
    let mut ri = 0;
    for (i, b) in s.blocks().iter().enumerate() {
        let (wo, zo) = (s.w_offset(i), s.z_offset(i));
        let ai = &a[zo..zo + b.cols];
        let wi = &w[wo..wo + b.rows];
        // the vector Q (or Qᴴ) acts on, and the output block
        let (src, oi) = if adjoint {
            (wi, &mut out[zo..zo + b.cols])
        } else {
            (ai, &mut out[wo..wo + b.rows])
        };
        match b.kind {
            BlockKind::ComplexFull => {
                let (na, nw) = (norm(ai), norm(wi));
                if na > 0.0 && nw > 0.0 {
                    let (v, f) = if adjoint {
                        (ai, nw / na)
                    } else {
                        (wi, na / nw)
                    };
                    for (o, x) in oi.iter_mut().zip(v) {
                        *o = x * f;
                    }
                } else {
                    oi.iter_mut().for_each(|x| *x = C64::new(0.0, 0.0));
                    oi[0] = src[0];
                }
            }
            BlockKind::ComplexScalar => {
                let xi = dot(ai, wi);
                let r = xi.norm_sqr().sqrt();
                let ph = if r > 0.0 { xi / r } else { C64::new(1.0, 0.0) };
                let ph = if adjoint { ph.conj() } else { ph };
                for (o, x) in oi.iter_mut().zip(src) {
                    *o = ph * x;
                }
            }
            BlockKind::RealScalar => {
                for (o, x) in oi.iter_mut().zip(src) {
                    *o = x * q[ri];
                }
                ri += 1;
            }
        }
    }
}

/// The structured Q (Σp × Σq) of the alignment conditions for vectors a (z-space) and
/// w (w-space), with the real parameters `q`.
fn build_q(s: &BlockStructure, a: &[C64], w: &[C64], q: &[f64]) -> Mat<C64> {
    let mut out = Mat::<C64>::zeros(s.delta_rows(), s.delta_cols());
    let mut ri = 0;
    for (i, b) in s.blocks().iter().enumerate() {
        let (wo, zo) = (s.w_offset(i), s.z_offset(i));
        let ai = &a[zo..zo + b.cols];
        let wi = &w[wo..wo + b.rows];
        match b.kind {
            BlockKind::ComplexFull => {
                let (na, nw) = (norm(ai), norm(wi));
                if na > 0.0 && nw > 0.0 {
                    for r in 0..b.rows {
                        for c in 0..b.cols {
                            out[(wo + r, zo + c)] = wi[r] * ai[c].conj() / (na * nw);
                        }
                    }
                } else {
                    out[(wo, zo)] = C64::new(1.0, 0.0);
                }
            }
            BlockKind::ComplexScalar => {
                let xi = dot(ai, wi);
                let ph = if xi.norm() > 0.0 {
                    xi / xi.norm()
                } else {
                    C64::new(1.0, 0.0)
                };
                for r in 0..b.rows {
                    out[(wo + r, zo + r)] = ph;
                }
            }
            BlockKind::RealScalar => {
                for r in 0..b.rows {
                    out[(wo + r, zo + r)] = C64::new(q[ri], 0.0);
                }
                ri += 1;
            }
        }
    }
    out
}

/// σ̄ of a block-diagonal Δ = cQ with Q from [`build_q`], block by block: a scalar block
/// δI has σ̄ = |δ|, and Q's full blocks are rank one (w_i a_iᴴ/(‖a_i‖‖w_i‖), or a single unit
/// entry), whose σ̄ is the Frobenius norm.
fn structured_norm(s: &BlockStructure, delta: &Mat<C64>) -> f64 {
    let mut out = 0.0f64;
    for (i, b) in s.blocks().iter().enumerate() {
        let (wo, zo) = (s.w_offset(i), s.z_offset(i));
        let v = if b.is_scalar() {
            delta[(wo, zo)].norm()
        } else {
            fro(delta.as_ref().submatrix(wo, zo, b.rows, b.cols))
        };
        out = out.max(v);
    }
    out
}

/// Turn a structured Q into a destabilising Δ through an eigenvalue of MQ; returns
/// (1/σ̄(Δ), Δ) (the residual σ_min(I − MΔ) is [`residual`], computed for the best Δ only).
fn candidate(m: MatRef<'_, C64>, s: &BlockStructure, q: &Mat<C64>) -> Option<(f64, Mat<C64>)> {
    let mq = m * q;
    let ev = mq.eigenvalues().ok()?;
    let real = s.has_real();
    let mut best: Option<C64> = None;
    for l in ev {
        let l = C64::new(l.re, l.im);
        if l.norm().is_nan() || l.norm() <= 0.0 || !l.re.is_finite() || !l.im.is_finite() {
            continue;
        }
        if real && l.im.abs() > 1e-9 * l.norm() {
            continue;
        }
        if best.is_none_or(|b| l.norm() > b.norm()) {
            best = Some(l);
        }
    }
    delta_of(s, q, best?)
}

/// Δ = Q/λ for an eigenvalue λ of MQ (for real blocks λ is real: Q / Re λ keeps them real),
/// with 1/σ̄(Δ).
fn delta_of(s: &BlockStructure, q: &Mat<C64>, lam: C64) -> Option<(f64, Mat<C64>)> {
    let factor = if s.has_real() {
        C64::new(1.0 / lam.re, 0.0)
    } else {
        lam.inv()
    };
    let delta = scaled(q, factor);
    let sn = structured_norm(s, &delta);
    if sn.is_nan() || sn <= 0.0 {
        return None;
    }
    Some((1.0 / sn, delta))
}

/// An eigenvalue of the square B near λ₀, with eigenvector near x₀, by Rayleigh-quotient
/// iteration (Golub & Van Loan 2013, Sec. 8.2.3; locally quadratic for a simple eigenvalue):
/// x ← (B − λI)⁻¹x/‖·‖, λ ← xᴴBx, until ‖Bx − λx‖ ≤ 4nε‖B‖_F or B − λI is singular to
/// rounding (a pivot below ε‖B‖_F in Gaussian elimination with partial pivoting). `None` if
/// neither happens within five steps.
fn refine_eigenvalue(b: &Mat<C64>, x0: &[C64], lam0: C64) -> Option<C64> {
    let n = b.nrows();
    let bn = fro(b.as_ref());
    let nx = norm(x0);
    if !(bn > 0.0 && bn.is_finite() && nx > 0.0 && nx.is_finite()) {
        return None;
    }
    let zero = C64::new(0.0, 0.0);
    let mut x: Vec<C64> = x0.iter().map(|v| v / nx).collect();
    let mut lam = lam0;
    let mut bx = vec![zero; n];
    let mut lu = vec![zero; n * n];
    for _ in 0..5 {
        matvec_into(b.as_ref(), &x, &mut bx);
        let res = bx
            .iter()
            .zip(&x)
            .map(|(p, q)| (p - lam * q).norm_sqr())
            .sum::<f64>()
            .sqrt();
        if res <= 4.0 * n as f64 * f64::EPSILON * bn {
            return Some(lam);
        }
        // (B − λI) y = x by Gaussian elimination with partial pivoting (row-major copy)
        for i in 0..n {
            for j in 0..n {
                lu[i * n + j] = b[(i, j)] - if i == j { lam } else { zero };
            }
        }
        let mut y = x.clone();
        for c in 0..n {
            let p = (c..n)
                .max_by(|&i, &j| {
                    lu[i * n + c]
                        .norm_sqr()
                        .total_cmp(&lu[j * n + c].norm_sqr())
                })
                .unwrap_or(c);
            if lu[p * n + c].norm_sqr().sqrt() <= f64::EPSILON * bn {
                return Some(lam);
            }
            if p != c {
                for j in 0..n {
                    lu.swap(p * n + j, c * n + j);
                }
                y.swap(p, c);
            }
            let piv = lu[c * n + c];
            for i in c + 1..n {
                let f = lu[i * n + c] / piv;
                if f != zero {
                    for j in c..n {
                        let v = lu[c * n + j];
                        lu[i * n + j] -= f * v;
                    }
                    let yc = y[c];
                    y[i] -= f * yc;
                }
            }
        }
        for i in (0..n).rev() {
            let mut v = y[i];
            for j in i + 1..n {
                v -= lu[i * n + j] * y[j];
            }
            y[i] = v / lu[i * n + i];
        }
        let ny = norm(&y);
        if !(ny > 0.0 && ny.is_finite()) {
            return None;
        }
        x.iter_mut().zip(&y).for_each(|(a, b)| *a = b / ny);
        matvec_into(b.as_ref(), &x, &mut bx);
        lam = dot(&x, &bx);
    }
    None
}

/// σ_min(I − MΔ): zero (to rounding) when Δ destabilises the loop.
fn residual(m: MatRef<'_, C64>, delta: &Mat<C64>) -> f64 {
    let n = m.nrows();
    let md = m * delta;
    let imd = Mat::from_fn(n, n, |i, j| {
        C64::new(if i == j { 1.0 } else { 0.0 }, 0.0) - md[(i, j)]
    });
    sigma_min(imd.as_ref())
}

/// The lower bound, and σ̄(M) when it was computed (for the upper bound's D = I candidate).
///
/// Each start's power iteration ends with a structured Q whose eigenvalue of MQ is estimated
/// by the Rayleigh quotient λ ≈ aᴴMQa at the iteration's vector a (‖a‖ = 1; at a fixed point
/// of the iteration MQa = λa exactly). The starts are taken in decreasing order of |λ|; for
/// a complex structure λ is refined to an eigenvalue of MQ to rounding by Rayleigh-quotient
/// iteration (the eigenvalue problem of MQ only if that fails), and the starts after the
/// first that yields a Δ are skipped unless their estimate is within 1e-6 of the best; with
/// real blocks every start's MQ has its eigenvalue problem solved (its real eigenvalues give
/// the Δ). Δ = Q/λ is exact for the λ used: det(I − MΔ) = 0 to rounding, reported as the
/// residual σ_min(I − MΔ).
fn lower_bound_unchecked(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    opts: &MuOptions,
) -> (LowerBound, Option<f64>) {
    // entries so large (or small) that squares overflow (underflow): work on 2^k M, which is
    // exact, and scale back (Δ of M is 2^k times Δ of 2^k M)
    let amax = (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| m[(i, j)].re.abs().max(m[(i, j)].im.abs()))
        .fold(0.0f64, f64::max);
    if amax > 0.0 && !(1e-150..=1e150).contains(&amax) {
        let c = 2f64.powi(-(amax.log2().round() as i32));
        let ms = Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * c);
        let (mut lb, sm) = lower_bound_scaled(ms.as_ref(), s, opts);
        lb.value /= c;
        if let Some(d) = lb.delta.as_mut() {
            *d = scaled(d, C64::new(c, 0.0));
            lb.residual = residual(m, d);
        }
        return (lb, sm.map(|v| v / c));
    }
    lower_bound_scaled(m, s, opts)
}

/// [`lower_bound_unchecked`] for a matrix of moderate entries.
fn lower_bound_scaled(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    opts: &MuOptions,
) -> (LowerBound, Option<f64>) {
    let nreal = s
        .blocks()
        .iter()
        .filter(|b| b.kind == BlockKind::RealScalar)
        .count();
    let (nw, nz) = (s.delta_rows(), s.delta_cols());
    let mut best = LowerBound {
        value: 0.0,
        delta: None,
        residual: f64::NAN,
    };
    if fro(m) == 0.0 {
        return (best, Some(0.0));
    }
    let mut rng = Lcg(0x5eed_1234_abcd_0001);
    // first start: the top right singular vector of M
    let top = crate::herm::top_right_singular_vector(m);
    let sigma_m = top.as_ref().map(|t| t.0);
    let v0: Option<Vec<C64>> = top.map(|t| t.1);
    // (|λ| estimate, Q, the iteration's a, the estimate λ = aᴴMQa) per start
    let mut qs: Vec<(f64, Mat<C64>, Vec<C64>, C64)> = Vec::with_capacity(opts.lower_starts.max(1));
    let mut qa = vec![C64::new(0.0, 0.0); nw];
    // the step at which the iteration stops: complex structures refine the eigenvalue of MQ
    // afterwards (a step of 1e-8 loses nothing), real ones need the eigenvalue real to 1e-9
    // relative, which only a tighter fixed point gives
    let stop = if nreal > 0 { 1e-11 } else { 1e-8 };
    let mut mqa = vec![C64::new(0.0, 0.0); nz];
    for start in 0..opts.lower_starts.max(1) {
        let mut b: Vec<C64> = match (&v0, start) {
            (Some(v), 0) => v.clone(),
            _ => (0..nw).map(|_| C64::new(rng.next(), rng.next())).collect(),
        };
        let nb = norm(&b);
        if nb.is_nan() || nb <= 0.0 {
            continue;
        }
        b.iter_mut().for_each(|x| *x /= nb);
        let mut w = b.clone();
        let mut q: Vec<f64> = (0..nreal)
            .map(|_| if start == 0 { 1.0 } else { rng.next() })
            .collect();
        let mut a = vec![C64::new(0.0, 0.0); nz];
        let mut z = vec![C64::new(0.0, 0.0); nz];
        let mut wn = vec![C64::new(0.0, 0.0); nw];
        let mut bn = vec![C64::new(0.0, 0.0); nw];
        for _ in 0..opts.lower_iterations {
            matvec_into(m, &b, &mut a);
            let na = norm(&a);
            if na.is_nan() || na <= 0.0 {
                break;
            }
            a.iter_mut().for_each(|x| *x /= na);
            // z = Qᴴ w for the Q aligned with (a, w_old)
            apply_aligned(s, &a, &w, &q, true, &mut z);
            matvec_h_into(m, &z, &mut wn);
            let nwn = norm(&wn);
            if nwn.is_nan() || nwn <= 0.0 {
                break;
            }
            wn.iter_mut().for_each(|x| *x /= nwn);
            // real parameters: move by Re(w_iᴴ a_i), Young–Doyle stationarity
            let mut ri = 0;
            for (i, blk) in s.blocks().iter().enumerate() {
                if blk.kind == BlockKind::RealScalar {
                    let (wo, zo) = (s.w_offset(i), s.z_offset(i));
                    let ai = &a[zo..zo + blk.cols];
                    let wi = &wn[wo..wo + blk.rows];
                    let den = norm(ai) * norm(wi);
                    if den > 0.0 {
                        q[ri] = (q[ri] + dot(wi, ai).re / den).clamp(-1.0, 1.0);
                    }
                    ri += 1;
                }
            }
            // b = Q a for the Q aligned with (a, w_new)
            apply_aligned(s, &a, &wn, &q, false, &mut bn);
            let nbn = norm(&bn);
            if nbn.is_nan() || nbn <= 0.0 {
                break;
            }
            bn.iter_mut().for_each(|x| *x /= nbn);
            let diff = bn
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).norm_sqr())
                .sum::<f64>()
                .sqrt();
            std::mem::swap(&mut b, &mut bn);
            std::mem::swap(&mut w, &mut wn);
            if diff < stop {
                break;
            }
        }
        let qm = build_q(s, &a, &w, &q);
        matvec_into(qm.as_ref(), &a, &mut qa);
        matvec_into(m, &qa, &mut mqa);
        let lam = dot(&a, &mqa) / dot(&a, &a).re.max(f64::MIN_POSITIVE);
        let est = lam.norm();
        qs.push((if est.is_nan() { 0.0 } else { est }, qm, a.clone(), lam));
    }
    qs.sort_by(|x, y| y.0.total_cmp(&x.0));
    let top_est = qs.first().map_or(0.0, |x| x.0);
    for (k, (est, qm, a, lam)) in qs.iter().enumerate() {
        // (with real blocks every start is tried, as the estimate may be of a complex λ
        // while only MQ's real eigenvalues give a Δ)
        if k > 0 && best.delta.is_some() && !s.has_real() && *est < top_est * (1.0 - 1e-6) {
            break;
        }
        // complex structures: the eigenvalue the iteration converged to, refined to rounding
        // (a fixed point has MQa = λa); otherwise, or if that fails, the eigenvalues of MQ
        let refined = if s.has_real() {
            None
        } else {
            refine_eigenvalue(&(m * qm), a, *lam).and_then(|l| delta_of(s, qm, l))
        };
        if let Some((val, delta)) = refined.or_else(|| candidate(m, s, qm)) {
            if val > best.value {
                best = LowerBound {
                    value: val,
                    delta: Some(delta),
                    residual: f64::NAN,
                };
            }
        }
    }
    if let Some(d) = &best.delta {
        best.residual = residual(m, d);
    }
    (best, sigma_m)
}
