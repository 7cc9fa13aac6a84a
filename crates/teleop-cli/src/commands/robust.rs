//! `teleop robust SCENARIO`: robust stability margins of a scenario's `[uncertainty]`, in the
//! manner of MATLAB's `robstab` and laid out like seed 000 Table IV. The numerics are
//! [`teleop_model::uncertain::margin_table`] and [`teleop_robust::robstab`].

use crate::commands::analyze::{load, scenario_json, AnalyzeArgs};
use crate::error::InputError;
use crate::render::{num, table};
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::{json, Map, Value};
use teleop_model::scenario::SystemKind;
use teleop_model::uncertain::{margin_table_with_progress, Margin, MarginSelection, MarginTable};
use teleop_model::uncertainty::ParamGroup;
use teleop_model::{ModelError, Scenario};
use teleop_robust::RobStabOptions;

/// Arguments of `teleop robust`.
#[derive(Debug, Args)]
pub struct RobustArgs {
    /// Scenario file with an [uncertainty] section (TOML, docs/scenario.md; `-` for stdin)
    #[arg(value_name = "SCENARIO")]
    pub file: String,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
    /// Write progress lines on stderr when it is not a terminal (one each 10 % or 5 s; a
    /// terminal always shows a bar)
    #[arg(long)]
    pub progress: bool,
    /// Only the margin with uncertainty on this group: operator, novice, environment, devices,
    /// dynamic (the [uncertainty.dynamic.*] blocks) or all (default: every group, all, and each
    /// parameter and dynamic block alone: a Table IV)
    #[arg(long, value_name = "GROUP")]
    pub group: Option<String>,
    /// Number of log-spaced frequencies between the scenario's w_min and w_max (default: the
    /// scenario's [analysis] w if it lists frequencies, else 60); given, it wins over
    /// [analysis] w. The margins' upper bound of mu is certified between them (delay-free
    /// loops); the grid seeds the search and its intervals
    #[arg(long, value_name = "N")]
    pub points: Option<usize>,
    /// ε of the complex regularisation of the real parameters in the μ upper bound of the
    /// grid method, used for loops with delays (0 for none; delay-free loops get the
    /// certified bound of the real structure itself; docs/commands/robust.md)
    #[arg(long, value_name = "EPS", default_value_t = 0.02)]
    pub regularisation: f64,
    /// Instead of the margins: bounds on the worst-case gain |G_TO,FROM(jw)| over the declared
    /// box (of --group, default all), e.g. `x_o_star,x_n`; FROM an input and TO an output of
    /// the scenario's loop or the difference of two, e.g. the tracking error `x_o-x_n`
    /// (docs/commands/robust.md)
    #[arg(long, value_name = "FROM,TO")]
    pub wcgain: Option<String>,
}

fn fnum(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn pct(x: Option<f64>) -> String {
    match x {
        None => String::new(),
        Some(v) if v >= 100.0 => "100%+".to_string(),
        Some(v) if v >= 10.0 => format!("{v:.0}%"),
        Some(v) => format!("{v:.2}%"),
    }
}

/// The gains (and delay) the margins are computed with, for the report.
fn gains_of(s: &Scenario) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = Vec::new();
    if let Some(g) = &s.gains {
        out.extend(g.present().into_iter().map(|(k, v)| (k.to_string(), v)));
    }
    if let Some(g) = &s.peb {
        out.extend([
            ("kp_m".to_string(), g.kp_m),
            ("kv_m".to_string(), g.kv_m),
            ("kp_s".to_string(), g.kp_s),
            ("kv_s".to_string(), g.kv_s),
        ]);
    }
    if let Some(f) = &s.force_reflection {
        out.extend([
            ("k_f".to_string(), f.k_f),
            ("kp_s".to_string(), f.kp_s),
            ("kv_s".to_string(), f.kv_s),
        ]);
    }
    out
}

