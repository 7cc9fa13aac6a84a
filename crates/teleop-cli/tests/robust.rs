//! `teleop robust`: the JSON shape, the margin's bracket and its verification, seed 000
//! Table IV, exit codes and one-line errors naming the file, key or option.

mod common;
use common::{example, fails, json};

/// A scenario file in the temporary directory (removed when dropped).
struct TempFile(std::path::PathBuf);
impl TempFile {
    fn new(name: &str, text: &str) -> Self {
        let p = std::env::temp_dir().join(format!("teleop-robust-{}-{name}", std::process::id()));
        std::fs::write(&p, text).unwrap();
        TempFile(p)
    }
    fn path(&self) -> &str {
        self.0.to_str().unwrap()
    }
}
impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn one_group_margin_is_bracketed_and_verified() {
    let file = example("human_pfpf_uncertain.toml");
    let v = json(&["robust", &file, "--group", "environment", "--json"], None);
    let m = &v["margins"][0];
    assert_eq!(m["uncertainty"], "environment");
    assert_eq!(m["parameters"], serde_json::json!(["k_e", "b_e"]));
    let (lo, hi) = (
        m["k_lower"].as_f64().unwrap(),
        m["k_upper"].as_f64().unwrap(),
    );
    assert!(lo > 1.0 && lo <= hi && (hi - lo) / hi < 0.05, "{m}");
    let wc = m["critical_frequency"].as_f64().unwrap();
    let ver = &m["verification"];
    assert!(ver["error"].is_null(), "{ver}");
    assert!(ver["distance"].as_f64().unwrap() < 1e-6, "{ver}");
    assert!((ver["root"][1].as_f64().unwrap().abs() - wc).abs() < 1e-6 * wc.max(1.0));
    // the destabilising k_e is the nominal 10 scaled by 1 + delta/10
    let d = m["delta"]["k_e"].as_f64().unwrap();
    let k_e = m["values"]["k_e"].as_f64().unwrap();
    assert!((k_e - 10.0 * (1.0 + 0.1 * d)).abs() < 1e-9);
    assert_eq!(v["gains"]["k_fo"], 1.0);
    assert!(v["single"].as_array().unwrap().is_empty());
}

#[test]
fn a_robot_scenario_gives_its_groups() {
    let file = example("robot_peb_uncertain.toml");
    let v = json(
        &[
            "robust", &file, "--group", "operator", "--points", "20", "--json",
        ],
        None,
    );
    let m = &v["margins"][0];
    assert_eq!(m["parameters"], serde_json::json!(["m_h", "b_h", "k_h"]));
    assert!(m["k_lower"].as_f64().unwrap() <= m["k_upper"].as_f64().unwrap());
}

#[test]
fn bad_input_exits_2_with_the_key_or_option() {
    let file = example("human_pfpf_uncertain.toml");
    fails(
        &["robust", &file, "--group", "hands"],
        None,
        2,
        &["--group", "hands"],
    );
    fails(
        &["robust", &example("human_pfpf.toml")],
        None,
        2,
        &["[uncertainty]"],
    );
    let src = std::fs::read_to_string(&file).unwrap();
    let bad = TempFile::new(
        "range.toml",
        &src.replace("k_e = { percent = 10 }", "k_e = { range = [20.0, 30.0] }"),
    );
    fails(
        &["robust", bad.path()],
        None,
        2,
        &["uncertainty.k_e", "line", "nominal"],
    );
    let bad = TempFile::new(
        "unknown.toml",
        &src.replace("k_e = { percent = 10 }", "k_x = { percent = 10 }"),
    );
    fails(
        &["robust", bad.path()],
        None,
        2,
        &["uncertainty.k_x", "unknown parameter"],
    );
}

#[test]
fn a_nominally_unstable_loop_exits_1() {
    // PF without local feedback has a neutral mode (an exact zero eigenvalue, docs/seed-notes.md)
    let src = std::fs::read_to_string(example("human_pf.toml")).unwrap();
    let f = TempFile::new(
        "pf.toml",
        &format!("{src}\n[uncertainty]\nk_e = {{ percent = 10 }}\n"),
    );
    fails(
        &["robust", f.path()],
        None,
        1,
        &["nominal loop is not stable"],
    );
}

