//! Spectral estimation of a frequency response from input/output records: Blackman–Tukey with
//! a Hann lag window (like MATLAB's `spa`) and Welch's averaged periodograms, with the
//! coherence and a confidence radius. Seed 002 §6.3 obtains the hybrid parameters this way
//! (h11 = F_h/V_m and h21 = −X_s/X_m from a free-motion log, h12 and h22 from a locked-master log).
//!
//! # Blackman–Tukey (Ljung 1999, "System identification", 2nd ed., §6.4)
//! With the means removed and `N` samples at period `T`, the sample covariances
//! `R̂_yu(τ) = (1/N) Σ_t y(t+τ) u(t)` for `|τ| ≤ M` are weighted by the Hann lag window
//! `W_M(τ) = ½(1 + cos(πτ/M))` and transformed:
//! `Φ̂_yu(ω) = T Σ_{|τ|≤M} W_M(τ) R̂_yu(τ) e^{−iωτT}`; likewise `Φ̂_uu`, `Φ̂_yy`. The estimate is
//! `Ĝ = Φ̂_yu/Φ̂_uu` and the squared coherence `κ² = |Φ̂_yu|²/(Φ̂_uu Φ̂_yy)`.
//!
//! # Welch (Welch 1967, IEEE Trans. Audio Electroacoust. 15(2))
//! Segments of `L` samples overlapping by half, each mean-free and multiplied by a Hann data
//! window, give periodograms that are averaged to `P̂_yu`, `P̂_uu`, `P̂_yy` at the frequencies
//! asked for; `Ĝ = P̂_yu/P̂_uu`, `κ² = |P̂_yu|²/(P̂_uu P̂_yy)`.
//!
//! # Confidence radius
//! Asymptotically `Ĝ(ω) − G(ω)` is circular complex Gaussian with
//! `E|Ĝ − G|² = σ² = Φ_v/(ν Φ_u)`, where `Φ_v/Φ_u = |Ĝ|² (1 − κ²)/κ²` is the noise-to-input
//! spectral ratio and `ν` the number of equivalent independent averages:
//! `ν = N/(T_w)` with `T_w = Σ_τ W_M(τ)² ≈ 3M/4` for Blackman–Tukey (Ljung §6.4), and
//! `ν = K/(1 + 2c²)`, `c = 0.167` the correlation of Hann segments at 50% overlap
//! (Harris 1978, Proc. IEEE 66(1), Table I) for `K` Welch segments. Then
//! `P(|Ĝ − G| ≤ r) = 1 − e^{−r²/σ²}`, so the radius of level `p` is `σ sqrt(−ln(1 − p))`.
//! The bias of the smoothing (a resolution of about `2π/(MT)` rad/s for BT, `2π/(LT)` for
//! Welch) is not in the radius: choose `M` or `L` so that `G` is smooth on that scale.

// index loops over parallel arrays read like the formulas
#![allow(clippy::needless_range_loop)]

use crate::error::{IdentError, Result};
use num_complex::Complex64;

/// A frequency-response estimate on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Frequencies, rad/s.
    pub w: Vec<f64>,
    /// `Ĝ(jω)`.
    pub response: Vec<Complex64>,
    /// Squared coherence `κ²` in [0, 1].
    pub coherence: Vec<f64>,
    /// Standard deviation `σ` of `Ĝ` (module docs), same units as `Ĝ`.
    pub std: Vec<f64>,
    /// Input auto-spectrum `Φ̂_uu` (one-sided scaling not applied).
    pub phi_uu: Vec<f64>,
    /// Equivalent number of independent averages `ν`.
    pub averages: f64,
}

impl Estimate {
    /// The radius `σ sqrt(−ln(1 − p))` of the confidence disc of level `p` (e.g. 0.99) about
    /// `Ĝ` at each frequency.
    pub fn radius(&self, p: f64) -> Vec<f64> {
        let k = (-(1.0 - p).ln()).sqrt();
        self.std.iter().map(|s| s * k).collect()
    }
}

