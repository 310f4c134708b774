//! # cloe-drone
//!
//! Online, physics-informed trajectory inference of a quadcopter with closed-loop output
//! error (CLOE) estimators, after *"Closed-Loop Output Error Approaches for Drone's Physics
//! Informed Trajectory Inference"* (the paper; equation numbers refer to it).
//!
//! The core is pure Rust with no web dependency: [`quadcopter`] (Θ, Φ, eq. 1),
//! [`controller`] (Section V's PD laws), [`reference`], [`excitation`] (η of Lemma 1),
//! [`integrator`] (RK4), [`noise`], the three [`estimator`]s, [`scenario`] (the one config
//! type), [`simulation`] (plant + estimators stepping) and [`report`] (Tables II/III).

#![deny(missing_docs)]
// Numerical kernels index several same-length arrays in one loop; iterator zips would hide
// the equations' subscripts.
#![allow(clippy::needless_range_loop)]

pub mod bench;
pub mod controller;
pub mod estimator;
pub mod excitation;
pub mod integrator;
pub mod jet;
pub mod monitor;
pub mod noise;
pub mod quadcopter;
pub mod reference;
pub mod report;
pub mod scenario;
pub mod simulation;
pub mod sweep;
#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use scenario::{ConfigError, Scenario};
pub use simulation::Simulation;
