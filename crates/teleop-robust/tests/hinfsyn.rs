//! H∞ synthesis checked against independent results: analytic optimal γ, slycot SB10AD's γ
//! (tests/data/hinfsyn_reference.json, made by make_hinfsyn_reference.py), and the H∞ norm of
//! the closed loop built with `teleop_lti`'s named-signal interconnection (not
//! `GenPlant::lower_lft`) and computed by `Ss::hinf_norm`.

use proptest::prelude::*;
use serde::Deserialize;
use teleop_lti::connect::Interconnect;
use teleop_lti::{Mat, Ss, Tf, TimeDomain};
use teleop_robust::{hinfsyn, AxisPoles, GenPlant, HinfSolution, HinfsynOptions, RobustError};

const C: TimeDomain = TimeDomain::Continuous;

/// `first0, first1, …` for the first `total − last` signals, then `second0, …`.
fn names(total: usize, last: usize, first: &str, second: &str) -> Vec<String> {
    (0..total)
        .map(|i| match i.checked_sub(total - last) {
            Some(k) => format!("{second}{k}"),
            None => format!("{first}{i}"),
        })
        .collect()
}

/// The plant with inputs named w0.., u0.. and outputs z0.., y0...
fn plant(sys: Ss, nmeas: usize, ncon: usize) -> GenPlant {
    let (m, p) = (sys.ninputs(), sys.noutputs());
    let ins = names(m, ncon, "w", "u");
    let outs = names(p, nmeas, "z", "y");
    let sys = sys
        .with_input_names(&ins)
        .unwrap()
        .with_output_names(&outs)
        .unwrap();
    GenPlant::new(sys, nmeas, ncon).unwrap()
}

/// F_l(P, K) built by name with `Interconnect` (independent of `GenPlant::lower_lft`).
fn closed_loop(p: &GenPlant, k: &Ss) -> Ss {
    let mut ic = Interconnect::new();
    ic.add(p.system()).add(k);
    let w: Vec<&str> = p.w_names().iter().map(String::as_str).collect();
    let z: Vec<&str> = p.z_names().iter().map(String::as_str).collect();
    ic.build(&w, &z).unwrap()
}

/// Closed loop stable and ‖T_zw‖∞ ≤ γ (1 + 1e-6); returns the norm.
fn check_closed_loop(p: &GenPlant, sol: &HinfSolution) -> f64 {
    let cl = closed_loop(p, &sol.controller);
    assert!(
        cl.is_stable().unwrap(),
        "closed loop unstable: {:?}",
        cl.poles()
    );
    assert!(sol.diagnostics.closed_loop_stable);
    let norm = cl.hinf_norm().unwrap().value;
    assert!(
        norm <= sol.gamma * (1.0 + 1e-6),
        "||T_zw|| = {norm} > gamma = {}",
        sol.gamma
    );
    // the lft of the library agrees with the interconnection (a gross-error check: near-optimal
    // controllers have gains of 1e6 and more, so round-off in the evaluation is large)
    let cl2 = p.lower_lft(&sol.controller).unwrap();
    let s = teleop_lti::Complex64::new(0.1, 0.7);
    let (h1, h2) = (cl.eval(s).unwrap(), cl2.eval(s).unwrap());
    let scale = 1.0 + h1.norm_l2();
    let diff = (&h1 - &h2).norm_l2();
    assert!(
        diff <= 1e-4 * scale,
        "lft vs interconnect: {diff:e} (scale {scale:e})"
    );
    norm
}

fn mat(rows: &[&[f64]]) -> Vec<Vec<f64>> {
    rows.iter().map(|r| r.to_vec()).collect()
}

/// x' = a x + b1 w1 + b2 u, z = [c1 x; u], y = c2 x + d w2.
fn scalar(a: f64, b1: f64, b2: f64, c1: f64, c2: f64, d: f64) -> GenPlant {
    let sys = Ss::from_rows(
        &[vec![a]],
        &[vec![b1, 0.0, b2]],
        &[vec![c1], vec![0.0], vec![c2]],
        &mat(&[&[0.0, 0.0, 0.0], &[0.0, 0.0, 1.0], &[0.0, d, 0.0]]),
        C,
    )
    .unwrap();
    plant(sys, 1, 1)
}

