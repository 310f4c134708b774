//! The augmented-state extended Kalman filter shared by the two Kalman comparator cases
//! ([`super::kalman_full`]: measures q and q̇, like Case 1; [`super::kalman_position`]:
//! measures q only, like Cases 2 and 3). Not in the paper: it is what a user would pick
//! instead of CLOE, run on the same drone, noise draw and information.
//!
//! **State** x = [q (6), q̇ (6), Θ (9)] (21), with `disturbance` also [d_x, d_y] (23, a
//! constant acceleration added to q̈_x, q̈_y). **Model**: d/dt [q, q̇, Θ] = [q̇, q̈(q, q̇, Θ), 0],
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
pub use super::kalman_step::{
    AccelModel, ClosedLoopModel, Cov, NM, NX, NXD, Sens, filter_step, mirror_upper,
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
        check_range(
            &format!("{path}.parameter_walk"),
            self.parameter_walk,
            0.0,
            10.0,
            false,
        )
    }
    fn build(&self, b: &Build) -> Box<dyn Estimator> {
        match self.disturbance {
            None => Box::new(KalmanEstimator::<V, NX>::new(self, b)),
            Some(_) => Box::new(KalmanEstimator::<V, NXD>::new(self, b)),
        }
    }
    fn held(&self) -> [bool; P] {
        core::array::from_fn(|k| k == THETA_G && self.prior_sd_g == Some(0.0))
    }
    fn prior_sd(&self, theta0: &Theta) -> Option<Theta> {
        Some(KalmanCase::prior_sd(self, theta0))
    }
}

/// A running Kalman comparator on a state of dimension X ([`NX`]: [q, q̇, Θ]; [`NXD`]: with
/// the disturbance).
#[derive(Clone, Debug)]
pub struct KalmanEstimator<V: Variant, const X: usize = NX> {
    gains: Gains,
    /// Column-major X × (X + 1): column 0 x̂ (the prediction at the current time), columns
    /// 1…X its covariance P. Allocated once, at the start.
    s: Vec<f64>,
    /// Measurement variances of q (and q̇), floored.
    r: [f64; NM],
    /// Process noise intensities: σ_a per q̈ coordinate, σ_θ per parameter.
    accel_sd: [f64; N],
    walk_sd: Theta,
    /// The step size `qd` was computed for, and Q_d (see [`process_noise`]).
    qd: (f64, SMatrix<f64, X, X>),
    /// Steps taken (the first sample is the model start and is not used again).
    steps: u64,
    /// g known (`prior_sd_g` = 0): θ9's variance is 0 from the start, and stays so exactly
    /// (its rows of the transition and of the gain are 0).
    held_g: bool,
    variant: PhantomData<V>,
}

impl<V: Variant, const X: usize> KalmanEstimator<V, X> {
    /// Entry (i, c) of the storage: row i of x̂ (c = 0) or of P's column c − 1.
    fn at(&self, i: usize, c: usize) -> f64 {
        self.s[i + c * X]
    }

