//! The augmented-state extended Kalman filter shared by the two Kalman comparator cases
//! ([`super::kalman_full`]: measures q and q̇, like Case 1; [`super::kalman_position`]:
//! measures q only, like Cases 2 and 3). Not in the paper: it is what a user would pick
//! instead of CLOE, run on the same drone, noise draw and information.
//!
//! **State** x = [q (6), q̇ (6), Θ (9)] (21), with `disturbance` also [d_x, d_y] (23, a
//! constant acceleration added to q̈_x, q̈_y), with `motor_lag` [q, q̇, ū (4), Θ, τ] (26, the
//! motors' delivered thrust and torques after q̇, τ ū̇ = v − ū; 28 with both; the layouts of
//! [`ClosedLoopModel`]). **Model**: d/dt [q, q̇, Θ] = [q̇, q̈(q, q̇, Θ), 0],
//! with q̈ the closed loop of the same controller structure the CLOE models use,
//! `v = K f(q^d − q̂) + η`, evaluated on the filter's own estimate (never the drone's u), with
//! the known reference and excitation η: eq. (1)–(2) with Θ̂ as a state.
//!
//! **Why extended, not unscented**: the closed loop is smooth and its Jacobian is exact by
//! forward-mode differentiation ([`crate::model::ad::closed_loop_jacobian`]); over one step of 1 ms
//! the linearization error of the mean is far below the noise, and an unscented filter
//! would fly 2·21 + 1 = 43 sigma points through the closed loop per step (about 10× the cost
//! of the four Jacobians here) for no accuracy it could show at this step size.
//!
//! **Discretization consistent with the RK4 step**: the mean is propagated by the same
//! classical RK4 as everything else (stage k sees the exogenous inputs of RK4 stage k), and
//! the transition matrix F = ∂x_{k+1}/∂x_k is the exact Jacobian of that RK4 map (the
//! variational equation Ṡ = A(x) S integrated by the same RK4 stages with A evaluated at the
//! stage states). Process noise: white q̈ noise of spectral density σ_a² per coordinate
//! (discretized exactly for a double integrator: h³/3, h²/2, h) and a random walk on Θ
//! (σ_θ,k² h).
//!
//! **Measurement update**: at each step's start, the sample z_k (the measured q, and q̇ for
//! the full variant, exactly what the CLOE cases see at stage 0), R = diag(σ²) from the
//! sensors' specification ([`Build::noise_std`], floored at [`SIGMA_FLOOR`]). The channels
//! are independent, so the update is done channel by channel (exactly the batch update for a
//! diagonal R), each the standard update P − K pᵀ ([`update_scalar_upper`]), evaluated on
//! the upper triangle; the prediction reads that triangle and writes both, so P stays exactly
//! symmetric. The first sample, from which the model start x(0) is taken, is not used twice.
//!
//! Everything works in place on the estimator's storage (x and P side by side), with
//! fixed-size arrays; no allocation per step.

use super::contract::{
    Build, CaseConfig, CaseInfo, Estimator, MAX_THEORY, ModelStart, SIGMA_FLOOR, case_basics,
};
use super::gain::AdaptationGain;
use super::gauss_newton::MotorLagPrior;
pub use super::kalman_step::{
    AccelModel, ClosedLoopModel, Cov, NM, NML, NX, NXD, NXDL, NXL, Sens, filter_step, mirror_upper,
    predict_covariance, process_noise, propagate, update_scalar_upper,
};
use crate::error::{ConfigError, check_all, check_range};
use crate::inputs::step::{StepContext, TruthSample};
use crate::model::controller::Gains;
use crate::model::quadcopter::UpdateRegressor;
use crate::model::quadcopter::{N, P, THETA_G, Theta};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::marker::PhantomData;

/// Which Kalman comparator: its description (number, key, what it measures).
pub trait Variant: Clone + Copy + Debug + Default + PartialEq + Send + Sync + 'static {
    /// The case's description; `measures_velocity` chooses the measured channels (q, q̇ or q).
    const INFO: &'static CaseInfo;
}

