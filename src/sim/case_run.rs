//! One running case inside a simulation: its estimator with its metrics, excitation
//! monitor, intent-change detector, forecaster and divergence checks.

use super::history::CaseHistory;
use crate::error::Divergence;
use crate::estimator::{Estimator, MAX_THEORY};
use crate::inputs::step::{StepContext, TruthSample};
use crate::model::controller::Gains;
use crate::model::integrator::RK4_REAL_LIMIT;
use crate::model::quadcopter::{N, P, Theta};
use crate::monitor::alarm::Detector;
use crate::monitor::metrics::CaseMetrics;
use crate::monitor::theory::ExcitationMonitor;
use crate::sim::drone::Sample;
use crate::sim::forecast::Forecaster;

/// One running estimator with its bookkeeping.
#[derive(Clone, Debug)]
pub struct CaseRun {
    /// The estimator.
    pub estimator: Box<dyn Estimator>,
    /// Error sums.
    pub metrics: CaseMetrics,
    /// Set when the case was stopped.
    pub divergence: Option<Divergence>,
    /// Persistent-excitation monitor of its update regressor.
    pub monitor: ExcitationMonitor,
    /// Intent-change detector on its output error (with `alarm.enabled`).
    pub detector: Option<Detector>,
    /// Forecasts of its inferred trajectory (with `forecast.enabled`).
    pub forecaster: Option<Forecaster>,
    /// When an alarm held its estimates (`alarm.hold`; s).
    pub held_at: Option<f64>,
}

impl CaseRun {
    /// Accumulates the metrics of a sample (as `window` says) and, when `record`, its
    /// history.
    pub(super) fn observe(
        &mut self,
        s: &Sample,
        theta: &Theta,
        window: Window,
        hist: &mut CaseHistory,
        record: bool,
    ) {
        if self.divergence.is_some() {
            return;
        }
        let w = self.estimator.output();
        if window.metrics {
            self.metrics.add(&s.q, &s.y, &w, window.late);
        }
        if let Some(d) = self.detector.as_mut()
            && d.observe(s.t, &s.y, &w)
        {
            hist.alarms.push(s.t);
            if d.holds() && self.held_at.is_none() {
                self.estimator.hold_estimates();
                self.held_at = Some(s.t);
            }
        }
        if !record {
            return;
        }
        let th = self.estimator.theta_hat();
        for i in 0..N {
            hist.w[i].push(w[i]);
        }
        if let Some(p) = self.estimator.predicted_measurement() {
            for i in 0..N {
                hist.predicted[i].push(p[i]);
            }
        }
        for k in 0..P {
            hist.theta[k].push(th[k]);
        }
        let truth = TruthSample {
            t: s.t,
            q: s.q,
            qd: s.qd,
            theta: *theta,
        };
        let mut out = [None; MAX_THEORY];
        self.estimator.theory(&truth, &mut out);
        for (series, v) in hist.theory.iter_mut().zip(out) {
            if let Some(v) = v {
                series.push(v);
            }
        }
    }

    /// One step of the estimator from `t` to `t_next` with its monitor and divergence
    /// checks.
    pub(super) fn step(
        &mut self,
        ctx: &StepContext,
        (t, t_next): (f64, f64),
        h: f64,
        gains: &Gains,
    ) {
        if self.divergence.is_some() {
            return;
        }
        if let Some(f) = self.forecaster.as_mut() {
            f.at_step(t, ctx, &*self.estimator);
        }
        self.estimator.step(h, ctx);
        if let Some((gain, regressor)) = self.estimator.update_law() {
            self.monitor.add(regressor, &gain.diagonal(t), t_next);
        }
        if let Err(reason) = self
            .estimator
            .check()
            .and_then(|()| check_model_stiffness(&self.estimator.theta_hat(), gains, h))
        {
            self.divergence = Some(Divergence {
                time: t_next,
                reason,
            });
        }
    }
}

/// Which of a case's sums a sample enters.
#[derive(Clone, Copy, Debug)]
pub(super) struct Window {
    /// The whole run's: t ≥ `metrics_start`.
    pub(super) metrics: bool,
    /// Also the second half's ([`CaseMetrics::late`]): t ≥ `metrics_start` and
    /// t ≥ horizon/2.
    pub(super) late: bool,
}

/// An estimate θ̂3…θ̂5 so large that the model's attitude pole θ̂·k_d leaves RK4's stability
/// region would blow up within a few steps: stop the case now with the reason.
fn check_model_stiffness(th: &Theta, gains: &Gains, h: f64) -> Result<(), String> {
    for (j, lam) in gains.attitude_poles(th).into_iter().enumerate() {
        if lam * h > RK4_REAL_LIMIT {
            return Err(format!(
                "estimate θ̂{} = {:.4e} puts the model's attitude pole at {lam:.1} rad/s, beyond \
                 RK4's stability limit {:.1} rad/s for dt = {h}",
                j + 3,
                th[2 + j],
                RK4_REAL_LIMIT / h
            ));
        }
    }
    Ok(())
}
