//! The generalised plant of seed 003 against transfer functions derived by hand from Figs 3–4:
//!
//! ```text
//!   x_m = P_m (N_m (u_m + d₁) + τ_h + w_pm),  τ_h = W_τh τ̂ − Z_h x_m − w_zh,
//!   x_s = P_s (N_s (u_s + d₃) − τ_e + w_ps),  τ_e = Z_e x_s + w_ze,
//! ```
//!
//! so with `S_h = 1/(1 + Z_h P_m)` and `S_e = 1/(1 + Z_e P_s)` every channel is a product of
//! these. Evaluated at several frequencies, relative agreement 1e-9.

use num_complex::Complex64 as C64;
use teleop_lti::Tf;
use teleop_qc::case_study::{case_study_system, case_study_system_with, Reading};
use teleop_qc::{Betas, Config, Gears, QcSystem};

fn ev(t: &Tf, s: C64) -> C64 {
    t.eval(s)
}

fn entry(sys: &teleop_lti::Ss, from: &str, to: &str, s: C64) -> C64 {
    let i = sys.input_index(from).unwrap();
    let o = sys.output_index(to).unwrap();
    sys.eval(s).unwrap()[(o, i)]
}

fn close(a: C64, b: C64, what: &str) {
    let err = (a - b).norm() / b.norm().max(1e-300);
    assert!(err < 1e-9, "{what}: {a} vs {b} (relative {err:e})");
}

/// The case study's plain reading with a manipulator uncertainty added (on the net force), so
/// that every channel exists.
fn system() -> QcSystem {
    let mut s = case_study_system_with(&Reading::PLAIN);
    s.master.uncertainty = Some(Tf::continuous(&[0.02, 0.2], &[0.01, 1.0]).unwrap());
    s.slave.uncertainty = Some(Tf::continuous(&[0.3], &[1.0]).unwrap());
    s
}

#[test]
fn every_channel_matches_the_hand_derivation() {
    let q = system();
    let g = Gears { nm: 0.3, ns: 4.0 };
    let plant = q.plant(Config::FBoth, g).unwrap();
    let b = Betas {
        b1: 2.0,
        b2: 3.0,
        bzh: 0.1,
        bze: 0.5,
    };
    let p = plant.scaled(&b).unwrap();
    let sys = p.system();
    assert_eq!(p.nu(), 2);
    assert_eq!(p.ny(), 4);
    assert_eq!(
        p.z_names(),
        ["z_zh", "z_ze", "z_pm", "z_ps", "z_f", "z_p", "z_um", "z_us"]
    );
    assert_eq!(p.y_names(), ["y_m", "y_s", "y_th", "y_te"]);
    let (pm, ps) = (&q.master.plant, &q.slave.plant);
    let (zh, ze) = (&q.human.nominal, &q.environment.nominal);
    for w in [0.3, 7.0, 120.0, 2500.0] {
        let s = C64::new(0.0, w);
        let (pm, ps, zh, ze) = (ev(pm, s), ev(ps, s), ev(zh, s), ev(ze, s));
        let sh = 1.0 / (1.0 + zh * pm);
        let se = 1.0 / (1.0 + ze * ps);
        let wth = ev(&q.human_force, s);
        let w1 = ev(&q.force_weight, s) * b.b1;
        let w2 = ev(&q.position_weight, s) * b.b2;
        let wpm = ev(q.master.uncertainty.as_ref().unwrap(), s);
        let wps = ev(q.slave.uncertainty.as_ref().unwrap(), s);
        let wd1 = ev(&q.master.friction, s);
        let wd2 = ev(&q.master.position_noise, s);
        let (nm, ns) = (g.nm, g.ns);
        // human force to the force error: τ_h = W_τh S_h τ̂, τ_e = 0
        close(
            entry(sys, "tha_hat", "z_f", s),
            w1 * wth * sh,
            "tha_hat -> z_f",
        );
        // … and to the position error: x_m = P_m S_h W_τh τ̂
        close(
            entry(sys, "tha_hat", "z_p", s),
            w2 * pm * sh * wth,
            "tha_hat -> z_p",
        );
        // human uncertainty channel: z_zh = β_zh Z_h x_m
        close(
            entry(sys, "tha_hat", "z_zh", s),
            b.bzh * zh * pm * sh * wth,
            "tha_hat -> z_zh",
        );
        // u_m to the master encoder: N_m² P_m S_h
        close(entry(sys, "u_m", "y_m", s), nm * nm * pm * sh, "u_m -> y_m");
        // u_m to the master force sensor: τ_h = −Z_h P_m S_h N_m u_m
        close(
            entry(sys, "u_m", "y_th", s),
            -zh * pm * sh * nm,
            "u_m -> y_th",
        );
        // u_s to the slave force sensor: τ_e = Z_e P_s S_e N_s u_s
        close(
            entry(sys, "u_s", "y_te", s),
            ze * ps * se * ns,
            "u_s -> y_te",
        );
        // u_s to the force error (−τ_e) and the position error (−x_s)
        close(
            entry(sys, "u_s", "z_f", s),
            -w1 * ze * ps * se * ns,
            "u_s -> z_f",
        );
        close(
            entry(sys, "u_s", "z_p", s),
            -w2 * ps * se * ns,
            "u_s -> z_p",
        );
        // w_zh enters as −force on the master: x_m = −P_m S_h w_zh; τ_h = −S_h w_zh
        close(entry(sys, "w_zh", "y_m", s), -nm * pm * sh, "w_zh -> y_m");
        close(entry(sys, "w_zh", "z_f", s), -w1 * sh, "w_zh -> z_f");
        // w_ze: τ_e = S_e w_ze, z_ze = β_ze Z_e x_s = −β_ze Z_e P_s S_e w_ze
        close(entry(sys, "w_ze", "y_te", s), se, "w_ze -> y_te");
        close(
            entry(sys, "w_ze", "z_ze", s),
            -b.bze * ze * ps * se,
            "w_ze -> z_ze",
        );
        // friction at the master actuator: x_m = N_m P_m S_h W_d1 d̂₁
        close(
            entry(sys, "d1_hat", "y_m", s),
            nm * nm * pm * sh * wd1,
            "d1_hat -> y_m",
        );
        // the master manipulator's uncertainty: z_pm = W_pm × (force into P_m) = W_pm N_m S_h u_m
        close(entry(sys, "u_m", "z_pm", s), wpm * nm * sh, "u_m -> z_pm");
        close(
            entry(sys, "w_pm", "z_pm", s),
            -wpm * zh * pm * sh,
            "w_pm -> z_pm",
        );
        // slave uncertainty: z_ps = W_ps S_e N_s u_s
        close(entry(sys, "u_s", "z_ps", s), wps * ns * se, "u_s -> z_ps");
        // sensor noises reach their sensors directly
        close(entry(sys, "d2_hat", "y_m", s), wd2, "d2_hat -> y_m");
        close(
            entry(sys, "dth_hat", "y_th", s),
            ev(&q.master.force_noise, s),
            "dth_hat -> y_th",
        );
        // control weights
        close(
            entry(sys, "u_m", "z_um", s),
            ev(&q.master.control_weight, s),
            "u_m -> z_um",
        );
        // master and slave are not coupled in the plant (only through K)
        assert!(entry(sys, "u_m", "y_s", s).norm() < 1e-12);
        assert!(entry(sys, "u_s", "y_th", s).norm() < 1e-12);
    }
}

