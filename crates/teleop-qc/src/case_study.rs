//! The case study of seed 003 §IV: the PHANTOM y-axis as master and slave, Table III's human,
//! environment, weights and TDPO, gear ratios 0.1–10, the four sensory configurations.
//!
//! Units are the paper's: N, mm, s (Table III's impedances are in N/mm — a 1.51 N/mm finger and a
//! 0.35 N/mm silicone gel —, the position noise is 0.3 mm and the position bound 1 mm ↔ β′₂ = 1).
//! With docs/seed-notes.md's correction, friction is `W_d1 = W_d3 = 0.04` N and the position noise
//! `W_d2 = W_d4 = 0.3` mm.
//!
//! Figs 1–4 are not in the paper's text, so where the gear, the encoder, the friction and the
//! manipulator uncertainty sit is a reading ([`Reading`]). The default, [`Reading::GEARED`],
//! takes the PHANTOM as the unit-gear-ratio reference of a motor-driven mechanism (its inertia
//! reflected through the gear as `N²`, encoder and friction on the motor) and gives it §V's
//! 20 %/40 % manipulator uncertainty on the drive — Table III lists none, but §II-A models the
//! manipulators always by eqs. (1)–(2). [`Reading::PLAIN`] (no manipulator uncertainty, the same
//! end-point model at every gear ratio) is the first implementation's; docs/commands/qc.md
//! tabulates both and the other readings tried against the paper.

use crate::error::Result;
use crate::model::{Config, ForceError, Impedance, Manipulator, QcSystem};
use crate::sweep::{best, run_sweep, Best, Grid, SweepOutcome};
use crate::synthesis::Synthesis;
use crate::tdpo::{Measure, QcOptions, Tdpo};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use teleop_lti::Tf;

fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::continuous(num, den).expect("the case study's transfer functions are valid")
}

/// The PHANTOM y-axis, `P = 1/(2.02e-5 s² + 6.46e-5 s)` mm/N (seed 003 §IV-A, [27], [28]).
pub fn phantom() -> Tf {
    tf(&[1.0], &[2.02e-5, 6.46e-5, 0.0])
}

/// §V's manipulator uncertainty, "20 % under 5 Hz and 40 % above 10 Hz" (seed 003 eq. (26)):
/// `W_p = 0.2 (s/(10π) + 1) / (s/(20π) + 1)`. Eq. (26) as printed is the product
/// `0.2 (s/(10π) + 1)(s/(20π) + 1)`, which grows as `s²` (4000 % at 100 Hz, and improper); only
/// the ratio — a lead from 0.2 at low frequency to 0.4 at high frequency, corner frequencies
/// 5 Hz and 10 Hz — matches the sentence that introduces it.
pub fn manipulator_uncertainty() -> Tf {
    tf(&[0.2 / (10.0 * PI), 0.2], &[1.0 / (20.0 * PI), 1.0])
}

/// Which reading of seed 003's Fig. 3 (not in the paper's text) the case study uses: where the
/// gear, the encoder, the friction and the manipulator uncertainty sit, and which force error
/// is weighed. Each choice is a field of [`Manipulator`] or [`QcSystem`]; docs/commands/qc.md
/// tabulates what each reading gives against the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Reading {
    /// Manipulator uncertainty [`manipulator_uncertainty`] on master and slave (§II-A: the
    /// framework always models the manipulators with eqs. (1)–(2)); `false`: none (Table III
    /// lists none).
    pub manipulator_uncertainty: bool,
    /// [`Manipulator::uncertainty_at_actuator`].
    pub uncertainty_at_actuator: bool,
    /// [`Manipulator::sensor_at_actuator`].
    pub sensor_at_actuator: bool,
    /// [`Manipulator::friction_at_actuator`].
    pub friction_at_actuator: bool,
    /// [`Manipulator::reflected_inertia`].
    pub reflected_inertia: bool,
    /// [`QcSystem::force_error`].
    pub force_error: ForceError,
}

impl Reading {
    /// The default reading ("geared"): the PHANTOM model is the unit-gear-ratio reference of a
    /// motor-driven mechanism (§IV-A), so at gear ratio `N` its inertia and damping reach the end
    /// point as `P̂/N²`, the encoder on the motor resolves `0.3/N` mm, the motor's friction is
    /// `0.04 N` N there, and the drive carries §V's manipulator uncertainty
    /// ([`manipulator_uncertainty`]) on the actuator's force — §V identifies `P_m` from the
    /// control input, so its input-multiplicative uncertainty multiplies that input. The force
    /// error is `τ_h − τ_e` (eq. (12)).
    pub const GEARED: Reading = Reading {
        manipulator_uncertainty: true,
        uncertainty_at_actuator: true,
        sensor_at_actuator: true,
        friction_at_actuator: true,
        reflected_inertia: true,
        force_error: ForceError::Human,
    };

    /// The reading of the first implementation: no manipulator uncertainty, `P̂` the end-point
    /// model at every gear ratio, encoder and friction behind the gear, `e_f = τ_h − τ_e`.
    pub const PLAIN: Reading = Reading {
        manipulator_uncertainty: false,
        uncertainty_at_actuator: false,
        sensor_at_actuator: true,
        friction_at_actuator: true,
        reflected_inertia: false,
        force_error: ForceError::Human,
    };
}

impl Default for Reading {
    fn default() -> Self {
        Reading::GEARED
    }
}

