//! The standing assumptions of H∞ output-feedback synthesis (Glover & Doyle, "State-space
//! formulae for all stabilizing controllers that satisfy an H∞-norm bound and relations to risk
//! sensitivity", *Systems & Control Letters* 11, 1988; Zhou, Doyle & Glover 1996, §17.1):
//!
//! * (A1) `(A, B2)` stabilisable and `(C2, A)` detectable — PBH tests
//!   `rank [A − λI, B2] = n`, `rank [A − λI; C2] = n` at every eigenvalue `λ` of `A` with
//!   `Re λ ≥ 0` (within the axis tolerance);
//! * (A2) `D12` full column rank, `D21` full row rank — checked by the scaling
//!   ([`crate::loopshift`]);
//! * (A3) `[A − jωI, B2; C1, D12]` full column rank for all ω, (A4) `[A − jωI, B1; C2, D21]`
//!   full row rank for all ω — no invariant zero of the systems `(A, B2, C1, D12)` and
//!   `(A, B1, C2, D21)` on the imaginary axis (zeros by [`teleop_lti::Ss::zeros`], the
//!   Emami-Naeini–Van Dooren reduction of SLICOT `AB08ND`; with (A2) the normal rank is full, so
//!   the invariant zeros are exactly the points where the rank drops).
//!
//! A zero counts as on the axis when `|Re z| ≤ axis_tol · max(1, |z|)`.
//!
//! **Imaginary-axis poles.** A plant mode on the imaginary axis (an integrator such as the
//! PHANTOM model `1/(2.02e-5 s² + 6.46e-5 s)` of seed 003, docs/seed-notes.md) is harmless when `w`
//! drives it and `z` sees it; when it is not driven by `w` (typical of mixed-sensitivity set-ups
//! where `w` enters at the measurement) it is a zero of `[A − jωI, B1; C2, D21]` and (A4) fails.
//! The shift (`AxisPoles::Shift`) moves exactly those eigenvalues of `A` left by ε, keeping every
//! eigenvector: with the ordered complex Schur form `A = U T Uᴴ`, `T = [T₁₁ T₁₂; 0 T₂₂]`, `T₁₁`
//! holding the axis eigenvalues, and `R` solving the triangular Sylvester equation
//! `T₁₁ R − R T₂₂ = −T₁₂` (so that `[I R; 0 I]` block-diagonalises `T`), the spectral projector
//! on the axis modes is `Π = U [I −R; 0 0] Uᴴ` (`Π A = A Π`, `Π² = Π`, real for a real `A`) and
//!
//! ```text
//!   A_ε = A − ε Π
//! ```
//!
//! has the eigenvalues `λ − ε` for the axis modes and the others unchanged, with the same
//! eigenvectors. Unlike an orthogonal projector, `Π` respects the block structure of an
//! interconnection (a weight's states do not start to drive the plant's): in modal
//! coordinates only the axis modes change, and the integrator `1/s` becomes `1/(s + ε)`.
//! The controller is then checked on the unshifted plant ([`mod@crate::hinfsyn`]).

use crate::error::{Result, RobustError};
use crate::plant::GenPlant;
use faer::Mat;
use num_complex::Complex64 as C64;
use teleop_lti::linalg;
use teleop_lti::{Ss, TimeDomain};

/// Whether `z` lies on the imaginary axis within the relative tolerance.
pub(crate) fn on_axis(z: C64, axis_tol: f64) -> bool {
    z.re.abs() <= axis_tol * z.norm().max(1.0)
}

/// Smallest singular value of a complex matrix relative to a scale.
fn sigma_min(m: &Mat<C64>) -> Result<f64> {
    let s = m
        .singular_values()
        .map_err(|e| RobustError::Invalid(format!("SVD did not converge: {e:?}")))?;
    Ok(s.last().copied().unwrap_or(0.0))
}

