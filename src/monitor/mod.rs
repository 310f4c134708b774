//! Watching a run as it goes: the theory's monitors (persistent excitation, Lyapunov
//! functions, Theorem 1's bound), the error accumulators, the intent-change alarm, and the
//! verdict on whether a case's model explains the data.

pub mod alarm;
pub mod diagnostics;
pub mod metrics;
pub mod theory;
