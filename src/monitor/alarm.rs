//! Intent-change alarm: a detector on a case's output error e = q_meas − w, generic over
//! cases (it sees only the measurements and the case's output w), raising an alarm when the
//! error becomes much larger than the case usually makes it — e.g. when the drone's
//! reference switched (`reference.switch`) and the model, which keeps the old one, no
//! longer explains the measurements.
//!
//! The test, per sample k (every integration step): s_k = (1/6) Σ_i (e_i/σ_i)², the
//! output error normalized by the noise σ the estimators are told (`noise.assumed_scale` ×
//! σ, floored at `floor` for noise-free coordinates); a **windowed χ² statistic** S_k =
//! mean of s over the last `window` seconds (with a white, exactly modelled residual S ≈ 1
//! with a spread of √(2/(6·window/dt))); and a **baseline** B_k, an exponentially weighted
//! mean of s with time constant `baseline` (the case's usual misfit, at least 1). An alarm is
//! raised when S_k > `threshold`·max(B_{k−1}, 1) at t ≥ `start` (the warm-up in which the
//! baseline forms); it re-arms once the statistic has stayed below that level for a whole
//! window. After the warm-up the baseline is frozen while the statistic is above the
//! threshold, so that a persistent change is not absorbed into it.

use crate::error::{ConfigError, check_all, check_range};
use crate::model::quadcopter::N;
use serde::{Deserialize, Serialize};

/// The detector's settings (`alarm` in the scenario).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct AlarmConfig {
    /// Run the detector on every case (default false).
    pub enabled: bool,
    /// Window of the χ² statistic (s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 60.0), extend("exclusiveMinimum" = 0.0)))]
    pub window: f64,
    /// Time constant of the baseline (s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 3600.0), extend("exclusiveMinimum" = 0.0)))]
    pub baseline: f64,
    /// Alarm when the statistic exceeds threshold × the baseline (> 1).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 1.0)))]
    pub threshold: f64,
    /// No alarm before this time (s): the warm-up (default 30 s: the paper's climb and the
    /// estimates' first convergence).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 3600.0)))]
    pub start: f64,
    /// Smallest σ per coordinate (m, rad) the error is normalized by (for noise-free
    /// coordinates).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e3})))]
    pub floor: [f64; N],
    /// On a case's first alarm, hold its estimates for the rest of the run (default false):
    /// its update law stops (Θ̂, and a Gauss–Newton or least-squares covariance, stay as
    /// they are) — the alarm says the drone no longer flies the reference the model assumes,
    /// so the output error no longer carries information about Θ under the model, and a law
    /// that keeps learning from it learns the wrong model (the `intent` preset's Case 1 on
    /// the paper's law diverged 18 s after the switch). The CLOE cases only; the Kalman
    /// comparators keep filtering. The report gives the time (`estimates_held_at`).
    pub hold: bool,
}

impl Default for AlarmConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            window: 0.5,
            baseline: 20.0,
            threshold: 4.0,
            start: 30.0,
            floor: [1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4],
            hold: false,
        }
    }
}

impl AlarmConfig {
    /// True if every field is at its default (then the scenario's JSON omits `alarm`).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the fields (`field` = `alarm`) against dt and the horizon (s).
    pub fn validate(&self, field: &str, dt: f64, horizon: f64) -> Result<(), ConfigError> {
        let f = |k: &str| format!("{field}.{k}");
        check_range(&f("window"), self.window, dt, 60.0, false)
            .map_err(|e| e.with_note("dt ≤ window ≤ 60 s"))?;
        check_range(&f("baseline"), self.baseline, self.window, 3600.0, false)
            .map_err(|e| e.with_note("window ≤ baseline ≤ 3600 s"))?;
        check_range(&f("threshold"), self.threshold, 1.0, 1e6, true)?;
        check_range(&f("start"), self.start, 0.0, horizon.max(MAX_START), false)?;
        check_all(&f("floor"), &self.floor, 0.0, 1e3, true)
    }
}

