//! The scenario: one serde config type that is the single source of truth for the CLI, the
//! tests, the WebAssembly API and the page URL. Every field has a default; the defaults
//! reproduce the paper's setting (Section V, Table I) plus the project's documented choices
//! where the paper is silent. Unknown fields are rejected; [`Scenario::validate`] names the
//! offending field and its allowed range.

use crate::controller::Gains;
use crate::estimator::UpdateLaw;
use crate::excitation::{Excitation, MAX_SINES};
use crate::noise::MEAN_ABS_TO_STD;
use crate::quadcopter::{N, Physical, THETA_PAPER, Theta, attitude_stiffness};
use crate::reference::{PositionReference, Reference, YawReference};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The drone's true parameters, as Θ or as physical quantities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PlantSpec {
    /// Θ directly (θ1…θ9 of Section V).
    Theta(Theta),
    /// Mass, drag, inertias and g; Θ is computed from them.
    Physical(Physical),
}

impl Default for PlantSpec {
    fn default() -> Self {
        Self::Theta(THETA_PAPER)
    }
}

/// The drone's initial state (m, rad, m/s, rad/s).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialState {
    /// q(t0) = [x, y, z, φ, θ, ψ].
    pub q: [f64; N],
    /// q̇(t0).
    pub qdot: [f64; N],
}

/// Measurement noise: zero-mean Gaussian, given by its mean absolute value per coordinate
/// (σ = mean_abs·√(π/2)), because that is what Table III's Case 1 column reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Mean |noise| on x, y, z (m) and φ, θ, ψ (rad).
    pub position_mean_abs: [f64; N],
    /// Mean |noise| on ẋ, ẏ, ż (m/s) and φ̇, θ̇, ψ̇ (rad/s); only Case 1 measures q̇.
    pub velocity_mean_abs: [f64; N],
}

impl Default for NoiseConfig {
    /// Table III, Case 1: ≈ 0.1 on x, y and ≈ 0.005 on z, φ, θ, ψ. The paper gives no
    /// velocity noise; we use the same figures per coordinate.
    fn default() -> Self {
        let n = [0.1, 0.1, 0.005, 0.005, 0.005, 0.005];
        Self {
            position_mean_abs: n,
            velocity_mean_abs: n,
        }
    }
}

impl NoiseConfig {
    /// Standard deviations (q, q̇).
    pub fn std(&self) -> ([f64; N], [f64; N]) {
        (
            self.position_mean_abs.map(|v| v * MEAN_ABS_TO_STD),
            self.velocity_mean_abs.map(|v| v * MEAN_ABS_TO_STD),
        )
    }
}

/// Θ̂(t0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum InitialEstimate {
    /// Θ̂(t0) = scale · Θ (default 0.5: every estimate starts 50 % off, except θ8 whose
    /// truth is 0).
    Scale(f64),
    /// Θ̂(t0) given explicitly.
    Values(Theta),
}

impl Default for InitialEstimate {
    fn default() -> Self {
        Self::Scale(0.5)
    }
}

/// How the estimated models start (the q(t0), q̇(t0) in (20) and (27)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelStartChoice {
    /// w(t0) = first position measurement; ẇ(t0) = first velocity measurement in Case 1
    /// and 0 (start at rest) in Cases 2 and 3, which measure no velocity.
    #[default]
    Measured,
    /// w(t0), ẇ(t0) = the drone's true initial state (for identity tests).
    Truth,
}

/// Case 1 settings (Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsCase {
    /// Run this case.
    pub enabled: bool,
    /// Diagonal of Γ in (5); ≥ 0, a zero freezes that parameter.
    pub gamma: Theta,
    /// Modifications of the update law (default: none, the paper's law).
    pub law: UpdateLaw,
}

impl Default for PhysicsCase {
    fn default() -> Self {
        Self {
            enabled: true,
            gamma: [20.0, 20.0, 2000.0, 2000.0, 2000.0, 20.0, 20.0, 20.0, 20.0],
            law: UpdateLaw::default(),
        }
    }
}

/// Case 2 settings (Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdmittanceCase {
    /// Run this case.
    pub enabled: bool,
    /// Diagonal of Γ in (22).
    pub gamma: Theta,
    /// Modifications of the update law (default: none, the paper's law).
    pub law: UpdateLaw,
    /// Diagonal of Λ1 (1/s).
    pub lambda1: [f64; N],
    /// Diagonal of Λ2 (1/s), Λ1 ≠ Λ2 entrywise.
    pub lambda2: [f64; N],
}

