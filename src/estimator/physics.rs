//! Case 1: CLOE with the physics parameterization (Section II).
//!
//! Estimated model (2): ẅ = Φ_wᵀ Θ̂ with Φ_w = Φ(w, ẇ, v), v = K f(q^d − w) + η.
//! Update law (5): Θ̂̇ = Γ Φ_w (e + ė), e = q − w, with q and q̇ measured (full state).
//! Optionally (`law.high_pass_angles = ω`, beyond the paper) the angle rows of the error
//! e + ė and of Φ_w enter the update through the high-pass s/(s + ω), removing the slow
//! components that the attitude loop cancels anyway.
//! Optionally (`law.gauss_newton`, beyond the paper) the update is a Gauss–Newton law with
//! the sensitivity of the error dynamics (3), ψ̈ + K2 ψ̇ + K1 ψ = Φ_wᵀ, weighted by the sensor
//! noise (see [`super::gauss_newton::GaussNewton`]).
//! State layout: `[w (6), ẇ (6), Θ̂ (9), low-passed angle rows (9), ψ (13), ψ̇ (13)]`.

use super::contract::{
    Build, CaseConfig, CaseInfo, Estimator, MAX_THEORY, ModelStart, case_basics, integrate,
};
use super::gain::AdaptationGain;
use super::gauss_newton::Sensitivity;
use super::law_validation::{LawTarget, validate_gamma};
use super::nuisance::{DIST, Q, law_rows};
use super::nuisance_model;
use super::nuisance_state::{Nuisance, has_any};
use super::observer::{self, Observer};
use super::output_delay::{Delayed, OutputDelay, Point, point};
use super::sensitivity::{self, DataWeights, Weights};
use super::update_law::UpdateLaw;
use crate::error::ConfigError;
use crate::inputs::step::{StepContext, TruthSample};
use crate::model::controller::{Gains, closed_loop};
use crate::model::quadcopter::UpdateRegressor;
use crate::model::quadcopter::{N, NNZ, P, Theta, sparse_apply, sparse_apply_transpose};
use crate::monitor::theory::{PracticalBound, closed_loop_gains, lyapunov_v_state};
use serde::{Deserialize, Serialize};

/// Case 1's description.
pub const INFO: CaseInfo = CaseInfo {
    number: 1,
    key: "physics",
    name: "physics",
    label: "C1",
    measures: "q, q̇",
    measures_velocity: true,
    summary: "model ẅ = Φ(w, ẇ, v)ᵀΘ̂ (eq. 2), update Θ̂̇ = Γ Φ_w (e + ė) (eq. 5)",
    paper: Some(crate::model::paper::CASE1),
    theory: &["lyapunov", "E_norm", "mu1"],
    cost: 5400,
};

/// Case 1 settings (Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsCase {
    /// Run this case.
    pub enabled: bool,
    /// Diagonal of Γ in (5); ≥ 0, a zero freezes that parameter.
    #[cfg_attr(
        not(target_arch = "wasm32"),
        schemars(inner(range(min = 0.0, max = 1e7)))
    )]
    pub gamma: Theta,
    /// Modifications of the update law (default: none, the paper's law).
    pub law: UpdateLaw,
}

impl Default for PhysicsCase {
    fn default() -> Self {
        Self {
            enabled: true,
            gamma: [20.0, 20.0, 2000.0, 2000.0, 2000.0, 20.0, 20.0, 20.0, 20.0],
            law: UpdateLaw::default(),
        }
    }
}

impl CaseConfig for PhysicsCase {
    case_basics!(&INFO, held_by: law);
    fn validate(&self, path: &str, horizon: f64) -> Result<(), ConfigError> {
        validate_gamma(path, &self.gamma)?;
        self.law
            .validate(&format!("{path}.law"), horizon, LawTarget::Physics)
    }
    fn build(&self, b: &Build) -> Box<dyn Estimator> {
        match self.law.gauss_newton.map(|g| g.sensitivity) {
            None => Box::new(self.build_sized::<BASE_DIM>(b)),
            Some(Sensitivity::ErrorDynamics) => Box::new(self.build_sized::<GN_DIM>(b)),
            Some(Sensitivity::Exact) => {
                let gn = self.law.gauss_newton.unwrap();
                match (gn.prefilter.is_some(), has_any(&gn)) {
                    (false, false) => Box::new(self.build_sized::<EXACT_DIM>(b)),
                    (true, false) => Box::new(self.build_sized::<PREFILTER_DIM>(b)),
                    (false, true) => Box::new(self.build_sized::<{ EXACT_DIM + NUIS_DIM }>(b)),
                    (true, true) => Box::new(self.build_sized::<{ PREFILTER_DIM + NUIS_DIM }>(b)),
                }
            }
        }
    }
}