#[test]
fn configurations_choose_the_force_sensors_and_their_noise() {
    let q = case_study_system_with(&Reading::PLAIN);
    let g = Gears { nm: 1.0, ns: 1.0 };
    for (c, ys, nw) in [
        (Config::FNone, vec!["y_m", "y_s"], 7),
        (Config::FMaster, vec!["y_m", "y_s", "y_th"], 8),
        (Config::FSlave, vec!["y_m", "y_s", "y_te"], 8),
        (Config::FBoth, vec!["y_m", "y_s", "y_th", "y_te"], 9),
    ] {
        let p = q.plant(c, g).unwrap();
        assert_eq!(p.unit().y_names(), ys.as_slice(), "{c}");
        assert_eq!(p.unit().nw(), nw, "{c}");
        // two complex scalars and the performance block (nw − 2) × 4
        assert_eq!(p.blocks().len(), 3);
        // Human and environment terminate the PHANTOM's integrators: the plant is stable.
        assert!(p.unit().system().is_stable().unwrap(), "{c}");
    }
}

#[test]
fn bad_models_name_the_field() {
    let mut q = case_study_system();
    q.master.plant = Tf::continuous(&[1.0], &[1.0, 1.0]).unwrap();
    let e = q
        .plant(Config::FNone, Gears { nm: 1.0, ns: 1.0 })
        .unwrap_err();
    assert!(e.to_string().contains("master.plant"), "{e}");
    let mut q = case_study_system();
    q.force_weight = Tf::continuous(&[1.0, 0.0], &[1.0]).unwrap();
    let e = q
        .plant(Config::FNone, Gears { nm: 1.0, ns: 1.0 })
        .unwrap_err();
    assert!(e.to_string().contains("force_weight"), "{e}");
    let q = case_study_system();
    let e = q
        .plant(Config::FNone, Gears { nm: 0.0, ns: 1.0 })
        .unwrap_err();
    assert!(e.to_string().contains("gears.nm"), "{e}");
    let p = q.plant(Config::FNone, Gears { nm: 1.0, ns: 1.0 }).unwrap();
    let bad = Betas {
        b1: f64::NAN,
        b2: 1.0,
        bzh: 1.0,
        bze: 1.0,
    };
    assert!(p.scaled(&bad).is_err());
}

