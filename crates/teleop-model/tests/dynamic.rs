use teleop_model::scenario::Scenario;
use teleop_model::uncertain::{margin_table, MarginSelection};
use teleop_robust::RobStabOptions;

fn example(name: &str) -> Scenario {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::parse(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

#[test]
fn example_table() {
    let s = example("human_pfpf_dynamic.toml");
    let t0 = std::time::Instant::now();
    let t = margin_table(&s, &MarginSelection::Table, &RobStabOptions::default()).unwrap();
    for m in t.group_margins.iter().chain(&t.single_margins) {
        println!(
            "{} {} {} {:?} {:?} {:?}",
            m.label,
            m.result.k_lower,
            m.result.k_upper,
            m.result.critical_frequency,
            m.dynamic_delta,
            m.result.verification.as_ref().map(|v| v.distance)
        );
    }
    println!("{:?}", t0.elapsed());
}
