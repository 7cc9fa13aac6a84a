//! Small dense complex helpers for the μ routines: Cholesky factors of Hermitian matrices,
//! triangular solves, congruences and extreme eigenvalues. Sizes here are those of μ problems
//! (tens), so plain loops are used; eigenvalues and singular values come from faer.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{svd, svd_scratch, ComputeSvdVectors};
use faer::{Mat, MatRef, Par};
use num_complex::Complex64 as C64;

/// Lower Cholesky factor L (A = L Lᴴ) of a Hermitian matrix, or `None` when A is not
/// (numerically) positive definite. Only the lower triangle of A is read.
pub(crate) fn chol(a: MatRef<'_, C64>) -> Option<Mat<C64>> {
    let n = a.nrows();
    let mut l = Mat::<C64>::zeros(n, n);
    for j in 0..n {
        let mut d = a[(j, j)].re;
        for k in 0..j {
            d -= l[(j, k)].norm_sqr();
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return None;
        }
        let djj = d.sqrt();
        l[(j, j)] = C64::new(djj, 0.0);
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)].conj();
            }
            l[(i, j)] = s / djj;
        }
    }
    Some(l)
}

/// log det A = 2 Σ log L_jj from a Cholesky factor.
pub(crate) fn logdet(l: &Mat<C64>) -> f64 {
    (0..l.nrows()).map(|j| 2.0 * l[(j, j)].re.ln()).sum()
}

/// X = L⁻¹ B for lower-triangular L.
pub(crate) fn solve_lower(l: &Mat<C64>, b: MatRef<'_, C64>) -> Mat<C64> {
    let n = l.nrows();
    let mut x = b.to_owned();
    for c in 0..x.ncols() {
        for i in 0..n {
            let mut s = x[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * x[(k, c)];
            }
            x[(i, c)] = s / l[(i, i)];
        }
    }
    x
}

/// The congruence L⁻¹ A L⁻ᴴ of a Hermitian A (result made exactly Hermitian).
pub(crate) fn congruence(l: &Mat<C64>, a: MatRef<'_, C64>) -> Mat<C64> {
    let y = solve_lower(l, a);
    let w = solve_lower(l, adj(&y).as_ref());
    hermitian_part(adj(&w).as_ref())
}

/// Aᴴ as an owned matrix.
pub(crate) fn adj(a: &Mat<C64>) -> Mat<C64> {
    Mat::from_fn(a.ncols(), a.nrows(), |i, j| a[(j, i)].conj())
}

/// c A for a complex scalar c.
pub(crate) fn scaled(a: &Mat<C64>, c: C64) -> Mat<C64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * c)
}

/// (A + Aᴴ)/2.
pub(crate) fn hermitian_part(a: MatRef<'_, C64>) -> Mat<C64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| {
        (a[(i, j)] + a[(j, i)].conj()) * 0.5
    })
}

/// Largest eigenvalue of a Hermitian matrix (−∞ for an empty one, NaN if the eigenvalue
/// iteration fails), by [`HermEig`] on its Hermitian part (A + Aᴴ)/2.
pub(crate) fn lambda_max(a: MatRef<'_, C64>) -> f64 {
    if a.nrows() == 0 {
        return f64::NEG_INFINITY;
    }
    let h = hermitian_part(a);
    let mut eig = HermEig::new(h.nrows());
    if eig.eigenvalues(h.as_ref()) {
        eig.values[0]
    } else {
        f64::NAN
    }
}

