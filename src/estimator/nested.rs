//! Case 3: CLOE with the nested admittance parameterization (Section IV).
//!
//! With K_a = Λ², B_a = 2Λ (24), Theorem 4 writes the solution of (1) as (27):
//!
//! ```text
//! q(t) = (I + Λτ)e^{−Λτ} q(t0) + τ e^{−Λτ} q̇(t0) + l3 + h3 Θ,
//! l̇3 = −Λ l3 + l4,  l̇4 = −Λ l4 + B_a q̇ + K_a q,  ḣ3 = −Λ h3 + h4,  ḣ4 = −Λ h4 + Φᵀ   (26)
//! ```
//!
//! **Choice (paper silent): how w is formed**, as in Case 2: w is the right-hand side of (27)
//! with the filters driven by (w, ẇ, Φ_w), and
//! `ẇ = Ṫ + (−Λ l3 + l4) + (−Λ h3 + h4)Θ̂ + h3 Θ̂̇`, explicit in the state.
//! Update law (28): Θ̂̇ = Γ h3ᵀ e.
//! State layout: `[l3 (6), l4 (6), h3 (13), h4 (13), Θ̂ (9)]`.

use super::{Decay, Gain, ModelStart, StepContext, UpdateLaw, UpdateRegressor, integrate};
use crate::controller::{Exogenous, Gains, closed_loop};
use crate::quadcopter::{N, NNZ, P, ROW, Regressor, Theta, sparse_apply, sparse_apply_transpose};

const L3: usize = 0;
const L4: usize = N;
const H3: usize = 2 * N;
const H4: usize = 2 * N + NNZ;
/// Dimension of the filter state [l3, l4, h3, h4].
pub const FILTER_DIM: usize = 2 * N + 2 * NNZ;
const TH: usize = FILTER_DIM;
/// Dimension of the Case 3 state.
pub const DIM: usize = FILTER_DIM + P;

/// The nested filters of Theorem 4 for a diagonal Λ > 0.
#[derive(Clone, Debug, PartialEq)]
pub struct NestedFilter {
    lam: [f64; N],
}

impl NestedFilter {
    /// Filters for the diagonal of Λ.
    pub fn new(lam: [f64; N]) -> Self {
        Self { lam }
    }

    /// Transient terms of (27) and their derivative at τ = t − t0.
    pub fn transient(&self, tau: f64, start: &ModelStart) -> ([f64; N], [f64; N]) {
        let e = self.lam.map(|l| libm::exp(-l * tau));
        self.transient_from(tau, &e, start)
    }

    /// Λ's diagonal (rates of [`Decay`]).
    pub fn decay_rates(&self) -> [f64; N] {
        self.lam
    }

    /// Transient terms of (27) and their derivative at τ given `e` = e^{−Λτ}.
    pub fn transient_from(
        &self,
        tau: f64,
        e: &[f64; N],
        start: &ModelStart,
    ) -> ([f64; N], [f64; N]) {
        let mut tr = [0.0; N];
        let mut trd = [0.0; N];
        for i in 0..N {
            let l = self.lam[i];
            let e = e[i];
            tr[i] = (1.0 + l * tau) * e * start.q0[i] + tau * e * start.qd0[i];
            trd[i] = -l * l * tau * e * start.q0[i] + (1.0 - l * tau) * e * start.qd0[i];
        }
        (tr, trd)
    }

    /// h3 (13 nonzeros).
    #[inline]
    pub fn h3<'a>(&self, f: &'a [f64]) -> &'a [f64; NNZ] {
        f[H3..H3 + NNZ].try_into().unwrap()
    }

    /// The right-hand side of (27): T + l3 + h3 Θ.
    pub fn solution(&self, f: &[f64], tr: &[f64; N], theta: &Theta) -> [f64; N] {
        let ht = sparse_apply(self.h3(f), theta);
        let mut w = [0.0; N];
        for i in 0..N {
            w[i] = tr[i] + f[L3 + i] + ht[i];
        }
        w
    }

    /// Filter derivatives (26a–d) driven by (q, q̇) and Φᵀ(q, q̇, u).
    #[inline]
    pub fn filter_rhs(
        &self,
        f: &[f64],
        q: &[f64; N],
        qd: &[f64; N],
        phi: &Regressor,
        df: &mut [f64],
    ) {
        for i in 0..N {
            let l = self.lam[i];
            df[L3 + i] = -l * f[L3 + i] + f[L4 + i];
            df[L4 + i] = -l * f[L4 + i] + 2.0 * l * qd[i] + l * l * q[i];
        }
        for k in 0..NNZ {
            let l = self.lam[ROW[k]];
            df[H3 + k] = -l * f[H3 + k] + f[H4 + k];
            df[H4 + k] = -l * f[H4 + k] + phi.0[k];
        }
    }
}

