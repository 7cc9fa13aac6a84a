//! Issue 14 class 1, "every accepted key matters": for every shipped scenario example, each
//! numeric value the file sets (`key = number`, also inside inline tables) is perturbed in
//! turn and the command that reads it is run on the perturbed file. The key must either change
//! that command's JSON result (the `scenario` header aside — a header that echoes an ignored
//! value is the failure this test exists for) or be rejected with exit 2 and one line naming
//! it. The command that reads a key:
//!
//! * `[simulation…]` → `teleop simulate` (`teleop analyze` accepts the table and ignores it: the
//!   same file serves both commands);
//! * `[uncertainty…]` → `teleop robust` (on the examples where it is quick);
//! * `[analysis]` → `teleop analyze`;
//! * every other key (the model) → `teleop simulate`, which steps the very loop the analysis
//!   studies, and `teleop analyze` on the examples whose analysis is quick, which also covers
//!   the two-port and the sampled-data results.

mod common;
use common::*;
use serde_json::Value;

/// Examples whose `teleop analyze` runs in about a second (the others spend it on the delay
/// margin and collocation of stiff delayed loops).
const QUICK_ANALYSIS: [&str; 7] = [
    "human_pp.toml",
    "human_pfp.toml",
    "human_pfpf.toml",
    "robot_four_channel.toml",
    "robot_peb.toml",
    "robot_dfr.toml",
    "robot_peb_sampled.toml",
];

/// Examples and the `teleop robust --group` that reads each `[uncertainty]` table quickly.
const QUICK_ROBUST: [(&str, &str); 2] = [
    ("robot_peb_uncertain.toml", "all"),
    ("human_pfpf_dynamic.toml", "all"),
];

/// One numeric value of a file: its dotted key, line and byte range in that line.
struct Site {
    key: String,
    line: usize,
    start: usize,
    end: usize,
}

/// Every `name = number` of `text` outside arrays, with the dotted key.
fn sites(text: &str) -> Vec<Site> {
    let mut out = vec![];
    let mut table = String::new();
    for (n, raw) in text.lines().enumerate() {
        let code = raw.split('#').next().unwrap_or("");
        let t = code.trim();
        if t.starts_with('[') {
            table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            continue;
        }
        let Some((lhs, _)) = code.split_once('=') else {
            continue;
        };
        let outer = lhs.trim().to_string();
        let bytes = code.as_bytes();
        let mut i = 0;
        while let Some(eq) = code[i..].find('=').map(|p| p + i) {
            // the name before this '='
            let name_end = code[..eq].trim_end().len();
            let name_start = code[..name_end]
                .rfind(|c: char| !(c.is_alphanumeric() || c == '_'))
                .map_or(0, |p| p + 1);
            let name = &code[name_start..name_end];
            let mut s = eq + 1;
            while s < bytes.len() && bytes[s] == b' ' {
                s += 1;
            }
            let mut e = s;
            while e < bytes.len() && (bytes[e] as char).is_ascii_digit()
                || e < bytes.len() && b"+-.eE_".contains(&bytes[e]) && e > s
                || e == s && e < bytes.len() && bytes[e] == b'-'
            {
                e += 1;
            }
            if e > s && code[s..e].chars().any(|c| c.is_ascii_digit()) {
                let key = if name == outer {
                    name.to_string()
                } else {
                    format!("{outer}.{name}")
                };
                let key = if table.is_empty() {
                    key
                } else {
                    format!("{table}.{key}")
                };
                out.push(Site {
                    key,
                    line: n,
                    start: s,
                    end: e,
                });
            }
            i = eq + 1;
        }
    }
    out
}

/// The value perturbed up (an integer + 1, a float × 1.25, 0 → 0.01) or down (− 1, × 0.8).
fn perturbed(v: &str, step: Step) -> String {
    if v.contains(['.', 'e', 'E']) {
        let x: f64 = v.replace('_', "").parse().unwrap();
        let y = match (x == 0.0, step) {
            (true, _) => 0.01,
            (false, Step::Up) => 1.25 * x,
            (false, Step::Down) => 0.8 * x,
            (false, Step::Tenth) => 0.1 * x,
        };
        format!("{y:?}")
    } else {
        let x: i64 = v.replace('_', "").parse().unwrap();
        let y = match step {
            Step::Up => x + 1,
            Step::Down => x - 1,
            Step::Tenth => x / 10,
        };
        format!("{y}")
    }
}

/// How a value is perturbed: up and down by about 25 % (±1 for an integer), then to a tenth
/// (a limit that binds nowhere in an example, such as an offset limit, binds when tightened
/// tenfold).
#[derive(Clone, Copy)]
enum Step {
    Up,
    Down,
    Tenth,
}

