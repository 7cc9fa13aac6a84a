//! # teleop-model — teleoperation systems and their analysis
//!
//! The domain layer of teleop: the operator, novice, device and environment
//! models of the papers ([`params`]), the architectures of seeds 000, 002 and Lawrence's
//! four-channel one as named-signal diagrams, the two-port analyses (hybrid matrix, Z-width,
//! scattering, Llewellyn), closed-loop stability with delays and sampling, and the scenario schema.
//!
//! Conventions: SI units; hybrid form `[f_h; −v_s] = H [v_h; f_e]` with the ideal
//! `H = [[0, 1], [−1, 0]]`; frequencies in rad/s; one-way delays in s.
#![deny(missing_docs)]

pub mod error;
pub mod lawrence;
pub mod params;
pub mod peb;
pub mod sampled;
pub mod twoport;

pub use error::{ModelError, Result};
pub mod scenario;
pub use scenario::{Scenario, ScenarioError, SystemKind};
pub mod closed_loop;
pub mod human;
pub use closed_loop::{ClosedLoopPoles, Stability};
pub use human::{HumanArchitecture, HumanTeleop};
pub mod analysis;
pub mod sim_spec;
pub mod uncertain;
pub mod uncertainty;
pub mod wcgain;
