//! The settings of an update law for Θ̂: the paper's fixed diagonal Γ (eq. 5, 22, 28) and the
//! options beyond it — projection onto a box, annealing, a staged start per parameter,
//! normalization, least squares with a bounded covariance, and a Gauss–Newton law (its
//! settings in [`super::gauss_newton`]). Their checks are in [`super::law_validation`], the
//! gain every estimator steps with in [`super::gain`].

use super::gauss_newton::GaussNewton;
use crate::model::quadcopter::{P, THETA_G, Theta};
use serde::{Deserialize, Serialize};

/// The box of `UpdateLaw::projection`: after each step θ̂_k is clipped to [lower_k, upper_k]
/// (JSON `projection: {lower, upper}`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ProjectionBox {
    /// Lower bounds of θ̂1…θ̂9.
    pub lower: Theta,
    /// Upper bounds of θ̂1…θ̂9.
    pub upper: Theta,
}

/// Gain annealing Γ(t) = Γ / (1 + max(t − start, 0)/time).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Anneal {
    /// Time the annealing begins (s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e6)))]
    pub start: f64,
    /// Time constant of the 1/(1 + τ/time) decay (s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 0.0)))]
    pub time: f64,
}

/// Modifications of an update law beyond the paper's fixed Γ (all off by default, which is
/// the paper's law): gain scheduling (annealing after a transient, a staged start per
/// parameter) and projection onto a box, a standard robust-adaptive modification.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct UpdateLaw {
    /// After each step Θ̂ is projected (clipped) onto [lower, upper]; with a box, the update
    /// is the projection of the gradient law onto it (for a step small against the box).
    pub projection: Option<ProjectionBox>,
    /// Stability projection: after each step θ̂3…θ̂5 (1/Ixx, 1/Iyy, 1/Izz) are clipped to
    /// [0, θ_max,j], θ_max,j the value at which the model's attitude loop on axis j has its
    /// stiffest pole at h·λ = 2 ([`MAX_DT_TIMES_LAMBDA`](crate::model::integrator::MAX_DT_TIMES_LAMBDA))
    /// for the run's step h and the controller's gains — the condition the scenario's
    /// validation puts on the drone itself, so no drone a scenario accepts lies outside it. A
    /// negative 1/I turns the model's PD loop into positive feedback, and beyond θ_max the
    /// model leaves the region where RK4 integrates it faithfully (at h·λ = 2.785 it is no
    /// longer stable and the case stops as diverged). The steps at which the projection acted
    /// are counted (`stability_projections` in the report).
    #[serde(default, skip_serializing_if = "is_false")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("default" = false)))]
    pub stability_projection: bool,
    /// Optional annealing of Γ.
    pub anneal: Option<Anneal>,
    /// θ̂_k is frozen (Γ_k = 0) while t < `freeze_until[k]` (s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(inner(range(min = 0.0))))]
    pub freeze_until: Theta,
    /// Case 1 only: the angle rows of e + ė and Φ_w enter the update through the high-pass
    /// s/(s + ω) with this ω (rad/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e3), extend("exclusiveMinimum" = 0.0)))]
    pub high_pass_angles: Option<f64>,
    /// Normalized gradient: the update is divided by 1 + μ‖M‖²_F (M the update regressor).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e9)))]
    pub normalize: Option<f64>,
    /// Least squares: the update gain is a covariance P (P(0) = diag Γ) instead of Γ.
    pub least_squares: Option<LeastSquares>,
    /// A Gauss–Newton (recursive prediction-error) law, scale-free, with no Γ (see
    /// [`GaussNewton`]); Cases 2/3 with the exact sensitivity only.
    pub gauss_newton: Option<GaussNewton>,
}

/// Least-squares gain with bounded covariance: between steps P⁻¹ grows by h·M Mᵀ (the exact
/// solution of Ṗ = −P M Mᵀ P for M constant over the step, by the Woodbury identity), then
/// P is multiplied by e^{λh} (forgetting) while trace P < `max_trace`, which bounds P.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LeastSquares {
    /// Forgetting rate λ ≥ 0 (1/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e3)))]
    pub forgetting: f64,
    /// Upper bound of trace P beyond which forgetting stops.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e12), extend("exclusiveMinimum" = 0.0)))]
    pub max_trace: f64,
}

impl UpdateLaw {
    /// The parameters the law holds at the prior: θ9 under a Gauss–Newton law with
    /// `prior_sd_g` = 0.
    pub fn held(&self) -> [bool; P] {
        let g = self
            .gauss_newton
            .is_some_and(|gn| gn.prior_sd_g == Some(0.0));
        core::array::from_fn(|k| g && k == THETA_G)
    }

    /// The 1-σ of a Gauss–Newton law's prior around `theta0` (absolute): `prior_sd`·max(s_k,
    /// [`GN_FLOOR`](super::gauss_newton::GN_FLOOR)), s_k the θ_k's scale
    /// ([`prior_scale`](crate::model::quadcopter::prior_scale): |θ̂_k(0)|, for the inertia
    /// ratios θ6…θ8 the magnitudes of their two terms), θ9 with `prior_sd_g` if given (0:
    /// held); P(0) is its square on the diagonal. `None` for another law.
    pub fn prior_sd(&self, theta0: &Theta) -> Option<Theta> {
        let gn = self.gauss_newton?;
        let scale = crate::model::quadcopter::prior_scale(theta0);
        Some(core::array::from_fn(|k| {
            let sd = match gn.prior_sd_g {
                Some(g) if k == THETA_G => g,
                _ => gn.prior_sd,
            };
            sd * scale[k].max(super::gauss_newton::GN_FLOOR)
        }))
    }

    /// True for the paper's law.
    pub fn is_plain(&self) -> bool {
        self.projection.is_none()
            && !self.stability_projection
            && self.anneal.is_none()
            && self.freeze_until == [0.0; P]
            && self.high_pass_angles.is_none()
            && self.normalize.is_none()
            && self.least_squares.is_none()
            && self.gauss_newton.is_none()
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

fn is_false(b: &bool) -> bool {
    !*b
}