#[test]
fn scalar_symmetric_problem_has_gamma_a_plus_sqrt_a2_plus_2() {
    // X = Y = (a + sqrt(a² + q))/q, q = 1 − γ⁻²; rho(XY) = γ² ⇔ γ² − 2aγ − 2 = 0.
    for a in [0.0, 1.0, 2.0, -0.3] {
        let p = scalar(a, 1.0, 1.0, 1.0, 1.0, 1.0);
        let sol = hinfsyn(&p, &HinfsynOptions::default()).unwrap();
        let want = a + (a * a + 2.0).sqrt();
        let g = sol.diagnostics.gamma_opt;
        assert!(
            (g - want).abs() <= 2e-6 * want,
            "a = {a}: gamma {g} vs {want}"
        );
        assert!(sol.diagnostics.gamma_lower < want && want <= g * (1.0 + 1e-12));
        assert!(
            (sol.gamma / g - 1.0 - 1e-4).abs() < 1e-12,
            "default backoff 1e-4"
        );
        check_closed_loop(&p, &sol);
        // X = Y at the optimum, both ⪰ 0
        assert!((sol.x[(0, 0)] - sol.y[(0, 0)]).abs() < 1e-6 * sol.x[(0, 0)]);
    }
}

/// Optimal γ of the scalar problem by the closed-form Riccati roots (independent of the crate):
/// X = (a + √(a² + q c1²))/q with q = b2² − b1²/γ² (X → c1²/(−2a) as q → 0 for a < 0),
/// Y likewise with r = c2²/d² − c1²/γ² and constant term b1²; feasible iff X, Y exist (the square root is real and
/// a − qX < 0), are ≥ 0 and XY < γ².
fn scalar_gamma_opt(a: f64, b1: f64, b2: f64, c1: f64, c2: f64, d: f64) -> f64 {
    let ric = |q: f64, c: f64| -> Option<f64> {
        let disc = a * a + q * c * c;
        if disc <= 0.0 {
            return None;
        }
        let x = if q.abs() < 1e-14 {
            if a < 0.0 {
                c * c / (-2.0 * a)
            } else {
                return None;
            }
        } else {
            (a + disc.sqrt()) / q
        };
        (x >= 0.0).then_some(x)
    };
    let feasible = |g: f64| -> bool {
        let x = ric(b2 * b2 - b1 * b1 / (g * g), c1);
        let y = ric((c2 / d).powi(2) - c1 * c1 / (g * g), b1);
        matches!((x, y), (Some(x), Some(y)) if x * y < g * g)
    };
    let (mut lo, mut hi) = (1e-6, 1e6);
    assert!(feasible(hi) && !feasible(lo));
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if feasible(mid) {
            hi = mid
        } else {
            lo = mid
        }
    }
    hi
}

#[test]
fn scalar_problems_match_the_closed_form_riccati_roots() {
    for &(a, b1, b2, c1, c2, d) in &[
        (1.0, 1.0, 1.0, 1.0, 1.0, 0.1),
        (-1.0, 2.0, 0.5, 1.0, 3.0, 1.0),
        (0.5, 0.3, 2.0, 4.0, 1.0, 0.5),
        (3.0, 1.0, 1.0, 1.0, 1.0, 2.0),
    ] {
        let p = scalar(a, b1, b2, c1, c2, d);
        let sol = hinfsyn(&p, &HinfsynOptions::default()).unwrap();
        let want = scalar_gamma_opt(a, b1, b2, c1, c2, d);
        let g = sol.diagnostics.gamma_opt;
        assert!(
            (g - want).abs() <= 2e-6 * want,
            "{a} {b1} {b2} {c1} {c2} {d}: gamma {g} vs {want}"
        );
        check_closed_loop(&p, &sol);
    }
}

#[test]
fn full_information_limit_approaches_the_state_feedback_gamma() {
    // With y = x + δ w2 and δ → 0 the measurement becomes the state (full information); for
    // x' = x + w1 + u, z = [x; u] the state-feedback optimum is γ_SF = 1 (X∞ exists iff
    // q = 1 − γ⁻² > 0, X = (1 + √(1 + q))/q is finite for every γ > 1, and Y∞ → 0).
    let mut last = f64::INFINITY;
    for delta in [1.0, 0.1, 1e-2, 1e-3] {
        let p = scalar(1.0, 1.0, 1.0, 1.0, 1.0, delta);
        let sol = hinfsyn(&p, &HinfsynOptions::default()).unwrap();
        let want = scalar_gamma_opt(1.0, 1.0, 1.0, 1.0, 1.0, delta);
        assert!((sol.diagnostics.gamma_opt - want).abs() <= 2e-6 * want);
        assert!(sol.gamma < last && sol.gamma > 1.0);
        last = sol.gamma;
        check_closed_loop(&p, &sol);
    }
    assert!(last < 1.01, "gamma at delta = 1e-3: {last}");
}

