//! `teleop lti …`: poles, zeros, frequency response, norms and discretisation of a system file.
//!
//! Each command turns its arguments into calls of `teleop-lti` and lays the result out as JSON
//! (the contract of docs/lti.md) or as text for a person. No numerics here.
//!
//! Input delays (`"delay"` in the file, SISO only): an input delay e^{-sτ} adds no poles and no
//! finite zeros, and changes neither the H∞ norm (|e^{-jωτ}| = 1) nor the H2 norm (a time shift
//! keeps the energy of the impulse response), so `poles`, `zeros` and `norm` report the exact
//! values of the delayed system from its delay-free part; `freqresp` evaluates the exact
//! response through `DelaySs`. `c2d` samples a delay of a whole number of periods exactly
//! (`z^-k`, k extra states) and asks for `--pade N` otherwise. With `--pade N` every command
//! works on the order-N Padé approximation instead.

use crate::cli::{C2dArgs, FreqArgs, Method, NormArgs, SysArgs};
use crate::error::InputError;
use crate::grid::parse_grid;
use crate::render::{cjson, clean_json, complex_list, count, matrix, num, table};
use crate::sysfile::{self, Model, System, SystemFile};
use crate::Output;
use anyhow::Result;
use serde_json::{json, Map, Value};
use teleop_lti::delay::DelaySs;
use teleop_lti::discretize::Discretization;
use teleop_lti::hinf::HinfNorm;
use teleop_lti::linalg::sort_complex;
use teleop_lti::{Complex64, LtiError, Mat, Poly, Ss, Tf, TimeDomain};

/// The model a command works on: the system as given, or its Padé approximation.
pub(crate) struct Work {
    pub(crate) system: System,
    /// The Padé approximation, when `--pade N` was given and the file has a delay.
    pade: Option<(usize, Ss)>,
}

impl Work {
    /// Load a system file; with `pade = Some(N)` and a delay in the file, also build the
    /// order-N Padé approximation.
    pub(crate) fn load(path: &str, pade: Option<u8>) -> Result<Work> {
        let system = sysfile::load(path)?;
        let pade = match (pade, system.delay) {
            (Some(order), Some(tau)) => {
                let order = usize::from(order);
                let approx = DelaySs::with_input_delay(system.to_ss()?, tau)?.pade(order)?;
                Some((order, approx))
            }
            _ => None,
        };
        Ok(Work { system, pade })
    }

    /// The delay that is handled exactly (none once approximated).
    pub(crate) fn exact_delay(&self) -> Option<f64> {
        if self.pade.is_some() {
            None
        } else {
            self.system.delay.filter(|&t| t > 0.0)
        }
    }

    /// The rational model: the Padé approximation if there is one, else the delay-free part.
    fn model(&self) -> Model {
        match &self.pade {
            Some((_, ss)) => Model::Ss(ss.clone()),
            None => self.system.model.clone(),
        }
    }

    /// The rational model in state space.
    pub(crate) fn ss(&self) -> teleop_lti::Result<Ss> {
        match &self.pade {
            Some((_, ss)) => Ok(ss.clone()),
            None => self.system.to_ss(),
        }
    }

    fn domain(&self) -> TimeDomain {
        self.system.domain()
    }

    /// First line of the text output: the file, its size and domain, and how a delay is treated.
    pub(crate) fn header(&self) -> String {
        let s = &self.system;
        let kind = match &s.model {
            Model::Ss(ss) => format!(
                "state space, {}, {}, {}",
                count(ss.nstates(), "state"),
                count(ss.ninputs(), "input"),
                count(ss.noutputs(), "output")
            ),
            Model::Tf { tf, .. } => format!(
                "transfer function of degree {}/{}",
                tf.num().degree(),
                tf.den().degree()
            ),
        };
        let mut h = format!("{}: {kind}, {}", s.source, s.domain());
        if let Some(tau) = s.delay {
            match &self.pade {
                Some((order, _)) => h.push_str(&format!(
                    ", input delay {} s (Padé order {order})",
                    num(tau)
                )),
                None => h.push_str(&format!(", input delay {} s", num(tau))),
            }
        }
        h.push('\n');
        h
    }
}

fn delay_note(work: &Work, what: &str) -> String {
    match work.exact_delay() {
        Some(tau) => format!(
            "(the input delay of {} s {what}; use --pade N for a rational approximation)\n",
            num(tau)
        ),
        None => String::new(),
    }
}

pub(crate) fn sorted(mut v: Vec<Complex64>) -> Vec<Complex64> {
    sort_complex(&mut v);
    v
}

fn complex_json(v: &[Complex64]) -> Value {
    Value::from(v.iter().map(|&z| cjson(z).to_vec()).collect::<Vec<_>>())
}

