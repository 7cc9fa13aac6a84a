//! `teleop identify hybrid LOG.csv`: hybrid parameters of a teleoperator from a logged
//! experiment by spectral analysis (seed 002 §6.3); `teleop identify greybox LOG.csv`: the novice
//! or operator model fitted to a log on the simulation error (seed 000 §II-B3). Numerics in
//! `teleop_ident::hybrid_ident` and `teleop_ident::greybox`.

use crate::commands::register::ident_error;
use crate::error::InputError;
use crate::grid::parse_grid;
use crate::render::{num, table};
use crate::svg::{decimate, write_plots, Plot, Series, Style};
use crate::sysfile::read_source;
use crate::Output;
use anyhow::Result;
use clap::{Args, Subcommand, ValueEnum};
use serde_json::{json, Map, Value};
use std::path::Path;
use teleop_ident::csvlog::CsvLog;
use teleop_ident::greybox::{
    data_from_log, fit, GreyBoxColumns, GreyBoxData, GreyBoxFit, GreyBoxModel, GreyBoxOptions, Hold,
};
use teleop_ident::hybrid_ident::{
    hybrid_from_log, sampling_period, Columns, HybridParameter, HybridTest, Method,
};

/// `teleop identify` subcommands.
#[derive(Debug, Subcommand)]
pub enum IdentifyCommand {
    /// Hybrid parameters from a free-motion or locked-master log (spectral analysis)
    #[command(
        long_about = "Hybrid parameters from a log (seed 002 §6.3): a free-motion log \
        (--test free, F_e = 0) gives h11 = F_h/(s X_m) and h21 = -X_s/X_m; a locked-master log \
        (--test locked, X_m = 0) gives h12 = F_h/F_e and h22 = -s X_s/F_e. Blackman-Tukey with \
        a Hann lag window of --lags M (as MATLAB spa; default min(N/10, 30)) or Welch averaging \
        of --welch L samples; with the squared coherence and the 99% confidence radius. \
        --plots DIR writes Bode magnitude and phase with the 99% band and the coherence.\n\n\
        JSON: {\"test\", \"dt\", \"samples\", \"method\", \"w\", \"parameters\": {\"h11\": \
        {\"response\": [[re, im], ...], \"coherence\": [...], \"radius99\": [...]}, ...}}, plus \
        \"plots\" when written."
    )]
    Hybrid(HybridArgs),
    /// Grey-box fit of the novice or operator model to a log (simulation error, LM)
    #[command(
        long_about = "Grey-box estimation (seed 000 §II-B3): the novice model (eq. (1), \
        parameters m_n, b_n, k_n; input x_nu, output x_n) or the operator model (eqs. (3)-(6), \
        m_o, b_o, k_o1, k_o2, k_a; inputs f_h and x_o_star, outputs x_o and, when the log has \
        it, f_o) fitted by bound-constrained Levenberg-Marquardt to minimise the error of the \
        model simulated (exact ZOH or triangle hold per input, --hold; from rest) from the \
        logged inputs against the logged \
        outputs. Parameters stay >= 0; with the stability constraint (default) every iterate \
        is a stable model. A position log fixes only b_n/m_n and k_n/m_n, so m_n is held by \
        default; without f_o, b_o is held (x_o depends on b_o + k_o2 only). Reports the MSE \
        and RMS error, standard errors from sigma^2 (J^T J)^-1, the correlation matrix and the \
        sensitivity of the MSE to each parameter.\n\n\
        JSON: {\"model\", \"hold\": {INPUT: \"zoh\"|\"foh\"}, \"dt\", \"samples\", \"parameters\": {NAME: {\"value\", \"std_error\", \
        \"initial\", \"unit\", \"fixed\", \"at_bound\", \"sensitivity\": {\"mse_up\", \
        \"mse_down\", \"rms_slope_mm_per_unit\", \"mse_increase_percent\"}}}, \"outputs\": \
        {NAME: {\"mse\", \"rms\", \"fit_percent\"}}, \"rms_mm\", \"correlation\": {\"parameters\", \
        \"matrix\"}, \"normal_rcond\", \"poles\", \"stable\", \"iterations\", \"termination\", \
        \"notes\"}."
    )]
    Greybox(GreyboxArgs),
}

