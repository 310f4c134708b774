//! The stability projection of an update law (`stability_projection`): θ̂3…θ̂5, the inverse
//! inertias, held where the model's attitude loop is stable and RK4 integrates it at the run's
//! step, and θ̂1, the thrust's gain 1/m, kept positive.

use crate::model::controller::Gains;
use crate::model::integrator::MAX_DT_TIMES_LAMBDA;

/// Index of θ3 (1/Ixx) in Θ, the first of the three inverse inertias.
const INERTIA: usize = 2;

/// θ̂1's floor as a fraction of θ̂1(0).
pub const THRUST_GAIN_FLOOR: f64 = 0.01;

/// θ̂_{3+j} clipped to [0, θ_max,j] after each step. θ_max,j is the 1/I at which axis j's
/// attitude loop s² + θ·k_d·s + θ·k_p (θ times the attitude law's inertia factor) has its
/// stiffest pole at h·λ = [`MAX_DT_TIMES_LAMBDA`], the condition the scenario's validation puts
/// on the drone; 0 keeps the loop's feedback negative. θ̂1 is kept at or above
/// [`THRUST_GAIN_FLOOR`] × |θ̂1(0)|: the model's controller divides by θ̂1 to form its thrust, so
/// at θ̂1 ≤ 0 the model's thrust pulls the other way and its tilt turns the drone's horizontal
/// acceleration around, a model no later data bring back (measured: a reality-family run whose
/// first steps threw θ̂1 below 0 ended 146–411 % off on θ1; floored, 0.4 %); a hundredth is
/// far below any mass a prior here allows for, so that the floor acts only where θ̂1 is
/// running away (on the evaluation reality family, in one run of 60 besides that one, where θ1
/// ends 1.25 % off instead of 1.40 %). The steps at which it acted are counted.
#[derive(Clone, Debug)]
pub struct StabilityProjection {
    max: [f64; 3],
    thrust_gain_min: f64,
    steps: u64,
}

impl StabilityProjection {
    /// The projection for steps of `h` seconds under the controller `gains`, from the initial
    /// estimate of 1/m `theta1_0`: each θ_max,j by bisection on [`Gains::attitude_pole`]
    /// (increasing in |θ|) to a relative 1e-12.
    pub fn new(gains: &Gains, h: f64, theta1_0: f64) -> Self {
        let lam_max = MAX_DT_TIMES_LAMBDA / h;
        let max = core::array::from_fn(|j| {
            let pole = |th: f64| gains.attitude_pole(th, j);
            let mut hi = 1.0;
            while pole(hi) <= lam_max && hi < 1e300 {
                hi *= 2.0;
            }
            let mut lo = 0.0;
            while hi - lo > 1e-12 * hi {
                let mid = 0.5 * (lo + hi);
                if pole(mid) <= lam_max {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        });
        Self {
            max,
            thrust_gain_min: THRUST_GAIN_FLOOR * theta1_0.abs(),
            steps: 0,
        }
    }

    /// θ_max of θ̂3…θ̂5.
    pub fn inertia_max(&self) -> [f64; 3] {
        self.max
    }

    /// The steps so far at which the projection clipped θ̂.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Clips θ̂3…θ̂5 of `theta` (Θ̂, 9 entries) into [0, θ_max] and θ̂1 to its floor; counts
    /// the step if it acted.
    #[inline]
    pub fn project(&mut self, theta: &mut [f64]) {
        let mut acted = theta[0] < self.thrust_gain_min;
        theta[0] = theta[0].max(self.thrust_gain_min);
        for (j, &hi) in self.max.iter().enumerate() {
            let th = &mut theta[INERTIA + j];
            if !(0.0..=hi).contains(th) {
                *th = th.clamp(0.0, hi);
                acted = true;
            }
        }
        self.steps += u64::from(acted);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::{AdaptationGain, UpdateLaw};
    use crate::model::quadcopter::P;

    /// The stability projection clips θ̂3…θ̂5 into [0, θ_max] and θ̂1 to its floor, and counts
    /// the steps it acted on; inside, and for the other parameters, it leaves Θ̂ as it is; a
    /// law without the option does nothing.
    #[test]
    fn the_stability_projection_clips_only_the_inverse_inertias_outside_their_range() {
        let law = UpdateLaw {
            stability_projection: true,
            ..UpdateLaw::default()
        };
        let mut g = AdaptationGain::new([1.0; P], law);
        g.limit_stiffness(&Gains::default(), 1e-3, 2.0);
        let max = g.inertia_max();
        assert!(max.iter().all(|m| m.is_finite() && *m > 0.0));
        let inside = [1.0, -0.5, 0.5 * max[0], max[1], 0.0, -7.0, 9.0, 1.0, 9.8];
        let mut th = inside;
        g.project(&mut th);
        assert_eq!((th, g.stability_projections()), (inside, 0));
        let mut th = [1.0, 0.1, -3.0, 2.0 * max[1], 1.0, 0.0, 0.0, 0.0, 9.8];
        g.project(&mut th);
        assert_eq!(&th[2..5], &[0.0, max[1], 1.0]);
        assert_eq!(g.stability_projections(), 1);
        // θ̂1 below a hundredth of θ̂1(0) = 2 is raised to it.
        let mut th = inside;
        th[0] = -0.5;
        g.project(&mut th);
        assert_eq!((th[0], th[1], g.stability_projections()), (0.02, -0.5, 2));
        let mut off = AdaptationGain::new([1.0; P], UpdateLaw::default());
        off.limit_stiffness(&Gains::default(), 1e-3, 2.0);
        let mut th = [-1.0, 0.1, -3.0, 1e9, 1.0, 0.0, 0.0, 0.0, 9.8];
        off.project(&mut th);
        assert_eq!(
            (th[0], th[2], th[3], off.stability_projections()),
            (-1.0, -3.0, 1e9, 0)
        );
    }
}