/// `teleop lti poles`.
pub fn poles(args: &SysArgs) -> Result<Output> {
    let work = Work::load(&args.sys, args.pade)?;
    let p = sorted(match work.model() {
        Model::Ss(ss) => ss.poles()?,
        Model::Tf { tf, .. } => tf.poles()?,
    });
    let domain = work.domain();
    let stable = p.iter().all(|&z| domain.is_stable_pole(z));
    let mut text = work.header();
    text.push_str(&format!("{}:\n", count(p.len(), "pole")));
    text.push_str(&complex_list(&p));
    text.push_str(&format!(
        "asymptotically stable: {}\n",
        if stable { "yes" } else { "no" }
    ));
    text.push_str(&delay_note(&work, "adds no poles"));
    Ok(out(json!({ "poles": complex_json(&p) }), text))
}

/// `teleop lti zeros`.
pub fn zeros(args: &SysArgs) -> Result<Output> {
    let work = Work::load(&args.sys, args.pade)?;
    let z = sorted(match work.model() {
        Model::Ss(ss) => ss.zeros()?,
        Model::Tf { tf, .. } => tf.zeros()?,
    });
    let mut text = work.header();
    text.push_str(&format!("{}:\n", count(z.len(), "transmission zero")));
    text.push_str(&complex_list(&z));
    text.push_str(&delay_note(&work, "adds no finite zeros"));
    Ok(out(json!({ "zeros": complex_json(&z) }), text))
}

/// The response of a work model at `w`: exact through the delay when there is one.
fn response(work: &Work, w: &[f64]) -> Result<Vec<Mat<Complex64>>> {
    if let Some(tau) = work.exact_delay() {
        return Ok(DelaySs::with_input_delay(work.system.to_ss()?, tau)?.freqresp(w)?);
    }
    Ok(match work.model() {
        Model::Ss(ss) => ss.freqresp(w)?,
        Model::Tf { tf, .. } => tf
            .freqresp(w)?
            .into_iter()
            .map(|g| Mat::from_fn(1, 1, |_, _| g))
            .collect(),
    })
}

/// `R[k][i][j] = [re, im]`.
pub fn response_json(r: &[Mat<Complex64>]) -> Value {
    Value::from(
        r.iter()
            .map(|h| {
                (0..h.nrows())
                    .map(|i| (0..h.ncols()).map(|j| cjson(h[(i, j)]).to_vec()).collect())
                    .collect::<Vec<Vec<Vec<f64>>>>()
            })
            .collect::<Vec<_>>(),
    )
}

/// A text table of a frequency response: one row per frequency with magnitude, dB and phase;
/// one table per output/input pair for a MIMO system.
pub fn response_table(
    w: &[f64],
    r: &[Mat<Complex64>],
    inputs: &[String],
    outputs: &[String],
) -> String {
    let headers = ["w [rad/s]", "|G|", "dB", "phase [deg]"].map(String::from);
    let one = |i: usize, j: usize| {
        let rows: Vec<Vec<String>> = w
            .iter()
            .zip(r)
            .map(|(&wk, h)| {
                let g = h[(i, j)];
                vec![
                    num(wk),
                    short(g.norm()),
                    if g.norm() == 0.0 {
                        // a zero gain: 20 log10 0, exactly
                        "−∞".to_string()
                    } else {
                        format!("{:.2}", 20.0 * g.norm().log10())
                    },
                    format!("{:.2}", g.arg().to_degrees()),
                ]
            })
            .collect();
        table(&headers, &rows)
    };
    if outputs.len() * inputs.len() == 1 {
        return one(0, 0);
    }
    // one table per output/input pair
    let mut out = String::new();
    for (i, output) in outputs.iter().enumerate() {
        for (j, input) in inputs.iter().enumerate() {
            out.push_str(&format!("{output}/{input}:\n{}", one(i, j)));
        }
    }
    out
}

/// Six significant digits, for tables.
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return num(x);
    }
    let e = x.abs().log10().floor() as i32;
    if (-3..6).contains(&e) {
        format!("{:.*}", (5 - e).max(0) as usize, x)
    } else {
        format!("{x:.5e}")
    }
}

/// `teleop lti freqresp`.
pub fn freqresp(args: &FreqArgs) -> Result<Output> {
    let w = parse_grid(&args.w, "--w")?;
    let work = Work::load(&args.common.sys, args.common.pade)?;
    let r = response(&work, &w)?;
    let mut text = work.header();
    if let Some(tau) = work.exact_delay() {
        text.push_str(&format!(
            "exact response including the input delay e^(-s·{} s)\n",
            num(tau)
        ));
    }
    text.push_str(&response_table(
        &w,
        &r,
        &work.system.input_names(),
        &work.system.output_names(),
    ));
    Ok(out(json!({ "w": w, "response": response_json(&r) }), text))
}

