//! Fuzz harness: every example in `examples/` mutated (numbers replaced by extreme values,
//! truncation, lines deleted or duplicated, control characters, unknown keys, wrong types) and
//! run through the commands that read it, plus extreme values of the numeric options, under a
//! time limit. Each case asserts the contract of docs/README.md:
//!
//! - the exit code is 0, 1 or 2 (never 101, never a signal);
//! - no panic (`panicked at` on stderr);
//! - no NaN or infinity printed as a number on stdout of a successful run;
//! - a failure (exit 1 or 2) is one line on stderr, `error: …`, with a reason after its last
//!   colon.
//!
//! A fixed seed and a fixed number of cases run in CI (`TELEOP_FUZZ_CASES`, default
//! [`DEFAULT_CASES`]; `TELEOP_FUZZ_SEED` picks another seed, `TELEOP_FUZZ_TIMEOUT` the seconds a
//! case may take before it is killed, default [`DEFAULT_TIMEOUT_S`]). A deeper run:
//!
//! ```sh
//! TELEOP_FUZZ_CASES=5000 cargo test --release -p teleop-cli --test fuzz -- --nocapture
//! ```
//!
//! A failing case is saved (input and command line) under `target/fuzz-failures/` and named in
//! the assertion message, so it can be rerun by hand. A case killed at its time limit counts as
//! passed (a long computation is not a crash) and is counted in the summary.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{repo_root, BIN};

/// Cases run by `cargo test` (about 90 s on the dev binary on one core).
const DEFAULT_CASES: usize = 400;
/// Seconds a case may run before it is killed.
const DEFAULT_TIMEOUT_S: f64 = 10.0;
/// The seed of the CI run.
const DEFAULT_SEED: u64 = 0x7e1e_0b14;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// SplitMix64: small, seeded, deterministic.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 > 1.0 - p
    }
}

/// Values a number is replaced by.
const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e-300",
    "-1e-300",
    "1e300",
    "-1e300",
    "1e308",
    "1e9",
    "1e-9",
    "inf",
    "-inf",
    "nan",
    "4294967297",
    "18446744073709551617",
    "99999999999999999999999999",
    "1.5",
    "3",
];

/// Values of the wrong type, in place of a number.
const WRONG_TYPES: &[&str] = &[
    "\"x\"",
    "[1, 2, 3]",
    "{}",
    "true",
    "[]",
    "\"\"",
    "[[1], [2, 3]]",
];

/// A command that reads an example: the example file, then the arguments with `{}` for the
/// (mutated) file.
struct Target {
    example: &'static str,
    args: &'static [&'static str],
}

