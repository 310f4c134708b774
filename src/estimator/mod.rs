//! The estimators ("cases") and their contract.
//!
//! A case is one unit: its file holds its settings type (defaults, validation), its static
//! description ([`CaseInfo`]: number, names, what it measures, the paper's figures for it),
//! its construction and its estimator. The rest of the crate sees a case only through the
//! two traits below, so adding an estimator is one new file plus one line in the
//! `registry!` call at the end of this file (see ARCHITECTURE.md, "How to add an
//! estimator").
//!
//! - [`CaseConfig`]: the serde settings of a case (one field of [`Cases`] in the scenario).
//! - [`Estimator`]: a running estimated model `w` driven by the same controller structure
//!   as the drone, `v = K f(q^d − w) + η`, with an update law for Θ̂.
//!
//! Registered: [`physics`] (Case 1, eq. 2–5, full state measured), [`admittance`] (Case 2,
//! eq. 13–22) and [`nested`] (Case 3, eq. 24–28); the two admittance cases share the filter
//! estimator of [`filter`]. Beyond the paper, the comparators [`kalman_full`] (Case 4) and
//! [`kalman_position`] (Case 5) share the extended Kalman filter of [`kalman`].
//!
//! All estimators are stepped by the same joint RK4 step as the plant (see
//! [`crate::integrator`]): stage `k` of an estimator sees the plant's stage-`k` state plus the
//! noise of the current sample, which is held over the step (sample-and-hold of white noise
//! at rate 1/dt).

pub mod admittance;
pub mod decay;
pub mod filter;
pub mod kalman;
pub mod kalman_full;
pub mod kalman_position;
pub mod nested;
pub mod physics;
pub mod sensitivity;
pub mod update_law;

pub use crate::quadcopter::UpdateRegressor;
pub use decay::Decay;
pub use update_law::{
    Anneal, Bounds, Gain, GaussNewton, LeastSquares, ResidualGate, Sensitivity, UpdateLaw,
};

use crate::controller::{Exogenous, Gains};
use crate::error::ConfigError;
use crate::integrator::STAGE_TIME;
use crate::noise::MeasurementNoise;
use crate::paper::PaperFigures;
use crate::quadcopter::{N, NNZ, Theta};
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// Plant state `[q, q̇]`.
pub type PlantState = [f64; 2 * N];

/// What the theory monitors of a case may know of the truth at the start of a step. **No
/// update law may read it**: it exists so that a case can record its theory series (e.g.
/// Theorem 1's ε_w, which needs the true q̈ and Θ) beside its estimate.
#[derive(Clone, Copy, Debug, Default)]
pub struct Truth {
    /// The drone's Θ.
    pub theta: Theta,
    /// The drone's q̈ at the step's start.
    pub qdd0: [f64; N],
}

/// What one estimator step sees: the plant's four RK4 stage states, the exogenous inputs at
/// the three distinct stage times, and the noise of the current sample; plus, for the
/// monitors only, the truth.
#[derive(Clone, Copy, Debug)]
pub struct StepContext<'a> {
    /// Plant state at each RK4 stage (stage 0: the state at the step's start).
    pub plant: &'a [PlantState; 4],
    /// Reference and η at t, t + h/2, t + h.
    pub exo: &'a [Exogenous; 3],
    /// Noise held over the step.
    pub noise: &'a MeasurementNoise,
    /// For the theory monitors only (see [`Truth`]).
    pub truth: &'a Truth,
}

impl StepContext<'_> {
    /// Measured q and q̇ at RK4 stage `k`.
    #[inline]
    pub fn measured(&self, k: usize) -> ([f64; N], [f64; N]) {
        let p = &self.plant[k];
        let mut q = [0.0; N];
        let mut qd = [0.0; N];
        for i in 0..N {
            q[i] = p[i] + self.noise.q[i];
            qd[i] = p[N + i] + self.noise.qd[i];
        }
        (q, qd)
    }

    /// Exogenous inputs at RK4 stage `k`.
    #[inline]
    pub fn exo(&self, k: usize) -> &Exogenous {
        &self.exo[STAGE_TIME[k]]
    }
}

/// The true state at a history sample, for the theory series (never for an update law).
#[derive(Clone, Copy, Debug)]
pub struct TruthSample {
    /// Time (s).
    pub t: f64,
    /// True q.
    pub q: [f64; N],
    /// True q̇.
    pub qd: [f64; N],
    /// True Θ.
    pub theta: Theta,
}

/// Initial state of an estimated model: w(t0) and ẇ(t0) (the q(t0), q̇(t0) of (20) and (27)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ModelStart {
    /// w(t0).
    pub q0: [f64; N],
    /// ẇ(t0).
    pub qd0: [f64; N],
}