/// The H∞ norm of an asymptotically stable system; `None` for any other (its H∞ norm is not
/// defined: the contract's `{"hinf": null, "stable": false}`).
pub(crate) fn hinf_if_stable(ss: &Ss) -> Result<Option<HinfNorm>> {
    if !ss.is_stable()? {
        return Ok(None);
    }
    match ss.hinf_norm() {
        // a pole on the stability boundary (within the norm's tolerance): not stable either
        Ok(n) if n.value.is_nan() => Err(anyhow::anyhow!(
            "the H-infinity norm came out NaN (the data overflow double precision)"
        )),
        Ok(n) if n.value.is_infinite() => Ok(None),
        Ok(n) => Ok(Some(n)),
        Err(LtiError::Unstable { .. }) => Ok(None),
        Err(e) => Err(e.into()),
    }
}

/// `teleop lti norm`.
pub fn norm(args: &NormArgs) -> Result<Output> {
    let work = Work::load(&args.common.sys, args.common.pade)?;
    let ss = work.ss()?;
    let (want_hinf, want_h2, strict_h2) = match (args.hinf, args.h2) {
        (false, false) => (true, true, false),
        (hinf, h2) => (hinf, h2, true),
    };
    let mut obj = Map::new();
    let mut text = work.header();
    if want_hinf {
        match hinf_if_stable(&ss)? {
            Some(n) => {
                obj.insert("hinf".into(), json!(n.value));
                let peak = n.peak_frequency;
                obj.insert(
                    "peak_frequency".into(),
                    if peak.is_finite() {
                        json!(peak)
                    } else {
                        Value::Null
                    },
                );
                obj.insert("stable".into(), json!(true));
                let at = if peak.is_finite() {
                    format!("at {} rad/s", num(peak))
                } else {
                    "approached as w -> infinity".to_string()
                };
                text.push_str(&format!("H-infinity norm: {} ({at})\n", num(n.value)));
            }
            None => {
                obj.insert("hinf".into(), Value::Null);
                obj.insert("stable".into(), json!(false));
                text.push_str(
                    "H-infinity norm: undefined, the system is not asymptotically stable\n",
                );
            }
        }
    }
    if want_h2 {
        match ss.h2_norm() {
            Ok(v) => {
                obj.insert("h2".into(), json!(v));
                text.push_str(&format!("H2 norm: {}\n", num(v)));
            }
            Err(e @ (LtiError::Infinite { .. } | LtiError::Unstable { .. })) if !strict_h2 => {
                obj.insert("h2".into(), Value::Null);
                obj.insert("h2_note".into(), json!(e.to_string()));
                text.push_str(&format!("H2 norm: none ({e})\n"));
            }
            Err(e) => return Err(e.into()),
        }
    }
    text.push_str(&delay_note(&work, "changes neither norm"));
    Ok(out(Value::Object(obj), text))
}

/// The longest input delay, in samples, that `c2d` realises exactly (one state per sample;
/// [`teleop_lti::limits::MAX_DELAY_SAMPLES`]).
pub const MAX_DELAY_SAMPLES: usize = teleop_lti::limits::MAX_DELAY_SAMPLES;

