//! The QC procedure: synthesis certificates, monotonicity, feasibility types, sweeps with resume
//! and stop, the scenario parser.

use std::sync::atomic::AtomicBool;
use teleop_qc::case_study::{case_study_system_with, case_study_tdpo, Reading};
use teleop_qc::scenario::QcScenario;
use teleop_qc::sweep::{best, cell_path, normalised, run_sweep, Grid};
use teleop_qc::synthesis::{Analysis, HinfSynthesis, StaticDkSynthesis, Synthesis};
use teleop_qc::tdpo::{qc, trial, FeasibilityType, Measure, QcOptions};
use teleop_qc::{Betas, Config, Gears};

fn quick() -> QcOptions {
    let mut o = QcOptions::default();
    o.priority = vec![Measure::Force];
    o.rel_tol = 0.3;
    o
}

#[test]
fn mu_is_bounded_by_gamma_and_dk0_never_does_worse_than_hinf() {
    let p = case_study_system_with(&Reading::PLAIN)
        .plant(Config::FNone, Gears { nm: 2.0, ns: 4.0 })
        .unwrap();
    let g = p.scaled(&case_study_tdpo().betas()).unwrap();
    let an = Analysis::default();
    let sol = teleop_robust::hinfsyn(&g, &HinfSynthesis::default().options).unwrap();
    let (_, v) = HinfSynthesis::default()
        .synthesize(&g, p.blocks(), &an)
        .unwrap();
    // μ ≤ ‖T‖∞ < γ (D = I is one admissible scaling), and lower ≤ upper
    assert!(v.stable);
    assert!(
        v.mu <= sol.gamma * (1.0 + 1e-6),
        "{} vs {}",
        v.mu,
        sol.gamma
    );
    assert!(v.mu_lower <= v.mu * (1.0 + 1e-9));
    let (_, v0) = StaticDkSynthesis::default()
        .synthesize(&g, p.blocks(), &an)
        .unwrap();
    assert!(v0.mu <= v.mu * (1.0 + 1e-12), "{} vs {}", v0.mu, v.mu);
}

#[test]
fn feasibility_is_monotone_in_beta_and_types_follow_table_2() {
    let q = case_study_system_with(&Reading::PLAIN);
    let s = HinfSynthesis::default();
    let an = Analysis::default();
    let p = q.plant(Config::FBoth, Gears { nm: 2.0, ns: 4.0 }).unwrap();
    let t = case_study_tdpo().betas();
    let lo = trial(&p, &t, &s, &an).unwrap();
    let hi = trial(&p, &Betas { b1: 100.0, ..t }, &s, &an).unwrap();
    assert!(lo.feasible && !hi.feasible);
    assert!(hi.mu > lo.mu);
    // a tiny slave gear: the 1 mm position bound fails (0.3/0.1 = 3 mm encoder noise) but the
    // relaxed objective is met: type 2
    let p2 = q.plant(Config::FBoth, Gears { nm: 2.0, ns: 0.1 }).unwrap();
    let r = qc(&p2, &case_study_tdpo(), &s, &quick()).unwrap();
    assert_eq!(r.feasibility.kind, FeasibilityType::Relaxable);
    assert!(r.feasibility.mu_tdpo > 1.0 && r.feasibility.mu_relaxed.unwrap() <= 1.0);
    assert!(r.measures.is_empty());
    // demanding 100 % human-impedance uncertainty cannot be met even relaxed: type 3
    let mut hard = case_study_tdpo();
    hard.bzh = 3.0;
    let r3 = qc(&p, &hard, &s, &quick()).unwrap();
    assert_eq!(
        r3.feasibility.kind,
        FeasibilityType::Unstabilisable,
        "{r3:?}"
    );
    // the measure: a certified β* with an infeasible value just above
    let r1 = qc(&p, &case_study_tdpo(), &s, &quick()).unwrap();
    let m = r1.measure(Measure::Force).unwrap();
    assert!(m.bounded && m.beta_infeasible.unwrap() > m.beta);
    assert!(m.beta_infeasible.unwrap() / m.beta <= 1.3 + 1e-12);
    let check = trial(&p, &Betas { b1: m.beta, ..t }, &s, &an).unwrap();
    assert!(check.feasible || check.mu < 1.0 + 0.3, "{check:?}");
}