/// Settings of a Kalman comparator case (defaults documented per field; none is derived
/// from the true drone).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields, bound = "")]
#[cfg_attr(
    not(target_arch = "wasm32"),
    schemars(bound = "", rename = "KalmanCase")
)]
pub struct KalmanCase<V: Variant> {
    /// Run this case (default off: the paper presets stay as they are).
    pub enabled: bool,
    /// 1-σ of Θ(0) relative to the prior's scale of θ_k, |Θ̂_k(0)| or for θ6…θ8 the sum of
    /// their terms' magnitudes (default 0.5: 50 %).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e3), extend("exclusiveMinimum" = 0.0)))]
    pub prior_sd_relative: f64,
    /// Smallest 1-σ of Θ(0), absolute, for a parameter whose prior is (near) 0, e.g. θ8 of a
    /// drone with Ixx = Iyy (default 0.1).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 0.0)))]
    pub prior_sd_absolute: f64,
    /// 1-σ of g (θ9(0)) relative to the prior's, ≥ 0, replacing the two above for θ9
    /// (default absent: as every θ_k). 0: g is known, held at the prior's (as the
    /// Gauss–Newton law's `prior_sd_g`).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e3)))]
    pub prior_sd_g: Option<f64>,
    /// 1-σ of q̇(0) when q̇ is not measured (default 1 m/s and 1 rad/s: the model starts at
    /// ẇ = 0).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e3), extend("exclusiveMinimum" = 0.0)))]
    pub initial_velocity_sd: f64,
    /// Spectral density σ_a of the white process noise on q̈: x, y, z (m/s²/√Hz) and φ, θ, ψ
    /// (rad/s²/√Hz) (default 0.001: the drone is in the model class; this covers rounding
    /// and linearization only).
    #[cfg_attr(
        not(target_arch = "wasm32"),
        schemars(inner(range(min = 0.0, max = 1e3)))
    )]
    pub accel_noise: [f64; N],
    /// Random walk on Θ: σ_θ,k = `parameter_walk`·(1-σ of θ_k(0)) per √s (default 0:
    /// constant parameters, as the drone's are).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 10.0)))]
    pub parameter_walk: f64,
    /// A constant horizontal disturbance as two more states (absent: none): the prior σ
    /// (m/s², each of x and y, mean 0) of an acceleration d the filter's model adds to ẍ and
    /// ÿ — what a mean wind does to a drone with linear drag (θ2·w) — estimated with the rest
    /// of x = [q, q̇, Θ, d_x, d_y], constant (no process noise), as the Gauss–Newton law's
    /// `disturbance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub disturbance: Option<f64>,
    /// The disturbance as a random walk (absent: constant): σ_w, m/s² per √s, the white noise
    /// of ḋ, so that the filter follows a disturbance that varies — the drag of gusts, θ2
    /// times the gust's speed: a gust of σ_g over a correlation time T is about
    /// θ2·σ_g·√(2/T) — as its process noise on d. Needs `disturbance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub disturbance_walk: Option<f64>,
    /// A first-order lag of the motors as five more states (absent: none): the filter's
    /// model's motors deliver ū (four states: thrust and torques) with τ ū̇ = v − ū, v its
    /// controller's command, Φ formed of ū — what `plant.motor_lag` does to the drone — and
    /// τ a constant state with this prior (mean, σ in s), as the Gauss–Newton law's
    /// `motor_lag`. x = [q, q̇, ū, Θ, (d_x, d_y,) τ]; ū(0) is the command at the start, its
    /// covariance the command's linearization.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_lag: Option<MotorLagPrior>,
    #[serde(skip)]
    variant: PhantomData<V>,
}

impl<V: Variant> Default for KalmanCase<V> {
    fn default() -> Self {
        Self {
            enabled: false,
            prior_sd_relative: 0.5,
            prior_sd_absolute: 0.1,
            prior_sd_g: None,
            initial_velocity_sd: 1.0,
            accel_noise: [1e-3; N],
            parameter_walk: 0.0,
            disturbance: None,
            disturbance_walk: None,
            motor_lag: None,
            variant: PhantomData,
        }
    }
}

impl<V: Variant> KalmanCase<V> {
    /// 1-σ of each θ_k(0) around the prior `theta0`: `prior_sd_relative` times θ_k's scale
    /// ([`prior_scale`](crate::model::quadcopter::prior_scale), as the Gauss–Newton law's
    /// prior), at least `prior_sd_absolute`; θ9 with `prior_sd_g` if given.
    pub fn prior_sd(&self, theta0: &Theta) -> Theta {
        let scale = crate::model::quadcopter::prior_scale(theta0);
        core::array::from_fn(|k| match self.prior_sd_g {
            Some(g) if k == THETA_G => g * theta0[k].abs(),
            _ => (self.prior_sd_relative * scale[k]).max(self.prior_sd_absolute),
        })
    }
}

