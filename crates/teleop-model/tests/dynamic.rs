//! Complex dynamic uncertainty on scenario models (issue 5 Deliver 1): the margins against the
//! small-gain theorem (an independent H∞ norm) and an exhaustive search over a real parameter
//! and the complex disc, and the scenario syntax's errors.

use teleop_lti::{Complex64 as C, DelayInterconnect};
use teleop_model::closed_loop::operator_block;
use teleop_model::human::law::gain_block;
use teleop_model::scenario::{log_grid, Scenario};
use teleop_model::uncertain::{
    margin_table, scenario_robstab_dynamic, uncertain_loop_dynamic, MarginSelection,
};
use teleop_model::uncertainty::{uncertain_dynamics, uncertain_parameters};
use teleop_model::{HumanArchitecture, HumanTeleop};
use teleop_robust::dynamic::constant_weight;
use teleop_robust::{RobStabOptions, UncertainDynamic, UncertainReal};

fn source(name: &str) -> String {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).unwrap()
}

fn example(name: &str) -> Scenario {
    Scenario::parse(&source(name)).unwrap()
}

/// Both ends of the bracket within `tol` (relative) of the exact margin `want`.
fn assert_near(k: &teleop_robust::RobStab, want: f64, tol: f64) {
    for (what, v) in [("k_lower", k.k_lower), ("k_upper", k.k_upper)] {
        assert!((v - want).abs() < tol * want, "{what} = {v} vs {want}");
    }
}

/// One multiplicative block on Z_e alone: the margin is 1/‖W T‖∞ (small-gain theorem), with
/// T computed here from the architecture's own diagram: the force injected at the environment
/// f_n = −(Ẑ_e v_n + w) to the environment's output Ẑ_e v_n, whose H∞ norm is taken by
/// `Ss::hinf_norm`.
#[test]
fn one_multiplicative_block_has_the_small_gain_margin() {
    let s = example("human_pfpf.toml");
    let n = s.novice.unwrap();
    let e = s.environment.unwrap();
    let arch: HumanArchitecture = s.architecture.parse().unwrap();
    let sys = HumanTeleop::new(arch, n, s.gains.unwrap().to_gains(), None, 0.0).unwrap();
    let mut ic: DelayInterconnect = sys.diagram().unwrap();
    ic.add(&operator_block(&s.operator.unwrap()).unwrap());
    ic.add(&gain_block("env_y0", &[("x_n", e.k_e), ("v_n", e.b_e)]).unwrap());
    ic.sum("f_n", &["-env_y0", "-w"]).unwrap();
    let t = ic.build(&["w", "x_o_star"], &["env_y0"]).unwrap();
    assert_eq!(t.ndelays(), 0);
    let t = t.inner().select(&[0], &[0]).unwrap();
    let norm = t.hinf_norm().unwrap();
    for w in [0.5, 0.25] {
        let b = UncertainDynamic::new("env", "environment", constant_weight(w).unwrap()).unwrap();
        let r = scenario_robstab_dynamic(&s, &[], &[b], &RobStabOptions::default()).unwrap();
        let want = 1.0 / (w * norm.value);
        let k = &r.result;
        assert!(k.k_lower <= k.k_upper * (1.0 + 1e-12));
        assert_near(k, want, 1e-3);
        let wc = k.critical_frequency.unwrap();
        assert!(
            (wc - norm.peak_frequency).abs() < 1e-2 * wc,
            "{wc} vs {norm:?}"
        );
        // Δ(s) is an all-pass of gain k_upper, verified by a root on the axis at ω_c
        assert_eq!(r.dynamic_delta.len(), 1);
        assert!((r.dynamic_delta[0].gain - k.k_upper).abs() < 1e-12);
        let v = k.verification.as_ref().unwrap();
        assert!(v.error.is_none() && v.distance < 1e-8, "{v:?}");
        assert_eq!(v.unstable_beyond, Some(true));
    }
}

/// One real parameter (k_e ± 60 %) and one complex block (50 % on Z_e): at each ω of a dense
/// grid and each δ of a dense grid, det(I − M diag(δ, c)) = 0 is linear in c,
/// c = (1 − m₁₁δ)/(m₂₂(1 − m₁₁δ) + m₁₂m₂₁δ), and the scale needed is max(|δ|, |c|); its
/// minimum over the grids must lie in [k_lower, k_upper] up to the grid resolution.
#[test]
fn a_real_and_a_complex_block_agree_with_exhaustive_search() {
    let s = example("human_pfpf.toml");
    let p = UncertainReal::percent("k_e", 10.0, 60.0).unwrap();
    let b = UncertainDynamic::new("env", "environment", constant_weight(0.5).unwrap()).unwrap();
    let r = scenario_robstab_dynamic(
        &s,
        std::slice::from_ref(&p),
        std::slice::from_ref(&b),
        &RobStabOptions::default(),
    )
    .unwrap();
    let k = &r.result;
    let sys = uncertain_loop_dynamic(&s, &[p], &[b], None).unwrap();
    let mut grid = log_grid(0.05, 50.0, 1500);
    let wc = k.critical_frequency.unwrap();
    grid.extend((0..201).map(|i| wc * (0.98 + 0.04 * i as f64 / 200.0)));
    let kmax = 1.5 * k.k_upper;
    let mut best = f64::INFINITY;
    for &w in &grid {
        let m = sys.eval(C::new(0.0, w)).unwrap();
        let (m11, m12, m21, m22) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
        for i in 0..=2000 {
            let d = -kmax + 2.0 * kmax * i as f64 / 2000.0;
            let a = C::new(1.0, 0.0) - m11 * d;
            let den = m22 * a + m12 * m21 * d;
            if den.norm() == 0.0 {
                continue;
            }
            best = best.min(d.abs().max((a / den).norm()));
        }
    }
    assert!(k.k_lower <= best * (1.0 + 1e-9), "{} > {best}", k.k_lower);
    assert!(best <= k.k_upper * (1.0 + 5e-3), "{best} vs {}", k.k_upper);
    assert!(k.relative_gap() < 0.03, "{k:?}");
    let v = k.verification.as_ref().unwrap();
    assert!(v.error.is_none() && v.distance < 1e-6, "{v:?}");
}

