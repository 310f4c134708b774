//! # cloe-drone
//!
//! Online, physics-informed trajectory inference of a quadcopter with closed-loop output
//! error (CLOE) estimators, after *"Closed-Loop Output Error Approaches for Drone's Physics
//! Informed Trajectory Inference"* (the paper; equation numbers refer to it).
//!
//! The core is pure Rust with no web dependency. Modules in layers, each using only those
//! above it (checked by `tests/layers.rs`; see ARCHITECTURE.md):
//!
//! 1. [`error`] (configuration errors as data), [`quadcopter`] (Θ, Φ, eq. 1), [`paper`]
//!    (its Tables II/III), [`jet`], [`integrator`] (RK4), [`noise`];
//! 2. [`reference`](mod@reference), [`excitation`] (η of Lemma 1), [`controller`] (Section V's PD laws),
//!    [`ad`] (forward-mode derivatives of the closed loop), [`schedule`] (the drone's
//!    parameter schedule Θ(t));
//! 3. [`monitor`] (persistent excitation, Lyapunov functions, Theorem 1's bound),
//!    [`metrics`] (accumulators, peaks), [`alarm`] (the intent-change detector);
//! 4. [`estimator`] (the cases: the contract, the registry, one file per case);
//! 5. [`scenario`] (the one config type: defaults, presets, validation);
//! 6. [`plant`] (the simulated drone and its recording);
//! 7. [`simulation`] (drone + cases stepped together, incremental re-runs), [`crlb`] (the
//!    Cramér–Rao bound of a run);
//! 8. [`report`] (records), [`sweep`] (statistics across seeds), [`family`] (drones
//!    nobody tuned for), [`tracking`] (how the cases follow the drone's parameter changes);
//! 9. [`output`] (text and CSV), [`bench`](mod@bench); then the CLI (`src/bin/cloe.rs`) and
//!    `wasm` (the WebAssembly layer, wasm32 only).

#![deny(missing_docs)]
// Numerical kernels index several same-length arrays in one loop; iterator zips would hide
// the equations' subscripts.
#![allow(clippy::needless_range_loop)]

pub mod ad;
pub mod alarm;
pub mod bench;
pub mod controller;
pub mod crlb;
pub mod error;
pub mod estimator;
pub mod excitation;
pub mod family;
pub mod forecast;
pub mod integrator;
pub mod jet;
pub mod metrics;
pub mod monitor;
pub mod noise;
pub mod output;
pub mod paper;
pub mod plant;
pub mod quadcopter;
pub mod reference;
pub mod report;
pub mod scenario;
pub mod schedule;
pub mod simulation;
pub mod sweep;
pub mod tracking;
#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use error::ConfigError;
pub use report::Report;
pub use scenario::Scenario;
pub use simulation::Simulation;
