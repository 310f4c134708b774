//! What one estimator step receives: the drone's state at the four RK4 stages, the exogenous
//! inputs at the stage times, the held noise sample, and, for the theory monitors only, the
//! truth. These types sit below the estimators so that the drone can hand them over without
//! knowing any estimator.

use crate::inputs::noise::MeasurementNoise;
use crate::model::controller::Exogenous;
use crate::model::integrator::STAGE_TIME;
use crate::model::quadcopter::{N, Theta};

/// Plant state `[q, q̇]`.
pub type PlantState = [f64; 2 * N];

/// What the theory monitors of a case may know of the truth at the start of a step. **No
/// update law may read it**: it exists so that a case can record its theory series (e.g.
/// Theorem 1's ε_w, which needs the true q̈ and Θ) beside its estimate.
#[derive(Clone, Copy, Debug, Default)]
pub struct Truth {
    /// The drone's Θ.
    pub theta: Theta,
    /// The drone's q̈ at the step's start.
    pub qdd0: [f64; N],
}

/// What one estimator step sees: the plant's four RK4 stage states, the exogenous inputs at
/// the three distinct stage times, and the noise of the current sample; plus, for the
/// monitors only, the truth.
#[derive(Clone, Copy, Debug)]
pub struct StepContext<'a> {
    /// Plant state at each RK4 stage (stage 0: the state at the step's start).
    pub plant: &'a [PlantState; 4],
    /// The stage states the sensors report: `plant`, or with `noise.delay` those of D steps
    /// before ([`crate::inputs::latency`]).
    pub sensed: &'a [PlantState; 4],
    /// Reference and η at t, t + h/2, t + h.
    pub exo: &'a [Exogenous; 3],
    /// Noise held over the step.
    pub noise: &'a MeasurementNoise,
    /// For the theory monitors only (see [`Truth`]).
    pub truth: &'a Truth,
}

impl StepContext<'_> {
    /// Measured q and q̇ at RK4 stage `k`: the sensed state plus the held noise.
    #[inline]
    pub fn measured(&self, k: usize) -> ([f64; N], [f64; N]) {
        let p = &self.sensed[k];
        let mut q = [0.0; N];
        let mut qd = [0.0; N];
        for i in 0..N {
            q[i] = p[i] + self.noise.q[i];
            qd[i] = p[N + i] + self.noise.qd[i];
        }
        (q, qd)
    }

    /// Exogenous inputs at RK4 stage `k`.
    #[inline]
    pub fn exo(&self, k: usize) -> &Exogenous {
        &self.exo[STAGE_TIME[k]]
    }
}

/// The true state at a history sample, for the theory series (never for an update law).
#[derive(Clone, Copy, Debug)]
pub struct TruthSample {
    /// Time (s).
    pub t: f64,
    /// True q.
    pub q: [f64; N],
    /// True q̇.
    pub qd: [f64; N],
    /// True Θ.
    pub theta: Theta,
}