/// The example: every margin bracketed, verified where a perturbation was found, and fast.
#[test]
fn the_example_table_has_dynamic_rows() {
    let s = example("human_pfpf_dynamic.toml");
    assert_eq!(uncertain_parameters(&s).unwrap().len(), 2);
    let d = uncertain_dynamics(&s).unwrap();
    assert_eq!(
        d.iter()
            .map(|b| (b.name.as_str(), b.repeat))
            .collect::<Vec<_>>(),
        [("nov", 2), ("env", 1)]
    );
    let t = margin_table(&s, &MarginSelection::Table, &RobStabOptions::default()).unwrap();
    let labels: Vec<&str> = t.group_margins.iter().map(|m| m.label.as_str()).collect();
    assert_eq!(labels, ["operator", "novice", "dynamic", "all"]);
    let singles: Vec<&str> = t.single_margins.iter().map(|m| m.label.as_str()).collect();
    assert_eq!(singles, ["b_n", "m_o", "nov", "env"]);
    for m in t.group_margins.iter().chain(&t.single_margins) {
        let r = &m.result;
        assert!(r.k_lower <= r.k_upper * (1.0 + 1e-9), "{}: {r:?}", m.label);
        if !m.dynamic.is_empty() {
            assert!(r.relative_gap() < 0.02, "{}: {r:?}", m.label);
            assert_eq!(m.dynamic_delta.len(), m.dynamic.len());
            let v = r.verification.as_ref().unwrap();
            assert!(v.distance < 1e-8, "{}: {v:?}", m.label);
        }
    }
    // the all-uncertain margin is at most each group's
    let all = t.group_margins.last().unwrap().result.k_lower;
    for m in &t.group_margins {
        assert!(all <= m.result.k_upper * (1.0 + 1e-9), "{}", m.label);
    }
}

fn bad(replace: (&str, &str)) -> teleop_model::ScenarioError {
    let src = source("human_pfpf_dynamic.toml");
    assert!(src.contains(replace.0), "{}", replace.0);
    Scenario::parse(&src.replace(replace.0, replace.1)).unwrap_err()
}

#[test]
fn bad_dynamic_blocks_name_the_line_and_the_key() {
    let src = source("human_pfpf_dynamic.toml");
    let line_of = |pat: &str| src.lines().position(|l| l.starts_with(pat)).unwrap() + 1;
    let e = bad(("on = \"environment\"", "on = \"wall\""));
    assert_eq!(e.key, "uncertainty.dynamic.env.on", "{e}");
    assert_eq!(e.line, Some(line_of("on = \"environment\"")), "{e}");
    assert!(e.message.contains("novice"), "{e}");
    let e = bad(("kind = \"multiplicative\"", "kind = \"sideways\""));
    assert_eq!(e.key, "uncertainty.dynamic.env.kind", "{e}");
    assert!(e.message.contains("inverse_multiplicative"), "{e}");
    // additive needs the transfer's input: available on Z_e, not on the operator's body
    let src_add = src.replace("kind = \"multiplicative\"", "kind = \"additive\"");
    let s = Scenario::parse(&src_add).unwrap();
    assert_eq!(
        uncertain_dynamics(&s).unwrap()[1].kind,
        teleop_robust::DynamicKind::Additive
    );
    let e =
        Scenario::parse(&src_add.replace("on = \"environment\"", "on = \"operator\"")).unwrap_err();
    assert!(e.message.contains("not available on operator"), "{e}");
    let e = bad(("weight = 0.5", "weight = { num = [1.0, 0.0], den = [1.0] }"));
    assert_eq!(e.key, "uncertainty.dynamic.env.weight", "{e}");
    assert_eq!(e.line, Some(line_of("weight = 0.5")), "{e}");
    assert!(e.message.contains("improper"), "{e}");
    let e = bad((
        "weight = 0.5",
        "weight = { num = [1.0], den = [1.0, -2.0] }",
    ));
    assert!(e.message.contains("not stable"), "{e}");
    let e = bad(("weight = 0.5", "weight = { num = [nan], den = [1.0, 2.0] }"));
    assert_eq!(e.key, "uncertainty.dynamic.env.weight", "{e}");
    let e = bad(("weight = 0.5", "weight = -0.5"));
    assert!(e.message.contains("> 0"), "{e}");
    let e = bad(("weight = 0.5", "weight = { num = [1.0], low = 0.1 }"));
    assert!(e.message.contains("exactly"), "{e}");
    let e = bad(("high = 0.4", "high = 0.5"));
    assert_eq!(e.key, "uncertainty.dynamic.nov.weight", "{e}");
    assert!(e.message.contains("0.4"), "{e}");
    let e = bad(("weight = 0.5", "weight = 0.5\ngain = 2"));
    assert!(e.message.contains("gain"), "{e}");
    assert!(e.line.is_some(), "{e}");
    let e = bad(("on = \"novice\"", "on = \"environment\""));
    assert!(e.message.contains("already"), "{e}");
    let e = bad(("[uncertainty.dynamic.env]", "[uncertainty.dynamic.k_e]"));
    assert!(e.message.contains("parameter"), "{e}");
    let e = bad(("weight = { low", "wieght = { low"));
    assert!(e.message.contains("wieght"), "{e}");
    // a robot target in a human scenario
    let e = bad(("on = \"environment\"", "on = \"slave\""));
    assert!(e.message.contains("not a transfer"), "{e}");
    // only dynamic blocks, no real parameters: fine
    let src2 = src
        .replace("m_o = { percent = 10 }", "")
        .replace("b_n = { percent = 10 }", "");
    let s = Scenario::parse(&src2).unwrap();
    assert!(uncertain_parameters(&s).unwrap().is_empty());
}

