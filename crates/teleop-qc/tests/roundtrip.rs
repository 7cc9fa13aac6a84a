//! Issue 14 class 6: a sweep's cell file, written and read back, gives the same numbers bit
//! for bit, so a resumed sweep equals a fresh one.

use proptest::prelude::*;
use teleop_qc::model::{Betas, Config, Gears};
use teleop_qc::sweep::CellResult;
use teleop_qc::tdpo::{Feasibility, FeasibilityType, Measure, MeasureResult, QcResult};

/// Any finite `f64`, from its bit pattern (every exponent and mantissa).
fn finite() -> impl Strategy<Value = f64> {
    any::<u64>()
        .prop_map(f64::from_bits)
        .prop_filter("finite", |x| x.is_finite())
}

fn cell(x: [f64; 10], mu_tdpo: f64) -> CellResult {
    CellResult {
        config: Config::FBoth,
        gears: Gears { nm: x[0], ns: x[1] },
        result: Some(QcResult {
            feasibility: Feasibility {
                kind: FeasibilityType::Feasible,
                mu_tdpo,
                mu_relaxed: Some(x[2]),
            },
            measures: vec![MeasureResult {
                measure: Measure::Force,
                beta: x[3],
                beta_infeasible: Some(x[4]),
                q: x[5],
                mu: x[6],
                bounded: true,
            }],
            betas: Betas {
                b1: x[7],
                b2: x[8],
                bzh: x[9],
                bze: x[0],
            },
            evaluations: 7,
            synthesis: "dk".into(),
        }),
        error: None,
        seconds: x[9],
        fingerprint: "0123456789abcdef".into(),
    }
}

fn bits(c: &CellResult) -> Vec<u64> {
    let r = c.result.as_ref().unwrap();
    let m = &r.measures[0];
    [
        c.gears.nm,
        c.gears.ns,
        r.feasibility.mu_tdpo,
        r.feasibility.mu_relaxed.unwrap(),
        m.beta,
        m.beta_infeasible.unwrap(),
        m.q,
        m.mu,
        r.betas.b1,
        r.betas.b2,
        r.betas.bzh,
        r.betas.bze,
        c.seconds,
    ]
    .iter()
    .map(|x| x.to_bits())
    .collect()
}

/// As the sweep writes and reads a cell file.
fn round_trip(c: &CellResult) -> CellResult {
    let text = serde_json::to_string_pretty(c).unwrap();
    serde_json::from_str(&text).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn hardening_class6_cell_files_round_trip_bit_for_bit(
        x in prop::array::uniform10(finite()),
        mu in prop_oneof![finite(), Just(f64::INFINITY)],
    ) {
        let c = cell(x, mu);
        prop_assert_eq!(bits(&round_trip(&c)), bits(&c));
    }
}

#[test]
fn hardening_class6_infinite_mu_survives_the_cell_file() {
    // Regression: μ = ∞ (a failed synthesis) was written as null, which did not read back, so
    // the cell was recomputed on every resume.
    let c = cell([1.0; 10], f64::INFINITY);
    let text = serde_json::to_string_pretty(&c).unwrap();
    assert!(text.contains("\"mu_tdpo\": \"inf\""), "{text}");
    assert_eq!(round_trip(&c), c);
    // the numbers that the default parser read one ulp off
    for x in [
        0.1 + 0.2,
        2.2250738585072014e-308,
        1.7976931348623157e308,
        5e-324,
        1.0 / 3.0,
    ] {
        let c = cell([x; 10], x);
        assert_eq!(bits(&round_trip(&c)), bits(&c), "{x:e}");
    }
}
