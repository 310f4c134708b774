//! A CLOE case's nuisance parameters as its estimator holds and steps them: their law
//! ([`super::nuisance`]), the model's extension by them ([`super::nuisance_model`]), the
//! start of a lagged model's motors and the bounds of a latency.

use super::contract::{DisturbanceEstimate, LatencyEstimate, MotorLagEstimate};
use super::gauss_newton::GaussNewton;
use super::nuisance::{LATENCY, NuisanceLaw, NuisancePrior, Q, TAU, law_rows};
use super::nuisance_model::{Extension, VALUES, derivative_along, output_sensitivity, prime};
use super::sensitivity::Weights;
use crate::model::controller::{ClosedLoop, Exogenous, Gains};
use crate::model::quadcopter::{N, Theta};

/// A CLOE case's nuisance parameters as its estimator holds them: their law, the model's extension
/// and whether a lagged model's motors have been started. The extension's states (`tail`,
/// [`super::nuisance_model::STATE_DIM`] long) end the estimator's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nuisance {
    /// n̂'s law.
    pub law: NuisanceLaw,
    /// What the model is extended by.
    pub ext: Extension,
    primed: bool,
    /// With a latency, the range δ̂ is kept in (s): [−h, the deepest past kept].
    latency_range: Option<(f64, f64)>,
}

impl Nuisance {
    /// The nuisance parameters of Gauss–Newton law `gn` (a disturbance, a motor lag, a
    /// latency), if it has any, for a run of step `dt` (s), a latency kept in [−dt,
    /// `max_latency`]; n̂(0), the prior's mean, into `tail`.
    pub fn new(gn: &GaussNewton, dt: f64, max_latency: f64, tail: &mut [f64]) -> Option<Self> {
        if !has_any(gn) {
            return None;
        }
        let prior = NuisancePrior {
            disturbance_sd: gn.disturbance,
            motor_lag: gn.motor_lag.map(|l| (l.prior, l.sd)),
            latency: gn.latency.map(|l| (l.prior, l.sd)),
        };
        let ext = Extension {
            disturbance: gn.disturbance.is_some(),
            lag_floor: gn.motor_lag.map(|_| dt),
        };
        tail[VALUES..VALUES + Q].copy_from_slice(&prior.mean());
        let n = Self {
            law: NuisanceLaw::new(&prior, gn.stabilized_forgetting),
            ext,
            primed: false,
            latency_range: gn.latency.map(|_| (-dt, max_latency)),
        };
        n.project(tail);
        Some(n)
    }

    /// One right-hand side of the extended model: [`derivative_along`] (its gradient is
    /// [`Nuisance::gradient`]).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn rhs(
        &self,
        gains: &Gains,
        theta: &Theta,
        (w, wd): (&[f64; N], &[f64; N]),
        exo: &Exogenous,
        (s, tail): (&[f64], &[f64]),
        (ds, dtail): (&mut [f64], &mut [f64]),
    ) -> ClosedLoop {
        derivative_along(
            gains,
            theta,
            (w, wd),
            exo,
            &self.ext,
            (s, tail),
            (ds, dtail),
        )
    }

    /// n's gradient for the errors `e` = q − ŷ, `ed` = q̇ − ŷ̇ under weights `wt` and data
    /// weight `c2`, `latency` the column ∂ŷ/∂δ̂ (zeros without a latency), at the extension's
    /// states `tail`.
    #[inline]
    pub fn gradient(
        &self,
        (e, ed): (&[f64; N], &[f64; N]),
        latency: &[f64; 2 * N],
        (wt, c2): (&Weights, f64),
        tail: &[f64],
    ) -> [f64; Q] {
        let n = &tail[VALUES..VALUES + Q];
        let rows = law_rows(output_sensitivity(tail), latency);
        self.law.gradient((e, ed), &rows, wt, c2, n)
    }

    /// δ̂ (s), 0 without a latency.
    pub fn latency_value(&self, tail: &[f64]) -> f64 {
        match self.latency_range {
            Some(_) => tail[VALUES + LATENCY],
            None => 0.0,
        }
    }

    /// At the first step of a lagged model, its motors start delivering the command ([`prime`]).
    pub fn start(
        &mut self,
        gains: &Gains,
        theta: &Theta,
        (w, wd): (&[f64; N], &[f64; N]),
        exo: &Exogenous,
        s: &[f64],
        tail: &mut [f64],
    ) {
        if !self.primed && self.ext.lag_floor.is_some() {
            self.primed = true;
            prime(gains, theta, (w, wd), exo, s, tail);
        }
    }

    /// τ̂ back within [0, 1 s] and δ̂ within its range after a step.
    pub fn project(&self, tail: &mut [f64]) {
        if self.ext.lag_floor.is_some() {
            tail[VALUES + TAU] = tail[VALUES + TAU].clamp(0.0, 1.0);
        }
        if let Some((lo, hi)) = self.latency_range {
            tail[VALUES + LATENCY] = tail[VALUES + LATENCY].clamp(lo, hi);
        }
    }

    /// d̂ and its stated σ, if estimated.
    pub fn disturbance(&self, tail: &[f64]) -> Option<DisturbanceEstimate> {
        let sd = self.law.sd();
        self.ext.disturbance.then(|| DisturbanceEstimate {
            value: [tail[VALUES], tail[VALUES + 1]],
            sd: [sd[0], sd[1]],
        })
    }

    /// δ̂ and its stated σ, if estimated.
    pub fn latency(&self, tail: &[f64]) -> Option<LatencyEstimate> {
        self.latency_range.map(|_| LatencyEstimate {
            value: tail[VALUES + LATENCY],
            sd: self.law.sd()[LATENCY],
        })
    }

    /// τ̂ and its stated σ, if estimated.
    pub fn motor_lag(&self, tail: &[f64]) -> Option<MotorLagEstimate> {
        self.ext.lag_floor.map(|_| MotorLagEstimate {
            value: tail[VALUES + TAU],
            sd: self.law.sd()[TAU],
        })
    }
}

/// Whether Gauss–Newton law `gn` estimates any nuisance parameter.
pub fn has_any(gn: &GaussNewton) -> bool {
    gn.disturbance.is_some()
        || gn.motor_lag.is_some()
        || gn.latency.is_some()
        || gn.observer.is_some()
}
