//! Probe readings of seed 003's case study on a few gear cells (a development tool: the table of
//! readings in docs/commands/qc.md was made with it). `--help` prints the flags.

const USAGE: &str = "\
qc_probe: Q_beta1 and the feasibility type of seed 003's case study on a few gear cells
usage: cargo run --release -p teleop-qc --example qc_probe -- [FLAGS]
  --unc                manipulator uncertainty 0.2 (s/10pi + 1)/(s/20pi + 1) on master and slave
  --unc-actuator       ... on the drive's force (default: on the net force)
  --unc-printed        ... with eq. (26) as printed, 0.2 (s/10pi + 1)(s/20pi + 1), made proper by
                       two poles at 1 kHz
  --reflected          end-point model P/N^2 (default: P at every gear ratio)
  --sensor-endpoint    encoders at the end point (default: behind the gear)
  --friction-endpoint  friction at the end point (default: behind the gear)
  --ef-actuator        force error N_m u_m - tau_e (default: tau_h - tau_e)
  --synth NAME         hinf, dk0 (default) or dk
  --tol TOL            relative bisection tolerance (default 0.05)
  --cells LIST         gear pairs NM,NS;NM,NS;... (default 0.1,0.4;2,4;10,0.4)
  --configs LIST       FSLAVE,FBOTH,FNONE,FMASTER (default all)
The geared reading of the case study is --unc --unc-actuator --reflected.";

use rayon::prelude::*;
use std::time::Instant;
use teleop_qc::case_study::{case_study_system_with, case_study_tdpo, Reading};
use teleop_qc::synthesis::by_name;
use teleop_qc::tdpo::{qc, Measure, QcOptions};
use teleop_qc::{Config, ForceError, Gears};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let has = |f: &str| args.iter().any(|a| a == f);
    if has("--help") || has("-h") {
        println!("{USAGE}");
        return;
    }
    let val = |f: &str| {
        args.iter()
            .position(|a| a == f)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let r = Reading {
        manipulator_uncertainty: has("--unc"),
        uncertainty_at_actuator: has("--unc-actuator"),
        sensor_at_actuator: !has("--sensor-endpoint"),
        friction_at_actuator: !has("--friction-endpoint"),
        reflected_inertia: has("--reflected"),
        force_error: if has("--ef-actuator") {
            ForceError::Actuator
        } else {
            ForceError::Human
        },
    };
    let synth = by_name(&val("--synth").unwrap_or_else(|| "dk0".into())).expect("synthesis");
    let cells: Vec<(f64, f64)> = val("--cells")
        .unwrap_or_else(|| "0.1,0.4;2,4;10,0.4".into())
        .split(';')
        .map(|c| {
            let v: Vec<f64> = c.split(',').map(|x| x.trim().parse().unwrap()).collect();
            (v[0], v[1])
        })
        .collect();
    let configs: Vec<Config> = val("--configs")
        .map(|s| s.split(',').map(|c| Config::parse(c).unwrap()).collect())
        .unwrap_or_else(|| Config::ALL.to_vec());
    let mut opts = QcOptions::default();
    opts.priority = vec![Measure::Force];
    opts.rel_tol = val("--tol").map(|t| t.parse().unwrap()).unwrap_or(0.05);
    let mut sys = case_study_system_with(&r);
    if has("--unc-printed") {
        let wc = 2.0 * std::f64::consts::PI * 1000.0;
        let (a, b) = (
            1.0 / (10.0 * std::f64::consts::PI),
            1.0 / (20.0 * std::f64::consts::PI),
        );
        let w = teleop_lti::Tf::continuous(
            &[0.2 * a * b, 0.2 * (a + b), 0.2],
            &[1.0 / (wc * wc), 2.0 / wc, 1.0],
        )
        .expect("a proper weight");
        sys.master.uncertainty = Some(w.clone());
        sys.slave.uncertainty = Some(w);
    }
    let tdpo = case_study_tdpo();
    println!("reading {r:?} synthesis {}", synth.name());
    let jobs: Vec<(Config, (f64, f64))> = configs
        .iter()
        .flat_map(|&c| cells.iter().map(move |&g| (c, g)))
        .collect();
    let t = Instant::now();
    let out: Vec<String> = jobs
        .par_iter()
        .map(|&(c, (nm, ns))| {
            let t0 = Instant::now();
            let res = sys
                .plant(c, Gears { nm, ns })
                .and_then(|p| qc(&p, &tdpo, synth.as_ref(), &opts));
            match res {
                Ok(q) => format!(
                    "{:8} ({:>4}, {:>4})  type {}  mu' {:8.4}  Q_b1 {:>10}  [{} evals, {:.1} s]",
                    c.name(),
                    nm,
                    ns,
                    q.feasibility.kind.number(),
                    q.feasibility.mu_tdpo,
                    q.measure(Measure::Force)
                        .map(|m| format!("{:.4}", m.q))
                        .unwrap_or_else(|| "-".into()),
                    q.evaluations,
                    t0.elapsed().as_secs_f64()
                ),
                Err(e) => format!("{:8} ({nm}, {ns}) error {e}", c.name()),
            }
        })
        .collect();
    for l in out {
        println!("{l}");
    }
    println!("total {:.1} s", t.elapsed().as_secs_f64());
}
