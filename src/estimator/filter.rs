//! The filter estimator shared by Cases 2 and 3: an estimated model whose output w is the
//! right-hand side of an admittance solution parameterization (Theorem 2's (18)/(20) or
//! Theorem 4's (27)), with filters driven by the model's own (w, ẇ) and Φ_w = Φ(w, ẇ, v).
//!
//! **Choice (paper silent): how w is formed.** (20) and (27) have w on both sides. We take
//! w(t) to be the right-hand side, the filters driven by (w, ẇ, Φ_w), and ẇ its exact time
//! derivative. Because the filter inputs cancel in the differences that form the solution,
//! that derivative is explicit in the filter state (including the H Θ̂̇ term): no algebraic
//! loop. With Θ̂ frozen this w is exactly the solution of the model ODE (2) (tested against
//! the plant).
//!
//! **Projection.** An update law with a box clips Θ̂ after each step; since w depends on Θ̂
//! directly (the H Θ̂ term of (20), h3 Θ̂ of (27)), a clipped step moves w by A·H·ΔΘ̂ (h3·ΔΘ̂)
//! at once, a jump the ẇ of the next step does not contain. It is small for a step small
//! against the box and absent without projection (the paper's law).
//!
//! **Gauss–Newton law** (`law.gauss_newton`, beyond the paper): with Θ̂ held, w is the
//! solution of the model's closed loop, so its sensitivity to Θ̂ is that closed loop's,
//! S = ∂[w, ẇ]/∂Θ̂ ([`super::sensitivity`]), integrated alongside the filters at the
//! filters' (w, ẇ). The update is Θ̂̇ = P Σ_i S_w,iᵀ e_i/σ_i² over the measured positions and
//! angles, P⁻¹ growing by h·Σ_i S_w,iᵀ S_w,i/σ_i² per step, P(0) from the prior (plus, under
//! stabilized forgetting, the prior's pull, and under a [`super::gauss_newton::ResidualGate`] each σ_i
//! raised to the error level the model actually leaves on coordinate i). It replaces
//! the paper's gradient Mᵀe (M = A·H or h3 is the sensitivity of the solution's explicit
//! Θ term alone: it leaves out that a changed Θ̂ changes w, hence v and Φ_w, through the
//! controller's feedback).
//!
//! **Nuisance parameters** (`gauss_newton.disturbance`, `gauss_newton.motor_lag`,
//! [`super::nuisance`]): a constant horizontal acceleration d̂ enters the model ODE as a column
//! of Φᵀ that is 1 on x (y) — a column whose filters are driven by a constant, not the state,
//! so its share of w is the closed form G(τ)·d̂ of [`FilterMath::constant_response`], and of ẇ
//! Ġ d̂ + G ḋ̂; a motor lag makes the filters' Φ_w the Φ of what the lagged motors deliver. Both
//! keep w the solution of the extended model's closed loop, whose sensitivity the nuisance
//! pass gives ([`super::nuisance_model`]); n̂ is stepped jointly with Θ̂ on the raw errors.
//!
//! A case supplies only its filter mathematics ([`FilterMath`]): transients, solution,
//! filter right-hand sides, the update regressor and gradient, ẇ, the constant column's
//! response. The state layout is `[l_a (6), l_b (6), h_a (13), h_b (13), Θ̂ (9)]` for both
//! cases, followed under the Gauss–Newton law by S (108, row-major), the prefilter's
//! low-passes and the nuisance parameters' states, if any.

use super::contract::{Build, CaseInfo, Estimator, MAX_THEORY, ModelStart, integrate};
use super::decay::Decay;
use super::gain::AdaptationGain;
use super::nuisance::{DIST, Q};
use super::nuisance_model;
use super::nuisance_state::Nuisance;
use super::sensitivity::{self, DataWeights, Weights};
use super::update_law::UpdateLaw;
use crate::inputs::step::{StepContext, TruthSample};
use crate::model::controller::{Exogenous, Gains, closed_loop};
use crate::model::quadcopter::UpdateRegressor;
use crate::model::quadcopter::{N, NNZ, P, Regressor, Theta};
use std::fmt::Debug;