/// Case 3 estimator.
#[derive(Clone, Debug)]
pub struct Nested {
    gains: Gains,
    /// Γ, its schedule, or a least-squares covariance (eq. 28's Γ).
    pub(crate) gain: Gain,
    filter: NestedFilter,
    start: ModelStart,
    /// e^{−Λτ} at the stage times.
    decay: Decay<N>,
    y: [f64; DIM],
    /// h3 at the start of the last step (for the excitation monitor).
    pub(crate) regressor: UpdateRegressor,
}

impl Nested {
    /// Starts the model at `start` (the q(t0), q̇(t0) of (27)) with estimates `theta0`, for
    /// steps of `h` seconds.
    pub fn new(
        h: f64,
        gains: Gains,
        gamma: Theta,
        law: UpdateLaw,
        lam: [f64; N],
        theta0: Theta,
        start: &ModelStart,
    ) -> Self {
        let mut y = [0.0; DIM];
        y[TH..TH + P].copy_from_slice(&theta0);
        Self {
            gains,
            gain: Gain::new(gamma, law),
            filter: NestedFilter::new(lam),
            start: *start,
            decay: Decay::new(lam, h),
            y,
            regressor: [0.0; NNZ],
        }
    }

    #[inline]
    fn rhs(
        &self,
        tau: f64,
        decay: &[f64; N],
        y: &[f64; DIM],
        mq: &[f64; N],
        exo: &Exogenous,
        dy: &mut [f64; DIM],
    ) -> UpdateRegressor {
        let fl = &self.filter;
        let th: &Theta = y[TH..TH + P].try_into().unwrap();
        let (tr, trd) = fl.transient_from(tau, decay, &self.start);
        let h3 = fl.h3(y);
        let w = fl.solution(y, &tr, th);
        // Update law (28): Θ̂̇ = Γ h3ᵀ e.
        let mut e = [0.0; N];
        for i in 0..N {
            e[i] = mq[i] - w[i];
        }
        let grad = sparse_apply_transpose(h3, &e);
        let thd = self.gain.apply(&grad, h3, exo.t);
        // ẇ, exact derivative of (27).
        let mut h3d = [0.0; NNZ];
        for k in 0..NNZ {
            h3d[k] = -fl.lam[ROW[k]] * y[H3 + k] + y[H4 + k];
        }
        let hd_th = sparse_apply(&h3d, th);
        let h_thd = sparse_apply(h3, &thd);
        let mut wd = [0.0; N];
        for i in 0..N {
            wd[i] = trd[i] - fl.lam[i] * y[L3 + i] + y[L4 + i] + hd_th[i] + h_thd[i];
        }
        let cl = closed_loop(&self.gains, th, &w, &wd, exo);
        fl.filter_rhs(y, &w, &wd, &cl.phi, dy);
        dy[TH..TH + P].copy_from_slice(&thd);
        *h3
    }

    /// One joint RK4 step.
    pub fn step(&mut self, h: f64, ctx: &StepContext) {
        let tau0 = self.decay.tau();
        let (mut y, m0) = integrate(&self.y, h, |k, yk, dy| {
            let (mq, _) = ctx.measured(k);
            let tau = tau0 + crate::integrator::STAGE_OFFSET[k] * h;
            self.rhs(tau, &self.decay.stage(k), yk, &mq, ctx.exo(k), dy)
        });
        self.gain.finish(&mut y[TH..TH + P], &m0, h);
        self.y = y;
        self.regressor = m0;
        self.decay.advance();
    }

    /// w, the right-hand side of (27).
    pub fn output(&self) -> [f64; N] {
        let (tr, _) = self
            .filter
            .transient_from(self.decay.tau(), self.decay.now(), &self.start);
        self.filter.solution(&self.y, &tr, &self.theta_hat())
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
