//! Seed 002 (analog vs sampled PEB control): the closed forms of the paper against the
//! diagrams, the sampled stability limit against condition (9) and against a time-domain
//! simulation, and Llewellyn's absolute stability of continuous PEB.

use num_complex::Complex64 as C64;
use proptest::prelude::*;
use teleop_model::params::{Environment, HumanImpedance, MasterSlave, PebGains};
use teleop_model::peb::{
    dfr_two_port, peb_closed_loop, peb_two_port, sampled_peb_closed_loop, sampled_peb_two_port,
    DfrGains,
};
use teleop_model::sampled::{
    condition9, continuous_peb_llewellyn, controller_ratio, max_stable_gain, max_stable_period,
    sampled_stability, GainMode, SampledSetup,
};
use teleop_model::twoport::Mat2;

mod robot_support;
use robot_support::{assert_hybrid, close, logspace};

fn robots() -> MasterSlave {
    MasterSlave {
        m_m: 0.12,
        b_m: 1.5,
        m_s: 0.3,
        b_s: 2.5,
    }
}

/// Seed 002 eq. (2), generalised to the position ratio n_p and the one-way delay τ
/// (E = e^{−sτ}), derived from Z_m v_h = f_h − C_m (n_p v_h − E v_s),
/// Z_s v_s = C_s (n_p E v_h − v_s) − f_e with W = Z_s + C_s:
/// h11 = Z_m + n_p C_m − n_p E² C_m C_s / W, h12 = E C_m / W, h21 = −n_p E C_s / W, h22 = 1/W.
/// At τ = 0, n_p = 1, h11 = Z_m + C_m Z_s/W: eq. (2) as printed.
fn peb_closed_form(r: &MasterSlave, g: &PebGains, tau: f64, s: C64) -> Mat2 {
    let zm = r.m_m * s + r.b_m;
    let zs = r.m_s * s + r.b_s;
    let cm = g.kv_m + g.kp_m / s;
    let cs = g.kv_s + g.kp_s / s;
    let e = (-s * tau).exp();
    let np = g.n_p;
    let w = zs + cs;
    [
        [zm + np * cm - np * e * e * cm * cs / w, e * cm / w],
        [-np * e * cs / w, 1.0 / w],
    ]
}

#[test]
fn eq2_as_printed_matches_the_diagram() {
    // n_p = 1, τ = 0, different master and slave gains
    let r = robots();
    let g = PebGains {
        kp_m: 400.0,
        kv_m: 3.0,
        kp_s: 900.0,
        kv_s: 7.0,
        n_p: 1.0,
    };
    let w = logspace(-2.0, 4.0, 61);
    let h = peb_two_port(&r, &g, 0.0).unwrap().hybrid(&w).unwrap();
    // the printed form: h11 = Z_m + C_m Z_s/(Z_s + C_s)
    assert_hybrid(
        &h,
        |_, s| {
            let zm = r.m_m * s + r.b_m;
            let zs = r.m_s * s + r.b_s;
            let cm = g.kv_m + g.kp_m / s;
            let cs = g.kv_s + g.kp_s / s;
            [
                [zm + cm * zs / (zs + cs), cm / (zs + cs)],
                [-cs / (zs + cs), 1.0 / (zs + cs)],
            ]
        },
        1e-9,
        "eq. (2)",
    );
}

#[test]
fn eq2_with_position_ratio_and_delay_matches_the_diagram() {
    let r = robots();
    let g = PebGains {
        kp_m: 250.0,
        kv_m: 2.0,
        kp_s: 1200.0,
        kv_s: 11.0,
        n_p: 2.5,
    };
    let w = logspace(-2.0, 4.0, 61);
    for tau in [0.0, 0.003, 0.25] {
        let h = peb_two_port(&r, &g, tau).unwrap().hybrid(&w).unwrap();
        assert_hybrid(
            &h,
            |_, s| peb_closed_form(&r, &g, tau, s),
            1e-9,
            &format!("PEB, τ = {tau}"),
        );
    }
    // the derived form is not the printed one when n_p ≠ 1 (the test can tell them apart)
    let h = peb_two_port(&r, &g, 0.0).unwrap().hybrid(&[3.0]).unwrap();
    let s = C64::new(0.0, 3.0);
    let cs = g.kv_s + g.kp_s / s;
    let w_ = r.m_s * s + r.b_s + cs;
    assert!(!close(h.h21[0], -cs / w_, 1e-3));
}

