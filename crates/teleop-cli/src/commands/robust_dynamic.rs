//! The dynamic-uncertainty parts of `teleop robust`'s report: the declared
//! `[uncertainty.dynamic.<name>]` blocks and, per margin, the destabilising Δ(s) realised as a
//! gain times a first-order all-pass ([`teleop_robust::dynamic`]). Called from
//! [`crate::commands::robust`].

use crate::render::num;
use serde_json::{json, Value};
use teleop_lti::Tf;
use teleop_model::uncertain::{Margin, MarginTable};
use teleop_robust::{AllPassDelta, DynamicKind};

fn poly(c: &[f64]) -> String {
    c.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
}

fn weight_text(w: &Tf) -> String {
    let (n, d) = (w.num().coeffs(), w.den().coeffs());
    if n.len() == 1 && d.len() == 1 {
        num(n[0] / d[0])
    } else {
        format!("[{}]/[{}]", poly(n), poly(d))
    }
}

/// Δ(s) as text: `-1.94 (0.32 - s)/(0.32 + s)` or a constant.
pub fn delta_text(d: &AllPassDelta) -> String {
    let k = num(d.sign * d.gain);
    match d.pole {
        None => k,
        Some(a) => format!("{k} ({} - s)/({} + s)", num(a), num(a)),
    }
}

/// `{"gain", "sign", "pole", "all_pass_a"}` of a Δ(s): `pole` is −a (null for a constant).
pub fn delta_json(d: &AllPassDelta) -> Value {
    json!({
        "gain": d.gain,
        "sign": d.sign,
        "all_pass_a": d.pole,
        "pole": d.pole.map(|a| -a),
    })
}

/// The `"dynamic"` entry of one margin's JSON: each dynamic block with its destabilising Δ(s)
/// (null when none was found) and the relative model error it tolerates, 100 k_lower ‖W‖∞ %.
pub fn margin_dynamic_json(m: &Margin) -> Value {
    Value::Array(
        m.dynamic
            .iter()
            .enumerate()
            .map(|(i, b)| {
                json!({
                    "name": b.name,
                    "on": b.on,
                    "delta": m.dynamic_delta.get(i).map(delta_json),
                    "acceptable_percent": MarginTable::percent(m, &b.name),
                })
            })
            .collect(),
    )
}

/// The top-level `"dynamic"` entry: the declared blocks.
pub fn declared_json(t: &MarginTable) -> Value {
    Value::Array(
        t.dynamic
            .iter()
            .map(|b| {
                json!({
                    "name": b.name,
                    "on": b.on,
                    "kind": b.kind.name(),
                    "weight": {"num": b.weight.num().coeffs(), "den": b.weight.den().coeffs()},
                    "weight_peak": b.weight_peak(),
                    "channels": b.repeat,
                })
            })
            .collect(),
    )
}

/// The text section on dynamic blocks (empty without any).
pub fn dynamic_text(t: &MarginTable) -> String {
    if t.dynamic.is_empty() {
        return String::new();
    }
    let mut out = String::from(
        "\ndynamic blocks (|D(jw)| <= k; complex, so k_lower from the mixed mu upper bound, \
         k_upper from a destabilising D(s) = gain x all-pass):\n",
    );
    for b in &t.dynamic {
        let form = match b.kind {
            DynamicKind::Multiplicative => "G = G0 (1 + W D)",
            DynamicKind::InverseMultiplicative => "G = G0 / (1 + W D)",
            DynamicKind::Additive => "G = G0 + W D",
        };
        out.push_str(&format!(
            "  {} on {}, {} {form}: W = {} (peak |W| = {}){}\n",
            b.name,
            b.on,
            b.kind.name(),
            weight_text(&b.weight),
            num(b.weight_peak()),
            if b.repeat > 1 {
                format!(
                    ", the same D on {} channels (position and velocity)",
                    b.repeat
                )
            } else {
                String::new()
            }
        ));
    }
    out.push_str("destabilising D(s) at k_upper (|D(jw)| = gain at every w):\n");
    for m in t.group_margins.iter().chain(&t.single_margins) {
        if m.dynamic.is_empty() {
            continue;
        }
        let ds = m
            .dynamic
            .iter()
            .zip(&m.dynamic_delta)
            .map(|(b, d)| format!("D_{} = {}", b.name, delta_text(d)))
            .collect::<Vec<_>>()
            .join(", ");
        let tol = m
            .dynamic
            .iter()
            .filter_map(|b| MarginTable::percent(m, &b.name).map(|p| (b, p)))
            .map(|(b, p)| format!("{} {p:.0}%", b.name))
            .collect::<Vec<_>>()
            .join(", ");
        out.push_str(&format!(
            "  {}: {}; tolerated model error 100 k_lower |W|max: {tol}\n",
            m.label,
            if ds.is_empty() {
                "none found".to_string()
            } else {
                ds
            }
        ));
    }
    out
}

/// Rows of the Table IV layout for the dynamic blocks: the tolerated model error
/// 100 k_lower ‖W‖∞ % under each group margin that contains the block, then alone.
pub fn table_iv_rows(t: &MarginTable, pct: impl Fn(Option<f64>) -> String) -> Vec<Vec<String>> {
    t.dynamic
        .iter()
        .enumerate()
        .map(|(j, b)| {
            let mut row = vec![format!("{} (W)", b.name)];
            for m in &t.group_margins {
                row.push(pct(MarginTable::percent(m, &b.name)));
            }
            if !t.single_margins.is_empty() {
                let alone = t.single_margins.get(t.params.len() + j);
                row.push(pct(alone.and_then(|m| MarginTable::percent(m, &b.name))));
            }
            row
        })
        .collect()
}
