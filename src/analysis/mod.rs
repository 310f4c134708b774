//! What is learned from runs: the Cramér–Rao bound, report records, the tracking of parameter
//! changes, statistics across seeds and across a family of drones (in the model class or in
//! a world that is not), and step throughput.

pub mod bench;
pub mod crlb;
pub mod family;
pub mod family_stats;
pub mod reality;
pub mod refine;
pub mod refine_family;
pub mod refine_model;
pub mod report;
pub mod sweep;
pub mod tracking;

pub use report::Report;