impl<V: Variant> CaseConfig for KalmanCase<V> {
    case_basics!(V::INFO);
    fn validate(&self, path: &str, _horizon: f64) -> Result<(), ConfigError> {
        check_range(
            &format!("{path}.prior_sd_relative"),
            self.prior_sd_relative,
            0.0,
            1e3,
            true,
        )?;
        check_range(
            &format!("{path}.prior_sd_absolute"),
            self.prior_sd_absolute,
            0.0,
            1e6,
            true,
        )?;
        if let Some(g) = self.prior_sd_g {
            check_range(&format!("{path}.prior_sd_g"), g, 0.0, 1e3, false)?;
        }
        check_range(
            &format!("{path}.initial_velocity_sd"),
            self.initial_velocity_sd,
            0.0,
            1e3,
            true,
        )?;
        check_all(
            &format!("{path}.accel_noise"),
            &self.accel_noise,
            0.0,
            1e3,
            false,
        )?;
        if let Some(d) = self.disturbance {
            check_range(&format!("{path}.disturbance"), d, 0.0, 100.0, true)?;
        }
        if let Some(w) = self.disturbance_walk {
            let at = format!("{path}.disturbance_walk");
            check_range(&at, w, 0.0, 100.0, true)?;
            if self.disturbance.is_none() {
                return Err(ConfigError::relation(
                    at,
                    "the disturbance's walk needs the disturbance (set disturbance)",
                ));
            }
        }
        if let Some(lag) = &self.motor_lag {
            check_range(
                &format!("{path}.motor_lag.prior"),
                lag.prior,
                0.0,
                1.0,
                false,
            )?;
            check_range(&format!("{path}.motor_lag.sd"), lag.sd, 0.0, 1.0, true)?;
        }
        check_range(
            &format!("{path}.parameter_walk"),
            self.parameter_walk,
            0.0,
            10.0,
            false,
        )
    }
    fn build(&self, b: &Build) -> Box<dyn Estimator> {
        match (self.disturbance, self.motor_lag) {
            (None, None) => Box::new(KalmanEstimator::<V, NX>::new(self, b)),
            (Some(_), None) => Box::new(KalmanEstimator::<V, NXD>::new(self, b)),
            (None, Some(_)) => Box::new(KalmanEstimator::<V, NXL, NML>::new(self, b)),
            (Some(_), Some(_)) => Box::new(KalmanEstimator::<V, NXDL, NML>::new(self, b)),
        }
    }
    fn held(&self) -> [bool; P] {
        core::array::from_fn(|k| k == THETA_G && self.prior_sd_g == Some(0.0))
    }
    fn prior_sd(&self, theta0: &Theta) -> Option<Theta> {
        Some(KalmanCase::prior_sd(self, theta0))
    }
}

/// A running Kalman comparator on a state of dimension X whose dynamic part has M components
/// ([`NX`]: [q, q̇, Θ]; [`NXD`]: with the disturbance; [`NXL`], [`NXDL`]: with the motors'
/// lag, M = [`NML`]; the layouts of [`ClosedLoopModel`]).
#[derive(Clone, Debug)]
pub struct KalmanEstimator<V: Variant, const X: usize = NX, const M: usize = NM> {
    gains: Gains,
    /// Column-major X × (X + 1): column 0 x̂ (the prediction at the current time), columns
    /// 1…X its covariance P. Allocated once, at the start.
    s: Vec<f64>,
    /// Measurement variances of q (and q̇), floored.
    r: [f64; NM],
    /// Process noise intensities: σ_a per q̈ coordinate, σ_θ per parameter.
    accel_sd: [f64; N],
    walk_sd: Theta,
    /// σ_w of the disturbance's random walk (0: constant).
    dist_walk: f64,
    /// The step size `qd` was computed for, and Q_d (see [`Self::process_noise`]).
    qd: (f64, SMatrix<f64, X, X>),
    /// Steps taken (the first sample is the model start and is not used again).
    steps: u64,
    /// The run's step (s): ū's smallest time constant with the lag.
    dt: f64,
    /// g known (`prior_sd_g` = 0): θ9's variance is 0 from the start, and stays so exactly
    /// (its rows of the transition and of the gain are 0).
    held_g: bool,
    variant: PhantomData<V>,
}

impl<V: Variant, const X: usize, const M: usize> KalmanEstimator<V, X, M> {
    /// With the motors' lag (ū after q̇, τ last).
    const LAG: bool = M == NML;
    /// The first component of the disturbance, after Θ, if the state has it.
    const DIST: Option<usize> = if X - M - P - (M == NML) as usize == 2 {
        Some(M + P)
    } else {
        None
    };

