//! Validation of the scenario-level fields; each subsystem's own config is checked by its
//! type (`Gains::validate`, `Reference::validate`, `Excitation::validate`,
//! `NoiseConfig::validate`, each case's `CaseConfig::validate`).

use super::config::{InitialEstimate, Scenario};
use super::plant::PlantSpec;
use crate::error::{ConfigError, check_all, check_range};
use crate::model::quadcopter::attitude_stiffness;

/// Largest seed accepted: integers above 2⁵³ − 1 do not survive a JavaScript number.
pub const MAX_SEED: u64 = (1 << 53) - 1;
/// Largest number of integration steps in one run (bounds the run time).
pub const MAX_STEPS: f64 = 2e7;
/// Largest horizon (s).
pub const MAX_HORIZON: f64 = 3600.0;
/// Largest memory the recorded history of one run may take (bytes): every series keeps
/// `steps / record_every + 2` samples of 8 bytes (see [`Scenario::history_bytes`]).
pub const MAX_HISTORY_BYTES: u64 = 512 << 20;
pub use crate::model::integrator::MAX_DT_TIMES_LAMBDA;

impl Scenario {
    /// The stiffest pole the integrator must resolve (rad/s): the drone's attitude loop
    /// (≈ θ3·k_d), its position loop, and the enabled cases' filters.
    pub fn stiffness(&self) -> f64 {
        let g = &self.controller;
        let mut lam: f64 = 0.0;
        // With `plant.events`, Θ moves between the values at the events' ends.
        for th in self.schedule().extremes() {
            for j in 0..3 {
                lam = lam.max(g.attitude_pole(th[2 + j], j));
                lam = lam.max(attitude_stiffness(th[0], g.kp_pos[j], g.kd_pos[j]));
            }
        }
        for c in self.cases.all().iter().filter(|c| c.enabled()) {
            lam = lam.max(c.stiffness());
        }
        lam
    }

    /// Number of recorded series: t, q and its measurement (6 + 6), the true Θ(t) (9, only
    /// with `plant.events`), and per enabled case its output w (6), its estimate Θ̂ (9) and
    /// its theory series.
    pub fn history_series(&self) -> u64 {
        let per_case: u64 = self
            .cases
            .all()
            .iter()
            .filter(|c| c.enabled())
            .map(|c| 6 + 9 + c.info().theory.len() as u64)
            .sum();
        let truth = if self.plant.events.is_empty() { 0 } else { 9 };
        1 + 12 + truth + per_case
    }

    /// Memory of the recorded history (bytes): samples per series (`steps / record_every + 2`,
    /// as allocated by the simulation) × series × 8 bytes.
    pub fn history_bytes(&self) -> u64 {
        let samples = self.steps() / u64::from(self.record_every.max(1)) + 2;
        samples
            .saturating_mul(self.history_series())
            .saturating_mul(8)
    }