/// The experiment a log records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TestKind {
    /// Slave in free motion (F_e = 0): h11, h21
    Free,
    /// Master locked (X_m = 0): h12, h22
    Locked,
}

/// Arguments of `teleop identify hybrid`.
#[derive(Debug, Args)]
pub struct HybridArgs {
    /// The log: CSV with a header row, uniformly sampled (`-` = stdin)
    #[arg(value_name = "LOG.csv")]
    pub log: String,
    /// Which experiment the log records
    #[arg(long, value_enum)]
    pub test: TestKind,
    /// Column names, as `t=time,f_h=Fh,x_m=xm,x_s=xs,f_e=Fe` (defaults t, f_h, x_m, x_s, f_e)
    #[arg(long, value_name = "MAP")]
    pub columns: Option<String>,
    /// Blackman-Tukey lag window width M (default min(N/10, 30))
    #[arg(long, value_name = "M", conflicts_with = "welch")]
    pub lags: Option<usize>,
    /// Welch averaging with segments of L samples instead
    #[arg(long, value_name = "L")]
    pub welch: Option<usize>,
    /// Frequencies in rad/s: a list, `logspace:A,B,N` or `linspace:A,B,N` (default 30 points
    /// log-spaced from the resolution 2π/(M T) to the Nyquist frequency π/T)
    #[arg(long, value_name = "GRID", allow_hyphen_values = true)]
    pub w: Option<String>,
    /// Write Bode magnitude and phase plots with the 99% confidence band
    /// (`hXY_magnitude.svg`, `hXY_phase.svg`) and `coherence.svg` into DIR
    #[arg(long, value_name = "DIR")]
    pub plots: Option<String>,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
}

fn parse_columns(map: Option<&str>) -> Result<Columns, InputError> {
    let mut c = Columns::default();
    let Some(map) = map else { return Ok(c) };
    for item in map.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (k, v) = item.split_once('=').ok_or_else(|| {
            InputError::new("--columns", format!("{item:?} is not SIGNAL=COLUMN"))
        })?;
        let slot = match k.trim() {
            "t" => &mut c.time,
            "f_h" => &mut c.f_h,
            "x_m" => &mut c.x_m,
            "x_s" => &mut c.x_s,
            "f_e" => &mut c.f_e,
            other => {
                return Err(InputError::new(
                    "--columns",
                    format!("unknown signal {other:?} (t, f_h, x_m, x_s, f_e)"),
                ))
            }
        };
        *slot = v.trim().to_string();
    }
    Ok(c)
}