/// Largest warm-up (s) accepted, whatever the horizon (a start beyond the horizon raises no
/// alarm).
pub const MAX_START: f64 = 3600.0;

/// One running detector (one per case).
#[derive(Clone, Debug)]
pub struct Detector {
    inv_var: [f64; N],
    ring: Vec<f64>,
    pos: usize,
    filled: usize,
    sum: f64,
    baseline: f64,
    /// dt / baseline time constant.
    alpha: f64,
    threshold: f64,
    start: f64,
    armed: bool,
    below: usize,
    statistic: f64,
    hold: bool,
}

impl Detector {
    /// A detector with settings `c`, the noise σ per coordinate the estimators are told
    /// (m, rad) and the step `dt` (s). Allocates its window here, never while stepping.
    pub fn new(c: &AlarmConfig, sigma: &[f64; N], dt: f64) -> Self {
        let n = ((c.window / dt).round() as usize).max(1);
        Self {
            inv_var: core::array::from_fn(|i| 1.0 / sigma[i].max(c.floor[i]).powi(2)),
            ring: vec![0.0; n],
            pos: 0,
            filled: 0,
            sum: 0.0,
            baseline: 1.0,
            alpha: (dt / c.baseline).min(1.0),
            threshold: c.threshold,
            start: c.start,
            armed: true,
            below: 0,
            statistic: 0.0,
            hold: c.hold,
        }
    }

    /// Whether an alarm holds the case's estimates (`alarm.hold`).
    pub fn holds(&self) -> bool {
        self.hold
    }

    /// The windowed statistic S relative to the baseline, at the last sample.
    pub fn statistic(&self) -> f64 {
        self.statistic
    }

    /// Takes the sample at `t` (s) of the measured q `y` and the case's output `w`; true
    /// when it raises an alarm.
    pub fn observe(&mut self, t: f64, y: &[f64; N], w: &[f64; N]) -> bool {
        let s = (0..N)
            .map(|i| (y[i] - w[i]).powi(2) * self.inv_var[i])
            .sum::<f64>()
            / N as f64;
        let n = self.ring.len();
        let old = core::mem::replace(&mut self.ring[self.pos], s);
        self.sum += s - old;
        self.pos += 1;
        if self.pos == n {
            // Re-sum once per window: no drift of the running sum.
            self.pos = 0;
            self.sum = self.ring.iter().sum();
        }
        self.filled = (self.filled + 1).min(n);
        let mean = self.sum / self.filled as f64;
        let level = self.baseline.max(1.0);
        self.statistic = mean / level;
        let above = self.statistic > self.threshold;
        if !above || t < self.start {
            self.baseline += self.alpha * (s - self.baseline);
        }
        if !s.is_finite() {
            return false;
        }
        if above {
            self.below = 0;
            if self.armed && t >= self.start && self.filled == n {
                self.armed = false;
                return true;
            }
        } else {
            self.below += 1;
            if self.below >= n {
                self.armed = true;
            }
        }
        false
    }
}

/// What the alarms of one case say about a run: against the switch (if any), the detection
/// delay and the false alarms (those before it), per hour of monitored flight.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AlarmSummary {
    /// Every alarm (s).
    pub times: Vec<f64>,
    /// The switch time (s), if the scenario has one.
    pub switch_at: Option<f64>,
    /// First alarm at or after the switch minus the switch time (s); `None` if none.
    pub detection_delay_s: Option<f64>,
    /// Alarms before the switch (all alarms without one), at t ≥ `start`.
    pub false_alarms: usize,
    /// Hours of flight monitored for false alarms: from `start` to the switch (or the end).
    pub monitored_h: f64,
}