    /// Entry (i, c) of the storage: row i of x̂ (c = 0) or of P's column c − 1.
    fn at(&self, i: usize, c: usize) -> f64 {
        self.s[i + c * X]
    }

    /// The filter at t = 0: x(0) = [w(0), ẇ(0), Θ̂(0)] (and d(0) = 0, τ(0) = τ̄) from the
    /// model start and the prior, P(0) = diag(σ_q², σ_q̇² or `initial_velocity_sd`², prior σ²,
    /// σ_d², σ_τ²); ū is set at the first step ([`Self::prime`]).
    pub fn new(cfg: &KalmanCase<V>, b: &Build) -> Self {
        let start: ModelStart = b.start(V::INFO.measures_velocity);
        let (sq, sqd) = b.noise_std;
        let mut r = [0.0; NM];
        for i in 0..N {
            r[i] = sq[i].max(SIGMA_FLOOR).powi(2);
            r[N + i] = sqd[i].max(SIGMA_FLOOR).powi(2);
        }
        let prior = cfg.prior_sd(&b.theta0);
        let walk_sd = prior.map(|p| p * cfg.parameter_walk);
        let mut s = vec![0.0; X * (X + 1)];
        let mut set = |i: usize, c: usize, v: f64| s[i + c * X] = v;
        for i in 0..N {
            set(i, 0, start.q0[i]);
            set(N + i, 0, start.qd0[i]);
            set(i, 1 + i, r[i]);
            let v0 = if V::INFO.measures_velocity {
                r[N + i]
            } else {
                cfg.initial_velocity_sd.powi(2)
            };
            set(N + i, 1 + N + i, v0);
        }
        for k in 0..P {
            set(M + k, 0, b.theta0[k]);
            set(M + k, 1 + M + k, prior[k] * prior[k]);
        }
        if let Some(d) = Self::DIST {
            let sd = cfg.disturbance.unwrap_or(0.0);
            set(d, 1 + d, sd * sd);
            set(d + 1, 2 + d, sd * sd);
        }
        if let (true, Some(lag)) = (Self::LAG, cfg.motor_lag) {
            set(X - 1, 0, lag.prior);
            set(X - 1, X, lag.sd * lag.sd);
        }
        Self {
            gains: b.gains.clone(),
            s,
            r,
            accel_sd: cfg.accel_noise,
            walk_sd,
            qd: (b.dt, SMatrix::zeros()),
            dist_walk: cfg.disturbance_walk.unwrap_or(0.0),
            steps: 0,
            dt: b.dt,
            held_g: cfg.prior_sd_g == Some(0.0),
            variant: PhantomData,
        }
    }

    /// x̂ (the prediction at the current time).
    pub fn mean(&self) -> [f64; X] {
        core::array::from_fn(|i| self.at(i, 0))
    }

    /// P of x̂.
    pub fn covariance(&self) -> SMatrix<f64, X, X> {
        SMatrix::<f64, X, X>::from_column_slice(&self.s[X..])
    }

    /// d̂ and its σ, √diag of P's d block (m/s²), with a disturbance.
    pub fn disturbance_estimate(&self) -> Option<super::contract::DisturbanceEstimate> {
        Self::DIST.map(|d| super::contract::DisturbanceEstimate {
            value: [self.at(d, 0), self.at(d + 1, 0)],
            sd: [d, d + 1].map(|i| self.at(i, 1 + i).max(0.0).sqrt()),
        })
    }

    /// Q_d over a step of `h` s: [`process_noise`] and, with the disturbance's walk, σ_w² h
    /// on d.
    fn process_noise(&self, h: f64) -> SMatrix<f64, X, X> {
        let mut q = process_noise::<X, M>(h, &self.accel_sd, &self.walk_sd);
        if let Some(d) = Self::DIST {
            let w2 = self.dist_walk * self.dist_walk * h;
            q[(d, d)] += w2;
            q[(d + 1, d + 1)] += w2;
        }
        q
    }

    /// τ̂ and its σ, √P_ττ (s), with the motors' lag.
    pub fn motor_lag_estimate(&self) -> Option<super::contract::MotorLagEstimate> {
        Self::LAG.then(|| super::contract::MotorLagEstimate {
            value: self.at(X - 1, 0),
            sd: self.at(X - 1, X).max(0.0).sqrt(),
        })
    }