/// Dimension of the filter state [l_a, l_b, h_a, h_b].
pub const FILTER_DIM: usize = 2 * N + 2 * NNZ;
const TH: usize = FILTER_DIM;
/// Dimension of a filter estimator's state.
pub const DIM: usize = FILTER_DIM + P;
/// Offset of the Gauss–Newton law's sensitivity S.
const SENS: usize = DIM;
/// Dimension of a filter estimator's state under the Gauss–Newton law.
pub const GN_DIM: usize = DIM + sensitivity::DIM;
/// The prefilter's low-pass states (see [`super::gauss_newton::GaussNewton::prefilter`]):
/// of e (6), then of S's rows of w (row-major as S).
const PF: usize = GN_DIM;
const PF_S: usize = PF + N;
/// Dimension under the Gauss–Newton law with the prefilter.
pub const PREFILTER_DIM: usize = PF_S + N * P;
/// States the nuisance parameters add, last in the state ([`super::nuisance_model`]).
const NUIS_DIM: usize = nuisance_model::STATE_DIM;

/// The filter mathematics of an admittance parameterization with `K` decaying transients.
pub trait FilterMath<const K: usize>: Clone + Debug + Send + 'static {
    /// The case's description.
    fn info(&self) -> &'static CaseInfo;
    /// Rates (1/s) of the transients' exponentials, for [`Decay`].
    fn decay_rates(&self) -> [f64; K];
    /// Transient terms T(τ) of the solution and their time derivative, given the
    /// exponentials `e` at τ = t − t0.
    fn transient_from(&self, tau: f64, e: &[f64; K], start: &ModelStart) -> ([f64; N], [f64; N]);
    /// The solution's right-hand side w = T + (filter terms) Θ for filter state `f`.
    fn solution(&self, f: &[f64], tr: &[f64; N], theta: &Theta) -> [f64; N];
    /// The update regressor M whose transpose multiplies the error (A·H or h3).
    fn regressor(&self, f: &[f64]) -> UpdateRegressor;
    /// The update law's gradient Mᵀ e for the output error `e` = q − w.
    fn gradient(&self, f: &[f64], e: &[f64; N]) -> Theta;
    /// The solution's response to a unit constant acceleration on coordinate `row` (a
    /// disturbance, [`super::nuisance`]) and its time derivative at τ = t − t0 given the
    /// exponentials `e`: the filters' response to a column of Φᵀ that is 1 on that row, in
    /// closed form (its input is a constant, not the state).
    fn constant_response(&self, tau: f64, e: &[f64; K], row: usize) -> (f64, f64);
    /// ẇ, the exact time derivative of the solution, given Θ̂ and Θ̂̇.
    fn rate(&self, f: &[f64], trd: &[f64; N], theta: &Theta, theta_dot: &Theta) -> [f64; N];
    /// Filter derivatives driven by (q, q̇) and Φᵀ(q, q̇, u).
    fn filter_rhs(&self, f: &[f64], q: &[f64; N], qd: &[f64; N], phi: &Regressor, df: &mut [f64]);
}

/// A filter estimator (Case 2 or 3) with a state of `D` components ([`DIM`], or [`GN_DIM`]
/// under the Gauss–Newton law).
#[derive(Clone, Debug)]
pub struct FilterEstimator<F: FilterMath<K>, const K: usize, const D: usize = DIM> {
    gains: Gains,
    /// Γ, its schedule, or a least-squares covariance.
    gain: AdaptationGain,
    filter: F,
    start: ModelStart,
    /// The transients' exponentials at the stage times.
    decay: Decay<K>,
    y: [f64; D],
    /// M at the start of the last step (for the excitation monitor).
    regressor: UpdateRegressor,
    /// Weights 1/σ_q of the Gauss–Newton law (S in `y` from [`SENS`]), if it is the law,
    /// with its residual gate.
    gn: Option<DataWeights>,
    /// The Gauss–Newton data weight c² of the current step (tempering; 1 without).
    data_weight: f64,
    /// The prefilter's ω (rad/s), if the law has one (the state then holds its low-passes).
    prefilter: Option<f64>,
    /// The nuisance parameters, if the law estimates any (their states then end the state).
    nuisance: Option<Nuisance>,
}