const fn t(example: &'static str, args: &'static [&'static str]) -> Target {
    Target { example, args }
}

/// Scenario files: analysis, simulation (short), robust margins.
const SCENARIOS: &[&str] = &[
    "human_general.toml",
    "human_m.toml",
    "human_mfp.toml",
    "human_mp.toml",
    "human_pf.toml",
    "human_pfp.toml",
    "human_pfp_multisine.toml",
    "human_pfpf.toml",
    "human_pfpf_delay.toml",
    "human_pfpf_dynamic.toml",
    "human_pfpf_uncertain.toml",
    "human_pp.toml",
    "robot_dfr.toml",
    "robot_four_channel.toml",
    "robot_peb.toml",
    "robot_peb_delay.toml",
    "robot_peb_sampled.toml",
    "robot_peb_uncertain.toml",
    "sim_mfp_wall.toml",
    "sim_pf_delay_passivity.toml",
    "sim_pfpf_wall.toml",
];

/// System files read by the `lti` commands.
const SYSTEMS: &[&str] = &[
    "biproper.json",
    "delayed_lag.json",
    "lowpass.toml",
    "mass_spring_damper.json",
    "sampled_lag.json",
    "two_mass.toml",
    "unstable.json",
];

/// The other file-reading commands.
const OTHERS: &[Target] = &[
    t("mu_matrix.json", &["mu", "{}", "--blocks", "r1,c1,c1"]),
    t(
        "hinfsyn_unstable_lag.json",
        &["lti", "hinfsyn", "{}", "--nmeas", "1", "--ncon", "1"],
    ),
    t(
        "hinfsyn_mixsyn.json",
        &[
            "lti", "hinfsyn", "{}", "--nmeas", "1", "--ncon", "1", "--json",
        ],
    ),
    t(
        "musyn_two_mass.toml",
        &[
            "lti",
            "musyn",
            "{}",
            "--nmeas",
            "1",
            "--ncon",
            "1",
            "--blocks",
            "r1,c2x2",
            "--grid",
            "1e-2,1e2,12",
            "--max-iter",
            "1",
        ],
    ),
    t(
        "musyn_distillation.json",
        &[
            "lti",
            "musyn",
            "{}",
            "--nmeas",
            "2",
            "--ncon",
            "2",
            "--blocks",
            "c1,c1,c2x2",
            "--grid",
            "1e-3,1e3,12",
            "--max-iter",
            "1",
            "--json",
        ],
    ),
    t("fpaa_seed002.toml", &["fpaa", "{}"]),
    t("fpaa_seed002.toml", &["fpaa", "{}", "--json"]),
    t(
        "free_motion.csv",
        &[
            "identify", "hybrid", "{}", "--test", "free", "--lags", "50", "--w", "300",
        ],
    ),
    t(
        "free_motion.csv",
        &[
            "identify", "hybrid", "{}", "--test", "free", "--welch", "200", "--w", "100,300",
            "--json",
        ],
    ),
    t(
        "greybox_novice.csv",
        &[
            "identify",
            "greybox",
            "{}",
            "--model",
            "novice",
            "--init",
            "b_n=0.5,k_n=0.5",
        ],
    ),
    t("pairs.csv", &["register", "{}", "--robust"]),
    t("pairs.csv", &["register", "{}", "--json"]),
    t(
        "qc_phantom.toml",
        &[
            "qc",
            "{}",
            "--configs",
            "FBOTH",
            "--nm",
            "2",
            "--ns",
            "2",
            "--json",
        ],
    ),
];

/// Commands without an input file; their numeric options are mutated.
const NO_FILE: &[&[&str]] = &[
    &[
        "experiment",
        "ht-population",
        "--quick",
        "--runs",
        "2",
        "--time-limit",
        "5",
    ],
    &["experiment", "peb-sampling", "--quick", "--json"],
    &["experiment", "ht-delay", "--quick", "--time-limit", "5"],
    &["analyze", "--w", "logspace:-1,2,5"],
    &[
        "qc",
        "--case-study",
        "--configs",
        "FNONE",
        "--nm",
        "2",
        "--ns",
        "2",
        "--time-limit",
        "3",
    ],
];

/// The commands run on one mutated scenario (one of them per case).
fn scenario_commands(rng: &mut Rng) -> Vec<String> {
    let options: &[&[&str]] = &[
        &["analyze", "{}"],
        &["analyze", "{}", "--json"],
        &["analyze", "{}", "--w", "logspace:-1,2,5"],
        &["simulate", "{}", "--duration", "0.5"],
        &["simulate", "{}", "--duration", "0.5", "--json"],
        &["simulate", "{}"],
        &["robust", "{}", "--points", "8"],
    ];
    rng.pick(options).iter().map(|s| s.to_string()).collect()
}

fn system_commands(rng: &mut Rng) -> Vec<String> {
    let options: &[&[&str]] = &[
        &["lti", "poles", "{}"],
        &["lti", "zeros", "{}", "--json"],
        &["lti", "freqresp", "{}", "--w", "1,10,100"],
        &["lti", "freqresp", "{}", "--w", "logspace:-2,3,7", "--json"],
        &["lti", "norm", "{}", "--hinf", "--h2"],
        &["lti", "norm", "{}", "--hinf", "--json"],
        &["lti", "c2d", "{}", "--dt", "0.1"],
        &[
            "lti", "c2d", "{}", "--dt", "0.01", "--method", "tustin", "--json",
        ],
        &["lti", "poles", "{}", "--pade", "2"],
    ];
    rng.pick(options).iter().map(|s| s.to_string()).collect()
}

/// Byte ranges of the number tokens of `text` (outside `#` comments).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    let mut in_comment = false;
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            in_comment = false;
        } else if c == b'#' {
            in_comment = true;
        }
        let starts = !in_comment
            && (c.is_ascii_digit() || (c == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit()))
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || b[i] == b'.'
                    || b[i] == b'e'
                    || b[i] == b'E'
                    || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            if i >= b.len() || !(b[i].is_ascii_alphabetic() || b[i] == b'_') {
                spans.push((s, i));
            }
            continue;
        }
        i += 1;
    }
    spans
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// One mutation of `text`; returns the new text and what was done.
fn mutate(rng: &mut Rng, text: &str, csv: bool) -> (String, String) {
    let spans = number_spans(text);
    let lines: Vec<&str> = text.lines().collect();
    let kind = rng.below(10);
    match kind {
        0..=3 if !spans.is_empty() => {
            let (s, e) = *rng.pick(&spans);
            let v = rng.pick(EXTREMES);
            (
                format!("{}{}{}", &text[..s], v, &text[e..]),
                format!("number {:?} at byte {s} -> {v}", &text[s..e]),
            )
        }
        4 if !spans.is_empty() && !csv => {
            let (s, e) = *rng.pick(&spans);
            let v = rng.pick(WRONG_TYPES);
            (
                format!("{}{}{}", &text[..s], v, &text[e..]),
                format!("number {:?} at byte {s} -> {v}", &text[s..e]),
            )
        }
        5 => {
            let at = floor_char_boundary(text, rng.below(text.len()));
            (text[..at].to_string(), format!("truncated at byte {at}"))
        }
        6 if !lines.is_empty() => {
            let i = rng.below(lines.len());
            let mut out: Vec<&str> = lines.clone();
            let what = if rng.chance(0.5) {
                out.remove(i);
                "deleted"
            } else {
                out.insert(i, lines[i]);
                "duplicated"
            };
            (out.join("\n") + "\n", format!("line {} {what}", i + 1))
        }
        7 => {
            let at = floor_char_boundary(text, rng.below(text.len()));
            let c = *rng.pick(&[
                '\u{0}', '\u{1}', '\u{7}', '\u{1b}', '\u{7f}', '\r', '\u{feff}',
            ]);
            (
                format!("{}{}{}", &text[..at], c, &text[at..]),
                format!("control character {:?} at byte {at}", c),
            )
        }
        8 if !lines.is_empty() => {
            let i = rng.below(lines.len() + 1);
            let mut out: Vec<&str> = lines.clone();
            let extra = if csv {
                "1,2,3,4,5,6,7,8,9"
            } else {
                *rng.pick(&["zz_unknown = 1", "[zz_table]", "delay = 0.01", "\"a\" = {}"])
            };
            out.insert(i, extra);
            (
                out.join("\n") + "\n",
                format!("line {extra:?} inserted at line {}", i + 1),
            )
        }
        _ if !spans.is_empty() => {
            // several numbers at once
            let mut out = text.to_string();
            let mut what = Vec::new();
            let mut chosen: Vec<(usize, usize)> = (0..3).map(|_| *rng.pick(&spans)).collect();
            chosen.sort();
            chosen.dedup();
            for &(s, e) in chosen.iter().rev() {
                let v = rng.pick(EXTREMES);
                what.push(format!("{:?}@{s}->{v}", &text[s..e]));
                out = format!("{}{}{}", &out[..s], v, &out[e..]);
            }
            (out, format!("numbers {}", what.join(", ")))
        }
        _ => (text.to_string(), "unchanged".into()),
    }
}

