//! What the drone and the estimators receive: the reference q^d, the excitation η, the
//! measurement noise and its latency, the drone's parameter schedule Θ(t), the wind it flies in, and the
//! per-step context.

pub mod excitation;
pub mod latency;
pub mod noise;
pub mod reference;
pub mod schedule;
pub mod step;
pub mod wind;

pub use step::{PlantState, StepContext, Truth, TruthSample};
