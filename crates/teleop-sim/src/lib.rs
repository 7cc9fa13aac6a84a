//! # teleop-sim — fixed-step time-domain simulation of teleoperation loops
//!
//! The building blocks of the simulator (`teleop simulate`, `teleop experiment`), independent of the teleoperation models
//! (those live in `teleop-model`; the loop assembly over scenario files is built on top):
//!
//! * [`plant`] — continuous LTI blocks discretised exactly (ZOH) and stepped at the base step;
//!   sampled controllers that run at a multiple of the base step and hold their output.
//! * [`network`] — one direction of a communication channel: constant delay, bounded jitter,
//!   Bernoulli or Gilbert–Elliott loss, hold-last-value, stale packets rejected by sequence number.
//! * [`nonlinear`] — seed 000's rendering details: deadband, offset limit, single-pole low-pass,
//!   unilateral virtual wall.
//! * [`passivity`] — the time-domain passivity approach (Hannaford & Ryu 2002; Ryu, Kwon &
//!   Hannaford 2004): passivity observers and controllers, one-port and per-direction channel form.
//! * [`trajectory`] — the operator's desired motion: random multisine, step-like moves,
//!   sinusoids, CSV files.
//! * [`metrics`] — RMS and steady-state error, lag by cross-correlation, an oscillation index,
//!   channel energy.
//! * [`recorder`] — named, pre-allocated columns written as CSV.
//! * [`rng`] — the seeded xoshiro256** generator every random element uses.
//!
//! Conventions: SI units (m, s, N, kg); time is the step index `k` times the base step `dt`;
//! power `f·v` is positive when energy flows *into* the element observed. Every `step`-like method
//! is allocation-free: buffers are sized at construction (`tests/alloc.rs` counts allocations).
//!
//! ```
//! use teleop_lti::{Ss, TimeDomain};
//! use teleop_sim::{Channel, ChannelConfig, DiscretePlant};
//! // A 1 kg mass with 2 N·s/m damping pushed by a force, stepped exactly at 1 kHz, its position
//! // sent over a 50 ms channel.
//! let mass = Ss::from_rows(&[vec![0.0, 1.0], vec![0.0, -2.0]], &[vec![0.0], vec![1.0]],
//!                          &[vec![1.0, 0.0]], &[], TimeDomain::Continuous)?;
//! let mut plant = DiscretePlant::from_continuous(&mass, 1e-3)?;
//! let mut channel = Channel::new(&ChannelConfig::constant(0.05), 1e-3, 1, &[0.0])?;
//! for _ in 0..1000 {
//!     let x = plant.step(&[1.0])[0];
//!     channel.step(Some(&[x]));
//! }
//! // After 1 s the receiver shows the position sent at 0.95 s − 1 ms (50 steps earlier):
//! // x(t) = t/2 − (1 − e^{−2t})/4 for a unit force.
//! let t: f64 = 0.949;
//! let expect = t / 2.0 - (1.0 - (-2.0 * t).exp()) / 4.0;
//! assert!((channel.output()[0] - expect).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod error;
pub mod metrics;
pub mod network;
pub mod nonlinear;
pub mod passivity;
pub mod plant;
pub mod recorder;
pub mod rng;
pub mod trajectory;

pub use error::{Result, SimError};
pub use network::{Channel, ChannelConfig, ChannelStats, LossModel};
pub use plant::{DiscretePlant, SampledController};
pub use recorder::Recorder;
pub use rng::Xoshiro256StarStar;
pub use trajectory::Trajectory;
pub mod estimator;
pub mod experiment;
pub mod human_loop;
pub mod peb_sampling;
pub mod plane;
pub mod population;
pub mod robot_loop;
pub mod scenario_sim;
pub use human_loop::{HumanLoop, HumanLoopConfig, HumanRun, HumanSample};
pub mod ht_experiments;
