//! Text and CSV output of reports, histories and sweeps (for the CLI and the wasm layer).

pub mod csv;
pub mod family;
pub mod numbers;
#[cfg(not(target_arch = "wasm32"))]
pub mod reference;
pub mod refine;
pub mod sweep;
pub mod tables;
pub mod tracking;

pub use csv::history_csv;
pub use family::format_family;
#[cfg(not(target_arch = "wasm32"))]
pub use reference::scenario_reference;
pub use refine::{format_refined, format_refined_family};
pub use sweep::format_sweep;
pub use tables::format_tables;
pub use tracking::{format_alarms, format_tracking};
