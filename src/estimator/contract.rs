//! The contract every case (estimator) implements and the helpers it steps with.
//!
//! A case is one unit: its file holds its settings type (defaults, validation), its static
//! description ([`CaseInfo`]: number, names, what it measures, the paper's figures for it),
//! its construction and its estimator. The rest of the crate sees a case only through the
//! two traits below, so adding an estimator is one new file plus two lines in
//! `estimator/mod.rs` (its `pub mod` and its line in the `registry!` call) (see ARCHITECTURE.md, "How to add an
//! estimator").
//!
//! - [`CaseConfig`]: the serde settings of a case (one field of [`Cases`](super::Cases) in the scenario).
//! - [`Estimator`]: a running estimated model `w` driven by the same controller structure
//!   as the drone, `v = K f(q^d − w) + η`, with an update law for Θ̂.
//!
//! Registered: [`physics`](super::physics) (Case 1, eq. 2–5, full state measured), [`admittance`](super::admittance) (Case 2,
//! eq. 13–22) and [`nested`](super::nested) (Case 3, eq. 24–28); the two admittance cases share the filter
//! estimator of [`filter`](super::filter). Beyond the paper, the comparators [`kalman_full`](super::kalman_full) (Case 4) and
//! [`kalman_position`](super::kalman_position) (Case 5) share the extended Kalman filter of [`kalman`](super::kalman).
//!
//! All estimators are stepped by the same joint RK4 step as the plant (see
//! [`crate::model::integrator`]): stage `k` of an estimator sees the plant's stage-`k` state plus the
//! noise of the current sample, which is held over the step (sample-and-hold of white noise
//! at rate 1/dt).

use super::gain::AdaptationGain;
use crate::error::ConfigError;
use crate::inputs::step::{StepContext, TruthSample};
use crate::model::controller::Gains;
use crate::model::paper::PaperFigures;
use crate::model::quadcopter::{N, NNZ, Theta, UpdateRegressor};
use serde::Serialize;
use std::fmt::Debug;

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

/// The settings of one case: one field of [`Cases`](super::Cases).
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
    fn held(&self) -> [bool; crate::model::quadcopter::P] {
        [false; crate::model::quadcopter::P]
    }
    /// The stated 1-σ of its prior around Θ̂(0) = `theta0`, per parameter (absolute, θ_k's
    /// unit; 0 for a held parameter), for a case whose law starts from a prior covariance
    /// (Gauss–Newton, Kalman); `None` for a gradient law, whose Γ is a gain, not a prior.
    /// The posterior (van Trees) bound adds its inverse square to the Fisher information.
    fn prior_sd(&self, _theta0: &Theta) -> Option<Theta> {
        None
    }
    /// Its Gauss–Newton law's settings, if it runs one (its prior covariance P(0) is then
    /// known; a batch refine of its estimate starts from it, [`crate::analysis::refine`]).
    fn gauss_newton(&self) -> Option<super::gauss_newton::GaussNewton> {
        None
    }
}

/// The [`CaseConfig`] methods every case writes alike, inside its `impl CaseConfig`: `info`
/// (returns `$info`, the case's `&'static CaseInfo`), `enabled` and `set_enabled` (read and
/// write its settings' `enabled: bool` field); with `held_by: law`, also `held`, `prior_sd`
/// and `gauss_newton` (the parameters its settings' update law `law` holds,
/// [`UpdateLaw::held`], its prior's σ, [`UpdateLaw::prior_sd`], and that law's Gauss–Newton
/// settings).
///
/// [`UpdateLaw::held`]: super::update_law::UpdateLaw::held
/// [`UpdateLaw::prior_sd`]: super::update_law::UpdateLaw::prior_sd
macro_rules! case_basics {
    ($info:expr) => {
        fn info(&self) -> &'static $crate::estimator::contract::CaseInfo {
            $info
        }
        fn enabled(&self) -> bool {
            self.enabled
        }
        fn set_enabled(&mut self, on: bool) {
            self.enabled = on;
        }
    };
    ($info:expr, held_by: $law:ident) => {
        $crate::estimator::contract::case_basics!($info);
        fn held(&self) -> [bool; $crate::model::quadcopter::P] {
            self.$law.held()
        }
        fn prior_sd(
            &self,
            theta0: &$crate::model::quadcopter::Theta,
        ) -> Option<$crate::model::quadcopter::Theta> {
            self.$law.prior_sd(theta0)
        }
        fn gauss_newton(&self) -> Option<$crate::estimator::gauss_newton::GaussNewton> {
            self.$law.gauss_newton
        }
    };
}
pub(crate) use case_basics;

/// A constant horizontal disturbance a case estimated beside Θ̂ (see
/// [`super::nuisance`]), as reported.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DisturbanceEstimate {
    /// d̂ = [d̂_x, d̂_y] (m/s²).
    pub value: [f64; 2],
    /// The σ its estimator states (m/s²): the Gauss–Newton law's √diag of the joint
    /// covariance's d block, a Kalman filter's √diag of P's.
    pub sd: [f64; 2],
}

/// A motor lag a case estimated beside Θ̂ (see [`super::nuisance_model`]), as reported.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MotorLagEstimate {
    /// τ̂ (s).
    pub value: f64,
    /// The σ its law states (s).
    pub sd: f64,
}

/// A sensor latency a case estimated beside Θ̂ (see [`super::output_delay`]), as reported.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LatencyEstimate {
    /// δ̂ (s).
    pub value: f64,
    /// The σ its law states (s).
    pub sd: f64,
}