fn margin_json(m: &Margin) -> Value {
    let r = &m.result;
    let mut values = Map::new();
    let mut delta = Map::new();
    for (i, p) in m.params.iter().enumerate() {
        if let (Some(v), Some(d)) = (r.values.get(i), r.delta.get(i)) {
            values.insert(p.name.clone(), fnum(*v));
            delta.insert(p.name.clone(), fnum(*d));
        }
    }
    let verification = r.verification.as_ref().map(|v| {
        json!({
            "method": v.method,
            "root": [fnum(v.root[0]), fnum(v.root[1])],
            "distance": fnum(v.distance),
            "rightmost": [fnum(v.rightmost[0]), fnum(v.rightmost[1])],
            "unstable_beyond": v.unstable_beyond,
            "error": v.error,
            "verified": verified(v),
        })
    });
    json!({
        "uncertainty": m.label,
        "parameters": m.params.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
        "k_lower": fnum(r.k_lower),
        "k_upper": fnum(r.k_upper),
        "relative_gap": fnum(r.relative_gap()),
        "mu_upper_peak": r.mu_upper_peak,
        "peak_frequency": r.peak_frequency,
        "critical_frequency": r.critical_frequency.map(fnum),
        "residual": fnum(r.residual),
        "delta": delta,
        "values": values,
        "nominal_rightmost": [r.nominal_rightmost[0], r.nominal_rightmost[1]],
        "verification": verification,
        "frequencies": r.points.len(),
        "certified": r.certified,
        "acceptable_percent": m.params.iter().map(|p| (p.name.clone(), fnum(p.percent_at(r.k_lower)))).collect::<Map<_, _>>(),
        "dynamic": crate::commands::robust_dynamic::margin_dynamic_json(m),
    })
}

/// Largest `|s − jω_c| / max(1, ω_c)` of the rebuilt loop's root for `k_upper` to count as
/// verified.
const VERIFIED_DISTANCE: f64 = 1e-6;

/// Whether the destabilising values behind `k_upper` were confirmed: the rebuilt loop has a
/// root at `jω_c` (within [`VERIFIED_DISTANCE`]) and is not shown stable beyond it.
fn verified(v: &teleop_robust::robstab::Verification) -> bool {
    v.error.is_none() && v.distance <= VERIFIED_DISTANCE && v.unstable_beyond != Some(false)
}

fn verified_text(m: &Margin) -> String {
    match &m.result.verification {
        None => "no destabilising values found".into(),
        Some(v) => match &v.error {
            Some(e) => format!("not checked: {e}"),
            None => format!(
                "{}root {} {} {}j (|s - j w_c|/max(1, w_c) = {}){}",
                if verified(v) {
                    ""
                } else {
                    "UNVERIFIED k_upper: "
                },
                num(v.root[0]),
                if v.root[1] < 0.0 { "-" } else { "+" },
                num(v.root[1].abs()),
                num(v.distance),
                match v.unstable_beyond {
                    Some(true) => ", unstable at 1.02 x",
                    Some(false) => ", NOT unstable at 1.02 x",
                    None => "",
                }
            ),
        },
    }
}

