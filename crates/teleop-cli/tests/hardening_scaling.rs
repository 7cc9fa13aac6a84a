//! Issue 14 classes 5 and 7 on the built binary: extreme scales give the right answer or an
//! honest error, never a wrong number with exit 0; fixed-length lists are checked.

mod common;
use common::{example, fails, json};

fn tmp_file(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("teleop-scaling-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

const MSD_A: &str = r#""a": [[0, 1], [-4, -0.4]], "b": [[0], [1]], "c": [[1, 0]]"#;

#[test]
fn hardening_class5_norm_with_a_huge_feedthrough_is_stable() {
    // `lti poles` calls it stable; `lti norm` called it unstable (γ² overflowed)
    let sys = tmp_file("d160.json", &format!("{{{MSD_A}, \"d\": [[1e160]]}}"));
    let v = json(&["lti", "norm", &sys, "--hinf", "--json"], None);
    assert_eq!(v["stable"], true, "{v}");
    let h = v["hinf"].as_f64().unwrap();
    assert!((h / 1e160 - 1.0).abs() < 1e-12, "{v}");
    // a norm beyond the double range: exit 1 with the reason
    let big = tmp_file(
        "big.json",
        r#"{"a": [[-1]], "b": [[1e200]], "c": [[1e200]], "d": [[0]]}"#,
    );
    fails(
        &["lti", "norm", &big, "--hinf"],
        None,
        1,
        &["double-precision range"],
    );
}

#[test]
fn hardening_class5_c2d_with_a_huge_period_keeps_the_dc_gain() {
    let msd = example("mass_spring_damper.json");
    for dt in ["1e20", "1e300"] {
        let v = json(&["lti", "c2d", &msd, "--dt", dt, "--json"], None);
        let b = v["b"][0][0].as_f64().unwrap();
        assert!((b - 0.25).abs() < 1e-12, "dt {dt}: {v}");
    }
    let unstable = example("unstable.json");
    fails(
        &["lti", "c2d", &unstable, "--dt", "1e6"],
        None,
        1,
        &["double-precision range"],
    );
}

#[test]
fn hardening_class5_mu_of_a_tiny_matrix() {
    // examples/mu_matrix.json ({"m": [[[re, im], ...], ...]}) times 1e-200: both bounds came
    // out 0
    let text = std::fs::read_to_string(example("mu_matrix.json")).unwrap();
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    let file = |k: f64| {
        let pairs: Vec<Vec<Vec<f64>>> = m["m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|row| {
                row.as_array()
                    .unwrap()
                    .iter()
                    .map(|z| {
                        z.as_array()
                            .unwrap()
                            .iter()
                            .map(|x| x.as_f64().unwrap() * k)
                            .collect()
                    })
                    .collect()
            })
            .collect();
        tmp_file(
            &format!("mu{k:e}.json"),
            &serde_json::json!({ "m": pairs }).to_string(),
        )
    };
    let base = json(&["mu", &file(1.0), "--blocks", "r1,c1,c1", "--json"], None);
    for k in [1e-200, 1e200] {
        let v = json(&["mu", &file(k), "--blocks", "r1,c1,c1", "--json"], None);
        for key in ["upper", "lower"] {
            let got = v[key].as_f64().unwrap() / k;
            let want = base[key].as_f64().unwrap();
            assert!((got / want - 1.0).abs() < 1e-5, "{k:e} {key}: {v}");
        }
    }
}

#[test]
fn hardening_class5_hinfsyn_at_a_large_fixed_gamma() {
    let plant = example("hinfsyn_unstable_lag.json");
    for g in ["1e10", "1e100"] {
        let v = json(
            &[
                "lti", "hinfsyn", &plant, "--nmeas", "1", "--ncon", "1", "--gamma", g, "--json",
            ],
            None,
        );
        assert_eq!(v["diagnostics"]["closed_loop_stable"], true, "{v}");
        let n = v["diagnostics"]["closed_loop_hinf"].as_f64().unwrap();
        assert!(n < g.parse::<f64>().unwrap(), "{v}");
    }
}

#[test]
fn hardening_class7_fpaa_gain_range_has_two_elements() {
    let text = std::fs::read_to_string(example("fpaa_seed002.toml")).unwrap();
    let bad = text.replace(
        "gain_range = [0.01, 100.0]",
        "gain_range = [0.01, 100.0, 5.0]",
    );
    assert_ne!(bad, text);
    let f = tmp_file("fpaa3.toml", &bad);
    fails(
        &["fpaa", &f],
        None,
        2,
        &["fpaa3.toml", "gain_range", "invalid length 3", "[lo, hi]"],
    );
}

/// Output of a run that exits 0 has no non-finite number where one is promised; a run that
/// cannot give one fails with a reason.
fn no_infinite_result(args: &[&str], stdin: Option<&str>) {
    let r = common::run_with(args, stdin);
    assert!(matches!(r.code, 0..=2), "{args:?}: exit {}", r.code);
    if r.code == 0 {
        for bad in ["inf ", "inf\n", "inf)", "inf,", "NaN", "nan"] {
            assert!(
                !r.stdout.contains(bad),
                "{args:?} printed {bad:?}:\n{}",
                r.stdout
            );
        }
    } else {
        assert_eq!(r.stderr.trim().lines().count(), 1, "{}", r.stderr);
    }
}

#[test]
fn hardening_class5_no_infinite_number_at_the_top_of_the_range() {
    // hinfsyn of a plant whose D22 is 1e300: the closed-loop norm overflowed and was printed
    let plant = tmp_file(
        "hinf_d300.json",
        r#"{"a": [[1.0]], "b": [[0.0, 1.0]], "c": [[0.0], [1.0]], "d": [[0.0, 1.0], [1.0, 1e300]]}"#,
    );
    no_infinite_result(
        &["lti", "hinfsyn", &plant, "--nmeas", "1", "--ncon", "1"],
        None,
    );
    // c2d of a transfer function whose leading coefficient is 2^64: the tf error estimate
    // overflowed ("wrong by about inf relative")
    let tf = tmp_file(
        "tf_2p64.json",
        r#"{"num": [-0.0, 1, 8, 3], "den": [18446744073709551617, 4, 6, 4]}"#,
    );
    no_infinite_result(&["lti", "c2d", &tf, "--dt", "0.1"], None);
    // a sampled PEB with a 1e308 kg slave: every pole was called neutral with |Re| <= inf
    let text = std::fs::read_to_string(example("robot_peb_sampled.toml")).unwrap();
    let heavy = text.replace("m_s = 1.0 ", "m_s = 1e308 ");
    assert_ne!(heavy, text);
    no_infinite_result(&["analyze", "-"], Some(&heavy));
}
