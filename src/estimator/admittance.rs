//! Case 2: CLOE with the admittance parameterization (Section III).
//!
//! With K_a = Λ1Λ2, B_a = Λ1 + Λ2 (14) and A = (Λ2 − Λ1)⁻¹, Theorem 2 writes the solution of
//! (1) as (18):
//!
//! ```text
//! q(t) = A(e^{−Λ1τ} − e^{−Λ2τ}) q̇(t0) + A(Λ2 e^{−Λ1τ} − Λ1 e^{−Λ2τ}) q(t0) + A L + A H Θ,
//! l̇_i = −Λ_i l_i + B_a q̇ + K_a q,   ḣ_i = −Λ_i h_i + Φᵀ,   L = l1 − l2,  H = h1 − h2   (17)
//! ```
//!
//! with τ = t − t0. Λ1, Λ2 are diagonal (as in Table I), so every filter keeps the sparsity
//! pattern of Φᵀ and is stored by its 13 nonzeros.
//!
//! **Choice (paper silent): how w is formed.** (20) has w on both sides. We take w(t) to be
//! the right-hand side of (20), with the filters driven by the model's own (w, ẇ) and
//! Φ_w = Φ(w, ẇ, v), and ẇ its exact time derivative. Because the filter inputs cancel in
//! l̇1 − l̇2 and ḣ1 − ḣ2, that derivative is explicit:
//! `ẇ = Ṫ + A(−Λ1 l1 + Λ2 l2) + A(−Λ1 h1 + Λ2 h2)Θ̂ + A H Θ̂̇` — no algebraic loop. With Θ̂
//! frozen this w is exactly the solution of the model ODE (2) (tested against the plant).
//! Update law (22): Θ̂̇ = Γ Hᵀ A e with e = q − w (positions and angles only).
//! State layout: `[l1 (6), l2 (6), h1 (13), h2 (13), Θ̂ (9)]`.

use super::{Decay, Gain, ModelStart, StepContext, UpdateLaw, UpdateRegressor, integrate};
use crate::controller::{Exogenous, Gains, closed_loop};
use crate::quadcopter::{N, NNZ, P, ROW, Regressor, Theta, sparse_apply, sparse_apply_transpose};

const L1: usize = 0;
const L2: usize = N;
const H1: usize = 2 * N;
const H2: usize = 2 * N + NNZ;
/// Dimension of the filter state [l1, l2, h1, h2].
pub const FILTER_DIM: usize = 2 * N + 2 * NNZ;
const TH: usize = FILTER_DIM;
/// Dimension of the Case 2 state.
pub const DIM: usize = FILTER_DIM + P;

/// The admittance filters of Theorem 2 for diagonal Λ1 ≠ Λ2.
#[derive(Clone, Debug, PartialEq)]
pub struct AdmittanceFilter {
    lam1: [f64; N],
    lam2: [f64; N],
    /// Diagonal of A = (Λ2 − Λ1)⁻¹.
    a: [f64; N],
    ka: [f64; N],
    ba: [f64; N],
}

impl AdmittanceFilter {
    /// Filters for the diagonals of Λ1 and Λ2 (positive, pairwise different; validated by the
    /// scenario).
    pub fn new(lam1: [f64; N], lam2: [f64; N]) -> Self {
        let mut a = [0.0; N];
        let mut ka = [0.0; N];
        let mut ba = [0.0; N];
        for i in 0..N {
            a[i] = 1.0 / (lam2[i] - lam1[i]);
            ka[i] = lam1[i] * lam2[i];
            ba[i] = lam1[i] + lam2[i];
        }
        Self {
            lam1,
            lam2,
            a,
            ka,
            ba,
        }
    }

    /// Transient terms of (18) and their time derivative at τ = t − t0.
    pub fn transient(&self, tau: f64, start: &ModelStart) -> ([f64; N], [f64; N]) {
        let e = self.decay_rates().map(|l| libm::exp(-l * tau));
        self.transient_from(&e, start)
    }

    /// Λ1 and Λ2 diagonals as one array [λ1 (6), λ2 (6)] (rates of [`Decay`]).
    pub fn decay_rates(&self) -> [f64; 2 * N] {
        core::array::from_fn(|i| {
            if i < N {
                self.lam1[i]
            } else {
                self.lam2[i - N]
            }
        })
    }

    /// Transient terms of (18) and their derivative given `e` = [e^{−Λ1τ}, e^{−Λ2τ}].
    pub fn transient_from(&self, e: &[f64; 2 * N], start: &ModelStart) -> ([f64; N], [f64; N]) {
        let mut tr = [0.0; N];
        let mut trd = [0.0; N];
        for i in 0..N {
            let (l1, l2, a) = (self.lam1[i], self.lam2[i], self.a[i]);
            let (e1, e2) = (e[i], e[N + i]);
            tr[i] = a * (l2 * e1 - l1 * e2) * start.q0[i] + a * (e1 - e2) * start.qd0[i];
            trd[i] = a * l1 * l2 * (e2 - e1) * start.q0[i] + a * (l2 * e2 - l1 * e1) * start.qd0[i];
        }
        (tr, trd)
    }