/// Replace one numeric option value in `args` by an extreme (numbers inside lists too).
fn mutate_options(rng: &mut Rng, args: &mut [String]) -> Option<String> {
    let numeric: Vec<usize> = (1..args.len())
        .filter(|&i| args[i - 1].starts_with("--") && !number_spans(&args[i]).is_empty())
        .collect();
    if numeric.is_empty() {
        return None;
    }
    let i = *rng.pick(&numeric);
    let spans = number_spans(&args[i]);
    let (s, e) = *rng.pick(&spans);
    let v = rng.pick(EXTREMES);
    let old = args[i].clone();
    args[i] = format!("{}{}{}", &old[..s], v, &old[e..]);
    Some(format!("{} {old:?} -> {:?}", args[i - 1], args[i]))
}

struct Outcome {
    code: Option<i32>,
    signal: Option<i32>,
    timed_out: bool,
    stdout: String,
    stderr: String,
}

fn run_limited(args: &[String], dir: &Path, timeout: Duration) -> Outcome {
    let out_path = dir.join("stdout");
    let err_path = dir.join("stderr");
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).expect("stdout file"))
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        .spawn()
        .expect("teleop runs");
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for teleop") {
            break s;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            timed_out = true;
            break child.wait().expect("wait for the killed teleop");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let read =
        |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    #[cfg(unix)]
    let signal = if timed_out {
        None
    } else {
        std::os::unix::process::ExitStatusExt::signal(&status)
    };
    #[cfg(not(unix))]
    let signal = None;
    Outcome {
        code: status.code(),
        signal,
        timed_out,
        stdout: read(&out_path),
        stderr: read(&err_path),
    }
}