#[test]
fn direct_force_reflection_matches_its_closed_form() {
    // Z_m v_h = f_h − k_f E f_e, Z_s v_s = C_s (n_p E v_h − v_s) − f_e:
    // h11 = Z_m, h12 = k_f E, h21 = −n_p E C_s/W, h22 = 1/W
    let r = robots();
    let g = DfrGains {
        kp_s: 800.0,
        kv_s: 6.0,
        k_f: 0.7,
        n_p: 1.5,
    };
    let w = logspace(-2.0, 4.0, 41);
    for tau in [0.0, 0.05] {
        let h = dfr_two_port(&r, &g, tau).unwrap().hybrid(&w).unwrap();
        assert_hybrid(
            &h,
            |_, s| {
                let e = (-s * tau).exp();
                let cs = g.kv_s + g.kp_s / s;
                let wz = r.m_s * s + r.b_s + cs;
                [
                    [r.m_m * s + r.b_m, g.k_f * e],
                    [-g.n_p * e * cs / wz, 1.0 / wz],
                ]
            },
            1e-9,
            &format!("DFR, τ = {tau}"),
        );
    }
}

/// The plant of the trade-off study (the paper's masses and dampings are not published):
/// m_m = m_s = 0.1 kg, b_m = b_s = 2 N·s/m, so condition (9)'s left side is 1 N·s/m; an
/// operator's arm m_h = 0.5 kg, b_h = 5 N·s/m, k_h = 200 N/m and an environment k_e = 1000 N/m,
/// b_e = 2 N·s/m; n_p = 1, T = 1 ms, k_v = 0.2 N·s/m fixed, k_p searched.
fn tradeoff_setup() -> SampledSetup {
    SampledSetup {
        robots: MasterSlave {
            m_m: 0.1,
            b_m: 2.0,
            m_s: 0.1,
            b_s: 2.0,
        },
        human: HumanImpedance {
            m_h: 0.5,
            b_h: 5.0,
            k_h: 200.0,
        },
        env: Environment {
            k_e: 1000.0,
            b_e: 2.0,
        },
        n_p: 1.0,
        dt: 1e-3,
        lag: 0,
    }
}

/// ‖x_k‖ over the last 500 of `steps` iterations of x⁺ = A x from x₀ = (1, …, 1), divided by
/// that over the first 500.
fn growth(a: &teleop_lti::Mat<f64>, steps: usize) -> f64 {
    let n = a.nrows();
    let mut x = teleop_lti::Mat::<f64>::from_fn(n, 1, |_, _| 1.0);
    let (mut first, mut last) = (0.0f64, 0.0f64);
    for k in 0..steps {
        x = a * &x;
        let nx = x.norm_l2();
        if k < 500 {
            first = first.max(nx);
        }
        if k >= steps - 500 {
            last = last.max(nx);
        }
    }
    last / first
}

#[test]
fn sampled_tradeoff_exact_limit_beside_condition_9() {
    let setup = tradeoff_setup();
    let kv = 0.2;
    let res = max_stable_gain(&setup, GainMode::Kp { kv }).unwrap();
    let kp_max = res.gain.expect("a finite stability limit");
    let c9 = res.condition9_gain.expect("condition (9) allows some gain");
    println!(
        "T = 1 ms, k_v = {kv}: exact max stable k_p = {kp_max:.6} N/m (crossing at {:.1} rad/s); \
         condition (9) allows k_p < {c9:.3} N/m",
        res.crossing_frequency.unwrap()
    );
    // the root-locus crossing and the eigenvalue bisection agree (two methods)
    assert!(
        (res.crossings[0] - kp_max).abs() < 1e-8 * kp_max,
        "{:?}",
        res.crossings
    );
    // condition (9) is 2 (lhs − kv)/T
    assert!((c9 - 2.0 * (1.0 - kv) / 1e-3).abs() < 1e-9 * c9);
    // sufficient, hence conservative
    assert!(
        c9 <= kp_max,
        "condition (9) {c9} above the exact limit {kp_max}"
    );
    let at = res.condition9_at_limit.unwrap();
    assert!(!at.holds && at.rhs > at.lhs);
    // eigenvalues on either side of the limit
    let g = |kp| setup.equal_gains(kp, kv);
    let below = sampled_stability(&setup, &g(kp_max * (1.0 - 1e-6))).unwrap();
    let above = sampled_stability(&setup, &g(kp_max * (1.0 + 1e-6))).unwrap();
    assert!(below.stable && !above.stable);
    assert!(below.margin.abs() < 1e-6 && above.margin.abs() < 1e-6);
    // the time-domain confirmation: the discrete loop decays at 0.99× and grows at 1.01×
    let steps = 60_000;
    let sys = |kp| {
        sampled_peb_closed_loop(&setup.robots, &g(kp), setup.dt, &setup.human, &setup.env).unwrap()
    };
    let decay = growth(sys(0.99 * kp_max).a(), steps);
    let grow = growth(sys(1.01 * kp_max).a(), steps);
    println!("growth over {steps} samples: 0.99× {decay:.3e}, 1.01× {grow:.3e}");
    assert!(decay < 1e-3, "{decay}");
    assert!(grow > 1e3, "{grow}");
}

