//! The scenario type: its top-level fields and JSON parsing. Every field has a default; the
//! defaults reproduce the paper's setting (Section V, Table I) plus the project's documented
//! choices where the paper is silent. Unknown fields are rejected; [`Scenario::validate`]
//! names the offending field and its allowed range. The named presets are in
//! [`presets`](super::presets), the checks of the scenario-level fields in
//! [`validate`](super::validate) (each subsystem validates its own config beside its type:
//! `Gains::validate`, `Excitation::validate`, `UpdateLaw::validate`, each case's
//! `CaseConfig::validate`).

use super::forecast::ForecastConfig;
use super::plant::{Plant, PlantSpec};
use crate::error::{ConfigError, ErrorKind};
use crate::estimator::Cases;
use crate::inputs::excitation::Excitation;
use crate::inputs::noise::NoiseConfig;
use crate::inputs::reference::Reference;
use crate::model::controller::Gains;
use crate::model::quadcopter::{N, Physical, Theta};
use crate::monitor::alarm::AlarmConfig;
use serde::{Deserialize, Serialize};

/// The drone's initial state (m, rad, m/s, rad/s).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct InitialState {
    /// q(t0) = [x, y, z, φ, θ, ψ]: x, y, z in [−10⁴, 10⁴] m, φ and θ in [−1.2, 1.2] rad, ψ in
    /// [−10, 10] rad.
    pub q: [f64; N],
    /// q̇(t0) = [ẋ, ẏ, ż, φ̇, θ̇, ψ̇] (m/s, rad/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(inner(range(min = -1e3, max = 1e3))))]
    pub qdot: [f64; N],
}

/// Θ̂(t0), the initial estimate every case starts from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum InitialEstimate {
    /// Θ̂(t0) = scale · Θ (default 0.5: every estimate starts 50 % off, except θ8 whose
    /// truth is 0).
    Scale(#[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = -1e3, max = 1e3)))] f64),
    /// Θ̂(t0) given explicitly.
    Values(
        #[cfg_attr(not(target_arch = "wasm32"), schemars(inner(range(min = -1e6, max = 1e6))))]
        Theta,
    ),
    /// Θ̂(t0) from a guess of the physical quantities (a prior: what a user knows of a drone
    /// before identifying it).
    Physical(Physical),
}

impl Default for InitialEstimate {
    fn default() -> Self {
        Self::Scale(0.5)
    }
}

/// How the estimated models start (the q(t0), q̇(t0) in (20) and (27)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ModelStartChoice {
    /// w(t0) = first position measurement; ẇ(t0) = first velocity measurement in Case 1
    /// and 0 (start at rest) in Cases 2 and 3, which measure no velocity.
    #[default]
    Measured,
    /// w(t0), ẇ(t0) = the drone's true initial state (for identity tests).
    Truth,
}

/// A complete, reproducible experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The drone: its true parameters at t = 0, their schedule, unmodelled drag.
    pub plant: Plant,
    /// The drone's initial state.
    pub initial_state: InitialState,
    /// The desired trajectory q^d (Section V).
    pub reference: Reference,
    /// PD gains (Section V).
    pub controller: Gains,
    /// The known excitation η added to the drone's input and to every model's (Lemma 1).
    pub excitation: Excitation,
    /// Measurement noise.
    pub noise: NoiseConfig,
    /// Seed of the noise generator, 0 ≤ seed ≤ 2⁵³ − 1 (so that it survives JSON in JS).
    #[cfg_attr(
        not(target_arch = "wasm32"),
        schemars(range(max = 9_007_199_254_740_991u64))
    )]
    pub seed: u64,
    /// Integration step (s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 0.01), extend("exclusiveMinimum" = 0.0)))]
    pub dt: f64,
    /// Simulated time (s); the run takes round(horizon/dt) steps.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 3600.0), extend("exclusiveMinimum" = 0.0)))]
    pub horizon: f64,
    /// Keep one history sample every this many steps (metrics use every step).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 1, max = 1_000_000)))]
    pub record_every: u32,
    /// Metrics (Table III, RMS against the truth) cover samples at t ≥ metrics_start (s);
    /// 0 = the whole run, as the paper's Table III.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 3600.0)))]
    pub metrics_start: f64,
    /// Window of the persistent-excitation monitor (s; Lemma 1's T).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 3600.0), extend("exclusiveMinimum" = 0.0)))]
    pub monitor_window: f64,
    /// Θ̂(t0), every case's initial estimate.
    pub initial_estimate: InitialEstimate,
    /// Where the estimated models start: w(t0), ẇ(t0).
    pub model_start: ModelStartChoice,
    /// Derive what depends on the drone from the prior (`initial_estimate.physical`), never
    /// from `plant`: η scaled by the prior's mass and inertias (relative to the paper's
    /// drone), dt shrunk to 1/λ_prior if needed (λ_prior the prior's fastest attitude pole),
    /// the update laws' projection boxes around the prior. The run uses
    /// [`Scenario::effective`]; a user identifying a new drone replaces only `plant` and
    /// `initial_estimate`.
    pub prior_adapted: bool,
    /// The intent-change detector run on every case's output error (default off).
    #[serde(skip_serializing_if = "AlarmConfig::is_default")]
    pub alarm: AlarmConfig,
    /// Forecasts of every case's inferred trajectory (default off).
    #[serde(skip_serializing_if = "ForecastConfig::is_default")]
    pub forecast: ForecastConfig,
    /// The estimators (cases): which run, and their settings.
    pub cases: Cases,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            plant: Plant::default(),
            initial_state: InitialState::default(),
            reference: Reference::default(),
            controller: Gains::default(),
            excitation: Excitation::default(),
            noise: NoiseConfig::default(),
            seed: 1,
            dt: 1e-3,
            horizon: 100.0,
            record_every: 20,
            metrics_start: 0.0,
            monitor_window: 10.0,
            initial_estimate: InitialEstimate::default(),
            model_start: ModelStartChoice::default(),
            prior_adapted: false,
            alarm: AlarmConfig::default(),
            forecast: ForecastConfig::default(),
            cases: Cases::default(),
        }
    }
}

