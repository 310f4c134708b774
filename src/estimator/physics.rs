//! Case 1: CLOE with the physics parameterization (Section II).
//!
//! Estimated model (2): ẅ = Φ_wᵀ Θ̂ with Φ_w = Φ(w, ẇ, v), v = K f(q^d − w) + η.
//! Update law (5): Θ̂̇ = Γ Φ_w (e + ė), e = q − w, with q and q̇ measured (full state).
//! Optionally (`law.high_pass_angles = ω`, beyond the paper) the angle rows of the error
//! e + ė and of Φ_w enter the update through the high-pass s/(s + ω), removing the slow
//! components that the attitude loop cancels anyway.
//! State layout: `[w (6), ẇ (6), Θ̂ (9), low-passed angle rows (9)]`.

use super::{Gain, ModelStart, StepContext, UpdateLaw, UpdateRegressor, integrate};
use crate::controller::{Gains, closed_loop};
use crate::quadcopter::{N, NNZ, P, Theta, sparse_apply_transpose};

const W: usize = 0;
const WD: usize = N;
const TH: usize = 2 * N;
/// Low-pass states of the angle rows: e + ė of φ, θ, ψ, then the 6 regressor entries of
/// those rows (indices 7…12 of Φᵀ's nonzeros).
const LP: usize = 2 * N + P;
/// First nonzero of Φᵀ in an angle row.
const ANGLE_NZ: usize = 7;
/// Dimension of the Case 1 state.
pub const DIM: usize = 2 * N + P + 3 + (NNZ - ANGLE_NZ);

/// Case 1 estimator.
#[derive(Clone, Debug)]
pub struct Physics {
    gains: Gains,
    /// Diagonal of Γ (eq. 5); zero entries freeze a parameter.
    /// Γ, its schedule, or a least-squares covariance (eq. 5's Γ).
    pub(crate) gain: Gain,
    y: [f64; DIM],
    /// Φ_w at the start of the last step (for the excitation monitor).
    pub(crate) regressor: UpdateRegressor,
    /// ẅ at the start of the last step (for the Theorem 1 monitor).
    pub(crate) accel: [f64; N],
}

impl Physics {
    /// Starts the model at `start` with estimates `theta0`.
    pub fn new(
        gains: Gains,
        gamma: Theta,
        law: UpdateLaw,
        theta0: Theta,
        start: &ModelStart,
    ) -> Self {
        let mut y = [0.0; DIM];
        y[W..W + N].copy_from_slice(&start.q0);
        y[WD..WD + N].copy_from_slice(&start.qd0);
        y[TH..TH + P].copy_from_slice(&theta0);
        Self {
            gains,
            gain: Gain::new(gamma, law),
            y,
            regressor: [0.0; NNZ],
            accel: [0.0; N],
        }
    }

    /// Time derivative of the state given the measured q, q̇ (eq. 2 and 5).
    #[inline]
    fn rhs(
        &self,
        y: &[f64; DIM],
        mq: &[f64; N],
        mqd: &[f64; N],
        exo: &crate::controller::Exogenous,
        dy: &mut [f64; DIM],
    ) -> UpdateRegressor {
        let w: &[f64; N] = y[W..W + N].try_into().unwrap();
        let wd: &[f64; N] = y[WD..WD + N].try_into().unwrap();
        let th: &Theta = y[TH..TH + P].try_into().unwrap();
        let cl = closed_loop(&self.gains, th, w, wd, exo);
        let mut s = [0.0; N];
        for i in 0..N {
            dy[W + i] = wd[i];
            dy[WD + i] = cl.accel[i];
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
            dy[LP..].fill(0.0);
        }
        let g = sparse_apply_transpose(&m, &s);
        let thd = self.gain.apply(&g, &m, exo.t);
        dy[TH..TH + P].copy_from_slice(&thd);
        cl.phi.0
    }

    /// One joint RK4 step.
    pub fn step(&mut self, h: f64, ctx: &StepContext) {
        let mut a0 = [0.0; N];
        let (mut y, m0) = integrate(&self.y, h, |k, yk, dy| {
            let (mq, mqd) = ctx.measured(k);
            let m = self.rhs(yk, &mq, &mqd, ctx.exo(k), dy);
            if k == 0 {
                a0.copy_from_slice(&dy[WD..WD + N]);
            }
            m
        });
        self.gain.finish(&mut y[TH..TH + P], &m0, h);
        self.y = y;
        self.regressor = m0;
        self.accel = a0;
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
