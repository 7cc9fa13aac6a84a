//! `teleop mu`: the JSON shape, agreement with known μ values, the destabilising Δ, exit codes
//! and one-line errors naming the file or option.

use serde_json::Value;
mod common;

/// `(exit code, stdout, stderr)` of the binary (tests/common, which also fails on a panic).
fn run(args: &[&str], stdin: &str) -> (i32, String, String) {
    let r = common::run_with(args, Some(stdin));
    (r.code, r.stdout, r.stderr)
}

use common::example;

fn json_of(args: &[&str], stdin: &str) -> Value {
    let (code, out, err) = run(args, stdin);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).expect("one JSON document")
}

#[test]
fn json_has_bounds_gap_and_a_destabilising_delta() {
    let file = example("mu_matrix.json");
    let v = json_of(&["mu", &file, "--blocks", "r1,c1,c1", "--json"], "");
    let (up, lo) = (v["upper"].as_f64().unwrap(), v["lower"].as_f64().unwrap());
    assert!(lo > 0.0 && lo <= up, "{v}");
    assert!((v["gap"].as_f64().unwrap() - (up - lo)).abs() < 1e-12);
    assert!(v["osborne"].as_f64().unwrap() >= up);
    assert!(v["lmi_max_eig"].as_f64().unwrap() <= 0.0);
    assert!(v["residual"].as_f64().unwrap() < 1e-8);
    let d = v["delta"].as_array().unwrap();
    assert_eq!(d.len(), 3);
    let re = |i: usize, j: usize| d[i][j][0].as_f64().unwrap();
    let im = |i: usize, j: usize| d[i][j][1].as_f64().unwrap();
    // the real block is real, and the largest block of Delta has norm 1/lower
    assert_eq!(im(0, 0), 0.0);
    let mag = |i: usize| re(i, i).hypot(im(i, i));
    let biggest = (0..3).map(mag).fold(0.0, f64::max);
    assert!((biggest * lo - 1.0).abs() < 1e-9);
    assert_eq!(re(0, 1), 0.0);
}

/// Regression (issue 14, class 9): `teleop mu` read and wrote complex matrices as separate
/// `re`/`im` arrays while every other command uses `[re, im]` pairs. The pair form gives the
/// same bounds as the old form (still read), and the Δ it writes is itself a matrix file
/// `teleop mu` reads: μ(Δ) for one full block is σ̄(Δ) = 1/lower.
#[test]
fn hardening_class9_mu_reads_and_writes_re_im_pairs() {
    let new = std::fs::read_to_string(example("mu_matrix.json")).unwrap();
    let n: serde_json::Value = serde_json::from_str(&new).unwrap();
    let part = |k: usize| -> Vec<Vec<f64>> {
        (0..3)
            .map(|i| (0..3).map(|j| n["m"][i][j][k].as_f64().unwrap()).collect())
            .collect()
    };
    let old = serde_json::json!({ "re": part(0), "im": part(1) }).to_string();
    let a = json_of(&["mu", "-", "--blocks", "r1,c1,c1", "--json"], &old);
    let b = json_of(&["mu", "-", "--blocks", "r1,c1,c1", "--json"], &new);
    assert_eq!(a["upper"], b["upper"]);
    assert_eq!(a["lower"], b["lower"]);
    let delta = serde_json::json!({ "m": b["delta"] }).to_string();
    let d = json_of(&["mu", "-", "--blocks", "c3x3", "--json"], &delta);
    let lower = b["lower"].as_f64().unwrap();
    assert!(
        (d["upper"].as_f64().unwrap() * lower - 1.0).abs() < 1e-6,
        "{d}"
    );
    // a plain number is a real entry; a malformed entry is named
    let v = json_of(
        &["mu", "-", "--blocks", "c2x2", "--json"],
        r#"{"m": [[3, [4, 0]], [0, 0]]}"#,
    );
    assert!((v["upper"].as_f64().unwrap() - 5.0).abs() < 1e-9, "{v}");
    let (code, _, err) = run(&["mu", "-", "--blocks", "c1"], r#"{"m": [[[1, 2, 3]]]}"#);
    assert_eq!(code, 2);
    assert!(
        err.contains("entry (1, 1)") && err.contains("[re, im]"),
        "{err}"
    );
    let (code, _, err) = run(
        &["mu", "-", "--blocks", "c1"],
        r#"{"m": [[1]], "re": [[1]]}"#,
    );
    assert_eq!(code, 2);
    assert!(err.contains("once"), "{err}");
}

#[test]
fn one_full_block_is_the_largest_singular_value_and_one_scalar_the_spectral_radius() {
    // M = [[3, 4], [0, 0]]: sigma_max = 5, spectral radius 3
    let m = r#"{"re": [[3, 4], [0, 0]]}"#;
    let v = json_of(&["mu", "-", "--blocks", "c2x2", "--json"], m);
    assert!((v["upper"].as_f64().unwrap() - 5.0).abs() < 1e-9, "{v}");
    assert!((v["lower"].as_f64().unwrap() - 5.0).abs() < 1e-9, "{v}");
    let v = json_of(&["mu", "-", "--blocks", "c2", "--json"], m);
    assert!((v["lower"].as_f64().unwrap() - 3.0).abs() < 1e-9, "{v}");
    assert!((v["upper"].as_f64().unwrap() - 3.0).abs() < 3e-3, "{v}");
}

#[test]
fn text_output_reports_both_bounds_and_the_gap() {
    let file = example("mu_matrix.json");
    let (code, out, err) = run(&["mu", &file, "--blocks", "r1,c1,c1"], "");
    assert_eq!(code, 0, "{err}");
    for word in ["upper", "lower", "gap", "destabilising Delta"] {
        assert!(out.contains(word), "{out}");
    }
}

#[test]
fn bad_input_exits_2_naming_the_problem() {
    let file = example("mu_matrix.json");
    let cases: [(&[&str], &str, &str); 6] = [
        (&["mu", &file, "--blocks", "r1,q2"], "", "--blocks"),
        (&["mu", &file, "--blocks", "c1,c1"], "", "needs 2x2"),
        (
            &["mu", "-", "--blocks", "c1"],
            "{\"re\": [[1, 2], [3]]}",
            "row 2",
        ),
        (
            &["mu", "-", "--blocks", "c1"],
            "{\"re\": [[1]], \"imag\": [[0]]}",
            "imag",
        ),
        (&["mu", "-", "--blocks", "c1"], "[1]", "<stdin>"),
        (
            &["mu", "/nonexistent/m.json", "--blocks", "c1"],
            "",
            "/nonexistent/m.json",
        ),
    ];
    for (args, stdin, needle) in cases {
        let (code, _, err) = run(args, stdin);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

#[test]
fn help_describes_the_command() {
    let (code, out, _) = run(&["mu", "--help"], "");
    assert_eq!(code, 0);
    assert!(
        out.contains("--blocks") && out.contains("Fan, Tits & Doyle"),
        "{out}"
    );
}
