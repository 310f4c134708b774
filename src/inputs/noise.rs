//! Seeded measurement noise.
//!
//! Gaussian, independent per coordinate and per sample, drawn from xoshiro256++ (the
//! `rand_xoshiro` crate, seeded through SplitMix64 from the scenario's `seed`) with
//! Marsaglia's polar method evaluated with `libm`. `rand_distr` is not used because its
//! normal sampler calls the platform's `ln`/`exp`; the polar method on `libm` gives the same
//! bits natively and in WebAssembly (and needs no sine or cosine, unlike Box–Muller).
//!
//! Every sample draws all 12 values (q and q̇) in a fixed order, whichever cases run, so the
//! noise a case sees depends only on the seed and the step index.

use crate::error::{ConfigError, check_all};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// Measurement noise: zero-mean Gaussian, given by its mean absolute value per coordinate
/// (σ = mean_abs·√(π/2)), because that is what Table III's Case 1 column reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Mean |noise| on x, y, z (m) and φ, θ, ψ (rad).
    #[cfg_attr(
        not(target_arch = "wasm32"),
        schemars(inner(range(min = 0.0, max = 1e3)))
    )]
    pub position_mean_abs: [f64; 6],
    /// Mean |noise| on ẋ, ẏ, ż (m/s) and φ̇, θ̇, ψ̇ (rad/s); only Case 1 measures q̇.
    #[cfg_attr(
        not(target_arch = "wasm32"),
        schemars(inner(range(min = 0.0, max = 1e3)))
    )]
    pub velocity_mean_abs: [f64; 6],
    /// A constant bias b added to every measurement: b[0..6] on q (m, rad), b[6..12] on q̇
    /// (m/s, rad/s); default 0 (unbiased sensors). The estimators are not told.
    #[serde(skip_serializing_if = "is_zero_bias")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(
        inner(range(min = -1e3, max = 1e3)),
        extend("default" = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    ))]
    pub bias: [f64; 12],
    /// The noise level the estimators are told, as a factor on the true σ: their `noise_std`
    /// is assumed_scale·σ (default 1: they know it; 1/3: the real noise is 3× what they
    /// assume). Only laws that weight the error by σ (Gauss–Newton) use it.
    #[serde(skip_serializing_if = "is_one")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e3), extend("exclusiveMinimum" = 0.0, "default" = 1.0)))]
    pub assumed_scale: f64,
    /// Measurement latency (s): the sensors report the drone's state of round(delay/dt) steps
    /// before ([`crate::inputs::latency`]); default 0. The estimators are not told.
    #[serde(skip_serializing_if = "is_zero")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1.0), extend("default" = 0.0)))]
    pub delay: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_zero_bias(b: &[f64; 12]) -> bool {
    b.iter().all(|&v| v == 0.0)
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

impl Default for NoiseConfig {
    /// Table III, Case 1: ≈ 0.1 on x, y and ≈ 0.005 on z, φ, θ, ψ. The paper gives no
    /// velocity noise; we use the same figures per coordinate.
    fn default() -> Self {
        let n = [0.1, 0.1, 0.005, 0.005, 0.005, 0.005];
        Self {
            position_mean_abs: n,
            velocity_mean_abs: n,
            bias: [0.0; 12],
            assumed_scale: 1.0,
            delay: 0.0,
        }
    }
}

impl NoiseConfig {
    /// Standard deviations (q, q̇).
    pub fn std(&self) -> ([f64; 6], [f64; 6]) {
        (
            self.position_mean_abs.map(|v| v * MEAN_ABS_TO_STD),
            self.velocity_mean_abs.map(|v| v * MEAN_ABS_TO_STD),
        )
    }

    /// The standard deviations the estimators are told: assumed_scale × [`NoiseConfig::std`].
    pub fn assumed_std(&self) -> ([f64; 6], [f64; 6]) {
        let (q, qd) = self.std();
        if self.assumed_scale == 1.0 {
            return (q, qd);
        }
        let k = self.assumed_scale;
        (q.map(|v| k * v), qd.map(|v| k * v))
    }

    /// The bias on q and on q̇, or `None` when it is zero.
    pub fn bias_parts(&self) -> Option<([f64; 6], [f64; 6])> {
        if is_zero_bias(&self.bias) {
            return None;
        }
        let b = &self.bias;
        Some((
            core::array::from_fn(|i| b[i]),
            core::array::from_fn(|i| b[6 + i]),
        ))
    }

    /// Checks the lists, the bias, the assumed scale and the delay (`field` = `noise`).
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        check_all(&format!("{field}.bias"), &self.bias, -1e3, 1e3, false)?;
        crate::error::check_range(&format!("{field}.delay"), self.delay, 0.0, 1.0, false)?;
        crate::error::check_range(
            &format!("{field}.assumed_scale"),
            self.assumed_scale,
            0.0,
            1e3,
            true,
        )?;
        check_all(
            &format!("{field}.position_mean_abs"),
            &self.position_mean_abs,
            0.0,
            1e3,
            false,
        )?;
        check_all(
            &format!("{field}.velocity_mean_abs"),
            &self.velocity_mean_abs,
            0.0,
            1e3,
            false,
        )
    }
}

