//! The checks of an update law's settings ([`UpdateLaw::validate`]): one function per option
//! group, called in a fixed order so that a law with several faults reports the same first
//! one every time.

use super::gauss_newton::{CovarianceReset, GaussNewton, ResidualGate, Sensitivity};
use super::update_law::{LeastSquares, ProjectionBox, UpdateLaw};
use crate::error::{ConfigError, check_all, check_range};
use crate::model::quadcopter::{P, Theta};

/// What an update law updates, which decides the options it may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawTarget {
    /// Case 1's physics model (eq. 2–5), which measures q and q̇: it may use
    /// `high_pass_angles` and the error-dynamics Gauss–Newton sensitivity.
    Physics,
    /// The filter model of Cases 2 and 3 (eq. 17–22, 26–28), which measures q only: no
    /// `high_pass_angles`, and only the exact Gauss–Newton sensitivity.
    Filter,
}

impl UpdateLaw {
    /// Checks every option; `field` is the law's path (e.g. `cases.physics.law`), `horizon`
    /// the run's (bounds `freeze_until`), and `target` what the law updates (Case 1's physics
    /// model alone allows `high_pass_angles` and the error-dynamics Gauss–Newton sensitivity).
    ///
    /// Order of the checks: the Gauss–Newton law, the projection box, the schedules
    /// (annealing, `freeze_until`), `high_pass_angles`, normalization, least squares.
    pub fn validate(
        &self,
        field: &str,
        horizon: f64,
        target: LawTarget,
    ) -> Result<(), ConfigError> {
        if let Some(gn) = &self.gauss_newton {
            self.validate_gauss_newton_choice(gn, field, target)?;
            gn.validate(&format!("{field}.gauss_newton"), horizon)?;
        }
        if let Some(b) = &self.projection {
            b.validate(&format!("{field}.projection"))?;
        }
        self.validate_schedules(field, horizon)?;
        if let Some(w) = self.high_pass_angles {
            validate_high_pass_angles(&format!("{field}.high_pass_angles"), w, target)?;
        }
        if let Some(mu) = self.normalize {
            check_range(&format!("{field}.normalize"), mu, 0.0, 1e9, false)?;
        }
        if let Some(ls) = &self.least_squares {
            ls.validate(&format!("{field}.least_squares"))?;
        }
        Ok(())
    }

    /// A Gauss–Newton law's place in the law: its sensitivity is one the case supports (Cases
    /// 2 and 3 only the exact one), and it is the only law (no least squares, normalization
    /// or high-pass besides it).
    fn validate_gauss_newton_choice(
        &self,
        gn: &GaussNewton,
        field: &str,
        target: LawTarget,
    ) -> Result<(), ConfigError> {
        if target == LawTarget::Filter && gn.latency.is_some() {
            return Err(ConfigError::invalid(
                format!("{field}.gauss_newton.latency"),
                "the latency is Case 1's only (Cases 2 and 3 do not estimate one)",
            ));
        }
        if target == LawTarget::Filter && gn.observer.is_some() {
            return Err(ConfigError::invalid(
                format!("{field}.gauss_newton.observer"),
                "the disturbance observer is Case 1's only (Cases 2 and 3 measure no velocity)",
            ));
        }
        if target == LawTarget::Filter && gn.sensitivity != Sensitivity::Exact {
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
        Ok(())
    }

    /// The gain's schedules: annealing, then `freeze_until` (within the horizon + 10⁶ s).
    fn validate_schedules(&self, field: &str, horizon: f64) -> Result<(), ConfigError> {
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
        )
    }
}

/// The diagonal of a case's Γ at `{path}.gamma` (`path` the case's, `cases.<key>`): each entry
/// in [0, 10⁷], a zero freezing that parameter.
pub fn validate_gamma(path: &str, gamma: &Theta) -> Result<(), ConfigError> {
    check_all(&format!("{path}.gamma"), gamma, 0.0, 1e7, false)
}

/// `high_pass_angles` = `w` at `path`: Case 1's option only, with 0 < ω ≤ 10³ rad/s.
fn validate_high_pass_angles(path: &str, w: f64, target: LawTarget) -> Result<(), ConfigError> {
    if target == LawTarget::Filter {
        return Err(ConfigError::invalid(
            path,
            "only Case 1 (cases.physics.law) supports high_pass_angles",
        ));
    }
    check_range(path, w, 0.0, 1e3, true)
}

