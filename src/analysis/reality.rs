//! A reality family (`cloe family --reality`): each drawn drone also flies in a world that is
//! not the model — wind with gusts, an unmodelled quadratic drag, a motor lag, biased sensors
//! and a controller on its own measurements — drawn per drone, seeded, in stated ranges:
//!
//! | deviation | draw |
//! |---|---|
//! | mean wind | horizontal, speed uniform in [0, 3] m/s, heading uniform |
//! | gusts | σ uniform in [0, 1] m/s on x and y, [0, 0.5] on z; correlation time uniform in [0.5, 5] s |
//! | quadratic drag | c uniform in [0, 0.1] kg/m |
//! | motor lag | τ uniform in [0, 30] ms (none when under half the run's step) |
//! | sensor bias | per coordinate of q and q̇, uniform in [−1, 1] × the noise's σ |
//! | feedback | the controller flies on the measured state |
//! | latency | with `--reality-delay D`: uniform in [0, D] s (`noise.delay`, whole steps); none by default |
//!
//! The deviations come from a generator of their own (the family's seed on another stream),
//! so a family's drones and priors are the same with and without `--reality`; the latency
//! from a third stream, so that the other deviations are the same with and without it.

use crate::inputs::wind::Wind;
use crate::model::controller::Feedback;
use crate::scenario::Scenario;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use serde::Serialize;

/// One drone's world: what [`apply`] sets in its scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reality {
    /// `plant.wind`.
    pub wind: Wind,
    /// `plant.quadratic_drag` (kg/m).
    pub quadratic_drag: f64,
    /// `plant.motor_lag` as drawn (s); [`apply`] drops one under half the step.
    pub motor_lag: f64,
    /// `noise.bias` in units of the noise's σ per coordinate (q, then q̇), each in [−1, 1].
    pub bias_sigmas: [f64; 12],
    /// `controller.feedback`.
    pub feedback: Feedback,
    /// `noise.delay` as drawn (s; 0: none).
    #[serde(skip_serializing_if = "is_zero")]
    pub delay: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The stream of the deviations, mixed into the family's seed.
const REALITY_STREAM: u64 = 0xd1b5_4a32_d192_ed03;
/// The stream of the latency.
const LATENCY_STREAM: u64 = 0x8cb9_2ba7_2f3d_8dd7;

/// A uniform draw on [0, 1) of 53 bits.
fn uniform(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
}

/// The worlds of `n` drones drawn from the family's `seed`, the sensors' latency uniform in
/// [0, `max_delay`] s (see the module documentation).
pub fn draw(n: usize, seed: u64, max_delay: f64) -> Vec<Reality> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ REALITY_STREAM);
    let mut late = Xoshiro256PlusPlus::seed_from_u64(seed ^ LATENCY_STREAM);
    let mut unit = move || uniform(&mut rng);
    (0..n)
        .map(|_| {
            let speed = 3.0 * unit();
            let heading = 2.0 * core::f64::consts::PI * unit();
            let wind = Wind {
                mean: [speed * libm::cos(heading), speed * libm::sin(heading), 0.0],
                gust_sd: [unit(), unit(), 0.5 * unit()],
                gust_time: 0.5 + 4.5 * unit(),
            };
            let quadratic_drag = 0.1 * unit();
            let motor_lag = 0.03 * unit();
            let bias_sigmas = core::array::from_fn(|_| 2.0 * unit() - 1.0);
            let delay = if max_delay > 0.0 {
                max_delay * uniform(&mut late)
            } else {
                0.0
            };
            Reality {
                wind,
                quadratic_drag,
                motor_lag,
                bias_sigmas,
                feedback: Feedback::Measured,
                delay,
            }
        })
        .collect()
}

/// `s` (already adapted to its drone) flown in the world `r`: the bias from the scenario's
/// own noise σ, the motor lag dropped when under half of the step the run takes (the
/// scenario's, or the one derived from the prior, whichever is larger).
pub fn apply(s: &mut Scenario, r: &Reality) {
    s.plant.wind = Some(r.wind.clone());
    s.plant.quadratic_drag = r.quadratic_drag;
    let dt = s.dt.max(s.effective().dt);
    s.plant.motor_lag = if r.motor_lag < 0.5 * dt {
        0.0
    } else {
        r.motor_lag
    };
    let (sq, sqd) = s.noise.std();
    for i in 0..6 {
        s.noise.bias[i] = r.bias_sigmas[i] * sq[i];
        s.noise.bias[6 + i] = r.bias_sigmas[6 + i] * sqd[i];
    }
    s.controller.feedback = r.feedback;
    s.noise.delay = r.delay;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_draws_lie_in_their_ranges_and_reproduce() {
        let a = draw(200, 5, 0.005);
        assert_eq!(a, draw(200, 5, 0.005));
        assert_ne!(a, draw(200, 6, 0.005));
        // The latency leaves the other deviations as they were.
        for (r, plain) in a.iter().zip(draw(200, 5, 0.0)) {
            assert_eq!(plain.delay, 0.0);
            assert_eq!(
                Reality {
                    delay: 0.0,
                    ..r.clone()
                },
                plain
            );
            assert!((0.0..=0.005).contains(&r.delay));
        }
        for r in &a {
            let speed = libm::hypot(r.wind.mean[0], r.wind.mean[1]);
            assert!(speed <= 3.0 && r.wind.mean[2] == 0.0);
            assert!(r.wind.gust_sd[..2].iter().all(|s| (0.0..=1.0).contains(s)));
            assert!((0.0..=0.5).contains(&r.wind.gust_sd[2]));
            assert!((0.5..=5.0).contains(&r.wind.gust_time));
            assert!((0.0..=0.1).contains(&r.quadratic_drag));
            assert!((0.0..=0.03).contains(&r.motor_lag));
            assert!(r.bias_sigmas.iter().all(|b| (-1.0..=1.0).contains(b)));
        }
        // The ranges are covered, not only respected.
        let max = |f: &dyn Fn(&Reality) -> f64| a.iter().map(f).fold(0.0, f64::max);
        assert!(max(&|r| libm::hypot(r.wind.mean[0], r.wind.mean[1])) > 2.8);
        assert!(max(&|r| r.motor_lag) > 0.028);
        assert!(max(&|r| r.delay) > 0.0047);
    }

    #[test]
    fn a_world_applied_is_a_valid_scenario_with_the_bias_in_sigmas() {
        let mut s = Scenario::paper();
        let r = &draw(1, 1, 0.005)[0];
        apply(&mut s, r);
        s.validate().unwrap();
        let (sq, _) = s.noise.std();
        assert_eq!(s.noise.bias[2], r.bias_sigmas[2] * sq[2]);
        assert_eq!(s.controller.feedback, Feedback::Measured);
        assert_eq!(s.noise.delay, r.delay);
    }
}