/// A token of `text` that is a non-finite number (`nan`, `inf`, `-inf`, `infinity`, any case);
/// words such as "infeasible" or "hinf" are not tokens of it.
fn non_finite_token(text: &str) -> Option<String> {
    let b = text.as_bytes();
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut i = 0;
    while i < b.len() {
        if !word(b[i]) {
            i += 1;
            continue;
        }
        let s = i;
        while i < b.len() && word(b[i]) {
            i += 1;
        }
        let w = text[s..i].to_ascii_lowercase();
        // "H-infinity" is a name, not a number
        let hyphenated = s >= 2 && b[s - 1] == b'-' && b[s - 2].is_ascii_alphabetic();
        if (w == "nan" || w == "inf" || w == "infinity") && !hyphenated {
            return Some(text[s..i].to_string());
        }
    }
    None
}

/// What is wrong with a case's outcome, if anything.
fn violation(o: &Outcome) -> Option<String> {
    if o.timed_out {
        return None;
    }
    if let Some(s) = o.signal {
        return Some(format!("killed by signal {s}"));
    }
    if o.stderr.contains("panicked at") {
        return Some("panicked".into());
    }
    let code = o.code.unwrap_or(-1);
    match code {
        0 => {
            if let Some(tok) = non_finite_token(&o.stdout) {
                let line = o
                    .stdout
                    .lines()
                    .find(|l| non_finite_token(l).is_some())
                    .unwrap_or_default();
                return Some(format!("exit 0 printed {tok:?}: {line}"));
            }
            None
        }
        1 | 2 => {
            let lines: Vec<&str> = o.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
            if lines.len() != 1 {
                return Some(format!(
                    "exit {code} with {} lines on stderr (one expected)",
                    lines.len()
                ));
            }
            let l = lines[0].trim_end();
            if !l.starts_with("error: ") {
                return Some(format!(
                    "exit {code}: the message does not start with 'error: '"
                ));
            }
            let reason = l.rsplit(':').next().unwrap_or_default().trim();
            if l.ends_with(':') || reason.is_empty() {
                return Some(format!(
                    "exit {code}: no reason after the last ':' in {l:?}"
                ));
            }
            None
        }
        other => Some(format!("exit code {other}")),
    }
}

struct Case {
    args: Vec<String>,
    input: Option<(String, String)>,
    what: String,
}

/// Case `i` of the run with `seed`: which target, which mutation.
fn make_case(seed: u64, i: usize, examples: &Path) -> Case {
    let mut rng = Rng(seed ^ (i as u64).wrapping_mul(0xa076_1d64_78bd_642f));
    rng.next();
    let group = rng.below(10);
    let (file, mut args): (Option<&str>, Vec<String>) = match group {
        0..=3 => (Some(*rng.pick(SCENARIOS)), scenario_commands(&mut rng)),
        4..=5 => (Some(*rng.pick(SYSTEMS)), system_commands(&mut rng)),
        6..=8 => {
            let tg = rng.pick(OTHERS);
            (
                Some(tg.example),
                tg.args.iter().map(|s| s.to_string()).collect(),
            )
        }
        _ => (
            None,
            rng.pick(NO_FILE).iter().map(|s| s.to_string()).collect(),
        ),
    };
    let mut what = Vec::new();
    let input = file.map(|name| {
        let text = std::fs::read_to_string(examples.join(name)).expect("the example reads");
        let csv = name.ends_with(".csv");
        let mut cur = text;
        let rounds = 1 + usize::from(rng.chance(0.3)) + usize::from(rng.chance(0.1));
        for _ in 0..rounds {
            let (next, w) = mutate(&mut rng, &cur, csv);
            cur = next;
            what.push(w);
        }
        (name.to_string(), cur)
    });
    if file.is_none() || rng.chance(0.15) {
        if let Some(w) = mutate_options(&mut rng, &mut args) {
            what.push(w);
        }
    }
    Case {
        args,
        input,
        what: what.join("; "),
    }
}