impl Reading {
    /// The named readings: `"geared"` ([`Reading::GEARED`], the default) and `"plain"`
    /// ([`Reading::PLAIN`]).
    pub const NAMES: [&'static str; 2] = ["geared", "plain"];

    /// The reading of a name in [`Reading::NAMES`].
    pub fn by_name(name: &str) -> Option<Reading> {
        match name {
            "geared" => Some(Reading::GEARED),
            "plain" => Some(Reading::PLAIN),
            _ => None,
        }
    }
}

fn device(r: &Reading) -> Manipulator {
    Manipulator {
        plant: phantom(),
        uncertainty: r.manipulator_uncertainty.then(manipulator_uncertainty),
        friction: tf(&[0.04], &[1.0]),
        position_noise: tf(&[0.3], &[1.0]),
        force_noise: tf(&[1.0 / 40.0], &[1.0]),
        control_weight: tf(&[1.0 / 100.0], &[1.0]),
        sensor_at_actuator: r.sensor_at_actuator,
        friction_at_actuator: r.friction_at_actuator,
        uncertainty_at_actuator: r.uncertainty_at_actuator,
        reflected_inertia: r.reflected_inertia,
    }
}

/// The system of seed 003 Table III (silicone gel environment) in the default reading
/// ([`Reading::GEARED`]).
pub fn case_study_system() -> QcSystem {
    case_study_system_with(&Reading::default())
}

/// The system of seed 003 Table III (silicone gel environment) in reading `r`.
pub fn case_study_system_with(r: &Reading) -> QcSystem {
    QcSystem {
        master: device(r),
        slave: device(r),
        // Z_h = 1.51 (0.05e-3 s² + 0.0219 s + 1), uncertainty shape 1
        human: Impedance {
            nominal: tf(&[1.51 * 0.05e-3, 1.51 * 0.0219, 1.51], &[1.0]),
            uncertainty: tf(&[1.0], &[1.0]),
        },
        // Z_e = 0.35 (0.05 s + 1)
        environment: Impedance {
            nominal: tf(&[0.35 * 0.05, 0.35], &[1.0]),
            uncertainty: tf(&[1.0], &[1.0]),
        },
        // W_τh = 5 · 10π/(s + 10π): at most 5 N below 5 Hz
        human_force: tf(&[5.0 * 10.0 * PI], &[1.0, 10.0 * PI]),
        // W̃1 = 200π/(s + 200π) (1 N under 100 Hz), W̃2 = 20π/(s + 20π) (1 mm under 10 Hz)
        force_weight: tf(&[200.0 * PI], &[1.0, 200.0 * PI]),
        position_weight: tf(&[20.0 * PI], &[1.0, 20.0 * PI]),
        force_error: r.force_error,
    }
}

/// Table III's TDPO: β′₁ = 1, β′₂ = 1, β′_zh = 0.1, β′_ze = 0.5.
pub fn case_study_tdpo() -> Tdpo {
    Tdpo {
        b1: 1.0,
        b2: 1.0,
        bzh: 0.1,
        bze: 0.5,
    }
}

/// The gear ratios of Figs 6–9: ten values from 0.1 to 10 (0.1, 0.2, 0.3, 0.4, 0.6, 1, 2, 4, 6, 10,
/// which contain every ratio the paper quotes: 0.1, 0.3, 0.4, 0.6, 2, 4, 6, 10).
pub fn case_study_gears() -> Vec<f64> {
    vec![0.1, 0.2, 0.3, 0.4, 0.6, 1.0, 2.0, 4.0, 6.0, 10.0]
}

/// The configurations of the case study, in the paper's order.
pub fn case_study_configs() -> Vec<Config> {
    Config::ALL.to_vec()
}

/// The full grid of Figs 6–9: the four configurations × [`case_study_gears`]².
pub fn case_study_grid() -> Grid {
    Grid {
        configs: case_study_configs(),
        nm: case_study_gears(),
        ns: case_study_gears(),
    }
}

/// The paper's best force-tracking errors `1/β₁*` (N) and where they occur (§IV-C, with
/// docs/seed-notes.md): FBOTH 0.02 at (0.1, 0.4), FMASTER 0.62 at (0.1, 0.4), FSLAVE 0.744 and FNONE
/// 0.853 at (2, 4).
pub const PAPER_BEST_FORCE: [(Config, f64, f64, f64); 4] = [
    (Config::FBoth, 0.02, 0.1, 0.4),
    (Config::FMaster, 0.62, 0.1, 0.4),
    (Config::FSlave, 0.744, 2.0, 4.0),
    (Config::FNone, 0.853, 2.0, 4.0),
];

/// What the case study found.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseStudyReport {
    /// Every cell.
    pub outcome: SweepOutcome,
    /// The best force-tracking error per configuration (FSLAVE, FBOTH, FNONE, FMASTER order,
    /// configurations without a type-1 cell left out).
    pub best_force: Vec<Best>,
    /// Wall time, s.
    pub seconds: f64,
}

/// Seed 003 §IV: the QC of [`case_study_system_with`] `reading` with [`case_study_tdpo`] on `grid` (use
/// [`case_study_grid`] for the paper's), priority force then position, by `synth`; cells saved
/// to and resumed from `out`; `stop` and `progress` as in [`run_sweep`].
#[allow(clippy::too_many_arguments)]
pub fn qc_case_study(
    reading: &Reading,
    grid: &Grid,
    synth: &dyn Synthesis,
    opts: &QcOptions,
    out: Option<&Path>,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<CaseStudyReport> {
    let t = Instant::now();
    let outcome = run_sweep(
        &case_study_system_with(reading),
        &case_study_tdpo(),
        grid,
        synth,
        opts,
        out,
        stop,
        progress,
    )?;
    let best_force = best(&outcome.cells, &grid.configs, Measure::Force);
    Ok(CaseStudyReport {
        outcome,
        best_force,
        seconds: t.elapsed().as_secs_f64(),
    })
}