/// A running estimator.
pub trait Estimator: Debug + Send {
    /// The case's description.
    fn info(&self) -> &'static CaseInfo;
    /// Advances by one joint RK4 step of size `h`.
    fn step(&mut self, h: f64, ctx: &StepContext);
    /// Model output w at the current time.
    fn output(&self) -> [f64; N];
    /// The measurement of q the model predicts now, where it is not w: with a latency
    /// estimated ([`super::output_delay`]), w δ̂ earlier. `None`: w itself.
    fn predicted_measurement(&self) -> Option<[f64; N]> {
        None
    }
    /// Whether the model is corrected by its own measurements (Case 1's disturbance
    /// observer), so that its output error is not white even where Θ̂ is right.
    fn corrected_by_measurements(&self) -> bool {
        false
    }
    /// Its rate ẇ at the current time (for a filter case, the solution's derivative with Θ̂
    /// held), the inferred velocity a forecast starts from.
    fn velocity(&self) -> [f64; N];
    /// Current Θ̂.
    fn theta_hat(&self) -> Theta;
    /// The update law's gain Γ and the update regressor M at the start of the last step
    /// (see [`UpdateRegressor`]), which the excitation monitor analyses; `None` for an
    /// estimator without a gradient update law (a Kalman filter), which has no monitor.
    fn update_law(&self) -> Option<(&AdaptationGain, &UpdateRegressor)>;
    /// The 1-σ the estimator states for Θ̂ (θ's units): √diag of a Gauss–Newton law's
    /// covariance P (of the output errors weighted by the noise σ; 0 for a held parameter) or
    /// of a Kalman filter's Θ block; `None` for a law without a covariance (the paper's) and
    /// for a least-squares law, whose P is a gain, not a covariance.
    fn theta_sd(&self) -> Option<Theta> {
        let (g, _) = self.update_law()?;
        let p = g.covariance().filter(|_| g.law().gauss_newton.is_some())?;
        Some(core::array::from_fn(|k| p[k][k].max(0.0).sqrt()))
    }
    /// The constant horizontal disturbance the case estimates beside Θ̂, if its law has one
    /// ([`super::nuisance`]): d̂ (m/s², x and y) and the σ its law states.
    fn disturbance(&self) -> Option<DisturbanceEstimate> {
        None
    }
    /// The motor lag the case estimates beside Θ̂, if its law has one
    /// ([`super::nuisance_model`]): τ̂ (s) and the σ its law states.
    fn motor_lag(&self) -> Option<MotorLagEstimate> {
        None
    }
    /// The sensor latency the case estimates beside Θ̂, if its law has one
    /// ([`super::output_delay`]): δ̂ (s) and the σ its law states.
    fn latency(&self) -> Option<LatencyEstimate> {
        None
    }
    /// Whole continuous state (for finiteness checks and determinism tests).
    fn state(&self) -> &[f64];
    /// The theory series of [`CaseInfo::theory`] at a history sample, in that order, into
    /// `out[..theory.len()]`; `None` where the series has no value (it is then not recorded).
    fn theory(&self, truth: &TruthSample, out: &mut [Option<f64>; MAX_THEORY]);
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn Estimator>;
    /// Stops the update law for the rest of the run: Θ̂ (and its covariance) held as they
    /// are, the model still running (`alarm.hold`). A no-op for an estimator without a
    /// gradient update law (a Kalman filter).
    fn hold_estimates(&mut self) {}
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

/// Smallest sensor σ an estimator weighting by the noise uses (m, rad; m/s, rad/s), so that
/// a noise-free scenario keeps a finite gain.
pub const SIGMA_FLOOR: f64 = 1e-3;

/// Largest |w| (m or rad) accepted before a case is declared diverged.
pub const OUTPUT_LIMIT: f64 = 1e4;
/// Largest |θ̂_k| accepted before a case is declared diverged.
pub const THETA_LIMIT: f64 = 1e8;

/// Checks an estimator's output and estimates; `Err` names the first offending quantity.
pub fn check_sane(w: &[f64; N], theta: &Theta, state: &[f64]) -> Result<(), String> {
    // The common case in one branch-free pass (vectorizable: every step checks the whole
    // state, 129–200 numbers); the search for the offending quantity only on a failure.
    let bad = state.iter().fold(false, |b, v| b | !v.is_finite())
        | theta
            .iter()
            .fold(false, |b, v| b | v.is_nan() | (v.abs() > THETA_LIMIT))
        | w.iter()
            .fold(false, |b, v| b | v.is_nan() | (v.abs() > OUTPUT_LIMIT));
    if !bad {
        return Ok(());
    }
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
                crate::model::quadcopter::COORD_NAMES[i]
            ));
        }
    }
    Ok(())
}

/// One RK4 step of an estimator's state `y`: `rhs(stage, y_stage, dy)` writes the
/// derivative and returns the stage's update regressor. Returns the new state and the
/// stage-0 regressor (at the step's start); the caller then calls [`AdaptationGain::finish`].
#[inline]
pub(crate) fn integrate<const D: usize>(
    y: &[f64; D],
    h: f64,
    mut rhs: impl FnMut(usize, &[f64; D], &mut [f64; D]) -> UpdateRegressor,
) -> ([f64; D], UpdateRegressor) {
    let mut next = *y;
    let mut m0 = [0.0; NNZ];
    crate::model::integrator::rk4_step(&mut next, h, |k, yk, dy| {
        let m = rhs(k, yk, dy);
        if k == 0 {
            m0 = m;
        }
    });
    (next, m0)
}
