//! The verdict at a given delay by stability switching ([`teleop_lti::switching`]) against
//! closed-form crossing delays, and against collocation where it resolves the right half-plane.

use faer::Mat;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;
use teleop_lti::dde::Stability;
use teleop_lti::delay_margin::Crossing;
use teleop_lti::{DelaySs, SpectrumOptions, Ss, SwitchingOptions, TimeDomain};

fn mat(rows: &[&[f64]]) -> Mat<f64> {
    let c = rows.first().map_or(0, |r| r.len());
    Mat::from_fn(rows.len(), c, |i, j| rows[i][j])
}

fn delay_loop(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, tau: f64) -> DelaySs {
    let d = Mat::zeros(c.nrows(), b.ncols());
    DelaySs::new(
        Ss::new(a, b, c, d, TimeDomain::Continuous).unwrap(),
        vec![tau],
    )
    .unwrap()
}

/// `x'' + p x' + q x + r x(t − τ) = 0`: characteristic `s² + p s + q + r e^{−sτ}`.
fn second_order(p: f64, q: f64, r: f64, tau: f64) -> DelaySs {
    delay_loop(
        mat(&[&[0.0, 1.0], &[-q, -p]]),
        mat(&[&[0.0], &[-r]]),
        mat(&[&[1.0, 0.0]]),
        tau,
    )
}

/// The closed-form crossings of `s² + p s + q + r e^{−sτ}` (Cooke & Grossman 1982): `ω` solves
/// `(q − ω²)² + p²ω² = r²`, and `e^{−jωτ} = −(q − ω² + jpω)/r` gives `τ_n`; roots cross to the
/// right at the larger `ω`, to the left at the smaller. Returns `(ω, τ_0, +1/−1)`.
fn analytic_crossings(p: f64, q: f64, r: f64) -> Vec<(f64, f64, i64)> {
    let b = p * p - 2.0 * q;
    let c = q * q - r * r;
    let disc = b * b - 4.0 * c;
    let mut out = Vec::new();
    for (sign, dir) in [(1.0, 1), (-1.0, -1)] {
        let w2 = (-b + sign * disc.sqrt()) / 2.0;
        if w2 > 0.0 {
            let w = w2.sqrt();
            let e = -C64::new(q - w2, p * w) / r;
            let tau0 = (-e.arg()).rem_euclid(2.0 * PI) / w;
            out.push((w, tau0, dir));
        }
    }
    out
}

#[test]
fn hardening_class2_scalar_dde_stable_below_arccos_limit_unstable_above() {
    // s + a + b e^{−sτ}, b > a > 0: stable for τ < τ* = arccos(−a/b)/√(b² − a²).
    let (a, b) = (1.0, 2.0);
    let sys = delay_loop(mat(&[&[-a]]), mat(&[&[-b]]), mat(&[&[1.0]]), 1.0);
    let w = (b * b - a * a).sqrt();
    let tstar = (-a / b).acos() / w;
    let opts = SwitchingOptions::default();
    for (f, want_u) in [
        (0.01, 0),
        (0.5, 0),
        (0.99, 0),
        (1.01, 2),
        (1.0 + 2.0 * PI / (w * tstar) + 0.01, 4),
    ] {
        let v = sys.stability_at_delay(f * tstar, &opts).unwrap();
        assert_eq!(v.unstable_at_tau, Some(want_u), "τ = {f} τ*: {v:?}");
        let want = if want_u == 0 {
            Stability::Stable
        } else {
            Stability::Unstable
        };
        assert_eq!(v.verdict, Some(want));
        assert_eq!(v.families.len(), 1);
        assert!(
            (v.families[0].tau - tstar).abs() <= 1e-10 * tstar,
            "{:?}",
            v.families
        );
        assert!((v.families[0].frequency - w).abs() <= 1e-10 * w);
    }
    // at the crossing itself: no verdict, and the reason says so
    let v = sys.stability_at_delay(tstar * (1.0 + 1e-9), &opts).unwrap();
    assert_eq!(v.verdict, None);
    assert!(v.undecided.unwrap().contains("tolerance of a crossing"));
    // |b| < a: stable at every delay, no crossing at all
    let sys = delay_loop(mat(&[&[-2.0]]), mat(&[&[-1.0]]), mat(&[&[1.0]]), 1.0);
    let v = sys.stability_at_delay(100.0, &opts).unwrap();
    assert_eq!(v.verdict, Some(Stability::Stable));
    assert!(v.families.is_empty() && v.next_crossing.is_none());
}