/// Seed 000 Table IV with our gains (PFPF, k_fo = 1, k_pn = 2, k_fn = 0.01, zero delay) and
/// every Table I parameter ± 10 %: the margins per group, with all uncertain and per
/// parameter, and the average beside the paper's ≈ 37 %; every bracket within 5 % and
/// certified on all frequencies. Several minutes in the test profile on a loaded machine (the
/// ten-parameter margin is about 130 interval tests, each a 16 × 16 mixed-μ bound with 16
/// real blocks): run with --ignored; the fast tests below check the method on one parameter.
#[test]
#[ignore = "minutes: twenty margins, one with ten parameters"]
fn seed_000_table_iv() {
    let file = example("human_pfpf_uncertain.toml");
    let v = json(&["robust", &file, "--points", "30", "--json"], None);
    let margins = v["margins"].as_array().unwrap();
    let labels: Vec<&str> = margins
        .iter()
        .map(|m| m["uncertainty"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["operator", "novice", "environment", "all"]);
    for m in margins.iter().chain(v["single"].as_array().unwrap()) {
        let (lo, hi) = (
            m["k_lower"].as_f64().unwrap(),
            m["k_upper"].as_f64().unwrap(),
        );
        assert!(lo > 0.0 && lo <= hi * (1.0 + 1e-9), "{m}");
    }
    for m in margins.iter().chain(v["single"].as_array().unwrap()) {
        assert!(m["relative_gap"].as_f64().unwrap() < 0.05, "{m}");
        assert_eq!(m["certified"], true, "{m}");
    }
    let avg = v["average_all_percent"]["capped"].as_f64().unwrap();
    println!("average acceptable variation with all parameters uncertain: {avg:.1}% (seed 000: about 37%)");
    assert!(avg > 10.0 && avg < 100.0);
}

/// The example with only the environment's k_e uncertain and an explicit `[analysis] w`.
fn k_e_only(tag: &str, w: &str) -> TempFile {
    let src = std::fs::read_to_string(example("human_pfpf_uncertain.toml")).unwrap();
    let head = src.split("[uncertainty]").next().unwrap();
    TempFile::new(
        &format!("k_e_only_{tag}.toml"),
        &format!("{head}[analysis]\nw = {w}\n\n[uncertainty]\nk_e = {{ percent = 10 }}\n"),
    )
}

#[test]
fn points_wins_over_the_scenario_grid_and_the_margin_is_certified() {
    let f = k_e_only("points", "[0.5, 1.0, 2.0]");
    let v = json(
        &["robust", f.path(), "--group", "environment", "--json"],
        None,
    );
    assert_eq!(v["grid_points"], 3, "{v}");
    let m = &v["margins"][0];
    assert_eq!(m["certified"], true, "{m}");
    let (lo, hi) = (
        m["k_lower"].as_f64().unwrap(),
        m["k_upper"].as_f64().unwrap(),
    );
    // one parameter: no regularisation cost any more, only the 1 % level margin
    assert!(lo <= hi && (hi - lo) / hi < 0.015, "{m}");
    let v = json(
        &[
            "robust",
            f.path(),
            "--group",
            "environment",
            "--points",
            "7",
            "--json",
        ],
        None,
    );
    assert_eq!(v["grid_points"], 7, "{v}");
    let m2 = &v["margins"][0];
    // the certificate covers every frequency whatever the grid: the same bracket to the margin
    let lo2 = m2["k_lower"].as_f64().unwrap();
    assert!(lo2 <= hi && (hi - lo2) / hi < 0.015, "{m2}");
}

#[test]
fn a_group_without_declared_parameters_is_the_flags_error() {
    let f = k_e_only("group", "[0.5, 1.0, 2.0]");
    fails(
        &["robust", f.path(), "--group", "novice"],
        None,
        2,
        &["--group", "novice", "declared: k_e"],
    );
    fails(
        &[
            "robust",
            f.path(),
            "--group",
            "operator",
            "--wcgain",
            "x_o_star,x_n",
        ],
        None,
        2,
        &["--group", "operator"],
    );
}

#[test]
fn wcgain_takes_a_difference_of_outputs() {
    let f = k_e_only("wcgain", "[0.5, 1.0, 2.0]");
    let v = json(
        &["robust", f.path(), "--wcgain", "x_o_star,x_o-x_n", "--json"],
        None,
    );
    let g = &v["wcgain"];
    assert_eq!(g["to"], "x_o-x_n");
    let (lo, hi) = (g["lower"].as_f64().unwrap(), g["upper"].as_f64().unwrap());
    assert!(lo > 0.0 && lo <= hi && hi <= lo * 1.01, "{g}");
    assert!(
        g["verified"]["relative_error"].as_f64().unwrap() < 1e-6,
        "{g}"
    );
    fails(
        &["robust", f.path(), "--wcgain", "x_o_star,x_o-x_q"],
        None,
        2,
        &["--wcgain", "\"x_q\"", "difference"],
    );
}
