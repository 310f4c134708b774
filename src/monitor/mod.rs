//! Watching a run as it goes: the theory's monitors (persistent excitation, Lyapunov
//! functions, Theorem 1's bound), the error accumulators, and the intent-change alarm.

pub mod alarm;
pub mod metrics;
pub mod theory;
