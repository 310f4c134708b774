//! The wind the simulated drone flies in (`plant.wind`): a mean wind plus gusts, a seeded
//! first-order Gauss–Markov process per axis (the Dryden model's low-order form). Only the
//! drone feels it, through its drag, which acts on the airspeed v − w: the estimators'
//! model class has no wind.
//!
//! The gusts come from a generator of their own, seeded from the scenario's `seed` on a
//! stream apart from the measurement noise's, so a scenario with gusts sees the same sensor
//! noise as the same scenario without them.

use crate::error::{ConfigError, check_all, check_range};
use crate::inputs::noise::Gaussian;
use serde::{Deserialize, Serialize};

/// A mean wind and its gusts, in the world frame (x, y, z).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Wind {
    /// Mean wind velocity [w_x, w_y, w_z] (m/s), each within ±50.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "minimum": -50.0, "maximum": 50.0})))]
    pub mean: [f64; 3],
    /// Standard deviation of the gusts per axis (m/s), 0 to 20; 0 = a steady wind.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "minimum": 0.0, "maximum": 20.0})))]
    pub gust_sd: [f64; 3],
    /// Correlation time T of the gusts (s), from the step dt to 10⁴: the gust's
    /// autocorrelation is σ²·e^{−|Δt|/T}.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e4), extend("exclusiveMinimum" = 0.0)))]
    pub gust_time: f64,
}

impl Default for Wind {
    fn default() -> Self {
        Self {
            mean: [0.0; 3],
            gust_sd: [0.0; 3],
            gust_time: 1.0,
        }
    }
}

impl Wind {
    /// Checks the fields (`field` = the wind's JSON path, `plant.wind`) for a step of `dt` s.
    pub fn validate(&self, field: &str, dt: f64) -> Result<(), ConfigError> {
        check_all(&format!("{field}.mean"), &self.mean, -50.0, 50.0, false)?;
        check_all(&format!("{field}.gust_sd"), &self.gust_sd, 0.0, 20.0, false)?;
        check_range(
            &format!("{field}.gust_time"),
            self.gust_time,
            dt,
            1e4,
            false,
        )
        .map_err(|e| e.with_note(format!("the gusts' correlation time, at least dt = {dt} s")))
    }
}

/// The seed stream of the gusts, mixed into the scenario's seed (the measurement noise uses
/// the seed itself).
const GUST_STREAM: u64 = 0x9e37_79b9_7f4a_7c15;

/// The wind at each step: the mean plus the gust state, held over the step, then advanced
/// exactly for a step of `h`: g ← a·g + σ·√(1 − a²)·ξ with a = e^{−h/T}, ξ ~ N(0, 1), so
/// that g stays N(0, σ²) at every step (the first gust is drawn from it as well).
#[derive(Clone, Debug)]
pub struct Gusts {
    mean: [f64; 3],
    sd: [f64; 3],
    a: f64,
    gust: [f64; 3],
    gauss: Option<Gaussian>,
}

impl Gusts {
    /// The wind of `wind` for steps of `h` s, its first gust drawn from `seed`.
    pub fn new(wind: &Wind, seed: u64, h: f64) -> Self {
        let still = wind.gust_sd.iter().all(|&s| s == 0.0);
        let mut gauss = (!still).then(|| Gaussian::new(seed ^ GUST_STREAM));
        let gust = match gauss.as_mut() {
            Some(g) => core::array::from_fn(|i| wind.gust_sd[i] * g.sample()),
            None => [0.0; 3],
        };
        Self {
            mean: wind.mean,
            sd: wind.gust_sd,
            a: libm::exp(-h / wind.gust_time),
            gust,
            gauss,
        }
    }

    /// The wind velocity of the current step (m/s).
    pub fn now(&self) -> [f64; 3] {
        core::array::from_fn(|i| self.mean[i] + self.gust[i])
    }

    /// Moves to the next step.
    pub fn advance(&mut self) {
        let Some(g) = self.gauss.as_mut() else {
            return;
        };
        let spread = (1.0 - self.a * self.a).sqrt();
        for i in 0..3 {
            self.gust[i] = self.a * self.gust[i] + self.sd[i] * spread * g.sample();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gusts are stationary N(0, σ²) with autocorrelation e^{−Δt/T}: measured over 400 000
    /// steps of 10 ms with T = 0.5 s (16 000 correlation times, so the estimates' own spread is
    /// under 2 %).
    #[test]
    fn gusts_have_their_variance_and_correlation_time() {
        let wind = Wind {
            mean: [1.0, -2.0, 0.5],
            gust_sd: [0.8, 0.3, 0.0],
            gust_time: 0.5,
        };
        let h = 0.01;
        let mut g = Gusts::new(&wind, 7, h);
        let n = 400_000;
        let lag = 50; // one correlation time
        let mut xs = Vec::with_capacity(n);
        for _ in 0..n {
            xs.push(g.now());
            g.advance();
        }
        for axis in 0..2 {
            let v: Vec<f64> = xs.iter().map(|w| w[axis] - wind.mean[axis]).collect();
            let mean = v.iter().sum::<f64>() / n as f64;
            let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
            let sd = wind.gust_sd[axis];
            assert!(
                (var.sqrt() / sd - 1.0).abs() < 0.03,
                "axis {axis}: sd {}",
                var.sqrt()
            );
            assert!(mean.abs() < 0.05 * sd, "axis {axis}: mean {mean}");
            let cov = (0..n - lag)
                .map(|k| (v[k] - mean) * (v[k + lag] - mean))
                .sum::<f64>()
                / (n - lag) as f64;
            let rho = cov / var;
            assert!(
                (rho - libm::exp(-1.0)).abs() < 0.03,
                "axis {axis}: ρ(T) = {rho}"
            );
        }
        // No gusts on z: the mean wind exactly.
        assert!(xs.iter().all(|w| w[2] == 0.5));
    }

    #[test]
    fn gusts_reproduce_with_their_seed_and_a_steady_wind_draws_nothing() {
        let wind = Wind {
            gust_sd: [0.5; 3],
            ..Wind::default()
        };
        let run = |seed| {
            let mut g = Gusts::new(&wind, seed, 0.001);
            (0..100)
                .map(|_| {
                    g.advance();
                    g.now()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        let steady = Gusts::new(
            &Wind {
                mean: [2.0, 0.0, 0.0],
                ..Wind::default()
            },
            3,
            0.001,
        );
        assert!(steady.gauss.is_none());
        assert_eq!(steady.now(), [2.0, 0.0, 0.0]);
    }

    #[test]
    fn a_bad_field_is_named_with_its_range() {
        let w = Wind {
            gust_time: 1e-5,
            ..Wind::default()
        };
        let e = w.validate("plant.wind", 1e-3).unwrap_err().to_string();
        assert!(e.contains("plant.wind.gust_time"), "{e}");
        let w = Wind {
            mean: [0.0, 60.0, 0.0],
            ..Wind::default()
        };
        let e = w.validate("plant.wind", 1e-3).unwrap_err().to_string();
        assert!(e.contains("plant.wind.mean[1]"), "{e}");
    }
}
