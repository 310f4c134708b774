//! The three CLOE estimators. Each owns an estimated model `w` driven by the same controller
//! structure as the drone, `v = K f(q^d − w) + η`, and an update law for Θ̂.
//!
//! - [`physics::Physics`]: Case 1, physics parameterization (eq. 2–5), full state measured.
//! - [`admittance::Admittance`]: Case 2, admittance parameterization with Λ1, Λ2 (eq. 13–22).
//! - [`nested::Nested`]: Case 3, nested admittance with one Λ (eq. 24–28).
//!
//! All three are stepped by the same joint RK4 step as the plant (see [`crate::integrator`]):
//! stage `k` of an estimator sees the plant's stage-`k` state plus the noise of the current
//! sample, which is held over the step (sample-and-hold of white noise at rate 1/dt).

pub mod admittance;
pub mod nested;
pub mod physics;

use crate::controller::Exogenous;
use crate::integrator::STAGE_TIME;
use crate::noise::MeasurementNoise;
use crate::quadcopter::{N, NNZ, P, Theta};
use serde::{Deserialize, Serialize};

/// Plant state `[q, q̇]`.
pub type PlantState = [f64; 2 * N];

/// What one estimator step sees: the plant's four RK4 stage states, the exogenous inputs at
/// the three distinct stage times, and the noise of the current sample.
#[derive(Clone, Copy, Debug)]
pub struct StepContext<'a> {
    /// Plant state at each RK4 stage.
    pub plant: &'a [PlantState; 4],
    /// Reference and η at t, t + h/2, t + h.
    pub exo: &'a [Exogenous; 3],
    /// Noise held over the step.
    pub noise: &'a MeasurementNoise,
}

impl StepContext<'_> {
    /// Measured q and q̇ at RK4 stage `k`.
    #[inline]
    pub fn measured(&self, k: usize) -> ([f64; N], [f64; N]) {
        let p = &self.plant[k];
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

/// Initial state of an estimated model: w(t0) and ẇ(t0) (the q(t0), q̇(t0) of (20) and (27)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ModelStart {
    /// w(t0).
    pub q0: [f64; N],
    /// ẇ(t0).
    pub qd0: [f64; N],
}

/// Why a case was stopped.
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// Time at which the state was found non-finite or exploding (s).
    pub time: f64,
    /// Human-readable reason naming the offending quantity.
    pub reason: String,
}

/// Largest |w| (m or rad) accepted before a case is declared diverged.
pub const OUTPUT_LIMIT: f64 = 1e4;
/// Largest |θ̂_k| accepted before a case is declared diverged.
pub const THETA_LIMIT: f64 = 1e8;

/// Checks an estimator's output and estimates; `Err` names the first offending quantity.
pub fn check_sane(w: &[f64; N], theta: &Theta, state: &[f64]) -> Result<(), String> {
    if let Some(i) = state.iter().position(|v| !v.is_finite()) {
        return Err(format!("state component {i} is not finite"));
    }
    for (k, v) in theta.iter().enumerate() {
        if v.abs() > THETA_LIMIT {
            return Err(format!(
                "estimate θ̂{} = {v:.3e} exceeds ±{THETA_LIMIT:.0e}",
                k + 1
            ));
        }
    }
    for (i, v) in w.iter().enumerate() {
        if !v.is_finite() || v.abs() > OUTPUT_LIMIT {
            return Err(format!(
                "model output w_{} = {v:.3e} exceeds ±{OUTPUT_LIMIT:.0e}",
                crate::quadcopter::COORD_NAMES[i]
            ));
        }
    }
    Ok(())
}

/// One of the three estimators.
// At most three instances, stepped in place: boxing the larger variants would only add an
// indirection to the hot loop.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Estimator {
    /// Case 1.
    Physics(physics::Physics),
    /// Case 2.
    Admittance(admittance::Admittance),
    /// Case 3.
    Nested(nested::Nested),
}

impl Estimator {
    /// Case number as in the paper (1, 2, 3).
    pub fn case(&self) -> u8 {
        match self {
            Self::Physics(_) => 1,
            Self::Admittance(_) => 2,
            Self::Nested(_) => 3,
        }
    }

