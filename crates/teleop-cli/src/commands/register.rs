//! `teleop register PAIRS.csv`: the least-squares transform between two frames from paired poses
//! (Kabsch–Umeyama, seed 000 §II-F), optionally robust to outliers. Numerics in
//! `teleop_ident::registration`.

use crate::error::InputError;
use crate::render::{matrix, num, table};
use crate::sysfile::read_source;
use crate::Output;
use anyhow::Result;
use clap::Args;
use serde_json::{json, Value};
use teleop_ident::csvlog::CsvLog;
use teleop_ident::quaternion::Quaternion;
use teleop_ident::registration::{
    register as fit, register_robust, Pose, PosePair, Registration, RegistrationOptions,
    RobustOptions,
};
use teleop_ident::IdentError;

/// Arguments of `teleop register`.
#[derive(Debug, Args)]
pub struct RegisterArgs {
    /// Pose pairs, CSV with columns from_x,from_y,from_z,to_x,to_y,to_z (m) and optionally
    /// from_qw,from_qx,from_qy,from_qz,to_qw,to_qx,to_qy,to_qz (unit quaternions); `-` = stdin
    #[arg(value_name = "PAIRS.csv")]
    pub pairs: String,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
    /// Reject outliers: least median of squares over random triples, then reweighted least
    /// squares on the pairs within the 99% chi-square bound
    #[arg(long)]
    pub robust: bool,
    /// Fit a similarity transform (a scale too), not a rigid one
    #[arg(long)]
    pub scale: bool,
    /// Weight of the orientation term of the joint cost, m² (default: the positions' variance
    /// / 3; 0 = rotation from the positions alone)
    #[arg(long, value_name = "M2", allow_hyphen_values = true)]
    pub orientation_weight: Option<f64>,
}

/// Map a library error on input file `source` to the CLI's error kinds: malformed or degenerate
/// data are bad input (exit 2), an infeasible design is a failed computation (exit 1).
pub(crate) fn ident_error(source: &str, e: IdentError) -> anyhow::Error {
    match e {
        IdentError::Infeasible { .. } | IdentError::Lti(_) => anyhow::Error::new(e),
        other => InputError::new(source, other.to_string()).into(),
    }
}

const QUAT: [&str; 4] = ["qw", "qx", "qy", "qz"];

/// Read the pose pairs of a CSV log.
fn read_pairs(log: &CsvLog) -> Result<Vec<PosePair>, IdentError> {
    let with_q = QUAT
        .iter()
        .any(|c| log.has(&format!("from_{c}")) || log.has(&format!("to_{c}")));
    let col = |side: &str, c: &str| log.column(&format!("{side}_{c}"));
    let pos = |side: &str| -> Result<[&[f64]; 3], IdentError> {
        Ok([col(side, "x")?, col(side, "y")?, col(side, "z")?])
    };
    let quat = |side: &str| -> Result<Option<[&[f64]; 4]>, IdentError> {
        if !with_q {
            return Ok(None);
        }
        Ok(Some([
            col(side, QUAT[0])?,
            col(side, QUAT[1])?,
            col(side, QUAT[2])?,
            col(side, QUAT[3])?,
        ]))
    };
    let (pa, pb, qa, qb) = (pos("from")?, pos("to")?, quat("from")?, quat("to")?);
    let pose = |p: &[&[f64]; 3], q: &Option<[&[f64]; 4]>, i: usize| Pose {
        position: [p[0][i], p[1][i], p[2][i]],
        orientation: q
            .as_ref()
            .map(|q| Quaternion::new(q[0][i], q[1][i], q[2][i], q[3][i])),
    };
    Ok((0..log.len())
        .map(|i| PosePair {
            from: pose(&pa, &qa, i),
            to: pose(&pb, &qb, i),
        })
        .collect())
}

/// `teleop register`.
pub fn register(a: &RegisterArgs) -> Result<Output> {
    let (source, text) = read_source(&a.pairs)?;
    let log = CsvLog::parse(&text).map_err(|e| ident_error(&source, e))?;
    let pairs = read_pairs(&log).map_err(|e| ident_error(&source, e))?;
    let mut opts = if a.scale {
        RegistrationOptions::similarity()
    } else {
        RegistrationOptions::rigid()
    };
    if let Some(w) = a.orientation_weight {
        if !(w.is_finite() && w >= 0.0) {
            return Err(InputError::new(
                "--orientation-weight",
                format!(
                    "must be a non-negative number of m², got {}",
                    teleop_lti::error::compact(w)
                ),
            )
            .into());
        }
        opts = opts.with_orientation_weight(w);
    }
    let reg = if a.robust {
        register_robust(&pairs, &RobustOptions::with_fit(opts))
    } else {
        fit(&pairs, &opts)
    }
    .map_err(|e| {
        // a pair number k is the k-th data row: name its line in the file
        let e = match e {
            IdentError::Invalid(m) => IdentError::Invalid(with_lines(&m, &log)),
            other => other,
        };
        ident_error(&source, e)
    })?;
    Ok(Output {
        json: to_json(&reg, a.robust),
        text: to_text(&source, &reg, a.robust),
    })
}

