//! Frequency response of state-space systems by a Hessenberg reduction done once per system,
//! or for sweeps by a block-diagonal (modal) form.
//!
//! The transfer matrix of `ẋ = A x + B u, y = C x + D u` is `G(s) = C (sI − A)⁻¹ B + D`
//! (`z` in place of `s` for a sampled system). A dense solve costs O(n³) per point. Following
//! A. J. Laub, *Efficient multivariable frequency response computations*, IEEE Trans. Autom.
//! Control 26(2), 407–408, 1981 (see also his Algorithm 640, ACM TOMS 12(1), 26–33, 1986; the
//! method of SLICOT `TB05AD`, which python-control calls), we instead
//!
//! 1. balance `A` by a diagonal power-of-two similarity `A_b = T⁻¹ A T` (Parlett–Reinsch, see
//!    [`crate::linalg::balance`]; exact in floating point, it only shrinks ‖A‖ and therefore the
//!    backward error of everything that follows), with `B_b = T⁻¹ B`, `C_b = C T`;
//! 2. reduce `A_b` once to upper Hessenberg form by Householder reflections,
//!    `A_b = Q H Qᵀ`, `B̃ = Qᵀ B_b`, `C̃ = C_b Q` (O(n³), done once), so that
//!    `G(s) = C̃ (sI − H)⁻¹ B̃ + D` with the same `s`;
//! 3. at every point solve the Hessenberg system `(sI − H) X = B̃` by Gaussian elimination with
//!    partial pivoting, which only ever swaps adjacent rows: O(n²) work per point instead of
//!    O(n³).
//!
//! Step 3 is fused: the elimination produces the rows of `U` in `P(sI − H) = L U` one at a time,
//! and each row is used at once to advance `Z = C̃ U⁻¹` (forward substitution on `Zᵀ`) and to
//! accumulate `G − D = Z (L⁻¹ P B̃) = Σ_k z_k y_kᵀ`, so `U` is never stored. The work per point is
//! about `n²(1 + min(m, p))/2` complex multiply–adds; when there are more outputs than inputs the
//! dual system `(J Hᵀ J, J C̃ᵀ, B̃ᵀ J)` (J the reversal permutation, which keeps the Hessenberg
//! shape) is used and the result transposed. Two elimination steps share one pass over the
//! rows, and the inner loops are compiled for the widest SIMD instruction set the CPU offers
//! (AVX-512 or AVX2+FMA on x86-64, detected at run time, with fused multiply–adds).
//!
//! **Sweeps: the block-diagonal (modal) path.** For many points the `O(n²)` per point above
//! is replaced by `O(Σ_k n_k² · m)` (`O(n p m)` when all blocks are 1×1): `A` is
//! block-diagonalised once, `A = X diag(T_1, …, T_K) X⁻¹`, by its complex Schur form (computed
//! without forming the Schur vectors: the QR iteration's reflectors and rotations are applied
//! to `B` and `C` instead) and the
//! Sylvester decoupling of Bavely & Stewart (SIAM J. Numer. Anal. 16(2), 1979; MATLAB's
//! `bdschur`), merging eigenvalues whose decoupling would need a transform entry above 100, and
//! `G(s) = Σ_k C̃_k (sI − T_k)⁻¹ B̃_k + D` is evaluated per point (partial fractions for the
//! 1×1 blocks, vectorised over the eigenvalues). [`Ss::freqresp`] takes this path when the
//! set-up pays for itself (`points · (1 + min(m, p)) ≥ 12 n`, n ≥ 6) and the transform's
//! condition bound is `κ_F ≤ 10⁵`; [`FreqResp::for_points`] chooses the same way,
//! [`FreqResp::new`] is the Hessenberg path only. Exactness is kept point by point: each
//! modal evaluation carries a first-order error estimate (`Modal` documents the bound) and is
//! handed to the Hessenberg kernel when the estimate exceeds 1e-8 ‖G‖ or the point lies within
//! `64 n ε κ_F` (relative) of an eigenvalue of a 1×1 block, or where an upper bound of a merged
//! block's resolvent norm (by its comparison matrix) times that threshold reaches ½ — which
//! by Bauer–Fike covers every point the Hessenberg kernel rejects as singular (a merged,
//! clustered or defective block is nearly singular well away from its diagonal, hence the
//! resolvent test there): at and near poles the results, including
//! [`LtiError::Singular`](crate::LtiError::Singular), are those of the Hessenberg path. The
//! tests compare the two paths to 1e-10 relative on random, lightly damped, stiff, defective,
//! integrating and sampled systems.
//!
//! Two tiers: [`Ss::eval`] and [`Ss::freqresp`] allocate and are convenient;
//! [`FreqResp`] is built once and evaluates into a caller-provided matrix without allocating.
//!
//! **Poles on the evaluation point.** When `s` is (to working precision) an eigenvalue of `A`,
//! `sI − H` is singular and every function here returns
//! [`LtiError::Singular`](crate::LtiError::Singular) — never infinite or NaN entries. The test is
//! on the pivots of the elimination, measured as `|u|₁ = |Re u| + |Im u|` (within √2 of the
//! modulus): the point is rejected when some pivot satisfies `|u_kk|₁ ≤ n ε (‖H‖_F + |s|₁)`,
//! i.e. when `sI − H` is within a backward error of the working precision of a singular matrix
//! (with partial pivoting on a Hessenberg matrix ‖L‖₂ ≤ 2, so
//! `σ_min(sI − H) ≤ 2 min |u_kk|`). The reported `rcond` is `min_k |u_kk|₁ / (‖H‖_F + |s|₁)`.

use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::linalg::balance;
use crate::ss::Ss;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder::{
    apply_block_householder_sequence_on_the_right_in_place_scratch,
    apply_block_householder_sequence_on_the_right_in_place_with_conj,
    apply_block_householder_sequence_transpose_on_the_left_in_place_scratch,
    apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj,
};
use faer::{Conj, Mat, MatRef, Par};
use num_complex::Complex64 as C64;

/// Reduce `(A, B, C)` to upper Hessenberg form by an orthogonal similarity:
/// returns `(H, Qᵀ B, C Q)` with `A = Q H Qᵀ`, `H[i][j] = 0` for `i > j + 1`.
///
/// Householder reduction (Golub & Van Loan, *Matrix Computations*, 4th ed., Alg. 7.4.2) via faer's
/// blocked `hessenberg_in_place`; the reflections are applied to `B` from the left and to `C` from
/// the right without forming `Q`. Backward stable: the computed `H` is the exact Hessenberg form
/// of `A + E` with `‖E‖_F = O(n² ε ‖A‖_F)`.
///
/// # Panics
/// If `A` is not square or `B`, `C` do not conform (an internal contract: callers pass the
/// matrices of a checked [`Ss`]).
#[track_caller]
pub fn hessenberg_system(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    assert!(a.ncols() == n && b.nrows() == n && c.ncols() == n);
    let (m, p) = (b.ncols(), c.nrows());
    let mut h = a.to_owned();
    let mut bt = b.to_owned();
    let mut ct = c.to_owned();
    if n <= 2 {
        return (h, bt, ct); // already Hessenberg
    }
    let par = Par::Seq;
    let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n - 1, n - 1);
    let mut hh = Mat::<f64>::zeros(bs, n - 1);
    let req = hessenberg_in_place_scratch::<f64>(n, bs, par, Default::default())
        .or(
            apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<f64>(
                n - 1,
                bs,
                m,
            ),
        )
        .or(apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(n - 1, bs, p));
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    hessenberg_in_place(h.as_mut(), hh.as_mut(), par, stack, Default::default());
    {
        let essentials = h.as_ref().submatrix(1, 0, n - 1, n - 1);
        if m > 0 {
            apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
                essentials,
                hh.as_ref(),
                Conj::No,
                bt.as_mut().submatrix_mut(1, 0, n - 1, m),
                par,
                stack,
            );
        }
        if p > 0 {
            apply_block_householder_sequence_on_the_right_in_place_with_conj(
                essentials,
                hh.as_ref(),
                Conj::No,
                ct.as_mut().submatrix_mut(0, 1, p, n - 1),
                par,
                stack,
            );
        }
    }
    for j in 0..n {
        for i in j + 2..n {
            h[(i, j)] = 0.0;
        }
    }
    (h, bt, ct)
}

/// Reciprocal of a complex number: `z̄ / |z|²` with a single division when `|z|²` is safely
/// inside the floating-point range, Smith's algorithm (no overflow or underflow) otherwise.
#[inline(always)]
fn recip(z: C64) -> C64 {
    let d = z.re * z.re + z.im * z.im;
    if d > 1e-290 && d < 1e290 {
        let inv = 1.0 / d;
        return C64::new(z.re * inv, -z.im * inv);
    }
    if z.re.abs() >= z.im.abs() {
        let r = z.im / z.re;
        let den = z.re + z.im * r;
        C64::new(1.0 / den, -r / den)
    } else {
        let r = z.re / z.im;
        let den = z.re * r + z.im;
        C64::new(r / den, -1.0 / den)
    }
}

/// `|re| + |im|`, the pivoting magnitude of LAPACK's complex routines.
#[inline(always)]
fn cabs1(z: C64) -> f64 {
    z.re.abs() + z.im.abs()
}

/// Lanes of a chunk: every row of the kernel is zero-padded to whole chunks, so the sweeps
/// cover whole chunks (one AVX-512 or two AVX2 registers each) from the first live column.
const LANES: usize = 8;

/// Whether the plain (not runtime-dispatched) kernel may use fused multiply–add: only where
/// `f64::mul_add` is a hardware instruction at compile time (on x86-64 without FMA it would be
/// a slow library call, so the plain build uses separate multiply and add there).
const NATIVE_FMA: bool = cfg!(target_feature = "fma") || cfg!(target_arch = "aarch64");

/// `a · b + c`, fused (one rounding) when `FMA`.
#[inline(always)]
fn mla<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// One chunk of a padded row.
type Chunk = [f64; LANES];

/// Entry `j` of row `row` of a chunked array with `nc` chunks per row.
#[inline(always)]
fn at(v: &[Chunk], nc: usize, row: usize, j: usize) -> f64 {
    v[row * nc + j / LANES][j % LANES]
}

/// Mutable entry `j` of row `row` of a chunked array with `nc` chunks per row.
#[inline(always)]
fn at_mut(v: &mut [Chunk], nc: usize, row: usize, j: usize) -> &mut f64 {
    &mut v[row * nc + j / LANES][j % LANES]
}

/// Two consecutive elimination steps (k with multiplier `l1`, then k + 1 with `l2`) on one
/// column, for one or (`TWO`) two residual rows; `S1`, `S2` say which steps interchange rows.
/// The pivot row of step k is `p1 = inc1` (`S1`) or `cur`, the intermediate current row
/// `c' = cur − l1 inc1` or `inc1 − l1 cur`; the pivot row of step k + 1 is `p2 = inc2` (`S2`)
/// or `c'`, the new current row `c' − l2 inc2` or `inc2 − l2 c'`; and
/// `R_q −= z1_q p1 + z2_q p2`. Returns the new current-row entry. `z0`, `z1` hold the pairs
/// `(z1_q, z2_q)` of the two residual rows. A single step is the special case `S2`,
/// `inc2 = 0`, `l2 = 0`, `z2 = 0`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn column2<const FMA: bool, const TWO: bool, const S1: bool, const S2: bool>(
    (pr, pi): (f64, f64),
    (h1, h2): (f64, f64),
    y0: (&mut f64, &mut f64),
    y1: (&mut f64, &mut f64),
    z0: (C64, C64),
    z1: (C64, C64),
    l1: C64,
    l2: C64,
) -> (f64, f64) {
    let (c1r, c1i) = if S1 {
        sub_mul::<FMA, true>((pr, pi), l1, (h1, 0.0))
    } else {
        sub_mul::<FMA, false>((h1, 0.0), l1, (pr, pi))
    };
    let upd = |(yr, yi): (&mut f64, &mut f64), (za, zb): (C64, C64)| {
        let a = sub_mul::<FMA, S1>((*yr, *yi), za, if S1 { (h1, 0.0) } else { (pr, pi) });
        let a = sub_mul::<FMA, S2>(a, zb, if S2 { (h2, 0.0) } else { (c1r, c1i) });
        (*yr, *yi) = a;
    };
    upd(y0, z0);
    if TWO {
        upd(y1, z1);
    }
    if S2 {
        sub_mul::<FMA, true>((c1r, c1i), l2, (h2, 0.0))
    } else {
        sub_mul::<FMA, false>((h2, 0.0), l2, (c1r, c1i))
    }
}

/// `a − z · p` for complex `a = (ar, ai)`, `z`, and `p = (pr, pi)`, which is real (`pi`
/// ignored) when `REAL`.
#[inline(always)]
fn sub_mul<const FMA: bool, const REAL: bool>(
    (ar, ai): (f64, f64),
    z: C64,
    (pr, pi): (f64, f64),
) -> (f64, f64) {
    if REAL {
        (mla::<FMA>(-z.re, pr, ar), mla::<FMA>(-z.im, pr, ai))
    } else {
        (
            mla::<FMA>(-z.re, pr, mla::<FMA>(z.im, pi, ar)),
            mla::<FMA>(-z.re, pi, mla::<FMA>(-z.im, pr, ai)),
        )
    }
}

/// [`column2`] over whole chunks of the remaining columns; the current row is overwritten
/// only if `UPDATE` (the last residual pair of the step). Rows hold whole chunks from the
/// first chunk to update; without `TWO` the second residual row is not touched (the caller
/// passes any slices of the right length).
///
/// Two loop shapes, chosen for what the compiler vectorises well: with two residual rows, one
/// chunk at a time through local arrays (so that each chunk becomes a few full-width vector
/// operations); with one, a flat loop over the entries (the chunked shape would be vectorised
/// across chunks with gathers).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sweep2<const FMA: bool, const TWO: bool, const S1: bool, const S2: bool, const UPDATE: bool>(
    cur: (&mut [Chunk], &mut [Chunk]),
    inc1: &[Chunk],
    inc2: &[Chunk],
    r0: (&mut [Chunk], &mut [Chunk]),
    r1: (&mut [Chunk], &mut [Chunk]),
    z0: (C64, C64),
    z1: (C64, C64),
    l1: C64,
    l2: C64,
) {
    if TWO {
        let rows = cur
            .0
            .iter_mut()
            .zip(cur.1.iter_mut())
            .zip(inc1.iter().zip(inc2));
        let res = r0.0.iter_mut().zip(r0.1.iter_mut());
        let res = res.zip(r1.0.iter_mut().zip(r1.1.iter_mut()));
        for (((cr, ci), (h1, h2)), ((y0r, y0i), (y1r, y1i))) in rows.zip(res) {
            let (pr, pi, h1, h2) = (*cr, *ci, *h1, *h2);
            let (mut a0r, mut a0i, mut a1r, mut a1i) = (*y0r, *y0i, *y1r, *y1i);
            let (mut nr, mut ni) = ([0.0; LANES], [0.0; LANES]);
            for t in 0..LANES {
                (nr[t], ni[t]) = column2::<FMA, true, S1, S2>(
                    (pr[t], pi[t]),
                    (h1[t], h2[t]),
                    (&mut a0r[t], &mut a0i[t]),
                    (&mut a1r[t], &mut a1i[t]),
                    z0,
                    z1,
                    l1,
                    l2,
                );
            }
            (*y0r, *y0i, *y1r, *y1i) = (a0r, a0i, a1r, a1i);
            if UPDATE {
                (*cr, *ci) = (nr, ni);
            }
        }
    } else {
        let rows = cur.0.as_flattened_mut().iter_mut();
        let rows = rows.zip(cur.1.as_flattened_mut().iter_mut());
        let rows = rows.zip(inc1.as_flattened().iter().zip(inc2.as_flattened()));
        let res = r0.0.as_flattened_mut().iter_mut();
        let res = res.zip(r0.1.as_flattened_mut().iter_mut());
        let mut dummy = (0.0, 0.0);
        for (((cr, ci), (&h1, &h2)), (y0r, y0i)) in rows.zip(res) {
            let (nr, ni) = column2::<FMA, false, S1, S2>(
                (*cr, *ci),
                (h1, h2),
                (y0r, y0i),
                (&mut dummy.0, &mut dummy.1),
                z0,
                z1,
                l1,
                l2,
            );
            if UPDATE {
                (*cr, *ci) = (nr, ni);
            }
        }
        let _ = r1;
    }
}