    /// The right-hand side of (18)/(20): T + A L + A H Θ.
    pub fn solution(&self, f: &[f64], tr: &[f64; N], theta: &Theta) -> [f64; N] {
        let h = self.h_matrix(f);
        let ht = sparse_apply(&h, theta);
        let mut w = [0.0; N];
        for i in 0..N {
            w[i] = tr[i] + self.a[i] * (f[L1 + i] - f[L2 + i] + ht[i]);
        }
        w
    }

    /// H = h1 − h2 (13 nonzeros).
    #[inline]
    pub fn h_matrix(&self, f: &[f64]) -> [f64; NNZ] {
        let mut h = [0.0; NNZ];
        for k in 0..NNZ {
            h[k] = f[H1 + k] - f[H2 + k];
        }
        h
    }

    /// Filter derivatives (17a, 17b) driven by (q, q̇) and Φᵀ(q, q̇, u).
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
            let input = self.ba[i] * qd[i] + self.ka[i] * q[i];
            df[L1 + i] = -self.lam1[i] * f[L1 + i] + input;
            df[L2 + i] = -self.lam2[i] * f[L2 + i] + input;
        }
        for k in 0..NNZ {
            let r = ROW[k];
            df[H1 + k] = -self.lam1[r] * f[H1 + k] + phi.0[k];
            df[H2 + k] = -self.lam2[r] * f[H2 + k] + phi.0[k];
        }
    }

    /// Diagonal of A.
    pub fn a(&self) -> &[f64; N] {
        &self.a
    }
}

/// Case 2 estimator.
#[derive(Clone, Debug)]
pub struct Admittance {
    gains: Gains,
    /// Γ, its schedule, or a least-squares covariance (eq. 22's Γ).
    pub(crate) gain: Gain,
    filter: AdmittanceFilter,
    start: ModelStart,
    /// e^{−Λ1 τ}, e^{−Λ2 τ} at the stage times.
    decay: Decay<{ 2 * N }>,
    y: [f64; DIM],
    /// A·H at the start of the last step (for the excitation monitor).
    pub(crate) regressor: UpdateRegressor,
}

impl Admittance {
    /// Starts the model at `start` (the q(t0), q̇(t0) of (20)) with estimates `theta0`, for
    /// steps of `h` seconds.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        h: f64,
        gains: Gains,
        gamma: Theta,
        law: UpdateLaw,
        lam1: [f64; N],
        lam2: [f64; N],
        theta0: Theta,
        start: &ModelStart,
    ) -> Self {
        let mut y = [0.0; DIM];
        y[TH..TH + P].copy_from_slice(&theta0);
        let filter = AdmittanceFilter::new(lam1, lam2);
        Self {
            gains,
            gain: Gain::new(gamma, law),
            decay: Decay::new(filter.decay_rates(), h),
            filter,
            start: *start,
            y,
            regressor: [0.0; NNZ],
        }
    }

    #[inline]
    fn rhs(
        &self,
        decay: &[f64; 2 * N],
        y: &[f64; DIM],
        mq: &[f64; N],
        exo: &Exogenous,
        dy: &mut [f64; DIM],
    ) -> UpdateRegressor {
        let fl = &self.filter;
        let th: &Theta = y[TH..TH + P].try_into().unwrap();
        let (tr, trd) = fl.transient_from(decay, &self.start);
        let h = fl.h_matrix(y);
        let w = fl.solution(y, &tr, th);
        // Update law (22): Θ̂̇ = Γ Hᵀ A e.
        let mut ae = [0.0; N];
        for i in 0..N {
            ae[i] = fl.a[i] * (mq[i] - w[i]);
        }
        let grad = sparse_apply_transpose(&h, &ae);
        let m: UpdateRegressor = core::array::from_fn(|k| fl.a[ROW[k]] * h[k]);
        let thd = self.gain.apply(&grad, &m, exo.t);
        // ẇ, exact derivative of (20).
        let mut hd = [0.0; NNZ];
        for k in 0..NNZ {
            let r = ROW[k];
            hd[k] = -fl.lam1[r] * y[H1 + k] + fl.lam2[r] * y[H2 + k];
        }
        let hd_th = sparse_apply(&hd, th);
        let h_thd = sparse_apply(&h, &thd);
        let mut wd = [0.0; N];
        for i in 0..N {
            let ld = -fl.lam1[i] * y[L1 + i] + fl.lam2[i] * y[L2 + i];
            wd[i] = trd[i] + fl.a[i] * (ld + hd_th[i] + h_thd[i]);
        }
        let cl = closed_loop(&self.gains, th, &w, &wd, exo);
        fl.filter_rhs(y, &w, &wd, &cl.phi, dy);
        dy[TH..TH + P].copy_from_slice(&thd);
        m
    }

    /// One joint RK4 step (of the `h` given at construction).
    pub fn step(&mut self, h: f64, ctx: &StepContext) {
        let (mut y, m0) = integrate(&self.y, h, |k, yk, dy| {
            let (mq, _) = ctx.measured(k);
            self.rhs(&self.decay.stage(k), yk, &mq, ctx.exo(k), dy)
        });
        self.gain.finish(&mut y[TH..TH + P], &m0, h);
        self.y = y;
        self.regressor = m0;
        self.decay.advance();
    }

    /// w, the right-hand side of (20).
    pub fn output(&self) -> [f64; N] {
        let (tr, _) = self.filter.transient_from(self.decay.now(), &self.start);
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
