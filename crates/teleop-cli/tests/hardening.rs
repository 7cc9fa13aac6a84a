//! Regressions of issue 14, classes 3 (sizes that drive an allocation are checked against a
//! documented limit before anything is allocated: exit 2, a message that states the limit) and
//! 4 (no NaN or infinity printed as a result: a diverged run says so and exits 1, a value that
//! cannot be computed is `null` with a reason).

mod common;

use common::{example, fails, json, run, run_with};
use std::path::PathBuf;

/// A scratch file holding `text`, named after the test.
fn scratch(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("teleop-hardening-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p: PathBuf = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

fn example_text(name: &str) -> String {
    std::fs::read_to_string(example(name)).unwrap()
}

/// `text` with the first line starting with `key =` replaced by `key = value`.
fn set(text: &str, key: &str, value: &str) -> String {
    let mut done = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if !done && l.split('=').next().is_some_and(|k| k.trim() == key) {
                done = true;
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(done, "no {key} in the text");
    out.join("\n") + "\n"
}

/// The CSV example `name` with column `col` of data row `row` (0-based, after the comments and
/// the header) replaced by `value`.
fn with_cell(name: &str, row: usize, col: usize, value: &str) -> String {
    let mut lines: Vec<String> = example_text(name).lines().map(str::to_string).collect();
    let header = lines.iter().position(|l| !l.starts_with('#')).unwrap();
    let mut cells: Vec<String> = lines[header + 1 + row]
        .split(',')
        .map(str::to_string)
        .collect();
    cells[col] = value.into();
    lines[header + 1 + row] = cells.join(",");
    lines.join("\n") + "\n"
}

/// No token of `text` is a non-finite number.
fn assert_finite_text(text: &str) {
    for w in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
        let w = w.to_ascii_lowercase();
        assert!(
            w != "nan" && w != "inf" && w != "infinity",
            "non-finite number printed: {text}"
        );
    }
}

#[test]
fn hardening_class3_a_huge_delay_is_refused_with_the_limit() {
    // the human-loop engine (passivity control): 1e300 s panicked (capacity overflow, a
    // remainder by zero), 1e9 s aborted on allocation
    let base = example_text("sim_pf_delay_passivity.toml");
    for (delay, steps) in [("1e300", "1e303 steps"), ("1e9", "1e12 steps")] {
        let f = scratch(&format!("delay_{delay}.toml"), &set(&base, "delay", delay));
        fails(
            &["simulate", &f],
            None,
            2,
            &[
                "channel.delay",
                steps,
                "at most 1000000 steps (1000 s) are allowed",
            ],
        );
    }
    // the linear loop too
    let f = scratch(
        "linear_delay.toml",
        &set(&example_text("robot_peb_delay.toml"), "delay", "1e300"),
    );
    let r = run(&["simulate", &f]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("at most"), "{}", r.stderr);
}

#[test]
fn hardening_class3_a_huge_duration_is_refused_before_the_trajectory_is_built() {
    // the human-loop engine built the trajectory (1e9 s of steps) before checking the duration
    fails(
        &[
            "simulate",
            &example("sim_pf_delay_passivity.toml"),
            "--duration",
            "1e9",
        ],
        None,
        2,
        &["simulation.duration", "1e12 steps", "at most 2000000 steps"],
    );
    // a step trajectory of 1e-300 s dwells has more segments than any run has steps
    let text = example_text("human_pfpf.toml")
        + "\n[simulation]\nduration = 1.0\n[simulation.trajectory]\nkind = \"steps\"\ndwell = 1e-300\nmove_time = 1e-300\n";
    let f = scratch("dwell.toml", &text);
    fails(
        &["simulate", &f],
        None,
        2,
        &["simulation.trajectory.dwell", "segments", "at most 2000000"],
    );
}

#[test]
fn hardening_class3_runs_over_the_limit_are_refused() {
    // 2^32 + 1 runs aborted on allocation
    fails(
        &["experiment", "ht-population", "--runs", "4294967297"],
        None,
        2,
        &["--runs", "4294967297", "between 1 and 1000000"],
    );
    fails(
        &["experiment", "ht-population", "--runs", "0"],
        None,
        2,
        &["--runs", "between 1"],
    );
}

#[test]
fn hardening_class3_endless_input_is_read_up_to_the_limit() {
    // /dev/zero was read until memory ran out
    #[cfg(unix)]
    {
        fails(
            &["lti", "poles", "/dev/zero"],
            None,
            2,
            &["/dev/zero", "at most 64 MiB"],
        );
        fails(&["analyze", "/dev/zero"], None, 2, &["at most 64 MiB"]);
        fails(
            &["identify", "hybrid", "/dev/urandom", "--test", "free"],
            None,
            2,
            &["/dev/urandom", "cannot read"],
        );
    }
    // binary garbage on stdin: an error naming stdin, not a panic
    let r = run_with(&["lti", "poles", "-"], Some("\u{0}\u{1}\u{2}"));
    assert_eq!(r.code, 2, "{}", r.stderr);
}

#[test]
fn hardening_class3_system_order_is_bounded() {
    let den: Vec<String> = (0..2002)
        .map(|i| if i == 0 { "1" } else { "0" }.into())
        .collect();
    let f = scratch(
        "big_den.json",
        &format!("{{\"num\": [1], \"den\": [{}]}}", den.join(",")),
    );
    fails(
        &["lti", "poles", &f],
        None,
        2,
        &["2002 coefficients", "at most 2001 (order 2000)"],
    );
    // just at the limit is accepted (a chain of 2000 integrators is order 2000: all poles 0)
    let den: Vec<String> = (0..2001)
        .map(|i| if i == 0 { "1" } else { "0" }.into())
        .collect();
    let f = scratch(
        "limit_den.json",
        &format!("{{\"num\": [1], \"den\": [{}]}}", den.join(",")),
    );
    let r = run(&["lti", "zeros", &f, "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

#[test]
fn hardening_class3_a_sampled_delay_of_too_many_samples_is_refused() {
    // c2d realises the delay as samples; 1e300 s is more than any count of samples converts to
    let f = scratch(
        "delay_lag.json",
        "{\"num\": [1], \"den\": [1, 1], \"delay\": 1e300}",
    );
    let r = run(&["lti", "c2d", &f, "--dt", "0.1"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("1e301 samples") && r.stderr.contains("more than the 10000"),
        "{}",
        r.stderr
    );
}

#[test]
fn hardening_class3_qc_grids_are_bounded() {
    let many: Vec<String> = (1..=400)
        .map(|i| format!("{}", 1.0 + i as f64 / 100.0))
        .collect();
    let list = many.join(",");
    fails(
        &["qc", "--case-study", "--nm", &list, "--ns", &list],
        None,
        2,
        &["640000 cells", "at most 100000"],
    );
}

#[test]
fn hardening_class4_a_diverging_simulation_says_when_and_what_and_exits_1() {
    // the example's own comment: without passivity control the loop diverges; the output was
    // "RMS position error: inf m", "correlation -inf", "oscillation index: nan" with exit 0
    let text = set(
        &example_text("sim_pf_delay_passivity.toml"),
        "enabled",
        "false",
    );
    let f = scratch("diverging.toml", &text);
    for extra in [None, Some("--json")] {
        let mut args = vec!["simulate", f.as_str(), "--duration", "60"];
        args.extend(extra);
        let r = run(&args);
        assert_eq!(r.code, 1, "{}", r.stderr);
        assert!(r.stdout.is_empty(), "{}", r.stdout);
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
        for want in ["diverged at t = ", "up to then", "RMS position error"] {
            assert!(r.stderr.contains(want), "{want}: {}", r.stderr);
        }
        assert_finite_text(r.stderr.split("up to then").nth(1).unwrap());
    }
    // with passivity control the same loop stays bounded and every metric is a number
    let r = run(&["simulate", &example("sim_pf_delay_passivity.toml")]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_finite_text(&r.stdout);
}

#[test]
fn hardening_class4_huge_sensor_noise_is_a_divergence_not_nan() {
    let text = example_text("human_pfpf.toml")
        + "\n[simulation]\nduration = 1.0\n[simulation.sensor]\nforce_noise = 1e300\n";
    let f = scratch("noise.toml", &text);
    let r = run(&["simulate", &f]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("diverged at t = "), "{}", r.stderr);
}

#[test]
fn hardening_class4_one_huge_sample_in_a_log_gives_numbers() {
    // one sample of 1e308 made every covariance overflow: a table of NaN
    let text = with_cell("free_motion.csv", 40, 1, "1e308");
    let f = scratch("huge_sample.csv", &text);
    for extra in [None, Some("--json")] {
        let mut args = vec![
            "identify",
            "hybrid",
            f.as_str(),
            "--test",
            "free",
            "--lags",
            "50",
            "--w",
            "300",
        ];
        args.extend(extra);
        // the estimate of h11 = f_h/x_m is beyond the f64 range: said, not a table of NaN
        fails(
            &args,
            None,
            2,
            &[
                "h11: the estimate at 300 rad/s is beyond the f64 range",
                "about 1e310",
            ],
        );
    }
    // 1e300 fits within the range: numbers (dominated by the outlier, as the data are)
    let f = scratch("large_sample.csv", &text.replace("1e308", "1e300"));
    let r = run(&[
        "identify", "hybrid", &f, "--test", "free", "--lags", "50", "--w", "300",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_finite_text(&r.stdout);
}

#[test]
fn hardening_class4_a_huge_pose_coordinate_is_refused_not_a_residual_of_inf() {
    let f = scratch("huge_pose.csv", &with_cell("pairs.csv", 2, 0, "1e308"));
    fails(&["register", &f, "--robust"], None, 2, &["beyond ±1e100 m"]);
}

#[test]
fn hardening_class4_a_stopped_population_reports_no_nan_and_drops_no_table_silently() {
    // --time-limit 0: every statistic of zero runs was NaN, and the MFP table vanished
    let args = [
        "experiment",
        "ht-population",
        "--quick",
        "--runs",
        "2",
        "--time-limit",
        "0",
    ];
    let r = run(&args);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_finite_text(&r.stdout);
    assert!(r.stdout.contains("INTERRUPTED"), "{}", r.stdout);
    assert!(
        r.stdout.contains("MFP"),
        "MFP is accounted for: {}",
        r.stdout
    );
    let mut with_json = args.to_vec();
    with_json.push("--json");
    let v = json(&with_json, None);
    assert_eq!(v["interrupted"], true);
    let notes: Vec<&str> = v["notes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n.as_str())
        .collect();
    assert!(
        notes.iter().any(|n| n.starts_with("MFP")),
        "the MFP table is accounted for in a note: {notes:?}"
    );
    // any statistic that is not a number is null, and a note says why
    for t in v["tables"].as_array().unwrap() {
        for row in t["rows"].as_array().unwrap() {
            for c in row.as_array().unwrap() {
                assert!(c.is_null() || c.is_string() || c.as_f64().is_some_and(f64::is_finite));
                if c.is_null() {
                    assert!(
                        notes.iter().any(|n| n.contains("not computed")),
                        "{notes:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn hardening_class3_limits_are_documented() {
    use teleop_lti::error::compact;
    use teleop_lti::limits::*;
    let readme = std::fs::read_to_string(common::repo_root().join("docs/README.md")).unwrap();
    let section = readme
        .split("\n## Limits\n")
        .nth(1)
        .expect("docs/README.md has a Limits section");
    let section = section.split("\n## ").next().unwrap();
    let row = |what: &str| {
        section
            .lines()
            .find(|l| l.starts_with('|') && l.contains(what))
            .unwrap_or_else(|| panic!("no Limits row for {what}"))
            .rsplit('|')
            .nth(1)
            .unwrap()
            .trim()
            .to_string()
    };
    assert_eq!(row("simulated steps"), compact(MAX_SIMULATION_STEPS));
    assert_eq!(row("a delay, jitter"), compact(MAX_DELAY_STEPS));
    assert_eq!(row("`c2d` realises"), MAX_DELAY_SAMPLES.to_string());
    assert_eq!(
        row("sampled scenario"),
        MAX_SAMPLED_DELAY_PERIODS.to_string()
    );
    assert_eq!(row("frequency points"), MAX_GRID_POINTS.to_string());
    assert_eq!(row("Monte Carlo runs"), MAX_RUNS.to_string());
    assert_eq!(row("`teleop qc` sweep"), MAX_QC_CELLS.to_string());
    assert_eq!(row("order of a system"), MAX_ORDER.to_string());
    assert_eq!(row("input file"), format!("{} MiB", MAX_INPUT_BYTES >> 20));
    assert!(section.contains(&format!(
        "±{}",
        compact(teleop_sim::scenario_sim::DIVERGENCE_BOUND)
    )));
}

#[test]
fn hardening_class4_an_overflowing_force_capability_is_refused_not_inf() {
    // max_current = 1e308 A: "F_max = inf N" with exit 0
    let text = set(&example_text("fpaa_seed002.toml"), "max_current", "1e308");
    let f = scratch("fpaa_current.toml", &text);
    fails(
        &["fpaa", &f],
        None,
        2,
        &["force capability overflows", "more than 1.8e308"],
    );
}