/// The scalar part of elimination step k: choose the pivot between the current row's entry
/// `ck` and the incoming row's `inc_k` (partial pivoting), check it against `tol`, write
/// `z_k = R[:, k] / u_kk` (from `rk = R[:, k]`) into `z` and the pivot row's right-hand side
/// `y_k` into `y` (so that `G = Σ_k z_k y_kᵀ`), and update the current right-hand side `cb`.
/// Returns `(interchange, multiplier)`, or `None` for a pivot at or below `tol`. On the last
/// step (`inc_b` empty, `inc_k = 0`) `cb` is left alone.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pivot_step(
    ck: C64,
    inc_k: f64,
    inc_b: &[f64],
    tol: f64,
    min_pivot: &mut f64,
    rk: &[C64],
    z: &mut [C64],
    y: &mut [C64],
    cb: &mut [C64],
) -> Option<(bool, C64)> {
    let last = inc_b.is_empty();
    let swap = !last && cabs1(ck) < inc_k.abs();
    let (piv, inv) = if swap {
        (inc_k.abs(), C64::new(1.0 / inc_k, 0.0))
    } else {
        (cabs1(ck), recip(ck))
    };
    *min_pivot = min_pivot.min(piv);
    if piv.is_nan() || piv <= tol {
        return None;
    }
    for (zq, &r) in z.iter_mut().zip(rk) {
        *zq = r * inv;
    }
    if last {
        y.copy_from_slice(cb);
        return Some((false, C64::new(0.0, 0.0)));
    }
    let l = if swap { ck * inv } else { inv * inc_k };
    for ((yj, c), &b) in y.iter_mut().zip(cb.iter_mut()).zip(inc_b) {
        if swap {
            *yj = C64::new(b, 0.0);
            *c -= l * b;
        } else {
            *yj = *c;
            *c = C64::new(b, 0.0) - l * *c;
        }
    }
    Some((swap, l))
}

/// Column `j` after an elimination step with interchange flag `swap` and multiplier `l`:
/// from the current row's entry `cur_j` and the incoming row's `inc_j`, returns the new
/// current row's entry, and replaces each `r[q]` (= `R_q[j]`) by `R_q[j] − z_q · (pivot)_j`.
#[inline(always)]
fn carry(swap: bool, l: C64, cur_j: C64, inc_j: C64, z: &[C64], r: &mut [C64]) -> C64 {
    let (piv_j, oth_j) = if swap { (inc_j, cur_j) } else { (cur_j, inc_j) };
    for (rq, &zq) in r.iter_mut().zip(z) {
        *rq -= zq * piv_j;
    }
    oth_j - l * piv_j
}

/// Frequency-response workspace of one state-space system: the Hessenberg form computed once,
/// plus all scratch needed to evaluate `G(s) = C (sI − A)⁻¹ B + D` at any point without
/// allocating (the allocation-free tier).
///
/// Built by [`FreqResp::new`] in O(n³) (balancing and Hessenberg reduction, see the
/// [module documentation](self)); each [`FreqResp::eval_into`] or [`FreqResp::freq_into`] then
/// costs O(n² (1 + min(m, p))) and writes the `p × m` transfer matrix into a caller-provided
/// matrix. A point on a pole gives [`LtiError::Singular`].
///
/// ```
/// use teleop_lti::{freq::FreqResp, Ss, TimeDomain, Complex64, Mat};
/// // G(s) = 1 / (s + 2)
/// let sys = Ss::from_rows(&[vec![-2.0]], &[vec![1.0]], &[vec![1.0]], &[],
///                         TimeDomain::Continuous).unwrap();
/// let mut ws = FreqResp::new(&sys).unwrap();
/// let mut g = ws.new_output();
/// for w in [0.1, 1.0, 10.0] {
///     ws.freq_into(w, &mut g).unwrap(); // no allocation here
///     let want = Complex64::new(1.0, 0.0) / Complex64::new(2.0, w);
///     assert!((g[(0, 0)] - want).norm() < 1e-15);
/// }
/// ```
#[derive(Debug, Clone)]
pub struct FreqResp {
    /// States n.
    n: usize,
    /// Chunks per padded row: ⌈n / LANES⌉.
    nc: usize,
    /// Inputs and outputs of the original system.
    m: usize,
    p: usize,
    /// Inputs and outputs of the system the kernel runs on (swapped when `transposed`).
    mk: usize,
    pk: usize,
    /// The kernel runs on the dual `(J Hᵀ J, J C̃ᵀ, B̃ᵀ J)` and its result is transposed.
    transposed: bool,
    /// `−H` of the kernel system, row-major, each row zero-padded to `nc` chunks.
    neg_h: Vec<Chunk>,
    /// `B̃` of the kernel system, row-major `n × mk`.
    bt: Vec<f64>,
    /// `C̃` of the kernel system, one zero-padded row of `nc` chunks per kernel output.
    ct: Vec<Chunk>,
    /// Feedthrough of the original system, `p × m`.
    d: Mat<f64>,
    /// ‖H‖_F, the scale of the singularity test.
    h_norm: f64,
    domain: TimeDomain,
    isa: Isa,
    // scratch
    cur_re: Vec<Chunk>,
    cur_im: Vec<Chunk>,
    cur_b: Vec<C64>,
    r_re: Vec<Chunk>,
    r_im: Vec<Chunk>,
    rk: Vec<C64>,
    rnext: Vec<C64>,
    /// `z_k` of every step (row k, `pk` entries) and the pivot rows' right-hand sides `y_k`
    /// (row k, `mk` entries): `G = Σ_k z_k y_kᵀ`.
    zs: Vec<C64>,
    ys: Vec<C64>,
    g: Vec<C64>,
    /// Stand-in for the absent second residual row of a single-row sweep (never read).
    sink_re: Vec<Chunk>,
    sink_im: Vec<Chunk>,
    /// A row of zeros: the incoming row of the identity second step of a single step.
    zero_row: Vec<Chunk>,
    /// The block-diagonal (modal) form, when [`FreqResp::for_points`] chose it: each point is
    /// evaluated there and handed to the Hessenberg kernel above only near a pole or when the
    /// point's error estimate is not small enough (see [`Modal`]).
    modal: Option<Box<Modal>>,
    /// With the modal path: the system, whose Hessenberg form (all fields above) is built only
    /// when the first point is handed to it.
    pending: Option<Box<Ss>>,
}

/// Failure of the per-point kernel: a pivot below the singularity threshold.
struct SingularPivot {
    rcond: f64,
}

/// Instruction set for the per-point kernel, detected once per workspace. The kernel is one
/// `#[inline(always)]` function compiled three times (plain, AVX2+FMA, AVX-512) so that its
/// loops are auto-vectorised for the widest instruction set the CPU has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    Generic,
    #[cfg(target_arch = "x86_64")]
    Avx2Fma,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let v3 = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
            if v3 && is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if v3 {
                return Isa::Avx2Fma;
            }
        }
        Isa::Generic
    }
}

/// # Safety
/// The CPU must support AVX-512F, AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn kernel_avx512(ws: &mut FreqResp, s: C64) -> std::result::Result<(), SingularPivot> {
    ws.kernel::<true>(s)
}

/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn kernel_avx2(ws: &mut FreqResp, s: C64) -> std::result::Result<(), SingularPivot> {
    ws.kernel::<true>(s)
}

impl FreqResp {
    /// Build the workspace of `sys`: balance `A`, reduce it to Hessenberg form (once), and
    /// allocate the scratch of the per-point solver. O(n³).
    pub fn new(sys: &Ss) -> Result<Self> {
        let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
        // Balance A (exact power-of-two scaling): A_b = T⁻¹ A T, B_b = T⁻¹ B, C_b = C T.
        let (ab, t) = balance(sys.a().as_ref());
        let bb = Mat::from_fn(n, m, |i, j| sys.b()[(i, j)] / t[i]);
        let cb = Mat::from_fn(p, n, |i, j| sys.c()[(i, j)] * t[j]);
        let (h, bt, ct) = hessenberg_system(ab.as_ref(), bb.as_ref(), cb.as_ref());
        let transposed = p > m;
        let (mk, pk) = if transposed { (p, m) } else { (m, p) };
        let nc = n.div_ceil(LANES);
        let zero = [0.0; LANES];
        // Kernel system: (H, B̃, C̃), or its dual (J Hᵀ J, J C̃ᵀ, B̃ᵀ J) with J the reversal.
        let r = |i: usize| n - 1 - i;
        let mut neg_h = vec![zero; n * nc];
        let mut kb = vec![0.0; n * mk];
        let mut kc = vec![zero; pk * nc];
        for i in 0..n {
            for j in 0..n {
                *at_mut(&mut neg_h, nc, i, j) = if transposed {
                    -h[(r(j), r(i))]
                } else {
                    -h[(i, j)]
                };
            }
            for j in 0..mk {
                kb[i * mk + j] = if transposed {
                    ct[(j, r(i))]
                } else {
                    bt[(i, j)]
                };
            }
            for q in 0..pk {
                *at_mut(&mut kc, nc, q, i) = if transposed {
                    bt[(r(i), q)]
                } else {
                    ct[(q, i)]
                };
            }
        }
        let h_norm = h.norm_l2();
        Ok(FreqResp {
            n,
            nc,
            m,
            p,
            mk,
            pk,
            transposed,
            neg_h,
            bt: kb,
            ct: kc,
            d: sys.d().clone(),
            h_norm,
            domain: sys.domain(),
            isa: Isa::detect(),
            cur_re: vec![zero; nc],
            cur_im: vec![zero; nc],
            cur_b: vec![C64::new(0.0, 0.0); mk],
            r_re: vec![zero; pk * nc],
            r_im: vec![zero; pk * nc],
            rk: vec![C64::new(0.0, 0.0); pk],
            rnext: vec![C64::new(0.0, 0.0); pk],
            zs: vec![C64::new(0.0, 0.0); n * pk],
            ys: vec![C64::new(0.0, 0.0); n * mk],
            sink_re: vec![zero; nc],
            sink_im: vec![zero; nc],
            zero_row: vec![zero; nc],
            g: vec![C64::new(0.0, 0.0); pk * mk],
            modal: None,
            pending: None,
        })
    }

    /// Build the workspace of `sys` for a sweep of about `points` evaluations: the
    /// block-diagonal (modal) path of the [module documentation](self) when its `O(n³)` set-up
    /// pays for itself over that many points (`points · (1 + min(m, p)) ≥ MODAL_BREAK_EVEN · n`)
    /// and the transform is well conditioned (`κ_F ≤` [`KAPPA_MAX`]), else the same workspace
    /// as [`FreqResp::new`] (Hessenberg only). Either way the results agree with the Hessenberg
    /// path far below 1e-7 relative away from ill-conditioned points (the modal path's own
    /// rounding estimate is at most 1e-8 of ‖G‖_F at every point it answers, its backward
    /// error at most `2 + y` times the Hessenberg path's; see `Modal`), and a point on a pole gives
    /// [`LtiError::Singular`] exactly as from [`FreqResp::new`] (such points are always handed
    /// to the Hessenberg kernel). With the modal path the Hessenberg form is built at the
    /// first point handed to it (a one-time allocation); evaluation allocates nothing else.
    pub fn for_points(sys: &Ss, points: usize) -> Result<Self> {
        let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
        if n >= MODAL_MIN_STATES
            && m > 0
            && p > 0
            && points.saturating_mul(1 + m.min(p)) >= MODAL_BREAK_EVEN * n
        {
            let md = Modal::new(sys);
            if let Some(md) = md {
                // the Hessenberg fields start as those of the static gain D (same sizes and
                // domain) and are built from `pending` on the first hand-off
                let mut ws = FreqResp::new(&Ss::gain(sys.d().clone(), sys.domain())?)?;
                ws.modal = Some(Box::new(md));
                ws.pending = Some(Box::new(sys.clone()));
                return Ok(ws);
            }
        }
        FreqResp::new(sys)
    }

    /// Whether the block-diagonal (modal) path is in use (see [`FreqResp::for_points`]).
    pub fn is_modal(&self) -> bool {
        self.modal.is_some()
    }

    /// Upper bound `κ_F` of the condition number of the block-diagonalising transform of the
    /// modal path, when it is in use (see [`Modal`]).
    pub fn modal_condition(&self) -> Option<f64> {
        self.modal.as_ref().map(|md| md.kappa)
    }

    /// Sizes of the diagonal blocks of the modal path (1 for every decoupled eigenvalue,
    /// more for a merged cluster), when it is in use.
    pub fn modal_blocks(&self) -> Option<Vec<usize>> {
        self.modal.as_ref().map(|md| {
            let mut v = vec![1; md.lam_re.len()];
            v.extend(md.merged.iter().map(|b| b.t.nrows()));
            v
        })
    }

    /// The upper Hessenberg matrix the kernel runs on: `H = Qᵀ A_b Q` of the balanced `A`, or
    /// `J Hᵀ J` when the dual is used; similar to `A` either way (same eigenvalues), so the
    /// H∞ norm takes its poles from here instead of reducing `A` a second time.
    pub(crate) fn kernel_hessenberg(&self) -> Mat<f64> {
        if let Some(sys) = &self.pending {
            if let Ok(ws) = FreqResp::new(sys) {
                return ws.kernel_hessenberg();
            }
        }
        Mat::from_fn(self.n, self.n, |i, j| -at(&self.neg_h, self.nc, i, j))
    }

