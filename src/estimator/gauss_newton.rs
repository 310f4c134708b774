//! The settings of a Gauss–Newton update law: the law itself ([`GaussNewton`]: prior, forgetting,
//! stabilized forgetting and the prior's pull, tempering and its ramp, a held g), its residual
//! gate ([`ResidualGate`]) and the sensitivity it integrates ([`Sensitivity`]).

use serde::{Deserialize, Serialize};

/// A Gauss–Newton law (recursive prediction error, Ljung & Söderström): Θ̂̇ = P Σ_i ψ_iᵀ e_i/σ_i²
/// over the measured coordinates, P⁻¹ growing by h·Σ_i ψ_iᵀψ_i/σ_i² per step, with ψ the
/// sensitivity of the predicted measurement to Θ̂ and σ the sensor noise. Case 1 measures q
/// and q̇ and may use either sensitivity (see [`Sensitivity`]); Cases 2/3 measure q and use the
/// exact one, that of the closed loop their filters solve (see [`super::filter`]).
/// P(0) = diag((prior_sd·s_k)²), s_k = |θ̂_k(0)| or, for the inertia ratios θ6…θ8, the sum of
/// their two terms' magnitudes ([`crate::model::quadcopter::prior_scale`]): the prior's uncertainty, not a tuned Γ. Forgetting
/// e^{λh} while trace P < `max_trace_factor`·trace P(0) bounds P from above; stabilized
/// forgetting instead lets P⁻¹ decay toward P(0)⁻¹.
///
/// **Order within a step**: the covariance takes the step's information (from ψ at the
/// step's start) before Θ̂ is updated over the step, so the update uses P(t + h) — the gain
/// of a discrete recursive least squares, P_{k+1}ψ/σ² = P_kψ(σ² + ψᵀP_kψ)⁻¹, which never
/// exceeds what the information allows. With P(t) instead, a step's gain P·ψᵀψ·h/σ² can be
/// ≫ 1 while P is still the prior's, and the law diverged on noise-free runs.
///
/// **What P is.** The weights treat the sensor noise as a continuous-time white noise of
/// intensity σ² (per second). The sensors are sampled every dt with variance σ², which
/// carries 1/dt times more information per second; so P overstates the covariance of Θ̂ by
/// 1/dt once the data dominate it (×1000 at dt = 1 ms: P's σ is √1000 ≈ 32× the
/// Cramér–Rao bound), and against the data the prior weighs as if its σ were
/// prior_sd·√dt (≈ 1.6 % for prior_sd 0.5 at 1 ms). Measured: weighting by the sampled
/// noise (1/(σ√dt)) from the start makes every case diverge within 2 s on the `robust`
/// preset (with the same prior); a prior that loose lets the first, noise-dominated steps
/// throw Θ̂ far enough that the model's loop goes unstable. `tempering` reaches that
/// weighting gradually, and then P is the covariance the sampled noise implies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct GaussNewton {
    /// 1-σ uncertainty of the prior Θ̂(0), relative (e.g. 0.5 for a factor of about 1.6).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub prior_sd: f64,
    /// 1-σ uncertainty of the prior's g (θ̂9(0)), relative, ≥ 0; absent: `prior_sd`. 0: g is
    /// known and θ̂9 held at the prior's (P's row and column 9 are 0, and P is the covariance
    /// of θ1…θ8 given g). Gravity is known: anywhere on the Earth's surface it is within
    /// 0.3 % of 9.81 m/s². A small σ > 0 does not hold θ̂9: without stabilized forgetting the
    /// law has no pull toward the prior (that pull acts at forgetting's rate λ only), and a
    /// large output error moves θ̂9 by many σ through its correlations in P (measured without
    /// the pull: θ̂9 1.4 % off with σ = 0.01 %).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 100.0)))]
    pub prior_sd_g: Option<f64>,
    /// Forgetting rate λ ≥ 0 (1/s).
    #[serde(default)]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e3)))]
    pub forgetting: f64,
    /// Forgetting stops while trace P ≥ this factor × trace P(0).
    #[serde(default = "one")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 0.0)))]
    pub max_trace_factor: f64,
    /// Stabilized forgetting at rate λ ≥ 0 (1/s; 0: off; replaces `forgetting`): the
    /// information P⁻¹ decays toward the prior's, Ṗ⁻¹ = −λ(P⁻¹ − P(0)⁻¹) + Σ_i ψ_iᵀψ_i/σ_i²,
    /// so the law remembers about the last 1/λ seconds and P never exceeds P(0) — unlike
    /// `forgetting`, which inflates the whole P, the directions the run does not excite stay
    /// at the prior. For a drone whose parameters change (a payload dropped); it costs
    /// variance on a drone that does not change.
    ///
    /// This P⁻¹ is the Hessian of J_t(Θ) = ∫₀ᵗ e^{−λ(t−s)} Σ_i c²(s)(e_i(s)/σ_i)² ds +
    /// (Θ − Θ̂(0))ᵀ P(0)⁻¹ (Θ − Θ̂(0)) (the data forgotten, the prior not), and the
    /// recursive minimizer of that cost is (linearized, differentiating P⁻¹Θ* = b)
    /// Θ̂̇ = P [Σ_i c² ψ_iᵀ e_i/σ_i² − λ P(0)⁻¹ (Θ̂ − Θ̂(0))]: the update carries a pull back
    /// toward the prior, of rate λ where the data have left P at P(0) and negligible where they
    /// dominate it. Without the pull, in directions a run barely excites Θ̂ random-walks under
    /// the data weight with nothing to bring it back (measured without it: θ̂3 from 215 to 600
    /// within 10 s on a small-inertia drone whose θ3 has no bound, until the model's attitude
    /// loop left RK4's stability region).
    #[serde(default)]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e3)))]
    pub stabilized_forgetting: f64,
    /// A residual gate (absent: off): coordinate i's data weight is divided by
    /// max(1, r_i/κ), r_i the windowed mean of (e_i/σ_i)² (see [`ResidualGate`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual_gate: Option<ResidualGate>,
    /// Covariance resetting (absent: off): on a persistent output error, the drone is taken to
    /// have changed and P is reset to P(0) (see [`CovarianceReset`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance_reset: Option<CovarianceReset>,
    /// Tempering T ≥ 0 (s; 0: off): the data's weight grows from the continuous-noise
    /// weighting 1/σ² at t = 0 to the sampled sensors' 1/(σ² dt) at t ≥ T, linearly in t:
    /// every weight is multiplied by c(t)² = 1 + (1/dt − 1)·min(t/T, 1). Early, when the
    /// sensitivity is small and the linearization far from the truth, the prior holds Θ̂;
    /// from T on P is the covariance the sampled noise implies and the prior weighs what
    /// `prior_sd` says (see "What P is" above).
    #[serde(default)]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e6)))]
    pub tempering: f64,
    /// Shape p ≥ 1 of the tempering ramp (default 1: linear): c(t)² = 1 + (1/dt − 1)·min(t/T, 1)^p,
    /// so p = 2 stays near the continuous-noise weighting for the first seconds (c² = 1.20 at
    /// t = 0.85 s for T = 60 s and dt = 1 ms, against 15.2 for p = 1) and reaches the sampled
    /// noise's at T all the same.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 1.0, max = 10.0), extend("default" = 1.0)))]
    pub tempering_power: f64,
    /// A prediction-error prefilter (absent: off): the output errors and the sensitivity of
    /// every measured coordinate but z enter the gradient and the information through the
    /// high-pass L(s) = s/(s + ω), ω in rad/s, instead of as they are. What
    /// the model class cannot represent and that varies slowly — a constant sensor bias, the
    /// offsets an unmodelled drag leaves — lies below ω and stays out of the estimate, the
    /// information above ω is kept. z passes unfiltered: its low frequencies carry the hover's
    /// static balance θ1·F = θ9, and filtering them costs θ1 and θ9 several times their bound
    /// (measured on the `robust` family: θ9's mean |θ̃|/σ 1.2 → 6–13). The residual gate and
    /// the covariance reset watch the raw errors: what the prefilter removes is also what the
    /// model misses, and the gate must see it (measured with the gate on the prefiltered
    /// errors: Cases 2/3 diverged in 19 and 18 of 20 runs of a reality family). Only with the
    /// exact sensitivity; the batch refine fits the raw errors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub prefilter: Option<f64>,
    /// A constant horizontal disturbance estimated beside Θ̂ (absent: none): the prior σ
    /// (m/s², each of x and y, mean 0) of an acceleration d the model adds to ẍ and ÿ — what a
    /// mean wind does to a drone with linear drag (θ2·w) — fitted with Θ̂ in one joint
    /// Gauss–Newton step ([`super::nuisance`]); Θ̂'s stated σ then include d̂'s uncertainty.
    /// Cases 1–3, with the exact sensitivity only (Cases 2/3: the filters' closed-form
    /// response to the constant column, [`super::filter::FilterMath::constant_response`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub disturbance: Option<f64>,
    /// A first-order lag of the motors estimated beside Θ̂ (absent: none): the model's
    /// motors deliver ū with τ̂ ū̇ = v − ū, what `plant.motor_lag` does to the drone, and τ̂
    /// is fitted with Θ̂ (and d̂) in the same joint Gauss–Newton step
    /// ([`super::nuisance_model`]); Θ̂'s stated σ then include τ̂'s uncertainty. Cases 1–3,
    /// with the exact sensitivity only (Cases 2/3: their filters driven by the Φ of ū).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_lag: Option<MotorLagPrior>,
    /// A latency of the sensors estimated beside Θ̂ (absent: none): the model's predicted
    /// measurement is its own output δ̂ earlier, ŷ(t) = [w, ẇ](t − δ̂) ([`super::output_delay`]),
    /// what `noise.delay` does to the data, and δ̂ is fitted with Θ̂ (and d̂, τ̂) in the same
    /// joint Gauss–Newton step; Θ̂'s stated σ then include δ̂'s uncertainty. Case 1, with the
    /// exact sensitivity only. Without it one step of latency takes every estimator's θ3 40 %
    /// off on the `robust` flight, unflagged (the book's Deviations chapter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency: Option<LatencyPrior>,
    /// A disturbance observer of bandwidth ω (rad/s; absent: none): the model's ẍ and ÿ are
    /// corrected by its own output error, c = ζ + a2 ė with ζ̇ = a0 e + a1 ė, the gains placing
    /// the linearized position error's poles at −ω ([`super::observer`]), so that the model
    /// follows a force that varies (gusts) instead of free-running away from the drone; the
    /// exact sensitivity includes the correction. It costs efficiency in still air (the x and
    /// y sensors' noise enters the model), and its output error is not white even where Θ̂ is
    /// right, so the diagnostics flag the case as not assessed: an option for gusty air.
    /// Case 1, with the exact sensitivity only; not with `disturbance` (the observer's
    /// integrator holds a constant force) nor `latency`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub observer: Option<f64>,
    /// Which sensitivity ψ: of the error dynamics (3) (cheap, approximate) or the exact one
    /// of the model's closed loop (exact derivatives by dual numbers; a step of Case 1 with it
    /// costs ≈ 3.6× the instructions of one with the paper's law).
    #[serde(default)]
    pub sensitivity: Sensitivity,
}