fn render(name: &str, s: &Scenario, t: &MarginTable, opts: &RobStabOptions) -> Output {
    let gains = gains_of(s);
    let mut text = format!(
        "{name}: {} {} at a one-way delay of {} s (delays exact), {} uncertain parameters\n",
        s.system.name(),
        s.architecture,
        num(s.channel.delay),
        t.params.len()
    );
    text.push_str(&format!(
        "gains: {}\n",
        if gains.is_empty() {
            "none".to_string()
        } else {
            gains
                .iter()
                .map(|(k, v)| format!("{k} = {}", num(*v)))
                .collect::<Vec<_>>()
                .join(", ")
        }
    ));
    text.push_str(&format!(
        "declared: {}\n\n",
        t.params
            .iter()
            .map(|p| match p.percent {
                Some(q) => format!("{} = {} +- {}%", p.name, num(p.nominal), num(q)),
                None => format!(
                    "{} = {} in [{}, {}]",
                    p.name,
                    num(p.nominal),
                    num(p.lo),
                    num(p.hi)
                ),
            })
            .collect::<Vec<_>>()
            .join(", ")
    ));
    text.push_str(
        "margin k: every declared range may grow by the factor k (k_lower from the mu upper \
         bound, k_upper a destabilising perturbation found)\n",
    );
    let mut rows = Vec::new();
    for m in t.group_margins.iter().chain(&t.single_margins) {
        let r = &m.result;
        rows.push(vec![
            m.label.clone(),
            num(r.k_lower),
            num(r.k_upper),
            format!("{:.2}%", 100.0 * r.relative_gap()),
            r.critical_frequency.map_or("-".into(), num),
        ]);
    }
    let headers: Vec<String> = ["uncertainty on", "k_lower", "k_upper", "gap", "w_c (rad/s)"]
        .iter()
        .map(|x| x.to_string())
        .collect();
    text.push_str(&table(&headers, &rows));
    // Table IV; the comparison with seed 000 only for its own (human) kind of scenario
    let human = s.system == SystemKind::Human;
    if !t.single_margins.is_empty() || t.group_margins.len() > 1 {
        text.push_str(if human {
            "\nacceptable % variation from nominal to maintain stability (100 k_lower x declared \
             %; seed 000 Table IV)\n"
        } else {
            "\nacceptable % variation from nominal to maintain stability (100 k_lower x declared \
             %)\n"
        });
        let mut headers = vec!["parameter".to_string()];
        headers.extend(t.group_margins.iter().map(|m| m.label.clone()));
        if !t.single_margins.is_empty() {
            headers.push("alone".to_string());
        }
        let mut rows = Vec::new();
        for (i, p) in t.params.iter().enumerate() {
            let mut row = vec![p.name.clone()];
            for m in &t.group_margins {
                row.push(pct(MarginTable::percent(m, &p.name)));
            }
            if let Some(m) = t.single_margins.get(i) {
                row.push(pct(MarginTable::percent(m, &p.name)));
            }
            rows.push(row);
        }
        rows.extend(crate::commands::robust_dynamic::table_iv_rows(t, pct));
        text.push_str(&table(&headers, &rows));
        if let Some((capped, raw)) = t.average_all() {
            text.push_str(&format!(
                "average over the parameters with all uncertain: {capped:.1}% (entries capped at \
                 100%; {raw:.1}% uncapped)"
            ));
            text.push_str(if human {
                "; seed 000 reports approximately 37% with its unpublished gains\n"
            } else {
                "\n"
            });
        }
    }
    text.push_str("\ndestabilising values (at k_upper), checked by rebuilding the scenario:\n");
    for m in t.group_margins.iter().chain(&t.single_margins) {
        let r = &m.result;
        let vals = m
            .params
            .iter()
            .zip(&r.values)
            .map(|(p, v)| format!("{} = {}", p.name, num(*v)))
            .collect::<Vec<_>>()
            .join(", ");
        text.push_str(&format!(
            "  {}: {vals}\n    {}\n",
            m.label,
            verified_text(m)
        ));
    }
    text.push_str(&crate::commands::robust_dynamic::dynamic_text(t));
    let margins: Vec<&Margin> = t.group_margins.iter().chain(&t.single_margins).collect();
    let uncertified: Vec<&str> = margins
        .iter()
        .filter(|m| !m.result.certified)
        .map(|m| m.label.as_str())
        .collect();
    let certified_text = format!(
        "mu upper bound: mixed D,G scalings, certified on every frequency interval of [0, inf] \
         (frequency as a real parameter, branch and bound from {} grid frequencies, level \
         margin {}%)",
        opts.grid.len(),
        num(100.0 * opts.cover_margin)
    );
    let grid_text = format!(
        "mixed D,G scalings with complex regularisation eps = {}; {} grid frequencies plus w = \
         0, natural frequencies, w -> inf proxies, refinement (over the evaluated frequencies)",
        num(opts.regularisation),
        opts.grid.len()
    );
    text.push_str(&if uncertified.is_empty() {
        format!("{certified_text}\n")
    } else if uncertified.len() == margins.len() {
        format!("mu upper bound: {grid_text}\n")
    } else {
        format!(
            "{certified_text}; except for {}: {grid_text}\n",
            uncertified.join(", ")
        )
    });
    let groups: Vec<&str> = t.groups.iter().map(|g: &ParamGroup| g.name()).collect();
    let json = json!({
        "scenario": scenario_json(name, s),
        "gains": gains.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<Map<_, _>>(),
        "parameters": t.params.iter().zip(&groups).map(|(p, g)| json!({
            "name": p.name,
            "group": g,
            "nominal": p.nominal,
            "lo": p.lo,
            "hi": p.hi,
            "percent": p.percent,
        })).collect::<Vec<_>>(),
        "margins": t.group_margins.iter().map(margin_json).collect::<Vec<_>>(),
        "single": t.single_margins.iter().map(margin_json).collect::<Vec<_>>(),
        "average_all_percent": t.average_all().map(|x| json!({"capped": x.0, "uncapped": x.1})),
        "dynamic": crate::commands::robust_dynamic::declared_json(t),
        "regularisation": opts.regularisation,
        "grid_points": opts.grid.len(),
    });
    Output { json, text }
}