/// The singular values of A (in no particular order), computed sequentially (at the sizes of
/// μ problems faer's threads only cost), or `None` if the SVD did not converge.
fn singular_values(a: MatRef<'_, C64>) -> Option<Vec<f64>> {
    let k = a.nrows().min(a.ncols());
    let mut sv = Diag::<C64>::zeros(k);
    let mut buf = MemBuffer::new(svd_scratch::<C64>(
        a.nrows(),
        a.ncols(),
        ComputeSvdVectors::No,
        ComputeSvdVectors::No,
        Par::Seq,
        Default::default(),
    ));
    svd(
        a,
        sv.as_mut(),
        None,
        None,
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .ok()?;
    Some((0..k).map(|i| sv[i].re).collect())
}

/// The largest singular value of A and its right singular vector, from the largest
/// eigenpair of AᴴA by [`HermEig`] (σ̄ = √λ_max; the squaring costs no accuracy in the
/// largest singular value), or `None` for an empty matrix or a failed eigenvalue iteration.
pub(crate) fn top_right_singular_vector(a: MatRef<'_, C64>) -> Option<(f64, Vec<C64>)> {
    let (m, n) = (a.nrows(), a.ncols());
    if m == 0 || n == 0 {
        return None;
    }
    let g = a.adjoint() * a;
    let mut eig = HermEig::new(n);
    if !eig.eigenvalues(g.as_ref()) {
        return None;
    }
    let mut v = vec![Vec::new()];
    eig.top_vectors(1, &mut v);
    Some((eig.values[0].max(0.0).sqrt(), v.pop()?))
}

/// Largest singular value (0 for an empty matrix).
pub(crate) fn sigma_max(a: MatRef<'_, C64>) -> f64 {
    if a.nrows() == 0 || a.ncols() == 0 {
        return 0.0;
    }
    singular_values(a)
        .and_then(|s| s.into_iter().reduce(f64::max))
        .unwrap_or(f64::NAN)
}

/// Smallest singular value of a square matrix.
pub(crate) fn sigma_min(a: MatRef<'_, C64>) -> f64 {
    singular_values(a)
        .and_then(|s| s.into_iter().reduce(f64::min))
        .unwrap_or(f64::NAN)
}

/// Frobenius norm.
pub(crate) fn fro(a: MatRef<'_, C64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)].norm_sqr();
        }
    }
    s.sqrt()
}

/// Re tr(A B) for Hermitian A, B: Σ_ij A_ij conj(B_ij).
pub(crate) fn re_tr_prod(a: &Mat<C64>, b: &Mat<C64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let (x, y) = (a[(i, j)], b[(i, j)]);
            s += x.re * y.re + x.im * y.im;
        }
    }
    s
}

/// Re tr(A).
pub(crate) fn re_trace(a: &Mat<C64>) -> f64 {
    (0..a.nrows()).map(|i| a[(i, i)].re).sum()
}

/// A small dense Hermitian eigensolver for the μ routines' repeated 10 × 10-sized problems,
/// with a workspace allocated once: all eigenvalues, and eigenvectors only for the largest few
/// (what the σ̄ evaluations of the fast upper bound need).
///
/// Method (Golub & Van Loan 2013, Matrix Computations, 4th ed.): Householder reduction of the
/// Hermitian A to tridiagonal form T = Qᴴ A Q (Sec. 8.3.1), a diagonal unitary phase scaling
/// that makes T real symmetric, the root-free implicit QL algorithm with the Wilkinson shift
/// ([`tridiagonal_eigenvalues`]; cf. Algorithms 8.3.2–8.3.3) for the eigenvalues, and inverse iteration on the real tridiagonal
/// (Sec. 8.2.2, with re-orthogonalisation within clusters as in LAPACK's `dstein`) for the
/// requested eigenvectors, carried back through the phases and the reflectors. All steps are
/// backward stable, so the eigenvalues carry an error of a modest multiple of n ε ‖A‖, as those of
/// a full dense solver.
pub(crate) struct HermEig {
    n: usize,
    /// Working copy of A's lower triangle (column-major n × n), overwritten by the reduction.
    a: Vec<C64>,
    /// The Householder vectors u_k (column k, entries k+1..n) and their β_k = 2/uᴴu
    /// (0: no reflection).
    u: Vec<C64>,
    beta: Vec<f64>,
    /// The phases δ_k of T' = Dᴴ T D, and T' itself (diagonal, off-diagonal).
    phase: Vec<C64>,
    diag: Vec<f64>,
    off: Vec<f64>,
    /// Work arrays of the reduction, the QR iteration and the inverse iteration.
    p: Vec<C64>,
    sub: Vec<C64>,
    wd: Vec<f64>,
    we: Vec<f64>,
    y: Vec<f64>,
    lu: Vec<[f64; 5]>,
    /// The eigenvalues, in decreasing order.
    pub(crate) values: Vec<f64>,
}