impl GaussNewton {
    /// The law with prior uncertainty `prior_sd` and `sensitivity`, every option (forgetting,
    /// stabilized forgetting, tempering) off — what a scenario gets from
    /// `{"gauss_newton": {"prior_sd": …, "sensitivity": …}}`.
    pub fn new(prior_sd: f64, sensitivity: Sensitivity) -> Self {
        Self {
            prior_sd,
            prior_sd_g: None,
            forgetting: 0.0,
            max_trace_factor: one(),
            stabilized_forgetting: 0.0,
            residual_gate: None,
            covariance_reset: None,
            tempering: 0.0,
            tempering_power: 1.0,
            prefilter: None,
            disturbance: None,
            motor_lag: None,
            latency: None,
            observer: None,
            sensitivity,
        }
    }
}

/// The residual gate of a Gauss–Newton law: r_i, the exponentially windowed mean of
/// (e_i/σ_i)² over `window` seconds (r_i(0) = 1, the noise's own level; e_i the case's
/// output error of measured coordinate i, q − w, and q̇ − ẇ where q̇ is measured), divides
/// that coordinate's data weight — in the gradient and in the information alike — by
/// max(1, r_i/κ). While the model explains a coordinate to within the noise (r_i ≈ 1) its
/// weight is untouched; while it is κ× or more off (r_i > κ), its error is treated as
/// noise of variance r_i σ_i²/κ, the level it actually has. Gauss–Newton is the
/// small-residual approximation of Newton's method (it drops Σ e·∂²w/∂Θ²): a coordinate the
/// model misses by tens of σ — z while 1/m and A/m are still being learnt — otherwise drives
/// every parameter through its (then poor) linearization. Measured on tuning family seed 2
/// (Cases 2/3 tempered over 60 s, quadratic ramp): a drone whose z error stayed 35–107 σ for
/// 10 s, where θ̂3 went from 55 to 366 (truth 30) and the model diverged, ends 0.7 % off with
/// the gate.
///
/// **Not for a drone that changes**: after a payload drop the model misses z by many σ for
/// as long as Θ̂ is wrong, and the gate treats that error as noise, so Θ̂ never learns the
/// change (measured on the `payload` flight with the `robust` laws: θ1 stays 30 % off in
/// every case). The `payload` preset has no gate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ResidualGate {
    /// κ ≥ 1: the mean squared normalized error a coordinate may reach before its weight is
    /// reduced.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 1.0, max = 1e6)))]
    pub ratio: f64,
    /// Window of the exponential mean (s, > 0).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("exclusiveMinimum" = 0.0)))]
    pub window: f64,
}

