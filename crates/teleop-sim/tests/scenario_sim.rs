//! The must-show of issue 4: for every linear scenario in `examples/`, the simulated response
//! equals the LTI model of `teleop analyze` driven by the same input, to 1e-6 relative.
//!
//! The reference is computed independently of [`LinearLoop`]:
//! * without delay, `teleop_lti::lsim` of the analysis' closed loop (its own ZOH
//!   discretisation through `Ss::c2d`, its own iteration), or the sampled loop iterated as is;
//! * with delay, one big discrete state space built here by hand — the ZOH discretisation of
//!   the inner system augmented by a shift register of `τ_i/Δt` samples per delay channel —
//!   simulated by `lsim`.

use teleop_lti::{lsim, DelaySs, Discretization, Mat, Ss, TimeDomain};
use teleop_model::analysis::scenario_closed_loop;
use teleop_model::scenario::Scenario;
use teleop_sim::scenario_sim::{simulate, LinearLoop};

fn examples() -> Vec<(String, Scenario)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if (name.starts_with("human_") || name.starts_with("robot_")) && name.ends_with(".toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            let s = Scenario::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
            out.push((name, s));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 10, "examples found: {}", out.len());
    out
}

/// The ZOH discretisation of the inner system with a shift register per delay channel:
/// states `[x; r_1; …; r_k]`, `r_i` holding the last `j_i` samples of `z_i` (newest first), so
/// that `w_i[k] = r_i[j_i − 1]`.
fn augmented(sys: &DelaySs, dt: f64) -> Ss {
    let inner = sys.inner();
    let sd = if sys.domain().is_continuous() {
        inner.c2d(dt, Discretization::Zoh).unwrap()
    } else {
        inner.clone()
    };
    let (n, m, p, k) = (sys.nstates(), sys.ninputs(), sys.noutputs(), sys.ndelays());
    let lags: Vec<usize> = sys
        .delays()
        .iter()
        .map(|t| (t / dt).round() as usize)
        .collect();
    let nr: usize = lags.iter().sum();
    let mut start = vec![0; k];
    let mut acc = n;
    for i in 0..k {
        start[i] = acc;
        acc += lags[i];
    }
    let na = n + nr;
    // w = S s with s the augmented state: w_i = r_i[j_i − 1]
    let mut sel = Mat::<f64>::zeros(k, na);
    for i in 0..k {
        sel[(i, start[i] + lags[i] - 1)] = 1.0;
    }
    let (a, b, c, d) = (sd.a(), sd.b(), sd.c(), sd.d());
    let mut aa = Mat::<f64>::zeros(na, na);
    let mut ba = Mat::<f64>::zeros(na, m);
    let mut ca = Mat::<f64>::zeros(p, na);
    let mut da = Mat::<f64>::zeros(p, m);
    // x⁺ = A x + B1 u + B2 S s
    for r in 0..n {
        for col in 0..n {
            aa[(r, col)] = a[(r, col)];
        }
        for col in 0..m {
            ba[(r, col)] = b[(r, col)];
        }
        for i in 0..k {
            let j = start[i] + lags[i] - 1;
            aa[(r, j)] += b[(r, m + i)];
        }
    }
    // z = C2 x + D21 u + D22 S s; r_i[0]⁺ = z_i, r_i[l]⁺ = r_i[l − 1]
    for i in 0..k {
        let row = start[i];
        for col in 0..n {
            aa[(row, col)] = c[(p + i, col)];
        }
        for col in 0..m {
            ba[(row, col)] = d[(p + i, col)];
        }
        for l in 0..k {
            aa[(row, start[l] + lags[l] - 1)] += d[(p + i, m + l)];
        }
        for l in 1..lags[i] {
            aa[(start[i] + l, start[i] + l - 1)] = 1.0;
        }
    }
    // y = C1 x + D11 u + D12 S s
    for r in 0..p {
        for col in 0..n {
            ca[(r, col)] = c[(r, col)];
        }
        for col in 0..m {
            da[(r, col)] = d[(r, col)];
        }
        for i in 0..k {
            ca[(r, start[i] + lags[i] - 1)] += d[(r, m + i)];
        }
    }
    Ss::new(aa, ba, ca, da, TimeDomain::Discrete(dt)).unwrap()
}

