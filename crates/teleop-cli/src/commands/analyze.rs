//! `teleop analyze [SCENARIO]`: the main job. Reads a scenario file (or the built-in default,
//! seed 000 Table I PFPF at zero delay), runs [`teleop_model::analysis::analyze`] and lays the
//! report out as text, JSON and, with `--plots DIR`, SVG plots.

use crate::error::InputError;
use crate::grid::parse_grid;
use crate::render::{cjson, complex, num};
use crate::svg::{Plot, Series, Style};
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::{json, Value};
use std::path::Path;
use teleop_lti::Complex64;
use teleop_model::analysis::{
    analyze as run_analysis, AnalysisOptions, ClosedLoopReport, Report, SampledReport,
    VerdictMethod,
};
use teleop_model::closed_loop::Stability;
use teleop_model::Scenario;

/// The built-in default scenario: seed 000 Table I, PFPF at zero delay (the file
/// `examples/human_pfpf.toml`, compiled in).
pub const DEFAULT_SCENARIO: &str = include_str!("../../../../examples/human_pfpf.toml");

/// The name under which the built-in scenario is reported.
pub const DEFAULT_NAME: &str = "<built-in: examples/human_pfpf.toml>";

/// Arguments of `teleop analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// Scenario file (TOML, see docs/scenario.md; `-` for stdin); omit for the built-in default
    /// (seed 000 Table I, PFPF at zero delay)
    #[arg(value_name = "SCENARIO")]
    pub file: Option<String>,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
    /// Frequencies of the analysis, rad/s, replacing the scenario's grid: a list `0.1,1,10`,
    /// `logspace:A,B,N` or `linspace:A,B,N`
    #[arg(long, value_name = "GRID", allow_hyphen_values = true)]
    pub w: Option<String>,
    /// Write SVG plots (hybrid parameters against the ideal, Z-width, scattering norm, pole
    /// map) into this directory (created if needed)
    #[arg(long, value_name = "DIR")]
    pub plots: Option<String>,
}

/// Read and validate the scenario of `args` for a command that does not simulate: the values
/// of `[simulation]`, which only `teleop simulate` reads, are not checked
/// ([`Scenario::parse_model`]); errors are [`InputError`]s naming the file.
pub fn load(args: &AnalyzeArgs) -> Result<(String, Scenario)> {
    let (name, text, scenario) = read(args)?;
    scenario
        .validate_model(&text)
        .map_err(|e| InputError::new(&name, e.to_string()))?;
    Ok((name, scenario))
}

/// [`load`] for `teleop simulate`: `[simulation]` checked too ([`Scenario::parse`]).
pub fn load_for_simulation(args: &AnalyzeArgs) -> Result<(String, Scenario)> {
    let (name, text, scenario) = read(args)?;
    scenario
        .validate(&text)
        .map_err(|e| InputError::new(&name, e.to_string()))?;
    Ok((name, scenario))
}

/// The file of `args` (or the built-in default, or stdin) and its scenario, parsed but not
/// validated.
fn read(args: &AnalyzeArgs) -> Result<(String, String, Scenario)> {
    let (name, text) = match args.file.as_deref() {
        None => (DEFAULT_NAME.to_string(), DEFAULT_SCENARIO.to_string()),
        Some(path) => crate::sysfile::read_source(path)?,
    };
    let scenario = Scenario::from_toml(&text).map_err(|e| {
        let looks_like_system = text.trim_start().starts_with('{')
            || ["num", "den", "a", "b"].iter().any(|k| {
                text.lines()
                    .any(|l| l.split('=').next().is_some_and(|lhs| lhs.trim() == *k))
            });
        let hint = if looks_like_system {
            " (this looks like a system file: `teleop analyze` reads scenario files, \
             docs/scenario.md; the `teleop lti` commands read system files)"
        } else {
            ""
        };
        InputError::new(&name, format!("{e}{hint}"))
    })?;
    Ok((name, text, scenario))
}

fn clist(v: &[Complex64]) -> Value {
    Value::Array(v.iter().map(|z| json!(cjson(*z))).collect())
}

