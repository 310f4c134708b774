//! The checks of an update law's settings ([`UpdateLaw::validate`]).

use super::gauss_newton::Sensitivity;
use super::update_law::UpdateLaw;
use crate::error::{ConfigError, check_all, check_range};
use crate::model::quadcopter::P;

impl UpdateLaw {
    /// Checks every option; `field` is the law's path (e.g. `cases.physics.law`), `horizon`
    /// the run's (bounds `freeze_until`), and `case1` whether the case is Case 1, the only
    /// one with `high_pass_angles` and the error-dynamics Gauss–Newton sensitivity.
    pub fn validate(&self, field: &str, horizon: f64, case1: bool) -> Result<(), ConfigError> {
        let high_pass = case1;
        if let Some(gn) = &self.gauss_newton {
            if !case1 && gn.sensitivity != Sensitivity::Exact {
                return Err(ConfigError::invalid(
                    format!("{field}.gauss_newton.sensitivity"),
                    "Cases 2 and 3 support only \"exact\" (the error-dynamics sensitivity is Case 1's)",
                ));
            }
            if self.least_squares.is_some()
                || self.normalize.is_some()
                || self.high_pass_angles.is_some()
            {
                return Err(ConfigError::relation(
                    format!("{field}.gauss_newton"),
                    "gauss_newton replaces least_squares, normalize and high_pass_angles: give only one",
                ));
            }
            check_range(
                &format!("{field}.gauss_newton.prior_sd"),
                gn.prior_sd,
                0.0,
                100.0,
                true,
            )?;
            if let Some(g) = gn.prior_sd_g {
                check_range(
                    &format!("{field}.gauss_newton.prior_sd_g"),
                    g,
                    0.0,
                    100.0,
                    false,
                )?;
            }
            check_range(
                &format!("{field}.gauss_newton.forgetting"),
                gn.forgetting,
                0.0,
                1e3,
                false,
            )?;
            check_range(
                &format!("{field}.gauss_newton.stabilized_forgetting"),
                gn.stabilized_forgetting,
                0.0,
                1e3,
                false,
            )?;
            check_range(
                &format!("{field}.gauss_newton.tempering"),
                gn.tempering,
                0.0,
                1e6,
                false,
            )?;
            check_range(
                &format!("{field}.gauss_newton.tempering_power"),
                gn.tempering_power,
                1.0,
                10.0,
                false,
            )?;
            if let Some(gate) = &gn.residual_gate {
                check_range(
                    &format!("{field}.gauss_newton.residual_gate.ratio"),
                    gate.ratio,
                    1.0,
                    1e6,
                    false,
                )?;
                check_range(
                    &format!("{field}.gauss_newton.residual_gate.window"),
                    gate.window,
                    0.0,
                    horizon.max(1e-3),
                    true,
                )?;
            }
            if gn.stabilized_forgetting > 0.0 && gn.forgetting > 0.0 {
                return Err(ConfigError::relation(
                    format!("{field}.gauss_newton.stabilized_forgetting"),
                    "stabilized forgetting replaces forgetting: give only one (set forgetting to 0)",
                ));
            }
            check_range(
                &format!("{field}.gauss_newton.max_trace_factor"),
                gn.max_trace_factor,
                0.0,
                1e6,
                true,
            )?;
        }
        if let Some(b) = &self.projection {
            check_all(
                &format!("{field}.projection.lower"),
                &b.lower,
                -1e6,
                1e6,
                false,
            )?;
            check_all(
                &format!("{field}.projection.upper"),
                &b.upper,
                -1e6,
                1e6,
                false,
            )?;
            for k in 0..P {
                if b.lower[k] > b.upper[k] {
                    return Err(ConfigError::relation(
                        format!("{field}.projection.upper[{k}]"),
                        format!("must be ≥ lower[{k}] = {}, got {}", b.lower[k], b.upper[k]),
                    ));
                }
            }
        }
        if let Some(a) = &self.anneal {
            check_range(&format!("{field}.anneal.start"), a.start, 0.0, 1e6, false)?;
            check_range(&format!("{field}.anneal.time"), a.time, 0.0, 1e6, true)?;
        }
        check_all(
            &format!("{field}.freeze_until"),
            &self.freeze_until,
            0.0,
            horizon.max(0.0) + 1e6,
            false,
        )?;
        if let Some(w) = self.high_pass_angles {
            if !high_pass {
                return Err(ConfigError::invalid(
                    format!("{field}.high_pass_angles"),
                    "only Case 1 (cases.physics.law) supports high_pass_angles",
                ));
            }
            check_range(&format!("{field}.high_pass_angles"), w, 0.0, 1e3, true)?;
        }
        if let Some(mu) = self.normalize {
            check_range(&format!("{field}.normalize"), mu, 0.0, 1e9, false)?;
        }
        if let Some(ls) = &self.least_squares {
            check_range(
                &format!("{field}.least_squares.forgetting"),
                ls.forgetting,
                0.0,
                1e3,
                false,
            )?;
            check_range(
                &format!("{field}.least_squares.max_trace"),
                ls.max_trace,
                0.0,
                1e12,
                true,
            )?;
        }
        Ok(())
    }
}
