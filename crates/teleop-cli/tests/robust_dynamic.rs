//! `teleop robust` with `[uncertainty.dynamic.<name>]` blocks: the dynamic group and rows, the
//! destabilising Δ(s) in the JSON (an all-pass whose value at ω_c closes the loop on the axis),
//! and one-line errors naming the key.

mod common;
use common::{example, fails, json, run};

#[test]
fn dynamic_blocks_are_a_group_and_rows_with_their_destabilising_delta() {
    let file = example("human_pfpf_dynamic.toml");
    let v = json(&["robust", &file, "--group", "dynamic", "--json"], None);
    let declared = v["dynamic"].as_array().unwrap();
    assert_eq!(declared.len(), 2);
    assert_eq!(declared[0]["name"], "nov");
    assert_eq!(declared[0]["channels"], 2);
    assert_eq!(declared[1]["on"], "environment");
    assert!((declared[1]["weight_peak"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    let m = &v["margins"][0];
    assert_eq!(m["uncertainty"], "dynamic");
    let (lo, hi) = (
        m["k_lower"].as_f64().unwrap(),
        m["k_upper"].as_f64().unwrap(),
    );
    assert!(
        lo > 1.0 && lo <= hi * (1.0 + 1e-12) && (hi - lo) / hi < 0.02,
        "{m}"
    );
    assert_eq!(m["verification"]["verified"], true, "{m}");
    let wc = m["critical_frequency"].as_f64().unwrap();
    for d in m["dynamic"].as_array().unwrap() {
        let delta = &d["delta"];
        // ‖Δ‖∞ = k_upper, an all-pass with its pole in the left half-plane
        assert!(
            (delta["gain"].as_f64().unwrap() - hi).abs() < 1e-9 * hi,
            "{d}"
        );
        let a = delta["all_pass_a"].as_f64().unwrap();
        assert!(a > 0.0 && (delta["pole"].as_f64().unwrap() + a).abs() == 0.0);
        assert!(d["acceptable_percent"].as_f64().unwrap() > 0.0);
    }
    assert!(wc > 0.5 && wc < 3.0, "{wc}");
}

#[test]
fn the_table_shows_dynamic_rows_and_the_all_pass() {
    let file = example("human_pfpf_dynamic.toml");
    let r = run(&["robust", &file, "--points", "30"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for want in [
        "dynamic",
        "nov (W)",
        "env (W)",
        "D_env = ",
        " - s)/(",
        "the same D on 2 channels",
    ] {
        assert!(r.stdout.contains(want), "{want:?} missing:\n{}", r.stdout);
    }
}

#[test]
fn bad_dynamic_blocks_exit_2_naming_the_key() {
    let src = std::fs::read_to_string(example("human_pfpf_dynamic.toml")).unwrap();
    fails(
        &["robust", "-"],
        Some(&src.replace("on = \"environment\"", "on = \"wall\"")),
        2,
        &["uncertainty.dynamic.env.on", "line"],
    );
    fails(
        &["robust", "-"],
        Some(&src.replace(
            "weight = 0.5",
            "weight = { num = [1.0], den = [1.0, -3.0] }",
        )),
        2,
        &["uncertainty.dynamic.env.weight", "not stable"],
    );
    fails(
        &["robust", "-"],
        Some(&src.replace(
            "weight = 0.5",
            "weight = { num = [1.0, 2.0, 0.0], den = [1.0, 1.0] }",
        )),
        2,
        &["uncertainty.dynamic.env.weight", "improper"],
    );
    // a scenario without dynamic blocks asked for the dynamic group
    fails(
        &[
            "robust",
            &example("human_pfpf_uncertain.toml"),
            "--group",
            "dynamic",
        ],
        None,
        2,
        &["--group", "no dynamic block"],
    );
}