impl Default for AdmittanceCase {
    fn default() -> Self {
        Self {
            enabled: true,
            gamma: [20.0, 20.0, 4000.0, 4000.0, 4000.0, 20.0, 20.0, 20.0, 2000.0],
            law: UpdateLaw::default(),
            lambda1: [20.0; N],
            lambda2: [2.0; N],
        }
    }
}

/// Case 3 settings (Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NestedCase {
    /// Run this case.
    pub enabled: bool,
    /// Diagonal of Γ in (28).
    pub gamma: Theta,
    /// Modifications of the update law (default: none, the paper's law).
    pub law: UpdateLaw,
    /// Diagonal of Λ (1/s).
    pub lambda: [f64; N],
}

impl Default for NestedCase {
    fn default() -> Self {
        Self {
            enabled: true,
            gamma: [20.0, 20.0, 4000.0, 4000.0, 4000.0, 20.0, 20.0, 20.0, 2000.0],
            law: UpdateLaw::default(),
            lambda: [5.0, 5.0, 5.0, 100.0, 100.0, 100.0],
        }
    }
}

/// Which cases run and their gains.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Cases {
    /// Case 1.
    pub physics: PhysicsCase,
    /// Case 2.
    pub admittance: AdmittanceCase,
    /// Case 3.
    pub nested: NestedCase,
}

/// A complete, reproducible experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The drone's true parameters.
    pub plant: PlantSpec,
    /// The drone's initial state.
    pub initial_state: InitialState,
    /// q^d.
    pub reference: Reference,
    /// PD gains (Section V).
    pub controller: Gains,
    /// η.
    pub excitation: Excitation,
    /// Measurement noise.
    pub noise: NoiseConfig,
    /// Seed of the noise generator, 0 ≤ seed ≤ 2⁵³ − 1 (so that it survives JSON in JS).
    pub seed: u64,
    /// Integration step (s).
    pub dt: f64,
    /// Simulated time (s); the run takes round(horizon/dt) steps.
    pub horizon: f64,
    /// Keep one history sample every this many steps (metrics use every step).
    pub record_every: u32,
    /// Metrics (Table III, RMS against the truth) cover samples at t ≥ metrics_start (s);
    /// 0 = the whole run, as the paper's Table III.
    pub metrics_start: f64,
    /// Window of the persistent-excitation monitor (s; Lemma 1's T).
    pub monitor_window: f64,
    /// Θ̂(t0).
    pub initial_estimate: InitialEstimate,
    /// w(t0), ẇ(t0).
    pub model_start: ModelStartChoice,
    /// Estimators.
    pub cases: Cases,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            plant: PlantSpec::default(),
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
            cases: Cases::default(),
        }
    }
}

/// A configuration error naming the field (a JSON path such as `cases.admittance.lambda1[2]`)
/// and what is allowed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// Path of the offending field.
    pub field: String,
    /// What is wrong and the allowed range.
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() || self.field == "." {
            write!(f, "invalid scenario: {}", self.message)
        } else {
            write!(
                f,
                "invalid scenario field `{}`: {}",
                self.field, self.message
            )
        }
    }
}

impl std::error::Error for ConfigError {}

fn err(field: impl Into<String>, message: impl Into<String>) -> ConfigError {
    ConfigError {
        field: field.into(),
        message: message.into(),
    }
}

/// Largest seed accepted: integers above 2⁵³ − 1 do not survive a JavaScript number.
pub const MAX_SEED: u64 = (1 << 53) - 1;
/// Largest number of integration steps in one run (bounds the run time).
pub const MAX_STEPS: f64 = 2e7;
/// Largest horizon (s).
pub const MAX_HORIZON: f64 = 3600.0;
/// RK4 is stable on the negative real axis for h·λ < 2.785; we keep a margin.
pub const MAX_DT_TIMES_LAMBDA: f64 = 2.0;
/// Largest accepted ω·dt for an excitation sine (≥ 12 steps per period).
pub const MAX_OMEGA_DT: f64 = 0.5;