/// `teleop identify hybrid`.
pub fn hybrid(a: &HybridArgs) -> Result<Output> {
    let cols = parse_columns(a.columns.as_deref())?;
    let (source, text) = read_source(&a.log)?;
    let log = CsvLog::parse(&text).map_err(|e| ident_error(&source, e))?;
    let dt = sampling_period(&log, &cols.time).map_err(|e| ident_error(&source, e))?;
    let n = log.len();
    let method = match (a.welch, a.lags) {
        (Some(l), _) => Method::Welch(l),
        (None, Some(m)) => Method::BlackmanTukey(m),
        (None, None) => Method::BlackmanTukey((n / 10).clamp(1, 30)),
    };
    let width = match method {
        Method::BlackmanTukey(m) | Method::Welch(m) => m.max(1),
    };
    let w = match &a.w {
        Some(g) => parse_grid(g, "--w")?,
        None => {
            let lo = (std::f64::consts::TAU / (width as f64 * dt)).log10();
            let hi = (std::f64::consts::PI / dt).log10();
            (0..30)
                .map(|k| 10f64.powf(lo + (hi - lo) * k as f64 / 29.0))
                .collect()
        }
    };
    let test = match a.test {
        TestKind::Free => HybridTest::FreeMotion,
        TestKind::Locked => HybridTest::LockedMaster,
    };
    let params =
        hybrid_from_log(&log, test, &cols, method, &w).map_err(|e| ident_error(&source, e))?;
    let method_json = match method {
        Method::BlackmanTukey(m) => json!({"blackman_tukey": m}),
        Method::Welch(l) => json!({"welch": l}),
    };
    let mut pj = Map::new();
    for p in &params {
        let e = &p.estimate;
        pj.insert(
            p.name.to_string(),
            json!({
                "response": e.response.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
                "coherence": e.coherence,
                "radius99": e.radius(0.99),
            }),
        );
    }
    let test_name = match a.test {
        TestKind::Free => "free",
        TestKind::Locked => "locked",
    };
    let mut json = json!({
        "test": test_name,
        "dt": dt,
        "samples": n,
        "method": method_json,
        "w": w,
        "parameters": Value::Object(pj),
    });
    let mut text = to_text(&source, n, dt, method, &params);
    if let Some(dir) = &a.plots {
        let written = write_plots(Path::new(dir), hybrid_plots(&source, &params))?;
        text.push_str(&format!("\nplots: {}\n", written.join(", ")));
        json["plots"] = json!(written);
    }
    Ok(Output { json, text })
}

/// Bode plots of the estimates with their 99% confidence bands, and the coherences.
fn hybrid_plots(source: &str, params: &[HybridParameter]) -> Vec<(String, Plot)> {
    let line = |name: String, points: Vec<(f64, f64)>, style: Style| Series {
        name,
        points,
        style,
    };
    let mut plots = Vec::new();
    let mut coherence = Vec::new();
    for p in params {
        let e = &p.estimate;
        let r = e.radius(0.99);
        let at = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            (0..e.w.len()).map(|k| (e.w[k], f(k))).collect()
        };
        let mag = |k: usize| e.response[k].norm();
        // the disc of radius r about ĥ spans |ĥ| ± r and arg ĥ ± asin(r/|ĥ|)
        let half_angle = |k: usize| {
            if r[k] >= mag(k) {
                180.0
            } else {
                (r[k] / mag(k)).asin().to_degrees()
            }
        };
        let phase = |k: usize| e.response[k].arg().to_degrees();
        plots.push((
            format!("{}_magnitude.svg", p.name),
            Plot {
                title: format!("{source}: |{}| with its 99% confidence band", p.name),
                x_label: "w (rad/s)".into(),
                y_label: "magnitude (SI)".into(),
                log_x: true,
                log_y: true,
                series: vec![
                    line(format!("|{}|", p.name), at(&mag), Style::Line),
                    line("upper 99%".into(), at(&|k| mag(k) + r[k]), Style::Dashed),
                    line(
                        "lower 99%".into(),
                        at(&|k| {
                            let v = mag(k) - r[k];
                            if v > 0.0 {
                                v
                            } else {
                                f64::NAN
                            }
                        }),
                        Style::Dashed,
                    ),
                ],
            },
        ));
        plots.push((
            format!("{}_phase.svg", p.name),
            Plot {
                title: format!("{source}: phase of {} with its 99% confidence band", p.name),
                x_label: "w (rad/s)".into(),
                y_label: "phase (deg)".into(),
                log_x: true,
                log_y: false,
                series: vec![
                    line(format!("arg {}", p.name), at(&phase), Style::Line),
                    line(
                        "upper 99%".into(),
                        at(&|k| phase(k) + half_angle(k)),
                        Style::Dashed,
                    ),
                    line(
                        "lower 99%".into(),
                        at(&|k| phase(k) - half_angle(k)),
                        Style::Dashed,
                    ),
                ],
            },
        ));
        coherence.push(line(
            format!("{} coherence", p.name),
            at(&|k| e.coherence[k]),
            Style::Line,
        ));
    }
    plots.push((
        "coherence.svg".into(),
        Plot {
            title: format!("{source}: squared coherence"),
            x_label: "w (rad/s)".into(),
            y_label: "coherence".into(),
            log_x: true,
            log_y: false,
            series: coherence,
        },
    ));
    plots
}

