//! Issue 14, classes 8 and 9: errors that give a reason, and text that speaks to users (no
//! internal files or planning in docs and output, units, completions and manual pages, the
//! same scenario header in every command, progress lines, output paths that fail as a bad
//! option).

mod common;
use clap::CommandFactory;
use common::{example, fails, json, repo_root, run, run_with};
use std::path::{Path, PathBuf};

/// What a user-facing text must not contain: files that are not in the repository, and the
/// vocabulary of internal planning.
const FORBIDDEN: [&str; 8] = [
    "NOTES-seeds",
    "ARCHITECTURE.md",
    "STYLE.md",
    "where the issue asks",
    "the issue",
    "issue's",
    "session",
    "shared/design",
];

fn offences(text: &str) -> Vec<&'static str> {
    let lower = text.to_lowercase();
    let mut out: Vec<&'static str> = FORBIDDEN
        .iter()
        .copied()
        .filter(|w| lower.contains(&w.to_lowercase()))
        .collect();
    // "issue N" and "stop N" (planning steps)
    for word in ["issue ", "stop "] {
        let hit = lower.match_indices(word).any(|(i, _)| {
            lower[i + word.len()..]
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit())
        });
        if hit {
            out.push(if word == "issue " {
                "issue N"
            } else {
                "stop N"
            });
        }
    }
    out
}

fn files(dir: &Path, ext: &[&str], out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, ext, out);
        } else if p.extension().is_some_and(|x| ext.iter().any(|e| x == *e)) {
            out.push(p);
        }
    }
}