/// Why the Z-width has no number of decades (`None` when it has one): at every grid frequency
/// `Z_min = h11` is zero or `Z_max = Δh/h22` is infinite (h22 = 0), seed 002 eq. (7) — the
/// width is unbounded, not a number to print.
fn unbounded_z_width(z: &teleop_model::twoport::ZWidth) -> Option<String> {
    if z.min_decades.is_finite() {
        return None;
    }
    let zero_min = z.z_min.iter().any(|x| x.norm() == 0.0);
    let infinite_max = z
        .z_max
        .iter()
        .any(|x| !(x.re.is_finite() && x.im.is_finite()));
    let why = match (zero_min, infinite_max) {
        (true, true) => "Z_min = |h11| = 0 and Z_max = |Δh/h22| infinite (h22 = 0)",
        (true, false) => "Z_min = |h11| = 0",
        (false, _) => "Z_max = |Δh/h22| infinite (h22 = 0)",
    };
    Some(format!("unbounded at every grid frequency ({why})"))
}

/// A finite number as JSON, `null` otherwise (JSON has no infinity).
fn fnum(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// Whether some method decided the verdict at the scenario's delay (always at zero delay,
/// where the poles are exact eigenvalues).
fn verified(cl: &ClosedLoopReport) -> bool {
    cl.basis.proved()
}

fn method_name(m: Option<VerdictMethod>) -> Option<&'static str> {
    m.map(|m| match m {
        VerdictMethod::Eigenvalues => "eigenvalues",
        VerdictMethod::StabilitySwitching => "stability_switching",
        VerdictMethod::Collocation => "collocation",
    })
}

fn crossing_json(c: &(f64, f64, f64)) -> Value {
    json!({"tau": fnum(c.0), "frequency": fnum(c.1), "direction": fnum(c.2)})
}

/// The verdict at the scenario's delay with the method that decided it, in words.
fn verdict_text(r: &Report, cl: &ClosedLoopReport) -> String {
    let b = &cl.basis;
    let tau = num(r.delay);
    let at = |c: &(f64, f64, f64)| format!("τ = {} s", num(c.0));
    match b.method {
        Some(VerdictMethod::Eigenvalues) => stability_name(cl.stability).to_string(),
        Some(VerdictMethod::StabilitySwitching) => {
            let u0 = b.unstable_at_zero.unwrap_or(0);
            let mut why = format!(
                "{} unstable root{} at τ = 0",
                u0,
                if u0 == 1 { "" } else { "s" }
            );
            if b.zero_root {
                why.push_str(", a root at s = 0 at every delay");
            }
            if b.crossings_below.is_empty() {
                why.push_str(&format!(", no imaginary-axis crossing below τ = {tau} s"));
            } else {
                let list: Vec<String> = b
                    .crossings_below
                    .iter()
                    .map(|c| format!("{} ({})", at(c), if c.2 > 0.0 { "+2" } else { "-2" }))
                    .collect();
                why.push_str(&format!(", crossings at {}", list.join(", ")));
            }
            match &b.next_crossing {
                Some(c) => why.push_str(&format!("; next crossing at {}", at(c))),
                None => why.push_str("; no crossing at any larger delay"),
            }
            format!(
                "{} (proved by stability switching: {why})",
                stability_name(cl.stability)
            )
        }
        Some(VerdictMethod::Collocation) => format!(
            "{} (proved by spectral collocation resolving the whole right half-plane region that can hold roots; stability switching did not decide: {})",
            stability_name(cl.stability),
            b.reason.as_deref().unwrap_or("not attempted")
        ),
        None => format!(
            "UNVERIFIED (stability switching cannot decide: {}; the collocation does not resolve the right half-plane either, so the roots below are estimates and the collocation's {} is not a result)",
            b.reason.as_deref().unwrap_or("no reason given"),
            stability_name(cl.stability)
        ),
    }
}

fn stability_name(s: Stability) -> &'static str {
    match s {
        Stability::Stable => "stable",
        Stability::Marginal => "marginal",
        Stability::Unstable => "unstable",
    }
}

/// The `"scenario"` object of every command's JSON report (`analyze`, `simulate`, `robust`):
/// the same keys in each — `file` (as given, `<stdin>` or the built-in default), `title`,
/// `system`, `architecture`, `delay` (one-way, s) and `sampling_period` (s, `null` when
/// continuous).
pub fn scenario_json(file: &str, s: &Scenario) -> Value {
    json!({
        "file": file,
        "title": s.title(),
        "system": s.system.name(),
        "architecture": s.architecture,
        "delay": s.channel.delay,
        "sampling_period": s.sampling.as_ref().map(|p| p.period),
    })
}