/// The filter estimator of a case's settings: [`DIM`] states under the paper's law (and
/// every option but Gauss–Newton), [`GN_DIM`] with the Gauss–Newton law's sensitivity.
pub fn build<F: FilterMath<K>, const K: usize>(
    b: &Build,
    gamma: Theta,
    law: &UpdateLaw,
    filter: F,
) -> Box<dyn Estimator> {
    let Some(gn) = law.gauss_newton else {
        return Box::new(build_sized::<F, K, DIM>(b, gamma, law, filter));
    };
    let nuisance = gn.disturbance.is_some() || gn.motor_lag.is_some();
    match (gn.prefilter.is_some(), nuisance) {
        (false, false) => Box::new(build_sized::<F, K, GN_DIM>(b, gamma, law, filter)),
        (true, false) => Box::new(build_sized::<F, K, PREFILTER_DIM>(b, gamma, law, filter)),
        (false, true) => Box::new(build_sized::<F, K, { GN_DIM + NUIS_DIM }>(
            b, gamma, law, filter,
        )),
        (true, true) => Box::new(build_sized::<F, K, { PREFILTER_DIM + NUIS_DIM }>(
            b, gamma, law, filter,
        )),
    }
}

/// The estimator with a state of `D` components, which must hold the law's sensitivity (see
/// [`build`]); under a Gauss–Newton law with its weights 1/σ_q.
fn build_sized<F: FilterMath<K>, const K: usize, const D: usize>(
    b: &Build,
    gamma: Theta,
    law: &UpdateLaw,
    filter: F,
) -> FilterEstimator<F, K, D> {
    let start = b.start(filter.info().measures_velocity);
    let mut e = FilterEstimator::<F, K, D>::new(
        b.dt,
        b.gains.clone(),
        gamma,
        law.clone(),
        filter,
        b.theta0,
        &start,
    );
    if let Some(gn) = &law.gauss_newton {
        e.gn = Some(DataWeights::new(
            Weights::new(&b.noise_std, false),
            gn.residual_gate,
            gn.covariance_reset,
        ));
        e.prefilter = gn.prefilter;
        if gn.disturbance.is_some() || gn.motor_lag.is_some() {
            e.nuisance = Nuisance::new(gn, b.dt, 0.0, &mut e.y[D - NUIS_DIM..]);
        }
    }
    e
}

impl<F: FilterMath<K>, const K: usize, const D: usize> FilterEstimator<F, K, D> {
    /// Starts the model at `start` (the q(t0), q̇(t0) of the solution) with estimates
    /// `theta0`, for steps of `h` seconds. Under a Gauss–Newton law P(0) comes from
    /// `theta0` (the prior); `D` must then be [`GN_DIM`] and the weights set (see [`build`]).
    pub fn new(
        h: f64,
        gains: Gains,
        gamma: Theta,
        law: UpdateLaw,
        filter: F,
        theta0: Theta,
        start: &ModelStart,
    ) -> Self {
        let mut y = [0.0; D];
        y[TH..TH + P].copy_from_slice(&theta0);
        let mut gain = AdaptationGain::with_prior(gamma, law, &theta0);
        gain.limit_stiffness(&gains, h, theta0[0]);
        Self {
            gains,
            gain,
            decay: Decay::new(filter.decay_rates(), h),
            filter,
            start: *start,
            y,
            regressor: [0.0; NNZ],
            gn: None,
            data_weight: 1.0,
            prefilter: None,
            nuisance: None,
        }
    }

