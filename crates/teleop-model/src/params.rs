//! Physical parameters of the blocks of a teleoperation system, named as in the papers.
//!
//! SI units throughout (m, s, N, kg). Each struct deserialises from a scenario-file table with the
//! paper's key names and rejects unknown keys; [`validate`](Operator::validate) checks signs and
//! finiteness and names the offending key. The defaults of the human-teleoperation models are
//! seed 000 Table I.

use crate::error::{non_negative, positive, Result};
use serde::{Deserialize, Serialize};

/// The operator's hand holding the haptic device (seed 000 eqs. (3)–(6)):
/// `m_o ẍ_o + b_o ẋ_o = f_h + f_o`, `f_o = −k_o1 x_o − k_o2 ẋ_o + k_a ∫(x_o* − x_o) dt`, so
/// `X_o = (F_h + (k_a/s) X_o*) / (m_o s² + (b_o + k_o2) s + k_o1 + k_a/s)`.
///
/// With Table I the operator model alone is *unstable* (docs/seed-notes.md): the denominator
/// `0.1 s³ + 80.1 s² + 0.01 s + 100` has roots near `+0.0007 ± 1.117j`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Operator {
    /// Hand and device mass m_o, kg.
    pub m_o: f64,
    /// Hand damping b_o, N·s/m.
    pub b_o: f64,
    /// Proportional (stiffness) gain of the operator's force law k_o1, N/m.
    pub k_o1: f64,
    /// Derivative (damping) gain of the operator's force law k_o2, N·s/m.
    pub k_o2: f64,
    /// Integral gain on the tracking error k_a, N/(m·s).
    pub k_a: f64,
}

impl Default for Operator {
    /// Seed 000 Table I: m_o 0.1, b_o 0.1, k_o1 0.01, k_o2 80, k_a 100.
    fn default() -> Self {
        Operator {
            m_o: 0.1,
            b_o: 0.1,
            k_o1: 0.01,
            k_o2: 80.0,
            k_a: 100.0,
        }
    }
}

impl Operator {
    /// Check m_o > 0 and the other parameters >= 0; `prefix` names the table (e.g. `operator`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        positive(&format!("{prefix}.m_o"), self.m_o)?;
        non_negative(&format!("{prefix}.b_o"), self.b_o)?;
        non_negative(&format!("{prefix}.k_o1"), self.k_o1)?;
        non_negative(&format!("{prefix}.k_o2"), self.k_o2)?;
        non_negative(&format!("{prefix}.k_a"), self.k_a)
    }
}

/// The novice following the virtual tool (seed 000 eq. (1)):
/// `X_n = G_n X_ν`, `G_n = (b_n s + k_n)/(m_n s² + b_n s + k_n)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Novice {
    /// Hand and tool mass m_n, kg.
    pub m_n: f64,
    /// Damping of the hand's attachment to the virtual tool b_n, N·s/m.
    pub b_n: f64,
    /// Stiffness of the hand's attachment to the virtual tool k_n, N/m.
    pub k_n: f64,
}

impl Default for Novice {
    /// Seed 000 Table I: m_n 0.02, b_n 0.275, k_n 1.
    fn default() -> Self {
        Novice {
            m_n: 0.02,
            b_n: 0.275,
            k_n: 1.0,
        }
    }
}

impl Novice {
    /// Check m_n > 0, k_n > 0 and b_n >= 0; `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        positive(&format!("{prefix}.m_n"), self.m_n)?;
        non_negative(&format!("{prefix}.b_n"), self.b_n)?;
        positive(&format!("{prefix}.k_n"), self.k_n)
    }
}

/// A static environment impedance `Z_e = b_e + k_e/s` (force per velocity), seed 000 eq. (2):
/// `F = −(b_e s + k_e) X`. Zero values model free space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Stiffness k_e, N/m.
    pub k_e: f64,
    /// Damping b_e, N·s/m.
    pub b_e: f64,
}

impl Default for Environment {
    /// Seed 000 Table I: k_e 10, b_e 1.
    fn default() -> Self {
        Environment {
            k_e: 10.0,
            b_e: 1.0,
        }
    }
}

impl Environment {
    /// Check k_e >= 0 and b_e >= 0 (a passive environment); `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        non_negative(&format!("{prefix}.k_e"), self.k_e)?;
        non_negative(&format!("{prefix}.b_e"), self.b_e)
    }
}

/// The gains of seed 000's general control law, eqs. (7)–(8):
/// `f_h = k_fo f_n + k_po (x_n − x_o) + k_do (ẋ_n − ẋ_o)`,
/// `ẋ_ν = ẋ_o + k_pn (x_o − x_n) + k_fn (f_h − f_n)`, with delays as in eqs. (11)–(12).
/// A named architecture (PP, PF, PFP, PFPF) is this law with some gains zero.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanGains {
    /// Position gain of the force on the operator k_po, N/m.
    pub k_po: f64,
    /// Velocity gain of the force on the operator k_do, N·s/m.
    pub k_do: f64,
    /// Force-feedback gain from the novice force to the operator k_fo, dimensionless.
    pub k_fo: f64,
    /// Local position feedback on the virtual tool k_pn, 1/s.
    pub k_pn: f64,
    /// Local force feedback on the virtual tool k_fn, m/(N·s).
    pub k_fn: f64,
}