#[test]
fn sampled_limit_scaling_both_gains() {
    // the paper's "control gain" as a common factor K of (k_p, k_v) = K (1000, 0.5)
    let setup = tradeoff_setup();
    let mode = GainMode::Scale {
        kp: 1000.0,
        kv: 0.5,
    };
    let res = max_stable_gain(&setup, mode).unwrap();
    let k = res.gain.unwrap();
    let c9 = res.condition9_gain.unwrap();
    // lhs / (kp T/2 + kv) = 1 / (0.5 + 0.5)
    assert!((c9 - 1.0).abs() < 1e-12);
    assert!(c9 <= k, "{c9} > {k}");
    let (kp, kv) = mode.gains(k * (1.0 - 1e-6));
    assert!(
        sampled_stability(&setup, &setup.equal_gains(kp, kv))
            .unwrap()
            .stable
    );
    let (kp, kv) = mode.gains(k * (1.0 + 1e-6));
    assert!(
        !sampled_stability(&setup, &setup.equal_gains(kp, kv))
            .unwrap()
            .stable
    );
}

#[test]
fn longest_stable_period_inverts_the_gain_limit() {
    // the period limit for the gain limit at T = 1 ms is T = 1 ms
    let setup = tradeoff_setup();
    let kv = 0.2;
    let kp_max = max_stable_gain(&setup, GainMode::Kp { kv })
        .unwrap()
        .gain
        .unwrap();
    let t = max_stable_period(&setup, &setup.equal_gains(kp_max, kv)).unwrap();
    let dt = t.dt.unwrap();
    assert!((dt - 1e-3).abs() < 1e-6 * 1e-3, "{dt}");
    assert!(!t.restabilises);
}