fn to_text(source: &str, n: usize, dt: f64, method: Method, params: &[HybridParameter]) -> String {
    let m = match method {
        Method::BlackmanTukey(m) => format!("Blackman-Tukey, Hann lag window M = {m}"),
        Method::Welch(l) => format!("Welch, segments of {l} samples"),
    };
    let mut s = format!("{source}: {n} samples at T = {} s; {m}\n", num(dt));
    for p in params {
        let e = &p.estimate;
        let r = e.radius(0.99);
        s.push_str(&format!("{}:\n", p.name));
        let rows: Vec<Vec<String>> = (0..e.w.len())
            .map(|k| {
                let z = e.response[k];
                vec![
                    num(e.w[k]),
                    num(z.norm()),
                    num(20.0 * z.norm().log10()),
                    num(z.arg().to_degrees()),
                    num(e.coherence[k]),
                    num(r[k]),
                ]
            })
            .collect();
        let unit = crate::render::hybrid_unit(p.name);
        s.push_str(&table(
            &[
                "w (rad/s)".to_string(),
                format!("|h| ({unit})"),
                "dB".to_string(),
                "phase (deg)".to_string(),
                "coherence (-)".to_string(),
                format!("99% radius ({unit})"),
            ],
            &rows,
        ));
    }
    s
}

/// The model `teleop identify greybox` fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelKind {
    /// Seed 000 eq. (1): m_n, b_n, k_n from x_nu -> x_n
    Novice,
    /// Seed 000 eqs. (3)-(6): m_o, b_o, k_o1, k_o2, k_a from f_h, x_o_star -> x_o (, f_o)
    Operator,
}

/// Arguments of `teleop identify greybox`.
#[derive(Debug, Args)]
pub struct GreyboxArgs {
    /// The log: CSV with a header row, uniformly sampled (`-` = stdin)
    #[arg(value_name = "LOG.csv")]
    pub log: String,
    /// Which model to fit
    #[arg(long, value_enum)]
    pub model: ModelKind,
    /// Column names, as `t=time,x_n=xn` (signals t, x_nu, x_n for the novice; t, f_h,
    /// x_o_star, x_o, f_o for the operator; defaults: the signal names)
    #[arg(long, value_name = "MAP")]
    pub columns: Option<String>,
    /// Initial values, as `b_n=0.3,k_n=2` (SI units; the others from seed 000 Table I)
    #[arg(long, value_name = "MAP")]
    pub init: Option<String>,
    /// Parameters held at their initial values, as `m_n` or `b_o,k_a`, or `none` (default:
    /// m_n for the novice, b_o for the operator without f_o, see the long help)
    #[arg(long, value_name = "LIST")]
    pub fix: Option<String>,
    /// Drop the stability constraint (the Table I operator is itself unstable)
    #[arg(long)]
    pub allow_unstable: bool,
    /// Inputs between samples: `zoh` held (as a digital system holds them), `foh` linear
    /// (samples of continuous motion: removes the half-period lag of the ZOH); for all inputs,
    /// or per input as `f_h=foh,x_o_star=zoh` (unnamed inputs zoh)
    #[arg(long, value_name = "HOLD", default_value = "zoh")]
    pub hold: String,
    /// Write measured against simulated outputs (`greybox_<output>.svg`) into DIR
    #[arg(long, value_name = "DIR")]
    pub plots: Option<String>,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
}