/// Covariance resetting of a Gauss–Newton law, for a drone that changes (a payload dropped):
/// r_i, the exponentially windowed mean of (e_i/σ_i)² over `window` seconds (r_i = 1 at the
/// start and after a reset: the noise's own level), is watched on every measured coordinate;
/// when one exceeds κ = `ratio` at a time t ≥ `hold` and at least `hold` seconds after the
/// previous reset, the model is taken to have changed: the airframe's block of P (θ1…θ8:
/// mass, drag, inertias) is reset to P(0), keeping Θ̂, and g (θ9), which is the place's and
/// not the drone's, is held from then on at its estimate. Measured on the `payload` flight
/// (tuning seeds 101, 102): with g's prior σ back too, the hover's θ1·F − θ9 ambiguity let
/// θ̂9 swing from 9.9 to 0.7 m/s² within 2 s and the model diverged; with g's variance kept
/// but free, θ̂1 and θ̂9 drifted together along that direction and θ̂1 ended 7 % off.
/// Without it a law whose P has collapsed (no forgetting) has a gain too small to learn the
/// change, and with stabilized forgetting it learns it at the forgetting's rate.
///
/// A persistent error, not a transient one: noise alone keeps r_i within a few percent of 1
/// for a window of hundreds of samples, a single outlier of z σ moves it by z²·h/window; a
/// model that misses a coordinate by √κ σ for about a window crosses κ. The first `hold`
/// seconds (the model's initial transient, P still near the prior) and the `hold` seconds
/// after a reset (the law re-identifying the drone) are not watched. Counted per case
/// (`covariance_resets` in the report).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct CovarianceReset {
    /// κ > 1: the mean squared normalized error beyond which the drone has changed.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 1.0)))]
    pub ratio: f64,
    /// Window of the exponential mean (s, > 0).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("exclusiveMinimum" = 0.0)))]
    pub window: f64,
    /// Time (s, ≥ 0) unwatched at the start and after each reset.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e6)))]
    pub hold: f64,
}