/// Replace a leading "pair K:" by "pair K (line L):".
fn with_lines(msg: &str, log: &CsvLog) -> String {
    if let Some(rest) = msg.strip_prefix("pair ") {
        if let Some((k, tail)) = rest.split_once(':') {
            if let Ok(k) = k.parse::<usize>() {
                if (1..=log.len()).contains(&k) {
                    return format!("pair {k} (line {}):{tail}", log.line_of(k - 1));
                }
            }
        }
    }
    msg.to_string()
}

fn to_json(r: &Registration, robust: bool) -> Value {
    let t = &r.transform;
    let q = t.quaternion();
    let residuals: Vec<Value> = r
        .residuals
        .iter()
        .zip(&r.inliers)
        .map(|(x, &inl)| json!({"position": x.position, "angle": x.angle, "inlier": inl}))
        .collect();
    json!({
        "rotation": t.rotation,
        "quaternion": [q.w, q.x, q.y, q.z],
        "translation": t.translation,
        "scale": t.scale,
        "homogeneous": t.homogeneous(),
        "pairs": r.residuals.len(),
        "inliers": r.inliers.iter().filter(|&&b| b).count(),
        "robust": robust,
        "rms_position": r.rms_position,
        "rms_angle": r.rms_angle,
        "orientation_weight": r.orientation_weight,
        "conditioning": r.conditioning,
        "residuals": residuals,
    })
}

fn to_text(source: &str, r: &Registration, robust: bool) -> String {
    let t = &r.transform;
    let q = t.quaternion();
    let n = r.residuals.len();
    let n_in = r.inliers.iter().filter(|&&b| b).count();
    let mut s = format!(
        "{source}: {n} pose pairs{}, {} fit{}\n",
        if r.rms_angle.is_some() {
            " with orientations"
        } else {
            ""
        },
        if t.scale == 1.0 {
            "rigid"
        } else {
            "similarity"
        },
        if robust {
            format!(", robust: {n_in} inliers, {} rejected", n - n_in)
        } else {
            String::new()
        }
    );
    s.push_str("rotation R:\n");
    s.push_str(&matrix(&t.rotation.map(|r| r.to_vec())));
    s.push_str(&format!(
        "quaternion (w, x, y, z): {}, {}, {}, {} (angle {} rad)\n",
        num(q.w),
        num(q.x),
        num(q.y),
        num(q.z),
        num(q.angle_to(&Quaternion::IDENTITY))
    ));
    s.push_str(&format!(
        "translation t: {}, {}, {} m\n",
        num(t.translation[0]),
        num(t.translation[1]),
        num(t.translation[2])
    ));
    if t.scale != 1.0 {
        s.push_str(&format!("scale s: {}\n", num(t.scale)));
    }
    s.push_str(&format!(
        "RMS position residual: {} m\n",
        num(r.rms_position)
    ));
    if let Some(a) = r.rms_angle {
        s.push_str(&format!(
            "RMS angle residual: {} rad (orientation weight {} m²)\n",
            num(a),
            num(r.orientation_weight)
        ));
    }
    s.push_str(&format!("conditioning: {}\n", num(r.conditioning)));
    let mut headers = vec!["pair".to_string(), "position (m)".to_string()];
    if r.rms_angle.is_some() {
        headers.push("angle (rad)".into());
    }
    if robust {
        headers.push("inlier".into());
    }
    let rows: Vec<Vec<String>> = r
        .residuals
        .iter()
        .zip(&r.inliers)
        .enumerate()
        .map(|(i, (x, &inl))| {
            let mut row = vec![(i + 1).to_string(), num(x.position)];
            if let Some(a) = x.angle {
                row.push(num(a));
            }
            if robust {
                row.push(if inl { "yes" } else { "no" }.into());
            }
            row
        })
        .collect();
    s.push_str("residuals:\n");
    s.push_str(&table(&headers, &rows));
    s
}