#[test]
fn sweep_resumes_from_its_files_and_stops_on_the_flag() {
    let dir = std::env::temp_dir().join(format!("teleop-qc-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let sys = case_study_system_with(&Reading::PLAIN);
    let tdpo = case_study_tdpo();
    let grid = Grid {
        configs: vec![Config::FBoth, Config::FMaster],
        nm: vec![2.0],
        ns: vec![4.0],
    };
    let s = HinfSynthesis::default();
    let o = quick();
    // stopped before anything starts: nothing computed, interrupted
    let stopped = AtomicBool::new(true);
    let r0 = run_sweep(&sys, &tdpo, &grid, &s, &o, Some(&dir), &stopped, &|_, _| {}).unwrap();
    assert!(r0.interrupted && r0.cells.is_empty());
    let go = AtomicBool::new(false);
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let r1 = run_sweep(&sys, &tdpo, &grid, &s, &o, Some(&dir), &go, &|_, n| {
        assert_eq!(n, 2);
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(calls.into_inner(), 2);
    assert!(!r1.interrupted && r1.loaded == 0 && r1.cells.len() == 2);
    assert!(cell_path(&dir, Config::FBoth, Gears { nm: 2.0, ns: 4.0 }).exists());
    // resumed, even with the stop flag set: loaded cells need no work
    let r2 = run_sweep(&sys, &tdpo, &grid, &s, &o, Some(&dir), &stopped, &|_, _| {}).unwrap();
    assert_eq!(r2.loaded, 2);
    // what is loaded is what was stored (serde_json's parser may round the last digit of a
    // float differently from the computation, so compare with the stored text re-read)
    let stored: Vec<teleop_qc::sweep::CellResult> =
        serde_json::from_str(&serde_json::to_string(&r1.cells).unwrap()).unwrap();
    assert_eq!(r2.cells, stored);
    // another TDPO has another fingerprint: recomputed, not loaded
    let mut other = tdpo;
    other.b2 = 0.5;
    let r3 = run_sweep(&sys, &other, &grid, &s, &o, Some(&dir), &go, &|_, _| {}).unwrap();
    assert_eq!(r3.loaded, 0);
    // summaries
    let b = best(&r1.cells, &grid.configs, Measure::Force);
    assert_eq!(b.len(), 2);
    assert!(b[0].q < b[1].q, "FBOTH beats FMASTER: {b:?}");
    let fboth = &r1.cells[0];
    assert_eq!(normalised(&r1.cells, fboth, Measure::Force), Some(1.0));
    assert!(normalised(&r1.cells, &r1.cells[1], Measure::Force).unwrap() > 1.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_example_scenario_is_the_case_study() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/qc_phantom.toml"
    ))
    .unwrap();
    let s = QcScenario::parse(&src).unwrap();
    assert_eq!(s.tdpo, case_study_tdpo());
    let cs = case_study_system_with(&Reading::PLAIN);
    let g = Gears { nm: 2.0, ns: 4.0 };
    let (a, b) = (
        s.system.plant(Config::FBoth, g).unwrap(),
        cs.plant(Config::FBoth, g).unwrap(),
    );
    for w in [0.5, 30.0, 900.0] {
        let x = num_complex::Complex64::new(0.0, w);
        let (ha, hb) = (
            a.unit().system().eval(x).unwrap(),
            b.unit().system().eval(x).unwrap(),
        );
        for i in 0..ha.nrows() {
            for j in 0..ha.ncols() {
                let d = (ha[(i, j)] - hb[(i, j)]).norm();
                assert!(d <= 1e-9 * (1.0 + hb[(i, j)].norm()), "({i}, {j}) at {w}");
            }
        }
    }
}

#[test]
fn scenario_errors_name_line_and_key() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/qc_phantom.toml"
    ))
    .unwrap();
    // a misspelt key in a transfer-function table is an error, not a static gain
    let typo = src.replacen("den = [2.02e-5", "dem = [2.02e-5", 1);
    assert_ne!(typo, src);
    let e = QcScenario::parse(&typo).unwrap_err();
    assert!(e.key.starts_with("master"), "{e}");
    assert!(e.line.is_some(), "{e}");
    let e = QcScenario::parse(&src.replace("beta2 = 1.0", "beta2 = \"one\"")).unwrap_err();
    assert_eq!(e.key, "tdpo.beta2");
    assert!(e.line.is_some());
    let e =
        QcScenario::parse(&src.replace("sensor = \"actuator\"", "sensor = \"motor\"")).unwrap_err();
    assert_eq!(e.key, "master.sensor");
    let e = QcScenario::parse(&src.replace("ns = [4.0]", "ns = [0.0]")).unwrap_err();
    assert_eq!(e.key, "grid.ns");
    let e = QcScenario::parse(&src.replace("\"FNONE\"]", "\"FALL\"]")).unwrap_err();
    assert_eq!(e.key, "grid.configs");
    let e = QcScenario::parse(&src.replace("priority = [\"force\"]", "priority = [\"speed\"]"))
        .unwrap_err();
    assert_eq!(e.key, "tdpo.priority");
    let bad_w = src.replace(
        "position = { num = [62.83185307179586], den = [1.0, 62.83185307179586] }",
        "position = { num = [1.0, 0.0], den = [1.0] }",
    );
    let e = QcScenario::parse(&bad_w).unwrap_err();
    assert_eq!(e.key, "weights.position");
    assert_eq!(
        e.line,
        src.lines()
            .position(|l| l.starts_with("position ="))
            .map(|i| i + 1)
    );
    let e = QcScenario::parse(&src.replace("den = [1.0, 31.41592653589793]", "den = [0.0]"))
        .unwrap_err();
    assert_eq!(e.key, "weights.human_force");
}