impl AlarmSummary {
    /// From the alarm times of a run that reached `end` (s).
    pub fn new(times: &[f64], start: f64, switch_at: Option<f64>, end: f64) -> Self {
        let until = switch_at.unwrap_or(end).min(end);
        Self {
            times: times.to_vec(),
            switch_at,
            detection_delay_s: switch_at
                .and_then(|s| times.iter().find(|&&t| t >= s).map(|t| t - s)),
            false_alarms: times.iter().filter(|&&t| t < until).count(),
            monitored_h: (until - start).max(0.0) / 3600.0,
        }
    }
}

/// Detection delay counted as prompt in the statistics across seeds (s): twice the
/// detector's default window (0.5 s), the shortest delay its windowed statistic allows with
/// margin, and a twentieth of the reference's circle period (20 s).
pub const DELAY_TARGET_S: f64 = 1.0;

/// The alarms of one case across seeds (`cloe sweep`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AlarmSweep {
    /// Seeds run.
    pub seeds: usize,
    /// Seeds whose scenario has a reference switch.
    pub switch_seeds: usize,
    /// Seeds with an alarm at or after the switch.
    pub detected: usize,
    /// Seeds detected within [`DELAY_TARGET_S`] of the switch.
    pub detected_within_1s: usize,
    /// Mean detection delay over the detected seeds (s).
    pub delay_mean_s: Option<f64>,
    /// Largest detection delay (s) and its seed.
    pub delay_worst_s: Option<(f64, u64)>,
    /// Seeds not detected.
    pub missed_seeds: Vec<u64>,
    /// False alarms summed over the seeds.
    pub false_alarms: usize,
    /// Flight monitored for them, summed over the seeds (h).
    pub monitored_h: f64,
    /// false_alarms / monitored_h (`None` without monitored flight).
    pub false_alarms_per_h: Option<f64>,
}

impl AlarmSweep {
    /// From (seed, summary) pairs.
    pub fn of(runs: &[(u64, &AlarmSummary)]) -> Self {
        let with_switch: Vec<&(u64, &AlarmSummary)> =
            runs.iter().filter(|r| r.1.switch_at.is_some()).collect();
        let delays: Vec<(u64, f64)> = with_switch
            .iter()
            .filter_map(|r| r.1.detection_delay_s.map(|d| (r.0, d)))
            .collect();
        let false_alarms = runs.iter().map(|r| r.1.false_alarms).sum();
        let monitored_h: f64 = runs.iter().map(|r| r.1.monitored_h).sum();
        Self {
            seeds: runs.len(),
            switch_seeds: with_switch.len(),
            detected: delays.len(),
            detected_within_1s: delays.iter().filter(|d| d.1 <= DELAY_TARGET_S).count(),
            delay_mean_s: (!delays.is_empty())
                .then(|| delays.iter().map(|d| d.1).sum::<f64>() / delays.len() as f64),
            delay_worst_s: delays
                .iter()
                .copied()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(s, d)| (d, s)),
            missed_seeds: with_switch
                .iter()
                .filter(|r| r.1.detection_delay_s.is_none())
                .map(|r| r.0)
                .collect(),
            false_alarms,
            monitored_h,
            false_alarms_per_h: (monitored_h > 0.0).then(|| false_alarms as f64 / monitored_h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_residual_stays_quiet_and_a_jump_alarms_once() {
        let c = AlarmConfig {
            enabled: true,
            start: 1.0,
            window: 0.2,
            ..AlarmConfig::default()
        };
        let sigma = [0.1; N];
        let dt = 1e-3;
        let mut d = Detector::new(&c, &sigma, dt);
        let mut g = crate::inputs::noise::Gaussian::new(5);
        let mut alarms = Vec::new();
        for k in 0..20_000 {
            let t = k as f64 * dt;
            let jump = if t >= 15.0 { 0.5 } else { 0.0 };
            let y: [f64; N] = core::array::from_fn(|_| 0.1 * g.sample() + jump);
            if d.observe(t, &y, &[0.0; N]) {
                alarms.push(t);
            }
        }
        assert_eq!(alarms.len(), 1, "{alarms:?}");
        assert!(alarms[0] >= 15.0 && alarms[0] < 15.1, "{alarms:?}");
    }
}