fn check_records(u: &[f64], y: &[f64], dt: f64, need: usize, what: &str) -> Result<()> {
    if u.len() != y.len() {
        return Err(IdentError::Invalid(format!(
            "input and output records differ in length ({} and {})",
            u.len(),
            y.len()
        )));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(IdentError::Invalid(format!(
            "the sampling period must be positive, got {dt}"
        )));
    }
    if let Some(i) = u.iter().chain(y).position(|x| !x.is_finite()) {
        return Err(IdentError::Invalid(format!(
            "sample {} is not finite",
            i % u.len() + 1
        )));
    }
    if u.len() < need {
        return Err(IdentError::Degenerate(format!(
            "{} samples are too few for {what}: at least {} are needed",
            u.len(),
            teleop_lti::message::count(need as u64)
        )));
    }
    Ok(())
}

/// A power of two `s` with `max |s x| ∈ [1, 2)` (1 for an all-zero record): the records are
/// scaled by it before any sum of products, so that no sample within the f64 range (one of
/// 1e308, say) overflows a covariance or a periodogram; a power of two scales exactly.
fn unit_scale(x: &[f64]) -> f64 {
    let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if m == 0.0 || !m.is_finite() {
        return 1.0;
    }
    2f64.powi(-(m.log2().floor() as i32))
}

/// The records scaled by [`unit_scale`], with the two scales `(s_u, s_y)`.
fn scaled(u: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, f64, f64) {
    let (su, sy) = (unit_scale(u), unit_scale(y));
    (
        u.iter().map(|v| v * su).collect(),
        y.iter().map(|v| v * sy).collect(),
        su,
        sy,
    )
}

/// The estimate of the scaled records `(s_u u, s_y y)` as that of `(u, y)`: `Ĝ` and `σ` scale by
/// `s_u/s_y`, `Φ̂_uu` by `1/s_u²` (saturating: it is not reported), the coherence not at all.
///
/// Errors ([`IdentError::Degenerate`]): a response or its deviation beyond the f64 range (records
/// whose magnitudes differ by more than ~10³⁰⁸, e.g. one sample of 1e308 in an output).
fn unscaled(mut e: Estimate, su: f64, sy: f64) -> Result<Estimate> {
    let g = su / sy;
    for z in &mut e.response {
        *z *= g;
    }
    for s in &mut e.std {
        *s *= g;
    }
    for p in &mut e.phi_uu {
        *p = (*p / su / su).min(f64::MAX);
    }
    let bad = (0..e.w.len()).find(|&k| {
        let z = e.response[k];
        !(z.re.is_finite() && z.im.is_finite() && e.std[k].is_finite())
    });
    if let Some(k) = bad {
        // the ratio of the records' scales as a power of ten (itself beyond the f64 range)
        let decades = ((su.log2() - sy.log2()) * std::f64::consts::LOG10_2).round();
        return Err(IdentError::Degenerate(format!(
            "the estimate at {} rad/s is beyond the f64 range (the output's scale is about \
             1e{decades} times the input's: a sample far outside the others?)",
            teleop_lti::error::compact(e.w[k]),
        )));
    }
    Ok(e)
}

fn demean(x: &[f64]) -> Vec<f64> {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| v - m).collect()
}

/// `(1/N) Σ_t a(t+τ) b(t)` for `τ = 0..=m`.
fn covariances(a: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let n = a.len();
    (0..=m)
        .map(|tau| (0..n - tau).map(|t| a[t + tau] * b[t]).sum::<f64>() / n as f64)
        .collect()
}

fn finish(
    w: &[f64],
    syu: Vec<Complex64>,
    suu: Vec<f64>,
    syy: Vec<f64>,
    averages: f64,
) -> Result<Estimate> {
    let mut response = Vec::with_capacity(w.len());
    let mut coherence = Vec::with_capacity(w.len());
    let mut std = Vec::with_capacity(w.len());
    for k in 0..w.len() {
        if suu[k] <= 0.0 || syy[k] <= 0.0 {
            return Err(IdentError::Degenerate(format!(
                "the input has no power at {} rad/s: the response is not identifiable there",
                w[k]
            )));
        }
        let g = syu[k] / suu[k];
        let c = (syu[k].norm_sqr() / (suu[k] * syy[k])).clamp(0.0, 1.0);
        let noise_ratio = (syy[k] * (1.0 - c)).max(0.0) / suu[k];
        response.push(g);
        coherence.push(c);
        std.push((noise_ratio / averages).sqrt());
    }
    Ok(Estimate {
        w: w.to_vec(),
        response,
        coherence,
        std,
        phi_uu: suu,
        averages,
    })
}

