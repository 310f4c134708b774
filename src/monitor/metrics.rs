//! Running accumulators of a run: the error sums of each case (Table III, RMS against the
//! truth, the noise drawn) and the drone's peak inputs and angles.

use crate::model::quadcopter::{N, Theta};
use serde::Serialize;

/// Running sums over the samples of one case: the whole run's (every sample from
/// `metrics_start` on) and, in [`CaseMetrics::late`], the same squared errors over the
/// samples of its second half.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseMetrics {
    /// Number of samples.
    pub n: u64,
    /// Σ |y − w| (Table III).
    pub sum_abs_meas: [f64; N],
    /// Σ (w − q)².
    pub sum_sq_truth: [f64; N],
    /// Σ (y − q)² (the noise actually drawn).
    pub sum_sq_noise: [f64; N],
    /// The squared errors over the samples above whose time t also satisfies
    /// t ≥ horizon/2 (the second half of the run, past the initial transient).
    pub late: SquareSums,
}

/// Σ (w − q)² and Σ (y − q)² over a subset of the samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SquareSums {
    /// Number of samples.
    pub n: u64,
    /// Σ (w − q)².
    pub sum_sq_truth: [f64; N],
    /// Σ (y − q)².
    pub sum_sq_noise: [f64; N],
}

impl SquareSums {
    /// RMS(w − q) and RMS(y − q) per coordinate (0 with no sample).
    pub fn rms(&self) -> ([f64; N], [f64; N]) {
        let n = self.n.max(1) as f64;
        (
            self.sum_sq_truth.map(|v| (v / n).sqrt()),
            self.sum_sq_noise.map(|v| (v / n).sqrt()),
        )
    }
}

impl CaseMetrics {
    /// Adds one sample: true q, measured y, model output w; `late`: the sample is also one of
    /// the second half's ([`CaseMetrics::late`]).
    #[inline]
    pub fn add(&mut self, q: &[f64; N], y: &[f64; N], w: &[f64; N], late: bool) {
        self.n += 1;
        if late {
            self.late.n += 1;
        }
        for i in 0..N {
            let e_truth = (w[i] - q[i]) * (w[i] - q[i]);
            let e_noise = (y[i] - q[i]) * (y[i] - q[i]);
            self.sum_abs_meas[i] += (y[i] - w[i]).abs();
            self.sum_sq_truth[i] += e_truth;
            self.sum_sq_noise[i] += e_noise;
            if late {
                self.late.sum_sq_truth[i] += e_truth;
                self.late.sum_sq_noise[i] += e_noise;
            }
        }
    }

    /// `f(i)` divided by the number of samples (at least 1), per coordinate.
    pub fn per_sample(&self, f: impl Fn(usize) -> f64) -> [f64; N] {
        let n = self.n.max(1) as f64;
        core::array::from_fn(|i| f(i) / n)
    }
}

/// Peaks of the drone's flight so far (is the excitation plausible?).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Peaks {
    /// max |u| per input [F, τφ, τθ, τψ] (excitation included), sampled every step.
    pub input: [f64; 4],
    /// max |φ|, |θ|, |ψ| (degrees).
    pub angle_deg: [f64; 3],
}

/// What Table II's % of a parameter is relative to: |θ_k| where the truth is nonzero, 1
/// where it is zero (θ8; the paper prints θ̂8 = −0.003 as 0.3). A quantity v in θ_k's units
/// is 100·v/scale % (an error, a bound σ, a stated σ), and p % is p/100·scale.
pub fn table2_scale(truth: f64) -> f64 {
    if truth != 0.0 { truth.abs() } else { 1.0 }
}

/// Parameter error as Table II prints it: 100·|θ̂ − θ|/[`table2_scale`] (relative in % where
/// the truth is nonzero, 100·|θ̂ − θ| where it is zero).
pub fn theta_error_pct(truth: &Theta, est: &Theta) -> Theta {
    core::array::from_fn(|k| 100.0 * (est[k] - truth[k]).abs() / table2_scale(truth[k]))
}