/// (A1): PBH tests at the eigenvalues of `a` with `Re λ ≥ −axis_tol·max(1, |λ|)`.
pub(crate) fn check_a1(
    a: &Mat<f64>,
    b2: &Mat<f64>,
    c2: &Mat<f64>,
    axis_tol: f64,
    rank_tol: f64,
) -> Result<()> {
    let n = a.nrows();
    if n == 0 {
        return Ok(());
    }
    let poles = linalg::eigenvalues(a.as_ref())?;
    let scale_b = (a.norm_l2().powi(2) + b2.norm_l2().powi(2)).sqrt().max(1.0);
    let scale_c = (a.norm_l2().powi(2) + c2.norm_l2().powi(2)).sqrt().max(1.0);
    for &l in poles
        .iter()
        .filter(|l| l.re >= -axis_tol * l.norm().max(1.0))
    {
        let ctrl = Mat::from_fn(n, n + b2.ncols(), |i, j| {
            if j < n {
                C64::new(a[(i, j)], 0.0) - if i == j { l } else { C64::new(0.0, 0.0) }
            } else {
                C64::new(b2[(i, j - n)], 0.0)
            }
        });
        if sigma_min(&ctrl)? <= rank_tol * scale_b {
            return Err(RobustError::NotStabilisable { re: l.re, im: l.im });
        }
        let obs = Mat::from_fn(n + c2.nrows(), n, |i, j| {
            if i < n {
                C64::new(a[(i, j)], 0.0) - if i == j { l } else { C64::new(0.0, 0.0) }
            } else {
                C64::new(c2[(i - n, j)], 0.0)
            }
        });
        if sigma_min(&obs)? <= rank_tol * scale_c {
            return Err(RobustError::NotDetectable { re: l.re, im: l.im });
        }
    }
    Ok(())
}

/// (A3) and (A4): invariant zeros of `(A, B2, C1, D12)` and `(A, B1, C2, D21)` on the axis.
pub(crate) fn check_a3_a4(plant: &GenPlant, a: &Mat<f64>, axis_tol: f64) -> Result<()> {
    let poles = linalg::eigenvalues(a.as_ref())?;
    let pencils = [
        (
            "[A - jwI, B2; C1, D12] (P12: from u to z)",
            plant.b2(),
            plant.c1(),
            plant.d12(),
        ),
        (
            "[A - jwI, B1; C2, D21] (P21: from w to y)",
            plant.b1(),
            plant.c2(),
            plant.d21(),
        ),
    ];
    for (name, b, c, d) in pencils {
        let sys = Ss::new(a.clone(), b, c, d, TimeDomain::Continuous)?;
        let zeros = sys.zeros()?;
        if let Some(z) = zeros.iter().find(|&&z| on_axis(z, axis_tol)) {
            let jw = C64::new(0.0, z.im);
            let plant_pole = poles
                .iter()
                .any(|&p| (p - jw).norm() <= 1e3 * axis_tol * p.norm().max(1.0));
            return Err(RobustError::ImaginaryAxisZero {
                pencil: name.into(),
                omega: z.im.abs(),
                plant_pole,
            });
        }
    }
    Ok(())
}

