//! `forecast` in the scenario: when and how far every case's inferred trajectory is
//! forecast (the forecasts themselves: [`crate::sim::forecast`]).

use crate::error::{ConfigError, check_range};
use serde::{Deserialize, Serialize};

/// Largest number of horizons.
pub const MAX_HORIZONS: usize = 4;

/// `forecast` in the scenario: when and how far every case's inferred trajectory is
/// forecast. Its fields are checked only when it is enabled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct ForecastConfig {
    /// Forecast at all (default false).
    pub enabled: bool,
    /// Time between forecasts (s), from `start` on.
    pub every: f64,
    /// Horizons (s), increasing, at most 4 ([`MAX_HORIZONS`]).
    pub horizons: Vec<f64>,
    /// First forecast time (s; default 50: after the estimates have settled).
    pub start: f64,
}

impl Default for ForecastConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            every: 1.0,
            horizons: vec![1.0, 2.0, 5.0],
            start: 50.0,
        }
    }
}

impl ForecastConfig {
    /// True for the default (then left out of the scenario's JSON).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the fields (`field` = `forecast`) against the run's `dt` and `horizon`; only
    /// when enabled (the default's `start` may lie beyond a short run's horizon).
    pub fn validate(&self, field: &str, dt: f64, horizon: f64) -> Result<(), ConfigError> {
        if !self.enabled {
            return Ok(());
        }
        check_range(&format!("{field}.every"), self.every, dt, 3600.0, false)?;
        check_range(&format!("{field}.start"), self.start, 0.0, horizon, false)?;
        if self.horizons.is_empty() || self.horizons.len() > MAX_HORIZONS {
            return Err(ConfigError::relation(
                format!("{field}.horizons"),
                format!("give 1 to {MAX_HORIZONS} horizons (s), increasing"),
            ));
        }
        let mut last = 0.0;
        for (i, &h) in self.horizons.iter().enumerate() {
            check_range(&format!("{field}.horizons[{i}]"), h, dt, 600.0, false)?;
            if h <= last {
                return Err(ConfigError::relation(
                    format!("{field}.horizons[{i}]"),
                    "horizons must increase".to_string(),
                ));
            }
            last = h;
        }
        Ok(())
    }
}