impl PhysicsCase {
    /// The estimator with a state of `D` components (the law's extra states, if any).
    /// `D` must hold the law's sensitivity (see [`PhysicsCase::build`]).
    fn build_sized<const D: usize>(&self, b: &Build) -> Physics<D> {
        let mut e = Physics::<D>::new(
            b.gains.clone(),
            self.gamma,
            self.law.clone(),
            b.theta0,
            &b.start(INFO.measures_velocity),
        );
        if let Some(gn) = self.law.gauss_newton {
            e.gain = AdaptationGain::with_prior(self.gamma, self.law.clone(), &b.theta0);
            let weights = Weights::new(&b.noise_std, true);
            e.prefilter = gn.prefilter;
            e.observer = gn.observer.map(|omega| Observer::new(omega, b.gains));
            e.delay = gn.latency.map(|l| {
                let depth = OutputDelay::depth_for(l.prior, l.sd, b.dt);
                let z: [f64; 2 * N] = e.y[W..W + 2 * N].try_into().unwrap();
                OutputDelay::new(depth, b.dt, &z)
            });
            if has_any(&gn) {
                let max = e.delay.as_ref().map_or(0.0, OutputDelay::max_delay);
                e.nuisance = Nuisance::new(&gn, b.dt, max, &mut e.y[D - NUIS_DIM..]);
            }
            e.gn = Some((
                gn.sensitivity,
                DataWeights::new(weights, gn.residual_gate, gn.covariance_reset),
            ));
        }
        e.gain.limit_stiffness(b.gains, b.dt, b.theta0[0]);
        let (kp, kd) = b.gains.per_coordinate();
        let (k1, k2) = closed_loop_gains(&b.truth_theta, &kp, &kd);
        e.bound = Some(PracticalBound::new(&k1, &k2, b.monitor_window, b.dt));
        e.k = (k1, k2);
        e
    }
}

pub(super) const W: usize = 0;
pub(super) const WD: usize = N;
pub(super) const TH: usize = 2 * N;
/// Low-pass states of the angle rows: e + ė of φ, θ, ψ, then the 6 regressor entries of
/// those rows (indices 7…12 of Φᵀ's nonzeros).
const LP: usize = 2 * N + P;
/// First nonzero of Φᵀ in an angle row.
const ANGLE_NZ: usize = 7;
/// Dimension of the Case 1 state of the paper's law (and every law but Gauss–Newton).
pub const BASE_DIM: usize = LP + 3 + (NNZ - ANGLE_NZ);
/// Gauss–Newton sensitivity of the error dynamics: ψ = ∂w/∂Θ̂ (13 nonzeros, the pattern of
/// Φᵀ) and ψ̇.
const PSI: usize = BASE_DIM;
const PSID: usize = PSI + NNZ;
/// Dimension with the error-dynamics sensitivity.
pub const GN_DIM: usize = PSID + NNZ;
/// Exact sensitivity S = ∂[w, ẇ]/∂Θ̂ (12×9, row-major, [`super::sensitivity`]).
pub(super) const SENS: usize = BASE_DIM;
/// Dimension with the exact sensitivity.
pub const EXACT_DIM: usize = SENS + sensitivity::DIM;
/// The prefilter's low-pass states (see [`super::gauss_newton::GaussNewton::prefilter`]):
/// of e and ė (12), then of S (row-major as S).
pub(super) const PF: usize = EXACT_DIM;
pub(super) const PF_S: usize = PF + 2 * N;
/// Dimension with the exact sensitivity and the prefilter.
pub const PREFILTER_DIM: usize = PF_S + sensitivity::DIM;
/// States the nuisance parameters add, last in the state ([`super::nuisance_model`]), then
/// the disturbance observer's ([`super::observer`]).
pub(super) const NUIS_DIM: usize = nuisance_model::STATE_DIM + observer::DIM;