impl HermEig {
    /// A solver for n × n matrices.
    pub(crate) fn new(n: usize) -> HermEig {
        HermEig {
            n,
            a: vec![C64::new(0.0, 0.0); n * n],
            u: vec![C64::new(0.0, 0.0); n * n],
            beta: vec![0.0; n],
            phase: vec![C64::new(1.0, 0.0); n],
            diag: vec![0.0; n],
            off: vec![0.0; n],
            p: vec![C64::new(0.0, 0.0); n],
            sub: vec![C64::new(0.0, 0.0); n],
            wd: vec![0.0; n],
            we: vec![0.0; n],
            y: vec![0.0; n * n],
            lu: vec![[0.0; 5]; n],
            values: vec![0.0; n],
        }
    }

    /// The eigenvalues of the Hermitian `a` (n × n; its lower triangle and diagonal are read)
    /// into [`HermEig::values`], decreasing. `false` if an entry is not finite or the QR
    /// iteration did not converge.
    pub(crate) fn eigenvalues(&mut self, a: MatRef<'_, C64>) -> bool {
        let n = self.n;
        debug_assert!(a.nrows() == n && a.ncols() == n);
        if n == 0 {
            return true;
        }
        for j in 0..n {
            for i in j..n {
                let v = if i == j {
                    C64::new(a[(i, i)].re, 0.0)
                } else {
                    a[(i, j)]
                };
                if !(v.re.is_finite() && v.im.is_finite()) {
                    return false;
                }
                self.a[i + j * n] = v;
            }
        }
        self.tridiagonalise();
        self.wd.copy_from_slice(&self.diag);
        for (w, o) in self.we.iter_mut().zip(&self.off) {
            *w = o * o;
        }
        if !tridiagonal_eigenvalues(&mut self.wd, &mut self.we) {
            return false;
        }
        self.values.copy_from_slice(&self.wd);
        self.values.sort_by(|x, y| y.total_cmp(x));
        true
    }

