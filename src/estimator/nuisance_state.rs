//! A CLOE case's nuisance parameters as its estimator holds and steps them: their law
//! ([`super::nuisance`]), the model's extension by them ([`super::nuisance_model`]) and the
//! start of a lagged model's motors.

use super::contract::{DisturbanceEstimate, MotorLagEstimate};
use super::gauss_newton::GaussNewton;
use super::nuisance::{NuisanceLaw, NuisancePrior, Q, TAU};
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
}

impl Nuisance {
    /// The nuisance parameters of Gauss–Newton law `gn` (a disturbance, a motor lag), if it
    /// has any, for a run of step `dt` (s); n̂(0), the prior's mean, into `tail`.
    pub fn new(gn: &GaussNewton, dt: f64, tail: &mut [f64]) -> Option<Self> {
        if gn.disturbance.is_none() && gn.motor_lag.is_none() {
            return None;
        }
        let prior = NuisancePrior {
            disturbance_sd: gn.disturbance,
            motor_lag: gn.motor_lag.map(|l| (l.prior, l.sd)),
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
        };
        n.project(tail);
        Some(n)
    }

    /// One right-hand side: [`derivative_along`] and n's gradient for the errors `e` = q − w,
    /// `ed` = q̇ − ẇ under weights `wt` and data weight `c2`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn rhs(
        &self,
        gains: &Gains,
        theta: &Theta,
        (w, wd): (&[f64; N], &[f64; N]),
        exo: &Exogenous,
        (e, ed, wt, c2): (&[f64; N], &[f64; N], &Weights, f64),
        (s, tail): (&[f64], &[f64]),
        (ds, dtail): (&mut [f64], &mut [f64]),
    ) -> (ClosedLoop, [f64; Q]) {
        let cl = derivative_along(
            gains,
            theta,
            (w, wd),
            exo,
            &self.ext,
            (s, tail),
            (ds, dtail),
        );
        let n = &tail[VALUES..VALUES + Q];
        let g = self
            .law
            .gradient((e, ed), output_sensitivity(tail), wt, c2, n);
        (cl, g)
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

    /// τ̂ back within [0, 1 s] after a step.
    pub fn project(&self, tail: &mut [f64]) {
        if self.ext.lag_floor.is_some() {
            tail[VALUES + TAU] = tail[VALUES + TAU].clamp(0.0, 1.0);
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

    /// τ̂ and its stated σ, if estimated.
    pub fn motor_lag(&self, tail: &[f64]) -> Option<MotorLagEstimate> {
        self.ext.lag_floor.map(|_| MotorLagEstimate {
            value: tail[VALUES + TAU],
            sd: self.law.sd()[TAU],
        })
    }
}