fn model_of(k: ModelKind) -> GreyBoxModel {
    match k {
        ModelKind::Novice => GreyBoxModel::Novice,
        ModelKind::Operator => GreyBoxModel::Operator,
    }
}

/// Parse `NAME=VALUE,...` into (name, value) pairs; `key` names the option in errors.
fn parse_pairs(text: &str, key: &str) -> Result<Vec<(String, String)>, InputError> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|item| {
            let (k, v) = item
                .split_once('=')
                .ok_or_else(|| InputError::new(key, format!("{item:?} is not NAME=VALUE")))?;
            Ok((k.trim().to_string(), v.trim().to_string()))
        })
        .collect()
}

fn parameter_index(model: GreyBoxModel, name: &str, key: &str) -> Result<usize, InputError> {
    model
        .parameters()
        .iter()
        .position(|p| *p == name)
        .ok_or_else(|| {
            InputError::new(
                key,
                format!(
                    "unknown {} parameter {name:?} ({})",
                    model.name(),
                    model.parameters().join(", ")
                ),
            )
        })
}

fn greybox_options(a: &GreyboxArgs, model: GreyBoxModel) -> Result<GreyBoxOptions, InputError> {
    let mut opts = GreyBoxOptions::new(model);
    if let Some(init) = &a.init {
        for (k, v) in parse_pairs(init, "--init")? {
            let j = parameter_index(model, &k, "--init")?;
            opts.initial[j] = v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| InputError::new("--init", format!("{k} = {v:?} is not a number")))?;
        }
    }
    if let Some(fix) = &a.fix {
        let mut f = vec![false; model.parameters().len()];
        if fix.trim() != "none" {
            for name in fix.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                f[parameter_index(model, name, "--fix")?] = true;
            }
        }
        opts.fixed = Some(f);
    }
    opts.stability = !a.allow_unstable;
    opts.holds = parse_holds(&a.hold, model)?;
    Ok(opts)
}

fn greybox_columns(a: &GreyboxArgs, model: GreyBoxModel) -> Result<GreyBoxColumns, InputError> {
    let mut cols = GreyBoxColumns::default();
    if let Some(map) = &a.columns {
        for (k, v) in parse_pairs(map, "--columns")? {
            let known = k == "t"
                || model.inputs().contains(&k.as_str())
                || model.outputs().contains(&k.as_str());
            if !known {
                return Err(InputError::new(
                    "--columns",
                    format!(
                        "unknown signal {k:?} for the {} model (t, {}, {})",
                        model.name(),
                        model.inputs().join(", "),
                        model.outputs().join(", ")
                    ),
                ));
            }
            cols.renames.push((k, v));
        }
    }
    Ok(cols)
}

/// `teleop identify greybox`.
pub fn greybox(a: &GreyboxArgs) -> Result<Output> {
    let model = model_of(a.model);
    let opts = greybox_options(a, model)?;
    let cols = greybox_columns(a, model)?;
    let (source, text) = read_source(&a.log)?;
    let log = CsvLog::parse(&text).map_err(|e| ident_error(&source, e))?;
    let data = data_from_log(&log, model, &cols).map_err(|e| ident_error(&source, e))?;
    let f = fit(model, &data, &opts).map_err(|e| ident_error(&source, e))?;
    let mut json = greybox_json(&f, &data);
    let mut text = greybox_text(&source, &f, &data);
    if let Some(dir) = &a.plots {
        let written = write_plots(Path::new(dir), greybox_plots(&source, &f, &data))?;
        text.push_str(&format!("\nplots: {}\n", written.join(", ")));
        json["plots"] = json!(written);
    }
    Ok(Output { json, text })
}

fn hold_of(text: &str) -> Option<Hold> {
    match text.trim() {
        "zoh" => Some(Hold::Zoh),
        "foh" => Some(Hold::Foh),
        _ => None,
    }
}

