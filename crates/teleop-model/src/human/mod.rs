//! Human teleoperation (seed 000): an expert operator at a haptic device guides a novice who
//! follows a virtual tool in a mixed-reality headset.
//!
//! Each architecture is one named-signal diagram ([`law`] for the general law of eqs (7)–(12)
//! and its cases PP, PF, PFP, PFPF; [`model_mediated`] for M, MP, MFP); everything else — the
//! two-port, the hybrid matrix, the closed loop with the operator and the environment
//! ([`crate::closed_loop`]) — is derived from that diagram by the interconnection machinery of
//! `teleop-lti`, with exact delays.
//!
//! ## The two-port
//! [`HumanTeleop::two_port`] is the diagram closed between its two ports, a
//! [`DelaySs`] with inputs `["v_o", "f_n"]` (operator velocity ẋ_o, m/s; novice/environment
//! force f_n, N) and outputs `["f_h", "v_n"]` (haptic-device force on the operator, N; novice
//! velocity ẋ_n, m/s). Its transfer matrix `G` is the hybrid matrix of seed 000 eq. (14),
//! `[f_h; −ẋ_n] = H [ẋ_o; f_n]`, up to the sign of the second row:
//! `H = [[g11, g12], [−g21, −g22]]` ([`hybrid_of_two_port`]). The operator position x_o is the
//! integral of the port velocity (one integrator state in the two-port, none in the closed
//! loop, where the operator model provides x_o).
//!
//! Both network directions carry the one-way delay τ (s): operator→novice `x_o`, `ẋ_o`, `f_h`;
//! novice→operator `x_n`, `ẋ_n`, `f_n` (model-mediated: operator→novice only). `τ = 0` gives
//! the delay-free diagram.
//!
//! With `E = e^{−sτ}`, `C = k_po + k_do s`, `D = G_n⁻¹ s + k_pn − E² k_fn C`, the general law
//! gives (seed 000 eqs (16), (18) as printed; (15), (17) as corrected in docs/seed-notes.md):
//!
//! ```text
//!   h11 = C (E²(s + k_pn) − G_n⁻¹ s − k_pn) / (s D),   h12 = E ((G_n⁻¹ s + k_pn) k_fo − k_fn C) / D,
//!   h21 = −E (s + k_pn − k_fn C) / D,                  h22 = k_fn (1 − E² k_fo) s / D.
//! ```
//!
//! These closed forms are *tests* (`tests/seed000.rs`), not the implementation.
//!
//! ```
//! use teleop_model::params::{Environment, HumanGains, Novice, Operator};
//! use teleop_model::{closed_loop, HumanArchitecture, HumanTeleop, Stability};
//! # fn main() -> teleop_model::Result<()> {
//! // 3-channel teleoperation (seed 000 eq. (24)) over a 50 ms link, Table I novice
//! let gains = HumanGains { k_fo: 1.0, k_pn: 2.0, k_fn: 0.01, ..HumanGains::default() };
//! let sys = HumanTeleop::new(HumanArchitecture::PFPF, Novice::default(), gains, None, 0.05)?;
//! let h = sys.hybrid(&[1.0])?; // H(j·1 rad/s)
//! // h12 = e^{−jωτ} k_fo (seed 000 eq. (25)); h11 = 0 without position feedback to the operator
//! let e = teleop_lti::Complex64::new(0.0, -0.05).exp();
//! assert!((h[0][(0, 1)] - e).norm() < 1e-12 && h[0][(0, 0)].norm() < 1e-12);
//! // the loop with the Table I operator and environment at τ = 0
//! let poles = closed_loop::closed_loop_poles(&sys, &Operator::default(), &Environment::default())?;
//! assert_eq!(poles.stable, Stability::Stable);
//! # Ok(()) }
//! ```

pub mod architecture;
pub mod law;
pub mod model_mediated;

pub use architecture::{HumanArchitecture, GAIN_NAMES};

use crate::error::{non_negative, Result};
use crate::params::{EnvironmentEstimate, HumanGains, Novice};
use teleop_lti::{Complex64, DelayFreqResp, DelayInterconnect, DelaySs, Mat, Ss, TimeDomain};

/// External inputs of [`HumanTeleop::two_port`]: operator velocity ẋ_o (m/s), novice force
/// f_n (N).
pub const TWO_PORT_INPUTS: [&str; 2] = ["v_o", "f_n"];
/// External outputs of [`HumanTeleop::two_port`]: haptic-device force f_h (N), novice velocity
/// ẋ_n (m/s).
pub const TWO_PORT_OUTPUTS: [&str; 2] = ["f_h", "v_n"];