    /// Householder reduction of `self.a` to tridiagonal form, then the phases: fills `u`,
    /// `beta`, `phase`, `diag`, `off`.
    fn tridiagonalise(&mut self) {
        let n = self.n;
        let a = &mut self.a;
        let sub = &mut self.sub;
        for k in 0..n.saturating_sub(1) {
            let m = n - k - 1;
            let col = (k + 1) + k * n;
            let alpha = a[col];
            let tail: f64 = (1..m).map(|i| a[col + i].norm_sqr()).sum();
            self.beta[k] = 0.0;
            if tail == 0.0 {
                sub[k] = alpha;
                continue;
            }
            let xn = (alpha.norm_sqr() + tail).sqrt();
            let an = alpha.norm_sqr().sqrt();
            let ph = if an > 0.0 {
                alpha / an
            } else {
                C64::new(1.0, 0.0)
            };
            let gamma = -ph * xn;
            // u = x − γ e₁, β = 2/uᴴu with uᴴu = 2‖x‖(‖x‖ + |α|)
            let uk = &mut self.u[k * n..(k + 1) * n];
            uk[k + 1] = alpha - gamma;
            for i in 1..m {
                uk[k + 1 + i] = a[col + i];
            }
            let beta = 1.0 / (xn * (xn + an));
            self.beta[k] = beta;
            sub[k] = gamma;
            // trailing block B (rows/cols k+1..n, its lower triangle only):
            // B ← B − u wᴴ − w uᴴ with p = β B u, w = p − (β/2)(uᴴp) u
            let us = &uk[k + 1..n];
            let pv = &mut self.p[..m];
            pv.iter_mut().for_each(|x| *x = C64::new(0.0, 0.0));
            for j in 0..m {
                let cj = (k + 1 + j) * n + k + 1;
                let colj = &a[cj + j..cj + m];
                let uj = us[j];
                let mut acc = uj * colj[0].re;
                for ((b, &ui), pi) in colj[1..].iter().zip(&us[j + 1..]).zip(&mut pv[j + 1..]) {
                    *pi += b * uj;
                    acc += b.conj() * ui;
                }
                pv[j] += acc;
            }
            let mut upc = C64::new(0.0, 0.0);
            for (pi, ui) in pv.iter_mut().zip(us) {
                *pi *= beta;
                upc += ui.conj() * *pi;
            }
            let kk = 0.5 * beta * upc.re;
            for (pi, ui) in pv.iter_mut().zip(us) {
                *pi -= ui * kk;
            }
            for j in 0..m {
                let (uj, wj) = (us[j].conj(), pv[j].conj());
                let cj = (k + 1 + j) * n + k + 1;
                let colj = &mut a[cj + j..cj + m];
                for ((b, ui), wi) in colj.iter_mut().zip(&us[j..]).zip(&pv[j..]) {
                    *b -= ui * wj + wi * uj;
                }
            }
        }
        for k in 0..n {
            self.diag[k] = a[k + k * n].re;
        }
        // phases: δ₀ = 1, δ_{k+1} = δ_k γ_k/|γ_k| makes (Dᴴ T D)_{k+1,k} = |γ_k|
        self.phase[0] = C64::new(1.0, 0.0);
        for (k, &g) in sub.iter().enumerate().take(n.saturating_sub(1)) {
            let r = g.norm_sqr().sqrt();
            self.off[k] = r;
            self.phase[k + 1] = if r > 0.0 {
                self.phase[k] * (g / r)
            } else {
                self.phase[k]
            };
        }
        if n > 0 {
            self.off[n - 1] = 0.0;
        }
    }

    /// Unit eigenvectors of the `k` largest eigenvalues (after [`HermEig::eigenvalues`]), into
    /// `out[j]` (length n each; j = 0 the largest), by inverse iteration on the real
    /// tridiagonal T' with re-orthogonalisation against the vectors of eigenvalues closer than
    /// 1e-3 ‖T‖ (as LAPACK's `dstein`), carried back as Q D y.
    pub(crate) fn top_vectors(&mut self, k: usize, out: &mut [Vec<C64>]) {
        let n = self.n;
        let k = k.min(n);
        let tnorm = (0..n)
            .map(|i| {
                self.diag[i].abs()
                    + self.off[i].abs()
                    + if i > 0 { self.off[i - 1].abs() } else { 0.0 }
            })
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let cluster = 1e-3 * tnorm;
        let mut seed: u64 = 0x243f_6a88_85a3_08d3;
        let mut prev_shift = f64::INFINITY;
        let mut first_in_cluster = 0;
        for j in 0..k {
            // separate (numerically) equal eigenvalues so that the solves differ
            let mut lam = self.values[j];
            if j > 0 && prev_shift - lam < 10.0 * f64::EPSILON * tnorm {
                lam = prev_shift - 10.0 * f64::EPSILON * tnorm;
            }
            if j == 0 || self.values[j - 1] - self.values[j] > cluster {
                first_in_cluster = j;
            }
            prev_shift = lam;
            let (done, rest) = self.y.split_at_mut(j * n);
            let y = &mut rest[..n];
            for v in y.iter_mut() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *v = ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
            }
            factor_shifted(&self.diag, &self.off, lam, tnorm, &mut self.lu);
            for _ in 0..2 {
                solve_shifted(&self.lu, y);
                for c in first_in_cluster..j {
                    let yc = &done[c * n..(c + 1) * n];
                    let d: f64 = y.iter().zip(yc).map(|(a, b)| a * b).sum();
                    y.iter_mut().zip(yc).for_each(|(a, b)| *a -= d * b);
                }
                let nrm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
                if !(nrm > 0.0 && nrm.is_finite()) {
                    y.iter_mut().for_each(|v| *v = 0.0);
                    y[j % n] = 1.0;
                    continue;
                }
                y.iter_mut().for_each(|v| *v /= nrm);
            }
            // back: v = Q D y, Q = P₀ P₁ ⋯ P_{n−2}
            let v = &mut out[j];
            v.clear();
            v.extend((0..n).map(|i| self.phase[i] * y[i]));
            for r in (0..n.saturating_sub(1)).rev() {
                let beta = self.beta[r];
                if beta == 0.0 {
                    continue;
                }
                let ur = &self.u[r * n..(r + 1) * n];
                let mut dot = C64::new(0.0, 0.0);
                for i in r + 1..n {
                    dot += ur[i].conj() * v[i];
                }
                dot *= beta;
                for i in r + 1..n {
                    v[i] -= ur[i] * dot;
                }
            }
        }
    }
}

