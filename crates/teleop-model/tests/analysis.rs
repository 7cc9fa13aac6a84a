//! The scenario analysis of `teleop analyze`, checked against independent computations: the
//! delay margin against the collocation spectrum just below and above it and against a direct
//! time simulation of the delayed loop; the terminated direct-force-reflection loop against a
//! hand-built state space; seed 002's sampled-PEB trade-off.

use num_complex::Complex64 as C64;
use std::path::PathBuf;
use teleop_lti::dde::SpectrumOptions;
use teleop_lti::sim::History;
use teleop_lti::{linalg, Mat};
use teleop_model::analysis::{analyze, AnalysisOptions};
use teleop_model::closed_loop::{closed_loop, Stability};
use teleop_model::{HumanTeleop, Scenario};

fn example(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    Scenario::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn coarse() -> AnalysisOptions {
    let mut o = AnalysisOptions::default();
    o.w = Some(teleop_model::scenario::log_grid(0.01, 1000.0, 60));
    o
}

fn human_system(s: &Scenario, tau: f64) -> HumanTeleop {
    HumanTeleop::new(
        s.architecture.parse().unwrap(),
        s.novice.unwrap(),
        s.gains.unwrap_or_default().to_gains(),
        s.estimate,
        tau,
    )
    .unwrap()
}

/// Peak |x_o| over the last `window` seconds of a simulation of the loop with a unit step of
/// the desired operator position.
fn late_peak(s: &Scenario, tau: f64, t_end: f64, window: f64) -> (f64, f64) {
    let sys = human_system(s, tau);
    let cl = closed_loop(&sys, &s.operator.unwrap(), &s.environment.unwrap()).unwrap();
    let dt = 2e-3;
    let n = (t_end / dt) as usize;
    let u = Mat::from_fn(n, 1, |_, _| 1.0);
    let x0 = vec![0.0; cl.nstates()];
    let r = cl.simulate(&u, dt, &x0, History::Zero).unwrap();
    // the oscillation about the final value: x_o - x_nu (both settle together)
    let i_xo = r.output_names.iter().position(|n| n == "x_o").unwrap();
    let i_xn = r.output_names.iter().position(|n| n == "x_n").unwrap();
    let k0 = ((t_end - 2.0 * window) / dt) as usize;
    let k1 = ((t_end - window) / dt) as usize;
    let peak = |a: usize, b: usize| {
        (a..b)
            .map(|k| (r.y[(k, i_xo)] - r.y[(k, i_xn)]).abs())
            .fold(0.0, f64::max)
    };
    (peak(k0, k1), peak(k1, n))
}

#[test]
fn pfpf_delay_margin_is_where_the_rightmost_root_crosses() {
    let s = example("human_pfpf.toml");
    let r = analyze(&s, &coarse()).unwrap();
    let cl = r.closed_loop.as_ref().unwrap();
    assert_eq!(cl.stability, Stability::Stable);
    let m = r.delay_margin.as_ref().unwrap();
    let tau = m
        .margin
        .expect("PFPF with Table I has a finite delay margin");
    let w = m.frequency.unwrap();
    assert!(tau > 0.1 && tau < 5.0, "tau* = {tau}");
    assert!(
        m.direction.unwrap() > 0.0,
        "the root must cross from left to right"
    );
    // independent check: the collocation spectrum of the loop at (1 ∓ 1e-3) tau*
    let rightmost = |t: f64| {
        let sys = human_system(&s, t);
        let cl = closed_loop(&sys, &s.operator.unwrap(), &s.environment.unwrap()).unwrap();
        let spec = cl.loop_spectrum(&SpectrumOptions::default()).unwrap();
        assert!(
            spec.converged,
            "collocation must converge at {t}: error {}",
            spec.collocation_error
        );
        spec.rightmost().unwrap().s
    };
    let below = rightmost(tau * (1.0 - 1e-3));
    let above = rightmost(tau * (1.0 + 1e-3));
    assert!(below.re < 0.0 && above.re > 0.0, "{below} {above}");
    assert!(
        (above.im.abs() - w).abs() < 1e-2 * w,
        "crossing at {w}, root {above}"
    );
}

#[test]
fn pfpf_delay_margin_agrees_with_time_simulation() {
    let s = example("human_pfpf.toml");
    let r = analyze(&s, &coarse()).unwrap();
    let tau = r.delay_margin.as_ref().unwrap().margin.unwrap();
    // the oscillation at the crossing frequency decays below the margin and grows above it
    let (a0, a1) = late_peak(&s, 0.95 * tau, 160.0, 40.0);
    let (b0, b1) = late_peak(&s, 1.05 * tau, 160.0, 40.0);
    assert!(a1 < a0, "decaying below the margin: {a0} -> {a1}");
    assert!(b1 > b0, "growing above the margin: {b0} -> {b1}");
}

#[test]
fn zero_delay_report_matches_the_closed_loop_poles() {
    let s = example("human_pfpf.toml");
    let r = analyze(&s, &coarse()).unwrap();
    let cl = r.closed_loop.unwrap();
    let sys = human_system(&s, 0.0);
    let direct = teleop_model::closed_loop::closed_loop_poles(
        &sys,
        &s.operator.unwrap(),
        &s.environment.unwrap(),
    )
    .unwrap();
    assert_eq!(cl.zero_delay.poles.len(), direct.poles.len());
    for (a, b) in cl.zero_delay.poles.iter().zip(&direct.poles) {
        assert!((a - b).norm() <= 1e-8 * b.norm().max(1.0), "{a} vs {b}");
    }
    assert_eq!(
        cl.rightmost_root.unwrap().re,
        direct.poles.iter().map(|p| p.re).fold(f64::MIN, f64::max)
    );
    // Routh-Hurwitz eq. (35) holds for Table I and k_pn = 2
    assert!(r.routh_hurwitz.unwrap().holds);
}

#[test]
fn pf_reports_its_neutral_mode() {
    let s = example("human_pf.toml");
    let r = analyze(&s, &coarse()).unwrap();
    let cl = r.closed_loop.unwrap();
    assert_eq!(cl.stability, Stability::Marginal);
    assert_eq!(cl.neutral_modes.len(), 1);
    assert!(cl.neutral_modes[0].norm() < 1e-8, "{:?}", cl.neutral_modes);
}

#[test]
fn dfr_terminated_loop_matches_a_hand_built_state_space() {
    let s = example("robot_dfr.toml");
    let mut s0 = s.clone();
    s0.channel.delay = 0.0;
    let r = analyze(&s0, &coarse()).unwrap();
    let poles = &r.closed_loop.as_ref().unwrap().zero_delay.poles;
    // (m_m + m_h) x_m'' = -(b_m + b_h) x_m' - k_h x_m - k_f (b_e x_s' + k_e x_s)
    // m_s x_s''         = kv_s (n_p x_m' - x_s') + kp_s (n_p x_m - x_s) - b_s x_s' - (b_e x_s' + k_e x_s)
    let (ms, h, e, f) = (
        s.master_slave.unwrap(),
        s.human.unwrap(),
        s.environment.unwrap(),
        s.force_reflection.unwrap(),
    );
    let mm = ms.m_m + h.m_h;
    let bm = ms.b_m + h.b_h;
    let a = [
        [0.0, 1.0, 0.0, 0.0],
        [
            -h.k_h / mm,
            -bm / mm,
            -f.k_f * e.k_e / mm,
            -f.k_f * e.b_e / mm,
        ],
        [0.0, 0.0, 0.0, 1.0],
        [
            f.n_p * f.kp_s / ms.m_s,
            f.n_p * f.kv_s / ms.m_s,
            -(f.kp_s + e.k_e) / ms.m_s,
            -(f.kv_s + ms.b_s + e.b_e) / ms.m_s,
        ],
    ];
    let a = Mat::from_fn(4, 4, |i, j| a[i][j]);
    let mut want: Vec<C64> = linalg::eigenvalues(a.as_ref()).unwrap();
    linalg::sort_complex(&mut want);
    assert_eq!(poles.len(), 4, "{poles:?}");
    for (p, q) in poles.iter().zip(&want) {
        assert!((p - q).norm() <= 1e-8 * q.norm(), "{p} vs {q}");
    }
}

#[test]
fn continuous_peb_is_absolutely_stable_and_passive() {
    let r = analyze(&example("robot_peb.toml"), &coarse()).unwrap();
    assert!(
        r.llewellyn.absolutely_stable,
        "min eta {}",
        r.llewellyn.min_eta
    );
    assert!(r.scattering.passive, "max |S| {}", r.scattering.max_norm);
    assert_eq!(r.closed_loop.unwrap().stability, Stability::Stable);
}

#[test]
fn sampled_peb_exact_gain_limit_exceeds_condition_9() {
    let r = analyze(&example("robot_peb_sampled.toml"), &coarse()).unwrap();
    let sampled = r.sampled.as_ref().unwrap();
    assert!(sampled.stability.stable);
    assert!(sampled.condition9.holds);
    let g = sampled.max_stable_gain.as_ref().unwrap();
    let exact = g.gain.unwrap();
    let sufficient = g.condition9_gain.unwrap();
    // eq. (9) is sufficient: it allows less than the exact limit for these terminations
    assert!(
        sufficient < exact,
        "eq. 9 allows {sufficient}, exact limit {exact}"
    );
    assert!(sufficient >= 1.0, "the scenario's gains satisfy eq. 9");
    // no delay margin for a sampled loop; the z-plane eigenvalues are inside the unit disc
    assert!(r.delay_margin.is_none());
    assert!(sampled.stability.spectral_radius < 1.0);
}

#[test]
fn an_explicit_grid_replaces_the_scenario_grid() {
    let mut o = AnalysisOptions::default();
    o.w = Some(vec![0.5, 5.0, 50.0]);
    let r = analyze(&example("human_pfpf_delay.toml"), &o).unwrap();
    assert_eq!(r.hybrid.w, vec![0.5, 5.0, 50.0]);
    assert_eq!(r.z_width.w.len(), 3);
    // with delay the verdict comes from the collocation spectrum
    let cl = r.closed_loop.unwrap();
    assert!(cl.collocation.is_some());
}

#[test]
fn transparent_four_channel_loop_is_the_arm_on_the_environment() {
    // at τ = 0 ideal transparency makes the operator push the environment directly:
    // m_h s² + (b_h + b_e) s + k_h + k_e = 0 must be among the closed-loop poles
    let s = example("robot_four_channel.toml");
    let r = analyze(&s, &coarse()).unwrap();
    let cl = r.closed_loop.as_ref().expect("four-channel closed loop");
    assert_eq!(cl.stability, Stability::Stable);
    let (h, e) = (s.human.unwrap(), s.environment.unwrap());
    let (a, b, c) = (h.m_h, h.b_h + e.b_e, h.k_h + e.k_e);
    let disc = C64::new(b * b - 4.0 * a * c, 0.0).sqrt();
    for root in [(-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)] {
        assert!(
            cl.zero_delay
                .poles
                .iter()
                .any(|p| (p - root).norm() < 1e-8 * root.norm()),
            "{root} not in {:?}",
            cl.zero_delay.poles
        );
    }
    // its delayed loop is of neutral type: no margin, and the reason is given
    assert!(r.delay_margin.is_none() && r.delay_independent.is_none());
    assert!(r.delay_not_analysed.as_deref().unwrap().contains("neutral"));
}

#[test]
fn retarded_four_channel_loop_has_a_delay_margin() {
    // without the acceleration terms (C1 = C_s, C4 = −C_m: position–position) the delayed
    // loop is retarded and the margin is computed
    let mut s = example("robot_four_channel.toml");
    let fc = s.four_channel.as_mut().unwrap();
    fc.c1 = fc.c_s.clone();
    fc.c4 = fc.c_m.clone().map(|mut t| {
        t.num.iter_mut().for_each(|x| *x = -*x);
        t
    });
    fc.c2 = None;
    fc.c3 = None;
    let r = analyze(&s, &coarse()).unwrap();
    assert!(r.delay_not_analysed.is_none());
    assert!(r.delay_independent.is_some());
    let m = r.delay_margin.as_ref().unwrap();
    assert!(m.margin.is_none_or(|t| t > 0.0), "{m:?}");
}

#[test]
fn sampled_report_gives_the_longest_stable_period() {
    use teleop_model::sampled::{sampled_stability, SampledSetup};
    let s = example("robot_peb_sampled.toml");
    let r = analyze(&s, &coarse()).unwrap();
    let sampled = r.sampled.as_ref().unwrap();
    let t = sampled.max_stable_period.unwrap().dt.unwrap();
    assert!(t > sampled.period);
    // independent check: stable just below the limit, unstable just above
    let gains = s.peb.unwrap();
    let at = |dt: f64| {
        let setup = SampledSetup {
            robots: s.master_slave.unwrap(),
            human: s.human.unwrap(),
            env: s.environment.unwrap(),
            n_p: gains.n_p,
            dt,
            lag: 0,
        };
        sampled_stability(&setup, &gains).unwrap().stable
    };
    assert!(at(0.999 * t) && !at(1.001 * t), "limit {t}");
}

/// The sampled example's text with `[channel] delay` replaced.
fn sampled_with_delay(delay: &str) -> String {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/robot_peb_sampled.toml");
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains("delay = 0.0 "));
    text.replace("delay = 0.0 ", &format!("delay = {delay} "))
}