/// Simulate `s` for 3 s and compare every output with the independent reference (module docs);
/// panics with the offending output when the relative error exceeds 1e-6.
fn check_against_lti(name: &str, mut s: Scenario) {
    let sys = scenario_closed_loop(&s).unwrap().unwrap();
    // delayed loops at 5 ms (every example delay is a multiple), others at 1 ms / period
    let dt = if sys.ndelays() > 0 { 5e-3 } else { 1e-3 };
    s.simulation.duration = Some(3.0);
    s.simulation.dt = if s.sampling.is_some() { None } else { Some(dt) };
    let run = simulate(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
    let dt = run.dt;
    let nt = run.record.len();
    let input = run.column(&sys.input_names()[0]).unwrap();
    let mut u = Mat::<f64>::zeros(nt, sys.ninputs());
    for (kk, &x) in input.iter().enumerate() {
        u[(kk, 0)] = x;
    }
    let reference = if sys.ndelays() == 0 {
        lsim(sys.inner(), &u, dt, &vec![0.0; sys.nstates()]).unwrap()
    } else {
        let aug = augmented(&sys, dt);
        lsim(&aug, &u, dt, &vec![0.0; aug.nstates()]).unwrap()
    };
    for (j, out) in sys.output_names().iter().enumerate() {
        let sim = run.column(out).unwrap();
        let scale = (0..nt)
            .map(|kk| reference.y[(kk, j)].abs())
            .fold(0.0, f64::max);
        let err = (0..nt)
            .map(|kk| (sim[kk] - reference.y[(kk, j)]).abs())
            .fold(0.0, f64::max);
        assert!(
            err <= 1e-6 * scale.max(1e-12),
            "{name}: output {out}: max error {err:e} against max |y| {scale:e}"
        );
        assert!(scale > 0.0, "{name}: output {out} never moves");
    }
}

#[test]
fn every_linear_example_matches_the_lti_model() {
    let mut checked = 0;
    for (name, s) in examples() {
        if scenario_closed_loop(&s).unwrap().is_none() {
            continue;
        }
        check_against_lti(&name, s);
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} examples checked");
}

/// Lawrence's four-channel loop with delay, in both forms: the transparent one (acceleration
/// terms in C1 and C4 through the channels: a loop of neutral type) and position–position
/// written as four channels (retarded).
#[test]
fn delayed_four_channel_loops_match_the_lti_model() {
    let (_, base) = examples()
        .into_iter()
        .find(|(n, _)| n == "robot_four_channel.toml")
        .unwrap();
    let mut transparent = base.clone();
    transparent.channel.delay = 0.01;
    check_against_lti("transparent four-channel, 10 ms", transparent);
    let mut pp = base;
    pp.channel.delay = 0.02;
    let fc = pp.four_channel.as_mut().unwrap();
    fc.c1 = fc.c_s.clone();
    fc.c4 = fc.c_m.clone().map(|mut t| {
        t.num.iter_mut().for_each(|x| *x = -*x);
        t
    });
    fc.c2 = None;
    fc.c3 = None;
    check_against_lti("position-position four-channel, 20 ms", pp);
}

#[test]
fn a_loop_without_delay_reproduces_the_zoh_step_response_of_the_analysis() {
    // independent of lsim too: a first-order lag 1/(s + 2) under a unit step, exactly
    // y_k = (1 − e^{−2 t_k})/2.
    let sys = Ss::from_rows(
        &[vec![-2.0]],
        &[vec![1.0]],
        &[vec![1.0]],
        &[],
        TimeDomain::Continuous,
    )
    .unwrap();
    let mut lp = LinearLoop::new(&DelaySs::from_ss(sys), 1e-3).unwrap();
    for k in 0..2000 {
        let y = lp.step(&[1.0])[0];
        let t = k as f64 * 1e-3;
        let exact = (1.0 - (-2.0 * t).exp()) / 2.0;
        assert!((y - exact).abs() < 1e-12, "k = {k}: {y} vs {exact}");
    }
}

#[test]
fn a_delay_that_is_not_a_whole_number_of_steps_is_rejected() {
    let (_, mut s) = examples()
        .into_iter()
        .find(|(n, _)| n == "human_pfpf_delay.toml")
        .unwrap();
    s.simulation.dt = Some(0.0003);
    let e = simulate(&s).unwrap_err().to_string();
    assert!(
        e.contains("channel.delay") && e.contains("whole number"),
        "{e}"
    );
}

/// With delay, the network of the simulation samples and holds at `1/Δt`; the analysis' delay
/// is the ideal `e^{−sτ}`. The difference is first order in `Δt`: against teleop-lti's
/// `DelaySim` (first-order hold, interpolated delays, `O(Δt²)`) at a 10× finer step, the error
/// of the delayed PFPF loop halves when the step halves, and is below 1 % at 1 ms.
#[test]
fn with_delay_the_simulation_converges_to_the_continuous_delay_model_at_first_order() {
    use teleop_lti::sim::{DelaySim, History};
    let (_, s) = examples()
        .into_iter()
        .find(|(n, _)| n == "human_pfpf_delay.toml")
        .unwrap();
    let sys = scenario_closed_loop(&s).unwrap().unwrap();
    let x_star = |t: f64| 0.02 * (2.0 * std::f64::consts::PI * 0.5 * t).sin();
    let duration: f64 = 4.0;
    let out = sys.output_names().iter().position(|n| n == "x_n").unwrap();
    // reference at 0.1 ms
    let h: f64 = 1e-4;
    let nref = (duration / h).round() as usize;
    let mut reference =
        DelaySim::new(&sys, h, &vec![0.0; sys.nstates()], &[0.0], History::Zero).unwrap();
    let mut y = vec![0.0; sys.noutputs()];
    let mut xref = Vec::with_capacity(nref + 1);
    for k in 0..=nref {
        let t = k as f64 * h;
        reference.step(&[x_star(t)], &[x_star(t + h)], &mut y);
        xref.push(y[out]);
    }
    let scale = xref.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let error = |dt: f64| -> f64 {
        let mut lp = LinearLoop::new(&sys, dt).unwrap();
        let stride = (dt / h).round() as usize;
        let n = (duration / dt).round() as usize;
        let mut e = 0.0f64;
        for k in 0..=n {
            let yk = lp.step(&[x_star(k as f64 * dt)])[out];
            e = e.max((yk - xref[k * stride]).abs());
        }
        e / scale
    };
    let (e1, e2) = (error(1e-3), error(2e-3));
    assert!(e1 < 1e-2, "relative error at 1 ms: {e1}");
    let order = (e2 / e1).log2();
    eprintln!("relative error {e1:e} at 1 ms, {e2:e} at 2 ms, order {order}");
    assert!(
        (0.8..1.3).contains(&order),
        "observed order {order} ({e2} / {e1})"
    );
}

/// Issue 14 class 1: `teleop simulate` of a sampled scenario used to ignore `[channel] delay`.
/// With 20 periods each way the slave lags the master by about the delay, the run differs from
/// the undelayed one, and the undelayed run is the same as before (the loop without delay
/// lines).
#[test]
fn hardening_class1_sampled_delay_changes_the_simulation() {
    let (_, s0) = examples()
        .into_iter()
        .find(|(n, _)| n == "robot_peb_sampled.toml")
        .unwrap();
    assert_eq!(s0.channel.delay, 0.0);
    let mut s1 = s0.clone();
    s1.channel.delay = 0.02;
    let (r0, r1) = (simulate(&s0).unwrap(), simulate(&s1).unwrap());
    let (x0, x1) = (r0.column("x_s").unwrap(), r1.column("x_s").unwrap());
    assert_eq!(x0.len(), x1.len());
    let diff = x0
        .iter()
        .zip(x1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff > 1e-5, "max |Δx_s| {diff:e}");
    let (l0, l1) = (
        r0.metrics().unwrap().lag.unwrap().lag,
        r1.metrics().unwrap().lag.unwrap().lag,
    );
    assert!((l1 - l0 - 0.02).abs() < 0.01, "lags {l0} s, {l1} s");
}
