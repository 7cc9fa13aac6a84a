//! Seed 000 (human teleoperation): the architectures' diagrams against independent derivations
//! and the paper's closed forms; the closed loop against a hand-built state space.
//!
//! Parameters: seed 000 Table I (novice m_n 0.02, b_n 0.275, k_n 1; operator m_o 0.1, b_o 0.1,
//! k_o1 0.01, k_o2 80, k_a 100; environment k_e 10, b_e 1). The paper does not publish its
//! gains; the tests use k_po = 50 N/m, k_do = 5 N·s/m, k_fo = 0.8, k_pn = 2 1/s,
//! k_fn = 0.01 m/(N·s) (each architecture keeps the ones it uses) and the imperfect estimate
//! k̂_e = 8 N/m, b̂_e = 1.2 N·s/m. Delays τ = 0, 0.05, 0.25 s.

use num_complex::Complex64 as C;
use teleop_lti::{DelaySs, Mat, Poly, Ss, TimeDomain};
use teleop_model::closed_loop::{
    closed_loop, closed_loop_poles, closed_loop_ss, delay_independent, log_norm_2, operator_block,
    routh_hurwitz_h21, spectral_norm, DelayDifferentialForm, Stability,
};
use teleop_model::params::{Environment, EnvironmentEstimate, HumanGains, Novice, Operator};
use teleop_model::{HumanArchitecture as A, HumanTeleop};

const TAUS: [f64; 3] = [0.0, 0.05, 0.25];

const GAINS: HumanGains = HumanGains {
    k_po: 50.0,
    k_do: 5.0,
    k_fo: 0.8,
    k_pn: 2.0,
    k_fn: 0.01,
};

const EST: EnvironmentEstimate = EnvironmentEstimate {
    k_e_hat: 8.0,
    b_e_hat: 1.2,
};

/// 60 log-spaced frequencies from 0.1 to 1000 rad/s (below, see
/// [`low_frequencies_normwise`]).
fn freqs() -> Vec<f64> {
    (0..60)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 59.0))
        .collect()
}

/// The test gains restricted to what `arch` uses.
fn gains_for(arch: A, g: HumanGains) -> HumanGains {
    let keep = |name: &str, v: f64| if arch.uses_gain(name) { v } else { 0.0 };
    HumanGains {
        k_po: keep("k_po", g.k_po),
        k_do: keep("k_do", g.k_do),
        k_fo: keep("k_fo", g.k_fo),
        k_pn: keep("k_pn", g.k_pn),
        k_fn: keep("k_fn", g.k_fn),
    }
}

fn system_with(
    arch: A,
    g: HumanGains,
    est: EnvironmentEstimate,
    n: Novice,
    tau: f64,
) -> HumanTeleop {
    let estimate = arch.uses_estimate().then_some(est);
    HumanTeleop::new(arch, n, gains_for(arch, g), estimate, tau).unwrap()
}

fn system(arch: A, tau: f64) -> HumanTeleop {
    system_with(arch, GAINS, EST, Novice::default(), tau)
}

fn jw(w: f64) -> C {
    C::new(0.0, w)
}

/// G_n(s) of seed 000 eq. (1).
fn gn(n: &Novice, s: C) -> C {
    (n.b_n * s + n.k_n) / (n.m_n * s * s + n.b_n * s + n.k_n)
}

/// Relative error of `a` against `b`, with a floor `floor` on the scale.
fn rel(a: C, b: C, floor: f64) -> f64 {
    (a - b).norm() / b.norm().max(floor)
}

/// Largest entry-wise error of `h` against `want`, relative to each entry, floored at 1e-6 of
/// the largest entry of `want` (for structurally zero entries).
fn mat_rel(h: &Mat<C>, want: &[[C; 2]; 2]) -> f64 {
    let big = want.iter().flatten().map(|x| x.norm()).fold(0.0, f64::max);
    let mut e = 0.0f64;
    for i in 0..2 {
        for j in 0..2 {
            e = e.max(rel(h[(i, j)], want[i][j], 1e-6 * big));
        }
    }
    e
}

/// Solve the dense complex system `a x = b` by Gaussian elimination with partial pivoting
/// (independent of the library's solvers).
fn gauss(mut a: Vec<Vec<C>>, mut b: Vec<C>) -> Vec<C> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].norm().total_cmp(&a[j][c].norm()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            let pivot = a[c].clone();
            for (k, v) in a[r].iter_mut().enumerate().skip(c) {
                *v -= f * pivot[k];
            }
            let v = b[c];
            b[r] -= f * v;
        }
    }
    let mut x = vec![C::new(0.0, 0.0); n];
    for r in (0..n).rev() {
        let mut s = b[r];
        for k in r + 1..n {
            s -= a[r][k] * x[k];
        }
        x[r] = s / a[r][r];
    }
    x
}

/// The hybrid matrix from the block equations of seed 000, written out per architecture and
/// solved at `s` for the unknowns `[x_o, f_h, x_ν, x_n, ẋ_n]` with the port inputs
/// `(ẋ_o, f_n) = (1, 0)` and `(0, 1)`:
///
/// ```text
///   s x_o = ẋ_o
///   general: f_h = k_fo E f_n + k_po (E x_n − x_o) + k_do (E ẋ_n − ẋ_o)            (11)
///   model-mediated: f_h = −(b̂_e s + k̂_e) x_o                                      (26)
///   s x_ν = E ẋ_o + k_pn (E x_o − x_n) + k_fn (E f_h − f_n)                          (12), (8)
///   (m_n s² + b_n s + k_n) x_n = (b_n s + k_n) x_ν                                  (1)
///   ẋ_n = s x_n
/// ```
fn hybrid_from_blocks(sys: &HumanTeleop, s: C) -> [[C; 2]; 2] {
    let g = sys.gains();
    let n = sys.novice();
    let e = (-s * sys.tau()).exp();
    let z = C::new(0.0, 0.0);
    let one = C::new(1.0, 0.0);
    let solve = |vo: C, fnn: C| {
        let mut a = vec![vec![z; 5]; 5];
        let mut b = vec![z; 5];
        // s x_o = v_o
        a[0][0] = s;
        b[0] = vo;
        // operator-side force law
        a[1][1] = one;
        if let Some(est) = sys.estimate() {
            a[1][0] = est.b_e_hat * s + est.k_e_hat;
        } else {
            a[1][0] = C::new(g.k_po, 0.0);
            a[1][3] = -g.k_po * e;
            a[1][4] = -g.k_do * e;
            b[1] = g.k_fo * e * fnn - g.k_do * vo;
        }
        // novice-side law
        a[2][2] = s;
        a[2][0] = -g.k_pn * e;
        a[2][3] = C::new(g.k_pn, 0.0);
        a[2][1] = -g.k_fn * e;
        b[2] = e * vo - g.k_fn * fnn;
        // novice
        a[3][3] = n.m_n * s * s + n.b_n * s + n.k_n;
        a[3][2] = -(n.b_n * s + n.k_n);
        // velocity
        a[4][4] = one;
        a[4][3] = -s;
        gauss(a, b)
    };
    let x1 = solve(one, z);
    let x2 = solve(z, one);
    [[x1[1], x2[1]], [-x1[4], -x2[4]]]
}