#[derive(Deserialize)]
struct RefCase {
    name: String,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
    nmeas: usize,
    ncon: usize,
    gamma: Option<f64>,
    cl_hinf_sb10fd: Option<f64>,
}

#[derive(Deserialize)]
struct RefDoc {
    cases: Vec<RefCase>,
}

fn reference() -> Vec<RefCase> {
    let text = include_str!("data/hinfsyn_reference.json");
    serde_json::from_str::<RefDoc>(text).unwrap().cases
}

fn ref_plant(c: &RefCase) -> GenPlant {
    let sys = Ss::from_rows(&c.a, &c.b, &c.c, &c.d, C).unwrap();
    plant(sys, c.nmeas, c.ncon)
}

#[test]
fn gamma_matches_slycot_sb10ad() {
    let mut compared = 0;
    for c in reference() {
        let p = ref_plant(&c);
        let sol =
            hinfsyn(&p, &HinfsynOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", c.name));
        let norm = check_closed_loop(&p, &sol);
        eprintln!(
            "{}: gamma_opt {} gamma {} closed loop {norm}; slycot gamma {:?}, SB10FD loop {:?}",
            c.name, sol.diagnostics.gamma_opt, sol.gamma, c.gamma, c.cl_hinf_sb10fd
        );
        let (Some(g), Some(cl)) = (c.gamma, c.cl_hinf_sb10fd) else {
            continue;
        };
        // slycot's gamma counts only when its own controller (SB10FD at gamma (1 + 1e-3))
        // achieves it; otherwise ours must beat what that controller achieved
        if cl > g * (1.0 + 1e-3) * (1.0 + 1e-6) {
            assert!(sol.gamma < cl, "{}: {} vs {cl}", c.name, sol.gamma);
            continue;
        }
        let ours = sol.diagnostics.gamma_opt;
        assert!(
            (ours - g).abs() <= 1e-5 * g,
            "{}: gamma_opt {ours} vs slycot {g}",
            c.name
        );
        // the controller's level (gamma_opt (1 + 1e-4)) is within 1e-3 as well
        assert!((sol.gamma - g).abs() <= 1e-3 * g);
        assert!(norm <= sol.gamma * (1.0 + 1e-6));
        compared += 1;
    }
    assert!(compared >= 6, "only {compared} cases compared with slycot");
}

#[test]
fn fixed_gamma_design_is_suboptimal_and_below_the_optimum_fails() {
    let c = &reference()[1]; // Skogestad mixed sensitivity
    let p = ref_plant(c);
    let opt = hinfsyn(&p, &HinfsynOptions::default()).unwrap();
    let mut o = HinfsynOptions::default();
    o.gamma = Some(1.5 * opt.gamma);
    let sub = hinfsyn(&p, &o).unwrap();
    assert_eq!(sub.gamma, 1.5 * opt.gamma);
    let norm = check_closed_loop(&p, &sub);
    assert!(norm > opt.gamma * (1.0 - 1e-4));
    o.gamma = Some(0.99 * opt.gamma);
    assert!(matches!(
        hinfsyn(&p, &o),
        Err(RobustError::HinfInfeasible { .. })
    ));
}

// ---- plants with integrators (seed 003's PHANTOM model, docs/seed-notes.md) ----

/// PHANTOM y-axis 1/(2.02e-5 s² + 6.46e-5 s) with inputs ["u"], outputs ["x"].
fn phantom() -> Ss {
    Tf::continuous(&[1.0], &[2.02e-5, 6.46e-5, 0.0])
        .unwrap()
        .to_ss()
        .unwrap()
        .with_input_names(&["u"])
        .unwrap()
        .with_output_names(&["x"])
        .unwrap()
}

/// S/KS mixed sensitivity around the PHANTOM: z1 = W1 e, z2 = 0.01 u, y = e = r − x.
fn phantom_mixsyn() -> GenPlant {
    let w1 = Tf::continuous(&[0.5, 5.0], &[1.0, 0.05])
        .unwrap()
        .to_ss()
        .unwrap()
        .with_input_names(&["e"])
        .unwrap()
        .with_output_names(&["z1"])
        .unwrap();
    let w2 = Ss::gain(Mat::from_fn(1, 1, |_, _| 0.01), C)
        .unwrap()
        .with_input_names(&["u"])
        .unwrap()
        .with_output_names(&["z2"])
        .unwrap();
    let mut ic = Interconnect::new();
    ic.add(&phantom())
        .add(&w1)
        .add(&w2)
        .sum("e", &["+r", "-x"])
        .unwrap();
    let sys = ic.build(&["r", "u"], &["z1", "z2", "e"]).unwrap();
    GenPlant::new(sys, 1, 1).unwrap()
}

#[test]
fn phantom_integrator_not_driven_by_w_is_an_axis_zero_and_the_shift_treats_it() {
    let p = phantom_mixsyn();
    match hinfsyn(&p, &HinfsynOptions::default()) {
        Err(RobustError::ImaginaryAxisZero {
            omega, plant_pole, ..
        }) => {
            assert!(omega.abs() < 1e-6, "omega = {omega}");
            assert!(plant_pole);
        }
        other => panic!("expected an imaginary-axis zero, got {other:?}"),
    }
    let mut o = HinfsynOptions::default();
    let eps = 1e-5;
    o.axis_poles = AxisPoles::Shift { epsilon: eps };
    let sol = hinfsyn(&p, &o).unwrap();
    let shift = sol.diagnostics.pole_shift.as_ref().unwrap();
    assert_eq!(shift.epsilon, eps);
    assert_eq!(shift.poles.len(), 1);
    assert!(shift.poles[0].norm() < 1e-9);
    // the controller designed on the shifted plant stabilises the real one, and the real
    // closed loop's norm (independently built and computed) is within 1 % of γ
    let cl = closed_loop(&p, &sol.controller);
    assert!(cl.is_stable().unwrap() && sol.diagnostics.closed_loop_stable);
    let norm = cl.hinf_norm().unwrap().value;
    assert!(
        norm <= sol.gamma * 1.01,
        "original plant: {norm} vs gamma {}",
        sol.gamma
    );
    let reported = sol.diagnostics.original_closed_loop_hinf.unwrap();
    assert!((reported - norm).abs() <= 1e-6 * norm);
    // a shift that is not small against the weight's pole at 0.05 is visibly worse on the real
    // plant, and the diagnostics say so
    o.axis_poles = AxisPoles::Shift { epsilon: 1e-2 };
    let coarse = hinfsyn(&p, &o).unwrap();
    let real = coarse.diagnostics.original_closed_loop_hinf.unwrap();
    let cl = closed_loop(&p, &coarse.controller);
    let indep = cl.hinf_norm().map(|h| h.value).unwrap_or(f64::INFINITY);
    assert!((real - indep).abs() <= 1e-6 * indep.min(1e300));
    assert!(real > 2.0 * coarse.gamma, "{real} vs {}", coarse.gamma);
}

#[test]
fn phantom_with_input_disturbance_needs_no_shift() {
    let c = reference()
        .into_iter()
        .find(|c| c.name == "phantom_input_disturbance")
        .unwrap();
    let p = ref_plant(&c);
    let sol = hinfsyn(&p, &HinfsynOptions::default()).unwrap();
    assert!(sol.diagnostics.pole_shift.is_none());
    check_closed_loop(&p, &sol);
    // the plant keeps its integrator
    assert!(p.system().poles().unwrap().iter().any(|z| z.norm() < 1e-9));
}

// ---- typed errors ----

#[test]
fn rank_deficient_d12_and_d21_are_named() {
    let p = scalar(1.0, 1.0, 1.0, 1.0, 1.0, 0.0);
    assert!(matches!(
        hinfsyn(&p, &HinfsynOptions::default()),
        Err(RobustError::D21RankDeficient {
            rows: 1,
            cols: 2,
            ..
        })
    ));
    // z = [x; 0·u]
    let sys = Ss::from_rows(
        &[vec![1.0]],
        &[vec![1.0, 0.0, 1.0]],
        &[vec![1.0], vec![0.0], vec![1.0]],
        &mat(&[&[0.0, 0.0, 0.0], &[0.0, 0.0, 0.0], &[0.0, 1.0, 0.0]]),
        C,
    )
    .unwrap();
    let e = hinfsyn(&plant(sys, 1, 1), &HinfsynOptions::default()).unwrap_err();
    assert!(matches!(
        e,
        RobustError::D12RankDeficient {
            rows: 2,
            cols: 1,
            ..
        }
    ));
    assert!(e.to_string().contains("D12"));
}

#[test]
fn unstabilisable_and_undetectable_modes_are_named() {
    // second state x2' = 2 x2 + w1, not driven by u
    let sys = Ss::from_rows(
        &[vec![-1.0, 0.0], vec![0.0, 2.0]],
        &[vec![1.0, 0.0, 1.0], vec![1.0, 0.0, 0.0]],
        &[vec![1.0, 1.0], vec![0.0, 0.0], vec![1.0, 1.0]],
        &mat(&[&[0.0, 0.0, 0.0], &[0.0, 0.0, 1.0], &[0.0, 1.0, 0.0]]),
        C,
    )
    .unwrap();
    match hinfsyn(&plant(sys, 1, 1), &HinfsynOptions::default()) {
        Err(RobustError::NotStabilisable { re, im }) => {
            assert!((re - 2.0).abs() < 1e-12 && im == 0.0)
        }
        other => panic!("{other:?}"),
    }
    // unstable mode not measured
    let sys = Ss::from_rows(
        &[vec![-1.0, 0.0], vec![0.0, 2.0]],
        &[vec![1.0, 0.0, 1.0], vec![1.0, 0.0, 1.0]],
        &[vec![1.0, 1.0], vec![0.0, 0.0], vec![1.0, 0.0]],
        &mat(&[&[0.0, 0.0, 0.0], &[0.0, 0.0, 1.0], &[0.0, 1.0, 0.0]]),
        C,
    )
    .unwrap();
    let e = hinfsyn(&plant(sys, 1, 1), &HinfsynOptions::default()).unwrap_err();
    assert!(matches!(e, RobustError::NotDetectable { .. }), "{e:?}");
    assert!(e.to_string().contains("not detectable"));
}

#[test]
fn imaginary_axis_zero_of_p12_reports_its_frequency() {
    // x1' = x2, x2' = −x1 − x2 + u + w1, z = 3 x1 − x2 + u, y = x1 + w2: with
    // (sI − A)⁻¹ B2 = [1; s]/(s² + s + 1), P12 = (3 − s)/(s² + s + 1) + 1 = (s² + 4)/(s² + s + 1),
    // zeros ±2j on the axis that are not plant poles
    let sys = Ss::from_rows(
        &[vec![0.0, 1.0], vec![-1.0, -1.0]],
        &[vec![0.0, 0.0, 0.0], vec![1.0, 0.0, 1.0]],
        &[vec![3.0, -1.0], vec![1.0, 0.0]],
        &mat(&[&[0.0, 0.0, 1.0], &[0.0, 1.0, 0.0]]),
        C,
    )
    .unwrap();
    match hinfsyn(&plant(sys, 1, 1), &HinfsynOptions::default()) {
        Err(RobustError::ImaginaryAxisZero {
            pencil,
            omega,
            plant_pole,
        }) => {
            assert!(pencil.contains("B2"), "{pencil}");
            assert!((omega - 2.0).abs() < 1e-6, "omega = {omega}");
            assert!(!plant_pole);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn no_solution_up_to_the_bound_and_bad_options() {
    let p = scalar(1.0, 1.0, 1.0, 1.0, 1.0, 1.0);
    let mut o = HinfsynOptions::default();
    o.gamma_max = 1.5; // the optimum is 1 + √3
    match hinfsyn(&p, &o) {
        Err(RobustError::NoHinfSolution { gamma_max, reason }) => {
            assert_eq!(gamma_max, 1.5);
            assert!(
                reason.contains("coupling") || reason.contains("Riccati"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    let mut o = HinfsynOptions::default();
    o.rel_tol = 0.0;
    assert!(matches!(hinfsyn(&p, &o), Err(RobustError::Invalid(_))));
    let mut o = HinfsynOptions::default();
    o.axis_poles = AxisPoles::Shift { epsilon: -1.0 };
    assert!(matches!(hinfsyn(&p, &o), Err(RobustError::Invalid(_))));
    // sampled plant
    let sys = p.system().clone();
    let d = Ss::new(
        sys.a().clone(),
        sys.b().clone(),
        sys.c().clone(),
        sys.d().clone(),
        TimeDomain::Discrete(0.1),
    )
    .unwrap();
    assert!(matches!(
        hinfsyn(&GenPlant::new(d, 1, 1).unwrap(), &HinfsynOptions::default()),
        Err(RobustError::Invalid(_))
    ));
}

// ---- random plants ----

fn random_plant(n: usize, vals: &[f64]) -> GenPlant {
    // w 2, u 1, z 2, y 1; D12 = [0; d12], D21 = [0 d21] plus couplings from vals
    let mut it = vals.iter().copied().cycle();
    let mut next = || it.next().unwrap();
    let a = Mat::from_fn(n, n, |_, _| next());
    let b = Mat::from_fn(n, 3, |_, _| next());
    let c = Mat::from_fn(3, n, |_, _| next());
    let mut d = Mat::from_fn(3, 3, |_, _| 0.3 * next());
    d[(1, 2)] = 1.0 + next().abs();
    d[(2, 1)] = 1.0 + next().abs();
    d[(2, 2)] = 0.0;
    plant(Ss::new(a, b, c, d, C).unwrap(), 1, 1)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn random_plants_closed_loop_is_stable_and_below_gamma(
        n in 1usize..5,
        vals in proptest::collection::vec(-2.0f64..2.0, 40),
    ) {
        let p = random_plant(n, &vals);
        match hinfsyn(&p, &HinfsynOptions::default()) {
            Ok(sol) => {
                check_closed_loop(&p, &sol);
                // just below the reported γ the problem is infeasible
                let mut o = HinfsynOptions::default();
                o.gamma = Some(sol.diagnostics.gamma_lower);
                prop_assert!(hinfsyn(&p, &o).is_err());
            }
            // random data may violate an assumption; that must be a typed error
            Err(RobustError::NotStabilisable { .. })
            | Err(RobustError::NotDetectable { .. })
            | Err(RobustError::ImaginaryAxisZero { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected error {e:?}"),
        }
    }
}

/// python-control's `hinfsyn` example (`examples/hinfsyn_unstable_lag.json`, `G = 1/(s − 1)`,
/// `z = u`, `y = w + G u`, optimum γ = 2) with z scaled by `a` and w by `b`: `z = a u`,
/// `y = b w + G u`, whose optimum is `γ = 2ab` (`T_zw = a b K S` for the same K).
fn unstable_lag(a: f64, b: f64) -> GenPlant {
    let sys = Ss::from_rows(
        &mat(&[&[1.0]]),
        &mat(&[&[0.0, 1.0]]),
        &mat(&[&[0.0], &[1.0]]),
        &mat(&[&[0.0, a], &[b, 0.0]]),
        C,
    )
    .unwrap();
    plant(sys, 1, 1)
}

/// Issue 14 class 5: a fixed γ far above the optimum failed as "R is singular" (the Riccati
/// weight γ²I − D1•ᵀD1• has condition γ²), and the optimum is covariant under scaling of z
/// and w over a wide range.
#[test]
fn hardening_class5_hinfsyn_large_gamma_and_scaled_plants() {
    let p = unstable_lag(1.0, 1.0);
    for g in [3.0, 1e5, 1e10, 1e100, 1e150] {
        let mut opts = HinfsynOptions::default();
        opts.gamma = Some(g);
        let sol = hinfsyn(&p, &opts).unwrap_or_else(|e| panic!("gamma {g}: {e}"));
        assert_eq!(sol.gamma, g);
        let n = check_closed_loop(&p, &sol);
        assert!(n < g, "gamma {g}: {n}");
    }
    // γ_opt = 2ab for z scaled by a and w by b
    for (a, b) in [
        (1e-4, 1.0),
        (1.0, 1e-4),
        (1e4, 1.0),
        (1.0, 1e4),
        (1e5, 1e-5),
        (1e-3, 1e-3),
    ] {
        let opts = HinfsynOptions::default();
        let p = unstable_lag(a, b);
        let sol = hinfsyn(&p, &opts).unwrap_or_else(|e| panic!("a {a} b {b}: {e}"));
        let want = 2.0 * a * b;
        let got = sol.diagnostics.gamma_opt;
        assert!(
            (got / want - 1.0).abs() < 1e-5,
            "a {a} b {b}: {got} vs {want}"
        );
        check_closed_loop(&p, &sol);
    }
}