/// Everything a case needs to build its estimator at t = 0.
#[derive(Clone, Copy, Debug)]
pub struct Build<'a> {
    /// Integration step (s).
    pub dt: f64,
    /// The controller's PD gains (the same structure as the drone's).
    pub gains: &'a Gains,
    /// Θ̂(t0).
    pub theta0: Theta,
    /// Model start for a case that measures q and q̇ (w(t0), ẇ(t0) from the first sample).
    pub start_full: ModelStart,
    /// Model start for a case that measures q only (ẇ(t0) = 0 unless started at the truth).
    pub start_partial: ModelStart,
    /// Window of the theory monitors (s).
    pub monitor_window: f64,
    /// Standard deviations of the sensor noise on q and q̇ (a sensor's specification, known
    /// to the observer; used by laws that weight the error by it).
    pub noise_std: ([f64; N], [f64; N]),
    /// The drone's Θ, for the theory monitors only (never for an update law).
    pub truth_theta: Theta,
}

impl Build<'_> {
    /// The model start for a case that does (`velocity`) or does not measure q̇.
    pub fn start(&self, velocity: bool) -> ModelStart {
        if velocity {
            self.start_full
        } else {
            self.start_partial
        }
    }
}

/// Static description of a case, exported to the CLI and the page (`caseInfo()`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CaseInfo {
    /// Case number (1, 2, 3 are the paper's; later ones follow). JSON `case` of a report.
    pub number: u8,
    /// Its field under `cases` in the scenario.
    pub key: &'static str,
    /// Name, e.g. "admittance".
    pub name: &'static str,
    /// Short label for legends, e.g. "C2".
    pub label: &'static str,
    /// What it measures, e.g. "q, q̇".
    pub measures: &'static str,
    /// Whether it measures q̇ (chooses the model start).
    pub measures_velocity: bool,
    /// One line: model and update law, with the paper's equations.
    pub summary: &'static str,
    /// The paper's Tables II and III for this case, if the paper has figures for it.
    pub paper: Option<PaperFigures>,
    /// Names of its theory series (recorded with the history); the first is always
    /// "lyapunov".
    pub theory: &'static [&'static str],
    /// Relative cost of one step (instructions per step, callgrind, x86-64), for sharing
    /// cases among workers.
    pub cost: u32,
}

/// Largest number of theory series a case may record.
pub const MAX_THEORY: usize = 4;

/// The settings of one case: one field of [`Cases`].
pub trait CaseConfig: Debug + Send + Sync {
    /// The case's description.
    fn info(&self) -> &'static CaseInfo;
    /// Whether it runs.
    fn enabled(&self) -> bool;
    /// Switches it on or off.
    fn set_enabled(&mut self, on: bool);
    /// Checks its fields; `path` is its JSON path (`cases.<key>`), `horizon` the run's (s).
    fn validate(&self, path: &str, horizon: f64) -> Result<(), ConfigError>;
    /// Fastest pole of its own filters (rad/s), for the step-size check; 0 if none.
    fn stiffness(&self) -> f64 {
        0.0
    }
    /// Builds the estimator at t = 0.
    fn build(&self, b: &Build) -> Box<dyn Estimator>;
    /// The parameters it holds at the prior instead of estimating (g, when its settings say
    /// gravity is known); the Cramér–Rao bound it is measured against is then the bound of
    /// the others given those.
    fn held(&self) -> [bool; crate::quadcopter::P] {
        [false; crate::quadcopter::P]
    }
}

/// A running estimator.
pub trait Estimator: Debug + Send {
    /// The case's description.
    fn info(&self) -> &'static CaseInfo;
    /// Advances by one joint RK4 step of size `h`.
    fn step(&mut self, h: f64, ctx: &StepContext);
    /// Model output w at the current time.
    fn output(&self) -> [f64; N];
    /// Its rate ẇ at the current time (for a filter case, the solution's derivative with Θ̂
    /// held), the inferred velocity a forecast starts from.
    fn velocity(&self) -> [f64; N];
    /// Current Θ̂.
    fn theta_hat(&self) -> Theta;
    /// The update law's gain Γ and the update regressor M at the start of the last step
    /// (see [`UpdateRegressor`]), which the excitation monitor analyses; `None` for an
    /// estimator without a gradient update law (a Kalman filter), which has no monitor.
    fn update_law(&self) -> Option<(&Gain, &UpdateRegressor)>;
    /// Whole continuous state (for finiteness checks and determinism tests).
    fn state(&self) -> &[f64];
    /// The theory series of [`CaseInfo::theory`] at a history sample, in that order, into
    /// `out[..theory.len()]`; `None` where the series has no value (it is then not recorded).
    fn theory(&self, truth: &TruthSample, out: &mut [Option<f64>; MAX_THEORY]);
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn Estimator>;
    /// `Err` with a reason if the state is non-finite or exploding.
    fn check(&self) -> Result<(), String> {
        check_sane(&self.output(), &self.theta_hat(), self.state())
    }
}

impl Clone for Box<dyn Estimator> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Why a case was stopped.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Divergence {
    /// Time at which the state was found non-finite or exploding (s).
    pub time: f64,
    /// Human-readable reason naming the offending quantity.
    pub reason: String,
}