#[test]
fn every_architecture_matches_its_block_equations() {
    let w = freqs();
    for arch in A::ALL {
        for tau in TAUS {
            let sys = system(arch, tau);
            let tp = sys.two_port().unwrap();
            assert_eq!(tp.input_names(), &["v_o", "f_n"]);
            assert_eq!(tp.output_names(), &["f_h", "v_n"]);
            if tau == 0.0 {
                assert_eq!(tp.ndelays(), 0, "{arch}");
            } else {
                assert!(tp.delays().iter().all(|&d| d == tau), "{arch}");
            }
            let hs = sys.hybrid(&w).unwrap();
            for (wk, h) in w.iter().zip(&hs) {
                let want = hybrid_from_blocks(&sys, jw(*wk));
                let e = mat_rel(h, &want);
                assert!(e < 1e-9, "{arch} τ={tau} ω={wk}: error {e:e}");
            }
            // off the imaginary axis too
            for s in [C::new(0.7, 3.0), C::new(-0.3, 0.4), C::new(2.0, -15.0)] {
                let e = mat_rel(&sys.hybrid_at(s).unwrap(), &hybrid_from_blocks(&sys, s));
                assert!(e < 1e-9, "{arch} τ={tau} s={s}: error {e:e}");
            }
        }
    }
}

/// Below 0.1 rad/s the general law's h11 = C (1 − G_n⁻¹)/D = O(ω²) is the difference of the
/// position-error terms ±C E x_n, ∓C x_o of size |C/ω| that cancel, so any evaluation from a
/// realisation (the diagram's, or the block equations') loses about log₁₀(k_po/ω³) digits in
/// h11 relative to itself. There the test is normwise: the error of every entry relative to
/// the largest entry of H.
#[test]
fn low_frequencies_normwise() {
    let w: Vec<f64> = (0..20)
        .map(|i| 10f64.powf(-3.0 + 2.0 * i as f64 / 19.0))
        .collect();
    let n = Novice::default();
    for arch in A::ALL {
        for tau in TAUS {
            let sys = system(arch, tau);
            for (wk, h) in w.iter().zip(sys.hybrid(&w).unwrap()) {
                let want = hybrid_from_blocks(&sys, jw(*wk));
                let big = want.iter().flatten().map(|x| x.norm()).fold(0.0, f64::max);
                for i in 0..2 {
                    for j in 0..2 {
                        let e = (h[(i, j)] - want[i][j]).norm() / big;
                        assert!(e < 1e-9, "{arch} τ={tau} ω={wk} h{}{}: {e:e}", i + 1, j + 1);
                        if !arch.uses_estimate() {
                            let cf = general_closed_form(&n, sys.gains(), tau, jw(*wk));
                            let e = (h[(i, j)] - cf[i][j]).norm() / big;
                            assert!(e < 1e-9, "{arch} τ={tau} ω={wk}: closed form {e:e}");
                        }
                    }
                }
            }
        }
    }
}

/// The general law's hybrid parameters: eqs (16), (18) as printed, (15), (17) as corrected in
/// docs/seed-notes.md. Returns `[[h11, h12], [h21, h22]]`.
fn general_closed_form(n: &Novice, g: &HumanGains, tau: f64, s: C) -> [[C; 2]; 2] {
    let e = (-s * tau).exp();
    let gi = 1.0 / gn(n, s);
    let c = g.k_po + g.k_do * s;
    let d = gi * s + g.k_pn - e * e * g.k_fn * c;
    let h11 = c * (e * e * (s + g.k_pn) - gi * s - g.k_pn) / (s * d);
    let h12 = e * ((gi * s + g.k_pn) * g.k_fo - g.k_fn * c) / d;
    let h21 = -e * (s + g.k_pn - g.k_fn * c) / d;
    let h22 = g.k_fn * (1.0 - e * e * g.k_fo) * s / d;
    [[h11, h12], [h21, h22]]
}

/// Seed 000 eqs (15) and (17) exactly as printed.
fn printed_15_17(n: &Novice, g: &HumanGains, tau: f64, s: C) -> (C, C) {
    let e = (-s * tau).exp();
    let gi = 1.0 / gn(n, s);
    let c = g.k_po + g.k_do * s;
    let d = gi * s + g.k_pn - e * e * g.k_fn * c;
    let h11 = e * e * c * (1.0 - gi) / d;
    let h21 = -(s + g.k_pn - e * g.k_fn * c) / d;
    (h11, h21)
}

#[test]
fn general_law_eqs_16_18_and_corrected_15_17() {
    let n = Novice::default();
    for tau in TAUS {
        let sys = system(A::General, tau);
        for w in freqs() {
            let want = general_closed_form(&n, &GAINS, tau, jw(w));
            let h = sys.hybrid_at(jw(w)).unwrap();
            let e = mat_rel(&h, &want);
            assert!(e < 1e-9, "τ={tau} ω={w}: {e:e}");
        }
    }
}

#[test]
fn printed_eqs_15_17_agree_at_zero_delay_and_not_with_delay() {
    let n = Novice::default();
    for tau in TAUS {
        let sys = system(A::General, tau);
        let (mut e11, mut e21) = (0.0f64, 0.0f64);
        for w in freqs() {
            let h = sys.hybrid_at(jw(w)).unwrap();
            let (p11, p21) = printed_15_17(&n, &GAINS, tau, jw(w));
            e11 = e11.max(rel(h[(0, 0)], p11, 0.0));
            e21 = e21.max(rel(h[(1, 0)], p21, 0.0));
        }
        if tau == 0.0 {
            assert!(e11 < 1e-9 && e21 < 1e-9, "τ = 0: {e11:e} {e21:e}");
        } else {
            // the misplaced delay changes the parameters by order one
            assert!(e11 > 0.1 && e21 > 0.1, "τ = {tau}: {e11:e} {e21:e}");
        }
    }
}

