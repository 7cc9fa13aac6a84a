//! The documentation stays true: every `teleop …` command in a ```sh block of `docs/**/*.md`
//! runs (exit code 0, output on stdout) against the built binary, from the repository root so
//! the `examples/` files resolve; every command has its page; README.md gives exactly the two
//! set-up-free commands and `.ci/run` runs the same test command.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_teleop");

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the repository root exists")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The lines of the fenced blocks of the given language, with their line numbers.
fn fenced_lines(text: &str, lang: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut inside = false;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(info) = t.strip_prefix("```") {
            inside = !inside && info.trim() == lang;
            continue;
        }
        if inside {
            out.push((n + 1, t.to_string()));
        }
    }
    out
}

/// Split a command line into words: whitespace-separated, with '…' and "…" quoting.
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quote: Option<char> = None;
    let mut any = false;
    for ch in line.chars() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => cur.push(c),
            (None, '\'' | '"') => {
                quote = Some(ch);
                any = true;
            }
            (None, c) if c.is_whitespace() => {
                if any || !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                    any = false;
                }
            }
            (None, c) => cur.push(c),
        }
    }
    if any || !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Run `teleop ARGS` from the repository root with `stdin`; returns (exit code, stdout, stderr).
fn teleop(args: &[String], stdin: &str) -> (i32, String, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(repo_root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("teleop runs");
    child
        .stdin
        .take()
        .expect("piped")
        .write_all(stdin.as_bytes())
        .expect("stdin written");
    let out = child.wait_with_output().expect("teleop finishes");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn doc_pages() -> Vec<PathBuf> {
    let docs = repo_root().join("docs");
    let mut pages = Vec::new();
    for dir in [docs.clone(), docs.join("commands")] {
        for entry in std::fs::read_dir(&dir).expect("docs/ exists") {
            let p = entry.expect("a directory entry").path();
            if p.extension().is_some_and(|e| e == "md") {
                pages.push(p);
            }
        }
    }
    pages.sort();
    pages
}

#[test]
fn documented_commands_run() {
    let mut ran = 0;
    let mut failures = Vec::new();
    for page in doc_pages() {
        for (line_no, line) in fenced_lines(&read(&page), "sh") {
            if !line.starts_with("teleop ") {
                continue;
            }
            // a pipeline of teleop commands: each one's stdout is the next one's stdin
            let mut input = String::new();
            for stage in line.split(" | ") {
                let w = words(stage);
                assert_eq!(w[0], "teleop", "{}:{line_no}: {stage}", page.display());
                let (code, stdout, stderr) = teleop(&w[1..], &input);
                if code != 0 || stdout.trim().is_empty() {
                    failures.push(format!(
                        "{}:{line_no}: `{line}` exited {code}: {}",
                        page.display(),
                        stderr.trim()
                    ));
                    break;
                }
                input = stdout;
            }
            ran += 1;
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
    assert!(ran >= 20, "only {ran} documented commands found");
}

#[test]
fn every_command_has_its_page() {
    use clap::CommandFactory;
    let docs = repo_root().join("docs");
    let index = read(&docs.join("README.md"));
    // The commands come from the parser itself, so a new command without a page fails here:
    // `lti` has one page per subcommand (`lti-poles.md`), every other command one page, which
    // shows each of its subcommands (`identify.md`: hybrid and greybox).
    let cli = teleop_cli::cli::Cli::command();
    let mut pages: Vec<(String, String, Vec<String>)> = vec![];
    for c in cli.get_subcommands().filter(|c| c.get_name() != "help") {
        let name = c.get_name().to_string();
        let subs: Vec<String> = c
            .get_subcommands()
            .map(|s| s.get_name().to_string())
            .filter(|s| s != "help")
            .collect();
        if name == "lti" {
            for s in subs {
                pages.push((format!("lti-{s}"), format!("teleop lti {s}"), vec![]));
            }
        } else {
            let shown = subs.iter().map(|s| format!("teleop {name} {s}")).collect();
            pages.push((name.clone(), format!("teleop {name}"), shown));
        }
    }
    assert!(
        pages.len() >= 16,
        "the parser lists the commands: {pages:?}"
    );
    for (page, command, shown) in pages {
        let path = docs.join("commands").join(format!("{page}.md"));
        let text = read(&path);
        assert!(
            text.starts_with(&format!("# `{command}")),
            "{} opens with its command {command}",
            path.display()
        );
        assert!(
            index.contains(&format!("(commands/{page}.md)")),
            "docs/README.md links {page}"
        );
        // each page shows the command run, and every subcommand of a group
        let examples = fenced_lines(&text, "sh");
        assert!(
            examples.iter().any(|(_, l)| l.starts_with(&command)),
            "{page} has an example"
        );
        for sub in shown {
            assert!(
                examples.iter().any(|(_, l)| l.starts_with(&sub)),
                "{page} has an example of {sub}"
            );
        }
    }
}

/// The commands of the ```sh blocks of README.md.
fn readme_commands() -> Vec<String> {
    fenced_lines(&read(&repo_root().join("README.md")), "sh")
        .into_iter()
        .map(|(_, l)| l)
        .filter(|l| !l.is_empty())
        .collect()
}

#[test]
fn readme_gives_the_two_commands_and_ci_runs_them() {
    let cmds = readme_commands();
    assert_eq!(
        cmds,
        ["cargo run --release -- analyze", "cargo test --workspace"],
        "README.md gives exactly the main job and the test command"
    );
    // .ci/run takes its test command from README.md (so they cannot drift) and checks style
    let ci = read(&repo_root().join(".ci/run"));
    assert!(
        ci.contains("README.md"),
        ".ci/run reads the test command from README.md"
    );
    assert!(ci.contains("cargo fmt --all --check"));
    assert!(ci.contains("cargo clippy --workspace --all-targets -- -D warnings"));
}

#[test]
fn ci_extracts_the_readme_test_command() {
    // run the extraction part of .ci/run and compare with README.md
    let out = Command::new("bash")
        .arg(repo_root().join(".ci/run"))
        .arg("--print-test-command")
        .current_dir(repo_root())
        .output()
        .expect("bash runs .ci/run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        readme_commands()[1]
    );
}

#[test]
fn words_split_like_a_shell() {
    assert_eq!(words("a  'b c' \"d\" ''"), ["a", "b c", "d", ""]);
}