    /// Checks every field; the error names the first offending one and the allowed range.
    /// With `prior_adapted`, the prior must be physical and the effective scenario (what the
    /// run uses, [`Scenario::effective`]) is checked.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.prior_adapted {
            let InitialEstimate::Physical(p) = &self.initial_estimate else {
                return Err(ConfigError::relation(
                    "prior_adapted",
                    "needs a prior as physical quantities: initial_estimate {\"physical\": {…}}",
                ));
            };
            p.validate("initial_estimate.physical")?;
            return self.effective().validate();
        }
        self.validate_fields()
    }

    fn validate_fields(&self) -> Result<(), ConfigError> {
        self.validate_plant()?;
        self.validate_initial_state()?;
        self.reference.validate("reference")?;
        if let Some(sw) = &self.reference.switch {
            check_range("reference.switch.at", sw.at, 0.0, self.horizon, false)
                .map_err(|e| e.with_note("0 ≤ at ≤ horizon"))?;
        }
        self.controller.validate("controller")?;
        self.validate_timing()?;
        self.excitation.validate("excitation", self.dt)?;
        self.noise.validate("noise")?;
        self.alarm.validate("alarm", self.dt, self.horizon)?;
        self.forecast.validate("forecast", self.dt, self.horizon)?;
        if self.seed > MAX_SEED {
            return Err(ConfigError::invalid(
                "seed",
                format!("must be an integer in [0, {MAX_SEED}], got {}", self.seed),
            ));
        }
        match &self.initial_estimate {
            InitialEstimate::Scale(s) => {
                check_range("initial_estimate.scale", *s, -1e3, 1e3, false)?
            }
            InitialEstimate::Values(v) => {
                check_all("initial_estimate.values", v, -1e6, 1e6, false)?
            }
            InitialEstimate::Physical(p) => p.validate("initial_estimate.physical")?,
        }
        self.validate_cases()
    }

    fn validate_plant(&self) -> Result<(), ConfigError> {
        self.validate_plant_spec()?;
        crate::inputs::schedule::validate_events("plant.events", &self.plant.events, self.horizon)?;
        check_range(
            "plant.quadratic_drag",
            self.plant.quadratic_drag,
            0.0,
            1e3,
            false,
        )
        .map_err(|e| e.with_note("c in kg/m of the drag force −c·‖v‖·v"))?;
        if let Some(w) = &self.plant.wind {
            w.validate("plant.wind", self.dt)?;
        }
        let lag = self.plant.motor_lag;
        check_range("plant.motor_lag", lag, 0.0, 1.0, false)?;
        if lag > 0.0 && self.dt > 2.0 * lag {
            return Err(ConfigError::invalid(
                "plant.motor_lag",
                format!(
                    "τ = {lag} s is too fast for dt = {} s: RK4 needs dt ≤ 2τ; use \
                     plant.motor_lag ≥ {} s or a smaller dt",
                    self.dt,
                    self.dt / 2.0
                ),
            ));
        }
        Ok(())
    }

    fn validate_plant_spec(&self) -> Result<(), ConfigError> {
        match &self.plant.spec {
            PlantSpec::Theta(t) => {
                check_all("plant.theta", t, -1e6, 1e6, false)?;
                for (k, name) in [(0, "1/m"), (2, "1/Ixx"), (3, "1/Iyy"), (4, "1/Izz")] {
                    check_range(&format!("plant.theta[{k}]"), t[k], 0.0, 1e6, true)
                        .map_err(|e| e.with_note(format!("θ{} = {name}", k + 1)))?;
                }
                check_range("plant.theta[1]", t[1], 0.0, 1e6, false)
            }
            PlantSpec::Physical(p) => p.validate("plant.physical"),
        }
    }

    fn validate_initial_state(&self) -> Result<(), ConfigError> {
        let q = &self.initial_state.q;
        check_all("initial_state.q", &q[..3], -1e4, 1e4, false)?;
        for i in 3..5 {
            check_range(&format!("initial_state.q[{i}]"), q[i], -1.2, 1.2, false)?;
        }
        check_range("initial_state.q[5]", q[5], -10.0, 10.0, false)?;
        check_all(
            "initial_state.qdot",
            &self.initial_state.qdot,
            -1e3,
            1e3,
            false,
        )
    }

    /// The error of a horizon/dt outside 1…[`MAX_STEPS`] steps. Both fields make the count;
    /// the error names the one further, in decades, from the paper's values (dt = 1 ms,
    /// horizon = 100 s), which is the one a user most likely mistyped (a dt of 1e-9 s names
    /// `dt`, a horizon of 3000 s at dt = 0.1 ms names `horizon`), and states both remedies.
    fn step_count_error(&self) -> ConfigError {
        let steps = self.horizon / self.dt;
        // The factor by which each is off (≥ 1): its distance in decades, without a log.
        let off = |x: f64, paper: f64| (x / paper).max(paper / x);
        let dt_off = off(self.dt, 1e-3);
        let horizon_off = off(self.horizon, 100.0);
        let message = if self.steps() == 0 {
            format!(
                "horizon/dt must round to at least 1 step, got {steps:.3}: horizon ≥ {:.3e} s for dt = {:.3e} s, \
                 or dt ≤ {:.3e} s for horizon = {:.3e} s",
                self.dt / 2.0,
                self.dt,
                2.0 * self.horizon,
                self.horizon
            )
        } else {
            format!(
                "horizon/dt must be at most {MAX_STEPS:.0e} steps, got {steps:.3e}: dt ≥ {:.3e} s for horizon = {} s, \
                 or horizon ≤ {:.3e} s for dt = {:.3e} s",
                self.horizon / MAX_STEPS,
                self.horizon,
                self.dt * MAX_STEPS,
                self.dt
            )
        };
        ConfigError::relation(
            if dt_off > horizon_off {
                "dt"
            } else {
                "horizon"
            },
            message,
        )
    }

    /// dt against the stiffest pole, horizon, record_every, metrics_start, monitor_window.
    fn validate_timing(&self) -> Result<(), ConfigError> {
        check_range("dt", self.dt, 0.0, 0.01, true)?;
        let lam = self.stiffness();
        let dt_max = MAX_DT_TIMES_LAMBDA / lam;
        if self.dt > dt_max {
            return Err(ConfigError::relation(
                "dt",
                format!(
                    "must be in (0, {dt_max:.3e}] s for this scenario: its stiffest pole is {lam:.1} rad/s \
                     and RK4 needs dt·λ ≤ {MAX_DT_TIMES_LAMBDA}; got {}",
                    self.dt
                ),
            ));
        }
        check_range("horizon", self.horizon, 0.0, MAX_HORIZON, true)?;
        if self.horizon / self.dt > MAX_STEPS || self.steps() == 0 {
            return Err(self.step_count_error());
        }
        if self.record_every == 0 || self.record_every > 1_000_000 {
            return Err(ConfigError::invalid(
                "record_every",
                format!(
                    "must be an integer in [1, 1000000], got {}",
                    self.record_every
                ),
            ));
        }
        self.validate_history_budget()?;
        check_range(
            "metrics_start",
            self.metrics_start,
            0.0,
            self.horizon,
            false,
        )
        .map_err(|e| e.with_note("0 ≤ metrics_start ≤ horizon"))?;
        if !(self.monitor_window.is_finite()
            && self.monitor_window >= self.dt
            && self.monitor_window <= MAX_HORIZON)
        {
            return Err(ConfigError::relation(
                "monitor_window",
                format!(
                    "must be a finite number in [dt, {MAX_HORIZON}] s, got {}",
                    self.monitor_window
                ),
            ));
        }
        Ok(())
    }

    /// The recorded history must fit [`MAX_HISTORY_BYTES`]: names `record_every` and the
    /// smallest value that fits for this horizon and dt.
    fn validate_history_budget(&self) -> Result<(), ConfigError> {
        let bytes = self.history_bytes();
        if bytes <= MAX_HISTORY_BYTES {
            return Ok(());
        }
        let series = self.history_series();
        let max_samples = MAX_HISTORY_BYTES / (series * 8);
        // Smallest k with steps / k + 2 ≤ max_samples.
        let min_every = self.steps() / max_samples.saturating_sub(2).max(1) + 1;
        let mb = |b: u64| b as f64 / f64::from(1 << 20);
        Err(ConfigError::relation(
            "record_every",
            format!(
                "must be in [{min_every}, 1000000] for horizon = {} s and dt = {} s: the recorded \
                 history ({} steps / record_every {} + 2 samples × {series} series × 8 bytes = {:.0} MB) \
                 must fit the budget of {:.0} MB; raise record_every or dt, or shorten the horizon",
                self.horizon,
                self.dt,
                self.steps(),
                self.record_every,
                mb(bytes),
                mb(MAX_HISTORY_BYTES)
            ),
        ))
    }

    /// At least one case, and each case's own fields.
    fn validate_cases(&self) -> Result<(), ConfigError> {
        let cases = self.cases.all();
        if !cases.iter().any(|c| c.enabled()) {
            let keys = crate::estimator::Cases::KEYS.join(", ");
            return Err(ConfigError::relation(
                "cases",
                format!("enable at least one of {keys}"),
            ));
        }
        for c in cases {
            c.validate(&format!("cases.{}", c.info().key), self.horizon)?;
        }
        Ok(())
    }
}