#[test]
fn eq_19_zero_delay_unit_force_feedback() {
    let n = Novice::default();
    let g = HumanGains { k_fo: 1.0, ..GAINS };
    let sys = system_with(A::General, g, EST, n, 0.0);
    for w in freqs() {
        let s = jw(w);
        let gi = 1.0 / gn(&n, s);
        let c = g.k_po + g.k_do * s;
        let d = gi * s + g.k_pn - g.k_fn * c;
        let want = [
            [c * (1.0 - gi) / d, C::new(1.0, 0.0)],
            [-s * (1.0 - gi) / d - 1.0, C::new(0.0, 0.0)],
        ];
        let e = mat_rel(&sys.hybrid_at(s).unwrap(), &want);
        assert!(e < 1e-9, "ω={w}: {e:e}");
    }
}

/// Check `arch`'s hybrid matrix against `corrected` at every delay and frequency, and the
/// printed form `printed` at τ = 0 (and, when `differs`, its disagreement with delay).
fn check_case(
    arch: A,
    corrected: impl Fn(C, C) -> [[C; 2]; 2],
    printed: impl Fn(C, C) -> [[C; 2]; 2],
    differs: bool,
) {
    for tau in TAUS {
        let sys = system(arch, tau);
        let mut worst_printed = 0.0f64;
        for w in freqs() {
            let s = jw(w);
            let e_s = (-s * tau).exp();
            let h = sys.hybrid_at(s).unwrap();
            let e = mat_rel(&h, &corrected(s, e_s));
            assert!(e < 1e-9, "{arch} τ={tau} ω={w}: {e:e}");
            worst_printed = worst_printed.max(mat_rel(&h, &printed(s, e_s)));
        }
        if tau == 0.0 {
            assert!(
                worst_printed < 1e-9,
                "{arch} printed at τ = 0: {worst_printed:e}"
            );
        } else if differs {
            assert!(
                worst_printed > 0.1,
                "{arch} printed at τ={tau}: {worst_printed:e}"
            );
        }
    }
}

#[test]
fn eq_20_position_position() {
    let n = Novice::default();
    let (kpo, kdo) = (GAINS.k_po, GAINS.k_do);
    let z = C::new(0.0, 0.0);
    check_case(
        A::PP,
        |s, e| {
            let g = gn(&n, s);
            [[(kpo / s + kdo) * (e * e * g - 1.0), z], [-e * g, z]]
        },
        |s, e| {
            let g = gn(&n, s);
            [[e * e * (kpo / s + kdo) * (g - 1.0), z], [-g, z]]
        },
        true,
    );
}

#[test]
fn eq_21_position_force() {
    let n = Novice::default();
    let z = C::new(0.0, 0.0);
    check_case(
        A::PF,
        |s, e| [[z, e * GAINS.k_fo], [-e * gn(&n, s), z]],
        |s, e| [[z, e * GAINS.k_fo], [-gn(&n, s), z]],
        true,
    );
}

#[test]
fn eq_23_position_force_with_local_position_feedback() {
    let n = Novice::default();
    let z = C::new(0.0, 0.0);
    let kpn = GAINS.k_pn;
    let h21 = move |s: C| -(s + kpn) / (s / gn(&n, s) + kpn);
    check_case(
        A::PFP,
        |s, e| [[z, e * GAINS.k_fo], [e * h21(s), z]],
        |s, e| [[z, e * GAINS.k_fo], [h21(s), z]],
        true,
    );
}

#[test]
fn eq_25_three_channel() {
    let n = Novice::default();
    let z = C::new(0.0, 0.0);
    let (kfo, kpn, kfn) = (GAINS.k_fo, GAINS.k_pn, GAINS.k_fn);
    let den = move |s: C| s / gn(&n, s) + kpn;
    // corrected: h21 carries E; h22 = k_fn (1 − E² k_fo) s / den as eq. (18)
    check_case(
        A::PFPF,
        |s, e| {
            [
                [z, e * kfo],
                [
                    -e * (s + kpn) / den(s),
                    kfn * (1.0 - e * e * kfo) * s / den(s),
                ],
            ]
        },
        |s, e| {
            [
                [z, e * kfo],
                [-(s + kpn) / den(s), kfn * (1.0 - e * e * kfo) * s / den(s)],
            ]
        },
        true,
    );
    // eq. (25) prints h22 = k_fn (1 − E²) s / den: it is eq. (18) only for k_fo = 1
    let g1 = HumanGains { k_fo: 1.0, ..GAINS };
    for tau in TAUS {
        let sys = system_with(A::PFPF, g1, EST, n, tau);
        for w in freqs() {
            let s = jw(w);
            let e = (-s * tau).exp();
            let printed = kfn * (1.0 - e * e) * s / den(s);
            let h = sys.hybrid_at(s).unwrap();
            assert!(rel(h[(1, 1)], printed, 1e-12) < 1e-9, "τ={tau} ω={w}");
        }
    }
}

/// Terminated model-mediated transfers from the two-port: with `f_n = −Z_e ẋ_n`,
/// `Z_e = b_e + k_e/s`: `ẋ_n/ẋ_o = −h21/(1 − h22 Z_e)` and `f_n/f_h = −Z_e ẋ_n/(h11 ẋ_o)`
/// (h12 = 0).
fn terminated(h: &Mat<C>, env: &Environment, s: C) -> (C, C) {
    let ze = env.b_e + env.k_e / s;
    let vn_vo = -h[(1, 0)] / (1.0 - h[(1, 1)] * ze);
    let fn_fh = -ze * vn_vo / h[(0, 0)];
    (vn_vo, fn_fh)
}

#[test]
fn model_mediated_two_port_and_eqs_31_32() {
    let n = Novice::default();
    let env = Environment::default();
    let zh = |s: C| EST.b_e_hat * s + EST.k_e_hat;
    let ze = |s: C| env.b_e * s + env.k_e;
    for arch in [A::M, A::MP, A::MFP] {
        for tau in TAUS {
            let sys = system(arch, tau);
            let g = *sys.gains();
            let mut worst_printed = 0.0f64;
            for w in freqs() {
                let s = jw(w);
                let e = (-s * tau).exp();
                let h = sys.hybrid_at(s).unwrap();
                // the causal two-port: the operator feels the local model only
                assert!(h[(0, 1)].norm() < 1e-12, "{arch}: h12 = {}", h[(0, 1)]);
                assert!(rel(h[(0, 0)], -zh(s) / s, 0.0) < 1e-9);
                let (vn_vo, fn_fh) = terminated(&h, &env, s);
                // eq. (31) with the velocity-form law of eq. (8)
                let gs = gn(&n, s);
                let want31 =
                    (s + g.k_pn - g.k_fn * zh(s)) / (s + (g.k_pn - g.k_fn * ze(s)) * gs) * gs * e;
                let want32 = ze(s) / zh(s) * want31;
                assert!(rel(vn_vo, want31, 0.0) < 1e-9, "{arch} τ={tau} ω={w}");
                assert!(rel(fn_fh, want32, 0.0) < 1e-9, "{arch} τ={tau} ω={w}");
                // eqs (31), (32) as printed (position form)
                let p31 = (1.0 + g.k_pn - g.k_fn * zh(s)) / (1.0 + (g.k_pn - g.k_fn * ze(s)) * gs)
                    * gs
                    * e;
                let p32 = ze(s) / zh(s) * (1.0 + g.k_pn - g.k_fn * zh(s))
                    / (1.0 + g.k_pn - g.k_fn * ze(s))
                    * gs
                    * e;
                worst_printed = worst_printed
                    .max(rel(vn_vo, p31, 0.0))
                    .max(rel(fn_fh, p32, 0.0));
            }
            if arch == A::M {
                assert!(worst_printed < 1e-9, "M: {worst_printed:e}");
            } else {
                assert!(worst_printed > 0.1, "{arch}: {worst_printed:e}");
            }
        }
    }
}

