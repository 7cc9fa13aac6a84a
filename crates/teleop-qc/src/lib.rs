//! # teleop-qc — quantitative comparison of bilateral teleoperation systems (seed 003)
//!
//! Kim, Çavuşoğlu & Chung, "Quantitative comparison of bilateral teleoperation systems using
//! μ-synthesis", IEEE T-RO 23(4), 2007 (seed 003). A teleoperation system — master and slave
//! manipulators with gear ratios, uncertain human and environment, friction and sensor noise —
//! becomes a generalised plant ([`model`]); a task-dependent performance objective (TDPO, β′₁,
//! β′₂, β′_zh, β′_ze) classifies it as feasible, relaxable or unstabilisable ([`tdpo`], Table II)
//! and ranks it by the prioritised measures Q_β of eqs. (16)–(23), each a bisection on one β with
//! a controller synthesis inside ([`synthesis`]) whose closed loop is certified by μ analysis.
//! [`sweep`] runs grids of gear ratios in parallel, one result file per cell; [`refine`] re-tests
//! the cells near the feasibility boundary with D–K on dynamic D-scales; [`case_study`] is §IV;
//! [`scenario`] reads a user's system from TOML.
#![deny(missing_docs)]

pub mod case_study;
pub mod error;
pub mod float_json;
pub mod model;
pub mod refine;
pub mod scenario;
pub mod sweep;
pub mod synthesis;
pub mod tdpo;

pub use error::{QcError, Result};
pub use model::{Betas, Config, ForceError, Gears, Impedance, Manipulator, QcPlant, QcSystem};
