//! Frequency grids given on the command line (`--w`).
//!
//! Three forms, all in rad/s:
//! - a list: `0.1,1,10`;
//! - `logspace:A,B,N`: N points from 10^A to 10^B, equally spaced in log10 (as numpy.logspace);
//! - `linspace:A,B,N`: N points from A to B, equally spaced.

use crate::error::InputError;

/// Largest number of points a grid may have ([`teleop_lti::limits::MAX_GRID_POINTS`]).
pub const MAX_POINTS: usize = teleop_lti::limits::MAX_GRID_POINTS;

/// Parse a `--w` value; `option` names the option in error messages.
pub fn parse_grid(text: &str, option: &str) -> Result<Vec<f64>, InputError> {
    let bad = |msg: String| InputError::new(option, msg);
    let text = text.trim();
    let (kind, rest) = match text.split_once(':') {
        Some((k, r)) => (Some(k.trim()), r),
        None => (None, text),
    };
    let numbers = |s: &str| -> Result<Vec<f64>, InputError> {
        s.split(',')
            .map(|x| {
                let x = x.trim();
                let v: f64 = x
                    .parse()
                    .map_err(|_| bad(format!("{x:?} is not a number (in {text:?})")))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(bad(format!("{x:?} is not a finite number (in {text:?})")))
                }
            })
            .collect()
    };
    match kind {
        None => {
            if text.is_empty() {
                return Err(bad("empty frequency list".into()));
            }
            numbers(text)
        }
        Some(k @ ("logspace" | "linspace")) => {
            let parts: Vec<&str> = rest.split(',').collect();
            if parts.len() != 3 {
                return Err(bad(format!(
                    "{k} needs START,STOP,COUNT (e.g. {k}:-2,3,200), got {rest:?}"
                )));
            }
            let ends = numbers(&format!("{},{}", parts[0], parts[1]))?;
            let count: usize = parts[2].trim().parse().map_err(|_| {
                bad(format!(
                    "{k} count {:?} is not a whole number",
                    parts[2].trim()
                ))
            })?;
            if count == 0 || count > MAX_POINTS {
                return Err(bad(format!(
                    "{k} count must be between 1 and {MAX_POINTS}, got {count}"
                )));
            }
            let (a, b) = (ends[0], ends[1]);
            let step = |i: usize| {
                if count == 1 {
                    a
                } else {
                    a + (b - a) * i as f64 / (count - 1) as f64
                }
            };
            let w: Vec<f64> = (0..count)
                .map(|i| if k == "logspace" { 10f64.powf(step(i)) } else { step(i) })
                .collect();
            if w.iter().any(|x| !x.is_finite()) {
                return Err(bad(format!("{text:?} gives frequencies that overflow")));
            }
            Ok(w)
        }
        Some(other) => Err(bad(format!(
            "unknown grid kind {other:?} (use a list such as 0.1,1,10, or logspace:A,B,N, or linspace:A,B,N)"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_and_spaces() {
        assert_eq!(
            parse_grid("0.1, 1,10", "--w").unwrap(),
            vec![0.1, 1.0, 10.0]
        );
        let w = parse_grid("logspace:-2,3,6", "--w").unwrap();
        assert_eq!(w.len(), 6);
        assert!((w[0] - 0.01).abs() < 1e-15 && (w[5] - 1000.0).abs() < 1e-10);
        assert_eq!(
            parse_grid("linspace:0,1,3", "--w").unwrap(),
            vec![0.0, 0.5, 1.0]
        );
        assert_eq!(parse_grid("logspace:1,1,1", "--w").unwrap(), vec![10.0]);
    }

    #[test]
    fn bad_grids() {
        for (g, want) in [
            ("", "empty"),
            ("1,x", "not a number"),
            ("1,NaN", "finite"),
            ("1,inf", "finite"),
            ("logspace:1,2", "START,STOP,COUNT"),
            ("logspace:1,2,0", "between"),
            ("logspace:1,2,2.5", "whole number"),
            ("logspace:1,400,3", "overflow"),
            ("geomspace:1,2,3", "unknown grid kind"),
        ] {
            let e = parse_grid(g, "--w").unwrap_err().to_string();
            assert!(e.starts_with("--w: ") && e.contains(want), "{g}: {e}");
        }
    }
}