    /// Advances the estimator by one joint RK4 step of size `h`.
    #[inline]
    pub fn step(&mut self, h: f64, ctx: &StepContext) {
        match self {
            Self::Physics(e) => e.step(h, ctx),
            Self::Admittance(e) => e.step(h, ctx),
            Self::Nested(e) => e.step(h, ctx),
        }
    }

    /// Model output w at the current time.
    #[inline]
    pub fn output(&self) -> [f64; N] {
        match self {
            Self::Physics(e) => e.output(),
            Self::Admittance(e) => e.output(),
            Self::Nested(e) => e.output(),
        }
    }

    /// Current Θ̂.
    #[inline]
    pub fn theta_hat(&self) -> Theta {
        match self {
            Self::Physics(e) => e.theta_hat(),
            Self::Admittance(e) => e.theta_hat(),
            Self::Nested(e) => e.theta_hat(),
        }
    }

    /// The update law's gain.
    pub fn gain(&self) -> &Gain {
        match self {
            Self::Physics(e) => &e.gain,
            Self::Admittance(e) => &e.gain,
            Self::Nested(e) => &e.gain,
        }
    }

    /// The update regressor M at the start of the last step (see [`UpdateRegressor`]).
    pub fn update_regressor(&self) -> &UpdateRegressor {
        match self {
            Self::Physics(e) => &e.regressor,
            Self::Admittance(e) => &e.regressor,
            Self::Nested(e) => &e.regressor,
        }
    }

    /// Whole continuous state (for finiteness checks and determinism tests).
    pub fn state(&self) -> &[f64] {
        match self {
            Self::Physics(e) => e.state(),
            Self::Admittance(e) => e.state(),
            Self::Nested(e) => e.state(),
        }
    }

    /// `Err` with a reason if the state is non-finite or exploding.
    pub fn check(&self) -> Result<(), String> {
        check_sane(&self.output(), &self.theta_hat(), self.state())
    }
}

/// Exponential decays e^{−λ_i τ} of the transient terms of (20) and (27) at the RK4 stage
/// times, advanced by exact multiplications with e^{−λ_i h/2} and re-evaluated with `exp`
/// every [`crate::excitation::RESYNC_STEPS`] steps: 0 instead of 4·K `exp` calls per step,
/// the same bits natively and in WebAssembly.
#[derive(Clone, Debug)]
pub struct Decay<const K: usize> {
    rates: [f64; K],
    half: [f64; K],
    now: [f64; K],
    h: f64,
    steps: u64,
}

impl<const K: usize> Decay<K> {
    /// Decays with rates `rates` (1/s) for step `h` (s), at τ = 0.
    pub fn new(rates: [f64; K], h: f64) -> Self {
        Self {
            rates,
            half: rates.map(|l| libm::exp(-0.5 * l * h)),
            now: [1.0; K],
            h,
            steps: 0,
        }
    }

    /// τ at the start of the current step (s).
    pub fn tau(&self) -> f64 {
        self.steps as f64 * self.h
    }

    /// e^{−λ τ} at the current step's start.
    pub fn now(&self) -> &[f64; K] {
        &self.now
    }

    /// e^{−λ (τ + STAGE_OFFSET[stage]·h)}.
    #[inline]
    pub fn stage(&self, stage: usize) -> [f64; K] {
        let mut e = self.now;
        let n = [0, 1, 1, 2][stage];
        for _ in 0..n {
            for i in 0..K {
                e[i] *= self.half[i];
            }
        }
        e
    }

    /// Moves to the next step. Decays below 1e-250 are set to 0: their terms are far below
    /// any measurable length, and subnormal arithmetic is slow on every target.
    pub fn advance(&mut self) {
        self.now = self.stage(3).map(|e| if e < 1e-250 { 0.0 } else { e });
        self.steps += 1;
        if self.steps.is_multiple_of(crate::excitation::RESYNC_STEPS) {
            let tau = self.tau();
            self.now = self
                .rates
                .map(|l| libm::exp(-l * tau))
                .map(|e| if e < 1e-250 { 0.0 } else { e });
        }
    }
}