/// Issue 14 class 1: a sampled scenario's delay used to be dropped (analysis identical to
/// delay = 0). A whole number of periods is now in the loop — 2 states per period, a different
/// spectral radius, gain limit and two-port — and the undelayed analysis is unchanged.
#[test]
fn hardening_class1_sampled_delay_is_not_dropped() {
    let at = |delay: &str| {
        let s = Scenario::parse(&sampled_with_delay(delay)).unwrap();
        analyze(&s, &coarse()).unwrap()
    };
    let (r0, r1) = (at("0.0"), at("0.01"));
    let (s0, s1) = (r0.sampled.as_ref().unwrap(), r1.sampled.as_ref().unwrap());
    assert_eq!((s0.lag, s1.lag), (0, 10));
    assert_eq!(
        s1.stability.eigenvalues.len(),
        s0.stability.eigenvalues.len() + 20
    );
    assert_ne!(s0.stability.spectral_radius, s1.stability.spectral_radius);
    let (k0, k1) = (
        s0.max_stable_gain.as_ref().unwrap().gain.unwrap(),
        s1.max_stable_gain.as_ref().unwrap().gain.unwrap(),
    );
    assert!(k1 < 0.9 * k0, "delayed limit {k1}, undelayed {k0}");
    // the limit is where the delayed loop's eigenvalues leave the unit disc
    let sc = Scenario::parse(&sampled_with_delay("0.01")).unwrap();
    let setup = teleop_model::sampled::SampledSetup {
        robots: sc.master_slave.unwrap(),
        human: sc.human.unwrap(),
        env: sc.environment.unwrap(),
        n_p: 1.0,
        dt: 1e-3,
        lag: 10,
    };
    let p = sc.peb.unwrap();
    let stable = |f: f64| {
        let g = teleop_model::params::PebGains {
            kp_m: f * p.kp_m,
            kv_m: f * p.kv_m,
            kp_s: f * p.kp_s,
            kv_s: f * p.kv_s,
            n_p: p.n_p,
        };
        teleop_model::sampled::sampled_stability(&setup, &g)
            .unwrap()
            .stable
    };
    assert!(stable(k1 * (1.0 - 1e-6)) && !stable(k1 * (1.0 + 1e-6)));
    // the two-port carries the delay too
    assert_ne!(r0.hybrid.h21, r1.hybrid.h21);
    // condition (9) (undelayed) is not claimed for the delayed limit
    assert!(s1
        .max_stable_gain
        .as_ref()
        .unwrap()
        .condition9_gain
        .is_none());
    assert!(s1.max_stable_period.is_none() && s1.max_stable_period_error.is_some());
}

