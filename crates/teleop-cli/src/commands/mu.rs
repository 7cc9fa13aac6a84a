//! `teleop mu MATRIX --blocks SPEC`: bounds on the structured singular value of a complex
//! matrix. The numerics are `teleop_robust::mu`; here the matrix file is read,
//! checked and the result laid out.
//!
//! Matrix file (JSON): `{"m": [[[re, im], ..], ..]}`, rows of equal length, each entry a complex
//! number as `[re, im]` like every other complex number teleop reads or writes (a plain number is
//! a real entry). The older form `{"re": [[..], ..], "im": [[..], ..]}` (`"im"` may be omitted) is
//! still read. For the structure SPEC the matrix must be (Σ q_i) × (Σ p_i), Δ_i being p_i × q_i
//! (square for scalar blocks).

use crate::error::InputError;
use crate::render::{cjson, num, table};
use crate::sysfile::read_source;
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::{json, Value};
use teleop_lti::{Complex64, Mat};
use teleop_robust::{mu as mu_bounds, BlockStructure, MuOptions};

/// Arguments of `teleop mu`.
#[derive(Debug, Args)]
pub struct MuArgs {
    /// Matrix file: JSON {"m": [[[re, im], ..], ..]} (or {"re": [[..]], "im": [[..]]}; `-` for
    /// stdin)
    #[arg(value_name = "MATRIX")]
    pub matrix: String,
    /// Block structure, comma-separated: rN real scalar repeated N times, cN complex scalar
    /// repeated N times, cPxQ full complex P x Q block, e.g. `r1,r1,c1,c2x2`
    #[arg(long, value_name = "SPEC")]
    pub blocks: String,
    /// Relative tolerance of the upper-bound optimisation
    #[arg(long, value_name = "TOL", default_value_t = 1e-6)]
    pub tol: f64,
    /// Stop the upper bound at Osborne balancing (no D,G optimisation)
    #[arg(long)]
    pub osborne_only: bool,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
}

fn matrix_rows(v: &Value, key: &str, src: &str) -> Result<Vec<Vec<f64>>, InputError> {
    let bad = |msg: String| InputError::new(src, format!("key \"{key}\": {msg}"));
    let rows = v
        .as_array()
        .ok_or_else(|| bad("expected an array of rows".into()))?;
    if rows.is_empty() {
        return Err(bad("the matrix has no rows".into()));
    }
    let mut out = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| bad(format!("row {} is not an array", i + 1)))?;
        let mut r = Vec::with_capacity(row.len());
        for (j, x) in row.iter().enumerate() {
            let x = x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                bad(format!(
                    "entry ({}, {}) is not a finite number",
                    i + 1,
                    j + 1
                ))
            })?;
            r.push(x);
        }
        if r.len() != rows[0].as_array().map_or(0, |a| a.len()) {
            return Err(bad(format!(
                "row {} has {} entries, row 1 has {}",
                i + 1,
                r.len(),
                out.first().map_or(0, |f: &Vec<f64>| f.len())
            )));
        }
        if r.is_empty() {
            return Err(bad("the matrix has no columns".into()));
        }
        out.push(r);
    }
    Ok(out)
}

/// The entries of `{"m": [[[re, im], ..], ..]}` as the real and imaginary parts.
/// Real and imaginary parts of a matrix, row by row.
type Parts = (Vec<Vec<f64>>, Vec<Vec<f64>>);

fn complex_rows(v: &Value, src: &str) -> Result<Parts, InputError> {
    let bad = |msg: String| InputError::new(src, format!("key \"m\": {msg}"));
    let rows = v
        .as_array()
        .ok_or_else(|| bad("expected an array of rows of [re, im] entries".into()))?;
    let (mut re, mut im) = (Vec::new(), Vec::new());
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| bad(format!("row {} is not an array", i + 1)))?;
        let (mut r, mut m) = (Vec::new(), Vec::new());
        for (j, x) in row.iter().enumerate() {
            let pair = match x {
                Value::Number(n) => n.as_f64().map(|a| (a, 0.0)),
                Value::Array(p) if p.len() == 2 => p[0].as_f64().zip(p[1].as_f64()),
                _ => None,
            };
            let (a, b) = pair
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .ok_or_else(|| {
                    bad(format!(
                    "entry ({}, {}) is not [re, im] with two finite numbers (or one real number)",
                    i + 1,
                    j + 1
                ))
                })?;
            r.push(a);
            m.push(b);
        }
        re.push(r);
        im.push(m);
    }
    // the shape checks of the older form, on the real parts
    let re = matrix_rows(&json!(re), "m", src)?;
    Ok((re, im))
}