/// Blackman–Tukey estimate of the response from `u` to `y` (sampling period `dt`, s) with a
/// Hann lag window of width `m` lags, at the frequencies `w` (rad/s, each in `[0, π/dt]`).
///
/// Errors: records of different length, non-finite samples, `dt ≤ 0`, `m = 0`, fewer than
/// `2m` samples, a frequency outside `[0, π/dt]`, or no input power at a frequency.
pub fn blackman_tukey(u: &[f64], y: &[f64], dt: f64, m: usize, w: &[f64]) -> Result<Estimate> {
    if m == 0 {
        return Err(IdentError::Invalid(
            "the lag window width M must be >= 1".into(),
        ));
    }
    check_records(
        u,
        y,
        dt,
        m.saturating_mul(2),
        &format!("a lag window of width M = {m}"),
    )?;
    check_grid(w, dt)?;
    let (u, y, su, sy) = scaled(u, y);
    let (u, y) = (demean(&u), demean(&y));
    let ruu = covariances(&u, &u, m);
    let ryy = covariances(&y, &y, m);
    let ryu = covariances(&y, &u, m);
    let ruy = covariances(&u, &y, m); // R_yu(−τ) = R_uy(τ)
    let win: Vec<f64> = (0..=m)
        .map(|t| 0.5 * (1.0 + (std::f64::consts::PI * t as f64 / m as f64).cos()))
        .collect();
    let mut syu = Vec::new();
    let mut suu = Vec::new();
    let mut syy = Vec::new();
    for &wk in w {
        let mut a = Complex64::new(win[0] * ryu[0], 0.0);
        let (mut pu, mut py) = (win[0] * ruu[0], win[0] * ryy[0]);
        for t in 1..=m {
            let e = Complex64::from_polar(1.0, -wk * t as f64 * dt);
            a += win[t] * (ryu[t] * e + ruy[t] * e.conj());
            let c = 2.0 * e.re * win[t];
            pu += c * ruu[t];
            py += c * ryy[t];
        }
        syu.push(a * dt);
        suu.push(pu * dt);
        syy.push(py * dt);
    }
    let tw: f64 = win[0] * win[0] + 2.0 * win[1..].iter().map(|x| x * x).sum::<f64>();
    unscaled(finish(w, syu, suu, syy, u.len() as f64 / tw)?, su, sy)
}

fn check_grid(w: &[f64], dt: f64) -> Result<()> {
    let nyq = std::f64::consts::PI / dt;
    match w
        .iter()
        .find(|&&x| !(x.is_finite() && (0.0..=nyq * (1.0 + 1e-12)).contains(&x)))
    {
        Some(x) => Err(IdentError::Invalid(format!(
            "frequency {x} rad/s is outside [0, π/dt] = [0, {nyq}]"
        ))),
        None if w.is_empty() => Err(IdentError::Invalid("no frequencies given".into())),
        None => Ok(()),
    }
}