/// The example scenario with the geared reading's keys (docs/commands/qc.md) is the case study's
/// default system; bad placement values name their key.
#[test]
fn the_geared_reading_is_a_scenario_away() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/qc_phantom.toml"
    ))
    .unwrap();
    let keys = "uncertainty = { num = [0.006366197723675814, 0.2], den = [0.015915494309189534, \
                1.0] }\nuncertainty_at = \"actuator\"\nreflected_inertia = true\n\
                friction_at = \"actuator\"\n";
    let geared = src
        .replace("[master]\n", &format!("[master]\n{keys}"))
        .replace("[slave]\n", &format!("[slave]\n{keys}"));
    let s = QcScenario::parse(&geared).unwrap();
    let cs = teleop_qc::case_study::case_study_system();
    for (a, b) in [(&s.system.master, &cs.master), (&s.system.slave, &cs.slave)] {
        assert!(a.reflected_inertia && a.uncertainty_at_actuator && a.friction_at_actuator);
        assert!(a.sensor_at_actuator);
        let (wa, wb) = (
            a.uncertainty.as_ref().unwrap(),
            b.uncertainty.as_ref().unwrap(),
        );
        for w in [0.1, 31.4, 1e4] {
            let x = num_complex::Complex64::new(0.0, w);
            assert!((wa.eval(x) - wb.eval(x)).norm() < 1e-12);
        }
    }
    let g = Gears { nm: 0.4, ns: 6.0 };
    let (a, b) = (
        s.system.plant(Config::FNone, g).unwrap(),
        cs.plant(Config::FNone, g).unwrap(),
    );
    let x = num_complex::Complex64::new(0.0, 20.0);
    let (ha, hb) = (
        a.unit().system().eval(x).unwrap(),
        b.unit().system().eval(x).unwrap(),
    );
    assert_eq!(ha.nrows(), hb.nrows());
    for i in 0..ha.nrows() {
        for j in 0..ha.ncols() {
            assert!((ha[(i, j)] - hb[(i, j)]).norm() <= 1e-9 * (1.0 + hb[(i, j)].norm()));
        }
    }
    for (key, bad) in [
        ("master.uncertainty_at", "uncertainty_at = \"drive\""),
        ("master.friction_at", "friction_at = \"motor\""),
    ] {
        let line = bad.split(" =").next().unwrap();
        let src_bad = geared.replacen(&format!("{line} = \"actuator\""), bad, 1);
        assert_ne!(src_bad, geared);
        let e = QcScenario::parse(&src_bad).unwrap_err();
        assert_eq!(e.key, key, "{e}");
        assert!(e.line.is_some(), "{e}");
    }
    let e = QcScenario::parse(&geared.replacen(
        "reflected_inertia = true",
        "reflected_inertia = \"yes\"",
        1,
    ))
    .unwrap_err();
    assert!(e.key.contains("reflected_inertia"), "{e}");
}

/// Issue 14 class 7: a gear ratio listed twice would be the same cell, written to the same cell
/// file twice by the parallel sweep.
#[test]
fn hardening_class7_gear_ratios_are_distinct() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/qc_phantom.toml"
    ))
    .unwrap();
    assert!(QcScenario::parse(&src.replace("ns = [4.0]", "ns = [4.0, 8.0]")).is_ok());
    let e = QcScenario::parse(&src.replace("ns = [4.0]", "ns = [4.0, 8.0, 4.0]")).unwrap_err();
    assert_eq!(e.key, "grid.ns", "{e}");
    assert!(e.message.contains("listed twice"), "{e}");
}
