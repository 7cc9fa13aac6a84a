//! Issue 14 class 5: the norms and ZOH discretisation across the whole `f64` range.
//!
//! Invariants used as references (each exact in real arithmetic):
//! * `‖αG‖∞ = α‖G‖∞` with the same peak frequency, `‖αG‖₂ = α‖G‖₂`;
//! * time scaling `Ĝ(s) = G(s/λ)`, realised by `(λA, λB, C, D)`: `‖Ĝ‖∞ = ‖G‖∞` with the peak
//!   at `λω`, and `‖Ĝ‖₂ = √λ‖G‖₂` (continuous, `D = 0`);
//! * input/output scaling `(A, B/β, Cβ, D)` leaves `G` unchanged;
//! * ZOH keeps the DC gain of a stable system at every period:
//!   `C(I − A_d)⁻¹B_d = −CA⁻¹B`, since `B_d = (A_d − I)A⁻¹B`.
//!
//! The unit-scale norms are checked against a dense frequency grid evaluated here, in complex
//! arithmetic of the test's own (a 2×2 or 3×3 solve by Cramer's rule).

use num_complex::Complex64 as C64;
use proptest::prelude::*;
use teleop_lti::{Discretization, LtiError, Ss, TimeDomain};

fn ss(a: &[Vec<f64>], b: &[Vec<f64>], c: &[Vec<f64>], d: &[Vec<f64>]) -> Ss {
    Ss::from_rows(a, b, c, d, TimeDomain::Continuous).unwrap()
}

/// A random stable SISO system with three states: poles −p₁, −σ ± jω, a coupling above the
/// diagonal (non-normal), and a feedthrough `d`.
fn random_stable(seed: u64, d: f64) -> Ss {
    let mut s = seed | 1;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let p1 = 0.1 + 3.0 * next();
    let sigma = 0.05 + next();
    let omega = 0.5 + 4.0 * next();
    let k = next() - 0.5;
    let a = vec![
        vec![-p1, k, 0.0],
        vec![0.0, -sigma, omega],
        vec![0.0, -omega, -sigma],
    ];
    let b = vec![vec![next() + 0.1], vec![next() - 0.5], vec![next() + 0.2]];
    let c = vec![vec![next() + 0.3, next() - 0.5, next() + 0.1]];
    ss(&a, &b, &c, &[vec![d]])
}

/// `G(jω)` of a SISO system with at most 3 states, by Cramer's rule (independent of the
/// library's evaluators).
fn eval(sys: &Ss, w: f64) -> C64 {
    let n = sys.nstates();
    let s = C64::new(0.0, w);
    let m = |i: usize, j: usize| {
        let e = if i == j { s } else { C64::new(0.0, 0.0) };
        e - sys.a()[(i, j)]
    };
    let det3 = |col: Option<usize>| {
        let g = |i: usize, j: usize| {
            if Some(j) == col {
                C64::new(sys.b()[(i, 0)], 0.0)
            } else {
                m(i, j)
            }
        };
        match n {
            1 => g(0, 0),
            2 => g(0, 0) * g(1, 1) - g(0, 1) * g(1, 0),
            3 => {
                g(0, 0) * (g(1, 1) * g(2, 2) - g(1, 2) * g(2, 1))
                    - g(0, 1) * (g(1, 0) * g(2, 2) - g(1, 2) * g(2, 0))
                    + g(0, 2) * (g(1, 0) * g(2, 1) - g(1, 1) * g(2, 0))
            }
            _ => unreachable!("test systems have at most 3 states"),
        }
    };
    let det = det3(None);
    let mut y = C64::new(sys.d()[(0, 0)], 0.0);
    for j in 0..n {
        y += sys.c()[(0, j)] * det3(Some(j)) / det;
    }
    y
}

fn grid_peak(sys: &Ss) -> f64 {
    (0..=20_000)
        .map(|k| 10f64.powf(-3.0 + 6.0 * k as f64 / 20_000.0))
        .chain([0.0])
        .map(|w| eval(sys, w).norm())
        .fold(0.0, f64::max)
}