    /// Number of outputs p (rows of the result).
    pub fn noutputs(&self) -> usize {
        self.p
    }

    /// Number of inputs m (columns of the result).
    pub fn ninputs(&self) -> usize {
        self.m
    }

    /// Time domain of the system (decides the point used by [`FreqResp::freq_into`]).
    pub fn domain(&self) -> TimeDomain {
        self.domain
    }

    /// A zero `p × m` matrix of the right size for [`FreqResp::eval_into`].
    pub fn new_output(&self) -> Mat<C64> {
        Mat::zeros(self.p, self.m)
    }

    /// Frequency response at `w` rad/s into `out` (`p × m`): `G(jw)` for a continuous system,
    /// `G(e^{jwT})` for one sampled with period `T`. Does not allocate on success.
    pub fn freq_into(&mut self, w: f64, out: &mut Mat<C64>) -> Result<()> {
        if !w.is_finite() {
            return Err(LtiError::NonFinite {
                what: format!("frequency {w} rad/s"),
            });
        }
        let s = self.domain.frequency_point(w);
        self.eval_into(s, out)
    }

    /// Transfer matrix `G(s) = C (sI − A)⁻¹ B + D` at the complex point `s` into `out`
    /// (`p × m`; `s` is the Laplace variable, or `z` for a sampled system). Does not allocate
    /// on success. Fails with [`LtiError::Dimension`] when `out` has the wrong size,
    /// [`LtiError::NonFinite`] for a non-finite `s`, and [`LtiError::Singular`] when `s` is an
    /// eigenvalue of `A` to working precision (see the [module documentation](self)); `out` is
    /// unspecified after an error.
    pub fn eval_into(&mut self, s: C64, out: &mut Mat<C64>) -> Result<()> {
        if out.nrows() != self.p || out.ncols() != self.m {
            let (expected, got) = if out.nrows() != self.p {
                (self.p, out.nrows())
            } else {
                (self.m, out.ncols())
            };
            return Err(LtiError::Dimension {
                what: "size of the output matrix of FreqResp::eval_into (p × m)".into(),
                expected,
                got,
            });
        }
        if !(s.re.is_finite() && s.im.is_finite()) {
            return Err(LtiError::NonFinite {
                what: "evaluation point s".into(),
            });
        }
        if let Some(md) = self.modal.as_deref_mut() {
            if md.eval(s, self.d.as_ref(), out) {
                return Ok(());
            }
            if let Some(sys) = self.pending.take() {
                let md = self.modal.take();
                *self = FreqResp::new(&sys)?;
                self.modal = md;
            }
        }
        let ok = if self.n == 0 || self.mk == 0 || self.pk == 0 {
            self.g.fill(C64::new(0.0, 0.0));
            Ok(())
        } else {
            match self.isa {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `Isa::detect` found avx512f, avx2 and fma on this CPU.
                Isa::Avx512 => unsafe { kernel_avx512(self, s) },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `Isa::detect` found avx2 and fma on this CPU.
                Isa::Avx2Fma => unsafe { kernel_avx2(self, s) },
                Isa::Generic => self.kernel::<NATIVE_FMA>(s),
            }
        };
        if let Err(SingularPivot { rcond }) = ok {
            return Err(LtiError::Singular {
                what: format!(
                    "sI - A at s = {} (s is a pole)",
                    crate::error::compact_complex(s.re, s.im)
                ),
                rcond,
            });
        }
        for i in 0..self.p {
            for j in 0..self.m {
                let g = if self.transposed {
                    self.g[j * self.mk + i]
                } else {
                    self.g[i * self.mk + j]
                };
                out[(i, j)] = g + self.d[(i, j)];
            }
        }
        Ok(())
    }

    /// `g ← C̃ (sI − H)⁻¹ B̃` for the kernel system (`pk × mk`, row-major), by Gaussian
    /// elimination with adjacent-row partial pivoting fused with the forward substitution
    /// `Z U = C̃` (step 3 of the [module documentation](self)). Requires n, mk, pk ≥ 1.
    ///
    /// Step k combines the current row `cur` (row k of the partially eliminated matrix) with
    /// the incoming row k + 1 of `sI − H`, whose entries are `−h_{k+1,j}` except `s − h_{k+1,k+1}`
    /// on the diagonal. Column k + 1, the only one where `s` enters, is done in scalars, and
    /// its results (the next pivot candidate `cur_{k+1}` and `R_q[k+1]`) are carried to the
    /// next step in registers, which keeps the step-to-step dependency chain short. Steps are
    /// taken two at a time (k and k + 1 in scalars, then one [`sweep2`] over the remaining
    /// columns). The sweeps run over whole chunks from the chunk holding the first remaining
    /// column to the padded end: entries left of it are dead (eliminated, or carried) and the
    /// padding is zero and stays zero, so neither affects the result.
    #[inline(always)]
    fn kernel<const FMA: bool>(&mut self, s: C64) -> std::result::Result<(), SingularPivot> {
        let (n, mk, pk, nc) = (self.n, self.mk, self.pk, self.nc);
        let neg_h = &self.neg_h[..];
        let bt = &self.bt[..];
        let cr = &mut self.cur_re[..];
        let ci = &mut self.cur_im[..];
        let cb = &mut self.cur_b[..];
        let rr = &mut self.r_re[..];
        let ri = &mut self.r_im[..];
        let zs = &mut self.zs[..];
        let ys = &mut self.ys[..];
        let rk = &mut self.rk[..];
        let rnext = &mut self.rnext[..];
        let zero_row = &self.zero_row[..];
        let sink_re = &mut self.sink_re[..];
        let sink_im = &mut self.sink_im[..];
        let g = &mut self.g[..];
        let scale = self.h_norm + cabs1(s);
        let tol = n as f64 * f64::EPSILON * scale;
        let mut min_pivot = f64::INFINITY;
        let singular = |min_pivot: f64| SingularPivot {
            rcond: if scale > 0.0 { min_pivot / scale } else { 0.0 },
        };

        // Current row: row 0 of [sI − H | B̃]; residual R = C̃; G = 0.
        cr.copy_from_slice(&neg_h[..nc]);
        ci.fill([0.0; LANES]);
        let mut ck = C64::new(at(cr, nc, 0, 0) + s.re, s.im);
        for (c, &b) in cb.iter_mut().zip(&bt[..mk]) {
            *c = C64::new(b, 0.0);
        }
        rr.copy_from_slice(&self.ct);
        ri.fill([0.0; LANES]);
        for (q, r) in rk.iter_mut().enumerate() {
            *r = C64::new(at(rr, nc, q, 0), 0.0);
        }

        let mut k = 0;
        while k < n {
            let last = k + 1 == n;
            let inc_k = if last { 0.0 } else { at(neg_h, nc, k + 1, k) };
            let inc_b = if last {
                &bt[..0]
            } else {
                &bt[(k + 1) * mk..(k + 2) * mk]
            };
            let (z, y) = (&mut zs[k * pk..(k + 1) * pk], &mut ys[k * mk..(k + 1) * mk]);
            let Some((swap1, l1)) = pivot_step(ck, inc_k, inc_b, tol, &mut min_pivot, rk, z, y, cb)
            else {
                return Err(singular(min_pivot));
            };
            if last {
                break;
            }
            // Column k + 1 in scalars (the incoming row carries s there): the next pivot
            // candidate and R[:, k + 1] after step k, carried in registers.
            let j = k + 1;
            let cur_j = C64::new(at(cr, nc, 0, j), at(ci, nc, 0, j));
            let inc_j = C64::new(at(neg_h, nc, k + 1, j) + s.re, s.im);
            for (q, r) in rk.iter_mut().enumerate() {
                *r = C64::new(at(rr, nc, q, j), at(ri, nc, q, j));
            }
            ck = carry(swap1, l1, cur_j, inc_j, z, rk);
            let double = k + 3 <= n;
            let (mut swap2, mut l2) = (false, C64::new(0.0, 0.0));
            if double {
                // Step k + 1 right away: column k + 2 after step k (no s there), then the
                // scalar part of step k + 1, then column k + 2 after it.
                let j = k + 2;
                let cur_j = C64::new(at(cr, nc, 0, j), at(ci, nc, 0, j));
                let inc_j = C64::new(at(neg_h, nc, k + 1, j), 0.0);
                for (q, r) in rnext.iter_mut().enumerate() {
                    *r = C64::new(at(rr, nc, q, j), at(ri, nc, q, j));
                }
                let c_j = carry(swap1, l1, cur_j, inc_j, z, rnext);
                let inc_k = at(neg_h, nc, k + 2, k + 1);
                let inc_b = &bt[(k + 2) * mk..(k + 3) * mk];
                let z = &mut zs[(k + 1) * pk..(k + 2) * pk];
                let y = &mut ys[(k + 1) * mk..(k + 2) * mk];
                let Some((sw, l)) = pivot_step(ck, inc_k, inc_b, tol, &mut min_pivot, rk, z, y, cb)
                else {
                    return Err(singular(min_pivot));
                };
                (swap2, l2) = (sw, l);
                let inc_j = C64::new(at(neg_h, nc, k + 2, j) + s.re, s.im);
                rk.copy_from_slice(rnext);
                ck = carry(swap2, l2, c_j, inc_j, z, rk);
            }
            // The remaining columns in vector sweeps, two residual rows at a time; the
            // current row is updated with the last pair (after every R_q used the old rows).
            let first = if double { k + 3 } else { k + 2 };
            let k0 = first / LANES;
            let inc1 = &neg_h[(k + 1) * nc + k0..(k + 2) * nc];
            // a single step is a double step whose second step is the identity
            let (inc2, swap2) = if double {
                (&neg_h[(k + 2) * nc + k0..(k + 3) * nc], swap2)
            } else {
                (&zero_row[k0..], true)
            };
            let zero = C64::new(0.0, 0.0);
            let mut q = 0;
            while q < pk {
                let two = q + 1 < pk;
                let update = q + 2 >= pk;
                let (r0re, r1re) = rr[q * nc..].split_at_mut(nc);
                let (r0im, r1im) = ri[q * nc..].split_at_mut(nc);
                let cur = (&mut cr[k0..], &mut ci[k0..]);
                let r0 = (&mut r0re[k0..], &mut r0im[k0..]);
                // the second row, or (for a single row) scratch that the sweep leaves alone
                let r1 = if two {
                    (&mut r1re[k0..nc], &mut r1im[k0..nc])
                } else {
                    (&mut sink_re[k0..], &mut sink_im[k0..])
                };
                let pair = |q: usize| {
                    let z1 = zs[k * pk + q];
                    (z1, if double { zs[(k + 1) * pk + q] } else { zero })
                };
                let za = pair(q);
                let zb = if two { pair(q + 1) } else { (zero, zero) };
                macro_rules! go {
                    ($two:literal, $s1:literal, $s2:literal, $upd:literal) => {
                        sweep2::<FMA, $two, $s1, $s2, $upd>(cur, inc1, inc2, r0, r1, za, zb, l1, l2)
                    };
                }
                match (two, swap1, swap2, update) {
                    (false, false, false, false) => go!(false, false, false, false),
                    (false, false, false, true) => go!(false, false, false, true),
                    (false, false, true, false) => go!(false, false, true, false),
                    (false, false, true, true) => go!(false, false, true, true),
                    (false, true, false, false) => go!(false, true, false, false),
                    (false, true, false, true) => go!(false, true, false, true),
                    (false, true, true, false) => go!(false, true, true, false),
                    (false, true, true, true) => go!(false, true, true, true),
                    (true, false, false, false) => go!(true, false, false, false),
                    (true, false, false, true) => go!(true, false, false, true),
                    (true, false, true, false) => go!(true, false, true, false),
                    (true, false, true, true) => go!(true, false, true, true),
                    (true, true, false, false) => go!(true, true, false, false),
                    (true, true, false, true) => go!(true, true, false, true),
                    (true, true, true, false) => go!(true, true, true, false),
                    (true, true, true, true) => go!(true, true, true, true),
                }
                q += 2;
            }
            k += if double { 2 } else { 1 };
        }
        // G = Σ_k z_k y_kᵀ
        g.fill(C64::new(0.0, 0.0));
        for (zk, yk) in zs.chunks_exact(pk).zip(ys.chunks_exact(mk)) {
            for (gq, &zq) in g.chunks_exact_mut(mk).zip(zk) {
                for (gj, &yj) in gq.iter_mut().zip(yk) {
                    *gj += zq * yj;
                }
            }
        }
        Ok(())
    }
}

/// Largest accepted bound `κ_F` of the condition number of the block-diagonalising transform
/// `X` of the modal path (see [`Modal`]); a worse-conditioned system keeps the Hessenberg path.
pub const KAPPA_MAX: f64 = 1e5;

/// Largest entry of a decoupling Sylvester solution `Y` accepted before the block is merged
/// with the next eigenvalue (Bavely & Stewart 1979, §3: the bound on the growth of one step).
const Y_MAX: f64 = 1e2;

/// Largest merged block; a cluster that needs more keeps the whole system on the Hessenberg
/// path (its per-point cost would approach the Hessenberg kernel's).
const MAX_MERGED: usize = 24;

/// Break-even of the modal path: it is chosen when `points · (1 + min(m, p)) ≥ 12 n`. Its
/// set-up (real Schur form without Schur vectors and decoupling, `O(n³)`) and the Hessenberg
/// kernel's per-point cost (`O(n² (1 + min(m, p)))`) make the break-even number of points
/// linear in n; measured in release builds on this machine (single-thread CPU time, m = p = 2,
/// the systems of `bench/compare_python.py`): set-up 0.36–0.43 ms at n = 50 against a saving of
/// 3.4 µs per point (break-even ≈ 110 points, `points · 3 ≈ 6.5 n`), 9.9–10.6 ms at n = 200
/// against 13.7 µs (Hessenberg 14.6 µs, modal 0.9 µs; ≈ 750 points, `points · 3 ≈ 11 n`).
const MODAL_BREAK_EVEN: usize = 12;

/// Fewest states for the modal path: below, a Hessenberg point costs a few dozen flops and
/// the direct solve keeps the last digits (a partial fraction loses `ε |λ| / |s − λ|` relative
/// near a pole to the rounding of `λ` itself, e.g. 1.3e-14 against 4e-16 at a 2-state
/// resonance with ζ = 0.015).
const MODAL_MIN_STATES: usize = 6;

/// Largest accepted error estimate of a modal evaluation, relative to `‖G‖_F`; a point whose
/// estimate is larger is evaluated by the Hessenberg kernel instead.
const MODAL_NOISE: f64 = 1e-8;

/// One merged block of the modal form: `C̃_k (sI − T_k)⁻¹ B̃_k`, `T_k` upper triangular.
#[derive(Debug, Clone)]
struct MergedBlock {
    t: Mat<C64>,
    b: Mat<C64>,
    c: Mat<C64>,
    /// `‖C‖_F ‖B‖_F ‖X_k‖_F ‖X⁻¹_k‖_F`, the scale of the block's rounding errors.
    rho: f64,
}