/// LU factors with partial pivoting of the tridiagonal T − λI (diagonal `d`, off-diagonal
/// `e`), as LAPACK's `dgttrf` stores them, per row i: [U_ii, U_i,i+1, U_i,i+2, L_i+1,i,
/// 1 if rows i and i+1 were interchanged else 0]. A pivot below ε‖T‖ is replaced by ±ε‖T‖
/// (the shift is an eigenvalue, so T − λI is singular to rounding: that is what makes inverse
/// iteration converge in a step or two).
fn factor_shifted(d: &[f64], e: &[f64], lam: f64, tnorm: f64, lu: &mut [[f64; 5]]) {
    let n = d.len();
    let tiny = f64::EPSILON * tnorm;
    let guard = |p: f64| {
        if p.abs() < tiny {
            if p < 0.0 {
                -tiny
            } else {
                tiny
            }
        } else {
            p
        }
    };
    for i in 0..n {
        lu[i] = [
            d[i] - lam,
            if i + 1 < n { e[i] } else { 0.0 },
            0.0,
            0.0,
            0.0,
        ];
    }
    for i in 0..n.saturating_sub(1) {
        let sub = e[i];
        if lu[i][0].abs() >= sub.abs() {
            let p = guard(lu[i][0]);
            lu[i][0] = p;
            let f = sub / p;
            lu[i][3] = f;
            lu[i + 1][0] -= f * lu[i][1];
        } else {
            let f = lu[i][0] / sub;
            lu[i][0] = sub;
            lu[i][3] = f;
            let t = lu[i][1];
            lu[i][1] = lu[i + 1][0];
            lu[i + 1][0] = t - f * lu[i + 1][0];
            if i + 2 < n {
                lu[i][2] = lu[i + 1][1];
                lu[i + 1][1] *= -f;
            }
            lu[i][4] = 1.0;
        }
    }
    if n > 0 {
        lu[n - 1][0] = guard(lu[n - 1][0]);
    }
}

/// Solve (T − λI) y = b in place from [`factor_shifted`]'s factors (LAPACK's `dgttrs`).
fn solve_shifted(lu: &[[f64; 5]], y: &mut [f64]) {
    let n = y.len();
    for i in 0..n.saturating_sub(1) {
        if lu[i][4] == 0.0 {
            y[i + 1] -= lu[i][3] * y[i];
        } else {
            let t = y[i];
            y[i] = y[i + 1];
            y[i + 1] = t - lu[i][3] * y[i];
        }
    }
    for i in (0..n).rev() {
        let mut v = y[i];
        if i + 1 < n {
            v -= lu[i][1] * y[i + 1];
        }
        if i + 2 < n {
            v -= lu[i][2] * y[i + 2];
        }
        y[i] = v / lu[i][0];
    }
}