/// Read a matrix file `{"m": [[[re, im], ..], ..]}`, or the older `{"re": .., "im": ..}`.
pub fn load_matrix(path: &str) -> Result<Mat<Complex64>, InputError> {
    let (src, text) = read_source(path)?;
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| InputError::new(&src, format!("not valid JSON: {e}")))?;
    let obj = v
        .as_object()
        .ok_or_else(|| InputError::new(&src, "expected an object {\"m\": [[[re, im], ..], ..]}"))?;
    for k in obj.keys() {
        if k != "re" && k != "im" && k != "m" {
            return Err(InputError::new(
                &src,
                format!(
                    "unknown key {:?} (expected m, or re and im)",
                    teleop_lti::message::key(k)
                ),
            ));
        }
    }
    if let Some(m) = obj.get("m") {
        if obj.len() > 1 {
            return Err(InputError::new(
                &src,
                "give the matrix once: either \"m\" ([re, im] entries) or \"re\" and \"im\"",
            ));
        }
        let (re, im) = complex_rows(m, &src)?;
        return Ok(Mat::from_fn(re.len(), re[0].len(), |i, j| {
            Complex64::new(re[i][j], im[i][j])
        }));
    }
    let re = matrix_rows(
        obj.get("re")
            .ok_or_else(|| InputError::new(&src, "missing key \"re\""))?,
        "re",
        &src,
    )?;
    let im = match obj.get("im") {
        Some(v) => matrix_rows(v, "im", &src)?,
        None => vec![vec![0.0; re[0].len()]; re.len()],
    };
    if im.len() != re.len() || im[0].len() != re[0].len() {
        return Err(InputError::new(
            &src,
            format!(
                "key \"im\": {}x{} but \"re\" is {}x{}",
                im.len(),
                im[0].len(),
                re.len(),
                re[0].len()
            ),
        ));
    }
    Ok(Mat::from_fn(re.len(), re[0].len(), |i, j| {
        Complex64::new(re[i][j], im[i][j])
    }))
}

/// `teleop mu`.
pub fn mu(a: &MuArgs) -> Result<Output> {
    let structure =
        BlockStructure::parse(&a.blocks).map_err(|e| InputError::new("--blocks", e.to_string()))?;
    if a.tol.is_nan() || a.tol <= 0.0 || a.tol >= 1.0 {
        return Err(InputError::new(
            "--tol",
            format!(
                "must be in (0, 1), got {}",
                teleop_lti::error::compact(a.tol)
            ),
        )
        .into());
    }
    let m = load_matrix(&a.matrix)?;
    let src = if a.matrix == "-" {
        crate::sysfile::STDIN_NAME
    } else {
        &a.matrix
    };
    structure
        .check_matrix(m.nrows(), m.ncols())
        .map_err(|e| InputError::new(src, e.to_string()))?;
    let mut opts = MuOptions::default();
    opts.tol = a.tol;
    opts.optimise_upper = !a.osborne_only;
    let r = mu_bounds(m.as_ref(), &structure, &opts)?;
    let delta_json = match &r.lower_bound.delta {
        // rows of [re, im] pairs, the form `teleop mu` reads
        Some(d) => json!((0..d.nrows())
            .map(|i| (0..d.ncols()).map(|j| cjson(d[(i, j)])).collect::<Vec<_>>())
            .collect::<Vec<_>>()),
        None => Value::Null,
    };
    let json = json!({
        "upper": r.upper,
        "lower": r.lower,
        "gap": r.gap(),
        "relative_gap": r.relative_gap(),
        "delta": delta_json,
        "residual": if r.lower_bound.delta.is_some() { json!(r.lower_bound.residual) } else { Value::Null },
        "osborne": r.upper_bound.osborne,
        "lmi_max_eig": r.upper_bound.lmi_max_eig,
        "blocks": structure.to_string(),
    });
    let mut text = format!(
        "{src}: {}x{} matrix, blocks {structure}\n",
        m.nrows(),
        m.ncols()
    );
    let rows = vec![
        vec![
            "upper".to_string(),
            num(r.upper),
            "D,G scalings, verified".into(),
        ],
        vec!["lower".to_string(), num(r.lower), "power iteration".into()],
        vec![
            "gap".to_string(),
            num(r.gap()),
            format!("relative {}", num(r.relative_gap())),
        ],
        vec![
            "osborne".to_string(),
            num(r.upper_bound.osborne),
            "balancing only".into(),
        ],
    ];
    text.push_str(&table(
        &["bound".to_string(), "value".to_string(), "note".to_string()],
        &rows,
    ));
    match &r.lower_bound.delta {
        Some(_) => text.push_str(&format!(
            "destabilising Delta: norm 1/lower = {}, sigma_min(I - M Delta) = {}\n",
            num(if r.lower > 0.0 {
                1.0 / r.lower
            } else {
                f64::INFINITY
            }),
            num(r.lower_bound.residual)
        )),
        None => text.push_str("no destabilising Delta found (lower bound 0)\n"),
    }
    Ok(Output { json, text })
}