/// The geared reading (the case study's default): `x = (P̂/N²)(N (u + d₁) + w_p + τ)`,
/// `z_p = W_p N (u + d₁)`, `y = N x + d₂`; and the end-point variants of friction and encoder.
#[test]
fn the_geared_reading_reflects_the_inertia_and_puts_the_uncertainty_on_the_drive() {
    let q = case_study_system();
    assert!(q.master.reflected_inertia && q.master.uncertainty_at_actuator);
    let g = Gears { nm: 0.3, ns: 4.0 };
    let p = q.plant(Config::FNone, g).unwrap();
    let sys = p.unit().system();
    let mut ends = q.clone();
    for m in [&mut ends.master, &mut ends.slave] {
        m.friction_at_actuator = false;
        m.sensor_at_actuator = false;
    }
    let pe = ends.plant(Config::FNone, g).unwrap();
    let se_sys = pe.unit().system();
    let (nm, ns) = (g.nm, g.ns);
    for w in [0.3, 7.0, 120.0, 2500.0] {
        let s = C64::new(0.0, w);
        // the end-point mechanisms at these gears
        let pm = ev(&q.master.plant, s) / (nm * nm);
        let ps = ev(&q.slave.plant, s) / (ns * ns);
        let (zh, ze) = (ev(&q.human.nominal, s), ev(&q.environment.nominal, s));
        let sh = 1.0 / (1.0 + zh * pm);
        let se = 1.0 / (1.0 + ze * ps);
        let wpm = ev(q.master.uncertainty.as_ref().unwrap(), s);
        let wps = ev(q.slave.uncertainty.as_ref().unwrap(), s);
        let wd1 = ev(&q.master.friction, s);
        let w1 = ev(&q.force_weight, s);
        close(entry(sys, "u_m", "y_m", s), nm * nm * pm * sh, "u_m -> y_m");
        close(entry(sys, "u_s", "y_s", s), ns * ns * ps * se, "u_s -> y_s");
        // the uncertainty sees the drive's force only: no feedback through the mechanism
        close(entry(sys, "u_m", "z_pm", s), wpm * nm, "u_m -> z_pm");
        close(
            entry(sys, "d1_hat", "z_pm", s),
            wpm * nm * wd1,
            "d1_hat -> z_pm",
        );
        close(entry(sys, "u_s", "z_ps", s), wps * ns, "u_s -> z_ps");
        assert!(entry(sys, "w_pm", "z_pm", s).norm() < 1e-12);
        assert!(entry(sys, "tha_hat", "z_pm", s).norm() < 1e-12);
        // w_pm is a force at the end point: x_m = P_m S_h w_pm, τ_h = −Z_h x_m
        close(entry(sys, "w_pm", "y_m", s), nm * pm * sh, "w_pm -> y_m");
        close(
            entry(sys, "w_pm", "z_f", s),
            -w1 * zh * pm * sh,
            "w_pm -> z_f",
        );
        // friction behind the gear: N_m d₁ at the end point
        close(
            entry(sys, "d1_hat", "y_m", s),
            nm * nm * pm * sh * wd1,
            "d1_hat -> y_m",
        );
        // friction and encoder at the end point: d₁ and x_m
        close(
            entry(se_sys, "d1_hat", "y_m", s),
            pm * sh * wd1,
            "end point d1_hat -> y_m",
        );
        close(
            entry(se_sys, "u_m", "y_m", s),
            nm * pm * sh,
            "end point u_m -> y_m",
        );
        close(
            entry(se_sys, "u_s", "y_s", s),
            ns * ps * se,
            "end point u_s -> y_s",
        );
        close(
            entry(se_sys, "d1_hat", "z_pm", s),
            wpm * wd1,
            "end point d1_hat -> z_pm",
        );
    }
}

/// Eq. (26)'s weight as the text describes it: 20 % at low frequency, 40 % at high frequency,
/// the corners at 5 and 10 Hz.
#[test]
fn the_manipulator_uncertainty_is_20_percent_below_5_hz_and_40_percent_above_10_hz() {
    let w = teleop_qc::case_study::manipulator_uncertainty();
    let at = |hz: f64| {
        w.eval(C64::new(0.0, 2.0 * std::f64::consts::PI * hz))
            .norm()
    };
    assert!((at(0.01) - 0.2).abs() < 1e-4);
    assert!(at(5.0) > 0.2 && at(5.0) < 0.3, "{}", at(5.0));
    assert!(at(10.0) > 0.3 && at(10.0) < 0.4, "{}", at(10.0));
    assert!((at(1e4) - 0.4).abs() < 1e-3);
    assert!(w.is_proper());
}
