//! Forecasts (the paper's future work, "intent prediction"): every `forecast.every` seconds,
//! each case's current inferred state (w, ẇ) and Θ̂ are rolled forward under the known
//! controller structure, reference and η — the estimators' view, so without a
//! `reference.switch` — for each horizon of `forecast.horizons`, and compared with the
//! drone's true future q when the run gets there.
//!
//! Beside each forecast, two anchors from the same instant: the same inferred state rolled
//! forward with the **true** Θ(t) (what a perfect parameter estimate would add), and a
//! **constant-velocity** extrapolation of the measurements, q_meas + H·q̇_meas (the sensors'
//! q̇; Cases 2/3 do not use it, it is the observer's simplest alternative).
//!
//! The roll-out is the RK4 of ẅ = Φ(w, ẇ, v)ᵀΘ at the run's step (the same step, stage times
//! and exogenous inputs as the drone, so with the true Θ and the true state it reproduces
//! the drone's future up to the excitation clock's rounding). ẇ of a filter case (2, 3) is
//! its solution's derivative with Θ̂ held. Allocation-free after set-up.
//!
//! For the page's ghost curves each case also records the **paths** of its forecasts of the
//! longest horizon: the position (x, y, z) of the model's roll-out every `record_every` steps
//! (the history's sampling) and at the horizon, see [`ForecastPaths`]. Recording reads the
//! roll-out only (no number of the run changes); its buffers are sized at set-up for every
//! forecast of the run (every m-th forecast beyond [`MAX_PATH_VALUES`]).

use crate::estimator::{Estimator, OUTPUT_LIMIT};
use crate::inputs::step::StepContext;
use crate::model::controller::{Gains, closed_loop};
use crate::model::integrator::{STAGE_TIME, rk4_step};
use crate::model::quadcopter::{N, Theta};
use crate::scenario::Scenario;
use crate::sim::drone::ExoClock;
use serde::Serialize;

pub use crate::scenario::forecast::{ForecastConfig, MAX_HORIZONS};

/// One value per coordinate for the model's forecast and for its two anchors (the same state
/// rolled out with the true Θ, and the constant-velocity extrapolation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct WithAnchors {
    model: [f64; N],
    true_theta: [f64; N],
    constant_velocity: [f64; N],
}

/// Squared-error sums of one horizon.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Sums {
    n: u64,
    diverged: u64,
    sq: WithAnchors,
}

/// A forecast waiting for the drone to reach its time.
#[derive(Clone, Copy, Debug)]
struct Pending {
    due: u64,
    horizon: usize,
    q: WithAnchors,
}

/// The forecasts of one case.
#[derive(Clone, Debug)]
pub struct Forecaster {
    gains: Gains,
    dt: f64,
    every: u64,
    start: u64,
    /// Horizons in steps.
    steps: Vec<u64>,
    horizons: Vec<f64>,
    /// The estimators' exogenous inputs, re-positioned at each forecast.
    clock: ExoClock,
    pending: Vec<Pending>,
    sums: Vec<Sums>,
    /// Steps between the recorded points of a path (the history's `record_every`).
    path_every: u64,
    /// Points per recorded path.
    path_points: usize,
    /// Record every `path_stride`-th forecast (1 unless the run has very many).
    path_stride: u64,
    /// Issue times (s) of the recorded paths, and their points (x, y, z per point, path after
    /// path); pre-allocated.
    path_times: Vec<f64>,
    path_values: Vec<f64>,
}

/// Largest number of values (3 per point) of the recorded forecast paths of one case (8 MB).
pub const MAX_PATH_VALUES: usize = 1 << 20;

/// The recorded paths of one case's forecasts of the longest horizon: path `i` was issued at
/// `times[i]` (s) from the case's inferred state then; its `points` points are
/// `values[3·(i·points + j) ..][..3]` = (x, y, z) (m) at `times[i] + step(j)`, where the
/// j-th point is `j·record_every` steps ahead and the last one at the longest horizon
/// (exactly the forecast that is scored there). A roll-out that left the model's range is NaN
/// from there on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForecastPaths<'a> {
    /// Issue times (s).
    pub times: &'a [f64],
    /// Points per path.
    pub points: usize,
    /// Steps between points (the last interval may be shorter: it ends at the horizon).
    pub every_steps: u64,
    /// (x, y, z) per point, path after path.
    pub values: &'a [f64],
}

