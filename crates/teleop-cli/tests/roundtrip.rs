//! Issue 14 class 6: a system file the tool writes (`c2d --json`, the controller of `hinfsyn`)
//! reads back bit for bit, from JSON as from TOML.

use proptest::prelude::*;
use teleop_cli::sysfile::{parse, Format, Model, SystemFile};
use teleop_lti::ss::mat_to_rows;
use teleop_lti::{Ss, TimeDomain};

fn finite() -> impl Strategy<Value = f64> {
    any::<u64>()
        .prop_map(f64::from_bits)
        .prop_filter("finite", |x| x.is_finite())
}

fn bits(ss: &Ss) -> Vec<u64> {
    [ss.a(), ss.b(), ss.c(), ss.d()]
        .iter()
        .flat_map(|m| mat_to_rows(m).into_iter().flatten())
        .map(f64::to_bits)
        .collect()
}

fn read_back(text: &str, format: Format) -> Ss {
    match parse(text, format, "roundtrip").unwrap().model {
        Model::Ss(ss) => ss,
        Model::Tf { .. } => panic!("a state-space file read as a transfer function"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn hardening_class6_system_files_round_trip_bit_for_bit(
        x in prop::collection::vec(finite(), 9),
        dt in prop_oneof![Just(None), finite().prop_map(|t| Some(t.abs().max(1e-300)))],
    ) {
        let domain = match dt {
            Some(t) => TimeDomain::sampled(t).unwrap(),
            None => TimeDomain::Continuous,
        };
        let ss = Ss::from_rows(
            &[vec![x[0], x[1]], vec![x[2], x[3]]],
            &[vec![x[4]], vec![x[5]]],
            &[vec![x[6], x[7]]],
            &[vec![x[8]]],
            domain,
        )
        .unwrap();
        let file = SystemFile::from_ss(&ss);
        // JSON as the commands print it (serde_json::Value, then to_string)
        let json = serde_json::to_value(&file).unwrap().to_string();
        let back = read_back(&json, Format::Json);
        prop_assert_eq!(bits(&back), bits(&ss));
        prop_assert_eq!(back.domain(), ss.domain());
        let toml = toml::to_string(&file).unwrap();
        prop_assert_eq!(bits(&read_back(&toml, Format::Toml)), bits(&ss));
    }
}

#[test]
fn hardening_class6_json_numbers_are_read_exactly() {
    // Regression: without float_roundtrip serde_json may read a 17-digit decimal one ulp off;
    // the hard cases: 17 significant digits, the subnormal and normal extremes.
    for x in [
        0.1f64 + 0.2,
        1.0 / 3.0,
        2.2250738585072014e-308,
        f64::from_bits(1), // the smallest subnormal, 4.94e-324
        1.7976931348623157e308,
        0.30000000000000004,
        9007199254740993.0,
        123456789.12345679,
    ] {
        let text = serde_json::to_string(&x).unwrap();
        let back: f64 = serde_json::from_str(&text).unwrap();
        assert_eq!(back.to_bits(), x.to_bits(), "{text}");
    }
}
