//! The papers' findings as inequalities on simulated runs, with the gains of the example
//! scenarios (`examples/*.toml`, stated there): seed 000 Table I plant, k_fo = 1, k_pn = 2 1/s,
//! k_fn = 0.01 m/(N·s), estimate k̂_e = 10 N/m, b̂_e = 1 N·s/m; the default step-like
//! trajectory (levels uniform on ±5 cm, 2 s dwells, 0.5 s moves, seed 1).

use teleop_model::sampled::{max_stable_gain, GainMode, SampledSetup};
use teleop_model::scenario::Scenario;
use teleop_sim::scenario_sim::{simulate, RunMetrics};

fn example(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Scenario::parse(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn run(mut s: Scenario, delay: f64, duration: f64) -> RunMetrics {
    s.channel.delay = delay;
    s.simulation.duration = Some(duration);
    simulate(&s).unwrap().metrics().unwrap()
}

/// Seed 000 §IV / Table II: local position feedback on the virtual tool (PFP, MFP) tracks the
/// operator better than pure force feedback (PF) or the model alone (M) at zero delay.
#[test]
fn pfp_and_mfp_track_position_better_than_pf_and_m_at_zero_delay() {
    let rms = |name: &str| run(example(name), 0.0, 12.0).rms_position_error;
    let (pf, pfp, m, mfp) = (
        rms("human_pf.toml"),
        rms("human_pfp.toml"),
        rms("human_m.toml"),
        rms("human_mfp.toml"),
    );
    assert!(pfp < pf, "PFP {pfp} vs PF {pf}");
    assert!(mfp < m, "MFP {mfp} vs M {m}");
}

/// Seed 000 Figs 9–10: PFPF's tracking error and the novice's lag grow with the delay.
#[test]
fn pfpf_error_and_lag_grow_with_delay() {
    let delays = [0.0, 0.05, 0.25, 0.5];
    let runs: Vec<RunMetrics> = delays
        .iter()
        .map(|&d| run(example("human_pfpf.toml"), d, 12.0))
        .collect();
    for (w, d) in runs.windows(2).zip(delays.windows(2)) {
        assert!(
            w[1].rms_position_error > w[0].rms_position_error,
            "RMS error at {} s: {} vs at {} s: {}",
            d[1],
            w[1].rms_position_error,
            d[0],
            w[0].rms_position_error
        );
    }
    // Not asserted: the oscillation index (fraction of the error's energy above 2 Hz) does
    // not grow with these gains — the delayed error is larger but slow (see the report).
    eprintln!(
        "PFPF oscillation index at {delays:?} s: {:?}",
        runs.iter().map(|m| m.oscillation_index).collect::<Vec<_>>()
    );
    // the novice's lag follows the delay
    let lag = |m: &RunMetrics| m.lag.unwrap().lag;
    assert!(lag(&runs[3]) > lag(&runs[2]) && lag(&runs[2]) > lag(&runs[0]));
}

/// Seed 002 §6: the sampled PEB loop goes unstable at a gain the continuous loop tolerates,
/// at the limit the sampled-data analysis predicts (`teleop_model::sampled::max_stable_gain`).
#[test]
fn sampled_peb_diverges_above_the_analysed_limit_the_continuous_loop_does_not() {
    let s = example("robot_peb_sampled.toml");
    let g = s.peb.unwrap();
    let setup = SampledSetup {
        robots: s.master_slave.unwrap(),
        human: s.human.unwrap(),
        env: s.environment.unwrap(),
        n_p: g.n_p,
        dt: s.sampling.as_ref().unwrap().period,
        lag: 0,
    };
    let limit = max_stable_gain(
        &setup,
        GainMode::Scale {
            kp: g.kp_m,
            kv: g.kv_m,
        },
    )
    .unwrap()
    .gain
    .expect("a finite sampled limit");
    let with_gain = |k: f64, sampled: bool| {
        let mut s = s.clone();
        let mut p = g;
        p.kp_m *= k;
        p.kv_m *= k;
        p.kp_s *= k;
        p.kv_s *= k;
        s.peb = Some(p);
        if !sampled {
            s.sampling = None;
        }
        run(s, 0.0, 4.0).max_follower
    };
    let below = with_gain(0.8 * limit, true);
    let above = with_gain(1.2 * limit, true);
    let continuous = with_gain(1.2 * limit, false);
    assert!(below < 0.1, "sampled below the limit: {below}");
    assert!(above > 1e3, "sampled above the limit stays at {above}");
    assert!(
        continuous < 0.1,
        "continuous at 1.2× the sampled limit: {continuous}"
    );
}