/// `text` with the value at `s` perturbed ([`perturbed`]).
fn with_site(text: &str, s: &Site, step: Step) -> String {
    text.lines()
        .enumerate()
        .map(|(n, l)| {
            if n == s.line {
                format!(
                    "{}{}{}",
                    &l[..s.start],
                    perturbed(&l[s.start..s.end], step),
                    &l[s.end..]
                )
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The command's JSON without the `scenario` header, or the exit code and stderr.
fn result(args: &[&str], text: &str) -> Result<Value, (i32, String)> {
    let r = run_with(args, Some(text));
    if r.code != 0 {
        return Err((r.code, r.stderr));
    }
    let mut v: Value = serde_json::from_str(&r.stdout).expect("JSON");
    if let Some(o) = v.as_object_mut() {
        o.remove("scenario");
    }
    Ok(v)
}

#[test]
fn hardening_class1_every_accepted_key_matters() {
    let dir = repo_root().join("examples");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| {
            n.ends_with(".toml")
                && (n.starts_with("human_") || n.starts_with("robot_") || n.starts_with("sim_"))
        })
        .collect();
    names.sort();
    assert!(names.len() >= 20, "{names:?}");
    let coarse = ["--w", "logspace:-1,2,12"];
    let mut ignored = vec![];
    let mut checked = 0;
    for name in &names {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let robust_group = QUICK_ROBUST
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, g)| *g);
        let mut commands: Vec<(&str, Vec<&str>)> = vec![];
        let simulate = vec!["simulate", "--json", "-"];
        let analyze_coarse: Vec<&str> = [&["analyze", "--json"][..], &coarse, &["-"]].concat();
        let analyze = vec!["analyze", "--json", "-"];
        let robust: Vec<&str> =
            robust_group.map_or(vec![], |g| vec!["robust", "--json", "--group", g, "-"]);
        commands.push(("simulate", simulate));
        commands.push(("analyze", analyze_coarse));
        commands.push(("analyze-grid", analyze));
        commands.push(("robust", robust));
        let mut baseline = std::collections::HashMap::new();
        for site in sites(&text) {
            let table = site.key.split('.').next().unwrap_or("");
            let readers: Vec<&str> = match table {
                "simulation" => vec!["simulate"],
                "uncertainty" if robust_group.is_some() => vec!["robust"],
                "uncertainty" => vec![],
                "analysis" => vec!["analyze-grid"],
                _ if QUICK_ANALYSIS.contains(&name.as_str()) => vec!["simulate", "analyze"],
                _ => vec!["simulate"],
            };
            for reader in readers {
                let args = &commands.iter().find(|(c, _)| *c == reader).unwrap().1;
                let base = baseline
                    .entry(reader)
                    .or_insert_with(|| {
                        result(args, &text).unwrap_or_else(|e| panic!("{name} {reader}: {e:?}"))
                    })
                    .clone();
                checked += 1;
                // up, then down if up changed nothing (a limit that does not bind when raised),
                // then a tenth
                let mut matters = false;
                for step in [Step::Up, Step::Down, Step::Tenth] {
                    match result(args, &with_site(&text, &site, step)) {
                        Ok(v) if v == base => continue,
                        Ok(_) => {}
                        Err((2, msg)) => {
                            let leaf = site.key.rsplit('.').next().unwrap();
                            assert!(
                                msg.lines().count() == 1 && msg.contains(leaf),
                                "{name}: {} rejected without naming it: {msg}",
                                site.key
                            );
                        }
                        Err((code, msg)) => {
                            // a perturbation may make a loop unstable: a computation failure
                            // is a changed result, not an ignored key
                            assert_eq!(code, 1, "{name}: {}: exit {code}: {msg}", site.key);
                        }
                    }
                    matters = true;
                    break;
                }
                if !matters {
                    ignored.push(format!("{name}: {} (teleop {reader})", site.key));
                }
            }
        }
    }
    assert!(checked > 200, "{checked} checks");
    assert!(
        ignored.is_empty(),
        "keys read and then ignored:\n{ignored:?}"
    );
}

/// `teleop analyze` (and `robust`) accept a `[simulation]` table whose values only `teleop
/// simulate` checks: the same file serves every command. `simulate` still rejects them.
#[test]
fn hardening_class1_analyze_accepts_simulation_values_it_does_not_use() {
    let text = std::fs::read_to_string(example("robot_peb.toml")).unwrap();
    for extra in [
        "[simulation]\naxes = 2",
        "[simulation]\nduration = 1e9",
        "[simulation]\ndt = 0.0",
        "[simulation.trajectory]\nkind = \"csv\"",
    ] {
        let t = format!("{text}\n{extra}\n");
        let r = run_with(&["analyze", "--w", "logspace:-1,2,5", "-"], Some(&t));
        assert_eq!(r.code, 0, "{extra}: {}", r.stderr);
        fails(&["simulate", "-"], Some(&t), 2, &["simulation"]);
    }
    // an unknown key is still an error everywhere (the file must parse)
    let t = format!("{text}\n[simulation]\ndurtion = 1\n");
    fails(&["analyze", "-"], Some(&t), 2, &["durtion"]);
}