/// Block-diagonal (modal) form of a system for the fast frequency-response path:
/// `A_b = X Λ X⁻¹` with `Λ = diag(T_1, …, T_K)`, so that
///
/// ```text
/// G(s) = Σ_k C̃_k (sI − T_k)⁻¹ B̃_k + D,   C̃ = C_b X,  B̃ = X⁻¹ B_b,
/// ```
///
/// which for a 1×1 block is the partial fraction `R_k / (s − λ_k)`, `R_k = c̃_k b̃_kᵀ`: O(p m)
/// per eigenvalue and point instead of the Hessenberg kernel's O(n (1 + min(m, p))).
///
/// **Construction** (Bavely & Stewart, "An algorithm for computing reducing subspaces by block
/// diagonalization", SIAM J. Numer. Anal. 16(2), 359–367, 1979, without their reordering):
/// the complex Schur form `A_b = U T Uᴴ` of the balanced `A`, with `U` never formed: the
/// Hessenberg reduction carries `B_b`, `C_b` along ([`hessenberg_system`]), the Francis
/// double-shift QR iteration applies its reflectors to the stacked `[C_H; B_Hᵀ]` (`p + m`
/// rows) instead of accumulating `n × n` Schur vectors, and the 2×2 rotations that
/// triangularise the real Schur form (`rsf2csf`) go to `B` and `C` likewise — `Uᴴ B_b` and
/// `C_b U` are all the modal form needs of `U` (the norms of `X`'s columns and `X⁻¹`'s rows
/// are those of `(I − E)⁻¹` and `I − E`, `U` being unitary); then, for each leading block
/// `T₁₁` in turn (starting with one eigenvalue), the Sylvester equation
/// `T₁₁ Y − Y T₂₂ = −T₁₂` against the trailing part (triangular, solved column by column); if
/// every entry of `Y` stays below `Y_MAX` the similarity `[I Y; 0 I]` decouples the block,
/// otherwise the next eigenvalue is merged into it and the equation solved again. With `E`
/// the strictly block-upper matrix of the `Y`s, the accumulated transform is
/// `X = U (I − E)⁻¹` and `X⁻¹ = (I − E) Uᴴ` (the steps' products `E_j E_i` vanish for `j > i`).
/// `κ_F = Σ_k ‖X_{:,k}‖_F ‖X⁻¹_{k,:}‖_F` is `‖X D‖_F ‖(X D)⁻¹‖_F` for the best block scaling
/// `D` (Cauchy–Schwarz), an upper bound of `κ₂` of a transform giving the same `Λ`; the modal
/// path is used only when `κ_F ≤` [`KAPPA_MAX`] and no block exceeds `MAX_MERGED`.
///
/// **Error bound and the hand-off.** The computed `Y`s decouple exactly a perturbed
/// `T + Δ`, `‖Δ‖ ≲ n ε ‖T‖_F (1 + y)`, `y = max ‖Y_k‖_F ≤ √(n) · 100` (the residuals of the
/// decoupling equations), and the Schur form itself has an orthogonal backward error
/// `O(n ε ‖A‖)`: together a backward error at most `(2 + y)` times the Hessenberg
/// reduction's, so the inherent sensitivity of `G(s)` enters both paths alike. To first order
/// in ε the modal evaluation adds the rounding of the transform and of the partial fractions,
///
/// ```text
/// ‖ΔG‖_F ≤ n ε Σ_k ρ_k ‖(sI − T_k)⁻¹‖,   ρ_k = ‖C_b‖_F ‖B_b‖_F ‖X_{:,k}‖_F ‖X⁻¹_{k,:}‖_F
/// ```
///
/// (forming `C̃`, `B̃` and the residues: inner products whose terms are bounded by
/// `‖C‖‖X_k‖` and `‖X⁻¹_k‖‖B‖`; `Σ_k ρ_k ≤ ‖C‖‖B‖ κ_F`). This estimate is evaluated at every
/// point (with `‖·‖₁` of the resolvents, one multiply–add per eigenvalue), and the point is
/// answered here only when it is at most `MODAL_NOISE = 1e-8 · ‖G(s)‖_F`; otherwise, and at
/// points closer to an eigenvalue than `θ (‖T‖_F + |s|₁)`, `θ = 64 n ε κ_F`, the Hessenberg
/// kernel answers; for a merged block the test is `θ (‖T‖_F + |s|₁) · √b ‖𝓜(sI − T_k)⁻¹ e‖∞
/// ≥ ½`, an upper bound of its resolvent norm by the comparison matrix 𝓜 (Higham 2002, §8.3),
/// since such a block is nearly singular far from its diagonal. By the Bauer–Fike theorem
/// (per block: a perturbation E makes a block singular only if ‖E‖ ‖(sI − T_k)⁻¹‖ ≥ 1) every
/// point that kernel rejects as singular (`σ_min(sI − A) ≤ 2 n ε` scale) is handed over, so
/// at and near poles the behaviour (including [`LtiError::Singular`]) is exactly that of
/// [`FreqResp::new`]. The estimate is pessimistic by orders of magnitude: the measured
/// agreement with the Hessenberg path is 1e-14…3e-13 relative on random and benchmark systems
/// with κ_F up to 5·10³ (tests `modal_tests`).
#[derive(Debug, Clone)]
struct Modal {
    m: usize,
    p: usize,
    n: usize,
    /// Eigenvalues of the 1×1 blocks.
    lam_re: Vec<f64>,
    lam_im: Vec<f64>,
    /// `ρ_k` of each 1×1 block.
    rho: Vec<f64>,
    /// Residues of the 1×1 blocks, entry `e = i m + j` of block `k` at `e · n1 + k`.
    res_re: Vec<f64>,
    res_im: Vec<f64>,
    merged: Vec<MergedBlock>,
    kappa: f64,
    t_norm: f64,
    /// `y = max_k ‖Y_k‖_F` of the decoupling equations (the factor `1 + y` of the bound).
    #[allow(dead_code)]
    ymax: f64,
    theta: f64,
    isa: Isa,
    // scratch
    r_re: Vec<f64>,
    r_im: Vec<f64>,
    acc: Vec<C64>,
    x: Mat<C64>,
    ybuf: Vec<f64>,
}