impl Forecaster {
    /// For scenario `s` (with `forecast.enabled`).
    pub fn new(s: &Scenario) -> Self {
        let f = &s.forecast;
        let steps: Vec<u64> = f
            .horizons
            .iter()
            .map(|h| (h / s.dt).round().max(1.0) as u64)
            .collect();
        let every = (f.every / s.dt).round().max(1.0) as u64;
        // At most ceil(H_max / every) + 1 forecasts of each horizon are in flight.
        let cap = steps.len() * (steps.iter().max().copied().unwrap_or(1) / every + 2) as usize;
        let start = (f.start / s.dt).round() as u64;
        // Forecasts issued at the starts of steps start, start + every, … < the run's steps.
        let total = s.steps();
        let issued = if start < total {
            ((total - 1 - start) / every + 1) as usize
        } else {
            0
        };
        let last = steps.last().copied().unwrap_or(0);
        let path_every = (s.record_every as u64).max(1);
        let path_points = (last / path_every) as usize + 1 + usize::from(last % path_every != 0);
        let per_path = 3 * path_points;
        let fit = (MAX_PATH_VALUES / per_path).max(1);
        let path_stride = issued.div_ceil(fit).max(1) as u64;
        let recorded = issued.div_ceil(path_stride as usize);
        Self {
            gains: s.controller.clone(),
            dt: s.dt,
            every,
            start,
            horizons: f.horizons.clone(),
            steps,
            clock: ExoClock::new(s),
            pending: Vec::with_capacity(cap),
            sums: vec![Sums::default(); f.horizons.len()],
            path_every,
            path_points,
            path_stride,
            path_times: Vec::with_capacity(recorded),
            path_values: Vec::with_capacity(recorded * per_path),
        }
    }