#[test]
fn eq_34_steady_state_force_gain() {
    let op = Operator::default();
    for (k_e, k_pn, k_fn) in [
        (10.0, 2.0, 0.01),
        (400.0, 2.0, 0.01),
        (200.0, 0.5, 0.05),
        (10.0, 0.0, 0.05),
    ] {
        let env = Environment { k_e, b_e: 1.0 };
        let g = HumanGains {
            k_pn,
            k_fn,
            ..HumanGains::default()
        };
        let sys = system_with(A::MFP, g, EST, Novice::default(), 0.05);
        let dc = closed_loop_ss(&sys, &op, &env).unwrap().dcgain().unwrap();
        let out = |name: &str| {
            let i = teleop_model::closed_loop::CLOSED_LOOP_OUTPUTS
                .iter()
                .position(|x| *x == name)
                .unwrap();
            dc[(i, 0)]
        };
        let ratio = out("f_n") / out("f_h");
        let kh = EST.k_e_hat;
        let want = (k_e / kh) * (k_pn - k_fn * kh) / (k_pn - k_fn * k_e);
        assert!(
            (ratio - want).abs() < 1e-9 * want.abs(),
            "{ratio} vs {want}"
        );
        if k_pn == 0.0 {
            assert!(
                (ratio - 1.0).abs() < 1e-9,
                "k_pn = 0 gives unit gain: {ratio}"
            );
        }
        // the operator reaches the target: x_o = x_o*
        assert!((out("x_o") - 1.0).abs() < 1e-9);
    }
}

/// 2-norm of a complex 2 × 2 matrix: σ_max² = (‖S‖_F² + √(‖S‖_F⁴ − 4|det S|²))/2.
fn norm2x2(s: [[C; 2]; 2]) -> f64 {
    let f2: f64 = s.iter().flatten().map(|x| x.norm_sqr()).sum();
    let det = (s[0][0] * s[1][1] - s[0][1] * s[1][0]).norm();
    ((f2 + (f2 * f2 - 4.0 * det * det).max(0.0).sqrt()) / 2.0).sqrt()
}

/// `S = diag(1, −1)(H − I)(H + I)⁻¹`, seed 000 eq. (36).
fn scattering(h: [[C; 2]; 2]) -> [[C; 2]; 2] {
    let one = C::new(1.0, 0.0);
    let (a, b, c, d) = (h[0][0] + one, h[0][1], h[1][0], h[1][1] + one);
    let det = a * d - b * c;
    let inv = [[d / det, -b / det], [-c / det, a / det]];
    let hm = [[h[0][0] - one, h[0][1]], [h[1][0], h[1][1] - one]];
    let mut p = [[C::new(0.0, 0.0); 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            p[i][j] = hm[i][0] * inv[0][j] + hm[i][1] * inv[1][j];
        }
    }
    [[p[0][0], p[0][1]], [-p[1][0], -p[1][1]]]
}

#[test]
fn ideal_model_mediated_eq_33_has_unit_scattering_norm() {
    for tau in [0.0, 0.05, 0.25, 0.5, 1.0] {
        for w in freqs() {
            let s = jw(w);
            let h = [
                [C::new(0.0, 0.0), (s * tau).exp()],
                [-(-s * tau).exp(), C::new(0.0, 0.0)],
            ];
            let nrm = norm2x2(scattering(h));
            assert!((nrm - 1.0).abs() < 1e-12, "τ={tau} ω={w}: {nrm}");
        }
    }
    // a non-ideal hybrid matrix is not lossless: PF at τ = 0.25 s
    let sys = system(A::PF, 0.25);
    let h = sys.hybrid_at(jw(3.0)).unwrap();
    let hh = [[h[(0, 0)], h[(0, 1)]], [h[(1, 0)], h[(1, 1)]]];
    assert!((norm2x2(scattering(hh)) - 1.0).abs() > 1e-3);
}