/// Box constraints for parameter projection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower bounds of θ̂1…θ̂9.
    pub lower: Theta,
    /// Upper bounds of θ̂1…θ̂9.
    pub upper: Theta,
}

/// Gain annealing Γ(t) = Γ / (1 + max(t − start, 0)/time).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Anneal {
    /// Time the annealing begins (s).
    pub start: f64,
    /// Time constant of the 1/(1 + τ/time) decay (s).
    pub time: f64,
}

/// Modifications of an update law beyond the paper's fixed Γ (all off by default, which is
/// the paper's law): gain scheduling (annealing after a transient, a staged start per
/// parameter) and projection onto a box, a standard robust-adaptive modification.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UpdateLaw {
    /// After each step Θ̂ is projected (clipped) onto [lower, upper]; with a box, the update
    /// is the projection of the gradient law onto it (for a step small against the box).
    pub projection: Option<Bounds>,
    /// Optional annealing of Γ.
    pub anneal: Option<Anneal>,
    /// θ̂_k is frozen (Γ_k = 0) while t < freeze_until[k] (s).
    pub freeze_until: Theta,
    /// Case 1 only: the angle rows of e + ė and Φ_w enter the update through the high-pass
    /// s/(s + ω) with this ω (rad/s).
    pub high_pass_angles: Option<f64>,
    /// Normalized gradient: the update is divided by 1 + μ‖M‖²_F (M the update regressor).
    pub normalize: Option<f64>,
    /// Least squares: the update gain is a covariance P (P(0) = diag Γ) instead of Γ.
    pub least_squares: Option<LeastSquares>,
}

/// Least-squares gain with bounded covariance: between steps P⁻¹ grows by h·M Mᵀ (the exact
/// solution of Ṗ = −P M Mᵀ P for M constant over the step, by the Woodbury identity), then
/// P is multiplied by e^{λh} (forgetting) while trace P < `max_trace`, which bounds P.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeastSquares {
    /// Forgetting rate λ ≥ 0 (1/s).
    pub forgetting: f64,
    /// Upper bound of trace P beyond which forgetting stops.
    pub max_trace: f64,
}

/// The gain of an update law: Γ (diagonal) with its schedule, normalization, or a
/// least-squares covariance. Stepping does not allocate.
#[derive(Clone, Debug)]
pub struct Gain {
    gamma: Theta,
    law: UpdateLaw,
    /// `law.is_plain()`, cached for the hot path.
    plain: bool,
    /// Covariance P of the least-squares law.
    p: Option<[[f64; P]; P]>,
}

impl Gain {
    /// The gain for diagonal `gamma` and `law`.
    pub fn new(gamma: Theta, law: UpdateLaw) -> Self {
        let p = law.least_squares.map(|_| {
            let mut p = [[0.0; P]; P];
            for k in 0..P {
                p[k][k] = gamma[k];
            }
            p
        });
        Self {
            gamma,
            plain: law.is_plain(),
            law,
            p,
        }
    }

    /// The law's options.
    pub fn law(&self) -> &UpdateLaw {
        &self.law
    }

    /// Θ̂̇ = gain · `grad`, where `grad` = Mᵀ(error) of the update law and `m` its regressor.
    #[inline]
    pub fn apply(&self, grad: &Theta, m: &UpdateRegressor, t: f64) -> Theta {
        if self.plain {
            return core::array::from_fn(|k| self.gamma[k] * grad[k]);
        }
        let g = self.law.gain(&self.gamma, t);
        let scale = match self.law.normalize {
            Some(mu) => 1.0 / (1.0 + mu * m.iter().map(|v| v * v).sum::<f64>()),
            None => 1.0,
        };
        match &self.p {
            Some(p) => core::array::from_fn(|k| {
                if t < self.law.freeze_until[k] {
                    0.0
                } else {
                    scale * (0..P).map(|j| p[k][j] * grad[j]).sum::<f64>()
                }
            }),
            None => core::array::from_fn(|k| scale * g[k] * grad[k]),
        }
    }

    /// The least-squares covariance P, if the law has one.
    pub fn covariance(&self) -> Option<&[[f64; P]; P]> {
        self.p.as_ref()
    }