/// Checks a number is finite and within [lo, hi] (bounds inclusive unless `open_lo`).
fn check_range(field: &str, v: f64, lo: f64, hi: f64, open_lo: bool) -> Result<(), ConfigError> {
    let ok = v.is_finite() && (if open_lo { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let lb = if open_lo { "(" } else { "[" };
        Err(err(
            field,
            format!("must be a finite number in {lb}{lo}, {hi}], got {v}"),
        ))
    }
}

fn check_all(field: &str, vs: &[f64], lo: f64, hi: f64, open_lo: bool) -> Result<(), ConfigError> {
    for (i, &v) in vs.iter().enumerate() {
        check_range(&format!("{field}[{i}]"), v, lo, hi, open_lo)?;
    }
    Ok(())
}

fn validate_law(field: &str, law: &UpdateLaw, horizon: f64) -> Result<(), ConfigError> {
    if let Some(b) = &law.projection {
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
        for k in 0..crate::quadcopter::P {
            if b.lower[k] > b.upper[k] {
                return Err(err(
                    format!("{field}.projection.upper[{k}]"),
                    format!("must be ≥ lower[{k}] = {}, got {}", b.lower[k], b.upper[k]),
                ));
            }
        }
    }
    if let Some(a) = &law.anneal {
        check_range(&format!("{field}.anneal.start"), a.start, 0.0, 1e6, false)?;
        check_range(&format!("{field}.anneal.time"), a.time, 0.0, 1e6, true)?;
    }
    check_all(
        &format!("{field}.freeze_until"),
        &law.freeze_until,
        0.0,
        horizon.max(0.0) + 1e6,
        false,
    )?;
    if let Some(w) = law.high_pass_angles {
        if !field.ends_with("physics.law") {
            return Err(err(
                format!("{field}.high_pass_angles"),
                "only Case 1 (cases.physics.law) supports high_pass_angles",
            ));
        }
        check_range(&format!("{field}.high_pass_angles"), w, 0.0, 1e3, true)?;
    }
    if let Some(mu) = law.normalize {
        check_range(&format!("{field}.normalize"), mu, 0.0, 1e9, false)?;
    }
    if let Some(ls) = &law.least_squares {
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

impl Scenario {
    /// The paper's setting with all three cases (the default).
    pub fn paper() -> Self {
        Self::default()
    }

    /// Named presets: `paper` (all three cases), `case1`, `case2`, `case3` (one case each),
    /// and the "all nine" presets `nine` (all three), `nine-case1`, `nine-case2`,
    /// `nine-case3` (see [`Scenario::all_nine`]).
    pub fn preset(name: &str) -> Option<Self> {
        let only = |mut s: Self, k: u8| {
            s.cases.physics.enabled = k == 1;
            s.cases.admittance.enabled = k == 2;
            s.cases.nested.enabled = k == 3;
            s
        };
        Some(match name {
            "paper" => Self::paper(),
            "case1" => only(Self::paper(), 1),
            "case2" => only(Self::paper(), 2),
            "case3" => only(Self::paper(), 3),
            "nine" => Self::all_nine(),
            "nine-case1" => only(Self::all_nine(), 1),
            "nine-case2" => only(Self::all_nine(), 2),
            "nine-case3" => only(Self::all_nine(), 3),
            _ => return None,
        })
    }

    /// Names accepted by [`Scenario::preset`].
    pub const PRESETS: [&'static str; 8] = [
        "paper",
        "case1",
        "case2",
        "case3",
        "nine",
        "nine-case1",
        "nine-case2",
        "nine-case3",
    ];

    /// The "all nine" scenario: excitation and ψ^d designed from the loop dynamics so that
    /// every parameter influences the outputs (issue 5; README "Beyond the paper").
    ///
    /// - Torques: large low-frequency terms (17 sin 12t on τφ, τθ; 25 sin 5.3t on τψ) plus a
    ///   comb up to ≈ 330 rad/s, where the attitude loop's fast pole (≈ 487 rad/s) makes the
    ///   angles depend on 1/I; the PD feedback cancels most torque excitation below that.
    /// - ψ^d = 0.5 sin(2πt/10) and the yaw excitation make ψ̇ ≠ 0, without which θ5…θ8 have no
    ///   effect at all. Thrust: three sines around the altitude loop's bandwidth.
    /// - Horizon 200 s. Roll/pitch stay within ≈ 15°, yaw within ≈ ±1.3 rad.
    /// - Update laws (tuned on seeds 101–110, never on the test seeds 1–20): Case 1
    ///   Γ = diag(8, 4, 2000, 2000, 2000, 40, 40, 20, 8), θ6…θ8 frozen for t < 20 s, Γ annealed
    ///   as 1/(1 + (t − 30)/20) after 30 s, projection onto a physical box; Case 3
    ///   Λ = diag(5, 5, 5, 20, 20, 20), Γ = diag(20, 20, 4e4, 4e4, 4e4, 200, 200, 200, 2000),
    ///   projection, annealing after 60 s; Case 2 keeps Table I's gains (no variant found
    ///   that helps it).
    pub fn all_nine() -> Self {
        use crate::estimator::{Anneal, Bounds};
        use crate::excitation::Sine;
        let mut s = Self::paper();
        s.horizon = 200.0;
        s.reference.yaw = YawReference::Sine {
            amplitude: 0.5,
            period: 10.0,
            phase: 0.0,
            offset: 0.0,
        };
        s.excitation = Excitation {
            force: vec![
                Sine::new(2.0, 1.3, 0.0),
                Sine::new(2.0, 3.7, 1.0),
                Sine::new(2.0, 9.1, 2.0),
            ],
            tau_phi: vec![
                Sine::new(17.0, 12.0, 0.0),
                Sine::new(1.0, 41.0, 1.0),
                Sine::new(1.0, 127.0, 2.0),
                Sine::new(1.0, 331.0, 0.5),
            ],
            tau_theta: vec![
                Sine::new(17.0, 13.7, 0.5),
                Sine::new(1.0, 47.0, 0.3),
                Sine::new(1.0, 139.0, 1.1),
                Sine::new(1.0, 293.0, 2.2),
            ],
            tau_psi: vec![
                Sine::new(25.0, 5.3, 1.0),
                Sine::new(1.0, 53.0, 0.0),
                Sine::new(1.0, 151.0, 1.5),
                Sine::new(1.0, 277.0, 0.7),
            ],
        };
        // 1/m in [0.1, 20] 1/kg, A/m in [0, 5], 1/I in [1, 300] (the upper end keeps the
        // model's attitude pole θ̂·k_d inside RK4's stability region at dt = 1 ms), inertia
        // ratios in [−5, 5], g in [1, 30].
        let bounds = Bounds {
            lower: [0.1, 0.0, 1.0, 1.0, 1.0, -5.0, -5.0, -5.0, 1.0],
            upper: [20.0, 5.0, 300.0, 300.0, 300.0, 5.0, 5.0, 5.0, 30.0],
        };
        s.cases.physics.gamma = [8.0, 4.0, 2000.0, 2000.0, 2000.0, 40.0, 40.0, 20.0, 8.0];
        s.cases.physics.law = UpdateLaw {
            projection: Some(bounds.clone()),
            anneal: Some(Anneal {
                start: 30.0,
                time: 20.0,
            }),
            freeze_until: [0.0, 0.0, 0.0, 0.0, 0.0, 20.0, 20.0, 20.0, 0.0],
            high_pass_angles: None,
            normalize: None,
            least_squares: None,
        };
        s.cases.nested.lambda = [5.0, 5.0, 5.0, 20.0, 20.0, 20.0];
        s.cases.nested.gamma = [20.0, 20.0, 4e4, 4e4, 4e4, 200.0, 200.0, 200.0, 2000.0];
        s.cases.nested.law = UpdateLaw {
            projection: Some(bounds),
            anneal: Some(Anneal {
                start: 60.0,
                time: 20.0,
            }),
            freeze_until: [0.0; 9],
            high_pass_angles: None,
            normalize: None,
            least_squares: None,
        };
        s
    }

    /// Parses JSON (missing fields take their defaults) and validates.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err("", format!("not valid JSON: {e}")))?;
        Self::from_value(value)
    }

    /// Deserializes from a JSON value (missing fields take their defaults) and validates.
    pub fn from_value(value: serde_json::Value) -> Result<Self, ConfigError> {
        if !value.is_object() {
            return Err(err("", "the scenario must be a JSON object"));
        }
        let s: Self = serde_path_to_error::deserialize(value)
            .map_err(|e| err(e.path().to_string(), e.inner().to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Pretty JSON of the whole scenario.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("scenario serializes")
    }

    /// The drone's true Θ.
    pub fn theta_true(&self) -> Theta {
        match &self.plant {
            PlantSpec::Theta(t) => *t,
            PlantSpec::Physical(p) => p.theta(),
        }
    }

    /// Θ̂(t0).
    pub fn theta0(&self) -> Theta {
        match &self.initial_estimate {
            InitialEstimate::Scale(s) => self.theta_true().map(|v| s * v),
            InitialEstimate::Values(v) => *v,
        }
    }

    /// Number of integration steps.
    pub fn steps(&self) -> u64 {
        (self.horizon / self.dt).round() as u64
    }

    /// The stiffest pole the integrator must resolve (rad/s): the drone's attitude loop
    /// (≈ θ3·k_d) and the filters' Λ.
    pub fn stiffness(&self) -> f64 {
        let th = self.theta_true();
        let g = &self.controller;
        let mut lam: f64 = 0.0;
        for j in 0..3 {
            lam = lam.max(attitude_stiffness(th[2 + j], g.kp_att[j], g.kd_att[j]));
            lam = lam.max(attitude_stiffness(th[0], g.kp_pos[j], g.kd_pos[j]));
        }
        let c = &self.cases;
        if c.admittance.enabled {
            for v in c.admittance.lambda1.iter().chain(&c.admittance.lambda2) {
                lam = lam.max(*v);
            }
        }
        if c.nested.enabled {
            for v in &c.nested.lambda {
                lam = lam.max(*v);
            }
        }
        lam
    }

    /// Checks every field; the error names the first offending one and the allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        // Plant.
        match &self.plant {
            PlantSpec::Theta(t) => {
                check_all("plant.theta", t, -1e6, 1e6, false)?;
                for (k, name) in [(0, "1/m"), (2, "1/Ixx"), (3, "1/Iyy"), (4, "1/Izz")] {
                    check_range(&format!("plant.theta[{k}]"), t[k], 0.0, 1e6, true)
                        .map_err(|e| err(e.field, format!("θ{} = {name} {}", k + 1, e.message)))?;
                }
                check_range("plant.theta[1]", t[1], 0.0, 1e6, false)?;
            }
            PlantSpec::Physical(p) => {
                check_range("plant.physical.mass", p.mass, 0.0, 1e6, true)?;
                check_range("plant.physical.drag", p.drag, 0.0, 1e6, false)?;
                check_range("plant.physical.ixx", p.ixx, 0.0, 1e6, true)?;
                check_range("plant.physical.iyy", p.iyy, 0.0, 1e6, true)?;
                check_range("plant.physical.izz", p.izz, 0.0, 1e6, true)?;
                check_range("plant.physical.g", p.g, -1e3, 1e3, false)?;
            }
        }
        // Initial state.
        check_all(
            "initial_state.q",
            &self.initial_state.q[..3],
            -1e4,
            1e4,
            false,
        )?;
        for i in 3..5 {
            check_range(
                &format!("initial_state.q[{i}]"),
                self.initial_state.q[i],
                -1.2,
                1.2,
                false,
            )?;
        }
        check_range(
            "initial_state.q[5]",
            self.initial_state.q[5],
            -10.0,
            10.0,
            false,
        )?;
        check_all(
            "initial_state.qdot",
            &self.initial_state.qdot,
            -1e3,
            1e3,
            false,
        )?;
        // Reference.
        if let PositionReference::Hover(p) = &self.reference.position {
            check_all("reference.position.hover", p, -1e4, 1e4, false)?;
        }
        match self.reference.yaw {
            YawReference::Constant(v) => {
                check_range("reference.yaw.constant", v, -10.0, 10.0, false)?
            }
            YawReference::Sine {
                amplitude,
                period,
                phase,
                offset,
            } => {
                check_range("reference.yaw.sine.amplitude", amplitude, -3.0, 3.0, false)?;
                check_range("reference.yaw.sine.period", period, 0.0, 1e6, true)?;
                check_range("reference.yaw.sine.phase", phase, -1e3, 1e3, false)?;
                check_range("reference.yaw.sine.offset", offset, -10.0, 10.0, false)?;
            }
        }
        // Controller.
        let g = &self.controller;
        check_all("controller.kp_pos", &g.kp_pos, 0.0, 1e4, true)?;
        check_all("controller.kd_pos", &g.kd_pos, 0.0, 1e4, true)?;
        check_all("controller.kp_att", &g.kp_att, 0.0, 1e4, true)?;
        check_all("controller.kd_att", &g.kd_att, 0.0, 1e4, true)?;
        check_range("controller.g", g.g, 0.0, 1e3, true)?;
        // Step size and horizon.
        check_range("dt", self.dt, 0.0, 0.01, true)?;
        let lam = self.stiffness();
        let dt_max = MAX_DT_TIMES_LAMBDA / lam;
        if self.dt > dt_max {
            return Err(err(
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
            return Err(err(
                "horizon",
                format!(
                    "horizon/dt must be between 1 and {MAX_STEPS:.0e} steps, got {:.3e}",
                    self.horizon / self.dt
                ),
            ));
        }
        if self.record_every == 0 || self.record_every > 1_000_000 {
            return Err(err(
                "record_every",
                format!(
                    "must be an integer in [1, 1000000], got {}",
                    self.record_every
                ),
            ));
        }
        check_range(
            "metrics_start",
            self.metrics_start,
            0.0,
            self.horizon,
            false,
        )
        .map_err(|e| {
            err(
                e.field,
                format!("{} (0 ≤ metrics_start ≤ horizon)", e.message),
            )
        })?;
        if !(self.monitor_window.is_finite()
            && self.monitor_window >= self.dt
            && self.monitor_window <= MAX_HORIZON)
        {
            return Err(err(
                "monitor_window",
                format!(
                    "must be a finite number in [dt, {MAX_HORIZON}] s, got {}",
                    self.monitor_window
                ),
            ));
        }
        // Excitation.
        let names = ["force", "tau_phi", "tau_theta", "tau_psi"];
        for (c, sines) in self.excitation.channels().iter().enumerate() {
            let f = format!("excitation.{}", names[c]);
            if sines.len() > MAX_SINES {
                return Err(err(
                    f,
                    format!("at most {MAX_SINES} sines per channel, got {}", sines.len()),
                ));
            }
            for (i, s) in sines.iter().enumerate() {
                check_range(
                    &format!("{f}[{i}].amplitude"),
                    s.amplitude,
                    -1e4,
                    1e4,
                    false,
                )?;
                let wmax = MAX_OMEGA_DT / self.dt;
                check_range(
                    &format!("{f}[{i}].frequency"),
                    s.frequency,
                    0.0,
                    wmax,
                    false,
                )
                .map_err(|e| {
                    err(
                        e.field,
                        format!("{} (rad/s; ω·dt ≤ {MAX_OMEGA_DT})", e.message),
                    )
                })?;
                check_range(&format!("{f}[{i}].phase"), s.phase, -1e3, 1e3, false)?;
            }
        }
        // Noise and seed.
        check_all(
            "noise.position_mean_abs",
            &self.noise.position_mean_abs,
            0.0,
            1e3,
            false,
        )?;
        check_all(
            "noise.velocity_mean_abs",
            &self.noise.velocity_mean_abs,
            0.0,
            1e3,
            false,
        )?;
        if self.seed > MAX_SEED {
            return Err(err(
                "seed",
                format!("must be an integer in [0, {MAX_SEED}], got {}", self.seed),
            ));
        }
        // Initial estimate.
        match &self.initial_estimate {
            InitialEstimate::Scale(s) => {
                check_range("initial_estimate.scale", *s, -1e3, 1e3, false)?
            }
            InitialEstimate::Values(v) => {
                check_all("initial_estimate.values", v, -1e6, 1e6, false)?
            }
        }
        // Cases.
        let c = &self.cases;
        if !(c.physics.enabled || c.admittance.enabled || c.nested.enabled) {
            return Err(err(
                "cases",
                "enable at least one of physics, admittance, nested",
            ));
        }
        check_all("cases.physics.gamma", &c.physics.gamma, 0.0, 1e7, false)?;
        check_all(
            "cases.admittance.gamma",
            &c.admittance.gamma,
            0.0,
            1e7,
            false,
        )?;
        check_all("cases.nested.gamma", &c.nested.gamma, 0.0, 1e7, false)?;
        check_all(
            "cases.admittance.lambda1",
            &c.admittance.lambda1,
            0.0,
            1e4,
            true,
        )?;
        check_all(
            "cases.admittance.lambda2",
            &c.admittance.lambda2,
            0.0,
            1e4,
            true,
        )?;
        for i in 0..N {
            let (a, b) = (c.admittance.lambda1[i], c.admittance.lambda2[i]);
            if (a - b).abs() < 1e-3 * a.max(b) {
                return Err(err(
                    format!("cases.admittance.lambda2[{i}]"),
                    format!(
                        "must differ from lambda1[{i}] = {a} by at least 0.1 % (Theorem 2 needs Λ1 ≠ Λ2), got {b}"
                    ),
                ));
            }
        }
        check_all("cases.nested.lambda", &c.nested.lambda, 0.0, 1e4, true)?;
        for (name, law) in [
            ("physics", &c.physics.law),
            ("admittance", &c.admittance.law),
            ("nested", &c.nested.law),
        ] {
            validate_law(&format!("cases.{name}.law"), law, self.horizon)?;
        }
        Ok(())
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