    /// The recorded forecast paths so far (see [`ForecastPaths`]).
    pub fn paths(&self) -> ForecastPaths<'_> {
        ForecastPaths {
            times: &self.path_times,
            points: self.path_points,
            every_steps: self.path_every,
            values: &self.path_values,
        }
    }

    /// At the start of the step at time `t` (step k = t/dt), before the estimator steps: scores the
    /// forecasts due now against the drone's true q (`ctx.plant[0]`), then, at a forecast
    /// instant, forecasts from the estimator's current state, the true Θ (`ctx.truth`, for
    /// the anchor only) and the current measurement (`ctx.measured(0)`).
    pub fn at_step(&mut self, t: f64, ctx: &StepContext, est: &dyn Estimator) {
        let k = (t / self.dt).round() as u64;
        let q_true: [f64; N] = core::array::from_fn(|i| ctx.plant[0][i]);
        let mut i = 0;
        while i < self.pending.len() {
            if self.pending[i].due == k {
                let p = self.pending.swap_remove(i);
                let s = &mut self.sums[p.horizon];
                s.n += 1;
                for c in 0..N {
                    let sq = |v: f64| (v - q_true[c]) * (v - q_true[c]);
                    s.sq.model[c] += sq(p.q.model[c]);
                    s.sq.true_theta[c] += sq(p.q.true_theta[c]);
                    s.sq.constant_velocity[c] += sq(p.q.constant_velocity[c]);
                }
            } else {
                i += 1;
            }
        }
        if k < self.start || !(k - self.start).is_multiple_of(self.every) {
            return;
        }
        let (w, wd, th) = (est.output(), est.velocity(), est.theta_hat());
        let record = ((k - self.start) / self.every).is_multiple_of(self.path_stride)
            && self.path_times.len() < self.path_times.capacity()
            && self.path_values.len() + 3 * self.path_points <= self.path_values.capacity();
        if record {
            self.path_times.push(t);
        }
        let model = self.roll_inner(k, &w, &wd, &th, record);
        let truth = self.roll(k, &w, &wd, &ctx.truth.theta);
        let (mq, mqd) = ctx.measured(0);
        for (j, &n) in self.steps.iter().enumerate() {
            if self.pending.len() == self.pending.capacity() {
                break;
            }
            let ok = |v: &[f64; N]| v.iter().all(|x| x.is_finite() && x.abs() <= OUTPUT_LIMIT);
            if !ok(&model[j]) || !ok(&truth[j]) {
                // The roll-out left the model's range (a model with a wrong Θ̂ can be
                // unstable): counted, left out of the RMS.
                self.sums[j].diverged += 1;
                continue;
            }
            let hz = n as f64 * self.dt;
            self.pending.push(Pending {
                due: k + n,
                horizon: j,
                q: WithAnchors {
                    model: model[j],
                    true_theta: truth[j],
                    constant_velocity: core::array::from_fn(|c| mq[c] + hz * mqd[c]),
                },
            });
        }
    }

    /// RK4 roll-out of ẅ = closed loop(Θ) from (w, ẇ) at step `k`; q at each horizon
    /// (NaN from the step where the state leaves ±[`OUTPUT_LIMIT`] or is not finite).
    pub fn roll(
        &mut self,
        k: u64,
        w: &[f64; N],
        wd: &[f64; N],
        theta: &Theta,
    ) -> [[f64; N]; MAX_HORIZONS] {
        self.roll_inner(k, w, wd, theta, false)
    }

    /// [`Self::roll`], recording the path's points (`record`) into the pre-allocated buffer.
    fn roll_inner(
        &mut self,
        k: u64,
        w: &[f64; N],
        wd: &[f64; N],
        theta: &Theta,
        record: bool,
    ) -> [[f64; N]; MAX_HORIZONS] {
        let mut out = [[0.0; N]; MAX_HORIZONS];
        let first = self.path_values.len();
        if record {
            self.path_values.extend_from_slice(&w[..3]);
        }
        let mut y = [0.0; 2 * N];
        y[..N].copy_from_slice(w);
        y[N..].copy_from_slice(wd);
        self.clock.seek(k);
        let last = self.steps.last().copied().unwrap_or(0);
        let mut j = 0;
        for n in 1..=last {
            let exo = self.clock.next_step();
            rk4_step(&mut y, self.dt, |stage, ys, dy| {
                let q: &[f64; N] = ys[..N].try_into().unwrap();
                let qd: &[f64; N] = ys[N..].try_into().unwrap();
                let a = closed_loop(&self.gains, theta, q, qd, &exo[STAGE_TIME[stage]]).accel;
                dy[..N].copy_from_slice(qd);
                dy[N..].copy_from_slice(&a);
            });
            if !y.iter().all(|v| v.is_finite() && v.abs() <= OUTPUT_LIMIT) {
                for o in out.iter_mut().skip(j) {
                    *o = [f64::NAN; N];
                }
                if record {
                    let end = first + 3 * self.path_points;
                    self.path_values.resize(end, f64::NAN);
                }
                return out;
            }
            if record && (n.is_multiple_of(self.path_every) || n == last) {
                self.path_values.extend_from_slice(&y[..3]);
            }
            while j < self.steps.len() && self.steps[j] == n {
                out[j].copy_from_slice(&y[..N]);
                j += 1;
            }
        }
        out
    }

    /// The report: per horizon, RMS per coordinate of the forecast and of its two anchors.
    pub fn report(&self) -> Vec<HorizonReport> {
        self.horizons
            .iter()
            .zip(&self.sums)
            .map(|(&h, s)| {
                let rms = |v: &[f64; N]| (s.n > 0).then(|| v.map(|x| (x / s.n as f64).sqrt()));
                let pos =
                    |v: &[f64; N]| (s.n > 0).then(|| ((v[0] + v[1] + v[2]) / s.n as f64).sqrt());
                HorizonReport {
                    horizon_s: h,
                    forecasts: s.n,
                    diverged: s.diverged,
                    rms: rms(&s.sq.model),
                    rms_true_theta: rms(&s.sq.true_theta),
                    rms_constant_velocity: rms(&s.sq.constant_velocity),
                    rms_position_m: pos(&s.sq.model),
                    rms_position_true_theta_m: pos(&s.sq.true_theta),
                    rms_position_constant_velocity_m: pos(&s.sq.constant_velocity),
                }
            })
            .collect()
    }
}

/// One horizon's forecast errors over the run (`null` before any forecast came due).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HorizonReport {
    /// Horizon (s).
    pub horizon_s: f64,
    /// Forecasts scored (those whose time the run reached).
    pub forecasts: u64,
    /// Forecasts whose roll-out diverged (left ±1e4 or became non-finite; not scored).
    pub diverged: u64,
    /// RMS(forecast − q_true) per coordinate (m, rad).
    pub rms: Option<[f64; N]>,
    /// The same from the same inferred state with the true Θ.
    pub rms_true_theta: Option<[f64; N]>,
    /// The constant-velocity extrapolation of the measurements, q_meas + H·q̇_meas.
    pub rms_constant_velocity: Option<[f64; N]>,
    /// RMS of the position error ‖p̂ − p‖ (m), forecast.
    pub rms_position_m: Option<f64>,
    /// … with the true Θ.
    pub rms_position_true_theta_m: Option<f64>,
    /// … constant velocity.
    pub rms_position_constant_velocity_m: Option<f64>,
}