    /// The filters.
    pub fn filter(&self) -> &F {
        &self.filter
    }

    /// A lagged model's motors at its first step: ū the command then
    /// ([`Nuisance::start`]), at the model's (w, ẇ).
    fn prime(&mut self, ctx: &StepContext) {
        if self.nuisance.is_none() {
            return;
        }
        let (w, wd, th) = (self.output(), self.velocity(), self.theta_hat());
        let Some(n) = &mut self.nuisance else { return };
        let (head, tail) = self.y.split_at_mut(D - NUIS_DIM);
        let s = &head[SENS..SENS + sensitivity::DIM];
        n.start(&self.gains, &th, (&w, &wd), ctx.exo(0), s, tail);
    }

    /// The disturbance's share of w and ẇ at τ (`dn` its rate, 0 for ẇ with d̂ held):
    /// Σ_i G_i(τ) d̂_i and Σ_i (Ġ_i d̂_i + G_i ḋ̂_i) ([`FilterMath::constant_response`]).
    #[inline(always)]
    fn disturbance_share(
        &self,
        tau: f64,
        decay: &[f64; K],
        y: &[f64],
        dn: &[f64; Q],
    ) -> [[f64; N]; 2] {
        let mut out = [[0.0; N]; 2];
        if self.nuisance.is_some_and(|n| n.ext.disturbance) {
            let d = &y[D - NUIS_DIM + nuisance_model::VALUES..];
            for i in 0..DIST {
                let (g, gd) = self.filter.constant_response(tau, decay, i);
                out[0][i] = g * d[i];
                out[1][i] = gd * d[i] + g * dn[i];
            }
        }
        out
    }

    /// Θ̂'s gradient: Σ_i S_iᵀ e_i/σ_i² through the prefilter if any (its low-passes'
    /// derivatives into `dy`), the law's prior pull included.
    #[inline(always)]
    fn theta_gradient(
        &self,
        wt: &DataWeights,
        y: &[f64; D],
        e: &[f64; N],
        dy: &mut [f64; D],
    ) -> Theta {
        let th: &Theta = y[TH..TH + P].try_into().unwrap();
        let s = &y[SENS..SENS + sensitivity::DIM];
        let data = match self.prefilter {
            Some(omega) => {
                let (mut ehp, mut shp) = ([0.0; N], [0.0; sensitivity::DIM]);
                let (lp, dlp) = (&y[PF..PF + N], &mut dy[PF..PF + N]);
                sensitivity::high_pass(omega, 1, e, lp, dlp, &mut ehp);
                let (lp, dlp) = (&y[PF_S..], &mut dy[PF_S..]);
                sensitivity::high_pass(omega, P, &s[..N * P], lp, dlp, &mut shp[..N * P]);
                sensitivity::gradient(&shp, &ehp, &[0.0; N], &wt.now)
            }
            None => sensitivity::gradient(s, e, &[0.0; N], &wt.now),
        };
        self.gain.gauss_newton_gradient(data, self.data_weight, th)
    }