impl HumanGains {
    /// Check every gain is finite and >= 0; `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        non_negative(&format!("{prefix}.k_po"), self.k_po)?;
        non_negative(&format!("{prefix}.k_do"), self.k_do)?;
        non_negative(&format!("{prefix}.k_fo"), self.k_fo)?;
        non_negative(&format!("{prefix}.k_pn"), self.k_pn)?;
        non_negative(&format!("{prefix}.k_fn"), self.k_fn)
    }
}

/// The operator side's estimate of the environment in model-mediated teleoperation
/// (seed 000 eq. (26)): `f_h = −b̂_e ẋ_o − k̂_e x_o`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentEstimate {
    /// Estimated stiffness k̂_e, N/m.
    pub k_e_hat: f64,
    /// Estimated damping b̂_e, N·s/m.
    pub b_e_hat: f64,
}

impl EnvironmentEstimate {
    /// Check both estimates are finite and >= 0; `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        non_negative(&format!("{prefix}.k_e_hat"), self.k_e_hat)?;
        non_negative(&format!("{prefix}.b_e_hat"), self.b_e_hat)
    }
}

/// Master and slave robots as masses with viscous damping (seed 002 eq. (2) with the impedances
/// `Z_m = m_m s + b_m`, `Z_s = m_s s + b_s`; docs/seed-notes.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MasterSlave {
    /// Master mass m_m, kg.
    pub m_m: f64,
    /// Master damping b_m, N·s/m.
    pub b_m: f64,
    /// Slave mass m_s, kg.
    pub m_s: f64,
    /// Slave damping b_s, N·s/m.
    pub b_s: f64,
}

impl MasterSlave {
    /// Check the masses > 0 and the dampings >= 0; `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        positive(&format!("{prefix}.m_m"), self.m_m)?;
        non_negative(&format!("{prefix}.b_m"), self.b_m)?;
        positive(&format!("{prefix}.m_s"), self.m_s)?;
        non_negative(&format!("{prefix}.b_s"), self.b_s)
    }
}

/// PD gains of position-error-based control (seed 002 eqs. (2), (8), (24)): in velocity form
/// `C = kv + kp/s` continuous, `C(z) = kv (z − 1)/(T z) + kp` sampled, acting on
/// `n_p x_m − x_s` (master force `−C_m (n_p x_m − x_s)`, slave force `C_s (n_p x_m − x_s)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PebGains {
    /// Master proportional gain kp_m, N/m.
    pub kp_m: f64,
    /// Master derivative gain kv_m, N·s/m.
    pub kv_m: f64,
    /// Slave proportional gain kp_s, N/m.
    pub kp_s: f64,
    /// Slave derivative gain kv_s, N·s/m.
    pub kv_s: f64,
    /// Position ratio n_p (slave position per master position), dimensionless; 1 by default.
    #[serde(default = "one")]
    pub n_p: f64,
}

fn one() -> f64 {
    1.0
}

impl PebGains {
    /// Check the gains >= 0 and n_p > 0; `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        non_negative(&format!("{prefix}.kp_m"), self.kp_m)?;
        non_negative(&format!("{prefix}.kv_m"), self.kv_m)?;
        non_negative(&format!("{prefix}.kp_s"), self.kp_s)?;
        non_negative(&format!("{prefix}.kv_s"), self.kv_s)?;
        positive(&format!("{prefix}.n_p"), self.n_p)
    }
}

/// A human operator's arm as a mass–spring–damper impedance `Z_h = m_h s + b_h + k_h/s`, the
/// termination of the master port in robotic teleoperation (seeds 002, 003).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanImpedance {
    /// Arm mass m_h, kg.
    pub m_h: f64,
    /// Arm damping b_h, N·s/m.
    pub b_h: f64,
    /// Arm stiffness k_h, N/m.
    pub k_h: f64,
}

impl HumanImpedance {
    /// Check every parameter >= 0; `prefix` names the table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        non_negative(&format!("{prefix}.m_h"), self.m_h)?;
        non_negative(&format!("{prefix}.b_h"), self.b_h)?;
        non_negative(&format!("{prefix}.k_h"), self.k_h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ModelError;

    #[test]
    fn table_one_defaults_validate() {
        Operator::default().validate("operator").unwrap();
        Novice::default().validate("novice").unwrap();
        Environment::default().validate("environment").unwrap();
    }

    #[test]
    fn negative_mass_names_its_key() {
        let n = Novice {
            m_n: -1.0,
            ..Novice::default()
        };
        match n.validate("novice") {
            Err(ModelError::Parameter { key, value, .. }) => {
                assert_eq!(key, "novice.m_n");
                assert_eq!(value, -1.0);
            }
            other => panic!("expected a parameter error, got {other:?}"),
        }
    }

    #[test]
    fn nan_gain_is_rejected() {
        let g = HumanGains {
            k_fn: f64::NAN,
            ..HumanGains::default()
        };
        let e = g.validate("gains").unwrap_err().to_string();
        assert!(e.contains("gains.k_fn") && e.contains("finite"), "{e}");
    }
}