/// `teleop lti c2d`.
pub fn c2d(args: &C2dArgs) -> Result<Output> {
    if !(args.dt.is_finite() && args.dt > 0.0) {
        return Err(InputError::new(
            "--dt",
            format!(
                "the sampling period must be positive and finite, got {}",
                args.dt
            ),
        )
        .into());
    }
    let method = match (args.method, args.prewarp) {
        (Method::Zoh, None) => Discretization::Zoh,
        (Method::Backward, None) => Discretization::Backward,
        (Method::Tustin, prewarp) => {
            if let Some(w) = prewarp {
                if !(w.is_finite() && w > 0.0 && w * args.dt < std::f64::consts::PI) {
                    return Err(InputError::new(
                        "--prewarp",
                        format!(
                            "the prewarp frequency must be positive and below the Nyquist \
                             frequency pi/dt = {} rad/s, got {w}",
                            num(std::f64::consts::PI / args.dt)
                        ),
                    )
                    .into());
                }
            }
            Discretization::Tustin { prewarp }
        }
        (_, Some(_)) => {
            return Err(InputError::new("--prewarp", "applies to --method tustin only").into())
        }
    };
    let work = Work::load(&args.common.sys, args.common.pade)?;
    let source = &work.system.source;
    if !work.domain().is_continuous() {
        return Err(InputError::new(
            source.as_str(),
            format!(
                "c2d needs a continuous-time system, this one is {}",
                work.domain()
            ),
        )
        .into());
    }
    let mut note = String::new();
    // A sampled transfer function is kept as `num`/`den` only if its coefficients represent
    // the result (the sampled balanced realisation, exact up to round-off).
    let mut as_tf = |sampled: &Ss, g: Tf| -> Result<Option<Tf>> {
        let err = sampled.tf_error_estimate(&g)?;
        if err <= TF_OUTPUT_TOL {
            return Ok(Some(g));
        }
        let how_wrong = if err.is_finite() {
            format!("wrong by about {} relative", short(err))
        } else {
            "wrong beyond any bound (its error estimate overflows)".to_string()
        };
        note = format!(
            "(written as a state space: as a transfer function in z the result would be \
             {how_wrong}, more than {}; the sampled poles are too close together for f64 \
             coefficients)\n",
            num(TF_OUTPUT_TOL)
        );
        Ok(None)
    };
    let file = match (work.model(), work.exact_delay()) {
        (Model::Ss(ss), None) => SystemFile::from_ss(&ss.c2d(args.dt, method)?),
        (Model::Tf { tf, input, output }, None) => {
            let sampled = work.system.to_ss()?.c2d(args.dt, method)?;
            match as_tf(&sampled, tf.c2d(args.dt, method)?)? {
                Some(g) => tf_file(&g, input, output),
                None => SystemFile::from_ss(&sampled),
            }
        }
        // A delay of k whole samples becomes z^-k (k shift-register states): exact for ZOH,
        // where the hold commutes with the delay, and the usual mapping for the others.
        (model, Some(tau)) => {
            // more samples than c2d realises: refused before any count is converted
            let samples = tau / args.dt;
            if samples > (MAX_DELAY_SAMPLES as f64) + 0.5 {
                return Err(InputError::new(
                    source.as_str(),
                    format!(
                        "the delay is {} samples at dt = {} s, more than the {MAX_DELAY_SAMPLES} \
                         states c2d will add for it",
                        num(samples.round()),
                        num(args.dt)
                    ),
                )
                .into());
            }
            let sampled = work.system.to_ss()?.c2d(args.dt, method)?;
            let delayed = match DelaySs::with_input_delay(sampled.clone(), tau) {
                Ok(d) => d,
                Err(LtiError::InvalidArgument { name, reason }) if name == "delay" => {
                    return Err(InputError::new(
                        source.as_str(),
                        format!("{reason}; c2d of this delay needs --pade N"),
                    )
                    .into())
                }
                Err(e) => return Err(e.into()),
            };
            let k = delayed
                .delay_samples()
                .and_then(|v| v.first().copied())
                .unwrap_or(0);
            let tf_form = match model {
                Model::Ss(_) => None,
                Model::Tf { tf, input, output } => {
                    as_tf(&sampled, tf.c2d(args.dt, method)?)?.map(|g| (g, input, output))
                }
            };
            match tf_form {
                None => SystemFile::from_ss(&delayed.to_ss_exact()?),
                Some((g, input, output)) => {
                    // G(z) z^-k: multiply the denominator by z^k (exact coefficients)
                    let mut shift = vec![0.0; k + 1];
                    shift[0] = 1.0;
                    let den = g.den().mul(&Poly::new(shift)?);
                    tf_file(&Tf::new(g.num().clone(), den, g.domain())?, input, output)
                }
            }
        }
    };
    let mut text = work.header();
    text.push_str(&format!(
        "sampled with {} at dt = {} s:\n",
        args.method.name(),
        num(args.dt)
    ));
    text.push_str(&file_text(&file));
    text.push_str(&note);
    Ok(out(serde_json::to_value(&file)?, text))
}

/// Largest estimated relative response error ([`Ss::tf_error_estimate`]) at which `c2d`
/// writes a sampled transfer function as `num`/`den`; beyond it the sampled balanced state
/// space is written instead.
pub const TF_OUTPUT_TOL: f64 = 1e-8;

/// An [`Output`] with negative zeros in the JSON made positive.
fn out(json: Value, text: String) -> Output {
    Output {
        json: clean_json(json),
        text,
    }
}

/// The file of a transfer function, with its names unless they are the defaults.
fn tf_file(tf: &Tf, input: String, output: String) -> SystemFile {
    let mut f = SystemFile::from_tf(tf);
    if input != "u0" || output != "y0" {
        f.inputs = Some(vec![input]);
        f.outputs = Some(vec![output]);
    }
    f
}

/// A system file laid out for a person.
fn file_text(f: &SystemFile) -> String {
    let mut s = String::new();
    let vec = |v: &[f64]| v.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", ");
    if let (Some(n), Some(d)) = (&f.num, &f.den) {
        s.push_str(&format!("num: [{}]\nden: [{}]\n", vec(n), vec(d)));
    }
    for (name, m) in [("A", &f.a), ("B", &f.b), ("C", &f.c), ("D", &f.d)] {
        if let Some(m) = m {
            s.push_str(&format!("{name} =\n{}", matrix(m)));
        }
    }
    if let Some(dt) = f.dt {
        s.push_str(&format!("dt = {} s\n", num(dt)));
    }
    s
}
