//! Small dense complex helpers for the μ routines: Cholesky factors of Hermitian matrices,
//! triangular solves, congruences and extreme eigenvalues. Sizes here are those of μ problems
//! (tens), so plain loops are used; eigenvalues and singular values come from faer.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self_adjoint_evd, self_adjoint_evd_scratch, ComputeEigenvectors};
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

/// Largest eigenvalue of a Hermitian matrix (−∞ for an empty one).
pub(crate) fn lambda_max(a: MatRef<'_, C64>) -> f64 {
    if a.nrows() == 0 {
        return f64::NEG_INFINITY;
    }
    let h = hermitian_part(a);
    let n = h.nrows();
    let mut ev = Diag::<C64>::zeros(n);
    let mut buf = MemBuffer::new(self_adjoint_evd_scratch::<C64>(
        n,
        ComputeEigenvectors::No,
        Par::Seq,
        Default::default(),
    ));
    match self_adjoint_evd(
        h.as_ref(),
        ev.as_mut(),
        None,
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    ) {
        Ok(()) => (0..n).map(|k| ev[k].re).fold(f64::NEG_INFINITY, f64::max),
        Err(_) => f64::NAN,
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

/// The largest singular value of A and its right singular vector (computed sequentially), or
/// `None` for an empty matrix or an SVD that did not converge.
pub(crate) fn top_right_singular_vector(a: MatRef<'_, C64>) -> Option<(f64, Vec<C64>)> {
    let (m, n) = (a.nrows(), a.ncols());
    let k = m.min(n);
    if k == 0 {
        return None;
    }
    let mut sv = Diag::<C64>::zeros(k);
    let mut v = Mat::<C64>::zeros(n, k);
    let mut buf = MemBuffer::new(svd_scratch::<C64>(
        m,
        n,
        ComputeSvdVectors::No,
        ComputeSvdVectors::Thin,
        Par::Seq,
        Default::default(),
    ));
    svd(
        a,
        sv.as_mut(),
        None,
        Some(v.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .ok()?;
    let top = (0..k).max_by(|&i, &j| sv[i].re.total_cmp(&sv[j].re))?;
    Some((sv[top].re, (0..n).map(|i| v[(i, top)]).collect()))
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
}