impl Scenario {
    /// Parses JSON (missing fields take their defaults) and validates.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            ConfigError::new("", ErrorKind::NotJson(format!("not valid JSON: {e}")))
        })?;
        Self::from_value(value)
    }

    /// Deserializes from a JSON value (missing fields take their defaults) and validates.
    pub fn from_value(value: serde_json::Value) -> Result<Self, ConfigError> {
        if !value.is_object() {
            return Err(ConfigError::new(
                "",
                ErrorKind::NotJson("the scenario must be a JSON object".into()),
            ));
        }
        let s: Self = serde_path_to_error::deserialize(value)
            .map_err(|e| ConfigError::from_serde(e.path().to_string(), e.inner().to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Pretty JSON of the whole scenario.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("scenario serializes")
    }

    /// The drone's true Θ at t = 0 (with `plant.events` it then follows
    /// [`Scenario::schedule`]).
    pub fn theta_true(&self) -> Theta {
        match &self.plant.spec {
            PlantSpec::Theta(t) => *t,
            PlantSpec::Physical(p) => p.theta(),
        }
    }

    /// The drone's Θ(t) step by step (`plant.events`).
    pub fn schedule(&self) -> crate::inputs::schedule::Schedule {
        crate::inputs::schedule::Schedule::new(self.theta_true(), &self.plant.events, self.dt)
    }

    /// The drone's true Θ at the horizon (Table II's truth).
    pub fn theta_final(&self) -> Theta {
        self.schedule().theta_at(self.steps())
    }

    /// Θ̂(t0).
    pub fn theta0(&self) -> Theta {
        match &self.initial_estimate {
            InitialEstimate::Scale(s) => self.theta_true().map(|v| s * v),
            InitialEstimate::Values(v) => *v,
            InitialEstimate::Physical(p) => p.theta(),
        }
    }

    /// Number of integration steps.
    pub fn steps(&self) -> u64 {
        (self.horizon / self.dt).round() as u64
    }

    /// True if `other` flies the same drone through the same measurements: every field but
    /// the estimators' (`cases`, `initial_estimate`, `model_start`, `metrics_start`,
    /// `monitor_window`) is equal. The drone's trajectory, its noisy measurements and the
    /// drone's history do not depend on the others.
    pub fn same_drone(&self, other: &Self) -> bool {
        self.plant == other.plant
            && self.initial_state == other.initial_state
            && self.reference == other.reference
            && self.controller == other.controller
            && self.excitation == other.excitation
            && self.noise == other.noise
            && self.seed == other.seed
            && self.dt == other.dt
            && self.horizon == other.horizon
            && self.record_every == other.record_every
            && self.prior_adapted == other.prior_adapted
            && (!self.prior_adapted || self.initial_estimate == other.initial_estimate)
    }

    /// True if a run of `other` has the same Cramér–Rao bound ([`crate::analysis::crlb`]) as a run of
    /// this one: the same drone ([`Scenario::same_drone`]) but for the noise seed and the
    /// recording period, which the noise-free trajectory and the noise's size do not depend on
    /// — unless the seed moves the drone itself (gusts, or a controller on measured state).
    pub fn same_bound(&self, other: &Self) -> bool {
        let mut o = other.clone();
        if !self.seed_moves_the_drone() {
            o.seed = self.seed;
        }
        o.record_every = self.record_every;
        self.same_drone(&o)
    }

    /// Whether the seed changes the drone's flight, not only its measurements: gusts
    /// (`plant.wind.gust_sd`) or a controller on the measured state (`controller.feedback`).
    pub fn seed_moves_the_drone(&self) -> bool {
        let gusts = self
            .plant
            .wind
            .as_ref()
            .is_some_and(|w| w.gust_sd.iter().any(|&s| s != 0.0));
        gusts || !self.controller.feedback.is_truth()
    }

    /// True if the settings every case shares (`initial_estimate`, `model_start`,
    /// `metrics_start`, `monitor_window`, `alarm`, `forecast`) are equal.
    pub fn same_case_context(&self, other: &Self) -> bool {
        self.alarm == other.alarm
            && self.forecast == other.forecast
            && self.initial_estimate == other.initial_estimate
            && self.model_start == other.model_start
            && self.metrics_start == other.metrics_start
            && self.monitor_window == other.monitor_window
    }

    /// Keeps only case number `number` enabled (the others off).
    pub fn only_case(mut self, number: u8) -> Self {
        for c in self.cases.all_mut() {
            let on = c.info().number == number;
            c.set_enabled(on);
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_round_trips() {
        let s = Scenario::default();
        s.validate().unwrap();
        let back = Scenario::from_json(&s.to_json()).unwrap();
        assert_eq!(s, back);
        assert_eq!(Scenario::from_json("{}").unwrap(), s);
    }
}
