//! The scenario: one serde config type, the single source of truth for the CLI, the tests,
//! the WebAssembly API and the page URL; its presets, its prior and its validation.

pub mod config;
pub mod forecast;
pub mod plant;
pub mod presets;
pub mod prior;
#[cfg(not(target_arch = "wasm32"))]
pub mod schema;
pub mod validate;

pub use crate::error::{ConfigError, ErrorKind};
pub use crate::estimator::Cases;
pub use crate::inputs::noise::NoiseConfig;
pub use config::{InitialEstimate, InitialState, ModelStartChoice, Scenario};
pub use forecast::ForecastConfig;
pub use plant::{Plant, PlantSpec};
pub use validate::{MAX_DT_TIMES_LAMBDA, MAX_HORIZON, MAX_SEED, MAX_STEPS};