impl GaussNewton {
    /// The ranges of the law's numbers and the one relation between them (stabilized
    /// forgetting replaces forgetting); `path` is the law's (`….gauss_newton`), `horizon` the
    /// run's (bounds the residual gate's window).
    fn validate(&self, path: &str, horizon: f64) -> Result<(), ConfigError> {
        check_range(&format!("{path}.prior_sd"), self.prior_sd, 0.0, 100.0, true)?;
        if let Some(g) = self.prior_sd_g {
            check_range(&format!("{path}.prior_sd_g"), g, 0.0, 100.0, false)?;
        }
        check_range(
            &format!("{path}.forgetting"),
            self.forgetting,
            0.0,
            1e3,
            false,
        )?;
        check_range(
            &format!("{path}.stabilized_forgetting"),
            self.stabilized_forgetting,
            0.0,
            1e3,
            false,
        )?;
        check_range(
            &format!("{path}.tempering"),
            self.tempering,
            0.0,
            1e6,
            false,
        )?;
        check_range(
            &format!("{path}.tempering_power"),
            self.tempering_power,
            1.0,
            10.0,
            false,
        )?;
        // Options of the exact sensitivity only, each in (0, 100].
        for (name, value) in [
            ("disturbance", self.disturbance),
            ("prefilter", self.prefilter),
            ("observer", self.observer),
        ] {
            let Some(v) = value else { continue };
            check_range(&format!("{path}.{name}"), v, 0.0, 100.0, true)?;
            self.needs_exact(&format!("{path}.{name}"), name)?;
        }
        // Time priors (s) of the exact sensitivity's nuisance parameters: mean, σ, their bound.
        let times = [
            ("motor_lag", self.motor_lag.map(|l| (l.prior, l.sd)), 1.0),
            ("latency", self.latency.map(|l| (l.prior, l.sd)), 0.1),
        ];
        for (name, prior, max) in times {
            let Some((mean, sd)) = prior else { continue };
            let at = format!("{path}.{name}");
            check_range(&format!("{at}.prior"), mean, 0.0, max, false)?;
            check_range(&format!("{at}.sd"), sd, 0.0, max, true)?;
            self.needs_exact(&at, name)?;
        }
        if let Some(gate) = &self.residual_gate {
            gate.validate(&format!("{path}.residual_gate"), horizon)?;
        }
        if let Some(reset) = &self.covariance_reset {
            reset.validate(&format!("{path}.covariance_reset"), horizon)?;
        }
        self.validate_relations(path)?;
        check_range(
            &format!("{path}.max_trace_factor"),
            self.max_trace_factor,
            0.0,
            1e6,
            true,
        )
    }
}

impl GaussNewton {
    /// The options that exclude one another: stabilized forgetting replaces forgetting, the
    /// observer replaces the constant disturbance and does not take a latency.
    fn validate_relations(&self, path: &str) -> Result<(), ConfigError> {
        if self.stabilized_forgetting > 0.0 && self.forgetting > 0.0 {
            return Err(ConfigError::relation(
                format!("{path}.stabilized_forgetting"),
                "stabilized forgetting replaces forgetting: give only one (set forgetting to 0)",
            ));
        }
        if self.observer.is_some() && (self.disturbance.is_some() || self.latency.is_some()) {
            return Err(ConfigError::relation(
                format!("{path}.observer"),
                "the observer replaces disturbance (its integrator holds a constant force) and \
                 does not take a latency yet: give observer without disturbance and latency",
            ));
        }
        Ok(())
    }
}

/// A windowed mean's window (s) at `path`.window: in (0, horizon], at least 1 ms allowed.
fn check_window(path: &str, window: f64, horizon: f64) -> Result<(), ConfigError> {
    check_range(
        &format!("{path}.window"),
        window,
        0.0,
        horizon.max(1e-3),
        true,
    )
}

impl ResidualGate {
    /// κ in [1, 10⁶], the window in (0, horizon] (at least 1 ms).
    fn validate(&self, path: &str, horizon: f64) -> Result<(), ConfigError> {
        check_range(&format!("{path}.ratio"), self.ratio, 1.0, 1e6, false)?;
        check_window(path, self.window, horizon)
    }
}

impl CovarianceReset {
    /// κ in (1, 10⁶], the window in (0, horizon] (at least 1 ms), the hold in [0, 10⁶] s.
    fn validate(&self, path: &str, horizon: f64) -> Result<(), ConfigError> {
        check_range(&format!("{path}.ratio"), self.ratio, 1.0, 1e6, true)?;
        check_window(path, self.window, horizon)?;
        check_range(&format!("{path}.hold"), self.hold, 0.0, 1e6, false)
    }
}

impl ProjectionBox {
    /// Both corners finite within ±10⁶, and lower ≤ upper in every parameter.
    fn validate(&self, path: &str) -> Result<(), ConfigError> {
        check_all(&format!("{path}.lower"), &self.lower, -1e6, 1e6, false)?;
        check_all(&format!("{path}.upper"), &self.upper, -1e6, 1e6, false)?;
        for k in 0..P {
            if self.lower[k] > self.upper[k] {
                return Err(ConfigError::relation(
                    format!("{path}.upper[{k}]"),
                    format!(
                        "must be ≥ lower[{k}] = {}, got {}",
                        self.lower[k], self.upper[k]
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl LeastSquares {
    /// Forgetting in [0, 10³] 1/s, the trace bound in (0, 10¹²].
    fn validate(&self, path: &str) -> Result<(), ConfigError> {
        check_range(
            &format!("{path}.forgetting"),
            self.forgetting,
            0.0,
            1e3,
            false,
        )?;
        check_range(
            &format!("{path}.max_trace"),
            self.max_trace,
            0.0,
            1e12,
            true,
        )
    }
}

impl GaussNewton {
    /// Option `name` at `at` is the exact sensitivity's only.
    fn needs_exact(&self, at: &str, name: &str) -> Result<(), ConfigError> {
        if self.sensitivity == Sensitivity::Exact {
            return Ok(());
        }
        Err(ConfigError::relation(
            at,
            format!("the {name} needs the exact sensitivity (set sensitivity to \"exact\")"),
        ))
    }
}