/// `zoh`, `foh`, or `SIGNAL=HOLD,...` (unnamed inputs zoh).
fn parse_holds(text: &str, model: GreyBoxModel) -> Result<Vec<Hold>, InputError> {
    if let Some(h) = hold_of(text) {
        return Ok(vec![h]);
    }
    let mut holds = vec![Hold::Zoh; model.inputs().len()];
    for (k, v) in parse_pairs(text, "--hold")? {
        let j = model.inputs().iter().position(|s| *s == k).ok_or_else(|| {
            InputError::new(
                "--hold",
                format!(
                    "{k:?} is not an input of the {} model ({})",
                    model.name(),
                    model.inputs().join(", ")
                ),
            )
        })?;
        holds[j] = hold_of(&v)
            .ok_or_else(|| InputError::new("--hold", format!("{k} = {v:?}: zoh or foh")))?;
    }
    Ok(holds)
}

fn hold_name(h: Hold) -> &'static str {
    match h {
        Hold::Zoh => "zoh",
        Hold::Foh => "foh",
    }
}

fn opt_num(v: Option<f64>) -> Value {
    v.filter(|x| x.is_finite())
        .map_or(Value::Null, |x| json!(x))
}

fn greybox_json(f: &GreyBoxFit, data: &GreyBoxData) -> Value {
    let model = f.model;
    let mut params = Map::new();
    for (j, name) in model.parameters().iter().enumerate() {
        let sens = f.sensitivity[j].map_or(Value::Null, |s| {
            json!({
                "mse_up": s.mse_up,
                "mse_down": s.mse_down,
                "rms_slope_mm_per_unit": s.rms_slope_mm_per_unit,
                "mse_increase_percent": s.mse_increase_percent,
            })
        });
        params.insert(
            name.to_string(),
            json!({
                "value": f.parameters[j],
                "std_error": opt_num(f.std_errors[j]),
                "initial": f.initial[j],
                "unit": model.units()[j],
                "fixed": f.fixed[j],
                "at_bound": f.at_bound[j],
                "sensitivity": sens,
            }),
        );
    }
    let mut outputs = Map::new();
    for (c, name) in model.outputs().iter().enumerate() {
        if f.outputs_fitted[c] {
            outputs.insert(
                name.to_string(),
                json!({"mse": f.mse[c], "rms": f.mse[c].sqrt(), "fit_percent": f.fit_percent[c]}),
            );
        }
    }
    let free: Vec<&str> = f
        .correlation_parameters
        .iter()
        .map(|&j| model.parameters()[j])
        .collect();
    json!({
        "model": model.name(),
        "hold": model
            .inputs()
            .iter()
            .zip(&f.holds)
            .map(|(s, h)| (s.to_string(), json!(hold_name(*h))))
            .collect::<Map<String, Value>>(),
        "dt": data.dt,
        "samples": data.inputs[0].len(),
        "parameters": Value::Object(params),
        "outputs": Value::Object(outputs),
        "rms_mm": f.rms_mm(),
        "correlation": {"parameters": free, "matrix": f.correlation},
        "normal_rcond": f.normal_rcond,
        "poles": f.poles.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
        "stable": f.poles.iter().all(|z| z.re < 0.0),
        "iterations": f.iterations,
        "termination": f.termination.describe(),
        "notes": f.notes,
    })
}

