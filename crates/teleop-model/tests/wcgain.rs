//! Worst-case gain of a scenario transfer against dense sampling of the parameter box with the
//! scenario rebuilt at each sample (issue 5 item 5).

use teleop_lti::Complex64;
use teleop_model::analysis::scenario_closed_loop;
use teleop_model::scenario::Scenario;
use teleop_model::uncertain::perturbed;
use teleop_model::wcgain::scenario_wcgain;
use teleop_model::ModelError;
use teleop_robust::{UncertainReal, WcGainOptions};

fn example(name: &str) -> Scenario {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::parse(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn opts() -> WcGainOptions {
    let mut o = WcGainOptions::default();
    o.grid = vec![0.3, 1.0, 3.0, 10.0, 30.0];
    o.robstab.grid = teleop_model::scenario::log_grid(1e-2, 1e3, 40);
    o
}

/// |G_{to,from}(jω)| of the scenario rebuilt with `values`.
fn rebuilt_gain(
    s: &Scenario,
    names: &[String],
    values: &[f64],
    from: &str,
    to: &str,
    w: f64,
) -> f64 {
    let p = perturbed(s, names, values).unwrap();
    let cl = scenario_closed_loop(&p).unwrap().unwrap();
    let i = cl.input_names().iter().position(|x| x == from).unwrap();
    let o = cl.output_names().iter().position(|x| x == to).unwrap();
    cl.eval(Complex64::new(0.0, w)).unwrap()[(o, i)].norm()
}

/// The bounds bracket the best sampled gain (the lower within 0.1 % of it) and lie within 5 %.
fn assert_brackets(best: f64, g: &teleop_robust::WcGain) {
    assert!(
        best <= g.upper * (1.0 + 1e-9),
        "sampled {best} > upper {}",
        g.upper
    );
    assert!(
        g.lower >= best * (1.0 - 1e-3),
        "lower {} << sampled {best}",
        g.lower
    );
    assert!(g.upper <= g.lower * 1.05, "gap {} .. {}", g.lower, g.upper);
}

#[test]
fn bounds_bracket_the_sampled_worst_gain_of_two_parameters() {
    let s = example("human_pfpf_uncertain.toml");
    let unc = vec![
        UncertainReal::percent("m_n", 0.02, 30.0).unwrap(),
        UncertainReal::percent("k_n", 1.0, 30.0).unwrap(),
    ];
    let r = scenario_wcgain(&s, &unc, "x_o_star", "x_n", &opts()).unwrap();
    let g = &r.gain;
    assert!(r.margin.k_lower >= 1.0);
    assert!(g.lower <= g.upper, "{} > {}", g.lower, g.upper);
    assert!(g.delta.iter().all(|d| d.abs() <= 1.0));
    let v = g.verification.as_ref().unwrap();
    assert!(v.error.is_none() && v.relative_error < 1e-6, "{v:?}");
    // dense sampling of the box at the critical frequency, the scenario rebuilt each time
    let names: Vec<String> = unc.iter().map(|p| p.name.clone()).collect();
    let mut best = 0.0f64;
    let k = 20;
    for i in 0..=k {
        for j in 0..=k {
            let d = [
                -1.0 + 2.0 * i as f64 / k as f64,
                -1.0 + 2.0 * j as f64 / k as f64,
            ];
            let vals = [unc[0].value(d[0]), unc[1].value(d[1])];
            best = best.max(rebuilt_gain(
                &s,
                &names,
                &vals,
                "x_o_star",
                "x_n",
                g.frequency,
            ));
        }
    }
    assert_brackets(best, g);
    // the nominal gain at the critical frequency
    let nom = rebuilt_gain(&s, &names, &[0.02, 1.0], "x_o_star", "x_n", g.frequency);
    assert!((g.nominal - nom).abs() <= 1e-9 * nom.max(1.0));
}

#[test]
fn tiny_ranges_give_the_nominal_gain() {
    let s = example("human_pfpf_uncertain.toml");
    let unc = vec![UncertainReal::percent("k_e", 10.0, 1e-6).unwrap()];
    let r = scenario_wcgain(&s, &unc, "x_o_star", "f_n", &opts()).unwrap();
    let g = &r.gain;
    assert!(g.lower <= g.upper);
    assert!((g.lower - g.nominal).abs() <= 1e-6 * g.nominal, "{g:?}");
    assert!((g.upper - g.nominal).abs() <= 3e-3 * g.nominal, "{g:?}");
}

#[test]
fn bad_signal_names_list_the_available_ones() {
    let s = example("human_pfpf_uncertain.toml");
    let unc = vec![UncertainReal::percent("k_e", 10.0, 10.0).unwrap()];
    match scenario_wcgain(&s, &unc, "nope", "x_n", &opts()) {
        Err(ModelError::Invalid(m)) => assert!(m.contains("x_o_star"), "{m}"),
        other => panic!("{other:?}"),
    }
    match scenario_wcgain(&s, &unc, "x_o_star", "nope", &opts()) {
        Err(ModelError::Invalid(m)) => assert!(m.contains("f_n") && m.contains("x_n"), "{m}"),
        other => panic!("{other:?}"),
    }
}

/// The tracking error x_o − x_n of seed 000 as a difference output: its worst-case gain from
/// the operator's desired position brackets dense sampling of the box, each sample the
/// scenario rebuilt and the difference of its two responses taken.
#[test]
fn a_difference_output_brackets_the_sampled_tracking_error() {
    let s = example("human_pfpf_uncertain.toml");
    let unc = vec![
        UncertainReal::percent("k_n", 1.0, 30.0).unwrap(),
        UncertainReal::percent("b_n", 0.275, 30.0).unwrap(),
    ];
    let r = scenario_wcgain(&s, &unc, "x_o_star", "x_o-x_n", &opts()).unwrap();
    let g = &r.gain;
    assert!(g.lower <= g.upper, "{} > {}", g.lower, g.upper);
    let v = g.verification.as_ref().unwrap();
    assert!(v.error.is_none() && v.relative_error < 1e-6, "{v:?}");
    let names: Vec<String> = unc.iter().map(|p| p.name.clone()).collect();
    let error_gain = |vals: &[f64]| -> f64 {
        let p = perturbed(&s, &names, vals).unwrap();
        let cl = scenario_closed_loop(&p).unwrap().unwrap();
        let i = cl
            .input_names()
            .iter()
            .position(|x| x == "x_o_star")
            .unwrap();
        let o = |n: &str| cl.output_names().iter().position(|x| x == n).unwrap();
        let h = cl.eval(Complex64::new(0.0, g.frequency)).unwrap();
        (h[(o("x_o"), i)] - h[(o("x_n"), i)]).norm()
    };
    let mut best = 0.0f64;
    let k = 16;
    for i in 0..=k {
        for j in 0..=k {
            let d = [
                -1.0 + 2.0 * i as f64 / k as f64,
                -1.0 + 2.0 * j as f64 / k as f64,
            ];
            best = best.max(error_gain(&[unc[0].value(d[0]), unc[1].value(d[1])]));
        }
    }
    assert_brackets(best, g);
    // not the gain of either output alone
    let nominal_error = error_gain(&[1.0, 0.275]);
    assert!((g.nominal - nominal_error).abs() <= 1e-9 * nominal_error.max(1.0));
    match scenario_wcgain(&s, &unc, "x_o_star", "x_o-x_o", &opts()) {
        Err(ModelError::Invalid(m)) => assert!(m.contains("itself"), "{m}"),
        other => panic!("{other:?}"),
    }
    match scenario_wcgain(&s, &unc, "x_o_star", "x_o-nope", &opts()) {
        Err(ModelError::Invalid(m)) => assert!(m.contains("\"nope\""), "{m}"),
        other => panic!("{other:?}"),
    }
}
