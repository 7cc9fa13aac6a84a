//! `teleop experiment`: the list, the tables as text, JSON and CSV, interruption, bad input.

mod common;
use common::{fails, json, run};

#[test]
fn the_list_names_every_experiment_with_its_source() {
    let r = run(&["experiment", "--list"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for name in [
        "peb-sampling",
        "ht-architectures",
        "ht-delay",
        "ht-stiffness",
        "ht-population",
    ] {
        assert!(r.stdout.contains(name), "{name}: {}", r.stdout);
    }
    let v = json(&["experiment", "--list", "--json"], None);
    let list = v["experiments"].as_array().unwrap();
    assert!(list.len() >= 5);
    assert!(list
        .iter()
        .all(|e| e["source"].as_str().unwrap().contains("seed")));
}

#[test]
fn peb_sampling_prints_its_tables_with_the_gains_and_writes_csv() {
    let dir = std::env::temp_dir().join(format!("teleop-experiment-{}", std::process::id()));
    let dir_s = dir.to_string_lossy().into_owned();
    let r = run(&["experiment", "peb-sampling", "--quick", "--csv", &dir_s]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for want in [
        "k_p (N/m)",
        "unstable",
        "condition (9)",
        "parameters:",
        "robots",
    ] {
        assert!(r.stdout.contains(want), "{want}: {}", r.stdout);
    }
    let csv = std::fs::read_to_string(dir.join("peb-sampling_stability_limit.csv")).unwrap();
    assert!(csv.starts_with("T (ms),"), "{csv}");
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let v = json(&["experiment", "peb-sampling", "--quick", "--json"], None);
    assert_eq!(v["name"], "peb-sampling");
    let tables = v["tables"].as_array().unwrap();
    assert_eq!(tables.len(), 3);
    // numbers are numbers, "unstable" is a text
    let free = &tables[0]["rows"];
    assert!(free[0][1].is_f64() && free[2][3] == "unstable", "{free}");
    assert_eq!(v["interrupted"], false);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_population_stopped_by_its_time_limit_says_so() {
    let v = json(
        &[
            "experiment",
            "ht-population",
            "--runs",
            "400",
            "--time-limit",
            "0",
            "--json",
        ],
        None,
    );
    assert_eq!(v["interrupted"], true, "{v}");
    let r = run(&["experiment", "ht-population", "--runs", "8", "--quick"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("over 8 novices"), "{}", r.stdout);
    assert!(!r.stdout.contains("INTERRUPTED"));
}

#[test]
fn bad_names_and_options_are_bad_input() {
    fails(
        &["experiment", "nope"],
        None,
        2,
        &["unknown experiment", "peb-sampling"],
    );
    fails(
        &["experiment", "ht-population", "--runs", "0"],
        None,
        2,
        &["--runs"],
    );
    fails(
        &["experiment", "ht-delay", "--runs", "5"],
        None,
        2,
        &[
            "--runs",
            "ht-delay",
            "draws no random numbers",
            "ht-population",
        ],
    );
    fails(
        &["experiment", "peb-sampling", "--seed", "7"],
        None,
        2,
        &["--seed", "peb-sampling"],
    );
    fails(
        &["experiment", "ht-delay", "--time-limit=-1"],
        None,
        2,
        &["--time-limit"],
    );
    fails(&["experiment"], None, 2, &["NAME"]);
}
