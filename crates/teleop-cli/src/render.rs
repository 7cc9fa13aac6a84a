//! Text layout for people: numbers, complex numbers, tables; and the JSON form of complex
//! numbers (`[re, im]`, as in docs/lti.md).

use teleop_lti::Complex64;

/// Significant digits in text output.
pub const DIGITS: usize = 10;

/// A number with [`DIGITS`] significant digits, `%g` style: fixed notation for moderate
/// magnitudes, exponent notation otherwise; trailing zeros trimmed. Infinity prints as `inf`.
/// (The formatting of `teleop_lti::error::compact`, which the library's messages use.)
pub fn num(x: f64) -> String {
    teleop_lti::error::compact(x)
}

/// The JSON value with every negative zero replaced by `0.0` (scripts compare text, and
/// `-0.0` is an artefact of the arithmetic, not information).
pub fn clean_json(v: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Number(n)
            if n.as_f64() == Some(0.0) && n.as_f64().is_some_and(|x| x.is_sign_negative()) =>
        {
            Value::from(0.0)
        }
        Value::Array(a) => Value::Array(a.into_iter().map(clean_json).collect()),
        Value::Object(o) => Value::Object(o.into_iter().map(|(k, x)| (k, clean_json(x))).collect()),
        other => other,
    }
}

/// A complex number as `re + im j` (or just `re` when the imaginary part is zero).
pub fn complex(z: Complex64) -> String {
    if z.im == 0.0 {
        num(z.re)
    } else if z.im < 0.0 {
        format!("{} - {}j", num(z.re), num(-z.im))
    } else {
        format!("{} + {}j", num(z.re), num(z.im))
    }
}

/// "1 pole", "3 poles".
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// JSON form of a complex number.
pub fn cjson(z: Complex64) -> [f64; 2] {
    [z.re, z.im]
}

/// The unit of a hybrid parameter of `[f_h; −v_s] = H [v_h; f_e]` (seed 000 eq. (14)), for a
/// column header: `h11` is an impedance (N s/m), `h22` an admittance (m/(N s)), `h12` and `h21`
/// ratios of forces and of velocities (`-`).
pub fn hybrid_unit(name: &str) -> &'static str {
    match name {
        "h11" => "N s/m",
        "h22" => "m/(N s)",
        _ => "-",
    }
}

/// A table with right-aligned columns under a header row.
pub fn table(headers: &[String], rows: &[Vec<String>]) -> String {
    let ncol = headers.len();
    let mut width: Vec<usize> = headers.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (j, cell) in r.iter().enumerate().take(ncol) {
            width[j] = width[j].max(cell.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut s = String::new();
        for (j, cell) in cells.iter().enumerate().take(ncol) {
            let pad = width[j] - cell.chars().count();
            s.push_str("  ");
            s.push_str(&" ".repeat(pad));
            s.push_str(cell);
        }
        s.push('\n');
        s
    };
    let mut out = line(headers);
    for r in rows {
        out.push_str(&line(r));
    }
    out
}

/// A list of complex numbers, one per line, indented; `(none)` when empty.
pub fn complex_list(v: &[Complex64]) -> String {
    if v.is_empty() {
        return "  (none)\n".into();
    }
    v.iter().map(|z| format!("  {}\n", complex(*z))).collect()
}

/// A real matrix, one row per line, indented, columns aligned.
pub fn matrix(rows: &[Vec<f64>]) -> String {
    if rows.is_empty() || rows[0].is_empty() {
        return "  (empty)\n".into();
    }
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| r.iter().map(|&x| num(x)).collect())
        .collect();
    let ncol = cells[0].len();
    let width: Vec<usize> = (0..ncol)
        .map(|j| cells.iter().map(|r| r[j].len()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for r in &cells {
        out.push_str("  [");
        for (j, c) in r.iter().enumerate() {
            out.push_str(&format!(" {c:>w$}", w = width[j]));
        }
        out.push_str(" ]\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(-2.0), "-2");
        assert_eq!(num(1.0 / 3.0), "0.3333333333");
        assert_eq!(num(12345.678), "12345.678");
        assert_eq!(num(1e-7), "1e-7");
        assert_eq!(num(-2.5e12), "-2.5e12");
        assert_eq!(num(f64::INFINITY), "inf");
        assert_eq!(complex(Complex64::new(-1.0, -2.0)), "-1 - 2j");
        assert_eq!(complex(Complex64::new(3.0, 0.0)), "3");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(1e-300), "1e-300");
    }

    /// Regression (review of issue 2): JSON printed -0.0.
    #[test]
    fn json_has_no_negative_zero() {
        let v = serde_json::json!({"a": [[-0.0, 1.0], [0.0, -2.0]], "b": -0.0, "c": "x"});
        let s = serde_json::to_string(&clean_json(v)).unwrap();
        assert_eq!(s, r#"{"a":[[0.0,1.0],[0.0,-2.0]],"b":0.0,"c":"x"}"#);
    }

    #[test]
    fn tables_align() {
        let t = table(
            &["a".into(), "bbb".into()],
            &[vec!["1".into(), "2".into()], vec!["100".into(), "3".into()]],
        );
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines.iter().all(|l| l.len() == lines[0].len()));
    }
}