/// Case 1 estimator with a state of `D` components ([`BASE_DIM`], or more for a
/// Gauss–Newton law's sensitivity).
#[derive(Clone, Debug)]
pub struct Physics<const D: usize = BASE_DIM> {
    pub(super) gains: Gains,
    /// Γ, its schedule, or a least-squares covariance (eq. 5's Γ).
    gain: AdaptationGain,
    pub(super) y: [f64; D],
    /// Φ_w at the start of the last step (for the excitation monitor).
    pub(crate) regressor: UpdateRegressor,
    /// ẅ at the start of the last step (for the Theorem 1 monitor).
    accel: [f64; N],
    /// Theorem 1's practical bound, monitored against the truth (set by `build`).
    bound: Option<PracticalBound>,
    /// Diagonals of K1, K2 of the error dynamics (3), from the true Θ (monitors only).
    k: ([f64; N], [f64; N]),
    /// Gauss–Newton sensitivity and weights 1/σ on q and q̇ (set by `build` when the law
    /// asks for it).
    gn: Option<(Sensitivity, DataWeights)>,
    /// The Gauss–Newton data weight c² of the current step (tempering; 1 without).
    pub(super) data_weight: f64,
    /// The prefilter's ω (rad/s), if the law has one (the state then holds its low-passes).
    pub(super) prefilter: Option<f64>,
    /// The nuisance parameters, if the law estimates any (their states then end the state).
    pub(super) nuisance: Option<Nuisance>,
    /// With a latency, the model's past its output is delayed from.
    pub(super) delay: Option<OutputDelay>,
    /// The disturbance observer, if the law has one (its states end the state).
    pub(super) observer: Option<Observer>,
}

impl<const D: usize> Physics<D> {
    /// Starts the model at `start` with estimates `theta0`.
    pub fn new(
        gains: Gains,
        gamma: Theta,
        law: UpdateLaw,
        theta0: Theta,
        start: &ModelStart,
    ) -> Self {
        let mut y = [0.0; D];
        y[W..W + N].copy_from_slice(&start.q0);
        y[WD..WD + N].copy_from_slice(&start.qd0);
        y[TH..TH + P].copy_from_slice(&theta0);
        Self {
            gains,
            gain: AdaptationGain::new(gamma, law),
            y,
            regressor: [0.0; NNZ],
            accel: [0.0; N],
            bound: None,
            k: ([0.0; N], [0.0; N]),
            gn: None,
            data_weight: 1.0,
            prefilter: None,
            nuisance: None,
            delay: None,
            observer: None,
        }
    }

    /// Time derivative of the state given the measured q, q̇ (eq. 2 and 5).
    #[inline]
    fn rhs(
        &self,
        stage: usize,
        y: &[f64; D],
        mq: &[f64; N],
        mqd: &[f64; N],
        exo: &crate::model::controller::Exogenous,
        dy: &mut [f64; D],
    ) -> UpdateRegressor {
        let w: &[f64; N] = y[W..W + N].try_into().unwrap();
        let wd: &[f64; N] = y[WD..WD + N].try_into().unwrap();
        let th: &Theta = y[TH..TH + P].try_into().unwrap();
        // With the exact sensitivity, one dual-number pass gives the closed loop and Ṡ.
        // d's gradient, under a disturbance (its step is taken jointly with Θ̂'s below).
        let (cl, gd, delayed) = match &self.gn {
            Some((Sensitivity::Exact, wt)) => self.exact_pass(stage, y, (mq, mqd), exo, wt, dy),
            _ => (closed_loop(&self.gains, th, w, wd, exo), None, None),
        };
        let mut s = [0.0; N];
        for i in 0..N {
            dy[W + i] = wd[i];
            dy[WD + i] = match &self.nuisance {
                Some(_) if i < DIST => cl.accel[i] + y[D - NUIS_DIM + i],
                _ => cl.accel[i],
            };
            // e + ė
            s[i] = (mq[i] - w[i]) + (mqd[i] - wd[i]);
        }
        let mut m = cl.phi.0;
        if let Some(omega) = self.gain.law().high_pass_angles {
            // x_hp = x − x_lp with ẋ_lp = ω (x − x_lp): the high-pass s/(s + ω).
            for j in 0..3 {
                let x = s[3 + j];
                dy[LP + j] = omega * (x - y[LP + j]);
                s[3 + j] = x - y[LP + j];
            }
            for k in ANGLE_NZ..NNZ {
                let j = 3 + k - ANGLE_NZ;
                dy[LP + j] = omega * (m[k] - y[LP + j]);
                m[k] -= y[LP + j];
            }
        } else {
            dy[LP..BASE_DIM].fill(0.0);
        }
        let g = match &self.gn {
            Some((Sensitivity::ErrorDynamics, wt)) => {
                let wt = &wt.now;
                let wqd = wt.qd.unwrap_or_default();
                self.gauss_newton_rhs(y, th, &cl.phi, mq, mqd, &(wt.q, wqd), dy)
            }
            Some((Sensitivity::Exact, wt)) => {
                self.exact_theta_gradient(y, (mq, mqd), delayed.as_ref(), &wt.now, dy)
            }
            _ => sparse_apply_transpose(&m, &s),
        };
        let mut g = match self.gn {
            Some(_) => self.gain.gauss_newton_gradient(g, self.data_weight, th),
            None => g,
        };
        if let (Some(n), Some(gd)) = (&self.nuisance, gd) {
            let (g2, dn) = n.law.joint_step(&g, &gd);
            g = g2;
            let held = self.gain.is_holding();
            let at = D - NUIS_DIM;
            dy[at..at + Q].copy_from_slice(&if held { [0.0; Q] } else { dn });
        }
        let thd = self.gain.apply(&g, &m, exo.t);
        dy[TH..TH + P].copy_from_slice(&thd);
        // The regressor the update used (high-passed angle rows, if so): the excitation
        // monitor and the least-squares covariance see the same one.
        m
    }