#[test]
fn fuzz_examples_and_options() {
    let seed: u64 = env_or("TELEOP_FUZZ_SEED", DEFAULT_SEED);
    let cases: usize = env_or("TELEOP_FUZZ_CASES", DEFAULT_CASES);
    let timeout = Duration::from_secs_f64(env_or("TELEOP_FUZZ_TIMEOUT", DEFAULT_TIMEOUT_S));
    let root = repo_root();
    let examples = root.join("examples");
    let work = std::env::temp_dir().join(format!("teleop-fuzz-{}", std::process::id()));
    let failures_dir = root.join("target/fuzz-failures");
    let mut failures = Vec::new();
    let mut timeouts = 0;
    let mut codes = [0usize; 3];
    let start = Instant::now();
    for i in 0..cases {
        let case = make_case(seed, i, &examples);
        let dir = work.join(format!("case{i}"));
        std::fs::create_dir_all(&dir).expect("a work directory");
        let mut args = case.args.clone();
        if let Some((name, text)) = &case.input {
            let path = dir.join(name);
            std::fs::write(&path, text).expect("the mutated input writes");
            for a in args.iter_mut() {
                if a == "{}" {
                    *a = name.clone();
                }
            }
        }
        let o = run_limited(&args, &dir, timeout);
        if o.timed_out {
            timeouts += 1;
        } else if let Some(c) = o.code.filter(|c| (0..3).contains(c)) {
            codes[c as usize] += 1;
        }
        if let Some(v) = violation(&o) {
            let keep = failures_dir.join(format!("seed{seed:x}-case{i}"));
            let _ = std::fs::create_dir_all(&keep);
            if let Some((name, text)) = &case.input {
                let _ = std::fs::write(keep.join(name), text);
            }
            let _ = std::fs::write(
                keep.join("command"),
                format!(
                    "teleop {}\n# {}\n# {v}\n# stderr: {}\n",
                    args.join(" "),
                    case.what,
                    o.stderr.trim()
                ),
            );
            failures.push(format!(
                "case {i}: teleop {} [{}]: {v}; stderr: {} (saved in {})",
                args.join(" "),
                case.what,
                o.stderr.lines().next().unwrap_or_default(),
                keep.display()
            ));
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    let _ = std::fs::remove_dir_all(&work);
    eprintln!(
        "fuzz: {cases} cases (seed {seed:#x}) in {:.0} s: exit 0: {}, 1: {}, 2: {}, killed at the \
         {} s limit: {timeouts}, failures: {}",
        start.elapsed().as_secs_f64(),
        codes[0],
        codes[1],
        codes[2],
        timeout.as_secs_f64(),
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {cases} fuzz cases broke the contract:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The harness's own checks: a NaN/inf token is found as a number but not inside words, and a
/// message with nothing after its colon is caught.
#[test]
fn fuzz_checks_themselves() {
    assert_eq!(non_finite_token("RMS error: inf m"), Some("inf".into()));
    assert_eq!(non_finite_token("correlation -inf"), Some("inf".into()));
    assert_eq!(non_finite_token("{\"x\": NaN}"), Some("NaN".into()));
    assert_eq!(
        non_finite_token("infeasible, hinf: null, information"),
        None
    );
    let fail = |stderr: &str, code| Outcome {
        code: Some(code),
        signal: None,
        timed_out: false,
        stdout: String::new(),
        stderr: stderr.into(),
    };
    assert!(violation(&fail("error: x.toml: line 4: channel.delay:\n", 2)).is_some());
    assert!(violation(&fail("error: a\nerror: b\n", 1)).is_some());
    assert!(violation(&fail("error: x.toml: delay must be >= 0\n", 2)).is_none());
    assert!(violation(&fail("thread 'main' panicked at src/x.rs\n", 101)).is_some());
    assert_eq!(
        number_spans("a = 1.5e-3\nb = [2, -3]\n# 4\nk_p2 = 7"),
        vec![(4, 10), (16, 17), (19, 21), (34, 35)]
    );
}