#[test]
fn hardening_class2_second_order_switches_back_to_stable() {
    // p = 0.1, q = 1, r = 0.5: stable on [0, τ+₀), unstable, stable again on (τ−₀, τ+₁), then
    // unstable (Cooke–Grossman stability switches); the root count follows 2(#τ+ − #τ−).
    let (p, q, r) = (0.1, 1.0, 0.5);
    let an = analytic_crossings(p, q, r);
    assert_eq!(an.len(), 2);
    let sys = second_order(p, q, r, 1.0);
    let opts = SwitchingOptions::default();
    let count = |tau: f64| -> (i64, f64) {
        let mut u = 0;
        let mut dist = f64::INFINITY;
        for &(w, t0, dir) in &an {
            let mut t = t0;
            while t < tau + 10.0 {
                if t < tau {
                    u += 2 * dir;
                }
                dist = dist.min((t - tau).abs());
                t += 2.0 * PI / w;
            }
        }
        (u, dist)
    };
    let mut saw_restabilised = false;
    let mut unstable_before = false;
    for i in 1..300 {
        let tau = 0.1 * i as f64;
        let (u, dist) = count(tau);
        if dist < 1e-3 {
            continue;
        }
        let v = sys.stability_at_delay(tau, &opts).unwrap();
        assert_eq!(v.unstable_at_tau, Some(u as usize), "τ = {tau}: {v:?}");
        if u > 0 {
            unstable_before = true;
        } else if unstable_before {
            saw_restabilised = true;
        }
        assert_eq!(
            v.verdict,
            Some(if u == 0 {
                Stability::Stable
            } else {
                Stability::Unstable
            })
        );
    }
    assert!(saw_restabilised, "the example must switch back to stable");
    // the enumerated families are the closed-form ones, with the closed-form directions
    let v = sys.stability_at_delay(1.0, &opts).unwrap();
    assert_eq!(v.families.len(), 2);
    for &(w, t0, dir) in &an {
        let f = v
            .families
            .iter()
            .find(|f| (f.frequency - w).abs() <= 1e-9 * w)
            .unwrap_or_else(|| panic!("no family at ω = {w}: {:?}", v.families));
        assert!((f.tau - t0).abs() <= 1e-9 * t0, "{f:?} vs {t0}");
        assert_eq!(f.direction.signum() as i64, dir);
    }
    // a third opinion where collocation resolves the right half-plane
    let mut resolved = 0;
    for tau in [0.1, 2.0, 4.8, 7.0, 12.0] {
        let spec = second_order(p, q, r, tau)
            .loop_spectrum(&SpectrumOptions::default())
            .unwrap();
        if !spec.complete() {
            continue;
        }
        resolved += 1;
        let rhp = spec.roots.iter().filter(|x| x.s.re > 0.0).count();
        assert_eq!(rhp as i64, count(tau).0, "τ = {tau}");
    }
    assert!(
        resolved >= 3,
        "collocation resolved only {resolved} of the delays"
    );
}

#[test]
fn hardening_class2_zero_root_kept_or_undecided_when_a_real_root_passes_through_zero() {
    let opts = SwitchingOptions::default();
    // structural zero: x1' = x2, x2' = −x2 − 2 x2(t − τ): a root at 0 for every τ, plus the roots
    // of s + 1 + 2e^{−sτ} (stable below arccos(−1/2)/√3)
    let sys = delay_loop(
        mat(&[&[0.0, 1.0], &[0.0, -1.0]]),
        mat(&[&[0.0], &[-2.0]]),
        mat(&[&[0.0, 1.0]]),
        1.0,
    );
    let tstar = (-0.5f64).acos() / 3f64.sqrt();
    let v = sys.stability_at_delay(0.5 * tstar, &opts).unwrap();
    assert_eq!(v.verdict, Some(Stability::Marginal), "{v:?}");
    assert!(v.zero_root);
    let v = sys.stability_at_delay(1.5 * tstar, &opts).unwrap();
    assert_eq!(v.verdict, Some(Stability::Unstable), "{v:?}");
    // s − 1 + e^{−sτ}: the zero root is simple while 1 − τ ≠ 0; at τ = 1 a real root passes
    // through 0 into the right half-plane
    let sys = delay_loop(mat(&[&[1.0]]), mat(&[&[-1.0]]), mat(&[&[1.0]]), 1.0);
    let v = sys.stability_at_delay(0.5, &opts).unwrap();
    assert_eq!(v.verdict, Some(Stability::Marginal), "{v:?}");
    let v = sys.stability_at_delay(2.0, &opts).unwrap();
    assert_eq!(v.verdict, None);
    assert!(v
        .undecided
        .unwrap()
        .contains("passes through s = 0 at τ = 1"));
}

#[test]
fn hardening_class2_sweep_crossing_missing_from_enumeration_withdraws_the_verdict() {
    let sys = delay_loop(mat(&[&[-1.0]]), mat(&[&[-2.0]]), mat(&[&[1.0]]), 1.0);
    let v = sys
        .stability_at_delay(0.1, &SwitchingOptions::default())
        .unwrap();
    assert_eq!(v.verdict, Some(Stability::Stable));
    let same = v.clone().confirm_sweep(&v.families.clone());
    assert_eq!(same.verdict, Some(Stability::Stable));
    let fake = Crossing {
        frequency: 7.0,
        tau: 0.3,
        direction: 1.0,
    };
    let v = v.confirm_sweep(&[fake]);
    assert_eq!(v.verdict, None);
    assert!(v.undecided.unwrap().contains("not all found"));
}