    /// The Gauss–Newton sensitivity's derivatives into `dy` and the gradient
    /// Σ_i ψ_iᵀ e_i/σ_i² + ψ̇_iᵀ ė_i/σ_q̇,i² (e = q − w, ė = q̇ − ẇ measured).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn gauss_newton_rhs(
        &self,
        y: &[f64; D],
        th: &Theta,
        phi: &crate::model::quadcopter::Regressor,
        mq: &[f64; N],
        mqd: &[f64; N],
        (wq, wqd): &([f64; N], [f64; N]),
        dy: &mut [f64; D],
    ) -> Theta {
        let (kp, kd) = self.gains.per_coordinate();
        let (k1, k2) = closed_loop_gains(th, &kp, &kd);
        let mut psi = [0.0; NNZ];
        let mut psid = [0.0; NNZ];
        for k in 0..NNZ {
            let r = crate::model::quadcopter::ROW[k];
            psi[k] = y[PSI + k];
            psid[k] = y[PSID + k];
            dy[PSI + k] = psid[k];
            dy[PSID + k] = -k1[r] * psi[k] - k2[r] * psid[k] + phi.0[k];
        }
        let e: [f64; N] = core::array::from_fn(|i| (mq[i] - y[W + i]) * wq[i] * wq[i]);
        let ed: [f64; N] = core::array::from_fn(|i| (mqd[i] - y[WD + i]) * wqd[i] * wqd[i]);
        let a = sparse_apply_transpose(&psi, &e);
        let b = sparse_apply_transpose(&psid, &ed);
        core::array::from_fn(|k| a[k] + b[k])
    }

    /// The residual gate's and the covariance reset's look at the step's start: the raw
    /// errors, not the prefiltered ones (what the prefilter removes is also what the model
    /// misses); on a reset, Θ̂'s covariance back to P(0) and the disturbance's coupling to 0.
    fn watch(&mut self, h: f64, ctx: &StepContext, delayed: Option<&Delayed>) {
        if !self.gn.as_ref().is_some_and(|(_, wt)| wt.gated()) {
            return;
        }
        let (mq, mqd) = ctx.measured(0);
        let (w, wd) = (&self.y[W..W + N], &self.y[WD..WD + N]);
        let e: [f64; N] = core::array::from_fn(|i| mq[i] - w[i]);
        let ed: [f64; N] = core::array::from_fn(|i| mqd[i] - wd[i]);
        // With a latency, against the measurement the model predicts.
        let (e, ed) = delayed.map_or((e, ed), |d| d.errors(&mq, &mqd));
        let Some((_, wt)) = self.gn.as_mut() else {
            return;
        };
        if wt.observe(&e, &ed, h, ctx.exo(0).t) {
            self.gain.reset_covariance();
            if let Some(n) = &mut self.nuisance {
                n.law.reset_cross();
            }
        }
    }

    /// A lagged model's motors at its first step: ū the command then ([`Nuisance::start`]).
    fn prime(&mut self, ctx: &StepContext) {
        let Some(n) = &mut self.nuisance else { return };
        let (head, tail) = self.y.split_at_mut(D - NUIS_DIM);
        let w: &[f64; N] = head[W..W + N].try_into().unwrap();
        let wd: &[f64; N] = head[WD..WD + N].try_into().unwrap();
        let th: &Theta = head[TH..TH + P].try_into().unwrap();
        let s = &head[SENS..SENS + sensitivity::DIM];
        n.start(&self.gains, th, (w, wd), ctx.exo(0), s, tail);
    }

    /// A Gauss–Newton law's information of the step (from the sensitivity at its start, the
    /// delayed one with a latency), taken before the update over the step so that the update
    /// uses the covariance that includes it (see [`super::gauss_newton::GaussNewton`]); and
    /// the nuisance parameters' share of it.
    fn take_information(&mut self, h: f64, start: Option<&Delayed>) {
        let Some((mode, wt)) = &self.gn else {
            return;
        };
        let wt = &wt.now;
        let mut mm = nalgebra::SMatrix::<f64, P, { 2 * N }>::zeros();
        if *mode == Sensitivity::Exact {
            let s = &self.y[SENS..SENS + sensitivity::DIM];
            mm = self.exact_columns(start.map_or(s, |d| &d.s), wt);
        } else {
            use crate::model::quadcopter::{COL, ROW};
            let (wq, wqd) = (wt.q, wt.qd.unwrap_or_default());
            for k in 0..NNZ {
                mm[(COL[k], ROW[k])] = self.y[PSI + k] * wq[ROW[k]];
                mm[(COL[k], N + ROW[k])] = self.y[PSID + k] * wqd[ROW[k]];
            }
        }
        if self.data_weight != 1.0 {
            mm *= self.data_weight.sqrt();
        }
        self.gain.after_step_gauss_newton(&mm, h);
        if let Some(n) = &mut self.nuisance {
            let sn = nuisance_model::output_sensitivity(&self.y[D - NUIS_DIM..]);
            let lat = start.map_or([0.0; 2 * N], |d| d.d_delta);
            let p = self.gain.covariance();
            n.law
                .accumulate(&law_rows(sn, &lat), &mm, (wt, self.data_weight), h, p);
        }
    }

    /// One joint RK4 step; with a bound monitor, also adds the step's ‖ε_w‖ (Theorem 1).
    pub fn step(&mut self, h: f64, ctx: &StepContext) {
        // e, ė, Θ̂ at the step's start, for Theorem 1's ε_w.
        let before = self
            .bound
            .is_some()
            .then(|| (self.output(), self.output_rate(), self.theta_hat()));
        if let (Some(_), Some(gn)) = (&self.gn, self.gain.law().gauss_newton) {
            self.data_weight =
                sensitivity::data_weight(ctx.exo(0).t, h, gn.tempering, gn.tempering_power);
        }
        // With a latency, the delayed output at the step's start, for the gate and the
        // information (the motors' start below leaves w, S and δ̂ as they are).
        let start = self.delayed_start();
        self.watch(h, ctx, start.as_ref());
        self.prime(ctx);
        self.take_information(h, start.as_ref());
        let mut a0 = [0.0; N];
        // With a latency, the model at its four stages, for its past.
        let mut stages = self
            .delay
            .as_ref()
            .map(|_| [Point::at_rest(&[0.0; 2 * N]); 4]);
        let (mut y, m0) = integrate(&self.y, h, |k, yk, dy| {
            let (mq, mqd) = ctx.measured(k);
            let m = self.rhs(k, yk, &mq, &mqd, ctx.exo(k), dy);
            if k == 0 {
                a0.copy_from_slice(&dy[WD..WD + N]);
            }
            if let Some(p) = stages.as_mut() {
                let (w, s) = (&yk[W..TH], &yk[SENS..SENS + sensitivity::DIM]);
                let sacc = &dy[SENS + N * P..SENS + 2 * N * P];
                p[k] = point(&w[..N], &w[N..], &dy[WD..WD + N], s, sacc);
            }
            m
        });
        if let (Some(delay), Some(p)) = (&mut self.delay, &stages) {
            delay.push(p);
        }
        match &self.gn {
            Some(_) => self.gain.project(&mut y[TH..TH + P]),
            None => self.gain.finish(&mut y[TH..TH + P], &m0, h),
        }
        if let Some(n) = &self.nuisance {
            n.project(&mut y[D - NUIS_DIM..]);
        }
        self.y = y;
        self.regressor = m0;
        self.accel = a0;
        if let (Some((w, wd, th0)), Some(bound)) = (before, self.bound.as_mut()) {
            // ε_w of (3) at the step's start, against the truth.
            let (k1, k2) = &self.k;
            let (plant0, truth) = (&ctx.plant[0], ctx.truth);
            let tilde: Theta = core::array::from_fn(|k| th0[k] - truth.theta[k]);
            let phi_t = sparse_apply(&self.regressor, &tilde);
            let mut n2 = 0.0;
            for i in 0..N {
                let (e, ed) = (plant0[i] - w[i], plant0[N + i] - wd[i]);
                let eps = (truth.qdd0[i] - self.accel[i]) + k1[i] * e + k2[i] * ed + phi_t[i];
                n2 += eps * eps;
            }
            bound.add(n2.sqrt());
        }
    }

    /// w.
    pub fn output(&self) -> [f64; N] {
        self.y[W..W + N].try_into().unwrap()
    }

    /// ẇ.
    pub fn output_rate(&self) -> [f64; N] {
        self.y[WD..WD + N].try_into().unwrap()
    }

    /// Θ̂.
    pub fn theta_hat(&self) -> Theta {
        self.y[TH..TH + P].try_into().unwrap()
    }

    /// The whole state.
    pub fn state(&self) -> &[f64] {
        &self.y
    }
}