    #[inline(always)]
    fn rhs(
        &self,
        tau: f64,
        decay: &[f64; K],
        y: &[f64; D],
        mq: &[f64; N],
        exo: &Exogenous,
        dy: &mut [f64; D],
    ) -> UpdateRegressor {
        let fl = &self.filter;
        let th: &Theta = y[TH..TH + P].try_into().unwrap();
        let (tr, trd) = fl.transient_from(tau, decay, &self.start);
        let mut w = fl.solution(y, &tr, th);
        let [dw, _] = self.disturbance_share(tau, decay, y, &[0.0; Q]);
        for i in 0..DIST {
            w[i] += dw[i];
        }
        let e: [f64; N] = core::array::from_fn(|i| mq[i] - w[i]);
        let m = fl.regressor(y);
        let mut grad = match &self.gn {
            Some(wt) => self.theta_gradient(wt, y, &e, dy),
            None => fl.gradient(y, &e),
        };
        // Under nuisance parameters, the joint step with n̂ (on the raw errors).
        let mut dn = [0.0; Q];
        if let (Some(n), Some(wt)) = (&self.nuisance, &self.gn) {
            let tail = &y[D - NUIS_DIM..];
            let gn = n.gradient(
                (&e, &[0.0; N]),
                &[0.0; 2 * N],
                (&wt.now, self.data_weight),
                tail,
            );
            let (g2, step) = n.law.joint_step(&grad, &gn);
            grad = g2;
            if !self.gain.is_holding() {
                dn = step;
            }
            dy[D - NUIS_DIM + nuisance_model::VALUES..][..Q].copy_from_slice(&dn);
        }
        let thd = self.gain.apply(&grad, &m, exo.t);
        let mut wd = fl.rate(y, &trd, th, &thd);
        let [_, dwd] = self.disturbance_share(tau, decay, y, &dn);
        for i in 0..DIST {
            wd[i] += dwd[i];
        }
        // With the exact sensitivity, one dual-number pass gives the closed loop and Ṡ.
        let cl = match (&self.gn, &self.nuisance) {
            (Some(_), Some(n)) => {
                let (head, dtail) = dy.split_at_mut(D - NUIS_DIM);
                let (s, tail) = (&y[SENS..SENS + sensitivity::DIM], &y[D - NUIS_DIM..]);
                let ds = &mut head[SENS..SENS + sensitivity::DIM];
                nuisance_model::derivative_along(
                    &self.gains,
                    th,
                    (&w, &wd),
                    exo,
                    &n.ext,
                    (s, tail),
                    (ds, dtail),
                )
            }
            (Some(_), None) => {
                let (s, ds) = (&y[SENS..SENS + sensitivity::DIM], &mut dy[SENS..]);
                sensitivity::derivative_along(&self.gains, th, (&w, &wd), exo, s, ds)
            }
            _ => closed_loop(&self.gains, th, &w, &wd, exo),
        };
        fl.filter_rhs(y, &w, &wd, &cl.phi, dy);
        dy[TH..TH + P].copy_from_slice(&thd);
        m
    }
}