/// E|n| = σ·√(2/π) for a centred Gaussian; scenarios give noise as mean absolute values
/// (Table III's Case 1 figures are mean absolute errors).
pub const MEAN_ABS_TO_STD: f64 = 1.253_314_137_315_500_3; // √(π/2)

/// Standard normal generator.
#[derive(Clone, Debug)]
pub struct Gaussian {
    rng: Xoshiro256PlusPlus,
    spare: Option<f64>,
}

impl Gaussian {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            spare: None,
        }
    }

    /// Uniform on (−1, 1) (53-bit resolution, never ±1).
    fn uniform_signed(&mut self) -> f64 {
        // k in [0, 2^53): (2k + 1)/2^53 − 1 ∈ (−1, 1).
        let k = self.rng.next_u64() >> 11;
        (2 * k + 1) as f64 * (1.0 / 9_007_199_254_740_992.0) - 1.0
    }

    /// One N(0, 1) draw (Marsaglia's polar method: two per accepted pair, no trigonometry).
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        loop {
            let u = self.uniform_signed();
            let v = self.uniform_signed();
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * libm::log(s) / s).sqrt();
                self.spare = Some(v * f);
                return u * f;
            }
        }
    }
}

/// Noise added to one sample of the measurements (with `noise.bias`, the bias included).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeasurementNoise {
    /// Added to q.
    pub q: [f64; 6],
    /// Added to q̇ (seen by Case 1 only).
    pub qd: [f64; 6],
}

/// Draws [`MeasurementNoise`] with given standard deviations.
#[derive(Clone, Debug)]
pub struct NoiseSource {
    gauss: Gaussian,
    std_q: [f64; 6],
    std_qd: [f64; 6],
    bias: Option<([f64; 6], [f64; 6])>,
}

impl NoiseSource {
    /// `std_q`, `std_qd`: standard deviations per coordinate.
    pub fn new(seed: u64, std_q: [f64; 6], std_qd: [f64; 6]) -> Self {
        Self {
            gauss: Gaussian::new(seed),
            std_q,
            std_qd,
            bias: None,
        }
    }

    /// Adds a constant bias (on q, on q̇) to every sample.
    pub fn with_bias(mut self, bias: Option<([f64; 6], [f64; 6])>) -> Self {
        self.bias = bias;
        self
    }

    /// The next sample (12 draws).
    pub fn draw(&mut self) -> MeasurementNoise {
        let mut n = MeasurementNoise::default();
        for i in 0..6 {
            n.q[i] = self.std_q[i] * self.gauss.sample();
        }
        for i in 0..6 {
            n.qd[i] = self.std_qd[i] * self.gauss.sample();
        }
        if let Some((bq, bqd)) = &self.bias {
            for i in 0..6 {
                n.q[i] += bq[i];
                n.qd[i] += bqd[i];
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_moments() {
        let mut g = Gaussian::new(7);
        let n = 200_000;
        let (mut s1, mut s2, mut sa) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let x = g.sample();
            s1 += x;
            s2 += x * x;
            sa += x.abs();
        }
        let nf = n as f64;
        assert!((s1 / nf).abs() < 0.01);
        assert!((s2 / nf - 1.0).abs() < 0.01);
        // Mean absolute value √(2/π) ≈ 0.7979.
        assert!((sa / nf - 1.0 / MEAN_ABS_TO_STD).abs() < 0.005);
    }

    #[test]
    fn seeds_reproduce_and_differ() {
        let a: Vec<f64> = {
            let mut g = Gaussian::new(42);
            (0..10).map(|_| g.sample()).collect()
        };
        let b: Vec<f64> = {
            let mut g = Gaussian::new(42);
            (0..10).map(|_| g.sample()).collect()
        };
        let c: Vec<f64> = {
            let mut g = Gaussian::new(43);
            (0..10).map(|_| g.sample()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