/// The eigenvalues of the real symmetric tridiagonal matrix with diagonal `d` and squared
/// off-diagonal `e2` (e2[k] = e_k², e_k coupling k and k+1; e2[n−1] unused), into `d`
/// (unordered), by the root-free implicit QL iteration of Pal, Walker and Kahan (as in
/// LAPACK's `dsterf`; Parlett 1998, The Symmetric Eigenvalue Problem, Sec. 8.15): the QL
/// sweep with the Wilkinson shift of the leading 2 × 2, written in the squares c², s², e_k²
/// so that a step takes one division per row and no square root. A block deflates where
/// e_k² ≤ ε²(|d_k| + |d_{k+1}|)²; a 2 × 2 block is solved directly. `false` if it does not
/// converge in 30 n steps. `e2` is destroyed.
pub(crate) fn tridiagonal_eigenvalues(d: &mut [f64], e2: &mut [f64]) -> bool {
    let n = d.len();
    let eps2 = f64::EPSILON * f64::EPSILON;
    let small = |d: &[f64], e2: &[f64], k: usize| {
        let s = d[k].abs() + d[k + 1].abs();
        e2[k] <= eps2 * s * s
    };
    let mut l = 0;
    let mut steps = 0;
    while l < n {
        let mut m = l;
        while m + 1 < n && !small(d, e2, m) {
            m += 1;
        }
        if m + 1 < n {
            e2[m] = 0.0;
        }
        if m == l {
            l += 1;
            continue;
        }
        if m == l + 1 {
            let (r1, r2) = eig2(d[l], e2[l].sqrt(), d[l + 1]);
            d[l] = r1;
            d[l + 1] = r2;
            e2[l] = 0.0;
            l += 2;
            continue;
        }
        steps += 1;
        if steps > 30 * n {
            return false;
        }
        // the shift: the eigenvalue of the leading 2 × 2 nearer d[l]
        let rte = e2[l].sqrt();
        let g = (d[l + 1] - d[l]) / (2.0 * rte);
        let r = hyp(g, 1.0);
        let sigma = d[l] - rte / (g + r.copysign(g));
        // the QL sweep from the bottom of the block up, in squared quantities
        let (mut c, mut s) = (1.0f64, 0.0f64);
        let mut gamma = d[m] - sigma;
        let mut p = gamma * gamma;
        for i in (l..m).rev() {
            let bb = e2[i];
            let r = p + bb;
            if i + 1 != m {
                e2[i + 1] = s * r;
            }
            let oldc = c;
            c = p / r;
            s = bb / r;
            let oldgam = gamma;
            let alpha = d[i];
            gamma = c * (alpha - sigma) - s * oldgam;
            d[i + 1] = oldgam + (alpha - gamma);
            p = if c != 0.0 {
                gamma * gamma / c
            } else {
                oldc * bb
            };
        }
        e2[l] = s * p;
        d[l] = sigma + gamma;
    }
    true
}

/// The eigenvalues of the symmetric 2 × 2 [[a, b], [b, c]], the larger first (the smaller
/// from the determinant when the sum dominates, to avoid cancellation).
fn eig2(a: f64, b: f64, c: f64) -> (f64, f64) {
    let sm = a + c;
    let rt = hyp(a - c, 2.0 * b);
    if sm > 0.0 {
        let r1 = 0.5 * (sm + rt);
        (r1, (a / r1) * c - (b / r1) * b)
    } else if sm < 0.0 {
        let r2 = 0.5 * (sm - rt);
        ((a / r2) * c - (b / r2) * b, r2)
    } else {
        (0.5 * rt, -0.5 * rt)
    }
}

