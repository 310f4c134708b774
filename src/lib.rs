//! # cloe-drone
//!
//! Online, physics-informed trajectory inference of a quadcopter with closed-loop output
//! error (CLOE) estimators, after *"Closed-Loop Output Error Approaches for Drone's Physics
//! Informed Trajectory Inference"* (the paper; equation numbers refer to it).
//!
//! The core is pure Rust with no web dependency. Folders are layers, each using only those
//! above it in this list (checked by `tests/architecture.rs`; see ARCHITECTURE.md):
//!
//! 1. [`error`]: configuration errors as data, a run's divergence;
//! 2. [`model`]: Θ and Φ (eq. 1), Section V's PD controller, jets and dual numbers for its
//!    exact derivatives, RK4, the paper's published figures;
//! 3. [`inputs`]: the reference q^d, the excitation η of Lemma 1, measurement noise, the
//!    drone's parameter schedule Θ(t), what one estimator step receives;
//! 4. [`monitor`]: persistent excitation, Lyapunov functions, Theorem 1's bound, error
//!    accumulators, the intent-change alarm;
//! 5. [`estimator`]: the cases (the contract, the registry, one file per case);
//! 6. [`scenario`]: the one config type (defaults, presets, validation);
//! 7. [`sim`]: the simulated drone, the simulation (incremental re-runs), forecasts;
//! 8. [`analysis`]: the Cramér–Rao bound, report records, tracking, sweeps, drone families,
//!    throughput;
//! 9. [`output`]: text tables and CSV; then the CLI (`src/bin/cloe.rs`) and `wasm` (the
//!    WebAssembly layer, wasm32 only).

#![deny(missing_docs)]
// Numerical kernels index several same-length arrays in one loop; iterator zips would hide
// the equations' subscripts.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod error;
pub mod estimator;
pub mod inputs;
pub mod model;
pub mod monitor;
pub mod output;
pub mod scenario;
pub mod sim;
#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use analysis::report::Report;
pub use error::ConfigError;
pub use scenario::Scenario;
pub use sim::simulation::Simulation;
