//! `teleop analyze` on the built binary: the built-in default (seed 000 Table I, PFPF at zero
//! delay), every example scenario, the JSON contract of issue 3 §4, --w, --plots, bad scenarios.

mod common;
use common::*;
use serde_json::Value;

fn pairs(v: &Value) -> Vec<(f64, f64)> {
    v.as_array()
        .expect("a list of [re, im]")
        .iter()
        .map(|z| (z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
        .collect()
}

#[test]
fn builtin_default_is_seed_000_pfpf_at_zero_delay() {
    let v = json(&["analyze", "--json", "--w", "logspace:-2,3,40"], None);
    assert_eq!(v["scenario"]["architecture"], "PFPF");
    assert_eq!(v["scenario"]["system"], "human");
    assert_eq!(v["scenario"]["delay"], 0.0);
    // the keys of the contract
    for k in ["w", "h11", "h12", "h21", "h22"] {
        assert!(v["hybrid"][k].is_array(), "hybrid.{k}");
    }
    assert_eq!(pairs(&v["hybrid"]["h11"]).len(), 40);
    for k in ["poles", "stable", "neutral_modes", "rightmost_root"] {
        assert!(v["closed_loop"].get(k).is_some(), "closed_loop.{k}");
    }
    for (obj, k) in [
        ("delay_independent", "value"),
        ("delay_independent", "holds"),
        ("passivity", "max_scattering_norm"),
        ("passivity", "passive"),
        ("llewellyn", "absolutely_stable"),
        ("llewellyn", "min_eta"),
        ("z_width", "w"),
        ("z_width", "z_min"),
        ("z_width", "z_max"),
    ] {
        assert!(v[obj].get(k).is_some(), "{obj}.{k}");
    }
    assert!(v.get("delay_margin").is_some() && v.get("sampled").is_some());
    // PFPF at tau = 0, k_fo = 1: h12 = 1, h22 = 0 exactly (seed 000 eqs. (16), (18))
    for (re, im) in pairs(&v["hybrid"]["h12"]) {
        assert!((re - 1.0).abs() < 1e-12 && im.abs() < 1e-12);
    }
    for (re, im) in pairs(&v["hybrid"]["h22"]) {
        assert!(re.abs() < 1e-12 && im.abs() < 1e-12);
    }
    assert_eq!(v["closed_loop"]["stable"], true);
    assert_eq!(pairs(&v["closed_loop"]["poles"]).len(), 6);
    let margin = v["delay_margin"].as_f64().expect("a finite delay margin");
    assert!(margin > 0.0);
    assert_eq!(v["routh_hurwitz"]["holds"], true);
}

#[test]
fn every_example_scenario_analyses() {
    let dir = repo_root().join("examples");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let first = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with('#'))
            .unwrap_or("");
        if path.extension().is_some_and(|e| e == "toml") && first.starts_with("system") {
            let p = path.to_string_lossy().into_owned();
            let v = json(&["analyze", &p, "--json", "--w", "logspace:-1,2,12"], None);
            assert_eq!(pairs(&v["hybrid"]["h21"]).len(), 12, "{p}");
            let r = run(&["analyze", &p, "--w", "1,10"]);
            assert_eq!(r.code, 0, "{p}: {}", r.stderr);
            assert!(r.stdout.contains("closed loop"), "{p}: {}", r.stdout);
            n += 1;
        }
    }
    assert!(n >= 13, "expected the example scenarios, found {n}");
}

#[test]
fn sampled_peb_reports_the_gain_limit_beside_condition_9() {
    let v = json(
        &[
            "analyze",
            &example("robot_peb_sampled.toml"),
            "--json",
            "--w",
            "1,10,100",
        ],
        None,
    );
    let s = &v["sampled"];
    assert_eq!(s["stable"], true);
    let exact = s["max_stable_gain"].as_f64().unwrap();
    let eq9 = s["condition9"]["max_gain"].as_f64().unwrap();
    assert!(eq9 < exact, "{eq9} vs {exact}");
    assert_eq!(s["condition9"]["holds"], true);
    assert!(v["delay_margin"].is_null());
    // the scenario is stable at its period, so the longest stable period is longer
    let t_max = s["max_stable_period"].as_f64().unwrap();
    assert!(t_max > s["period"].as_f64().unwrap(), "{t_max}");
}