impl<const D: usize> Estimator for Physics<D> {
    fn info(&self) -> &'static CaseInfo {
        &INFO
    }
    fn step(&mut self, h: f64, ctx: &StepContext) {
        Physics::step(self, h, ctx);
    }
    fn output(&self) -> [f64; N] {
        Physics::output(self)
    }
    fn velocity(&self) -> [f64; N] {
        self.output_rate()
    }
    fn theta_hat(&self) -> Theta {
        Physics::theta_hat(self)
    }
    fn update_law(&self) -> Option<(&AdaptationGain, &UpdateRegressor)> {
        Some((&self.gain, &self.regressor))
    }
    fn state(&self) -> &[f64] {
        &self.y
    }
    /// V of (9), ‖E‖ = ‖(‖e‖, ‖ė‖)‖ and Theorem 1's μ1, against the truth.
    fn theory(&self, s: &TruthSample, out: &mut [Option<f64>; MAX_THEORY]) {
        let (w, wd, th) = (self.output(), self.output_rate(), self.theta_hat());
        let e: [f64; N] = core::array::from_fn(|i| s.q[i] - w[i]);
        let ed: [f64; N] = core::array::from_fn(|i| s.qd[i] - wd[i]);
        let (k1, k2) = &self.k;
        out[0] =
            Some(lyapunov_v_state(&e, &ed, k1, k2) + self.gain.lyapunov_term(&s.theta, &th, s.t));
        // sqrt only: f64::hypot is the platform's and would differ between native and
        // WebAssembly builds.
        let sq = |v: &[f64; N]| v.iter().map(|x| x * x).sum::<f64>();
        out[1] = Some((sq(&e) + sq(&ed)).sqrt());
        out[2] = self.bound.as_ref().and_then(|b| b.mu1());
    }
    /// √diag of the joint covariance's Θ block under a disturbance (P + K S⁻¹ Kᵀ), of P
    /// otherwise.
    fn theta_sd(&self) -> Option<Theta> {
        let p = self.gain.covariance().filter(|_| self.gn.is_some())?;
        Some(match &self.nuisance {
            Some(n) => {
                let added = n.law.theta_variance_added();
                core::array::from_fn(|k| (p[k][k] + added[k]).max(0.0).sqrt())
            }
            None => core::array::from_fn(|k| p[k][k].max(0.0).sqrt()),
        })
    }

    fn disturbance(&self) -> Option<super::contract::DisturbanceEstimate> {
        self.nuisance?.disturbance(&self.y[D - NUIS_DIM..])
    }

    fn motor_lag(&self) -> Option<super::contract::MotorLagEstimate> {
        self.nuisance?.motor_lag(&self.y[D - NUIS_DIM..])
    }

    fn predicted_measurement(&self) -> Option<[f64; N]> {
        self.delayed_start().map(|d| d.y[..N].try_into().unwrap())
    }

    fn corrected_by_measurements(&self) -> bool {
        self.observer.is_some()
    }

    fn latency(&self) -> Option<super::contract::LatencyEstimate> {
        self.nuisance?.latency(&self.y[D - NUIS_DIM..])
    }

    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }
    fn hold_estimates(&mut self) {
        self.gain.hold();
    }
}