/// The JSON document of a report (the contract of docs/commands/analyze.md), under the
/// `"scenario"` header of [`scenario_json`].
pub fn report_json(scenario: Value, r: &Report) -> Value {
    let h = &r.hybrid;
    let margin = r.delay_margin.as_ref();
    json!({
        "scenario": scenario,
        "hybrid": {
            "w": h.w,
            "h11": clist(&h.h11),
            "h12": clist(&h.h12),
            "h21": clist(&h.h21),
            "h22": clist(&h.h22),
        },
        "deviation": {
            "norm": r.deviation.norm,
            "max_norm": fnum(r.deviation.max_norm),
        },
        "transmitted_impedance": {
            "z_e": clist(&r.z_e),
            "z_t": clist(&r.transmitted),
        },
        "z_width": {
            "w": r.z_width.w,
            "z_min": clist(&r.z_width.z_min),
            "z_max": clist(&r.z_width.z_max),
            "decades": r.z_width.decades.iter().map(|&x| fnum(x)).collect::<Vec<_>>(),
            "min_decades": fnum(r.z_width.min_decades),
            "min_decades_reason": unbounded_z_width(&r.z_width),
        },
        "passivity": {
            "max_scattering_norm": fnum(r.scattering.max_norm),
            "passive": r.scattering.passive,
            "scattering_norm": r.scattering.norm.iter().map(|&x| fnum(x)).collect::<Vec<_>>(),
        },
        "llewellyn": {
            "absolutely_stable": r.llewellyn.absolutely_stable,
            "min_eta": fnum(r.llewellyn.min_eta),
            "min_margin": fnum(r.llewellyn.min_margin),
            "eta": r.llewellyn.eta.iter().map(|&x| fnum(x)).collect::<Vec<_>>(),
        },
        "closed_loop": r.closed_loop.as_ref().map(|cl| json!({
            "poles": clist(&cl.zero_delay.poles),
            "stable": cl.stability == Stability::Stable && verified(cl),
            "stability": if verified(cl) { stability_name(cl.stability) } else { "unverified" },
            "stability_at_zero_delay": stability_name(cl.zero_delay.stable),
            "neutral_modes": clist(&cl.neutral_modes),
            "neutral_tolerance": cl.zero_delay.tolerance,
            "rightmost_root": cl.rightmost_root.map(cjson),
            "collocation": cl.collocation.map(|c| json!({
                "order": c.order, "error": fnum(c.error), "complete": c.complete,
                "converged": c.converged
            })),
            "verdict": {
                "stability": if verified(cl) { stability_name(cl.stability) } else { "unverified" },
                "method": method_name(cl.basis.method),
                "proved": verified(cl),
                "reason": cl.basis.reason,
                "unstable_at_zero_delay": cl.basis.unstable_at_zero,
                "zero_root": cl.basis.zero_root,
                "crossings_below": cl.basis.crossings_below.iter().map(crossing_json)
                    .collect::<Vec<_>>(),
                "next_crossing": cl.basis.next_crossing.as_ref().map(crossing_json),
            },
        })),
        "delay_margin": margin.and_then(|m| m.margin).map(fnum),
        "delay_margin_detail": margin.map(|m| json!({
            "frequency": m.frequency,
            "direction": m.direction,
            "crossings": m.crossings.iter().map(|c| json!({
                "tau": c.tau, "frequency": c.frequency, "direction": c.direction
            })).collect::<Vec<_>>(),
            "sup_spectral_radius": fnum(m.sup_spectral_radius),
            "sup_frequency": fnum(m.sup_frequency),
            "stable_below": m.stable_below,
            "unstable_above": m.unstable_above,
        })),
        "delay_not_analysed": r.delay_not_analysed,
        "delay_independent": r.delay_independent.map(|c| json!({
            "value": c.value, "holds": c.holds,
        })),
        "routh_hurwitz": r.routh_hurwitz.map(|c| json!({"value": c.value, "holds": c.holds})),
        "sampled": r.sampled.as_ref().map(|s| json!({
            "period": s.period,
            "delay_periods": s.lag,
            "stable": s.stability.stable,
            "spectral_radius": s.stability.spectral_radius,
            "eigenvalues": clist(&s.stability.eigenvalues),
            "neutral_modes": clist(&s.stability.neutral_modes),
            "max_stable_gain": s.max_stable_gain.as_ref().and_then(|g| g.gain),
            "max_stable_gain_crossing_frequency":
                s.max_stable_gain.as_ref().and_then(|g| g.crossing_frequency),
            "max_stable_period": s.max_stable_period.and_then(|m| m.dt),
            "max_stable_period_restabilises": s.max_stable_period.map(|m| m.restabilises),
            "max_stable_gain_note": gain_note(s),
            "max_stable_period_note": period_note(s),
            "condition9": {
                "lhs": s.condition9.lhs,
                "rhs": s.condition9.rhs,
                "holds": s.condition9.holds,
                "max_gain": s.max_stable_gain.as_ref().and_then(|g| g.condition9_gain),
            },
        })),
    })
}