    /// Effective diagonal gain at `t` (diag P for least squares).
    pub fn diagonal(&self, t: f64) -> Theta {
        match &self.p {
            Some(p) => core::array::from_fn(|k| p[k][k]),
            None => self.law.gain(&self.gamma, t),
        }
    }

    /// After a step of `h` seconds with regressor `m`: updates the covariance, if any.
    pub fn after_step(&mut self, m: &UpdateRegressor, h: f64) {
        let (Some(p), Some(ls)) = (self.p.as_mut(), self.law.least_squares) else {
            return;
        };
        use nalgebra::SMatrix;
        let pm = SMatrix::<f64, P, P>::from_fn(|i, j| p[i][j]);
        let mut mm = SMatrix::<f64, P, N>::zeros();
        for k in 0..NNZ {
            mm[(crate::quadcopter::COL[k], crate::quadcopter::ROW[k])] = m[k];
        }
        let pmm = pm * mm;
        let x = SMatrix::<f64, N, N>::identity() / h + mm.transpose() * pmm;
        let Some(xi) = x.try_inverse() else { return };
        let mut next = pm - pmm * xi * pmm.transpose();
        next = (next + next.transpose()) * 0.5;
        if next.trace() < ls.max_trace {
            next *= libm::exp(ls.forgetting * h);
        }
        for i in 0..P {
            for j in 0..P {
                p[i][j] = next[(i, j)];
            }
        }
    }

    /// Projects `theta` onto the law's box, if any.
    #[inline]
    pub fn project(&self, theta: &mut [f64]) {
        self.law.project(theta);
    }

    /// End of an estimator step: projects the new Θ̂ and updates the covariance with the
    /// step's regressor `m0`.
    #[inline]
    pub fn finish(&mut self, theta: &mut [f64], m0: &UpdateRegressor, h: f64) {
        self.project(theta);
        self.after_step(m0, h);
    }
}

impl UpdateLaw {
    /// True for the paper's law.
    pub fn is_plain(&self) -> bool {
        self.projection.is_none()
            && self.anneal.is_none()
            && self.freeze_until == [0.0; P]
            && self.high_pass_angles.is_none()
            && self.normalize.is_none()
            && self.least_squares.is_none()
    }

    /// Effective diagonal gain at time `t` (s).
    #[inline]
    pub fn gain(&self, gamma: &Theta, t: f64) -> Theta {
        let scale = match self.anneal {
            Some(a) if t > a.start => 1.0 / (1.0 + (t - a.start) / a.time),
            _ => 1.0,
        };
        core::array::from_fn(|k| {
            if t < self.freeze_until[k] {
                0.0
            } else {
                gamma[k] * scale
            }
        })
    }

    /// Projects `theta` onto the box, if any.
    #[inline]
    pub fn project(&self, theta: &mut [f64]) {
        if let Some(b) = &self.projection {
            for k in 0..P {
                theta[k] = theta[k].clamp(b.lower[k], b.upper[k]);
            }
        }
    }
}

/// One RK4 step of an estimator's state `y`: `rhs(stage, y_stage, dy)` writes the
/// derivative and returns the stage's update regressor. Returns the new state and the
/// stage-0 regressor (at the step's start); the caller then calls [`Gain::finish`].
#[inline]
pub(crate) fn integrate<const D: usize>(
    y: &[f64; D],
    h: f64,
    mut rhs: impl FnMut(usize, &[f64; D], &mut [f64; D]) -> UpdateRegressor,
) -> ([f64; D], UpdateRegressor) {
    let mut next = *y;
    let mut m0 = [0.0; NNZ];
    crate::integrator::rk4_step(&mut next, h, |k, yk, dy| {
        let m = rhs(k, yk, dy);
        if k == 0 {
            m0 = m;
        }
    });
    (next, m0)
}

/// The sparse 6×9 matrix M whose transpose the update law multiplies the error with
/// (Φ_w in (5), A·H in (22), h3 in (28)), by the 13 nonzeros of Φᵀ.
pub type UpdateRegressor = [f64; NNZ];