/// The prior of a motor lag a Gauss–Newton law estimates ([`GaussNewton::motor_lag`]): the
/// time constant τ of a first-order lag from the commanded to the delivered thrust and
/// torques, mean `prior` and σ `sd` (s). A prior, not the drone's value: a motor's datasheet
/// or a family's range (the `reality` family draws τ in [0, 30] ms).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct MotorLagPrior {
    /// The prior's mean τ̄ (s, in [0, 1]).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1.0)))]
    pub prior: f64,
    /// The prior's σ (s, in (0, 1]).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1.0), extend("exclusiveMinimum" = 0.0)))]
    pub sd: f64,
}

/// The prior of a sensor latency a Gauss–Newton law estimates ([`GaussNewton::latency`]): the
/// delay δ between the drone's state and its measurement, mean `prior` and σ `sd` (s). A prior,
/// not the drone's value: a telemetry link's specification or a family's range.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LatencyPrior {
    /// The prior's mean δ̄ (s, in [0, 0.1]).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 0.1)))]
    pub prior: f64,
    /// The prior's σ (s, in (0, 0.1]).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 0.1), extend("exclusiveMinimum" = 0.0)))]
    pub sd: f64,
}

/// The sensitivity a Gauss–Newton law integrates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Sensitivity {
    /// ψ̈ + K2 ψ̇ + K1 ψ = Φ_wᵀ, the paper's error dynamics (3) linearized with the current Θ̂.
    #[default]
    ErrorDynamics,
    /// Ṡ = (∂f/∂z) S + ∂f/∂Θ̂ of the model's closed loop, exact.
    Exact,
}

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// Smallest |θ̂_k(0)| a Gauss–Newton prior scales with (a prior of 0 still gets an
/// uncertainty).
pub const GN_FLOOR: f64 = 0.1;