impl Modal {
    /// The modal form of `sys`, or `None` when it is not well enough conditioned (or the
    /// Schur form fails): then the Hessenberg path is used.
    fn new(sys: &Ss) -> Option<Modal> {
        match Isa::detect() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::detect` found avx2 and fma on this CPU.
            Isa::Avx512 | Isa::Avx2Fma => unsafe { modal_new_avx2(sys) },
            Isa::Generic => Modal::new_body(sys),
        }
    }

    /// The body of [`Modal::new`], compiled once per instruction set.
    #[inline(always)]
    fn new_body(sys: &Ss) -> Option<Modal> {
        let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
        let (ab, t) = balance(sys.a().as_ref());
        let bb = Mat::from_fn(n, m, |i, j| sys.b()[(i, j)] / t[i]);
        let cb = Mat::from_fn(p, n, |i, j| sys.c()[(i, j)] * t[j]);
        // Schur coordinates without forming the Schur vectors: Hessenberg form (H, B_H, C_H),
        // the Francis iteration carrying [C_H; B_Hᵀ] along, then the complex triangular form
        // with the 2×2 rotations applied to B and C: T = Uᴴ A_b U, bh = Uᴴ B_b, ch = C_b U.
        let (mut hm, bhh, chh) = hessenberg_system(ab.as_ref(), bb.as_ref(), cb.as_ref());
        let mut zs = Mat::from_fn(
            p + m,
            n,
            |r, c| {
                if r < p {
                    chh[(r, c)]
                } else {
                    bhh[(c, r - p)]
                }
            },
        );
        crate::schur::francis_qr(&mut hm, &mut zs).ok()?;
        let (tm, bh, ch) = crate::schur::real_schur_to_complex_system(
            &hm,
            zs.as_ref().subrows(p, m).transpose(),
            zs.as_ref().subrows(0, p),
        );
        let t_norm = tm.norm_l2();
        if !t_norm.is_finite() {
            return None;
        }
        // column-major copy of T, where the Y of each decoupled block overwrites its T₁₂, and
        // a row-major copy of the original for the decoupling equations
        let mut tc: Vec<C64> = (0..n * n).map(|k| tm[(k % n, k / n)]).collect();
        let tr: Vec<C64> = (0..n * n).map(|k| tm[(k / n, k % n)]).collect();
        let tiny = f64::EPSILON * t_norm.max(f64::MIN_POSITIVE);
        let mut blocks: Vec<(usize, usize)> = Vec::new();
        let mut ybuf: Vec<C64> = Vec::new();
        let mut i = 0;
        while i < n {
            let mut j = i + 1;
            while j < n {
                if j - i > MAX_MERGED {
                    return None;
                }
                if solve_decoupling(&tr, n, i, j, tiny, &mut ybuf) {
                    let r = n - j;
                    for ii in 0..j - i {
                        for kk in 0..r {
                            tc[(j + kk) * n + i + ii] = ybuf[ii * r + kk];
                        }
                    }
                    break;
                }
                j += 1;
            }
            if j - i > MAX_MERGED {
                return None;
            }
            blocks.push((i, j));
            i = j;
        }
        // W = (I − E)⁻¹ column block by column block (final when its block is reached),
        // X⁻¹ rows: ‖(I − E)_{k,:}‖_F² = n_k + ‖Y_k‖_F².
        let mut w = vec![C64::new(0.0, 0.0); n * n];
        for k in 0..n {
            w[k * n + k] = C64::new(1.0, 0.0);
        }
        let mut kappa = 0.0;
        let mut ymax: f64 = 0.0;
        let mut wnorm = Vec::with_capacity(blocks.len());
        let mut vnorm = Vec::with_capacity(blocks.len());
        for &(s0, e0) in &blocks {
            let mut a2 = 0.0;
            for c in s0..e0 {
                for r in 0..e0 {
                    a2 += w[c * n + r].norm_sqr();
                }
            }
            let mut y2 = 0.0;
            for c in e0..n {
                for ii in s0..e0 {
                    let y = tc[c * n + ii];
                    y2 += y.norm_sqr();
                    if y != C64::new(0.0, 0.0) {
                        let (src, dst) = w.split_at_mut(c * n);
                        let src = &src[ii * n..ii * n + e0];
                        for (d, &sv) in dst[..e0].iter_mut().zip(src) {
                            *d += sv * y;
                        }
                    }
                }
            }
            ymax = ymax.max(y2.sqrt());
            let (a, b) = (a2.sqrt(), ((e0 - s0) as f64 + y2).sqrt());
            wnorm.push(a);
            vnorm.push(b);
            kappa += a * b;
        }
        if kappa.is_nan() || kappa > KAPPA_MAX {
            return None;
        }
        // B̃ = (I − E) Uᴴ B_b, C̃ = C_b U W
        let mut bt = bh.clone();
        for &(s0, e0) in &blocks {
            for ii in s0..e0 {
                for c in e0..n {
                    let y = tc[c * n + ii];
                    for j in 0..m {
                        bt[(ii, j)] -= y * bh[(c, j)];
                    }
                }
            }
        }
        // C̃ = C_c W column by column (W's columns are contiguous in `w`; a general matrix
        // product would first pack the whole n × n W)
        let ch_rows: Vec<Vec<C64>> = (0..p)
            .map(|q| (0..n).map(|r| ch[(q, r)]).collect())
            .collect();
        let ct = Mat::from_fn(p, n, |q, c| {
            let col = &w[c * n..(c + 1) * n];
            ch_rows[q]
                .iter()
                .zip(col)
                .fold(C64::new(0.0, 0.0), |acc, (&x, &y)| acc + x * y)
        });
        let scale = cb.norm_l2() * bb.norm_l2();
        let singles: Vec<usize> = blocks
            .iter()
            .filter(|(s0, e0)| e0 - s0 == 1)
            .map(|(s0, _)| *s0)
            .collect();
        let n1 = singles.len();
        let pm = p * m;
        let mut md = Modal {
            m,
            p,
            n,
            lam_re: Vec::with_capacity(n1),
            lam_im: Vec::with_capacity(n1),
            rho: Vec::with_capacity(n1),
            res_re: vec![0.0; pm * n1],
            res_im: vec![0.0; pm * n1],
            merged: Vec::new(),
            kappa,
            t_norm,
            ymax,
            theta: 64.0 * n as f64 * f64::EPSILON * kappa,
            r_re: vec![0.0; n1],
            r_im: vec![0.0; n1],
            isa: Isa::detect(),
            acc: vec![C64::new(0.0, 0.0); pm],
            x: Mat::zeros(0, 0),
            ybuf: Vec::new(),
        };
        let mut kk = 0;
        let mut xmax = 0;
        for (bi, &(s0, e0)) in blocks.iter().enumerate() {
            let rho = scale * wnorm[bi] * vnorm[bi];
            if e0 - s0 == 1 {
                let lam = tc[s0 * n + s0];
                md.lam_re.push(lam.re);
                md.lam_im.push(lam.im);
                md.rho.push(rho);
                for q in 0..p {
                    for j in 0..m {
                        let r = ct[(q, s0)] * bt[(s0, j)];
                        md.res_re[(q * m + j) * n1 + kk] = r.re;
                        md.res_im[(q * m + j) * n1 + kk] = r.im;
                    }
                }
                kk += 1;
            } else {
                let b = e0 - s0;
                xmax = xmax.max(b);
                md.merged.push(MergedBlock {
                    t: Mat::from_fn(b, b, |r, c| {
                        if r <= c {
                            tc[(s0 + c) * n + s0 + r]
                        } else {
                            C64::new(0.0, 0.0)
                        }
                    }),
                    b: Mat::from_fn(b, m, |r, j| bt[(s0 + r, j)]),
                    c: Mat::from_fn(p, b, |q, r| ct[(q, s0 + r)]),
                    rho,
                });
            }
        }
        md.x = Mat::zeros(xmax, m);
        md.ybuf = vec![0.0; xmax];
        Some(md)
    }

    /// `out ← G(s)` (with `d` added) by the modal form; `false` (and `out` unspecified) when
    /// the point must go to the Hessenberg kernel instead: near an eigenvalue, an error
    /// estimate above `MODAL_NOISE · ‖G‖_F`, or a non-finite intermediate.
    fn eval(&mut self, s: C64, d: MatRef<'_, f64>, out: &mut Mat<C64>) -> bool {
        match self.isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::detect` found avx512f, avx2 and fma on this CPU.
            Isa::Avx512 => unsafe { modal_avx512(self, s, d, out) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::detect` found avx2 and fma on this CPU.
            Isa::Avx2Fma => unsafe { modal_avx2(self, s, d, out) },
            Isa::Generic => self.eval_body(s, d, out),
        }
    }

    /// The body of [`Modal::eval`], compiled once per instruction set.
    #[inline(always)]
    fn eval_body(&mut self, s: C64, d: MatRef<'_, f64>, out: &mut Mat<C64>) -> bool {
        if cabs1(s).is_nan() || cabs1(s) >= 1e100 {
            return false;
        }
        let thr = self.theta * (self.t_norm + cabs1(s));
        let n1 = self.lam_re.len();
        // distances, reciprocals and the error scale Σ ρ_k |r_k|₁, four lanes at a time
        let (mut mins, mut sums) = ([f64::INFINITY; 4], [0.0; 4]);
        let (lr, li, rho) = (&self.lam_re[..n1], &self.lam_im[..n1], &self.rho[..n1]);
        let (rre, rim) = (&mut self.r_re[..n1], &mut self.r_im[..n1]);
        let mut k = 0;
        while k + 4 <= n1 {
            for l in 0..4 {
                let dr = s.re - lr[k + l];
                let di = s.im - li[k + l];
                let c1 = dr.abs() + di.abs();
                mins[l] = if c1 < mins[l] { c1 } else { mins[l] };
                let inv = 1.0 / (dr * dr + di * di);
                rre[k + l] = dr * inv;
                rim[k + l] = -di * inv;
                sums[l] += rho[k + l] * (c1 * inv);
            }
            k += 4;
        }
        while k < n1 {
            let dr = s.re - lr[k];
            let di = s.im - li[k];
            let c1 = dr.abs() + di.abs();
            mins[0] = if c1 < mins[0] { c1 } else { mins[0] };
            let inv = 1.0 / (dr * dr + di * di);
            rre[k] = dr * inv;
            rim[k] = -di * inv;
            sums[0] += rho[k] * (c1 * inv);
            k += 1;
        }
        let min_d = mins[0].min(mins[1]).min(mins[2].min(mins[3]));
        let mut sum_rho = (sums[0] + sums[1]) + (sums[2] + sums[3]);
        if min_d.is_nan() || min_d <= thr {
            return false;
        }
        let pm = self.p * self.m;
        for e in 0..pm {
            let rr = &self.res_re[e * n1..(e + 1) * n1];
            let ri = &self.res_im[e * n1..(e + 1) * n1];
            let (mut ar, mut ai) = ([0.0; 4], [0.0; 4]);
            let mut k = 0;
            while k + 4 <= n1 {
                for l in 0..4 {
                    let (a, b) = (rr[k + l], ri[k + l]);
                    let (c, dd) = (self.r_re[k + l], self.r_im[k + l]);
                    ar[l] += a * c - b * dd;
                    ai[l] += a * dd + b * c;
                }
                k += 4;
            }
            while k < n1 {
                let (a, b) = (rr[k], ri[k]);
                let (c, dd) = (self.r_re[k], self.r_im[k]);
                ar[0] += a * c - b * dd;
                ai[0] += a * dd + b * c;
                k += 1;
            }
            self.acc[e] = C64::new(
                (ar[0] + ar[1]) + (ar[2] + ar[3]),
                (ai[0] + ai[1]) + (ai[2] + ai[3]),
            );
        }
        let (m, p) = (self.m, self.p);
        for blk in &self.merged {
            let b = blk.t.nrows();
            // X = (sI − T_k)⁻¹ B̃_k by back substitution
            let mut min_piv = f64::INFINITY;
            for j in 0..m {
                for r in (0..b).rev() {
                    let mut v = blk.b[(r, j)];
                    for c in r + 1..b {
                        v += blk.t[(r, c)] * self.x[(c, j)];
                    }
                    let piv = s - blk.t[(r, r)];
                    if cabs1(piv).is_nan() || cabs1(piv) <= thr {
                        return false;
                    }
                    min_piv = min_piv.min(piv.norm());
                    self.x[(r, j)] = v * recip(piv);
                }
            }
            // an upper bound of ‖(sI − T_k)⁻¹‖₂: for the triangular U = sI − T_k, |U⁻¹| ≤
            // 𝓜(U)⁻¹ entrywise, 𝓜(U) the comparison matrix (|u_rr| on the diagonal, −|u_rc|
            // off it; Higham 2002, *Accuracy and Stability of Numerical Algorithms*, §8.3), so
            // ‖U⁻¹‖∞ ≤ ‖𝓜(U)⁻¹ e‖∞ by one back substitution, and ‖·‖₂ ≤ √b ‖·‖∞. A merged
            // (clustered or defective) block is nearly singular well away from its diagonal,
            // where the 1×1 distance test alone would not see it.
            let mut y_max: f64 = 0.0;
            for r in (0..b).rev() {
                let mut v = 1.0;
                for c in r + 1..b {
                    v += blk.t[(r, c)].norm() * self.ybuf[c];
                }
                let y = v / (s - blk.t[(r, r)]).norm();
                self.ybuf[r] = y;
                y_max = y_max.max(y);
            }
            let rn_up = (b as f64).sqrt() * y_max.max(1.0 / min_piv);
            if rn_up.is_nan() || thr * rn_up >= 0.5 {
                // within reach of a perturbation of the size the Hessenberg kernel's pivot
                // test allows: hand the point over, so `Singular` is decided as there
                return false;
            }
            // the rounding estimate uses ‖(sI − T_k)⁻¹‖ ≥ max(‖X‖_F / ‖B̃_k‖_F, 1 / min
            // pivot) (an estimate, like the 1×1 terms: 𝓜(U)⁻¹ is far too pessimistic there)
            let mut xn = 0.0;
            for j in 0..m {
                for r in 0..b {
                    xn += self.x[(r, j)].norm_sqr();
                }
            }
            let bn = blk.b.norm_l2();
            let mut rn = 1.0 / min_piv;
            if bn > 0.0 {
                rn = rn.max(xn.sqrt() / bn);
            }
            sum_rho += blk.rho * rn;
            for q in 0..p {
                for j in 0..m {
                    let mut v = C64::new(0.0, 0.0);
                    for r in 0..b {
                        v += blk.c[(q, r)] * self.x[(r, j)];
                    }
                    self.acc[q * m + j] += v;
                }
            }
        }
        let mut g2 = 0.0;
        for q in 0..p {
            for j in 0..m {
                let g = self.acc[q * m + j] + d[(q, j)];
                g2 += g.norm_sqr();
                out[(q, j)] = g;
            }
        }
        let est = self.n as f64 * f64::EPSILON * sum_rho;
        est <= MODAL_NOISE * g2.sqrt()
    }
}

/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn modal_new_avx2(sys: &Ss) -> Option<Modal> {
    Modal::new_body(sys)
}

/// # Safety
/// The CPU must support AVX-512F, AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn modal_avx512(md: &mut Modal, s: C64, d: MatRef<'_, f64>, out: &mut Mat<C64>) -> bool {
    md.eval_body(s, d, out)
}

/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn modal_avx2(md: &mut Modal, s: C64, d: MatRef<'_, f64>, out: &mut Mat<C64>) -> bool {
    md.eval_body(s, d, out)
}

/// The decoupling equation of the rows `i..j` of the upper-triangular Schur factor `T`
/// (row-major `n × n` in `t`, the original entries): `T₁₁ Y − Y T₂₂ = −T₁₂` with
/// `T₁₁ = T[i..j, i..j]`, `T₂₂ = T[j.., j..]`, `T₁₂ = T[i..j, j..]`, solved column by column,
/// `(T₁₁ − t_cc I) y_c = −t₁₂,c + Σ_{l<c} y_l t_lc`, each by back substitution, the sums
/// accumulated row-wise (`rhs += y_l t_{l,·}`, contiguous rows). `Y` (row-major
/// `(j − i) × (n − j)`) goes to `y`. Returns `false` as soon as a divisor is at most `tiny` or
/// an entry exceeds `Y_MAX` (the block must then be merged with the next eigenvalue).
#[inline(always)]
fn solve_decoupling(t: &[C64], n: usize, i: usize, j: usize, tiny: f64, y: &mut Vec<C64>) -> bool {
    let (b, r) = (j - i, n - j);
    y.clear();
    for ii in 0..b {
        y.extend(t[(i + ii) * n + j..(i + ii + 1) * n].iter().map(|&v| -v));
    }
    for kk in 0..r {
        let c = j + kk;
        let tcc = t[c * n + c];
        for ii in (0..b).rev() {
            let mut v = y[ii * r + kk];
            for jj in ii + 1..b {
                v -= t[(i + ii) * n + i + jj] * y[jj * r + kk];
            }
            let piv = t[(i + ii) * n + i + ii] - tcc;
            if cabs1(piv).is_nan() || cabs1(piv) <= tiny {
                return false;
            }
            let yv = v * recip(piv);
            if cabs1(yv).is_nan() || cabs1(yv) > Y_MAX {
                return false;
            }
            y[ii * r + kk] = yv;
        }
        // rhs[:, kk+1..] += y[:, kk] T[c, c+1..]
        let trow = &t[c * n + c + 1..(c + 1) * n];
        for ii in 0..b {
            let yv = y[ii * r + kk];
            if yv == C64::new(0.0, 0.0) {
                continue;
            }
            let dst = &mut y[ii * r + kk + 1..(ii + 1) * r];
            for (dv, &tv) in dst.iter_mut().zip(trow) {
                *dv += yv * tv;
            }
        }
    }
    true
}

impl Ss {
    /// Transfer matrix `G(s) = C (sI − A)⁻¹ B + D` (`p × m`) at one complex point `s` (the
    /// Laplace variable; for a sampled system the point is `z`, e.g. `z = e^{jωT}`).
    ///
    /// Uses the Hessenberg method of [`FreqResp`] (Laub 1981); for many points build a
    /// [`FreqResp`] once or call [`Ss::freqresp`]. A static gain (n = 0) returns `D`. Fails with
    /// [`LtiError::Singular`] when `s` is an eigenvalue of `A` to working precision (see the
    /// [module documentation](crate::freq)) and [`LtiError::NonFinite`] for a non-finite `s`.
    pub fn eval(&self, s: C64) -> Result<Mat<C64>> {
        let mut ws = FreqResp::new(self)?;
        let mut out = ws.new_output();
        ws.eval_into(s, &mut out)?;
        Ok(out)
    }

    /// Frequency response at the frequencies `w` (rad/s): `G(jω)` for a continuous system,
    /// `G(e^{jωT})` for a sampled one with period `T`. One `p × m` complex matrix per
    /// frequency, in the order of `w`.
    ///
    /// The system is balanced and reduced once, to Hessenberg form (each frequency then costs
    /// O(n² (1 + min(m, p))), Laub 1981) or, for enough frequencies and a well-conditioned
    /// eigenbasis, to block-diagonal form (O(n p m) per frequency); see
    /// [`FreqResp::for_points`] and the [module documentation](crate::freq). Fails with [`LtiError::NonFinite`] for a
    /// non-finite frequency and [`LtiError::Singular`] when some `jω` (or `e^{jωT}`) is a pole
    /// to working precision.
    pub fn freqresp(&self, w: &[f64]) -> Result<Vec<Mat<C64>>> {
        let mut ws = FreqResp::for_points(self, w.len())?;
        let mut out = Vec::with_capacity(w.len());
        for &wk in w {
            let mut g = ws.new_output();
            ws.freq_into(wk, &mut g)?;
            out.push(g);
        }
        Ok(out)
    }
}

/// Seeded generators of random test systems, shared by the tests of this crate's frequency and
/// analysis modules.
#[cfg(test)]
pub(crate) mod test_systems {
    use crate::domain::TimeDomain;
    use crate::linalg::solve_complex;
    use crate::ss::Ss;
    use faer::Mat;
    use num_complex::Complex64 as C64;

    pub use crate::testgen::Rng;

    /// Real block-diagonal modal matrix with the given poles (a complex pole stands for its
    /// conjugate pair and gives a 2×2 block `[[σ, ω], [−ω, σ]]`).
    pub fn modal(poles: &[C64]) -> Mat<f64> {
        let n: usize = poles.iter().map(|p| if p.im != 0.0 { 2 } else { 1 }).sum();
        let mut a = Mat::<f64>::zeros(n, n);
        let mut i = 0;
        for p in poles {
            if p.im != 0.0 {
                a[(i, i)] = p.re;
                a[(i + 1, i + 1)] = p.re;
                a[(i, i + 1)] = p.im;
                a[(i + 1, i)] = -p.im;
                i += 2;
            } else {
                a[(i, i)] = p.re;
                i += 1;
            }
        }
        a
    }

    /// A random stable system with n states, m inputs and p outputs: poles drawn with
    /// |Re| log-uniform in [0.1, 10] (continuous) or radius in [0.1, 0.95] (sampled), about half
    /// of them in complex pairs, a random strictly block-upper coupling (non-normal `A`; entries
    /// of size 0.5, shrinking like 1/√n beyond 16 states), a
    /// random orthogonal change of state coordinates, and Gaussian `B`, `C`, `D`.
    pub fn random_stable(n: usize, m: usize, p: usize, domain: TimeDomain, seed: u64) -> Ss {
        let mut rng = Rng::new(seed);
        let mut poles = vec![];
        let mut k = 0;
        while k < n {
            let pair = k + 1 < n && rng.uniform() < 0.5;
            let pole = match domain {
                TimeDomain::Continuous => {
                    let re = -rng.log_range(0.1, 10.0);
                    let im = if pair { rng.log_range(0.1, 10.0) } else { 0.0 };
                    C64::new(re, im)
                }
                TimeDomain::Discrete(_) => {
                    let r = rng.range(0.1, 0.95);
                    if pair {
                        C64::from_polar(r, rng.range(0.05, 3.0))
                    } else if rng.uniform() < 0.2 {
                        C64::new(-r, 0.0)
                    } else {
                        C64::new(r, 0.0)
                    }
                }
            };
            poles.push(pole);
            k += if pair { 2 } else { 1 };
        }
        let mut a = modal(&poles);
        // strictly upper coupling outside the 2×2 blocks keeps the eigenvalues; its size
        // shrinks like 1/√n beyond 16 states so that large systems stay moderately non-normal
        let coupling = 0.5 * (16.0 / n.max(16) as f64).sqrt();
        for j in 0..n {
            for i in 0..j {
                if a[(i, j)] == 0.0 && !(i + 1 == j && a[(j, i)] != 0.0) {
                    a[(i, j)] = coupling * rng.normal();
                }
            }
        }
        let q = rng.orthogonal(n);
        let a = &q * &a * q.transpose();
        let b = rng.normal_mat(n, m);
        let c = rng.normal_mat(p, n);
        let d = rng.normal_mat(p, m);
        Ss::new(a, b, c, d, domain).expect("valid random system")
    }

    /// `Q A Qᵀ` for a random orthogonal `Q`, with Gaussian `B` (n × 2) and `C` (2 × n) and
    /// `D = 0`, continuous: a 2 × 2 system whose dynamics `A` are hidden in dense coordinates.
    pub fn hidden_2x2(a: &Mat<f64>, rng: &mut Rng) -> Ss {
        let n = a.nrows();
        let q = rng.orthogonal(n);
        Ss::new(
            &q * a * q.transpose(),
            rng.normal_mat(n, 2),
            rng.normal_mat(2, n),
            Mat::zeros(2, 2),
            TimeDomain::Continuous,
        )
        .expect("valid hidden system")
    }

    /// Reference `C (sI − A)⁻¹ B + D` by a dense complex LU solve.
    pub fn dense_eval(sys: &Ss, s: C64) -> Mat<C64> {
        let n = sys.nstates();
        let a = sys.a();
        let m = Mat::from_fn(n, n, |i, j| {
            C64::new(
                if i == j { s.re } else { 0.0 } - a[(i, j)],
                if i == j { s.im } else { 0.0 },
            )
        });
        let b = crate::linalg::to_complex(sys.b().as_ref());
        let x = solve_complex(m.as_ref(), b.as_ref(), "sI - A").expect("nonsingular");
        crate::linalg::to_complex(sys.c().as_ref()) * x
            + crate::linalg::to_complex(sys.d().as_ref())
    }

    /// What a backward-stable evaluation of `G(s)` may differ from the dense solve `want` by,
    /// in Frobenius norm: `1e-12 ‖G‖_F + ε κ₂(sI − A) ‖C‖_F ‖X‖_F` with `X = (sI − A)⁻¹ B`
    /// (the first-order forward error of a backward error of order ε, or 1e-12 relative where
    /// that is smaller).
    pub fn agreement_bound(sys: &Ss, s: C64, want: &Mat<C64>) -> f64 {
        let n = sys.nstates();
        let mat = Mat::from_fn(n, n, |i, j| {
            let diag = if i == j { s } else { C64::new(0.0, 0.0) };
            diag - sys.a()[(i, j)]
        });
        let sv = mat.singular_values().expect("SVD converges");
        let kappa = sv[0] / sv[n - 1];
        let b = crate::linalg::to_complex(sys.b().as_ref());
        let x = solve_complex(mat.as_ref(), b.as_ref(), "sI - A").expect("nonsingular");
        1e-12 * want.norm_l2() + f64::EPSILON * kappa * sys.c().norm_l2() * x.norm_l2()
    }

    /// ‖x − y‖_F / ‖y‖_F.
    pub fn rel_err(x: &Mat<C64>, y: &Mat<C64>) -> f64 {
        let mut num = 0.0;
        let mut den = 0.0;
        for j in 0..y.ncols() {
            for i in 0..y.nrows() {
                num += (x[(i, j)] - y[(i, j)]).norm_sqr();
                den += y[(i, j)].norm_sqr();
            }
        }
        (num / den).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::test_systems::{agreement_bound, dense_eval, modal, random_stable, rel_err, Rng};
    use super::*;
    use crate::linalg::max_abs;
    use proptest::prelude::*;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    fn siso(a: &[Vec<f64>], b: &[Vec<f64>], cc: &[Vec<f64>], d: f64) -> Ss {
        Ss::from_rows(a, b, cc, &[vec![d]], TimeDomain::Continuous).unwrap()
    }

    #[test]
    fn hessenberg_reconstructs_a() {
        for (n, seed) in [(1, 1), (2, 2), (3, 3), (7, 4), (40, 5), (130, 6)] {
            let sys = random_stable(n, 1, 1, TimeDomain::Continuous, seed);
            let id = Mat::<f64>::identity(n, n);
            // with B = I and C = I the outputs are Qᵀ and Q
            let (h, qt, q) = hessenberg_system(sys.a().as_ref(), id.as_ref(), id.as_ref());
            let rec = &q * &h * &qt;
            let scale = max_abs(sys.a().as_ref());
            assert!(max_abs((&rec - sys.a()).as_ref()) < 1e-13 * n as f64 * scale);
            assert!(max_abs((&q * &qt - &id).as_ref()) < 1e-14 * n as f64);
            for j in 0..n {
                for i in j + 2..n {
                    assert_eq!(h[(i, j)], 0.0);
                }
            }
        }
    }

    #[test]
    fn mass_spring_damper() {
        // m x'' + c x' + k x = F, y = x: G(s) = 1 / (m s² + c s + k)
        let (m, cd, k) = (2.0, 0.3, 50.0);
        let sys = siso(
            &[vec![0.0, 1.0], vec![-k / m, -cd / m]],
            &[vec![0.0], vec![1.0 / m]],
            &[vec![1.0, 0.0]],
            0.0,
        );
        let w: Vec<f64> = (0..41).map(|i| 10f64.powf(-2.0 + 0.1 * i as f64)).collect();
        let g = sys.freqresp(&w).unwrap();
        for (wk, gk) in w.iter().zip(&g) {
            let s = c(0.0, *wk);
            let want = 1.0 / (m * s * s + cd * s + k);
            assert!((gk[(0, 0)] - want).norm() <= 1e-14 * want.norm(), "w={wk}");
        }
    }

    #[test]
    fn lightly_damped_mode_near_resonance() {
        // G(s) = wn² / (s² + 2 ζ wn s + wn²), ζ = 1e-4, companion realisation.
        let (wn, zeta) = (30.0, 1e-4);
        let sys = siso(
            &[vec![0.0, 1.0], vec![-wn * wn, -2.0 * zeta * wn]],
            &[vec![0.0], vec![wn * wn]],
            &[vec![1.0, 0.0]],
            0.0,
        );
        let mut ws = FreqResp::new(&sys).unwrap();
        let mut g = ws.new_output();
        for r in [0.99, 0.9999, 0.99999, 1.0, 1.00001, 1.0001, 1.01] {
            let w = wn * r;
            ws.freq_into(w, &mut g).unwrap();
            let s = c(0.0, w);
            let want = wn * wn / (s * s + 2.0 * zeta * wn * s + wn * wn);
            // relative condition ≈ ‖A‖ / (distance to the pole) ≈ 1 / ζ: allow 1e4 ε-ish
            assert!((g[(0, 0)] - want).norm() <= 1e-11 * want.norm(), "w/wn={r}");
        }
        // exactly at resonance |G| = 1 / (2ζ)
        ws.freq_into(wn, &mut g).unwrap();
        assert!((g[(0, 0)] - c(0.0, -1.0 / (2.0 * zeta))).norm() < 1e-11 / (2.0 * zeta));
    }

    #[test]
    fn integrator_and_pole_on_the_point() {
        let sys = siso(&[vec![0.0]], &[vec![1.0]], &[vec![1.0]], 0.0);
        let g = sys.freqresp(&[1e-9, 1.0, 1e9]).unwrap();
        for (w, gk) in [1e-9, 1.0, 1e9].iter().zip(&g) {
            assert!((gk[(0, 0)] - c(0.0, -1.0 / w)).norm() <= 1e-15 / w);
        }
        assert!(matches!(
            sys.eval(c(0.0, 0.0)),
            Err(LtiError::Singular { rcond, .. }) if rcond == 0.0
        ));
        assert!(matches!(
            sys.freqresp(&[1.0, 0.0]),
            Err(LtiError::Singular { .. })
        ));
        // undamped oscillator evaluated on its pole ±j, and a double integrator at 0
        let osc = siso(
            &[vec![0.0, 1.0], vec![-1.0, 0.0]],
            &[vec![0.0], vec![1.0]],
            &[vec![1.0, 0.0]],
            0.0,
        );
        for s in [c(0.0, 1.0), c(0.0, -1.0)] {
            let e = osc.eval(s).unwrap_err();
            assert!(e.to_string().contains("singular"), "{e}");
        }
        let dbl = siso(
            &[vec![0.0, 1.0], vec![0.0, 0.0]],
            &[vec![0.0], vec![1.0]],
            &[vec![1.0, 0.0]],
            0.0,
        );
        assert!(matches!(
            dbl.eval(c(0.0, 0.0)),
            Err(LtiError::Singular { .. })
        ));
        let g = dbl.eval(c(0.0, 2.0)).unwrap();
        assert!((g[(0, 0)] - c(-0.25, 0.0)).norm() < 1e-16);
    }

    #[test]
    fn biproper_system() {
        // G(s) = (s + 2) / (s + 1) = 1 + 1 / (s + 1)
        let sys = siso(&[vec![-1.0]], &[vec![1.0]], &[vec![1.0]], 1.0);
        for w in [0.0, 0.3, 1.0, 1e3, 1e12] {
            let s = c(0.0, w);
            let want = (s + 2.0) / (s + 1.0);
            let g = sys.eval(s).unwrap();
            assert!((g[(0, 0)] - want).norm() <= 1e-15 * want.norm());
        }
    }

    /// `G_ij(s) = Σ_k C_ik B_kj / (s − λ_k) + D_ij` of a diagonal system.
    fn modal_response(lam: &[f64], b: &Mat<f64>, cm: &Mat<f64>, d: &Mat<f64>, s: C64) -> Mat<C64> {
        Mat::from_fn(cm.nrows(), b.ncols(), |i, j| {
            let mut g = c(d[(i, j)], 0.0);
            for (k, &l) in lam.iter().enumerate() {
                g += cm[(i, k)] * b[(k, j)] / (s - l);
            }
            g
        })
    }

    #[test]
    fn mimo_two_by_three_and_three_by_two() {
        let lam = [-1.0, -2.0, -3.0, -0.5];
        let a = Mat::from_fn(4, 4, |i, j| if i == j { lam[i] } else { 0.0 });
        let b = Mat::from_fn(4, 3, |i, j| (i as f64 + 1.0) * 0.5 - j as f64);
        let cm = Mat::from_fn(2, 4, |i, j| 1.0 + i as f64 - 0.25 * j as f64);
        let d = Mat::from_fn(2, 3, |i, j| 0.1 * (i + j) as f64);
        let sys = Ss::new(
            a.clone(),
            b.clone(),
            cm.clone(),
            d.clone(),
            TimeDomain::Continuous,
        )
        .unwrap();
        // the dual (3 outputs, 2 inputs) runs the transposed kernel
        let dual = Ss::new(
            a.transpose().to_owned(),
            cm.transpose().to_owned(),
            b.transpose().to_owned(),
            d.transpose().to_owned(),
            TimeDomain::Continuous,
        )
        .unwrap();
        let w = [0.0, 0.1, 1.0, 7.0, 100.0];
        let g = sys.freqresp(&w).unwrap();
        let gd = dual.freqresp(&w).unwrap();
        for (k, &wk) in w.iter().enumerate() {
            let want = modal_response(&lam, &b, &cm, &d, c(0.0, wk));
            assert_eq!((g[k].nrows(), g[k].ncols()), (2, 3));
            assert!(rel_err(&g[k], &want) < 1e-15, "w={wk}");
            let wt = want.transpose().to_owned();
            assert!(rel_err(&gd[k], &wt) < 1e-15, "dual w={wk}");
        }
    }

    #[test]
    fn sampled_systems() {
        // G(z) = 1 / (z − 0.5), T = 0.1 s, at z = e^{jωT}
        let dt = 0.1;
        let sys = Ss::from_rows(
            &[vec![0.5]],
            &[vec![1.0]],
            &[vec![1.0]],
            &[],
            TimeDomain::sampled(dt).unwrap(),
        )
        .unwrap();
        let w = [0.0, 1.0, 10.0, std::f64::consts::PI / dt];
        for (wk, g) in w.iter().zip(sys.freqresp(&w).unwrap()) {
            let z = C64::from_polar(1.0, wk * dt);
            let want = 1.0 / (z - 0.5);
            assert!((g[(0, 0)] - want).norm() < 1e-15 * want.norm());
        }
        // a pole at z = 1 (sampled integrator) is singular at ω = 0
        let integ = Ss::from_rows(
            &[vec![1.0]],
            &[vec![dt]],
            &[vec![1.0]],
            &[],
            TimeDomain::sampled(dt).unwrap(),
        )
        .unwrap();
        assert!(matches!(
            integ.freqresp(&[0.0]),
            Err(LtiError::Singular { .. })
        ));
        // random sampled MIMO systems against the dense solve
        for seed in 0..6 {
            let sys = random_stable(12, 2, 3, TimeDomain::Discrete(0.01), seed);
            let mut ws = FreqResp::new(&sys).unwrap();
            let mut g = ws.new_output();
            for k in 0..30 {
                let w = 10f64.powf(-1.0 + 0.08 * k as f64);
                ws.freq_into(w, &mut g).unwrap();
                let want = dense_eval(&sys, C64::from_polar(1.0, w * 0.01));
                assert!(rel_err(&g, &want) < 1e-12, "seed {seed} w {w}");
            }
        }
    }

    #[test]
    fn stiff_system_poles_from_1e_minus_3_to_1e4() {
        // modal form with poles −1e-3 … −1e4 (and two lightly damped pairs), rotated by a
        // random orthogonal Q: the exact response is that of the modal form.
        let poles = [
            c(-1e-3, 0.0),
            c(-1e-2, 0.05),
            c(-0.3, 0.0),
            c(-2.0, 40.0),
            c(-10.0, 0.0),
            c(-1e2, 1e3),
            c(-1e3, 0.0),
            c(-1e4, 0.0),
        ];
        let am = modal(&poles);
        let n = am.nrows();
        let mut rng = Rng::new(7);
        let bm = rng.normal_mat(n, 2);
        let cm = rng.normal_mat(2, n);
        let d = Mat::<f64>::zeros(2, 2);
        let q = rng.orthogonal(n);
        let sys = Ss::new(
            &q * &am * q.transpose(),
            &q * &bm,
            &cm * q.transpose(),
            d.clone(),
            TimeDomain::Continuous,
        )
        .unwrap();
        let modal_sys = Ss::new(am, bm, cm, d, TimeDomain::Continuous).unwrap();
        let w: Vec<f64> = (0..45)
            .map(|i| 10f64.powf(-5.0 + 0.25 * i as f64))
            .collect();
        let g = sys.freqresp(&w).unwrap();
        for (k, &wk) in w.iter().enumerate() {
            let s = c(0.0, wk);
            // the modal (block-diagonal) form is solved exactly enough by the dense solve
            let exact = dense_eval(&modal_sys, s);
            // ε‖A‖/|λ_min| ≈ 2e-9 is the data error from rotating A in floating point
            assert!(
                rel_err(&g[k], &exact) < 2e-8,
                "w={wk}: {}",
                rel_err(&g[k], &exact)
            );
            let dense = dense_eval(&sys, s);
            assert!(rel_err(&g[k], &dense) < 2e-8, "w={wk}");
        }
    }

    #[test]
    fn wide_mimo_uses_several_fused_blocks() {
        // min(m, p) = 6 > MAX_FUSED residual rows per sweep, both orientations, and a size
        // that is not a multiple of LANES
        for (n, m, p, seed) in [(21, 6, 7, 1), (13, 9, 6, 2), (8, 5, 5, 3)] {
            let sys = random_stable(n, m, p, TimeDomain::Continuous, seed);
            for w in [0.01, 0.7, 3.0, 80.0] {
                let s = c(0.0, w);
                let e = rel_err(&sys.eval(s).unwrap(), &dense_eval(&sys, s));
                assert!(e < 1e-12, "n={n} m={m} p={p} w={w}: {e:e}");
            }
        }
    }

    #[test]
    fn every_instruction_set_gives_the_same_response() {
        // the plain kernel and each runtime-dispatched build this CPU supports
        let mut isas = vec![Isa::Generic];
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                isas.push(Isa::Avx2Fma);
                if is_x86_feature_detected!("avx512f") {
                    isas.push(Isa::Avx512);
                }
            }
        }
        for (n, m, p, seed) in [
            (1, 1, 1, 1),
            (2, 1, 2, 2),
            (17, 2, 2, 3),
            (30, 3, 1, 4),
            (9, 5, 6, 5),
        ] {
            let sys = random_stable(n, m, p, TimeDomain::Continuous, seed);
            for &isa in &isas {
                let mut ws = FreqResp::new(&sys).unwrap();
                ws.isa = isa;
                let mut g = ws.new_output();
                for w in [0.01, 0.5, 2.0, 40.0] {
                    ws.freq_into(w, &mut g).unwrap();
                    let want = dense_eval(&sys, c(0.0, w));
                    assert!(rel_err(&g, &want) < 1e-12, "{isa:?} n={n} w={w}");
                }
            }
        }
    }

    /// Counts heap allocations made by the current thread (the test binary's allocator; it
    /// forwards everything to the system allocator).
    mod counting_alloc {
        use std::alloc::{GlobalAlloc, Layout, System};
        use std::cell::Cell;

        thread_local! {
            static COUNT: Cell<u64> = const { Cell::new(0) };
        }

        pub struct Counting;

        unsafe impl GlobalAlloc for Counting {
            unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
                let _ = COUNT.try_with(|c| c.set(c.get() + 1));
                // SAFETY: forwarded unchanged to the system allocator.
                unsafe { System.alloc(layout) }
            }
            unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
                // SAFETY: forwarded unchanged to the system allocator.
                unsafe { System.dealloc(ptr, layout) }
            }
        }

        #[global_allocator]
        static GLOBAL: Counting = Counting;

        pub fn count() -> u64 {
            COUNT.with(|c| c.get())
        }
    }

    #[test]
    fn workspace_evaluation_does_not_allocate() {
        for (n, m, p) in [(1, 1, 1), (12, 2, 3), (33, 3, 2), (20, 5, 6)] {
            let sys = random_stable(n, m, p, TimeDomain::Continuous, 9);
            let mut ws = FreqResp::new(&sys).unwrap();
            let mut g = ws.new_output();
            let before = counting_alloc::count();
            for k in 0..50 {
                ws.freq_into(0.01 * 1.2f64.powi(k), &mut g).unwrap();
                ws.eval_into(c(-0.3, 0.1 * k as f64), &mut g).unwrap();
            }
            assert_eq!(counting_alloc::count(), before, "n={n} m={m} p={p}");
        }
        // the counter does see allocations
        let before = counting_alloc::count();
        let v = std::hint::black_box(vec![1u8; 64]);
        assert!(counting_alloc::count() > before && v.len() == 64);
    }

    #[test]
    fn large_system_matches_dense_solve() {
        // the size of the benchmark's largest case, odd and even n (single final step or not)
        for (n, seed) in [(150, 21), (151, 22)] {
            let sys = random_stable(n, 2, 2, TimeDomain::Continuous, seed);
            let mut ws = FreqResp::new(&sys).unwrap();
            let mut g = ws.new_output();
            for w in [0.01, 0.3, 1.7, 9.0, 500.0] {
                ws.freq_into(w, &mut g).unwrap();
                let want = dense_eval(&sys, c(0.0, w));
                let e = rel_err(&g, &want) * want.norm_l2();
                let bound = agreement_bound(&sys, c(0.0, w), &want);
                assert!(e <= bound, "n={n} w={w}: {e:e} > {bound:e}");
            }
        }
    }

    #[test]
    fn static_gain_and_empty_systems() {
        let d = Mat::from_fn(2, 3, |i, j| (i * 3 + j) as f64);
        let sys = Ss::gain(d.clone(), TimeDomain::Continuous).unwrap();
        let g = sys.freqresp(&[0.0, 5.0]).unwrap();
        for gk in &g {
            for i in 0..2 {
                for j in 0..3 {
                    assert_eq!(gk[(i, j)], c(d[(i, j)], 0.0));
                }
            }
        }
        // states but no inputs: an empty 1×0 response
        let noin = Ss::new(
            Mat::from_fn(1, 1, |_, _| -1.0),
            Mat::zeros(1, 0),
            Mat::from_fn(1, 1, |_, _| 1.0),
            Mat::zeros(1, 0),
            TimeDomain::Continuous,
        )
        .unwrap();
        let g = noin.eval(c(0.0, 1.0)).unwrap();
        assert_eq!((g.nrows(), g.ncols()), (1, 0));
    }

    #[test]
    fn bad_arguments_are_errors() {
        let sys = random_stable(3, 2, 2, TimeDomain::Continuous, 1);
        let mut ws = FreqResp::new(&sys).unwrap();
        let mut wrong = Mat::<C64>::zeros(2, 3);
        assert!(matches!(
            ws.eval_into(c(0.0, 1.0), &mut wrong),
            Err(LtiError::Dimension {
                expected: 2,
                got: 3,
                ..
            })
        ));
        let mut g = ws.new_output();
        assert!(matches!(
            ws.eval_into(c(f64::NAN, 1.0), &mut g),
            Err(LtiError::NonFinite { .. })
        ));
        assert!(matches!(
            sys.freqresp(&[1.0, f64::INFINITY]),
            Err(LtiError::NonFinite { .. })
        ));
        // the workspace stays usable after an error
        ws.freq_into(1.0, &mut g).unwrap();
        assert!(rel_err(&g, &dense_eval(&sys, c(0.0, 1.0))) < 1e-13);
    }

    #[test]
    fn badly_scaled_system_is_balanced() {
        // states in wildly different units: T⁻¹ A T with T = diag(1, 1e6, 1e-6)
        let a0 = Mat::from_fn(3, 3, |i, j| {
            [[-1.0, 2.0, 0.5], [-3.0, -2.0, 1.0], [0.2, -1.0, -4.0]][i][j]
        });
        let t = [1.0, 1e6, 1e-6];
        let a = Mat::from_fn(3, 3, |i, j| a0[(i, j)] * t[j] / t[i]);
        let b0 = Mat::from_fn(3, 1, |i, _| [1.0, -1.0, 2.0][i]);
        let c0 = Mat::from_fn(1, 3, |_, j| [0.5, 1.0, -1.0][j]);
        let b = Mat::from_fn(3, 1, |i, _| b0[(i, 0)] / t[i]);
        let cc = Mat::from_fn(1, 3, |_, j| c0[(0, j)] * t[j]);
        let zero = Mat::<f64>::zeros(1, 1);
        let scaled = Ss::new(a, b, cc, zero.clone(), TimeDomain::Continuous).unwrap();
        let plain = Ss::new(a0, b0, c0, zero, TimeDomain::Continuous).unwrap();
        for w in [0.01, 1.0, 100.0] {
            let s = c(0.0, w);
            let want = dense_eval(&plain, s);
            assert!(rel_err(&scaled.eval(s).unwrap(), &want) < 1e-14, "w={w}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        /// Hessenberg response = dense complex solve on random stable systems, continuous and
        /// sampled, both kernel orientations:
        /// `‖ΔG‖_F ≤ 1e-12 ‖G‖_F + ε κ₂(sI − A) ‖C‖_F ‖X‖_F`, `X = (sI − A)⁻¹ B`.
        /// Both methods are backward stable, so they may differ by the first-order forward
        /// error bound of a backward error of order ε (the second term); on well-conditioned
        /// points the first term, 1e-12 relative, is what binds. The random non-normal systems
        /// reach κ ≈ 1e6 and `‖C‖‖X‖ / ‖G‖` ≈ 60, where 1e-12 alone would be luck.
        #[test]
        fn freqresp_matches_dense_solve(
            seed in any::<u64>(),
            n in 1usize..40,
            m in 1usize..4,
            p in 1usize..4,
            sampled in any::<bool>(),
        ) {
            let dom = if sampled { TimeDomain::Discrete(0.05) } else { TimeDomain::Continuous };
            let sys = random_stable(n, m, p, dom, seed);
            let w: Vec<f64> = (0..25).map(|k| 10f64.powf(-2.0 + 0.15 * k as f64)).collect();
            let g = sys.freqresp(&w).unwrap();
            for (k, &wk) in w.iter().enumerate() {
                let s = dom.frequency_point(wk);
                let want = dense_eval(&sys, s);
                let e = rel_err(&g[k], &want) * want.norm_l2();
                let bound = agreement_bound(&sys, s, &want);
                prop_assert!(e <= bound, "n={} w={} err={:e} bound={:e}", n, wk, e, bound);
            }
        }
    }
}

#[cfg(test)]
mod modal_tests {
    use super::test_systems::{hidden_2x2, modal, random_stable, rel_err, Rng};
    use super::*;
    use proptest::prelude::*;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    /// Modal and Hessenberg responses of `sys` at `w` (rad/s): the largest relative
    /// difference, and how many points the modal path answered itself.
    fn compare(sys: &Ss, w: &[f64]) -> (f64, usize) {
        let mut fast = FreqResp::for_points(sys, usize::MAX / 64).unwrap();
        let mut slow = FreqResp::new(sys).unwrap();
        let (mut gf, mut gs) = (fast.new_output(), slow.new_output());
        let mut worst: f64 = 0.0;
        let mut answered = 0;
        for &wk in w {
            let s = sys.domain().frequency_point(wk);
            let rs = slow.eval_into(s, &mut gs);
            let rf = fast.eval_into(s, &mut gf);
            assert_eq!(rs.is_ok(), rf.is_ok(), "w={wk}");
            if rs.is_ok() {
                worst = worst.max(rel_err(&gf, &gs));
                if let Some(md) = fast.modal.as_deref_mut() {
                    let mut tmp = Mat::<C64>::zeros(sys.noutputs(), sys.ninputs());
                    if md.eval(s, sys.d().as_ref(), &mut tmp) {
                        answered += 1;
                    }
                }
            }
        }
        (worst, answered)
    }

    fn grid(lo: f64, hi: f64, k: usize) -> Vec<f64> {
        (0..k)
            .map(|i| lo * (hi / lo).powf(i as f64 / (k - 1) as f64))
            .collect()
    }

    #[test]
    fn random_systems_take_the_modal_path_and_agree() {
        for (n, m, p, seed) in [(10, 2, 2, 1), (50, 2, 2, 2), (37, 3, 1, 3), (60, 1, 4, 4)] {
            let sys = random_stable(n, m, p, TimeDomain::Continuous, seed);
            let ws = FreqResp::for_points(&sys, 1000).unwrap();
            assert!(ws.is_modal(), "n={n}");
            let (e, answered) = compare(&sys, &grid(1e-2, 1e3, 200));
            eprintln!(
                "n={n} kappa={:?} err={e:e} answered={answered}",
                ws.modal_condition()
            );
            assert!(e < 1e-10, "n={n}: {e:e}");
            assert!(answered >= 190, "n={n}: {answered}");
        }
    }

    /// `Q (modal form) Qᵀ` with Gaussian B, C, D: a system with the given poles.
    fn rotated(poles: &[C64], m: usize, p: usize, domain: TimeDomain, seed: u64) -> Ss {
        let am = modal(poles);
        let n = am.nrows();
        let mut rng = Rng::new(seed);
        let q = rng.orthogonal(n);
        Ss::new(
            &q * &am * q.transpose(),
            rng.normal_mat(n, m),
            rng.normal_mat(p, n),
            rng.normal_mat(p, m),
            domain,
        )
        .unwrap()
    }

    #[test]
    fn lightly_damped_modes_zeta_1e_minus_4() {
        let wn = [0.7, 3.0, 30.0, 300.0];
        let poles: Vec<C64> = wn
            .iter()
            .map(|&w| c(-1e-4 * w, w * (1.0f64 - 1e-8).sqrt()))
            .chain([c(-1.0, 0.0), c(-5.0, 2.0)])
            .collect();
        let sys = rotated(&poles, 2, 2, TimeDomain::Continuous, 11);
        assert!(FreqResp::for_points(&sys, 1000).unwrap().is_modal());
        // dense around every resonance (±1e-3 … ±1e-6 relative, and the peak itself)
        let mut w = grid(1e-2, 1e4, 200);
        for &x in &wn {
            for r in [
                0.999, 0.9999, 0.99999, 0.999999, 1.0, 1.000001, 1.00001, 1.0001, 1.001,
            ] {
                w.push(x * r);
            }
        }
        let (e, answered) = compare(&sys, &w);
        assert!(e < 1e-10, "{e:e}");
        assert!(answered > w.len() / 2, "{answered} of {}", w.len());
    }

    #[test]
    fn stiff_poles_from_1e_minus_3_to_1e4() {
        let poles = [
            c(-1e-3, 0.0),
            c(-1e-2, 0.05),
            c(-0.3, 0.0),
            c(-2.0, 40.0),
            c(-10.0, 0.0),
            c(-1e2, 1e3),
            c(-1e3, 0.0),
            c(-1e4, 0.0),
        ];
        let sys = rotated(&poles, 2, 2, TimeDomain::Continuous, 12);
        assert!(FreqResp::for_points(&sys, 1000).unwrap().is_modal());
        let (e, answered) = compare(&sys, &grid(1e-5, 1e6, 120));
        assert!(e < 1e-10, "{e:e}");
        assert!(answered >= 100, "{answered}");
    }

    #[test]
    fn jordan_blocks_and_near_repeated_eigenvalues_take_the_safe_route() {
        // a 3×3 Jordan block at −1 (nilpotent part of size 1), a pair 1e-9 apart with unit
        // coupling, and well separated modes; rotated
        let mut rng = Rng::new(13);
        let n = 9;
        let mut a = Mat::<f64>::zeros(n, n);
        for (i, l) in [-1.0, -1.0, -1.0, -2.0, -2.0 - 1e-9, -5.0, -0.3]
            .iter()
            .enumerate()
        {
            a[(i, i)] = *l;
        }
        a[(0, 1)] = 1.0;
        a[(1, 2)] = 1.0;
        a[(3, 4)] = 1.0;
        a[(7, 7)] = -1.5;
        a[(8, 8)] = -1.5;
        a[(7, 8)] = 4.0;
        a[(8, 7)] = -4.0;
        let sys = hidden_2x2(&a, &mut rng);
        let ws = FreqResp::for_points(&sys, 1000).unwrap();
        // either merged blocks for both clusters, or the Hessenberg path altogether
        if let Some(blocks) = ws.modal_blocks() {
            assert!(blocks.iter().filter(|&&b| b > 1).count() >= 2, "{blocks:?}");
            assert!(blocks.iter().all(|&b| b <= 4), "{blocks:?}");
        }
        let (e, _) = compare(&sys, &grid(1e-3, 1e3, 150));
        assert!(e < 1e-10, "{e:e}");
        // an exactly defective matrix with a large nilpotent part (Jordan block of size 6)
        let mut j = Mat::<f64>::zeros(6, 6);
        for i in 0..6 {
            j[(i, i)] = -0.5;
            if i + 1 < 6 {
                j[(i, i + 1)] = 3.0;
            }
        }
        let q = rng.orthogonal(6);
        let sys = Ss::new(
            &q * &j * q.transpose(),
            rng.normal_mat(6, 1),
            rng.normal_mat(1, 6),
            Mat::zeros(1, 1),
            TimeDomain::Continuous,
        )
        .unwrap();
        let (e, _) = compare(&sys, &grid(1e-3, 1e3, 150));
        assert!(e < 1e-10, "{e:e}");
        // points approaching the defective eigenvalue −0.5 off the axis: the merged block is
        // nearly singular far from its diagonal, so the modal path must hand over wherever
        // the Hessenberg kernel says `Singular`, and agree where it answers
        let mut fast = FreqResp::for_points(&sys, usize::MAX / 64).unwrap();
        assert!(fast.is_modal(), "the Jordan block is merged, not refused");
        assert!(fast.modal_blocks().unwrap().contains(&6));
        let mut slow = FreqResp::new(&sys).unwrap();
        let (mut gf, mut gs) = (fast.new_output(), slow.new_output());
        let mut singular = 0;
        for k in 0..=40 {
            let s = C64::new(-0.5, 0.0) + C64::from_polar(10f64.powf(-(k as f64) * 0.4), 0.7);
            let rs = slow.eval_into(s, &mut gs);
            let rf = fast.eval_into(s, &mut gf);
            assert_eq!(rs.is_ok(), rf.is_ok(), "s = {s}");
            if rs.is_ok() {
                let e = rel_err(&gf, &gs);
                assert!(e < 1e-6, "s = {s}: {e:e}");
            } else {
                singular += 1;
            }
        }
        assert!(
            singular > 0,
            "the sweep reaches the Hessenberg kernel's singular zone"
        );
    }

    #[test]
    fn integrators_and_points_on_poles_behave_as_the_hessenberg_path() {
        // an integrator, a double integrator's worth of a zero pair, and an undamped
        // oscillator at ±2j among stable modes
        let poles = [
            c(0.0, 0.0),
            c(0.0, 2.0),
            c(-1.0, 0.0),
            c(-3.0, 1.0),
            c(-0.2, 7.0),
        ];
        let sys = rotated(&poles, 2, 3, TimeDomain::Continuous, 14);
        assert!(FreqResp::for_points(&sys, 1000).unwrap().is_modal());
        let (e, _) = compare(&sys, &grid(1e-6, 1e4, 150));
        assert!(e < 1e-10, "{e:e}");
        // on and very near the poles: both paths fail (Singular) at the same points (asserted
        // by `compare`), and where they answer they agree within the inherent sensitivity
        // `ε κ₂(sI − A) ‖C‖ ‖(sI − A)⁻¹B‖` of G there (the relative distance to the pole is
        // down to 1e-15, where no method has more than a digit or two)
        let near = [
            0.0,
            2.0,
            2.0 * (1.0 + 1e-15),
            2.0 * (1.0 + 1e-12),
            2.0 * (1.0 + 1e-9),
            1e-12,
        ];
        compare(&sys, &near);
        let mut fast = FreqResp::for_points(&sys, 1000).unwrap();
        let mut slow = FreqResp::new(&sys).unwrap();
        let (mut gf, mut gs) = (fast.new_output(), slow.new_output());
        for &w0 in &near {
            if slow.freq_into(w0, &mut gs).is_ok() {
                fast.freq_into(w0, &mut gf).unwrap();
                let s = c(0.0, w0);
                let diff = rel_err(&gf, &gs) * gs.norm_l2();
                let bound = 10.0 * super::test_systems::agreement_bound(&sys, s, &gs);
                assert!(diff <= bound, "w={w0}: {diff:e} > {bound:e}");
            }
        }
        let mut ws = FreqResp::for_points(&sys, 1000).unwrap();
        let mut g = ws.new_output();
        for w0 in [0.0, 2.0] {
            assert!(matches!(
                ws.freq_into(w0, &mut g),
                Err(LtiError::Singular { .. })
            ));
        }
        // and the sweep of Ss::freqresp fails the same way
        assert!(matches!(
            sys.freqresp(&[0.0; 400]),
            Err(LtiError::Singular { .. })
        ));
    }

    #[test]
    fn sampled_systems_agree_and_fail_at_z_equal_one() {
        let dt = 0.01;
        let dom = TimeDomain::Discrete(dt);
        // strongly non-normal random systems (κ_F may exceed KAPPA_MAX: then the Hessenberg
        // path is used throughout) ...
        for seed in 0..4 {
            let sys = random_stable(20, 2, 2, dom, 20 + seed);
            let (e, _) = compare(&sys, &grid(1e-2, std::f64::consts::PI / dt, 150));
            assert!(e < 1e-10, "seed {seed}: {e:e}");
        }
        // ... and normal ones with poles across the unit disk, which take the modal path
        let poles = [
            c(0.95, 0.1),
            c(0.5, 0.0),
            c(-0.7, 0.0),
            c(0.2, 0.6),
            c(0.999, 0.001),
            c(0.0, 0.0),
            c(-0.3, -0.5),
        ];
        let sys = rotated(&poles, 2, 3, dom, 22);
        assert!(FreqResp::for_points(&sys, 1000).unwrap().is_modal());
        let (e, answered) = compare(&sys, &grid(1e-2, std::f64::consts::PI / dt, 150));
        assert!(e < 1e-10, "{e:e}");
        assert!(answered >= 145, "{answered}");
        // a sampled integrator (pole at z = 1) among other modes: singular at ω = 0 only
        let poles = [c(1.0, 0.0), c(0.5, 0.0), c(0.9, 0.3), c(-0.4, 0.0)];
        let sys = rotated(&poles, 1, 1, dom, 21);
        let mut w = grid(1e-3, std::f64::consts::PI / dt, 100);
        w.push(0.0);
        let (e, _) = compare(&sys, &w);
        assert!(e < 1e-10, "{e:e}");
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

        /// The modal path equals the Hessenberg path to 1e-10 relative on random stable
        /// systems (non-normal: the generator's coupling gives κ_F up to ≈ 1e4), continuous
        /// and sampled, whenever it is chosen; a point it does not answer goes to the
        /// Hessenberg kernel, so the comparison covers every point.
        #[test]
        fn modal_path_equals_hessenberg_path(
            seed in any::<u64>(),
            n in 2usize..40,
            m in 1usize..4,
            p in 1usize..4,
            sampled in any::<bool>(),
        ) {
            let dom = if sampled { TimeDomain::Discrete(0.05) } else { TimeDomain::Continuous };
            let sys = random_stable(n, m, p, dom, seed);
            let w: Vec<f64> = (0..40).map(|k| 10f64.powf(-2.0 + 0.1 * k as f64)).collect();
            let (e, _) = compare(&sys, &w);
            prop_assert!(e < 1e-10, "n={} err={:e}", n, e);
        }
    }
}

#[cfg(test)]
mod modal_bench_like {
    use super::modal_tests_support::*;
    use super::test_systems::{dense_eval, hidden_2x2, rel_err, Rng};
    use super::*;

    /// The 200-state, 1000-frequency sweep of the benchmark is answered by the modal path
    /// (the break-even rule selects it), and its responses equal an independent dense complex
    /// LU solve of `(sI − A) X = B` — not only the Hessenberg path — at points across the grid,
    /// including every resonance peak `ω ≈ |Im λ|` of the lightest-damped modes.
    #[test]
    fn the_200_state_sweep_takes_the_modal_path_and_matches_a_dense_solve() {
        let sys = bench_like(200, 7);
        let mut ws = FreqResp::for_points(&sys, 1000).unwrap();
        assert!(
            ws.is_modal(),
            "1000 points at n = 200 must select the modal path"
        );
        let blocks = ws.modal_blocks().unwrap();
        assert_eq!(blocks.iter().sum::<usize>(), 200);
        let mut g = ws.new_output();
        let mut w: Vec<f64> = (0..12)
            .map(|k| 1e-2 * 10f64.powf(0.45 * k as f64))
            .collect();
        let mut poles = sys.poles().unwrap();
        poles.sort_by(|a, b| (a.re / a.norm()).abs().total_cmp(&(b.re / b.norm()).abs()));
        w.extend(poles.iter().filter(|p| p.im > 0.0).take(4).map(|p| p.im));
        let md_answers = |ws: &mut FreqResp, s: C64| {
            let mut tmp = Mat::<C64>::zeros(2, 2);
            ws.modal
                .as_deref_mut()
                .unwrap()
                .eval(s, sys.d().as_ref(), &mut tmp)
        };
        let mut answered = 0;
        for &wk in &w {
            ws.freq_into(wk, &mut g).unwrap();
            let want = dense_eval(&sys, C64::new(0.0, wk));
            let e = rel_err(&g, &want);
            assert!(e < 1e-9, "w = {wk}: {e:e}");
            if md_answers(&mut ws, C64::new(0.0, wk)) {
                answered += 1;
            }
        }
        assert!(answered >= w.len() - 1, "{answered} of {}", w.len());
    }

    /// Adversarial: a 200-state system with a nearly defective cluster (a 3×3 Jordan block at
    /// −0.7 perturbed by 1e-10, eigenvalues ≈ 5e-4 apart with eigenvector condition ≈ 1e7), a
    /// mode with ζ = 1e-5 and the benchmark's random modes, hidden by a random orthogonal
    /// similarity. The modal path must either merge the cluster into one block or give way to
    /// the Hessenberg path; either way every answer equals the dense solve, including at points
    /// right at the cluster and on the resonance.
    #[test]
    fn near_defective_cluster_in_a_200_state_system() {
        let mut rng = Rng::new(99);
        let n = 200;
        let base = bench_like(n, 3);
        let q0 = rng.orthogonal(n);
        // back to a quasi-triangular-like coordinate-free form: take A of the benchmark system,
        // overwrite a leading 5×5 corner (in the rotated frame) with the hard blocks
        let mut a = q0.transpose() * base.a() * &q0;
        for i in 0..5 {
            for j in 0..n {
                a[(i, j)] = 0.0;
                a[(j, i)] = 0.0;
            }
        }
        a[(0, 0)] = -0.7;
        a[(1, 1)] = -0.7;
        a[(2, 2)] = -0.7;
        a[(0, 1)] = 1.0;
        a[(1, 2)] = 1.0;
        a[(2, 0)] = 1e-10;
        let wr = 3.0;
        a[(3, 3)] = -1e-5 * wr;
        a[(4, 4)] = -1e-5 * wr;
        a[(3, 4)] = wr;
        a[(4, 3)] = -wr;
        let sys = hidden_2x2(&a, &mut rng);
        let mut ws = FreqResp::for_points(&sys, 1000).unwrap();
        eprintln!(
            "blocks > 1: {:?}, kappa {:?}",
            ws.modal_blocks()
                .map(|b| b.into_iter().filter(|&x| x > 1).collect::<Vec<_>>()),
            ws.modal_condition()
        );
        if let Some(blocks) = ws.modal_blocks() {
            assert!(blocks.iter().any(|&b| b >= 3), "cluster merged: {blocks:?}");
        }
        let mut g = ws.new_output();
        let pts = [
            C64::new(0.0, 0.01),
            C64::new(0.0, 0.7),
            C64::new(0.0, wr),
            C64::new(0.0, wr * (1.0 + 1e-6)),
            C64::new(-0.7, 0.01),
            C64::new(-0.69, 0.0),
            C64::new(0.0, 40.0),
        ];
        for s in pts {
            ws.eval_into(s, &mut g).unwrap();
            let want = dense_eval(&sys, s);
            let e = rel_err(&g, &want);
            assert!(e < 1e-7, "s = {s}: {e:e}");
        }
    }

    #[test]
    fn benchmark_like_systems_are_answered_by_the_modal_path() {
        for n in [10, 50, 200] {
            let sys = bench_like(n, n as u64);
            let (e, answered, total) = compare_counts(&sys, 400);
            eprintln!("n={n} err={e:e} answered={answered}/{total}");
            assert!(e < 1e-10);
        }
    }
}

#[cfg(test)]
mod modal_tests_support {
    use super::test_systems::{hidden_2x2, rel_err, Rng};
    use super::*;

    /// A system like `bench/compare_python.py`'s: `A = Q T Qᵀ`, `T` quasi-triangular with
    /// real parts −0.1…−10, imaginary parts 0.5…50 (60% pairs), strictly upper part of size
    /// 0.3/√n; Gaussian B, C (2 × 2).
    pub fn bench_like(n: usize, seed: u64) -> Ss {
        let mut rng = Rng::new(seed);
        let mut t = Mat::<f64>::zeros(n, n);
        let mut i = 0;
        while i < n {
            let sigma = -rng.log_range(0.1, 10.0);
            if i + 1 < n && rng.uniform() < 0.6 {
                let om = rng.log_range(0.5, 50.0);
                t[(i, i)] = sigma;
                t[(i + 1, i + 1)] = sigma;
                t[(i, i + 1)] = om;
                t[(i + 1, i)] = -om;
                i += 2;
            } else {
                t[(i, i)] = sigma;
                i += 1;
            }
        }
        for j in 0..n {
            for i in 0..j {
                if t[(i, j)] == 0.0 && !(i + 1 == j && t[(j, i)] != 0.0) {
                    t[(i, j)] = 0.3 / (n as f64).sqrt() * rng.normal();
                }
            }
        }
        hidden_2x2(&t, &mut rng)
    }

    /// Largest relative difference modal vs Hessenberg over `k` log-spaced frequencies
    /// 1e-2…1e3 rad/s, the number of points the modal path answered itself, and `k`.
    pub fn compare_counts(sys: &Ss, k: usize) -> (f64, usize, usize) {
        let mut fast = FreqResp::for_points(sys, usize::MAX / 64).unwrap();
        assert!(fast.is_modal());
        let mut slow = FreqResp::new(sys).unwrap();
        let (mut gf, mut gs) = (fast.new_output(), slow.new_output());
        let mut tmp = fast.new_output();
        let (mut worst, mut answered) = (0.0f64, 0);
        for i in 0..k {
            let w = 1e-2 * 1e5f64.powf(i as f64 / (k - 1) as f64);
            slow.freq_into(w, &mut gs).unwrap();
            fast.freq_into(w, &mut gf).unwrap();
            worst = worst.max(rel_err(&gf, &gs));
            let md = fast.modal.as_deref_mut().unwrap();
            if md.eval(C64::new(0.0, w), sys.d().as_ref(), &mut tmp) {
                answered += 1;
            }
        }
        (worst, answered, k)
    }
}
