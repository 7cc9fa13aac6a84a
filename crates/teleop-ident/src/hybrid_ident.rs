//! Hybrid parameters of a teleoperator from logs (seed 002 §6.3, eq. (20)).
//!
//! With the hybrid form `[F_h; −sX_s] = H [sX_m; F_e]` (seed 002 eqs. (1), (20)):
//! - a *free-motion* log (`F_e = 0`; the operator moves the master) gives
//!   `h11 = F_h/(sX_m)` and `h21 = −X_s/X_m`;
//! - a *locked-master* log (`sX_m = 0`; forces applied to the slave) gives
//!   `h12 = F_h/F_e` and `h22 = −sX_s/F_e`.
//!
//! Each ratio is a frequency-response estimate ([`crate::spectral`]) from the excitation
//! (`X_m`, or `F_e`) to the response; the factor `s` is applied as `jω` to the estimate and to
//! its confidence radius (`h11 = Ĝ_{x_m→f_h}/(jω)`, `h22 = −jω Ĝ_{f_e→x_s}`), which avoids
//! differentiating noisy positions.

// index loops over parallel arrays read like the formulas
#![allow(clippy::needless_range_loop)]

use crate::csvlog::CsvLog;
use crate::error::{IdentError, Result};
use crate::spectral::{blackman_tukey, welch, Estimate};
use num_complex::Complex64;

/// Which experiment a log records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HybridTest {
    /// The slave moves freely (`F_e = 0`): h11 and h21.
    FreeMotion,
    /// The master is locked (`X_m = 0`): h12 and h22.
    LockedMaster,
}

/// The spectral method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Blackman–Tukey with a Hann lag window of this many lags (MATLAB `spa`'s `M`).
    BlackmanTukey(usize),
    /// Welch averaging of Hann-windowed segments of this many samples, 50% overlap.
    Welch(usize),
}

/// The column names of the signals in a log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Columns {
    /// Time, s.
    pub time: String,
    /// Operator force `F_h`, N.
    pub f_h: String,
    /// Master position `X_m`, m (or rad).
    pub x_m: String,
    /// Slave position `X_s`, m (or rad).
    pub x_s: String,
    /// Environment force `F_e`, N.
    pub f_e: String,
}

impl Default for Columns {
    fn default() -> Self {
        Columns {
            time: "t".into(),
            f_h: "f_h".into(),
            x_m: "x_m".into(),
            x_s: "x_s".into(),
            f_e: "f_e".into(),
        }
    }
}

/// One estimated hybrid parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridParameter {
    /// `"h11"`, `"h21"`, `"h12"` or `"h22"`.
    pub name: &'static str,
    /// The estimate, its coherence and standard deviation (of the ratio the parameter is made
    /// of, scaled by `1/(jω)` or `jω` where the parameter has the factor `s`).
    pub estimate: Estimate,
}

/// The sampling period of a time column (the mean step): every step must equal the first
/// within 1e-6 of it.
pub fn sampling_period(log: &CsvLog, time: &str) -> Result<f64> {
    let t = log.column(time)?;
    if t.len() < 2 {
        return Err(IdentError::Degenerate(format!(
            "the log has {} sample(s): a spectrum needs many",
            t.len()
        )));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if dt <= 0.0 || t[1] <= t[0] {
        return Err(IdentError::Invalid(format!(
            "column `{time}` does not increase"
        )));
    }
    let first = t[1] - t[0];
    for i in 1..t.len() {
        let step = t[i] - t[i - 1];
        if (step - first).abs() > 1e-6 * first.abs() {
            return Err(IdentError::Csv {
                line: log.line_of(i),
                column: Some(time.to_string()),
                message: format!(
                    "non-uniform sampling: step {step} s, the first is {first} s (resample the \
                     log first)"
                ),
            });
        }
    }
    Ok(dt)
}

/// Estimate the hybrid parameters a log determines, at the frequencies `w` (rad/s, > 0).
///
/// Errors: missing columns, non-uniform or non-increasing time, a log too short for the method's
/// resolution, a frequency outside `(0, π/T]`, no excitation at a frequency.
pub fn hybrid_from_log(
    log: &CsvLog,
    test: HybridTest,
    cols: &Columns,
    method: Method,
    w: &[f64],
) -> Result<Vec<HybridParameter>> {
    let dt = sampling_period(log, &cols.time)?;
    if let Some(x) = w.iter().find(|&&x| x <= 0.0) {
        return Err(IdentError::Invalid(format!(
            "frequency {x} rad/s: hybrid parameters need frequencies > 0"
        )));
    }
    // the estimate of `name` from `u` to `y`, times a frequency-dependent factor `f`; an error
    // (or a scaled value beyond the f64 range) names the parameter
    let param = |name: &'static str,
                 u: &str,
                 y: &str,
                 f: &dyn Fn(f64) -> Complex64|
     -> Result<HybridParameter> {
        let (u, y) = (log.column(u)?, log.column(y)?);
        let named = |e: IdentError| match e {
            IdentError::Degenerate(m) => IdentError::Degenerate(format!("{name}: {m}")),
            IdentError::Invalid(m) => IdentError::Invalid(format!("{name}: {m}")),
            other => other,
        };
        let mut e = match method {
            Method::BlackmanTukey(m) => blackman_tukey(u, y, dt, m, w),
            Method::Welch(l) => welch(u, y, dt, l, w),
        }
        .map_err(named)?;
        for k in 0..e.w.len() {
            let c = f(e.w[k]);
            e.response[k] *= c;
            e.std[k] *= c.norm();
            let z = e.response[k];
            if !(z.re.is_finite() && z.im.is_finite() && e.std[k].is_finite()) {
                return Err(named(IdentError::Degenerate(format!(
                    "the estimate at {} rad/s is beyond the f64 range",
                    teleop_lti::error::compact(e.w[k])
                ))));
            }
        }
        Ok(HybridParameter { name, estimate: e })
    };
    let one = |_: f64| Complex64::new(1.0, 0.0);
    let neg = |_: f64| Complex64::new(-1.0, 0.0);
    Ok(match test {
        HybridTest::FreeMotion => vec![
            param("h11", &cols.x_m, &cols.f_h, &|w| {
                Complex64::new(0.0, -1.0 / w)
            })?,
            param("h21", &cols.x_m, &cols.x_s, &neg)?,
        ],
        HybridTest::LockedMaster => vec![
            param("h12", &cols.f_e, &cols.f_h, &one)?,
            param("h22", &cols.f_e, &cols.x_s, &|w| Complex64::new(0.0, -w))?,
        ],
    })
}