/// Run `teleop robust`.
pub fn robust(args: &RobustArgs) -> Result<Output> {
    let (name, s) = load(&AnalyzeArgs {
        file: Some(args.file.clone()),
        json: false,
        w: None,
        plots: None,
    })?;
    if s.uncertainty.is_none() {
        return Err(InputError::new(
            &name,
            "the scenario has no [uncertainty] section (docs/scenario.md) naming the uncertain \
             parameters",
        )
        .into());
    }
    if let Some(p) = args.points {
        if !(2..=100_000).contains(&p) {
            return Err(InputError::new("--points", "must be between 2 and 100000").into());
        }
    }
    if !(args.regularisation.is_finite() && (0.0..1.0).contains(&args.regularisation)) {
        return Err(InputError::new("--regularisation", "must be in [0, 1)").into());
    }
    let selection = match args.group.as_deref() {
        None => MarginSelection::Table,
        Some(g) => {
            if ![
                "operator",
                "novice",
                "environment",
                "devices",
                "dynamic",
                "all",
            ]
            .contains(&g)
            {
                return Err(InputError::new(
                    "--group",
                    format!(
                        "unknown group {g:?} (expected operator, novice, environment, devices, \
                         dynamic or all)"
                    ),
                )
                .into());
            }
            if g != "all" {
                check_group_has_parameters(&name, &s, g)?;
            }
            MarginSelection::Group(g.to_string())
        }
    };
    let lo = s.analysis.w_min.unwrap_or(1e-2);
    let hi = s.analysis.w_max.unwrap_or(1e3);
    // an explicit --points wins over the scenario's [analysis] w
    let grid = match (&s.analysis.w, args.points) {
        (Some(w), None) => w.clone(),
        (_, p) => teleop_model::scenario::log_grid(lo, hi, p.unwrap_or(60)),
    };
    let mut opts = RobStabOptions::default();
    opts.grid = grid;
    opts.regularisation = args.regularisation;
    if let Some(spec) = &args.wcgain {
        return wcgain_command(&name, &s, spec, args.group.as_deref(), opts);
    }
    let bar = crate::progress::Progress::new("teleop robust", "margins", 0, args.progress);
    let t = margin_table_with_progress(&s, &selection, &opts, &|d, n| bar.set(d as u64, n as u64));
    bar.finish();
    let t = t.map_err(|e| -> anyhow::Error {
        match e {
            // a failed computation is prefixed with the file name once, by `crate::run`
            ModelError::Invalid(m) => InputError::new(&name, m).into(),
            other => other.into(),
        }
    })?;
    Ok(render(&name, &s, &t, &opts))
}