/// The text summary of a report.
pub fn report_text(source: &str, r: &Report) -> String {
    let mut out = String::new();
    let line = |out: &mut String, s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    line(&mut out, format!("scenario: {} ({source})", r.title));
    line(
        &mut out,
        format!(
            "system: {}, architecture {}, one-way delay {} s",
            format!("{:?}", r.system).to_lowercase(),
            r.architecture,
            num(r.delay)
        ),
    );
    let w = &r.hybrid.w;
    line(
        &mut out,
        format!(
            "grid: {} frequencies from {} to {} rad/s",
            w.len(),
            num(w[0]),
            num(w[w.len() - 1])
        ),
    );
    out.push('\n');
    line(&mut out, "closed loop (with its terminations):".into());
    match &r.closed_loop {
        None => line(
            &mut out,
            "  not analysed: the scenario's architecture has no terminated form (its two-port \
             analyses below are complete)"
                .into(),
        ),
        Some(cl) => closed_loop_text(&mut out, r, cl),
    }
    if let Some(m) = &r.delay_margin {
        match (m.margin, m.frequency) {
            (Some(t), Some(f)) => line(
                &mut out,
                format!("  delay margin: {} s one-way (crossing at {} rad/s)", num(t), num(f)),
            ),
            (Some(t), None) => line(&mut out, format!("  delay margin: {} s", num(t))),
            (None, _) => line(
                &mut out,
                "  delay margin: none (no characteristic root crosses the imaginary axis at any delay)"
                    .into(),
            ),
        }
    }
    if let Some(why) = &r.delay_not_analysed {
        line(
            &mut out,
            format!("  delay margin and delay-independent test: not analysed ({why})"),
        );
    }
    if let Some(c) = r.delay_independent {
        line(
            &mut out,
            format!(
                "  delay-independent test (seed 000 eq. 47): mu2(A0) + sum ||A_k|| = {} -> {}",
                num(c.value),
                if c.holds {
                    "holds (stable for every delay)"
                } else {
                    "does not hold (inconclusive)"
                }
            ),
        );
    }
    if let Some(c) = r.routh_hurwitz {
        line(
            &mut out,
            format!(
                "  Routh-Hurwitz for h21 (seed 000 eq. 35): {} -> {}",
                num(c.value),
                if c.holds { "holds" } else { "fails" }
            ),
        );
    }
    if let Some(s) = &r.sampled {
        out.push('\n');
        line(
            &mut out,
            if s.lag == 0 {
                format!("sampled control, T = {} s:", num(s.period))
            } else {
                format!(
                    "sampled control, T = {} s, channel delay {} periods each way (z^-{}, exact):",
                    num(s.period),
                    s.lag,
                    s.lag
                )
            },
        );
        line(
            &mut out,
            format!(
                "  spectral radius {} -> {}",
                num(s.stability.spectral_radius),
                if s.stability.stable {
                    "stable"
                } else {
                    "unstable"
                }
            ),
        );
        if let Some(e) = &s.max_stable_gain_error {
            line(
                &mut out,
                format!("  largest stable gain factor: not found ({e})"),
            );
        }
        if let Some(e) = &s.max_stable_period_error {
            line(
                &mut out,
                format!("  longest stable sampling period: not found ({e})"),
            );
        }
        if let Some(g) = s.max_stable_gain.as_ref() {
            match g.gain {
                Some(k) => line(
                    &mut out,
                    format!(
                        "  largest stable gain factor K (both PD gains scaled): {}",
                        num(k)
                    ),
                ),
                None => line(&mut out, "  no gain factor destabilises the loop".into()),
            }
            if let Some(k9) = g.condition9_gain {
                line(
                    &mut out,
                    format!(
                        "  largest factor allowed by seed 002 eq. 9 (sufficient): {}",
                        num(k9)
                    ),
                );
            }
        }
        if let Some(m) = s.max_stable_period {
            match m.dt {
                Some(t) => line(
                    &mut out,
                    format!(
                        "  longest stable sampling period at the scenario's gains: {} s{}",
                        num(t),
                        if m.restabilises {
                            " (a longer period is stable again)"
                        } else {
                            ""
                        }
                    ),
                ),
                None => line(
                    &mut out,
                    "  longest stable sampling period: stable up to 10 s".into(),
                ),
            }
        }
        line(
            &mut out,
            format!(
                "  eq. 9 at the scenario's gains: b_m b_s/(b_m+b_s) = {} {} k_p T/2 + k_v = {}{}",
                num(s.condition9.lhs),
                if s.condition9.holds { ">" } else { "<=" },
                num(s.condition9.rhs),
                if s.lag == 0 {
                    ""
                } else {
                    " (a condition for the undelayed loop: it does not cover the delay)"
                }
            ),
        );
    }
    out.push('\n');
    line(
        &mut out,
        "two-port (hybrid form [f_h; -v_s] = H [v_h; f_e]):".into(),
    );
    line(
        &mut out,
        format!(
            "  max deviation from the ideal [[0, 1], [-1, 0]]: {}",
            num(r.deviation.max_norm)
        ),
    );
    line(
        &mut out,
        format!(
            "  passivity (seed 000 eq. 36): max scattering norm {} -> {}",
            num(r.scattering.max_norm),
            if r.scattering.passive {
                "passive on the grid"
            } else {
                "not passive"
            }
        ),
    );
    line(
        &mut out,
        format!(
            "  Llewellyn: min eta {}, min normalised margin {} -> {}",
            num(r.llewellyn.min_eta),
            num(r.llewellyn.min_margin),
            if r.llewellyn.absolutely_stable {
                "absolutely stable on the grid"
            } else {
                "not absolutely stable"
            }
        ),
    );
    line(
        &mut out,
        match unbounded_z_width(&r.z_width) {
            None => format!(
                "  Z-width: min {} decades over the grid",
                num(r.z_width.min_decades)
            ),
            Some(why) => format!("  Z-width: {why}"),
        },
    );
    out.push('\n');
    let picks = pick_rows(w.len(), 9);
    let mut headers = vec!["w (rad/s)".to_string()];
    for h in ["h11", "h12", "h21", "h22"] {
        headers.push(format!("|{h}| ({})", crate::render::hybrid_unit(h)));
    }
    // the transmitted impedance Z_t = F/V, and the scattering norm (a ratio of power waves)
    headers.extend(["|Z_t| (N s/m)".to_string(), "|S| (-)".to_string()]);
    let rows: Vec<Vec<String>> = picks
        .iter()
        .map(|&k| {
            vec![
                num(w[k]),
                num(r.hybrid.h11[k].norm()),
                num(r.hybrid.h12[k].norm()),
                num(r.hybrid.h21[k].norm()),
                num(r.hybrid.h22[k].norm()),
                num(r.transmitted[k].norm()),
                num(r.scattering.norm[k]),
            ]
        })
        .collect();
    out.push_str(&crate::render::table(&headers, &rows));
    out
}

