//! Text and CSV output of reports, histories and sweeps (for the CLI and the wasm layer).

pub mod csv;
pub mod text;
pub mod tracking;

pub use csv::history_csv;
pub use text::{format_family, format_sweep, format_tables};
pub use tracking::{format_alarms, format_tracking};