    /// With the motors' lag, at the first step: the motors deliver the command, ū = v(x̂) at
    /// the exogenous inputs `exo`, and P becomes G P Gᵀ with G the identity but for ū's rows,
    /// ∂v/∂x (one dual-number pass with unit seeds): the covariance of the new x̂.
    fn prime(&mut self, exo: &crate::model::controller::Exogenous) {
        let x = self.mean();
        let unit: [[f64; X]; N] =
            core::array::from_fn(|i| core::array::from_fn(|j| if j == i { 1.0 } else { 0.0 }));
        let unit_d: [[f64; X]; N] =
            core::array::from_fn(|i| core::array::from_fn(|j| if j == N + i { 1.0 } else { 0.0 }));
        let seeds: [[f64; X]; P] =
            core::array::from_fn(|k| core::array::from_fn(|j| if j == M + k { 1.0 } else { 0.0 }));
        let th: Theta = core::array::from_fn(|k| x[M + k]);
        let (q, qd): ([f64; N], [f64; N]) = (
            core::array::from_fn(|i| x[i]),
            core::array::from_fn(|i| x[N + i]),
        );
        let out = crate::model::ad::closed_loop_in_grad(
            &self.gains,
            (&th, &seeds),
            (&q, &unit),
            (&qd, &unit_d),
            exo,
        );
        let mut g = SMatrix::<f64, X, X>::identity();
        for (j, v) in out.u.iter().enumerate() {
            self.s[NM + j] = v.v;
            for c in 0..X {
                g[(NM + j, c)] = v.g[c];
            }
        }
        let p = g * self.covariance() * g.transpose();
        self.s[X..].copy_from_slice(p.as_slice());
    }

    /// Number of measured channels (12: q and q̇; 6: q).
    pub const fn channels() -> usize {
        if V::INFO.measures_velocity { NM } else { N }
    }

    /// x̃ᵀ P⁻¹ x̃ over the components `from..to` of x̃ = x_true − x̂ (the normalized
    /// estimation error squared; `None` if that block of P is not positive definite), a
    /// component of zero variance (held) left out.
    /// Computed on the correlation matrix (P scaled by its diagonal), whose condition is far
    /// better than P's (whose entries span 1e-9 to 1e3). `from..to` index [q, q̇, Θ] (`truth`,
    /// at most [`NX`] components): ū, the disturbance and τ, whose truths are the world's,
    /// are left out (the marginal of [q, q̇, Θ]).
    fn nees(&self, truth: &[f64; NX], from: usize, to: usize) -> Option<f64> {
        // Each block at its own size: the whole state, the motion part, Θ.
        match to - from {
            NX => self.nees_block::<NX>(truth, from),
            NM => self.nees_block::<NM>(truth, from),
            P => self.nees_block::<P>(truth, from),
            n => unreachable!("no NEES block of {n} components"),
        }
    }

    /// [`Self::nees`] over the `K` components from `from`.
    fn nees_block<const K: usize>(&self, truth: &[f64; NX], from: usize) -> Option<f64> {
        let p = self.covariance();
        let x = self.mean();
        // Component r of [q, q̇, Θ] in x (Θ after the dynamic part).
        let ix = |r: usize| if r < NM { r } else { M + r - NM };
        let mut a = SMatrix::<f64, K, K>::identity();
        let mut e = SVector::<f64, K>::zeros();
        let sd: [f64; K] = core::array::from_fn(|i| p[(ix(from + i), ix(from + i))].sqrt());
        // A component held exactly (σ = 0: g known) is left out: its row and column are the
        // identity's and its error 0.
        for i in 0..K {
            let (r, si) = (from + i, sd[i]);
            if si == 0.0 {
                continue;
            }
            e[i] = (truth[r] - x[ix(r)]) / si;
            for j in 0..K {
                let sj = sd[j];
                a[(i, j)] = if sj == 0.0 {
                    0.0
                } else {
                    p[(ix(r), ix(from + j))] / (si * sj)
                };
            }
        }
        let chol = a.cholesky()?;
        Some(e.dot(&chol.solve(&e)))
    }
}

