//! Analog PD design (seed 002 §5): the paper's figures from examples/fpaa_seed002.toml, eq. (10)
//! inverted, the exact CAM response, and infeasible designs named by their constraint.

use teleop_ident::fpaa::{design, FpaaDesign, Gear};
use teleop_ident::IdentError;

fn example() -> FpaaDesign {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/fpaa_seed002.toml"
    );
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn reproduces_the_papers_figures() {
    let d = example();
    let s = design(&d).unwrap();
    assert_eq!(s.gear_ratio, 70.0, "K_g = 5 x 14");
    assert!((s.max_torque - 1.2).abs() < 0.01, "T_max {}", s.max_torque);
    assert!((s.max_force - 10.0).abs() < 0.05, "F_max {}", s.max_force);
    // the default amplifier sits on the bound R4/R5 = 3.3/7.1
    assert!((1.0 / s.amplifier_ratio - 3.3 / 7.1).abs() < 1e-15);
    assert!(s.checks.iter().all(|c| c.ok));
    // eq. (10) holds for the chosen CAM gains
    let (kp, kd, fc) = (d.controller.kp, d.controller.kd, d.controller.clock_hz);
    assert!((s.g1 - s.g * s.g2 - kp).abs() < 1e-12);
    assert!((s.g * s.g2 / fc - kd).abs() < 1e-15);
    assert!(s.g2 <= 100.0 && s.g >= 0.01);
    // peak voltages by hand: |2 + 0.628j| * 1.5
    let v_pd = (kp * kp + (31.4 * kd) * (31.4 * kd)).sqrt() * 1.5;
    assert!((s.v_pd_peak - v_pd).abs() < 1e-12);
    assert!((s.v_ref_peak - v_pd * 7.1 / 3.3).abs() < 1e-12);
    assert!((s.max_error_allowed - 3.3 / (v_pd / 1.5)).abs() < 1e-12);
}

#[test]
fn cam_deviation_follows_the_first_order_error() {
    // G1 - G G2 e^{-jw/Fc} - (Kp + jw Kd) = G G2 (1 - jw/Fc - e^{-jw/Fc}) ~ G G2 (w/Fc)^2 / 2
    let mut d = example();
    for fc in [1e3, 1e4, 1e5] {
        d.controller.clock_hz = fc;
        d.controller.gain_range = None;
        let s = design(&d).unwrap();
        let w = d.signals.error_frequency;
        let k = (d.controller.kp.powi(2) + (w * d.controller.kd).powi(2)).sqrt();
        let predicted = d.controller.kd * fc * (w / fc).powi(2) / 2.0 / k;
        assert!(
            (s.cam_deviation / predicted - 1.0).abs() < 0.05,
            "{fc}: {} vs {predicted}",
            s.cam_deviation
        );
    }
}

#[test]
fn infeasible_designs_name_the_constraint_and_the_excess() {
    let mut d = example();
    d.signals.max_error = 2.0; // |V_ref| = 7.1/3.3 * 2.096 * 2 = 9.02 > 7.1; V_PD 4.19 > 3.3
    match design(&d).unwrap_err() {
        IdentError::Infeasible {
            constraint,
            value,
            limit,
            ..
        } => {
            assert!(constraint.contains("(19b)"), "{constraint}");
            assert!((limit - 3.3).abs() < 1e-15 && value > 4.19 && value < 4.2);
        }
        e => panic!("{e}"),
    }
    let mut d = example();
    d.amplifier.ratio = Some(2.0); // R4/R5 * 7.1 = 3.55 > 3.3
    let e = design(&d).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("(19c)") && text.contains("3.55 > 3.3 V"),
        "{text}"
    );
    assert!(text.contains("7.576%"), "{text}");
    let mut d = example();
    d.motor.required_force = Some(12.0);
    assert!(design(&d)
        .unwrap_err()
        .to_string()
        .contains("force capability"));
    let mut d = example();
    d.controller.kd = 0.2; // G1 = 402 > 100
    assert!(design(&d).unwrap_err().to_string().contains("CAM gain G1"));
    let mut d = example();
    d.rails.v_ref_max = 13.0;
    assert!(design(&d).unwrap_err().to_string().contains("(14)"));
}

#[test]
fn malformed_problems_are_input_errors() {
    let mut d = example();
    d.controller.clock_hz = 0.0;
    assert!(matches!(design(&d), Err(IdentError::Invalid(m)) if m.contains("clock_hz")));
    let mut d = example();
    d.motor.current_gain = Some(0.3);
    assert!(matches!(design(&d), Err(IdentError::Invalid(m)) if m.contains("exactly one")));
    let mut d = example();
    d.motor.gear = Gear::Stages(vec![]);
    assert!(design(&d).is_err());
    // an unknown key is rejected by the file format
    let text = "[controller]\nkp = 1.0\nkd = 0.0\nclock_hz = 1e3\ncolour = 1\n";
    let e = toml::from_str::<FpaaDesign>(text).unwrap_err().to_string();
    assert!(e.contains("colour"), "{e}");
}

#[test]
fn current_gain_gives_the_same_capability() {
    let mut d = example();
    d.motor.max_current = None;
    d.motor.current_gain = Some(2.24 / 7.1);
    let s = design(&d).unwrap();
    assert!((s.max_current - 2.24).abs() < 1e-12);
    d.motor.gear = Gear::Ratio(70.0);
    assert_eq!(design(&d).unwrap().gear_ratio, 70.0);
}

/// Issue 14 class 7: a range is exactly `[lo, hi]`; TOML used to drop a third element.
#[test]
fn hardening_class7_fpaa_ranges_have_exactly_two_elements() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/fpaa_seed002.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    for (from, to) in [
        (
            "gain_range = [0.01, 100.0]",
            "gain_range = [0.01, 100.0, 5.0]",
        ),
        ("gain_range = [0.01, 100.0]", "gain_range = [0.01]"),
        (
            "sensor_range = [-1.5, 1.5]",
            "sensor_range = [-1.5, 1.5, 0.0]",
        ),
        ("sensor_range = [-1.5, 1.5]", "sensor_range = []"),
    ] {
        assert!(text.contains(from));
        let bad = text.replace(from, to);
        let e = toml::from_str::<FpaaDesign>(&bad).unwrap_err();
        assert!(
            e.message().contains("invalid length") && e.message().contains("[lo, hi]"),
            "{to}: {}",
            e.message()
        );
    }
    // the example itself still reads
    assert_eq!(example().controller.gain_range, Some([0.01, 100.0]));
}