fn greybox_text(source: &str, f: &GreyBoxFit, data: &GreyBoxData) -> String {
    let model = f.model;
    let n = data.inputs[0].len();
    let mut s = format!(
        "{source}: {n} samples at T = {} s (inputs {}); {} model (seed 000 {})\n",
        num(data.dt),
        model
            .inputs()
            .iter()
            .zip(&f.holds)
            .map(|(s, h)| format!("{s} {}", hold_name(*h)))
            .collect::<Vec<_>>()
            .join(", "),
        model.name(),
        match model {
            GreyBoxModel::Novice => "eq. (1)",
            GreyBoxModel::Operator => "eqs. (3)-(6)",
        }
    );
    let rows: Vec<Vec<String>> = (0..model.parameters().len())
        .map(|j| {
            let status = if f.fixed[j] {
                "fixed"
            } else if f.at_bound[j] {
                "on bound"
            } else {
                ""
            };
            let sens = f.sensitivity[j];
            vec![
                model.parameters()[j].to_string(),
                num(f.parameters[j]),
                f.std_errors[j].map_or("-".into(), num),
                model.units()[j].to_string(),
                num(f.initial[j]),
                sens.map_or("-".into(), |x| num(x.rms_slope_mm_per_unit)),
                sens.map_or("-".into(), |x| num(x.mse_increase_percent)),
                status.to_string(),
            ]
        })
        .collect();
    s.push_str(&table(
        &[
            "parameter",
            "estimate",
            "std error",
            "unit",
            "initial",
            "RMS slope (mm/unit)",
            "MSE +% per 1%",
            "",
        ]
        .map(String::from),
        &rows,
    ));
    for (c, name) in model.outputs().iter().enumerate() {
        if f.outputs_fitted[c] {
            s.push_str(&format!(
                "{name}: MSE {} (RMS {}), fit {}%\n",
                num(f.mse[c]),
                num(f.mse[c].sqrt()),
                num(f.fit_percent[c])
            ));
        }
    }
    s.push_str(&format!(
        "RMS simulation error of {}: {} mm\n",
        model.outputs()[0],
        num(f.rms_mm())
    ));
    if !f.correlation.is_empty() {
        let free: Vec<String> = f
            .correlation_parameters
            .iter()
            .map(|&j| model.parameters()[j].to_string())
            .collect();
        s.push_str("correlation:\n");
        let rows: Vec<Vec<String>> = f
            .correlation
            .iter()
            .zip(&free)
            .map(|(row, name)| {
                std::iter::once(name.clone())
                    .chain(row.iter().map(|v| format!("{v:.4}")))
                    .collect()
            })
            .collect();
        let mut head = vec![String::new()];
        head.extend(free.iter().cloned());
        s.push_str(&table(&head, &rows));
    }
    s.push_str(&format!(
        "poles: {}\n{} iterations: {}\n",
        crate::render::complex_list(&f.poles),
        f.iterations,
        f.termination.describe()
    ));
    for note in &f.notes {
        s.push_str(&format!("note: {note}\n"));
    }
    s
}

fn greybox_plots(source: &str, f: &GreyBoxFit, data: &GreyBoxData) -> Vec<(String, Plot)> {
    let model = f.model;
    let t: Vec<f64> = (0..data.inputs[0].len())
        .map(|k| k as f64 * data.dt)
        .collect();
    let series = |name: String, y: &[f64], style: Style| Series {
        name,
        points: decimate(
            &t.iter().copied().zip(y.iter().copied()).collect::<Vec<_>>(),
            2000,
        ),
        style,
    };
    model
        .outputs()
        .iter()
        .enumerate()
        .filter_map(|(c, name)| {
            let y = data.outputs[c].as_ref()?;
            Some((
                format!("greybox_{name}.svg"),
                Plot {
                    title: format!(
                        "{source}: {name} measured and simulated ({} model)",
                        model.name()
                    ),
                    x_label: "t (s)".into(),
                    y_label: format!("{name} ({})", if name.starts_with('f') { "N" } else { "m" }),
                    log_x: false,
                    log_y: false,
                    series: vec![
                        series(format!("{name} measured"), y, Style::Line),
                        series(format!("{name} simulated"), &f.simulated[c], Style::Dashed),
                        series(
                            "error".into(),
                            &y.iter()
                                .zip(&f.simulated[c])
                                .map(|(a, b)| a - b)
                                .collect::<Vec<_>>(),
                            Style::Line,
                        ),
                    ],
                },
            ))
        })
        .collect()
}
