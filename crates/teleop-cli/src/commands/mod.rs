//! The commands: each turns parsed arguments into library calls and an [`crate::Output`].

pub mod analyze;
pub mod experiment;
pub mod fpaa;
pub mod hinfsyn;
pub mod identify;
pub mod lti;
pub mod mu;
pub mod musyn;
pub mod qc;
pub mod qc_experiment;
pub mod register;
pub mod robust;
pub mod robust_dynamic;
pub mod simulate;