/// `A_ε = A − ε Re(U₁ U₁ᴴ)` (module documentation); returns it with the axis eigenvalues that
/// were moved (empty when there are none, and then `A_ε = A`).
pub(crate) fn shift_axis_poles(
    a: &Mat<f64>,
    epsilon: f64,
    axis_tol: f64,
) -> Result<(Mat<f64>, Vec<C64>)> {
    let n = a.nrows();
    if n == 0 {
        return Ok((a.clone(), vec![]));
    }
    let (mut t, mut u) = linalg::schur_complex_of_real(a.as_ref())?;
    let k = linalg::reorder_schur_complex(&mut t, &mut u, |l| on_axis(l, axis_tol));
    if k == 0 {
        return Ok((a.clone(), vec![]));
    }
    let moved: Vec<C64> = (0..k).map(|i| t[(i, i)]).collect();
    // T₁₁ R − R T₂₂ = −T₁₂ by substitution (T₁₁, T₂₂ upper triangular, disjoint spectra)
    let m = n - k;
    let mut r = Mat::<C64>::zeros(k, m);
    for j in 0..m {
        let tjj = t[(k + j, k + j)];
        let mut rhs: Vec<C64> = (0..k)
            .map(|p| {
                let mut v = -t[(p, k + j)];
                for i in 0..j {
                    v += r[(p, i)] * t[(k + i, k + j)];
                }
                v
            })
            .collect();
        for p in (0..k).rev() {
            let mut v = rhs[p];
            for q in p + 1..k {
                v -= t[(p, q)] * r[(q, j)];
            }
            v /= t[(p, p)] - tjj;
            r[(p, j)] = v;
            rhs[p] = v;
        }
    }
    // spectral projector P = U [I −R; 0 0] Uᴴ = U₁ (U₁ᴴ − R U₂ᴴ)
    let u1 = u.as_ref().subcols(0, k);
    let u2 = u.as_ref().subcols(k, m);
    let left = u1.adjoint().to_owned() - &r * u2.adjoint();
    let proj = u1 * left;
    let shifted = Mat::from_fn(n, n, |i, j| a[(i, j)] - epsilon * proj[(i, j)].re);
    let mut moved = moved;
    linalg::sort_complex(&mut moved);
    Ok((shifted, moved))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shift_moves_only_the_axis_poles() {
        // poles 0, ±2j, -3 (block diagonal plus a coupling)
        let a = Mat::from_fn(4, 4, |i, j| match (i, j) {
            (1, 2) => 2.0,
            (2, 1) => -2.0,
            (3, 3) => -3.0,
            (0, 3) => 1.0,
            (1, 3) => 0.5,
            _ => 0.0,
        });
        let (ae, moved) = shift_axis_poles(&a, 0.01, 1e-8).unwrap();
        assert_eq!(moved.len(), 3);
        let mut p = linalg::eigenvalues(ae.as_ref()).unwrap();
        linalg::sort_complex(&mut p);
        let want = [
            C64::new(-3.0, 0.0),
            C64::new(-0.01, -2.0),
            C64::new(-0.01, 0.0),
            C64::new(-0.01, 2.0),
        ];
        for w in want {
            assert!(p.iter().any(|x| (x - w).norm() < 1e-10), "{w} not in {p:?}");
        }
        // a stable matrix is left alone
        let s = Mat::from_fn(2, 2, |i, j| if i == j { -1.0 } else { 0.3 });
        let (se, none) = shift_axis_poles(&s, 0.1, 1e-8).unwrap();
        assert!(none.is_empty() && (&se - &s).norm_l2() == 0.0);
    }

    #[test]
    fn pbh_tests_find_the_uncontrollable_and_unobservable_modes() {
        // mode +1 not driven by B2 / not seen by C2
        let a = Mat::from_fn(2, 2, |i, j| if i == j { [1.0, -2.0][i] } else { 0.0 });
        let b2 = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
        let c2 = Mat::from_fn(1, 2, |_, j| [1.0, 1.0][j]);
        assert!(matches!(
            check_a1(&a, &b2, &c2, 1e-8, 1e-8),
            Err(RobustError::NotStabilisable { re, .. }) if (re - 1.0).abs() < 1e-12
        ));
        let b2 = Mat::from_fn(2, 1, |_, _| 1.0);
        let c2 = Mat::from_fn(1, 2, |_, j| [0.0, 1.0][j]);
        assert!(matches!(
            check_a1(&a, &b2, &c2, 1e-8, 1e-8),
            Err(RobustError::NotDetectable { .. })
        ));
        // the stable mode −2 may be uncontrollable
        let b2 = Mat::from_fn(2, 1, |i, _| [1.0, 0.0][i]);
        let c2 = Mat::from_fn(1, 2, |_, j| [1.0, 0.0][j]);
        assert!(check_a1(&a, &b2, &c2, 1e-8, 1e-8).is_ok());
    }
}