fn closed_loop_text(out: &mut String, r: &Report, cl: &ClosedLoopReport) {
    let line = |out: &mut String, s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    line(
        out,
        format!(
            "  {} ({}): {}",
            if r.sampled.is_some() {
                "sampled-loop poles, s = ln(z)/T"
            } else {
                "zero-delay poles"
            },
            cl.zero_delay.poles.len(),
            inline_list(&cl.zero_delay.poles)
        ),
    );
    line(
        out,
        format!("  at zero delay: {}", stability_name(cl.zero_delay.stable)),
    );
    if r.delay > 0.0 || r.sampled.is_some() {
        line(
            out,
            format!(
                "  at the scenario's {}: {}",
                if r.sampled.is_some() {
                    "sampling period".to_string()
                } else {
                    format!("delay {} s", num(r.delay))
                },
                if r.sampled.is_some() {
                    stability_name(cl.stability).to_string()
                } else {
                    verdict_text(r, cl)
                }
            ),
        );
    }
    match cl.collocation {
        Some(c) => {
            if let Some(z) = cl.rightmost_root {
                line(
                    out,
                    format!("  rightmost root (collocation estimate): {}", complex(z)),
                );
            }
            line(
                out,
                format!(
                    "  (spectral collocation order {}, relative error {}{})",
                    c.order,
                    num(c.error),
                    match (c.complete, cl.basis.method) {
                        (true, _) => ", right half-plane fully resolved".to_string(),
                        (false, Some(_)) => ": it does not resolve the whole right half-plane \
                            region that can hold roots, so it only estimates the rightmost \
                            roots; the verdict above does not rest on it"
                            .to_string(),
                        (false, None) => ", right half-plane NOT fully resolved: a root \
                            further out may have been missed"
                            .to_string(),
                    }
                ),
            );
        }
        None => {
            if let Some(z) = cl.rightmost_root {
                line(out, format!("  rightmost root: {}", complex(z)));
            }
        }
    }
    if !cl.neutral_modes.is_empty() {
        line(
            out,
            format!(
                "  neutral modes: {} (|Re| <= {}: neither decaying nor growing; e.g. a conserved \
                 x_v - x_o without local position feedback)",
                inline_list(&cl.neutral_modes),
                num(cl.zero_delay.tolerance)
            ),
        );
    }
}