/// √(x² + z²) without overflow or underflow (the plain formula when it is safe).
fn hyp(x: f64, z: f64) -> f64 {
    let r2 = x * x + z * z;
    if r2.is_normal() && r2 < 1e300 {
        r2.sqrt()
    } else {
        x.hypot(z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_congruence_is_identity_on_itself() {
        let a = Mat::from_fn(3, 3, |i, j| {
            if i == j {
                C64::new(4.0 + i as f64, 0.0)
            } else if i < j {
                C64::new(0.5, 0.3 * (i + j) as f64)
            } else {
                C64::new(0.5, -0.3 * (i + j) as f64)
            }
        });
        let l = chol(a.as_ref()).unwrap();
        let w = congruence(&l, a.as_ref());
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((w[(i, j)] - C64::new(want, 0.0)).norm() < 1e-13);
            }
        }
        let neg = Mat::from_fn(2, 2, |i, j| C64::new(if i == j { -1.0 } else { 0.0 }, 0.0));
        assert!(chol(neg.as_ref()).is_none());
    }

    fn rand_herm(n: usize, seed: u64) -> Mat<C64> {
        let mut x = seed
            .wrapping_mul(2862933555777941757)
            .wrapping_add(3037000493);
        let mut next = move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let b = Mat::from_fn(n, n, |_, _| C64::new(next(), next()));
        hermitian_part(b.as_ref())
    }

    /// Check [`HermEig`] against faer's dense Hermitian eigensolver (eigenvalues) and by the
    /// residuals ‖Av − λv‖ and the orthonormality of the returned vectors.
    fn check_eig(a: &Mat<C64>, k: usize, what: &str) {
        let n = a.nrows();
        let mut eig = HermEig::new(n);
        assert!(eig.eigenvalues(a.as_ref()), "{what}");
        let mut want: Vec<f64> = a.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        want.sort_by(|x, y| y.total_cmp(x));
        let scale = fro(a.as_ref()).max(1e-300);
        for (g, w) in eig.values.iter().zip(&want) {
            assert!((g - w).abs() <= 1e-13 * scale, "{what}: {g} vs {w}");
        }
        let mut vecs = vec![Vec::new(); k];
        eig.top_vectors(k, &mut vecs);
        for j in 0..k {
            let v = &vecs[j];
            let res: f64 = (0..n)
                .map(|i| {
                    ((0..n).map(|c| a[(i, c)] * v[c]).sum::<C64>() - v[i] * eig.values[j])
                        .norm_sqr()
                })
                .sum::<f64>()
                .sqrt();
            assert!(res <= 1e-12 * scale, "{what}: residual {res} of vector {j}");
            for (l, w) in vecs.iter().enumerate().take(j + 1) {
                let d: C64 = (0..n).map(|i| w[i].conj() * v[i]).sum();
                let want = if l == j { 1.0 } else { 0.0 };
                assert!(
                    (d - C64::new(want, 0.0)).norm() < 1e-10,
                    "{what}: <v{l}, v{j}> = {d}"
                );
            }
        }
    }

    #[test]
    fn hermitian_eigensolver_matches_faer_with_small_residuals() {
        for (n, seed) in [(1, 1), (2, 2), (3, 3), (5, 4), (10, 5), (10, 6), (17, 7)] {
            let a = rand_herm(n, seed);
            check_eig(&a, n.min(4), &format!("random {n}"));
            // AᴴA-like positive semidefinite, as in the σ̄ evaluations
            let p = &a * &a;
            check_eig(
                &hermitian_part(p.as_ref()),
                n.min(3),
                &format!("squared {n}"),
            );
        }
        // a multiple top eigenvalue and a tight cluster: U diag(3, 3, 3 − 1e-9, 1, −2, 0) Uᴴ
        let u = rand_herm(6, 11);
        let (q, _) = {
            let qr = u.qr();
            (qr.compute_Q(), ())
        };
        let lam = [3.0, 3.0, 3.0 - 1e-9, 1.0, -2.0, 0.0];
        let a = Mat::from_fn(6, 6, |i, j| {
            (0..6)
                .map(|k| q[(i, k)] * lam[k] * q[(j, k)].conj())
                .sum::<C64>()
        });
        check_eig(&hermitian_part(a.as_ref()), 4, "clustered");
        // already diagonal (no reflections), and zero
        let d = Mat::from_fn(4, 4, |i, j| {
            C64::new(
                if i == j {
                    [1.0, -4.0, 4.0, 0.5][i]
                } else {
                    0.0
                },
                0.0,
            )
        });
        check_eig(&d, 2, "diagonal");
        check_eig(&Mat::<C64>::zeros(3, 3), 3, "zero");
        assert_eq!(lambda_max(d.as_ref()), 4.0);
    }
}
