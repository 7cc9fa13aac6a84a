//! `teleop qc --case-study --reading`: the two named readings of seed 003's Fig. 3, and bad
//! readings.

mod common;
use common::run_with;
use serde_json::Value;

fn json(s: &str) -> Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("{e}: {s}"))
}

/// One FMASTER cell at (1, 1) in both readings: the geared reading (the default) carries the
/// manipulator uncertainty and gives the larger force error (docs/commands/qc.md).
#[test]
fn case_study_readings_differ_as_documented() {
    let q = |reading: Option<&str>| {
        let mut args = vec![
            "qc",
            "--case-study",
            "--grid",
            "1",
            "--configs",
            "FMASTER",
            "--tol",
            "0.3",
            "--json",
        ];
        if let Some(r) = reading {
            args.extend(["--reading", r]);
        }
        let r = run_with(&args, None);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let v = json(&r.stdout);
        let name = v["name"].as_str().unwrap().to_string();
        (name, v["best_force"][0]["q"].as_f64().unwrap())
    };
    let (geared_name, geared) = q(None);
    let (plain_name, plain) = q(Some("plain"));
    assert!(geared_name.contains("geared"), "{geared_name}");
    assert!(plain_name.contains("plain"), "{plain_name}");
    assert!(geared > 2.0 * plain, "geared {geared} vs plain {plain}");
}

#[test]
fn unknown_readings_and_readings_without_the_case_study_are_bad_input() {
    let r = run_with(&["qc", "--case-study", "--reading", "magic"], None);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--reading"), "{}", r.stderr);
    assert!(r.stderr.contains("geared"), "{}", r.stderr);
    let r = run_with(
        &[
            "qc",
            &common::example("qc_phantom.toml"),
            "--reading",
            "plain",
        ],
        None,
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
}