/// Complex numbers on one line, comma-separated.
fn inline_list(v: &[Complex64]) -> String {
    v.iter()
        .map(|z| {
            if z.re == f64::NEG_INFINITY {
                // s = ln(z)/T of a sampled pole at z = 0 (a deadbeat mode)
                "−∞ (z = 0)".to_string()
            } else {
                complex(*z)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `n` indices spread over `0..len` (all when `len <= n`).
fn pick_rows(len: usize, n: usize) -> Vec<usize> {
    if len <= n {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..n).map(|i| i * (len - 1) / (n - 1)).collect();
    v.dedup();
    v
}

/// Write the SVG plots of a report into `dir`.
pub fn write_plots(dir: &Path, r: &Report) -> Result<Vec<String>> {
    crate::outdir::create_dir("--plots", dir)?;
    let w = &r.hybrid.w;
    let mag = |v: &[Complex64]| -> Vec<(f64, f64)> {
        w.iter().zip(v).map(|(&x, z)| (x, z.norm())).collect()
    };
    let phase = |v: &[Complex64]| -> Vec<(f64, f64)> {
        w.iter()
            .zip(v)
            .map(|(&x, z)| (x, z.arg().to_degrees()))
            .collect()
    };
    let ideal_one: Vec<(f64, f64)> = w.iter().map(|&x| (x, 1.0)).collect();
    let line = |name: &str, points: Vec<(f64, f64)>, style: Style| Series {
        name: name.to_string(),
        points,
        style,
    };
    let h = &r.hybrid;
    let mut plots = vec![
        (
            "hybrid_magnitude.svg",
            Plot {
                title: format!(
                    "{}: |h_ij| (ideal |h12| = |h21| = 1, h11 = h22 = 0)",
                    r.title
                ),
                x_label: "w (rad/s)".into(),
                y_label: "magnitude (SI)".into(),
                log_x: true,
                log_y: true,
                series: vec![
                    line("|h11|", mag(&h.h11), Style::Line),
                    line("|h12|", mag(&h.h12), Style::Line),
                    line("|h21|", mag(&h.h21), Style::Line),
                    line("|h22|", mag(&h.h22), Style::Line),
                    line("ideal 1", ideal_one.clone(), Style::Dashed),
                ],
            },
        ),
        (
            "hybrid_phase.svg",
            Plot {
                title: format!(
                    "{}: phase of h_ij (ideal h12: 0 deg, h21: 180 deg)",
                    r.title
                ),
                x_label: "w (rad/s)".into(),
                y_label: "phase (deg)".into(),
                log_x: true,
                log_y: false,
                series: vec![
                    line("h11", phase(&h.h11), Style::Line),
                    line("h12", phase(&h.h12), Style::Line),
                    line("h21", phase(&h.h21), Style::Line),
                    line("h22", phase(&h.h22), Style::Line),
                ],
            },
        ),
        (
            "z_width.svg",
            Plot {
                title: format!("{}: Z-width and transmitted impedance", r.title),
                x_label: "w (rad/s)".into(),
                y_label: "|Z| (N s/m)".into(),
                log_x: true,
                log_y: true,
                series: vec![
                    line("|Z_min| = |h11|", mag(&r.z_width.z_min), Style::Line),
                    line("|Z_max|", mag(&r.z_width.z_max), Style::Line),
                    line("|Z_t|", mag(&r.transmitted), Style::Line),
                    line("|Z_e|", mag(&r.z_e), Style::Dashed),
                ],
            },
        ),
        (
            "scattering.svg",
            Plot {
                title: format!("{}: scattering norm (passive when <= 1)", r.title),
                x_label: "w (rad/s)".into(),
                y_label: "max singular value of S".into(),
                log_x: true,
                log_y: true,
                series: vec![
                    line(
                        "|S|",
                        w.iter()
                            .zip(&r.scattering.norm)
                            .map(|(&x, &y)| (x, y))
                            .collect(),
                        Style::Line,
                    ),
                    line("1", ideal_one, Style::Dashed),
                ],
            },
        ),
    ];
    if let Some(cl) = &r.closed_loop {
        let poles = &cl.zero_delay.poles;
        let mut series = vec![line(
            "zero-delay poles",
            poles.iter().map(|p| (p.re, p.im)).collect(),
            Style::Cross,
        )];
        if let (Some(z), true) = (cl.rightmost_root, r.delay > 0.0) {
            series.push(line(
                "rightmost root with delay",
                vec![(z.re, z.im)],
                Style::Circle,
            ));
        }
        plots.push((
            "poles.svg",
            Plot {
                title: format!("{}: closed-loop poles", r.title),
                x_label: "Re s (1/s)".into(),
                y_label: "Im s (rad/s)".into(),
                log_x: false,
                log_y: false,
                series,
            },
        ));
    }
    let mut written = Vec::new();
    for (name, plot) in plots {
        let path = dir.join(name);
        crate::outdir::write_file("--plots", &path, plot.to_svg().as_bytes())?;
        written.push(path.display().to_string());
    }
    Ok(written)
}

/// Why the JSON's `max_stable_gain` is null (the search failed, or no gain destabilises), or
/// `None` when it has a value.
fn gain_note(s: &SampledReport) -> Option<String> {
    match (&s.max_stable_gain, &s.max_stable_gain_error) {
        (_, Some(e)) => Some(format!("search failed: {e}")),
        (Some(g), None) if g.gain.is_none() => {
            Some("no gain factor destabilises the loop".to_string())
        }
        _ => None,
    }
}

/// Why the JSON's `max_stable_period` is null, or `None` when it has a value.
fn period_note(s: &SampledReport) -> Option<String> {
    match (&s.max_stable_period, &s.max_stable_period_error) {
        (_, Some(e)) => Some(format!("search failed: {e}")),
        (Some(m), None) if m.dt.is_none() => Some("stable up to a period of 10 s".to_string()),
        _ => None,
    }
}

/// Run `teleop analyze`.
pub fn analyze(args: &AnalyzeArgs) -> Result<Output> {
    let (source, scenario) = load(args)?;
    let w = match &args.w {
        Some(text) => {
            let w = parse_grid(text, "--w")?;
            if let Some(bad) = w.iter().find(|&&x| x <= 0.0) {
                return Err(InputError::new(
                    "--w",
                    format!("frequency {bad} rad/s: the analysis grid needs frequencies > 0"),
                )
                .into());
            }
            if let Some(s) = &scenario.sampling {
                let nyquist = std::f64::consts::PI / s.period;
                if let Some(bad) = w.iter().find(|&&x| x >= nyquist) {
                    return Err(InputError::new(
                        "--w",
                        format!(
                            "frequency {bad} rad/s is at or above the Nyquist frequency π/T = {nyquist} rad/s of the scenario's sampling period T = {} s",
                            s.period
                        ),
                    )
                    .into());
                }
            }
            Some(w)
        }
        None => None,
    };
    let mut options = AnalysisOptions::default();
    options.w = w;
    // a failed computation gets the file name from `crate::run`
    let report = run_analysis(&scenario, &options)?;
    let mut text = report_text(&source, &report);
    let mut json = report_json(scenario_json(&source, &scenario), &report);
    if let Some(dir) = &args.plots {
        let written = write_plots(Path::new(dir), &report)?;
        text.push_str(&format!("\nplots: {}\n", written.join(", ")));
        json["plots"] = json!(written);
    }
    Ok(Output { json, text })
}