impl<V: Variant, const X: usize, const M: usize> Estimator for KalmanEstimator<V, X, M>
where
    for<'a> ClosedLoopModel<'a>: AccelModel<X, M>,
{
    fn info(&self) -> &'static CaseInfo {
        V::INFO
    }

    fn step(&mut self, h: f64, ctx: &StepContext) {
        let (mq, mqd) = ctx.measured(0);
        let mut z = [0.0; NM];
        z[..N].copy_from_slice(&mq);
        z[N..].copy_from_slice(&mqd);
        // The first sample is the model start: not used twice.
        let z = (self.steps > 0).then_some(&z[..Self::channels()]);
        if Self::LAG && self.steps == 0 {
            self.prime(ctx.exo(0));
        }
        let model = ClosedLoopModel {
            gains: &self.gains,
            exo: ctx.exo,
            lag_floor: self.dt,
        };
        if self.qd.0 != h || self.steps == 0 {
            self.qd = (h, self.process_noise(h));
        }
        // x is column 0 of the storage, P columns 1…X (column-major, contiguous).
        let (x, p) = self.s.split_at_mut(X);
        let x: &mut [f64; X] = x.try_into().unwrap();
        super::kalman_step::filter_step_in::<X, M>(x, p, z, &self.r, h, &model, &self.qd.1);
        if Self::LAG {
            // τ̂ in [−τ_f, 1] s: below 0 the blend of the motors extends linearly (the filter's
            // τ̂ of a drone without a lag goes either way by its noise; a clamp at 0 biases θ3
            // six-fold), and at −τ_f it delivers v + (v − ū).
            x[X - 1] = x[X - 1].clamp(-self.dt, 1.0);
        }
        self.steps += 1;
    }

    fn output(&self) -> [f64; N] {
        core::array::from_fn(|i| self.at(i, 0))
    }

    fn theta_hat(&self) -> Theta {
        core::array::from_fn(|k| self.at(M + k, 0))
    }

    fn velocity(&self) -> [f64; N] {
        core::array::from_fn(|i| self.at(N + i, 0))
    }

    /// None: a Kalman filter has no update-law gain Γ (its gain is K = P Hᵀ S⁻¹), so the
    /// excitation monitor, which measures e-folds of Γ-weighted regressor energy, is not run.
    fn update_law(&self) -> Option<(&AdaptationGain, &UpdateRegressor)> {
        None
    }

    /// √diag of P's Θ block.
    fn theta_sd(&self) -> Option<Theta> {
        Some(core::array::from_fn(|k| {
            self.at(M + k, 1 + M + k).max(0.0).sqrt()
        }))
    }

    fn state(&self) -> &[f64] {
        &self.s
    }

    fn disturbance(&self) -> Option<super::contract::DisturbanceEstimate> {
        self.disturbance_estimate()
    }

    fn motor_lag(&self) -> Option<super::contract::MotorLagEstimate> {
        self.motor_lag_estimate()
    }

    /// `lyapunov`: x̃ᵀP⁻¹x̃ over all 21 states (the normalized estimation error squared,
    /// NEES, which is also the stochastic Lyapunov function of the EKF's convergence
    /// analysis, Reif et al. 1999), `nees_motion` over [q, q̇] (12), `nees_theta` over Θ (9),
    /// against the truth.
    fn theory(&self, s: &TruthSample, out: &mut [Option<f64>; MAX_THEORY]) {
        let mut truth = [0.0; NX];
        truth[..N].copy_from_slice(&s.q);
        truth[N..NM].copy_from_slice(&s.qd);
        truth[NM..].copy_from_slice(&s.theta);
        out[0] = self.nees(&truth, 0, NX);
        out[1] = self.nees(&truth, 0, NM);
        out[2] = self.nees(&truth, NM, NX);
    }

    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }

    fn check(&self) -> Result<(), String> {
        // The storage's finiteness as one vectorized reduction: v·0 is 0 for a finite v and
        // NaN otherwise, and a NaN survives the sums. The scan that names the first
        // non-finite component runs only when there is one.
        let (chunks, rest) = self.s.as_chunks::<4>();
        let mut acc = [0.0; 4];
        for c in chunks {
            for (a, v) in acc.iter_mut().zip(c) {
                *a += v * 0.0;
            }
        }
        let finite = acc.iter().chain(rest).all(|v| (v * 0.0).is_finite());
        let state: &[f64] = if finite { &[] } else { self.state() };
        super::contract::check_sane(&self.output(), &self.theta_hat(), state)?;
        // A held parameter (σ = 0 from the start: g known) keeps a zero variance; any other
        // non-positive diagonal means the filter lost its covariance.
        let held = |i: usize| i == M + THETA_G && self.held_g;
        match (0..X).find(|&i| self.at(i, 1 + i) <= 0.0 && !held(i)) {
            Some(i) => Err(format!(
                "covariance P[{i}][{i}] = {:.3e} is not positive",
                self.at(i, 1 + i)
            )),
            None => Ok(()),
        }
    }
}