#[test]
fn a_sampled_frequency_above_nyquist_is_bad_input() {
    // robot_peb_sampled.toml samples at 1 ms: π/T ≈ 3141.6 rad/s
    let r = run(&[
        "analyze",
        &example("robot_peb_sampled.toml"),
        "--w",
        "1,10,5000",
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("--w") && r.stderr.contains("Nyquist"),
        "{}",
        r.stderr
    );
}

#[test]
fn plots_are_written() {
    let dir = std::env::temp_dir().join(format!("teleop-analyze-plots-{}", std::process::id()));
    let d = dir.to_string_lossy().into_owned();
    let v = json(
        &[
            "analyze",
            "--json",
            "--w",
            "logspace:-1,2,20",
            "--plots",
            &d,
        ],
        None,
    );
    let written = v["plots"].as_array().unwrap();
    assert_eq!(written.len(), 5);
    for name in [
        "hybrid_magnitude",
        "hybrid_phase",
        "z_width",
        "scattering",
        "poles",
    ] {
        let svg = std::fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("<path"), "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_scenarios_exit_2_naming_file_key_and_line() {
    let good = std::fs::read_to_string(repo_root().join("examples/human_pfpf.toml")).unwrap();
    let cases = [
        (
            "unknown architecture",
            good.replace("\"PFPF\"", "\"XYZ\""),
            "unknown architecture",
        ),
        (
            "negative mass",
            good.replace("m_n = 0.02", "m_n = -0.02"),
            "novice.m_n",
        ),
        ("missing gain", good.replace("k_fn = 0.01", ""), "k_fn"),
        (
            "NaN",
            good.replace("k_e = 10.0", "k_e = nan"),
            "environment.k_e",
        ),
        (
            "negative delay",
            good.replace("delay = 0.0", "delay = -0.1"),
            "channel.delay",
        ),
        (
            "unknown key",
            good.replace("k_n = 1.0", "k_n = 1.0\nk_q = 2.0"),
            "k_q",
        ),
    ];
    for (what, text, want) in cases {
        let r = run_with(&["analyze", "-"], Some(&text));
        assert_eq!(r.code, 2, "{what}: {}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{what}: {}", r.stderr);
        assert!(
            r.stderr.contains("<stdin>") && r.stderr.contains(want) && r.stderr.contains("line "),
            "{what}: {}",
            r.stderr
        );
    }
    fails(
        &["analyze", "no/such/file.toml"],
        None,
        2,
        &["no/such/file.toml"],
    );
}

/// Issue 14 class 1: a sampled scenario's delay is in the analysis (it used to be dropped), and
/// one that is not a whole number of periods is a bad input for both commands (exit 2, one
/// line naming the key and the nearest allowed delays).
#[test]
fn hardening_class1_sampled_delay_is_analysed_or_rejected() {
    let text = std::fs::read_to_string(example("robot_peb_sampled.toml")).unwrap();
    let with = |d: &str| text.replace("delay = 0.0 ", &format!("delay = {d} "));
    let v0 = json(&["analyze", "--json", "-"], Some(&text));
    let v1 = json(&["analyze", "--json", "-"], Some(&with("0.005")));
    assert_eq!(v0["sampled"]["delay_periods"], 0);
    assert_eq!(v1["sampled"]["delay_periods"], 5);
    assert_ne!(
        v0["sampled"]["spectral_radius"],
        v1["sampled"]["spectral_radius"]
    );
    assert_ne!(
        v0["sampled"]["max_stable_gain"],
        v1["sampled"]["max_stable_gain"]
    );
    for cmd in ["analyze", "simulate"] {
        fails(
            &[cmd, "-"],
            Some(&with("0.0055")),
            2,
            &[
                "channel.delay",
                "multiple of sampling.period",
                "0.005 s",
                "0.006 s",
            ],
        );
    }
}

#[test]
fn hardening_class2_delayed_examples_say_which_method_decided() {
    for name in [
        "human_general.toml",
        "human_m.toml",
        "human_mp.toml",
        "human_mfp.toml",
        "robot_peb_delay.toml",
    ] {
        let p = example(name);
        let v = json(&["analyze", &p, "--json", "--w", "1,10"], None);
        let verdict = &v["closed_loop"]["verdict"];
        assert_eq!(
            verdict["method"], "stability_switching",
            "{name}: {verdict}"
        );
        assert_eq!(verdict["proved"], true, "{name}");
        assert!(verdict["reason"].is_null(), "{name}: {verdict}");
        assert_eq!(verdict["unstable_at_zero_delay"], 0, "{name}");
        assert_eq!(
            verdict["stability"], v["closed_loop"]["stability"],
            "{name}"
        );
        assert_ne!(v["closed_loop"]["stability"], "unverified", "{name}");
        if let Some(m) = v["delay_margin"].as_f64() {
            let next = verdict["next_crossing"]["tau"].as_f64().unwrap();
            assert!((next - m).abs() <= 1e-9 * m, "{name}: {next} vs {m}");
        }
        let r = run(&["analyze", &p, "--w", "1,10"]);
        assert_eq!(r.code, 0, "{name}: {}", r.stderr);
        assert!(!r.stdout.contains("UNVERIFIED"), "{name}: {}", r.stdout);
        assert!(
            r.stdout
                .contains("(proved by stability switching: 0 unstable roots at τ = 0"),
            "{name}: {}",
            r.stdout
        );
        // the collocation's incomplete resolution is explained beside the proved verdict
        assert!(
            !r.stdout.contains("NOT fully resolved"),
            "{name}: {}",
            r.stdout
        );
        assert!(
            r.stdout.contains("the verdict above does not rest on it"),
            "{name}: {}",
            r.stdout
        );
    }
}

#[test]
fn hardening_class2_a_delay_at_a_crossing_is_not_decided_by_switching_and_says_why() {
    // robot_peb_delay.toml at its delay margin (the first crossing, 0.04848264785 s)
    let text = std::fs::read_to_string(example("robot_peb_delay.toml")).unwrap();
    let at = text.replace("delay = 0.02", "delay = 0.04848264785");
    assert_ne!(at, text);
    let v = json(&["analyze", "-", "--json", "--w", "1,10"], Some(&at));
    let verdict = &v["closed_loop"]["verdict"];
    // the root on the axis is within the axis tolerance there: collocation, which resolves the
    // right half-plane at this delay, calls it marginal; switching declines
    assert_eq!(verdict["method"], "collocation", "{verdict}");
    assert_eq!(v["closed_loop"]["stability"], "marginal");
    assert_eq!(v["closed_loop"]["stable"], false);
    let why = verdict["reason"].as_str().unwrap();
    assert!(
        why.contains("within numerical tolerance of a crossing"),
        "{why}"
    );
    let r = run_with(&["analyze", "-", "--w", "1,10"], Some(&at));
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout
            .contains("marginal (proved by spectral collocation")
            && r.stdout
                .contains("stability switching did not decide: τ = "),
        "{}",
        r.stdout
    );
}
