//! # teleop-lti — linear time-invariant systems for teleoperation analysis
//!
//! The numerical core of teleop: polynomials ([`Poly`]), SISO transfer functions ([`Tf`]),
//! MIMO state space ([`Ss`]) in continuous or sampled time ([`TimeDomain`]), and the dense
//! linear-algebra helpers ([`linalg`]) they stand on.
//!
//! Conventions: polynomial coefficients highest power first; frequencies in rad/s; sampling
//! periods in seconds; every system carries its time domain and combining two systems of
//! different domains is an error ([`LtiError::DomainMismatch`]).
#![deny(missing_docs)]

pub mod domain;
pub mod error;
pub mod limits;
pub mod linalg;
pub mod message;
pub mod poly;
pub mod ss;
pub mod tf;

pub use domain::TimeDomain;
pub use error::{LtiError, Result};
pub use faer::Mat;
pub use num_complex::Complex64;
pub use poly::Poly;
pub use ss::Ss;
pub use tf::Tf;
pub mod delay;
pub mod discretize;
pub mod expm;
pub mod pade;
pub use delay::DelaySs;
pub use discretize::Discretization;
pub use expm::{expm, logm};
pub use pade::{pade, pade_ss};
pub mod connect;
pub mod interconnect;
pub mod realize;
pub use connect::Interconnect;
pub mod hinf;
pub use hinf::{HinfNorm, HinfOptions};
pub mod analysis;
pub mod freq;
pub use freq::FreqResp;
pub mod lyap;
pub use lyap::{dlyap, lyap, sylvester};
pub mod riccati;
pub use riccati::{care, dare, RiccatiSolution};
pub mod gramian;
pub mod h2;
pub use gramian::GramianKind;
pub mod delay_connect;
pub use delay::DelayFreqResp;
pub use delay_connect::DelayInterconnect;
pub mod dde;
pub use dde::{DdeSpectrum, RetardedDde, SpectrumOptions, Stability};
pub mod sim;
pub use sim::{lsim, DelaySim, History, SimResult};
pub mod delay_margin;
pub use delay_margin::{DelayMargin, DelayMarginOptions};
pub mod switching;
pub use switching::{SwitchingOptions, SwitchingVerdict};
pub(crate) mod schur;
#[cfg(test)]
mod testgen;