/// Issue 14 class 1: a delay that is not a whole number of sampling periods is refused (it
/// cannot be exact in the sampled loop), naming the key and the nearest allowed delays; so is
/// a delay of more periods than the loop models.
#[test]
fn hardening_class1_sampled_delay_off_the_period_grid_is_rejected() {
    let e = Scenario::parse(&sampled_with_delay("0.0105")).unwrap_err();
    assert_eq!(e.key, "channel.delay");
    assert!(e.line.is_some());
    for part in [
        "multiple of sampling.period",
        "0.01 s = 10 periods",
        "0.011 s = 11 periods",
    ] {
        assert!(e.message.contains(part), "{}", e.message);
    }
    for huge in ["1e300", "0.2011", "1e9"] {
        let e = Scenario::parse(&sampled_with_delay(huge)).unwrap_err();
        assert_eq!(e.key, "channel.delay", "{huge}");
        assert!(e.message.contains("at most 200 periods"), "{}", e.message);
    }
    // a delay within 1e-9 relative of a whole number of periods is that number
    let s = Scenario::parse(&sampled_with_delay("0.0100000000001")).unwrap();
    assert_eq!(s.sampled_lag(), Ok(Some(10)));
    let s = Scenario::parse(&sampled_with_delay("0.2")).unwrap();
    assert_eq!(s.sampled_lag(), Ok(Some(200)));
}