fn scaled(sys: &Ss, a: f64, b: f64, c: f64, d: f64) -> Ss {
    Ss::new(
        sys.a() * faer::Scale(a),
        sys.b() * faer::Scale(b),
        sys.c() * faer::Scale(c),
        sys.d() * faer::Scale(d),
        sys.domain(),
    )
    .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn hardening_class5_unit_scale_norms_match_a_dense_grid() {
    for seed in 1..6u64 {
        let g = random_stable(seed, 0.0);
        let h = g.hinf_norm().unwrap().value;
        let peak = grid_peak(&g);
        assert!(
            peak <= h * (1.0 + 1e-9) && h <= peak * 1.01,
            "{seed}: {h} vs grid {peak}"
        );
    }
}

#[test]
fn hardening_class5_huge_feedthrough_is_stable_and_dominates() {
    // Regression: D = 1e160 was reported unstable by the H∞ norm (γ² overflowed).
    let g = ss(
        &[vec![0.0, 1.0], vec![-4.0, -0.4]],
        &[vec![0.0], vec![1.0]],
        &[vec![1.0, 0.0]],
        &[vec![1e160]],
    );
    assert!(g.is_stable().unwrap());
    let n = g.hinf_norm().unwrap();
    assert!(rel(n.value, 1e160) < 1e-12, "{}", n.value);
    // the strictly proper part (peak 1.2563) is below D's resolution: sup at ω → ∞ or anywhere
    // with the same value; and the H2 norm is infinite (D ≠ 0), not an overflow error
    assert!(matches!(g.h2_norm(), Err(LtiError::Infinite { .. })));
}

#[test]
fn hardening_class5_tiny_feedthrough_still_makes_h2_infinite() {
    let g = ss(&[vec![-1.0]], &[vec![1.0]], &[vec![1.0]], &[vec![1e-200]]);
    assert!(matches!(g.h2_norm(), Err(LtiError::Infinite { .. })));
    // and the H∞ norm of the tiny-D part alone is 1e-200
    let s = ss(&[vec![-1.0]], &[vec![0.0]], &[vec![0.0]], &[vec![1e-200]]);
    assert!(rel(s.hinf_norm().unwrap().value, 1e-200) < 1e-15);
}

#[test]
fn hardening_class5_norm_beyond_the_range_is_an_error() {
    // G = 1e200·1e200/(s + 1): ‖G‖∞ = 1e400
    let g = ss(&[vec![-1.0]], &[vec![1e200]], &[vec![1e200]], &[vec![0.0]]);
    assert!(matches!(g.hinf_norm(), Err(LtiError::OutOfRange { .. })));
    assert!(matches!(g.h2_norm(), Err(LtiError::OutOfRange { .. })));
}

#[test]
fn hardening_class5_very_slow_and_very_fast_poles() {
    // G(s) = 1/(s/p + 1): ‖G‖∞ = 1 at ω = 0, ‖G‖₂ = √(p/2); p from 1e-300 to 1e300
    for e in [-300, -200, -100, 0, 100, 200, 300] {
        let p = 10f64.powi(e);
        let g = ss(&[vec![-p]], &[vec![p]], &[vec![1.0]], &[vec![0.0]]);
        assert!(g.is_stable().unwrap());
        let n = g.hinf_norm().unwrap();
        assert!(rel(n.value, 1.0) < 1e-12, "p = {p}: {}", n.value);
        let h2 = g.h2_norm().unwrap();
        assert!(rel(h2, (p / 2.0).sqrt()) < 1e-12, "p = {p}: {h2}");
        // a lightly damped pair at p: peak 1/(2ζ) near ω = p
        let z = 0.01;
        let g = ss(
            &[vec![0.0, p], vec![-p, -2.0 * z * p]],
            &[vec![0.0], vec![p]],
            &[vec![1.0, 0.0]],
            &[vec![0.0]],
        );
        let n = g.hinf_norm().unwrap();
        let want = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
        assert!(rel(n.value, want) < 1e-9, "p = {p}: {} vs {want}", n.value);
        let wr = p * (1.0 - 2.0 * z * z).sqrt();
        assert!(rel(n.peak_frequency, wr) < 1e-6, "p = {p}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn hardening_class5_hinf_is_homogeneous_and_time_covariant(
        seed in any::<u64>(),
        ea in -300i32..=300,
        el in -290i32..=290,
        eb in -100i32..=100,
        d in prop::sample::select(vec![0.0, 0.3, 5.0]),
    ) {
        let g = random_stable(seed, d);
        let base = g.hinf_norm().unwrap();
        let (alpha, lambda, beta) = (10f64.powi(ea), 10f64.powi(el), 10f64.powi(eb));
        // αG with the gain split between B and C (and the input scaled by β)
        let ga = scaled(&g, 1.0, alpha.sqrt() / beta, alpha.sqrt() * beta, alpha);
        let n = ga.hinf_norm().unwrap();
        prop_assert!(rel(n.value, alpha * base.value) < 1e-9, "{} vs {}", n.value, alpha * base.value);
        // G(s/λ): the same norm, the peak at λω (or both at ω = ∞)
        let gl = scaled(&g, lambda, lambda, 1.0, 1.0);
        let n = gl.hinf_norm().unwrap();
        prop_assert!(rel(n.value, base.value) < 1e-9);
        // (the peak frequency is well defined where the peak is sharp and not D's)
        if (1e-2..1e2).contains(&base.peak_frequency) && base.value > 1.5 * d {
            prop_assert!(rel(n.peak_frequency, lambda * base.peak_frequency) < 1e-4);
        }
    }

    #[test]
    fn hardening_class5_h2_is_homogeneous_and_time_covariant(
        seed in any::<u64>(),
        ea in -300i32..=300,
        el in -290i32..=290,
    ) {
        let g = random_stable(seed, 0.0);
        let base = g.h2_norm().unwrap();
        let (alpha, lambda) = (10f64.powi(ea), 10f64.powi(el));
        let ga = scaled(&g, 1.0, alpha.sqrt(), alpha.sqrt(), 1.0);
        prop_assert!(rel(ga.h2_norm().unwrap(), alpha * base) < 1e-9);
        let gl = scaled(&g, lambda, lambda, 1.0, 1.0);
        prop_assert!(rel(gl.h2_norm().unwrap(), lambda.sqrt() * base) < 1e-9);
    }

    #[test]
    fn hardening_class5_zoh_keeps_the_dc_gain_at_any_period(
        seed in any::<u64>(),
        edt in -3.0f64..300.0,
    ) {
        let g = random_stable(seed, 0.0);
        let dt = 10f64.powf(edt);
        let want = g.dcgain().unwrap()[(0, 0)];
        let gd = g.c2d(dt, Discretization::Zoh).unwrap();
        let got = gd.dcgain().unwrap()[(0, 0)];
        prop_assert!((got - want).abs() <= 1e-9 * want.abs().max(1e-3), "dt {dt}: {got} vs {want}");
    }
}

#[test]
fn hardening_class5_zoh_at_huge_periods() {
    // Regression: c2d --dt 1e20 of the mass-spring-damper gave B_d = 0 (DC gain 0, not 0.25).
    let msd = ss(
        &[vec![0.0, 1.0], vec![-4.0, -0.4]],
        &[vec![0.0], vec![1.0]],
        &[vec![1.0, 0.0]],
        &[vec![0.0]],
    );
    for dt in [1e3, 1e10, 1e20, 1e100, 1e300] {
        let gd = msd.c2d(dt, Discretization::Zoh).unwrap();
        // e^{A dt} ≈ 0, so B_d = (A_d − I)A⁻¹B ≈ −A⁻¹B = [0.25, 0]
        assert!(
            (gd.b()[(0, 0)] - 0.25).abs() < 1e-13,
            "dt {dt}: {}",
            gd.b()[(0, 0)]
        );
        assert!(gd.b()[(1, 0)].abs() < 1e-13);
        assert!(gd.a().norm_max() < 1e-13);
    }
    // first-order lag, closed form: A_d = e^{−a dt}, B_d = (1 − e^{−a dt}) b/a
    for (a, dt) in [
        (1e-200, 1e100),
        (1e-200, 1e199),
        (1e150, 1e-149),
        (3.0, 1e-300),
    ] {
        let g = ss(&[vec![-a]], &[vec![1.0]], &[vec![1.0]], &[vec![0.0]]);
        let gd = g.c2d(dt, Discretization::Zoh).unwrap();
        let x = a * dt;
        let ad = (-x).exp();
        let bd = -(-x).exp_m1() / a;
        assert!(rel(gd.a()[(0, 0)], ad) < 1e-13, "a {a} dt {dt}");
        assert!(
            rel(gd.b()[(0, 0)], bd) < 1e-13,
            "a {a} dt {dt}: {} vs {bd}",
            gd.b()[(0, 0)]
        );
    }
    // an integrator: B_d = dt·B, until that overflows
    let int = ss(&[vec![0.0]], &[vec![1e10]], &[vec![1.0]], &[vec![0.0]]);
    let gd = int.c2d(1e290, Discretization::Zoh).unwrap();
    assert!(rel(gd.b()[(0, 0)], 1e300) < 1e-14);
    let r = int.c2d(1e300, Discretization::Zoh);
    assert!(matches!(r, Err(LtiError::OutOfRange { .. })), "{r:?}");
    // unstable over a long period: e^{A dt} is beyond the range
    let unstable = ss(&[vec![1.0]], &[vec![1.0]], &[vec![1.0]], &[vec![0.0]]);
    assert!(matches!(
        unstable.c2d(1e4, Discretization::Zoh),
        Err(LtiError::OutOfRange { .. })
    ));
}