    /// The filter at t = 0: x(0) = [w(0), ẇ(0), Θ̂(0)] (and d(0) = 0) from the model start and
    /// the prior, P(0) = diag(σ_q², σ_q̇² or `initial_velocity_sd`², prior σ², σ_d²).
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
            set(NM + k, 0, b.theta0[k]);
            set(NM + k, 1 + NM + k, prior[k] * prior[k]);
        }
        let sd_d = cfg.disturbance.unwrap_or(0.0);
        for i in NX..X {
            set(i, 1 + i, sd_d * sd_d);
        }
        Self {
            gains: b.gains.clone(),
            s,
            r,
            accel_sd: cfg.accel_noise,
            walk_sd,
            qd: (b.dt, process_noise(b.dt, &cfg.accel_noise, &walk_sd)),
            steps: 0,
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
        (X == NXD).then(|| super::contract::DisturbanceEstimate {
            value: [self.at(NX, 0), self.at(NX + 1, 0)],
            sd: [NX, NX + 1].map(|i| self.at(i, 1 + i).max(0.0).sqrt()),
        })
    }

    /// Number of measured channels (12: q and q̇; 6: q).
    pub const fn channels() -> usize {
        if V::INFO.measures_velocity { NM } else { N }
    }

    /// x̃ᵀ P⁻¹ x̃ over the components `from..to` of x̃ = x_true − x̂ (the normalized
    /// estimation error squared; `None` if that block of P is not positive definite), a
    /// component of zero variance (held) left out.
    /// Computed on the correlation matrix (P scaled by its diagonal), whose condition is far
    /// better than P's (whose entries span 1e-9 to 1e3). Over [q, q̇, Θ] (from 0 to at most
    /// [`NX`]): the disturbance, whose truth is the world's, is left out (its marginal).
    fn nees(&self, truth: &[f64; NX], from: usize, to: usize) -> Option<f64> {
        // Each block at its own size: the whole state, the motion part, Θ.
        match to - from {
            NX => self.nees_block::<NX>(truth, from),
            NM => self.nees_block::<NM>(truth, from),
            P => self.nees_block::<P>(truth, from),
            n => unreachable!("no NEES block of {n} components"),
        }
    }

    /// [`Self::nees`] over the `M` components from `from`.
    fn nees_block<const M: usize>(&self, truth: &[f64; NX], from: usize) -> Option<f64> {
        let p = self.covariance();
        let x = self.mean();
        let mut a = SMatrix::<f64, M, M>::identity();
        let mut e = SVector::<f64, M>::zeros();
        let sd: [f64; M] = core::array::from_fn(|i| p[(from + i, from + i)].sqrt());
        // A component held exactly (σ = 0: g known) is left out: its row and column are the
        // identity's and its error 0.
        for i in 0..M {
            let (r, si) = (from + i, sd[i]);
            if si == 0.0 {
                continue;
            }
            e[i] = (truth[r] - x[r]) / si;
            for j in 0..M {
                let sj = sd[j];
                a[(i, j)] = if sj == 0.0 {
                    0.0
                } else {
                    p[(r, from + j)] / (si * sj)
                };
            }
        }
        let chol = a.cholesky()?;
        Some(e.dot(&chol.solve(&e)))
    }
}

impl<V: Variant, const X: usize> Estimator for KalmanEstimator<V, X>
where
    for<'a> ClosedLoopModel<'a>: AccelModel<X>,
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
        let model = ClosedLoopModel {
            gains: &self.gains,
            exo: ctx.exo,
        };
        if self.qd.0 != h {
            self.qd = (h, process_noise(h, &self.accel_sd, &self.walk_sd));
        }
        // x is column 0 of the storage, P columns 1…21 (column-major, contiguous).
        let (x, p) = self.s.split_at_mut(X);
        let x: &mut [f64; X] = x.try_into().unwrap();
        super::kalman_step::filter_step_in(x, p, z, &self.r, h, &model, &self.qd.1);
        self.steps += 1;
    }

    fn output(&self) -> [f64; N] {
        core::array::from_fn(|i| self.at(i, 0))
    }

    fn theta_hat(&self) -> Theta {
        core::array::from_fn(|k| self.at(NM + k, 0))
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
            self.at(NM + k, 1 + NM + k).max(0.0).sqrt()
        }))
    }

    fn state(&self) -> &[f64] {
        &self.s
    }

    fn disturbance(&self) -> Option<super::contract::DisturbanceEstimate> {
        self.disturbance_estimate()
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
        let held = |i: usize| i == NM + THETA_G && self.held_g;
        match (0..X).find(|&i| self.at(i, 1 + i) <= 0.0 && !held(i)) {
            Some(i) => Err(format!(
                "covariance P[{i}][{i}] = {:.3e} is not positive",
                self.at(i, 1 + i)
            )),
            None => Ok(()),
        }
    }
}