/// Welch estimate with segments of `len` samples overlapping by half and a Hann data window,
/// at the frequencies `w` (rad/s).
///
/// Errors: as [`blackman_tukey`], with fewer than `2 len` samples (at least 3 segments) too short.
pub fn welch(u: &[f64], y: &[f64], dt: f64, len: usize, w: &[f64]) -> Result<Estimate> {
    if len < 4 {
        return Err(IdentError::Invalid(
            "the Welch segment must have >= 4 samples".into(),
        ));
    }
    check_records(
        u,
        y,
        dt,
        len.saturating_mul(2),
        &format!("Welch segments of {len} samples"),
    )?;
    check_grid(w, dt)?;
    let (u, y, su, sy) = scaled(u, y);
    let hop = len / 2;
    let segments = (u.len() - len) / hop + 1;
    let win: Vec<f64> = (0..len)
        .map(|t| 0.5 * (1.0 - (std::f64::consts::TAU * t as f64 / len as f64).cos()))
        .collect();
    let norm: f64 = win.iter().map(|x| x * x).sum::<f64>();
    let mut syu = vec![Complex64::new(0.0, 0.0); w.len()];
    let mut suu = vec![0.0; w.len()];
    let mut syy = vec![0.0; w.len()];
    let phasors: Vec<Vec<Complex64>> = w
        .iter()
        .map(|&wk| {
            (0..len)
                .map(|t| Complex64::from_polar(1.0, -wk * t as f64 * dt))
                .collect()
        })
        .collect();
    for s in 0..segments {
        let us = demean(&u[s * hop..s * hop + len]);
        let ys = demean(&y[s * hop..s * hop + len]);
        for (k, ph) in phasors.iter().enumerate() {
            let mut fu = Complex64::new(0.0, 0.0);
            let mut fy = Complex64::new(0.0, 0.0);
            for t in 0..len {
                fu += ph[t] * (win[t] * us[t]);
                fy += ph[t] * (win[t] * ys[t]);
            }
            syu[k] += fy * fu.conj();
            suu[k] += fu.norm_sqr();
            syy[k] += fy.norm_sqr();
        }
    }
    let scale = dt / (norm * segments as f64);
    let syu = syu.into_iter().map(|x| x * scale).collect();
    let suu = suu.into_iter().map(|x| x * scale).collect();
    let syy = syy.into_iter().map(|x| x * scale).collect();
    let c = 0.167_f64;
    unscaled(
        finish(w, syu, suu, syy, segments as f64 / (1.0 + 2.0 * c * c))?,
        su,
        sy,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order response y(t) = 0.7 y(t-1) + 0.3 u(t) driven by a deterministic
    /// pseudo-random input.
    fn records(n: usize) -> (Vec<f64>, Vec<f64>) {
        let mut state = 12345u64;
        let u: Vec<f64> = (0..n)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let mut y = vec![0.0; n];
        for t in 0..n {
            y[t] = 0.3 * u[t] + if t > 0 { 0.7 * y[t - 1] } else { 0.0 };
        }
        (u, y)
    }

    /// Regression (issue 14 class 4): one sample of 1e308 overflowed the covariances and the
    /// table was NaN. The records are scaled by powers of two first, so the estimate of
    /// (2^a u, 2^b y) is exactly 2^(b-a) times that of (u, y), and finite at the ends of the
    /// f64 range.
    #[test]
    fn hardening_class4_spectral_estimates_are_finite_and_scale_exactly() {
        let (u, y) = records(2000);
        let w = [0.5, 1.0, 2.0];
        for (a, b) in [(900, 0), (-900, 100), (-500, 500), (0, 0)] {
            let (sa, sb) = (2f64.powi(a), 2f64.powi(b));
            let us: Vec<f64> = u.iter().map(|v| v * sa).collect();
            let ys: Vec<f64> = y.iter().map(|v| v * sb).collect();
            for est in [
                (
                    blackman_tukey(&u, &y, 1.0, 50, &w),
                    blackman_tukey(&us, &ys, 1.0, 50, &w),
                ),
                (welch(&u, &y, 1.0, 200, &w), welch(&us, &ys, 1.0, 200, &w)),
            ] {
                let (e0, e1) = (est.0.unwrap(), est.1.unwrap());
                for k in 0..w.len() {
                    let g = e0.response[k] * (sb / sa);
                    assert_eq!(e1.response[k], g, "(a, b) = ({a}, {b}), k = {k}");
                    assert_eq!(e1.coherence[k], e0.coherence[k]);
                }
            }
        }
        // the same estimate is close to the true response 0.3/(1 - 0.7 e^{-jw}) at low w
        let e = blackman_tukey(&u, &y, 1.0, 50, &w).unwrap();
        let truth = 0.3 / (Complex64::new(1.0, 0.0) - 0.7 * Complex64::from_polar(1.0, -0.5));
        assert!(
            (e.response[0] - truth).norm() < 0.1 * truth.norm(),
            "{}",
            e.response[0]
        );
        // one huge sample: finite numbers (dominated by the outlier, as the data are) when the
        // estimate is within the f64 range, an error that says so when it is not
        for (spike, representable) in [(1e300, true), (1e308, false)] {
            let mut y_out = y.clone();
            y_out[700] = spike;
            for e in [
                blackman_tukey(&u, &y_out, 1.0, 50, &w),
                welch(&u, &y_out, 1.0, 200, &w),
            ] {
                match e {
                    Ok(e) => {
                        assert!(representable, "{spike}");
                        assert!(e
                            .response
                            .iter()
                            .all(|z| z.re.is_finite() && z.im.is_finite()));
                        assert!(e.coherence.iter().chain(&e.std).all(|x| x.is_finite()));
                    }
                    Err(e) => {
                        assert!(!representable, "{spike}: {e}");
                        assert!(e.to_string().contains("beyond the f64 range"), "{e}");
                    }
                }
            }
        }
    }
}