/// Smallest sensor σ an estimator weighting by the noise uses (m, rad; m/s, rad/s), so that
/// a noise-free scenario keeps a finite gain.
pub const SIGMA_FLOOR: f64 = 1e-3;

/// Largest |w| (m or rad) accepted before a case is declared diverged.
pub const OUTPUT_LIMIT: f64 = 1e4;
/// Largest |θ̂_k| accepted before a case is declared diverged.
pub const THETA_LIMIT: f64 = 1e8;

/// Checks an estimator's output and estimates; `Err` names the first offending quantity.
pub fn check_sane(w: &[f64; N], theta: &Theta, state: &[f64]) -> Result<(), String> {
    if let Some(i) = state.iter().position(|v| !v.is_finite()) {
        return Err(format!("state component {i} is not finite"));
    }
    for (k, v) in theta.iter().enumerate() {
        if v.abs() > THETA_LIMIT {
            return Err(format!(
                "estimate θ̂{} = {v:.3e} exceeds ±{THETA_LIMIT:.0e}",
                k + 1
            ));
        }
    }
    for (i, v) in w.iter().enumerate() {
        if !v.is_finite() || v.abs() > OUTPUT_LIMIT {
            return Err(format!(
                "model output w_{} = {v:.3e} exceeds ±{OUTPUT_LIMIT:.0e}",
                crate::quadcopter::COORD_NAMES[i]
            ));
        }
    }
    Ok(())
}

/// One RK4 step of an estimator's state `y`: `rhs(stage, y_stage, dy)` writes the
/// derivative and returns the stage's update regressor. Returns the new state and the
/// stage-0 regressor (at the step's start); the caller then calls [`Gain::finish`].
#[inline]
pub(crate) fn integrate<const D: usize>(
    y: &[f64; D],
    h: f64,
    mut rhs: impl FnMut(usize, &[f64; D], &mut [f64; D]) -> UpdateRegressor,
) -> ([f64; D], UpdateRegressor) {
    let mut next = *y;
    let mut m0 = [0.0; NNZ];
    crate::integrator::rk4_step(&mut next, h, |k, yk, dy| {
        let m = rhs(k, yk, dy);
        if k == 0 {
            m0 = m;
        }
    });
    (next, m0)
}

/// Declares the registered cases: one line per case, `key: SettingsType`, in case-number
/// order. Generates [`Cases`] (the scenario's `cases` object, one field per case, the JSON
/// key being the case's [`CaseInfo::key`]) and its iteration over the cases.
macro_rules! registry {
    ($($(#[$doc:meta])* $key:ident: $ty:ty),+ $(,)?) => {
        /// Which cases run and their settings: one field per registered case.
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct Cases {
            $($(#[$doc])* pub $key: $ty,)+
        }

        impl Cases {
            /// Number of registered cases.
            pub const COUNT: usize = [$(stringify!($key)),+].len();

            /// Every case's settings, in case-number order.
            pub fn all(&self) -> [&dyn CaseConfig; Self::COUNT] {
                [$(&self.$key),+]
            }

            /// Every case's settings, mutable, in case-number order.
            pub fn all_mut(&mut self) -> [&mut dyn CaseConfig; Self::COUNT] {
                [$(&mut self.$key),+]
            }

            /// The JSON keys, as declared (checked against [`CaseInfo::key`] by the tests).
            pub const KEYS: [&'static str; Self::COUNT] = [$(stringify!($key)),+];
        }
    };
}

registry! {
    /// Case 1, physics parameterization.
    physics: physics::PhysicsCase,
    /// Case 2, admittance parameterization.
    admittance: admittance::AdmittanceCase,
    /// Case 3, nested admittance parameterization.
    nested: nested::NestedCase,
    /// Case 4, extended Kalman filter measuring q and q̇ (not in the paper).
    kalman_full: kalman_full::KalmanFullCase,
    /// Case 5, extended Kalman filter measuring q (not in the paper).
    kalman_position: kalman_position::KalmanPositionCase,
}

impl Cases {
    /// The update laws of the three CLOE cases (1, 2, 3), mutable, in case-number order.
    pub fn cloe_laws_mut(&mut self) -> [&mut UpdateLaw; 3] {
        [
            &mut self.physics.law,
            &mut self.admittance.law,
            &mut self.nested.law,
        ]
    }

    /// The parameters case number `number` holds (see [`CaseConfig::held`]); none for an
    /// unknown case.
    pub fn held(&self, number: u8) -> [bool; crate::quadcopter::P] {
        self.all()
            .into_iter()
            .find(|c| c.info().number == number)
            .map_or([false; crate::quadcopter::P], |c| c.held())
    }
}

/// Descriptions of every registered case, in case-number order.
pub fn case_infos() -> [&'static CaseInfo; Cases::COUNT] {
    Cases::default().all().map(|c| c.info())
}

/// The description of case number `number`, if registered.
pub fn case_info(number: u8) -> Option<&'static CaseInfo> {
    case_infos().into_iter().find(|i| i.number == number)
}