/// The `--group` error for a group none of whose parameters (for `dynamic`: blocks) the
/// scenario declares uncertain (the flag's fault, not the file's).
fn check_group_has_parameters(name: &str, s: &Scenario, g: &str) -> Result<()> {
    use teleop_model::uncertainty::{parameter, uncertain_dynamics, uncertain_parameters};
    if g == "dynamic" {
        if uncertain_dynamics(s)
            .map_err(|e| InputError::new(name, e))?
            .is_empty()
        {
            return Err(InputError::new(
                "--group",
                format!(
                    "\"dynamic\": {name} declares no dynamic block ([uncertainty.dynamic.<name>])"
                ),
            )
            .into());
        }
        return Ok(());
    }
    let all = uncertain_parameters(s).map_err(|e| InputError::new(name, e))?;
    if all
        .iter()
        .any(|p| parameter(s.system, &p.name).is_some_and(|i| i.group.name() == g))
    {
        return Ok(());
    }
    Err(InputError::new(
        "--group",
        format!(
            "{g:?}: no parameter of this group is declared in the [uncertainty] section of {name} \
             (declared: {})",
            all.iter()
                .map(|p| p.name.clone())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    )
    .into())
}

/// `teleop robust SCENARIO --wcgain FROM,TO`: [`teleop_model::wcgain::scenario_wcgain`].
fn wcgain_command(
    name: &str,
    s: &Scenario,
    spec: &str,
    group: Option<&str>,
    ropts: RobStabOptions,
) -> Result<Output> {
    use teleop_model::uncertainty::{parameter, uncertain_parameters};
    use teleop_model::wcgain::{scenario_wcgain, signals};
    let (ins, outs) = signals(s).map_err(|e| InputError::new(name, e.to_string()))?;
    let available = format!("inputs: {}; outputs: {}", ins.join(", "), outs.join(", "));
    let (from, to) = match spec.split_once(',') {
        Some((f, t)) if !f.trim().is_empty() && !t.trim().is_empty() => (f.trim(), t.trim()),
        _ => {
            return Err(InputError::new(
                "--wcgain",
                format!("expected FROM,TO, got {spec:?} ({available})"),
            )
            .into())
        }
    };
    if !ins.iter().any(|x| x == from) {
        return Err(InputError::new(
            "--wcgain",
            format!("{from:?} is not an input of the loop ({available})"),
        )
        .into());
    }
    teleop_model::wcgain::output_terms(to, &outs).map_err(|e| {
        let m = match e {
            ModelError::Invalid(m) => m,
            other => other.to_string(),
        };
        InputError::new("--wcgain", format!("{m} ({available})"))
    })?;
    let all = uncertain_parameters(s).map_err(|e| InputError::new(name, e))?;
    let params: Vec<_> = match group {
        None | Some("all") => all,
        Some(g) => all
            .into_iter()
            .filter(|p| parameter(s.system, &p.name).is_some_and(|i| i.group.name() == g))
            .collect(),
    };
    if params.is_empty() {
        return Err(InputError::new(
            "--group",
            "no declared uncertain parameter is in this group",
        )
        .into());
    }
    let mut opts = teleop_robust::WcGainOptions::default();
    opts.grid = ropts.grid.clone();
    opts.grid.push(0.0);
    opts.robstab = ropts;
    let r = scenario_wcgain(s, &params, from, to, &opts).map_err(|e| -> anyhow::Error {
        match e {
            ModelError::Invalid(m) => InputError::new(name, m).into(),
            other => other.into(),
        }
    })?;
    let g = &r.gain;
    let mut worst = Map::new();
    for (p, v) in params.iter().zip(&g.values) {
        worst.insert(p.name.clone(), fnum(*v));
    }
    let verified = g.verification.as_ref().map(|v| {
        json!({
            "method": v.method,
            "gain": fnum(v.gain),
            "relative_error": fnum(v.relative_error),
            "error": v.error,
        })
    });
    let mut text = format!(
        "{name}: {} {} at a one-way delay of {} s (delays exact)\n",
        s.system.name(),
        s.architecture,
        num(s.channel.delay)
    );
    text.push_str(&format!(
        "worst-case gain |G({from} -> {to})(jw)| over {} uncertain parameters ({})\n",
        params.len(),
        params
            .iter()
            .map(|p| p.name.clone())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    text.push_str(&format!(
        "robustly stable over the declared ranges: margin k = {} .. {}\n",
        num(r.margin.k_lower),
        num(r.margin.k_upper)
    ));
    text.push_str(&format!(
        "  lower {}  upper {}  gap {:.2}%\n  at w = {} rad/s, nominal gain there {}\n",
        num(g.lower),
        num(g.upper),
        100.0 * (g.upper - g.lower) / g.upper.max(1e-300),
        num(g.frequency),
        num(g.nominal)
    ));
    text.push_str(&format!(
        "worst values: {}\n",
        params
            .iter()
            .zip(&g.values)
            .map(|(p, v)| format!("{} = {}", p.name, num(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if let Some(v) = &g.verification {
        text.push_str(&match &v.error {
            Some(e) => format!("not checked: {e}\n"),
            None => format!(
                "checked by rebuilding the scenario: gain {} (relative difference {})\n",
                num(v.gain),
                num(v.relative_error)
            ),
        });
    }
    text.push_str(&format!(
        "upper bound: skewed mu (mixed D,G scalings) bisection; {} frequencies incl. w = 0 and \
         refinement around the peak\n",
        g.points.len()
    ));
    let json = json!({
        "scenario": scenario_json(name, s),
        "wcgain": {
            "from": from,
            "to": to,
            "parameters": params.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
            "lower": fnum(g.lower),
            "upper": fnum(g.upper),
            "frequency": fnum(g.frequency),
            "nominal": fnum(g.nominal),
            "worst_parameters": worst,
            "delta": params.iter().zip(&g.delta).map(|(p, d)| (p.name.clone(), fnum(*d))).collect::<Map<_, _>>(),
            "verified": verified,
            "margin": {"k_lower": fnum(r.margin.k_lower), "k_upper": fnum(r.margin.k_upper)},
            "frequencies": g.points.len(),
        },
    });
    Ok(Output { json, text })
}
