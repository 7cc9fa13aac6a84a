//! The shipped delayed examples get a proved verdict at their delay (stability switching), and it
//! agrees with two independent checks: the delay margin of the same loop, and the root count of
//! the loop with every delay channel replaced by a high-order Padé approximant (written here).

use faer::Mat;
use std::path::PathBuf;
use teleop_lti::{pade_ss, DelaySs};
use teleop_model::analysis::{analyze, scenario_closed_loop, AnalysisOptions, VerdictMethod};
use teleop_model::closed_loop::Stability;
use teleop_model::Scenario;

fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Scenario::parse(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// The eigenvalues of the autonomous loop of `sys` (external inputs at zero) with the delay
/// `e^{−sτ_i}` of channel `i` replaced by its `[N/N]` Padé approximant `ξ' = A_p ξ + b_p z_i`,
/// `w_i = c_p ξ + d_p z_i`. With `z = C₂x + D₂₂w` the algebraic loop is
/// `(I − D_p D₂₂) w = C_p ξ + D_p C₂ x`.
fn pade_loop_eigenvalues(sys: &DelaySs, order: usize) -> Vec<teleop_lti::Complex64> {
    let inner = sys.inner();
    let (a, b, c, d) = (inner.a(), inner.b(), inner.c(), inner.d());
    let (n, m, p, k) = (sys.nstates(), sys.ninputs(), sys.noutputs(), sys.ndelays());
    let pades: Vec<_> = sys
        .delays()
        .iter()
        .map(|&t| pade_ss(t, order).unwrap())
        .collect();
    let np: usize = pades.iter().map(|q| q.nstates()).sum();
    let nt = n + np;
    // block-diagonal Padé realisation
    let mut ap = Mat::<f64>::zeros(np, np);
    let mut bp = Mat::<f64>::zeros(np, k);
    let mut cp = Mat::<f64>::zeros(k, np);
    let mut dp = Mat::<f64>::zeros(k, k);
    let mut off = 0;
    for (i, q) in pades.iter().enumerate() {
        let r = q.nstates();
        for jj in 0..r {
            for ii in 0..r {
                ap[(off + ii, off + jj)] = q.a()[(ii, jj)];
            }
            bp[(off + jj, i)] = q.b()[(jj, 0)];
            cp[(i, off + jj)] = q.c()[(0, jj)];
        }
        dp[(i, i)] = q.d()[(0, 0)];
        off += r;
    }
    let c2 = Mat::from_fn(k, n, |i, j| c[(p + i, j)]);
    let d22 = Mat::from_fn(k, k, |i, j| d[(p + i, m + j)]);
    let b2 = Mat::from_fn(n, k, |i, j| b[(i, m + j)]);
    // w = L [x; ξ] with L = (I − D_p D₂₂)⁻¹ [D_p C₂, C_p]
    let lhs = Mat::<f64>::identity(k, k) - &dp * &d22;
    let rhs = Mat::from_fn(k, nt, |i, j| {
        if j < n {
            (&dp * &c2)[(i, j)]
        } else {
            cp[(i, j - n)]
        }
    });
    let l = teleop_lti::linalg::solve(lhs.as_ref(), rhs.as_ref(), "I - Dp D22").unwrap();
    // z = C₂ x + D₂₂ w = [C₂, 0] + D₂₂ L
    let z = Mat::from_fn(k, nt, |i, j| if j < n { c2[(i, j)] } else { 0.0 }) + &d22 * &l;
    let mut big = Mat::<f64>::zeros(nt, nt);
    let bw = &b2 * &l;
    let bz = &bp * &z;
    for j in 0..nt {
        for i in 0..n {
            big[(i, j)] = if j < n { a[(i, j)] } else { 0.0 } + bw[(i, j)];
        }
        for i in 0..np {
            big[(n + i, j)] = if j >= n { ap[(i, j - n)] } else { 0.0 } + bz[(i, j)];
        }
    }
    teleop_lti::linalg::eigenvalues(big.as_ref()).unwrap()
}

#[test]
fn hardening_class2_delayed_examples_have_a_proved_verdict_confirmed_independently() {
    for (name, want) in [
        ("human_general.toml", Stability::Stable),
        ("human_m.toml", Stability::Marginal),
        ("human_mp.toml", Stability::Stable),
        ("human_mfp.toml", Stability::Stable),
        ("robot_peb_delay.toml", Stability::Stable),
        ("human_pfpf_delay.toml", Stability::Stable),
    ] {
        let s = scenario(name);
        let tau = s.channel.delay;
        let r = analyze(&s, &AnalysisOptions::default()).unwrap();
        let cl = r.closed_loop.as_ref().unwrap();
        assert_eq!(
            cl.basis.method,
            Some(VerdictMethod::StabilitySwitching),
            "{name}: {:?}",
            cl.basis
        );
        assert_eq!(cl.stability, want, "{name}");
        // (1) the delay margin of the same run: the verdict at τ below it is the zero-delay one
        let dm = r.delay_margin.as_ref().unwrap();
        if let Some(m) = dm.margin {
            assert!(m > tau, "{name}: margin {m} vs τ = {tau}");
            let next = cl.basis.next_crossing.unwrap().0;
            assert!((next - m).abs() <= 1e-9 * m, "{name}: {next} vs {m}");
        }
        assert_eq!(cl.zero_delay.stable, want, "{name}");
        assert!(cl.basis.crossings_below.is_empty(), "{name}");
        // (2) a Padé [10/10] approximation of every channel delay: no root to the right beyond
        // the neutral-mode tolerance, and a root at 0 exactly when the verdict is marginal
        let closed = scenario_closed_loop(&s).unwrap().unwrap();
        let ev = pade_loop_eigenvalues(&closed, 10);
        let scale = ev.iter().map(|e| e.norm()).fold(1.0, f64::max);
        let tol = 1e-8 * scale;
        let unstable: Vec<_> = ev.iter().filter(|e| e.re > tol).collect();
        assert!(unstable.is_empty(), "{name}: Padé roots {unstable:?}");
        let at_zero = ev.iter().filter(|e| e.norm() <= tol).count();
        assert_eq!(at_zero > 0, want == Stability::Marginal, "{name}: {ev:?}");
    }
}

#[test]
fn hardening_class2_above_the_margin_the_verdict_is_unstable_and_pade_agrees() {
    // robot_peb_delay.toml has its first crossing at τ ≈ 0.0485 s: at 0.06 s one pair is in
    // the right half-plane, by the switching count and by the Padé loop
    let mut s = scenario("robot_peb_delay.toml");
    s.channel.delay = 0.06;
    let r = analyze(&s, &AnalysisOptions::default()).unwrap();
    let cl = r.closed_loop.as_ref().unwrap();
    assert_eq!(cl.basis.method, Some(VerdictMethod::StabilitySwitching));
    assert_eq!(cl.stability, Stability::Unstable);
    assert_eq!(cl.basis.crossings_below.len(), 1);
    assert!(cl.basis.crossings_below[0].2 > 0.0);
    let closed = scenario_closed_loop(&s).unwrap().unwrap();
    let ev = pade_loop_eigenvalues(&closed, 10);
    let rhp = ev.iter().filter(|e| e.re > 0.0).count();
    assert_eq!(rhp, 2, "{ev:?}");
}

#[test]
fn hardening_class2_robot_peb_restabilises_between_its_second_and_third_crossings() {
    // beyond the delay margin (0.0485 s) the pair crosses back at 0.0774 s: stable again at
    // 0.1 s (the next crossing is at 0.146 s), by switching and by the Padé loop
    let mut s = scenario("robot_peb_delay.toml");
    s.channel.delay = 0.1;
    let r = analyze(&s, &AnalysisOptions::default()).unwrap();
    let cl = r.closed_loop.as_ref().unwrap();
    assert_eq!(cl.basis.method, Some(VerdictMethod::StabilitySwitching));
    assert_eq!(cl.stability, Stability::Stable);
    let dirs: Vec<f64> = cl
        .basis
        .crossings_below
        .iter()
        .map(|c| c.2.signum())
        .collect();
    assert_eq!(dirs, vec![1.0, -1.0]);
    let closed = scenario_closed_loop(&s).unwrap().unwrap();
    let ev = pade_loop_eigenvalues(&closed, 10);
    assert!(ev.iter().all(|e| e.re < 0.0), "{ev:?}");
}