/// Every help text (`--help` of every command and subcommand, long form) and the manual page.
#[test]
fn hardening_class9_help_and_man_name_no_internal_file_or_planning() {
    fn walk(cmd: &mut clap::Command, name: String, bad: &mut Vec<String>) {
        let help = cmd.render_long_help().to_string();
        for o in offences(&help) {
            bad.push(format!("{name} --help: {o}"));
        }
        let subs: Vec<String> = cmd.get_subcommands().map(|c| c.get_name().into()).collect();
        for s in subs {
            let sub = cmd.find_subcommand_mut(&s).unwrap();
            walk(sub, format!("{name} {s}"), bad);
        }
    }
    let mut bad = Vec::new();
    walk(
        &mut teleop_cli::cli::Cli::command(),
        "teleop".into(),
        &mut bad,
    );
    let man = teleop_cli::manual::man(&[]).unwrap();
    for o in offences(&man) {
        bad.push(format!("teleop man: {o}"));
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The docs, the README and the examples; and every line of library source that is not a
/// comment (so the strings a command prints), besides every comment for the internal files.
#[test]
fn hardening_class9_docs_examples_and_strings_name_no_internal_file_or_planning() {
    let root = repo_root();
    let mut docs = vec![root.join("README.md")];
    files(&root.join("docs"), &["md"], &mut docs);
    files(
        &root.join("examples"),
        &["toml", "json", "csv", "py"],
        &mut docs,
    );
    let mut bad = Vec::new();
    for f in &docs {
        let text = std::fs::read_to_string(f).unwrap();
        for (i, line) in text.lines().enumerate() {
            for o in offences(line) {
                bad.push(format!("{}:{}: {o}", f.display(), i + 1));
            }
        }
    }
    let mut src = Vec::new();
    for c in std::fs::read_dir(root.join("crates")).unwrap() {
        let dir = c.unwrap().path().join("src");
        if dir.is_dir() {
            files(&dir, &["rs"], &mut src);
        }
    }
    assert!(src.len() > 50, "found the sources");
    for f in &src {
        let text = std::fs::read_to_string(f).unwrap();
        for (i, line) in text.lines().enumerate() {
            let comment = line.trim_start().starts_with("//");
            for o in offences(line) {
                let file_ref = [
                    "NOTES-seeds",
                    "ARCHITECTURE.md",
                    "STYLE.md",
                    "shared/design",
                ]
                .contains(&o);
                // regression tests may name the issue they come from; nothing may name the
                // internal files
                if file_ref || !comment {
                    bad.push(format!("{}:{}: {o}", f.display(), i + 1));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn hardening_class9_completions_for_every_shell_and_a_man_page() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let r = run(&["completions", shell]);
        assert_eq!(r.code, 0, "{shell}: {}", r.stderr);
        // every top-level command is offered
        for cmd in [
            "analyze",
            "simulate",
            "robust",
            "qc",
            "experiment",
            "lti",
            "mu",
        ] {
            assert!(r.stdout.contains(cmd), "{shell} lacks {cmd}");
        }
    }
    let r = run(&["completions", "tcsh"]);
    assert_eq!(r.code, 2);
    let man = run(&["man"]);
    assert_eq!(man.code, 0, "{}", man.stderr);
    assert!(
        man.stdout.starts_with(".ie") || man.stdout.contains(".TH teleop"),
        "roff"
    );
    assert!(man.stdout.contains("analyze"));
    let sub = run(&["man", "lti", "norm"]);
    assert_eq!(sub.code, 0, "{}", sub.stderr);
    assert!(
        sub.stdout.contains(".TH teleop-lti-norm"),
        "{}",
        &sub.stdout[..200]
    );
    assert!(sub.stdout.contains("hinf"));
    fails(
        &["man", "nosuch"],
        None,
        2,
        &["COMMAND", "unknown command", "analyze"],
    );
}

/// Seed 000's Table IV comparison is about its human scenarios: a robot scenario's margins are
/// printed without it.
#[test]
fn hardening_class9_robot_robust_does_not_quote_seed_000_table_iv() {
    let r = run(&["robust", &example("robot_peb_uncertain.toml")]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("acceptable % variation"), "{}", r.stdout);
    for w in ["seed 000", "Table IV", "37%"] {
        assert!(!r.stdout.contains(w), "{w}: {}", r.stdout);
    }
    let a = run(&["analyze", &example("robot_peb_uncertain.toml")]);
    assert_eq!(a.code, 0, "{}", a.stderr);
    assert!(!a.stdout.contains("Table IV"), "{}", a.stdout);
}

/// `analyze`, `simulate` and `robust` write the same `"scenario"` header.
#[test]
fn hardening_class9_scenario_header_has_the_same_keys_in_every_command() {
    let f = example("robot_peb_uncertain.toml");
    let heads = [
        json(&["analyze", &f, "--json"], None)["scenario"].clone(),
        json(&["simulate", &f, "--json", "--duration", "0.5"], None)["scenario"].clone(),
        json(&["robust", &f, "--json", "--group", "environment"], None)["scenario"].clone(),
    ];
    let keys =
        |v: &serde_json::Value| -> Vec<String> { v.as_object().unwrap().keys().cloned().collect() };
    for h in &heads {
        assert_eq!(
            keys(h),
            [
                "file",
                "title",
                "system",
                "architecture",
                "delay",
                "sampling_period"
            ],
            "{h}"
        );
        assert_eq!(h, &heads[0]);
    }
    assert_eq!(heads[0]["file"], f.as_str());
    assert_eq!(heads[0]["system"], "robot");
    assert!(heads[0]["sampling_period"].is_null());
    let s = json(
        &["analyze", &example("robot_peb_sampled.toml"), "--json"],
        None,
    );
    assert!(s["scenario"]["sampling_period"].as_f64().unwrap() > 0.0);
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("teleop-h14-text-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An output path that cannot be written is a bad option (exit 2) naming the option, the path
/// and the system's reason, in every command that writes files.
#[test]
fn hardening_class8_output_paths_that_cannot_be_written_exit_2_with_the_reason() {
    let d = scratch("out");
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("sub");
    let under = under_file.to_str().unwrap();
    let pfpf = example("human_pfpf.toml");
    let peb = example("robot_peb.toml");
    fails(
        &["analyze", &pfpf, "--plots", under],
        None,
        2,
        &["--plots", under, "cannot create the directory"],
    );
    fails(
        &["analyze", &pfpf, "--plots", file.to_str().unwrap()],
        None,
        2,
        &["--plots", "not a directory"],
    );
    fails(
        &["simulate", &peb, "--duration", "0.1", "--plots", under],
        None,
        2,
        &["--plots", under],
    );
    let csv = under_file.join("x.csv");
    fails(
        &[
            "simulate",
            &peb,
            "--duration",
            "0.1",
            "--csv",
            csv.to_str().unwrap(),
        ],
        None,
        2,
        &["--csv", "cannot write", csv.to_str().unwrap()],
    );
    fails(
        &[
            "simulate",
            &peb,
            "--duration",
            "0.1",
            "--csv",
            d.to_str().unwrap(),
        ],
        None,
        2,
        &["--csv", "is a directory"],
    );
    fails(
        &["experiment", "peb-sampling", "--quick", "--csv", under],
        None,
        2,
        &["--csv", under],
    );
    fails(
        &["qc", "--case-study", "--out", under],
        None,
        2,
        &["--out", under, "cannot create the directory"],
    );
    fails(
        &["qc", "--case-study", "--plots", under],
        None,
        2,
        &["--plots", under],
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// TOML that ends after `=`, or has a control character in a comment, is reported with a
/// reason (the parser's message can be empty there), in scenario, QC, system and design files.
#[test]
fn hardening_class8_toml_errors_always_have_a_reason() {
    let d = scratch("toml");
    let truncated = "system = \"human\"\narchitecture = \"PFPF\"\n\n[channel]\ndelay =";
    let control = "system = \"human\"\n# a \u{1} comment\narchitecture = \"PFPF\"\n";
    for (name, text) in [("truncated.toml", truncated), ("control.toml", control)] {
        let f = d.join(name);
        std::fs::write(&f, text).unwrap();
        let f = f.to_str().unwrap();
        for cmd in [
            vec!["analyze", f],
            vec!["simulate", f],
            vec!["robust", f],
            vec!["qc", f],
        ] {
            let r = run(&cmd);
            assert_eq!(r.code, 2, "{cmd:?}: {}", r.stderr);
            let line = r.stderr.trim_end();
            assert_eq!(line.lines().count(), 1, "{line}");
            // the file is named once, and something follows the last colon
            assert_eq!(line.matches(f).count(), 1, "{line}");
            let reason = line.rsplit(": ").next().unwrap();
            assert!(reason.len() > 10, "{cmd:?}: no reason in {line:?}");
            assert!(!line.ends_with(':'), "{line}");
        }
    }
    let sys = d.join("sys.toml");
    std::fs::write(&sys, "num = [1]\nden =").unwrap();
    let r = run(&["lti", "poles", sys.to_str().unwrap()]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("line 2") && r.stderr.contains("value"),
        "{}",
        r.stderr
    );
    let r = run_with(&["fpaa", "-"], Some("[controller]\nk_p =\n"));
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(!r.stderr.trim_end().ends_with(':'), "{}", r.stderr);
    let _ = std::fs::remove_dir_all(&d);
}

/// A 40 KB key is echoed shortened, on one line.
#[test]
fn hardening_class8_a_huge_unknown_key_is_shortened() {
    let key = "k".repeat(40_000);
    let text = format!("system = \"human\"\narchitecture = \"PFPF\"\n[channel]\n{key} = 1\n");
    let r = run_with(&["analyze", "-"], Some(&text));
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.len() < 1000, "{} bytes", r.stderr.len());
}

/// A computation error of `simulate` and `robust` names the file once.
#[test]
fn hardening_class8_a_failed_computation_names_the_file_once() {
    // PF without local feedback: a neutral mode, robust needs a stable nominal loop (exit 1)
    let d = scratch("once");
    let pf = d.join("pf.toml");
    let text = std::fs::read_to_string(example("human_pf.toml")).unwrap()
        + "\n[uncertainty]\nm_n = { percent = 10 }\n";
    std::fs::write(&pf, text).unwrap();
    let f = pf.to_str().unwrap();
    let r = run(&["robust", f]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert_eq!(r.stderr.matches(f).count(), 1, "{}", r.stderr);
    let _ = std::fs::remove_dir_all(&d);
}

/// `--progress` writes whole lines when stderr is not a terminal (the tests' stderr is a pipe).
#[test]
fn hardening_class9_progress_writes_lines_when_stderr_is_not_a_terminal() {
    let r = run(&["robust", &example("robot_peb_uncertain.toml"), "--progress"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let lines: Vec<&str> = r.stderr.lines().collect();
    assert!(!lines.is_empty(), "no progress");
    assert!(
        lines.iter().all(|l| l.starts_with("teleop robust: ")),
        "{lines:?}"
    );
    assert!(lines.last().unwrap().contains("(100%)"), "{lines:?}");
    assert!(
        !r.stderr.contains('\r') && !r.stderr.contains('\u{1b}'),
        "no bar"
    );
    // without --progress, nothing
    let q = run(&["robust", &example("robot_peb_uncertain.toml")]);
    assert!(q.stderr.is_empty(), "{}", q.stderr);
}

/// SIGTERM stops a long run as cleanly as SIGINT: `teleop experiment` stops between runs and
/// prints its report marked interrupted (exit 0); a command that cannot stop part-way exits 1
/// with one line.
#[test]
fn hardening_class8_sigterm_stops_a_long_run_cleanly() {
    use std::process::{Command, Stdio};
    let stop = |args: &[&str], signal: &str| {
        let child = Command::new(common::BIN)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        let pid = child.id().to_string();
        assert!(Command::new("kill")
            .args([signal, &pid])
            .status()
            .unwrap()
            .success());
        child.wait_with_output().unwrap()
    };
    for signal in ["-TERM", "-INT"] {
        let out = stop(&["experiment", "ht-population", "--runs", "100000"], signal);
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{signal}: {stderr}");
        assert!(stdout.contains("INTERRUPTED"), "{signal}: {stdout}");
        assert!(
            stderr.contains("stopping after the running steps"),
            "{stderr}"
        );
    }
    let out = stop(
        &["simulate", &example("robot_peb.toml"), "--duration", "1999"],
        "-TERM",
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: interrupted"), "{stderr}");
}