/// The discrete closed loop against a direct simulation of the sampled-data system: the
/// continuous bodies integrated by RK4 (200 substeps per period) under the held controller
/// forces of eqs. (8), (24), the controllers computed step by step from the sampled positions.
#[test]
fn sampled_loop_equals_simulated_sampled_data_system() {
    let setup = tradeoff_setup();
    let g = PebGains {
        kp_m: 900.0,
        kv_m: 0.3,
        kp_s: 1400.0,
        kv_s: 0.1,
        n_p: 1.3,
    };
    let dt = setup.dt;
    let (r, h, e) = (setup.robots, setup.human, setup.env);
    let sys = sampled_peb_closed_loop(&r, &g, dt, &h, &e).unwrap();
    // states of the diagram: x_m, v_h, x_s, v_s, e_prev_m, e_prev_s (by name)
    let names = sys.state_names().to_vec();
    let idx = |n: &str| names.iter().position(|s| s == n).unwrap();
    let mut x = teleop_lti::Mat::<f64>::zeros(sys.nstates(), 1);
    x[(idx("x_m"), 0)] = 0.01;
    x[(idx("x_s"), 0)] = -0.005;
    // hand simulation
    let (mut xm, mut vm, mut xs, mut vs) = (0.01, 0.0, -0.005, 0.0);
    let (mut em_prev, mut es_prev) = (0.0, 0.0); // controller memories start at 0, like the diagram
    let mm = r.m_m + h.m_h;
    let rhs = |xm: f64, vm: f64, xs: f64, vs: f64, um: f64, us: f64| {
        (
            vm,
            (um - (r.b_m + h.b_h) * vm - h.k_h * xm) / mm,
            vs,
            (us - (r.b_s + e.b_e) * vs - e.k_e * xs) / r.m_s,
        )
    };
    let n_sub = 200;
    for _ in 0..300 {
        let err = g.n_p * xm - xs;
        // C(z) e = kp e + kv (e − e_prev)/T
        let um = -(g.kp_m * err + g.kv_m * (err - em_prev) / dt);
        let us = g.kp_s * err + g.kv_s * (err - es_prev) / dt;
        em_prev = err;
        es_prev = err;
        let hs = dt / n_sub as f64;
        for _ in 0..n_sub {
            let k1 = rhs(xm, vm, xs, vs, um, us);
            let k2 = rhs(
                xm + 0.5 * hs * k1.0,
                vm + 0.5 * hs * k1.1,
                xs + 0.5 * hs * k1.2,
                vs + 0.5 * hs * k1.3,
                um,
                us,
            );
            let k3 = rhs(
                xm + 0.5 * hs * k2.0,
                vm + 0.5 * hs * k2.1,
                xs + 0.5 * hs * k2.2,
                vs + 0.5 * hs * k2.3,
                um,
                us,
            );
            let k4 = rhs(
                xm + hs * k3.0,
                vm + hs * k3.1,
                xs + hs * k3.2,
                vs + hs * k3.3,
                um,
                us,
            );
            xm += hs / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            vm += hs / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            xs += hs / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2);
            vs += hs / 6.0 * (k1.3 + 2.0 * k2.3 + 2.0 * k3.3 + k4.3);
        }
        x = sys.a() * &x;
    }
    let tol = 1e-9;
    assert!(
        (x[(idx("x_m"), 0)] - xm).abs() < tol,
        "{} {xm}",
        x[(idx("x_m"), 0)]
    );
    assert!(
        (x[(idx("x_s"), 0)] - xs).abs() < tol,
        "{} {xs}",
        x[(idx("x_s"), 0)]
    );
    assert!(
        (x[(idx("v_h"), 0)] - vm).abs() < 1e-7,
        "{} {vm}",
        x[(idx("v_h"), 0)]
    );
    assert!(
        (x[(idx("v_s"), 0)] - vs).abs() < 1e-7,
        "{} {vs}",
        x[(idx("v_s"), 0)]
    );
    assert!(xm.abs() > 1e-5, "the comparison is not trivially zero");
}

#[test]
fn free_space_loop_reports_its_neutral_mode() {
    let mut setup = tradeoff_setup();
    setup.human.k_h = 0.0;
    setup.env.k_e = 0.0;
    let st = sampled_stability(&setup, &setup.equal_gains(500.0, 0.2)).unwrap();
    assert_eq!(st.neutral_modes.len(), 1);
    assert!((st.neutral_modes[0] - 1.0).norm() < 1e-9);
    assert!(st.stable);
    // the gain limit is still found (crossings through the neutral mode are ignored)
    let res = max_stable_gain(&setup, GainMode::Kp { kv: 0.2 }).unwrap();
    assert!(res.gain.unwrap() >= res.condition9_gain.unwrap());
}

#[test]
fn condition_9_returns_both_sides() {
    let r = MasterSlave {
        m_m: 1.0,
        b_m: 3.0,
        m_s: 1.0,
        b_s: 6.0,
    };
    let c = condition9(&r, 100.0, 0.5, 0.01).unwrap();
    assert!((c.lhs - 2.0).abs() < 1e-15 && (c.rhs - 1.0).abs() < 1e-15 && c.holds);
    let c = condition9(&r, 400.0, 0.5, 0.01).unwrap();
    assert!(!c.holds);
}