impl<F: FilterMath<K>, const K: usize, const D: usize> Estimator for FilterEstimator<F, K, D> {
    fn info(&self) -> &'static CaseInfo {
        self.filter.info()
    }

    /// One joint RK4 step (of the `h` given at construction).
    fn step(&mut self, h: f64, ctx: &StepContext) {
        let tau0 = self.decay.tau();
        if self.gn.as_ref().is_some_and(DataWeights::gated) {
            let (mq, _) = ctx.measured(0);
            let w = self.output();
            // The gate and the reset watch the raw errors, not the prefiltered ones: what the
            // prefilter removes is also what the model misses.
            let e: [f64; N] = core::array::from_fn(|i| mq[i] - w[i]);
            let t = ctx.exo(0).t;
            if self
                .gn
                .as_mut()
                .is_some_and(|wt| wt.observe(&e, &[0.0; N], h, t))
            {
                self.gain.reset_covariance();
                if let Some(n) = &mut self.nuisance {
                    n.law.reset_cross();
                }
            }
        }
        self.prime(ctx);
        if let (Some(wt), Some(gn)) = (&self.gn, self.gain.law().gauss_newton) {
            self.data_weight =
                sensitivity::data_weight(ctx.exo(0).t, h, gn.tempering, gn.tempering_power);
            // The step's information first (from S at its start), so that the update over
            // the step uses the covariance that includes it (see [`super::gauss_newton::GaussNewton`]).
            let s = &self.y[SENS..SENS + sensitivity::DIM];
            let mut mm = match self.prefilter {
                Some(_) => {
                    let lp = &self.y[PF_S..PF_S + N * P];
                    let mut shp = [0.0; sensitivity::DIM];
                    for j in 0..N * P {
                        shp[j] = s[j] - lp[j];
                    }
                    sensitivity::columns::<N>(&shp, &wt.now)
                }
                None => sensitivity::columns::<N>(s, &wt.now),
            };
            if self.data_weight != 1.0 {
                mm *= self.data_weight.sqrt();
            }
            self.gain.after_step_gauss_newton(&mm, h);
            if let Some(n) = &mut self.nuisance {
                let sn = nuisance_model::output_sensitivity(&self.y[D - NUIS_DIM..]);
                let p = self.gain.covariance();
                let rows = super::nuisance::law_rows(sn, &[0.0; 2 * N]);
                n.law
                    .accumulate(&rows, &mm, (&wt.now, self.data_weight), h, p);
            }
        }
        let (mut y, m0) = integrate(&self.y, h, |k, yk, dy| {
            let (mq, _) = ctx.measured(k);
            let tau = tau0 + crate::model::integrator::STAGE_OFFSET[k] * h;
            self.rhs(tau, &self.decay.stage(k), yk, &mq, ctx.exo(k), dy)
        });
        match &self.gn {
            Some(_) => self.gain.project(&mut y[TH..TH + P]),
            None => self.gain.finish(&mut y[TH..TH + P], &m0, h),
        }
        if let Some(n) = &self.nuisance {
            n.project(&mut y[D - NUIS_DIM..]);
        }
        self.y = y;
        self.regressor = m0;
        self.decay.advance();
    }

    /// w, the right-hand side of the solution (with the disturbance's share, if any).
    fn output(&self) -> [f64; N] {
        let (tau, now) = (self.decay.tau(), self.decay.now());
        let (tr, _) = self.filter.transient_from(tau, now, &self.start);
        let mut w = self.filter.solution(&self.y, &tr, &self.theta_hat());
        let [dw, _] = self.disturbance_share(tau, now, &self.y, &[0.0; Q]);
        for i in 0..DIST {
            w[i] += dw[i];
        }
        w
    }

    fn theta_hat(&self) -> Theta {
        self.y[TH..TH + P].try_into().unwrap()
    }

    fn velocity(&self) -> [f64; N] {
        let (tau, now) = (self.decay.tau(), self.decay.now());
        let (_, trd) = self.filter.transient_from(tau, now, &self.start);
        let mut wd = self
            .filter
            .rate(&self.y, &trd, &self.theta_hat(), &[0.0; P]);
        let [_, dwd] = self.disturbance_share(tau, now, &self.y, &[0.0; Q]);
        for i in 0..DIST {
            wd[i] += dwd[i];
        }
        wd
    }

    /// √diag of the joint covariance's Θ block under nuisance parameters (P + K S⁻¹ Kᵀ), of P
    /// otherwise.
    fn theta_sd(&self) -> Option<Theta> {
        let p = self.gain.covariance().filter(|_| self.gn.is_some())?;
        let added = self
            .nuisance
            .map_or([0.0; P], |n| n.law.theta_variance_added());
        Some(core::array::from_fn(|k| {
            (p[k][k] + added[k]).max(0.0).sqrt()
        }))
    }

    fn disturbance(&self) -> Option<super::contract::DisturbanceEstimate> {
        self.nuisance?.disturbance(&self.y[D - NUIS_DIM..])
    }

    fn motor_lag(&self) -> Option<super::contract::MotorLagEstimate> {
        self.nuisance?.motor_lag(&self.y[D - NUIS_DIM..])
    }

    fn update_law(&self) -> Option<(&AdaptationGain, &UpdateRegressor)> {
        Some((&self.gain, &self.regressor))
    }

    fn state(&self) -> &[f64] {
        &self.y
    }

    /// W of (23) against the true Θ (½Θ̃ᵀP⁻¹Θ̃ under least squares).
    fn theory(&self, s: &TruthSample, out: &mut [Option<f64>; MAX_THEORY]) {
        out[0] = Some(self.gain.lyapunov_term(&s.theta, &self.theta_hat(), s.t));
    }

    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }
    fn hold_estimates(&mut self) {
        self.gain.hold();
    }
}