/// The robot kind: 50 % on the PEB slave's environment and 30 % on the slave device, each
/// alone and together, bracketed tightly and verified by a root on the axis.
#[test]
fn robot_dynamic_blocks_are_bracketed_and_verified() {
    let s = example("robot_peb.toml");
    let env = UncertainDynamic::new("env", "environment", constant_weight(0.5).unwrap()).unwrap();
    let dev = UncertainDynamic::new("dev", "slave", constant_weight(0.3).unwrap()).unwrap();
    let mut opts = RobStabOptions::default();
    opts.grid = log_grid(1e-2, 1e3, 60);
    let mut ks = Vec::new();
    for blocks in [vec![env.clone()], vec![dev.clone()], vec![dev, env]] {
        let r = scenario_robstab_dynamic(&s, &[], &blocks, &opts).unwrap();
        let k = &r.result;
        assert!(k.k_lower <= k.k_upper * (1.0 + 1e-12), "{k:?}");
        assert!(k.relative_gap() < 0.02, "{k:?}");
        let v = k.verification.as_ref().unwrap();
        assert!(v.error.is_none() && v.distance < 1e-6, "{v:?}");
        ks.push(k.k_upper);
    }
    // together the loop tolerates no more than either alone
    assert!(
        ks[2] <= ks[0] * (1.0 + 1e-9) && ks[2] <= ks[1] * (1.0 + 1e-9),
        "{ks:?}"
    );
}

/// The novice's block acts on x_n and v_n with one scalar Δ: a repeated complex scalar, whose
/// μ is the spectral radius of M (Packard & Doyle 1993, §3.2); so the margin must be
/// 1/sup_ω ρ(M(jω)), here on a dense grid with the eigenvalues of the 2 × 2 M.
#[test]
fn the_repeated_novice_block_has_the_spectral_radius_margin() {
    let s = example("human_pfpf_delay.toml");
    let w = teleop_robust::dynamic::shelf_weight(0.1, 0.4, [1.0, 4.0]).unwrap();
    let b = UncertainDynamic::new("nov", "novice", w)
        .unwrap()
        .with_repeat(2);
    let r = scenario_robstab_dynamic(
        &s,
        &[],
        std::slice::from_ref(&b),
        &RobStabOptions::default(),
    )
    .unwrap();
    let sys = uncertain_loop_dynamic(&s, &[], &[b], None).unwrap();
    let mut rho_max = 0.0f64;
    let wc = r.result.critical_frequency.unwrap();
    let mut grid = log_grid(1e-2, 1e3, 3000);
    grid.extend((0..401).map(|i| wc * (0.99 + 0.02 * i as f64 / 400.0)));
    for &w in &grid {
        let m = sys.eval(C::new(0.0, w)).unwrap();
        // eigenvalues of [[a, b], [c, d]]: (a + d)/2 ± sqrt(((a − d)/2)² + bc)
        let (a, bb, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
        let h = (a + d) * 0.5;
        let q = (((a - d) * 0.5).powi(2) + bb * c).sqrt();
        rho_max = rho_max.max((h + q).norm()).max((h - q).norm());
    }
    let want = 1.0 / rho_max;
    let k = &r.result;
    assert!(k.k_lower <= want * (1.0 + 1e-9), "{} vs {want}", k.k_lower);
    assert_near(k, want, 3e-3);
    assert!(k.verification.as_ref().unwrap().distance < 1e-6);
}