#[test]
fn sampled_two_port_approaches_the_continuous_one_at_low_frequency() {
    // At ωT ≪ 1 the sampled PEB behaves like the continuous one; relative deviations O(ωT).
    let r = robots();
    let g = PebGains {
        kp_m: 300.0,
        kv_m: 2.0,
        kp_s: 300.0,
        kv_s: 2.0,
        n_p: 1.0,
    };
    let dt = 1e-5;
    let w = [0.5, 2.0, 8.0];
    let hd = sampled_peb_two_port(&r, &g, dt)
        .unwrap()
        .hybrid(&w)
        .unwrap();
    let hc = peb_two_port(&r, &g, 0.0).unwrap().hybrid(&w).unwrap();
    for (k, wk) in w.iter().enumerate() {
        for (a, b) in [(hd.h12[k], hc.h12[k]), (hd.h21[k], hc.h21[k])] {
            assert!(close(a, b, 1e-2), "{a} vs {b} at {wk}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Seed 002 §3.2 (Tavakoli & Aziminejad 2007): continuous PEB is absolutely stable for
    /// positive gains with C_m/C_s = α constant, for any n_p > 0 (η depends on n_p α only).
    #[test]
    fn continuous_peb_absolutely_stable_with_proportional_controllers(
        m_m in 0.01f64..5.0, b_m in 0.01f64..20.0, m_s in 0.01f64..5.0, b_s in 0.01f64..20.0,
        kp in 1.0f64..1e4, kv in 0.01f64..100.0, alpha in 0.05f64..20.0, n_p in 0.2f64..5.0,
    ) {
        let r = MasterSlave { m_m, b_m, m_s, b_s };
        let g = PebGains { kp_m: alpha * kp, kv_m: alpha * kv, kp_s: kp, kv_s: kv, n_p };
        prop_assert!(controller_ratio(&g).is_some());
        let l = continuous_peb_llewellyn(&r, &g, 0.0, &logspace(-3.0, 5.0, 81)).unwrap();
        prop_assert!(l.absolutely_stable, "min margin {} min eta {}", l.min_margin, l.min_eta);
    }
}

#[test]
fn llewellyn_fails_without_proportional_controllers_or_with_dfr() {
    // C_m/C_s not constant: a stiff slave, soft master with large damping ratio mismatch
    let r = MasterSlave {
        m_m: 0.5,
        b_m: 0.01,
        m_s: 0.5,
        b_s: 0.01,
    };
    let g = PebGains {
        kp_m: 10.0,
        kv_m: 50.0,
        kp_s: 5000.0,
        kv_s: 0.1,
        n_p: 1.0,
    };
    assert!(controller_ratio(&g).is_none());
    let w = logspace(-2.0, 4.0, 121);
    let l = continuous_peb_llewellyn(&r, &g, 0.0, &w).unwrap();
    assert!(!l.absolutely_stable, "min margin {}", l.min_margin);
    // direct force reflection is not absolutely stable even in continuous time (seed 002 §2)
    let d = DfrGains {
        kp_s: 2000.0,
        kv_s: 5.0,
        k_f: 1.0,
        n_p: 1.0,
    };
    let l = dfr_two_port(&r, &d, 0.0)
        .unwrap()
        .hybrid(&w)
        .unwrap()
        .llewellyn();
    assert!(!l.absolutely_stable && l.min_eta < 0.0);
}

/// The terminated continuous PEB loop at τ = 0: its poles are the roots of
/// `(M_m + n_p K_m)(M_s + K_s) − n_p K_m K_s` with `M_m = (m_m + m_h)s² + (b_m + b_h)s + k_h`,
/// `M_s = m_s s² + (b_s + b_e)s + k_e`, `K = k_v s + k_p` (the determinant of the two body
/// equations times s²).
#[test]
fn continuous_closed_loop_poles_are_the_characteristic_roots() {
    let setup = tradeoff_setup();
    let (r, h, e) = (setup.robots, setup.human, setup.env);
    let g = PebGains {
        kp_m: 700.0,
        kv_m: 4.0,
        kp_s: 1500.0,
        kv_s: 9.0,
        n_p: 1.4,
    };
    let cl = peb_closed_loop(&r, &g, 0.0, &h, &e).unwrap();
    assert_eq!(cl.ndelays(), 0);
    let poles = cl.to_ss_exact().unwrap().poles().unwrap();
    assert_eq!(poles.len(), 4);
    let p = |s: C64| {
        let mm = (r.m_m + h.m_h) * s * s + (r.b_m + h.b_h) * s + h.k_h;
        let ms = r.m_s * s * s + (r.b_s + e.b_e) * s + e.k_e;
        let km = g.kv_m * s + g.kp_m;
        let ks = g.kv_s * s + g.kp_s;
        (mm + g.n_p * km) * (ms + ks) - g.n_p * km * ks
    };
    for s in poles {
        assert!(s.re < 0.0);
        // |p(λ)| relative to the size of its terms at |λ|
        let a = s.norm();
        let scale =
            ((r.m_m + h.m_h) * a * a + 50.0 * a + 2000.0) * (r.m_s * a * a + 50.0 * a + 3000.0);
        assert!(p(s).norm() < 1e-10 * scale, "{s}: {}", p(s));
    }
}