/// A human-teleoperation system of seed 000: architecture, novice model, gains, environment
/// estimate (model-mediated only) and the one-way delay τ. Built by [`HumanTeleop::new`],
/// which validates every parameter, so the diagram methods cannot fail on user input.
#[derive(Debug, Clone, PartialEq)]
pub struct HumanTeleop {
    architecture: HumanArchitecture,
    novice: Novice,
    gains: HumanGains,
    estimate: Option<EnvironmentEstimate>,
    tau: f64,
}

impl HumanTeleop {
    /// A system from its parts. Errors (naming the key): invalid novice parameters
    /// ([`Novice::validate`], prefix `novice`); gains invalid or not used by the architecture,
    /// a missing or superfluous estimate ([`HumanArchitecture::check`], prefix `gains`); a
    /// negative or non-finite delay (key `tau`).
    pub fn new(
        architecture: HumanArchitecture,
        novice: Novice,
        gains: HumanGains,
        estimate: Option<EnvironmentEstimate>,
        tau: f64,
    ) -> Result<Self> {
        novice.validate("novice")?;
        architecture.check(&gains, estimate.as_ref(), "gains")?;
        non_negative("tau", tau)?;
        Ok(HumanTeleop {
            architecture,
            novice,
            gains,
            estimate,
            tau,
        })
    }

    /// The same system with another one-way delay `tau` (s).
    pub fn with_delay(&self, tau: f64) -> Result<Self> {
        non_negative("tau", tau)?;
        Ok(HumanTeleop {
            tau,
            ..self.clone()
        })
    }

    /// The architecture.
    pub fn architecture(&self) -> HumanArchitecture {
        self.architecture
    }

    /// The novice model (seed 000 eq. (1)).
    pub fn novice(&self) -> &Novice {
        &self.novice
    }

    /// The gains (those the architecture does not use are zero).
    pub fn gains(&self) -> &HumanGains {
        &self.gains
    }

    /// The environment estimate of a model-mediated architecture.
    pub fn estimate(&self) -> Option<&EnvironmentEstimate> {
        self.estimate.as_ref()
    }

    /// The one-way delay τ, s.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The architecture's diagram without terminations: it consumes `x_o`, `v_o` (operator
    /// port) and `f_n` (novice port) and produces `f_h`, `x_n`, `v_n`, `x_nu` (signal names of
    /// [`law`]). Terminating blocks are added to a copy by [`Self::two_port`] and
    /// [`crate::closed_loop::closed_loop`].
    pub fn diagram(&self) -> Result<DelayInterconnect> {
        match (self.architecture.uses_estimate(), &self.estimate) {
            (true, Some(e)) => {
                model_mediated::model_mediated_diagram(&self.novice, &self.gains, e, self.tau)
            }
            _ => law::general_diagram(&self.novice, &self.gains, self.tau),
        }
    }

    /// The two-port (see the [module docs](self)): a [`DelaySs`] from `["v_o", "f_n"]` to
    /// `["f_h", "v_n"]`, the diagram with the operator position `x_o = ∫ v_o` (one integrator).
    pub fn two_port(&self) -> Result<DelaySs> {
        let mut ic = self.diagram()?;
        let integrator = Ss::from_rows(
            &[vec![0.0]],
            &[vec![1.0]],
            &[vec![1.0]],
            &[],
            TimeDomain::Continuous,
        )?
        .with_input_names(&["v_o"])?
        .with_output_names(&["x_o"])?
        .with_state_names(&["x_o"])?;
        ic.add(&integrator);
        Ok(ic.build(&TWO_PORT_INPUTS, &TWO_PORT_OUTPUTS)?)
    }

    /// The hybrid matrix `H(s)` of seed 000 eq. (14) at the complex point `s`, from the
    /// two-port's exact response ([`hybrid_of_two_port`]).
    pub fn hybrid_at(&self, s: Complex64) -> Result<Mat<Complex64>> {
        Ok(hybrid_of_two_port(&self.two_port()?.eval(s)?))
    }

    /// The hybrid matrix `H(jω)` at the angular frequencies `w` (rad/s), exact in the delay.
    pub fn hybrid(&self, w: &[f64]) -> Result<Vec<Mat<Complex64>>> {
        let tp = self.two_port()?;
        let mut ws = DelayFreqResp::new(&tp)?;
        let mut out = Vec::with_capacity(w.len());
        for &wk in w {
            let mut g = ws.new_output();
            ws.freq_into(wk, &mut g)?;
            out.push(hybrid_of_two_port(&g));
        }
        Ok(out)
    }
}

/// The hybrid matrix of seed 000 eq. (14) from the two-port response `g` (inputs
/// `[ẋ_o, f_n]`, outputs `[f_h, ẋ_n]`): `H = diag(1, −1) g`.
pub fn hybrid_of_two_port(g: &Mat<Complex64>) -> Mat<Complex64> {
    Mat::from_fn(2, 2, |i, j| if i == 0 { g[(i, j)] } else { -g[(i, j)] })
}