#[test]
fn eq_33_is_the_terminated_model_mediated_diagram_with_an_ideal_novice() {
    // G_n → 1: a fast, stiff novice (G_n − 1 = O(1e-9) below 10 rad/s); exact estimate
    let fast = Novice {
        m_n: 1e-6,
        b_n: 1e3,
        k_n: 1e6,
    };
    let env = Environment::default();
    let exact = EnvironmentEstimate {
        k_e_hat: env.k_e,
        b_e_hat: env.b_e,
    };
    for tau in TAUS {
        let sys = system_with(A::MFP, GAINS, exact, fast, tau);
        for w in [0.05, 0.3, 1.0, 3.0, 10.0] {
            let s = jw(w);
            let e = (-s * tau).exp();
            let h = sys.hybrid_at(s).unwrap();
            let (vn_vo, fn_fh) = terminated(&h, &env, s);
            // ẋ_n = e^{−sτ} ẋ_o and f_n = e^{−sτ} f_h, i.e. f_h = e^{sτ} f_n: eq. (33)
            assert!(rel(vn_vo, e, 0.0) < 1e-6, "τ={tau} ω={w}: {vn_vo}");
            assert!(rel(fn_fh, e, 0.0) < 1e-6, "τ={tau} ω={w}: {fn_fh}");
            // but the causal two-port's h12 is 0, not e^{sτ}
            assert!(h[(0, 1)].norm() < 1e-12);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The closed loop

/// State order of the hand-built loop: `[x_o, v_o, x_a, x_ν, x_n, ẋ_n]` (seed 000 eq. (44)).
const HAND_STATES: [&str; 6] = ["x_o", "v_o", "x_a", "x_nu", "x_n", "v_n"];

/// The loop's delay-differential matrices by hand, seed 000 eqs (3)–(12) and (37)–(46) with the
/// haptic-device force f_h sent to the novice (docs/seed-notes.md): returns `[A₀, A_τ, A_2τ]` in the
/// state order [`HAND_STATES`]. At τ = 0 the loop's A is their sum (eq. (44) with f_h).
fn hand_loop(sys: &HumanTeleop, op: &Operator, env: &Environment) -> [Mat<f64>; 3] {
    let g = sys.gains();
    let n = sys.novice();
    let mut m = [Mat::zeros(6, 6), Mat::zeros(6, 6), Mat::zeros(6, 6)];
    let (xo, vo, xa, xnu, xn, vn) = (0, 1, 2, 3, 4, 5);
    // f_h(t) as rows over the states at delays 0 and τ
    let mut fh = [[0.0; 6]; 2];
    if let Some(e) = sys.estimate() {
        fh[0][xo] = -e.k_e_hat;
        fh[0][vo] = -e.b_e_hat;
    } else {
        fh[0][xo] = -g.k_po;
        fh[0][vo] = -g.k_do;
        fh[1][xn] = g.k_po - g.k_fo * env.k_e;
        fh[1][vn] = g.k_do - g.k_fo * env.b_e;
    }
    // operator
    m[0][(xo, vo)] = 1.0;
    m[0][(vo, xo)] = -op.k_o1 / op.m_o;
    m[0][(vo, vo)] = -(op.b_o + op.k_o2) / op.m_o;
    m[0][(vo, xa)] = op.k_a / op.m_o;
    m[0][(xa, xo)] = -1.0;
    for (d, row) in fh.iter().enumerate() {
        for j in 0..6 {
            m[d][(vo, j)] += row[j] / op.m_o;
        }
    }
    // virtual tool ẋ_ν = v_o(t−τ) + k_pn (x_o(t−τ) − x_n) + k_fn (f_h(t−τ) − f_n)
    let mut xdot = [[0.0; 6]; 3];
    xdot[1][vo] = 1.0;
    xdot[1][xo] = g.k_pn;
    xdot[0][xn] = -g.k_pn + g.k_fn * env.k_e;
    xdot[0][vn] = g.k_fn * env.b_e;
    for (d, row) in fh.iter().enumerate() {
        for j in 0..6 {
            xdot[d + 1][j] += g.k_fn * row[j];
        }
    }
    // novice m_n v̇_n = k_n (x_ν − x_n) − b_n v_n + b_n ẋ_ν
    m[0][(xn, vn)] = 1.0;
    m[0][(vn, xnu)] = n.k_n / n.m_n;
    m[0][(vn, xn)] = -n.k_n / n.m_n;
    m[0][(vn, vn)] = -n.b_n / n.m_n;
    for d in 0..3 {
        for j in 0..6 {
            m[d][(xnu, j)] += xdot[d][j];
            m[d][(vn, j)] += n.b_n / n.m_n * xdot[d][j];
        }
    }
    m
}

/// The loop's characteristic polynomial at τ = 0 by hand (Laplace domain, seed 000 eqs (1)–(8)):
/// with `P_o = m_o s³ + (b_o + k_o2) s² + k_o1 s + k_a`, `N = m_n s² + b_n s + k_n`,
/// `B = b_n s + k_n`, `C = k_po + k_do s`, `Z = b_e s + k_e`:
///
/// general: `Δ = (P_o + s C)(s N + B (k_pn − k_fn (C + (1 − k_fo) Z))) − s (C − k_fo Z) B (s + k_pn − k_fn C)`;
/// model-mediated (`Ẑ = b̂_e s + k̂_e`): `Δ = (P_o + s Ẑ)(s N + B (k_pn − k_fn Z))`.
fn hand_charpoly(sys: &HumanTeleop, op: &Operator, env: &Environment) -> Poly {
    let g = sys.gains();
    let n = sys.novice();
    let p = |c: &[f64]| Poly::new(c.to_vec()).unwrap();
    let s = p(&[1.0, 0.0]);
    let po = p(&[op.m_o, op.b_o + op.k_o2, op.k_o1, op.k_a]);
    let nn = p(&[n.m_n, n.b_n, n.k_n]);
    let bb = p(&[n.b_n, n.k_n]);
    let zz = p(&[env.b_e, env.k_e]);
    let kpn = Poly::constant(g.k_pn);
    let sn = s.mul(&nn);
    if let Some(e) = sys.estimate() {
        let zh = p(&[e.b_e_hat, e.k_e_hat]);
        let left = po.add(&s.mul(&zh));
        let right = sn.add(&bb.mul(&kpn.sub(&zz.scale(g.k_fn))));
        return left.mul(&right);
    }
    let cc = p(&[g.k_do, g.k_po]);
    let left = po.add(&s.mul(&cc));
    let inner = cc.add(&zz.scale(1.0 - g.k_fo)).scale(g.k_fn);
    let right = sn.add(&bb.mul(&kpn.sub(&inner)));
    let cross = s
        .mul(&cc.sub(&zz.scale(g.k_fo)))
        .mul(&bb)
        .mul(&s.add(&kpn).sub(&cc.scale(g.k_fn)));
    left.mul(&right).sub(&cross)
}

/// Each pole of `got` matched to the nearest of `want` (both length n): the largest distance
/// relative to `max(|λ|, 1)`.
fn match_poles(got: &[C], want: &[C]) -> f64 {
    assert_eq!(got.len(), want.len());
    let mut used = vec![false; want.len()];
    let mut worst = 0.0f64;
    for g in got {
        let (k, d) = want
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, w)| (k, (g - w).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        used[k] = true;
        worst = worst.max(d / want[k].norm().max(1.0));
    }
    worst
}

/// Permutation of the loop's states into [`HAND_STATES`] order.
fn state_perm(names: &[String]) -> Vec<usize> {
    HAND_STATES
        .iter()
        .map(|h| {
            names
                .iter()
                .position(|n| n == h)
                .unwrap_or_else(|| panic!("{h} in {names:?}"))
        })
        .collect()
}

fn permuted(a: &Mat<f64>, perm: &[usize]) -> Mat<f64> {
    Mat::from_fn(perm.len(), perm.len(), |i, j| a[(perm[i], perm[j])])
}

#[test]
fn closed_loop_poles_match_hand_built_state_space_and_charpoly() {
    let op = Operator::default();
    for env in [
        Environment::default(),
        Environment {
            k_e: 400.0,
            b_e: 2.0,
        },
    ] {
        for arch in A::ALL {
            let sys = system(arch, 0.25);
            let cl = closed_loop_ss(&sys, &op, &env).unwrap();
            assert_eq!(cl.nstates(), 6);
            let [a0, a1, a2] = hand_loop(&sys, &op, &env);
            let hand = &a0 + &a1 + &a2;
            // the loop's A equals the hand-built one up to the state order
            let perm = state_perm(cl.state_names());
            let got = permuted(cl.a(), &perm);
            let diff = teleop_lti::linalg::max_abs((&got - &hand).as_ref());
            assert!(
                diff < 1e-12 * teleop_lti::linalg::max_abs(hand.as_ref()),
                "{arch}: {diff:e}"
            );
            // eigenvalues of the hand-built matrix, computed independently of the diagram
            let want = Ss::new(
                hand.clone(),
                Mat::zeros(6, 0),
                Mat::zeros(0, 6),
                Mat::zeros(0, 0),
                TimeDomain::Continuous,
            )
            .unwrap()
            .poles()
            .unwrap();
            let res = closed_loop_poles(&sys, &op, &env).unwrap();
            let e = match_poles(&res.poles, &want);
            assert!(e < 1e-8, "{arch}: poles differ by {e:e}");
            // the poles are roots of the hand-derived characteristic polynomial
            let cp = hand_charpoly(&sys, &op, &env);
            assert_eq!(cp.degree(), 6);
            assert!((cp.leading() - op.m_o * sys.novice().m_n).abs() < 1e-15);
            for p in &res.poles {
                let scale: f64 = cp
                    .coeffs()
                    .iter()
                    .rev()
                    .enumerate()
                    .map(|(k, c)| c.abs() * p.norm().max(1.0).powi(k as i32))
                    .sum();
                let r = cp.eval(*p).norm() / scale;
                assert!(r < 1e-11, "{arch}: Δ({p}) residual {r:e}");
            }
            let roots = cp.roots().unwrap();
            assert!(match_poles(&res.poles, &roots) < 1e-8, "{arch}: roots of Δ");
        }
    }
}

#[test]
fn neutral_modes_and_verdicts() {
    let op = Operator::default();
    let env = Environment::default();
    for (arch, verdict, neutral) in [
        (A::PP, Stability::Unstable, true),
        (A::PF, Stability::Marginal, true),
        (A::M, Stability::Marginal, true),
        (A::PFP, Stability::Stable, false),
        (A::PFPF, Stability::Stable, false),
        (A::General, Stability::Stable, false),
        (A::MP, Stability::Stable, false),
        (A::MFP, Stability::Stable, false),
    ] {
        let r = closed_loop_poles(&system(arch, 0.0), &op, &env).unwrap();
        assert_eq!(r.stable, verdict, "{arch}: {:?}", r.poles);
        assert_eq!(
            !r.neutral_modes.is_empty(),
            neutral,
            "{arch}: {:?}",
            r.poles
        );
        if neutral {
            // k_pn = k_fn = 0: x_ν − x_o is conserved, an exact zero eigenvalue
            assert_eq!(r.neutral_modes.len(), 1);
            assert!(
                r.neutral_modes[0].norm() < 1e-10,
                "{arch}: {:?}",
                r.neutral_modes
            );
        }
        assert!(r.tolerance > 0.0 && r.tolerance < 1e-4);
    }
}

#[test]
fn table_one_operator_alone_is_unstable() {
    let op = Operator::default();
    let poles = operator_block(&op).unwrap().poles().unwrap();
    let den = Poly::new(vec![0.1, 80.1, 0.01, 100.0]).unwrap();
    assert!(match_poles(&poles, &den.roots().unwrap()) < 1e-10);
    let rhp: Vec<&C> = poles.iter().filter(|p| p.re > 0.0).collect();
    assert_eq!(rhp.len(), 2, "{poles:?}");
    for p in rhp {
        assert!(
            (p.re - 7.17e-4).abs() < 1e-5 && (p.im.abs() - 1.117).abs() < 1e-3,
            "{p}"
        );
    }
    // Routh: a₂ a₁ = 80.1 · 0.01 < a₃ a₀ = 0.1 · 100
    assert!((op.b_o + op.k_o2) * op.k_o1 < op.m_o * op.k_a);
}

#[test]
fn zero_delay_stability_does_not_depend_on_k_fn() {
    let op = Operator::default();
    let env = Environment::default();
    // h21's poles (the minimal h21 of the two-port at τ = 0) for any k_fo
    let h21_poles = |k_fn: f64, k_fo: f64| {
        let g = HumanGains {
            k_fn,
            k_fo,
            ..GAINS
        };
        let tp = system_with(A::PFPF, g, EST, Novice::default(), 0.0)
            .two_port()
            .unwrap();
        let ss = tp.inner().select(&[0], &[1]).unwrap();
        ss.minreal(0.0).unwrap().poles().unwrap()
    };
    let ref_h21 = h21_poles(0.0, 0.8);
    assert_eq!(ref_h21.len(), 3, "{ref_h21:?}");
    // the closed loop with unit force feedback
    let cl_poles = |k_fn: f64, k_fo: f64| {
        let g = HumanGains {
            k_fn,
            k_fo,
            ..GAINS
        };
        closed_loop_poles(
            &system_with(A::PFPF, g, EST, Novice::default(), 0.0),
            &op,
            &env,
        )
        .unwrap()
    };
    let ref_cl = cl_poles(0.0, 1.0);
    for k_fn in [0.01, 0.1, 1.0, 10.0] {
        assert!(
            match_poles(&h21_poles(k_fn, 0.8), &ref_h21) < 1e-8,
            "k_fn={k_fn}"
        );
        let r = cl_poles(k_fn, 1.0);
        assert_eq!(r.stable, ref_cl.stable);
        assert!(match_poles(&r.poles, &ref_cl.poles) < 1e-8, "k_fn={k_fn}");
    }
    // with k_fo ≠ 1 the environment sees k_fn through h22 and the loop's poles move
    let a = cl_poles(0.0, 0.5);
    let b = cl_poles(1.0, 0.5);
    assert!(match_poles(&a.poles, &b.poles) > 1e-3);
}

#[test]
fn eq_35_routh_hurwitz_against_the_poles_of_h21() {
    let mut checked = [0usize; 2];
    for (m_n, b_n, k_n) in [
        (0.02, 0.275, 1.0),
        (0.02, 0.01, 1.0),
        (0.5, 0.05, 4.0),
        (0.1, 1.0, 10.0),
    ] {
        for k_pn in [0.0, 0.5, 2.0, 10.0, 50.0] {
            let nov = Novice { m_n, b_n, k_n };
            let rh = routh_hurwitz_h21(&nov, k_pn).unwrap();
            let want = b_n * (k_n + k_pn * b_n) - m_n * k_pn * k_n;
            assert!((rh.value - want).abs() <= 1e-14 * want.abs().max(1.0));
            let g = HumanGains { k_pn, ..GAINS };
            let tp = system_with(A::PFPF, g, EST, nov, 0.0).two_port().unwrap();
            let h21 = tp.inner().select(&[0], &[1]).unwrap().minreal(0.0).unwrap();
            let poles = h21.poles().unwrap();
            let stable = poles.iter().all(|p| p.re < 0.0);
            assert_eq!(
                stable, rh.holds,
                "m_n={m_n} b_n={b_n} k_n={k_n} k_pn={k_pn}: {poles:?}"
            );
            // the poles are the roots of m_n s³ + b_n s² + (k_n + k_pn b_n) s + k_pn k_n
            // (for k_pn = 0 the root at 0 cancels: G_n's denominator)
            let den = if k_pn == 0.0 {
                Poly::new(vec![m_n, b_n, k_n]).unwrap()
            } else {
                Poly::new(vec![m_n, b_n, k_n + k_pn * b_n, k_pn * k_n]).unwrap()
            };
            assert!(match_poles(&poles, &den.roots().unwrap()) < 1e-8);
            checked[rh.holds as usize] += 1;
        }
    }
    assert!(
        checked[0] > 0 && checked[1] > 0,
        "both outcomes exercised: {checked:?}"
    );
    assert!(routh_hurwitz_h21(&Novice::default(), -1.0).is_err());
}

// ---------------------------------------------------------------------------------------------
// Delay-differential form and eq. (47)

#[test]
fn delay_differential_form_of_the_loop_is_corrected_eq_46() {
    let op = Operator::default();
    let env = Environment {
        k_e: 200.0,
        b_e: 1.0,
    };
    let tau = 0.05;
    for arch in A::ALL {
        let sys = system(arch, tau);
        let cl = closed_loop(&sys, &op, &env).unwrap();
        let form = DelayDifferentialForm::from_delay_ss(&cl).unwrap();
        let hand = hand_loop(&sys, &op, &env);
        let perm = state_perm(cl.inner().state_names());
        let scale = teleop_lti::linalg::max_abs(hand[0].as_ref());
        let close = |a: &Mat<f64>, b: &Mat<f64>| {
            teleop_lti::linalg::max_abs((permuted(a, &perm) - b).as_ref()) <= 1e-12 * scale
        };
        assert!(close(&form.a0, &hand[0]), "{arch}: A0");
        for (k, want) in hand.iter().enumerate().skip(1) {
            let term = form
                .terms
                .iter()
                .find(|t| (t.delay - k as f64 * tau).abs() < 1e-15);
            match term {
                Some(t) => assert!(close(&t.a, want), "{arch}: A_{k}"),
                None => assert!(
                    teleop_lti::linalg::max_abs(want.as_ref()) == 0.0,
                    "{arch}: missing A_{k}"
                ),
            }
        }
        assert!(form
            .terms
            .iter()
            .all(|t| [tau, 2.0 * tau].iter().any(|d| (t.delay - d).abs() < 1e-15)));
        // the form's transfer function is the delay system's
        for s in [C::new(0.0, 0.7), C::new(0.0, 9.0), C::new(0.4, 2.5)] {
            let h = cl.eval(s).unwrap();
            let f = form.eval(s).unwrap();
            for i in 0..h.nrows() {
                assert!(
                    rel(f[(i, 0)], h[(i, 0)], 1e-9) < 1e-9,
                    "{arch} s={s} out {i}"
                );
            }
        }
        // eq. (47) for the hand-built matrices: conservative, fails here
        let di = delay_independent(&form).unwrap();
        let want = log_norm_2(&hand[0]).unwrap()
            + spectral_norm(&hand[1]).unwrap()
            + spectral_norm(&hand[2]).unwrap();
        assert!(
            (di.value - want).abs() < 1e-9 * want.abs().max(1.0),
            "{arch}"
        );
        assert!(!di.holds && di.value > 0.0, "{arch}: {}", di.value);
    }
}

/// `ẋ = A x + B w`, `z = C x + D₂₂ w` with the given delays, as a DelaySs (no external ports
/// beyond one input u on the state and the state as output).
fn dde_system(
    a: &[Vec<f64>],
    bw: &[Vec<f64>],
    cz: &[Vec<f64>],
    d22: &[Vec<f64>],
    taus: Vec<f64>,
) -> DelaySs {
    let n = a.len();
    let k = taus.len();
    // inputs [u; w], outputs [y; z]
    let b: Vec<Vec<f64>> = (0..n)
        .map(|i| std::iter::once(1.0).chain(bw[i].iter().copied()).collect())
        .collect();
    let mut c: Vec<Vec<f64>> = vec![(0..n).map(|j| if j == 0 { 1.0 } else { 0.0 }).collect()];
    c.extend(cz.iter().cloned());
    let mut d: Vec<Vec<f64>> = vec![vec![0.0; 1 + k]];
    for r in d22 {
        d.push(std::iter::once(0.0).chain(r.iter().copied()).collect());
    }
    let inner = Ss::from_rows(a, &b, &c, &d, TimeDomain::Continuous).unwrap();
    DelaySs::new(inner, taus).unwrap()
}

#[test]
fn delay_differential_form_analytic_cases_and_eq_47() {
    // ẋ = −a x + b x(t − τ): μ = −a, ‖A₁‖ = |b|; eq. (47) holds iff a > |b|
    for (a, b, holds) in [(2.0, 1.5, true), (2.0, -1.5, true), (1.0, 1.5, false)] {
        let sys = dde_system(
            &[vec![-a]],
            &[vec![b]],
            &[vec![1.0]],
            &[vec![0.0]],
            vec![0.3],
        );
        let f = DelayDifferentialForm::from_delay_ss(&sys).unwrap();
        assert_eq!(f.a0[(0, 0)], -a);
        assert_eq!(f.terms.len(), 1);
        assert_eq!((f.terms[0].delay, f.terms[0].a[(0, 0)]), (0.3, b));
        let di = delay_independent(&f).unwrap();
        assert!((di.value - (-a + b.abs())).abs() < 1e-14);
        assert_eq!(di.holds, holds);
    }
    // two channels in a chain through the delay-to-delay feedthrough: z₁ = x₁, z₂ = x₂ + 3 w₁,
    // ẋ₁ = −x₁ + w₂: w₂(t) = x₂(t − τ₂) + 3 x₁(t − τ₁ − τ₂)
    let sys = dde_system(
        &[vec![-1.0, 0.0], vec![0.0, -2.0]],
        &[vec![0.0, 1.0], vec![0.0, 0.0]],
        &[vec![1.0, 0.0], vec![0.0, 1.0]],
        &[vec![0.0, 0.0], vec![3.0, 0.0]],
        vec![0.1, 0.4],
    );
    let f = DelayDifferentialForm::from_delay_ss(&sys).unwrap();
    let delays: Vec<f64> = f.terms.iter().map(|t| t.delay).collect();
    assert_eq!(delays.len(), 2, "{delays:?}");
    assert!((delays[0] - 0.4).abs() < 1e-15 && (delays[1] - 0.5).abs() < 1e-15);
    assert_eq!(f.terms[0].a[(0, 1)], 1.0);
    assert_eq!(f.terms[1].a[(0, 0)], 3.0);
    for s in [C::new(0.0, 1.0), C::new(0.5, -3.0)] {
        let (h, g) = (sys.eval(s).unwrap(), f.eval(s).unwrap());
        assert!(rel(g[(0, 0)], h[(0, 0)], 1e-12) < 1e-12);
    }
    // a loop of channels through feedthrough, z = x + 0.5 w: neutral type, rejected
    let neutral = dde_system(
        &[vec![-1.0]],
        &[vec![1.0]],
        &[vec![1.0]],
        &[vec![0.5]],
        vec![0.2],
    );
    let e = DelayDifferentialForm::from_delay_ss(&neutral)
        .unwrap_err()
        .to_string();
    assert!(e.contains("neutral"), "{e}");
    // sampled systems are rejected
    let samp = Ss::from_rows(
        &[vec![0.5]],
        &[vec![1.0]],
        &[vec![1.0]],
        &[],
        TimeDomain::Discrete(0.1),
    )
    .unwrap();
    assert!(DelayDifferentialForm::from_delay_ss(&DelaySs::new(samp, vec![0.2]).unwrap()).is_err());
}

#[test]
fn log_norm_and_spectral_norm() {
    // μ₂ of a non-normal stable matrix can be positive: [[−1, 10], [0, −1]] → −1 + 5
    let a = Mat::from_fn(2, 2, |i, j| [[-1.0, 10.0], [0.0, -1.0]][i][j]);
    assert!((log_norm_2(&a).unwrap() - 4.0).abs() < 1e-13);
    // ‖[[3, 0], [4, 0]]‖₂ = 5
    let b = Mat::from_fn(2, 2, |i, j| [[3.0, 0.0], [4.0, 0.0]][i][j]);
    assert!((spectral_norm(&b).unwrap() - 5.0).abs() < 1e-13);
    assert!(log_norm_2(&Mat::zeros(2, 3)).is_err());
}

#[test]
fn bad_parameters_are_rejected_with_their_key() {
    let n = Novice::default();
    let e = HumanTeleop::new(A::PF, n, gains_for(A::PF, GAINS), None, -0.1).unwrap_err();
    assert!(e.to_string().contains("tau"), "{e}");
    let e = HumanTeleop::new(A::PF, n, gains_for(A::PF, GAINS), None, f64::NAN).unwrap_err();
    assert!(
        e.to_string().contains("tau") && e.to_string().contains("finite"),
        "{e}"
    );
    let e = HumanTeleop::new(A::M, n, HumanGains::default(), None, 0.0).unwrap_err();
    assert!(e.to_string().contains("estimate"), "{e}");
    let e = HumanTeleop::new(A::PF, n, GAINS, None, 0.0).unwrap_err();
    assert!(e.to_string().contains("gains.k_po"), "{e}");
    let bad = Novice { m_n: -1.0, ..n };
    let e = HumanTeleop::new(A::PF, bad, gains_for(A::PF, GAINS), None, 0.0).unwrap_err();
    assert!(e.to_string().contains("novice.m_n"), "{e}");
    let bad_est = EnvironmentEstimate {
        k_e_hat: -1.0,
        b_e_hat: 0.0,
    };
    let e = HumanTeleop::new(A::M, n, HumanGains::default(), Some(bad_est), 0.0).unwrap_err();
    assert!(e.to_string().contains("estimate.k_e_hat"), "{e}");
    assert!(system(A::PF, 0.1).with_delay(-1.0).is_err());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Random gains, novice, estimate and delay: the diagram's hybrid matrix equals the block
    /// equations' for every architecture at a random frequency in 1–100 rad/s.
    #[test]
    fn random_parameters_match_block_equations(
        k_po in 0.0f64..200.0, k_do in 0.0f64..20.0, k_fo in 0.0f64..2.0,
        k_pn in 0.0f64..10.0, k_fn in 0.0f64..0.1,
        m_n in 0.005f64..0.5, b_n in 0.01f64..2.0, k_n in 0.1f64..20.0,
        k_e_hat in 0.0f64..500.0, b_e_hat in 0.0f64..5.0,
        tau in 0.0f64..0.5, lw in 0.0f64..2.0,
    ) {
        let g = HumanGains { k_po, k_do, k_fo, k_pn, k_fn };
        let est = EnvironmentEstimate { k_e_hat, b_e_hat };
        let nov = Novice { m_n, b_n, k_n };
        let s = jw(10f64.powf(lw));
        for arch in A::ALL {
            let sys = system_with(arch, g, est, nov, tau);
            let want = hybrid_from_blocks(&sys, s);
            let e = mat_rel(&sys.hybrid_at(s).unwrap(), &want);
            proptest::prop_assert!(e < 1e-9, "{} τ={} s={}: {:e}", arch, tau, s, e);
        }
    }
}

/// §II-C after eq. (19): "with very large operator gains k_po and k_do, h21 → 0 and
/// h11 → (G_n − 1)/(k_fn G_n)". From eqs (15)–(17) at τ = 0, `C = k_po + k_do s → ∞` gives
/// instead `h21 → −1` (the ideal value) and `h11 → (1 − G_n)/(k_fn G_n)` (the opposite sign);
/// the diagram agrees with the limits derived here.
#[test]
fn large_operator_gains_limit_of_section_2c() {
    let n = Novice::default();
    let g = HumanGains {
        k_po: 1e7,
        k_do: 1e6,
        ..GAINS
    };
    let sys = system_with(A::General, g, EST, n, 0.0);
    for w in [0.3, 1.0, 3.0, 10.0] {
        let s = jw(w);
        let gs = gn(&n, s);
        let h = sys.hybrid_at(s).unwrap();
        let h11 = (1.0 - gs) / (g.k_fn * gs);
        assert!(
            rel(h[(0, 0)], h11, 0.0) < 1e-4,
            "ω={w}: {} vs {h11}",
            h[(0, 0)]
        );
        assert!(
            rel(h[(1, 0)], C::new(-1.0, 0.0), 0.0) < 1e-4,
            "ω={w}: {}",
            h[(1, 0)]
        );
        // the printed limit has the opposite sign
        assert!(rel(h[(0, 0)], -h11, 0.0) > 1.0);
    }
}
