//! The exact output sensitivity of an estimated model, for the Gauss–Newton laws
//! ([`super::GaussNewton`] with [`super::Sensitivity::Exact`]).
//!
//! Every CLOE model is, with Θ̂ held, the closed loop ẅ = Φ(w, ẇ, v)ᵀ Θ̂ with
//! v = K f(q^d − w) + η (eq. 2; Cases 2/3 form the same solution through their filters,
//! see [`super::filter`]). Its sensitivity S = ∂[w, ẇ]/∂Θ̂ (12×9) obeys the variational
//! equation
//!
//! ```text
//! Ṡ_w = S_ẇ,   Ṡ_ẇ = (∂ẅ/∂[w, ẇ]) S + ∂ẅ/∂Θ̂,   S(t0) = 0,
//! ```
//!
//! with the closed loop's Jacobian by forward-mode dual numbers ([`crate::ad`]), the
//! controller's dependence on Θ̂ included. It is integrated by the same RK4 step as the
//! model, stored row-major (`S[i][p]` at `i·P + p`, rows w then ẇ) inside the estimator's
//! state. The Gauss–Newton gradient is Σ_i S_iᵀ e_i/σ_i² over the measured coordinates and
//! the information added per step is h·Σ_i S_iᵀ S_i/σ_i².

use crate::ad::JAC_INPUTS;
use crate::quadcopter::{N, P, Theta};

/// Number of state components of S (12×9).
pub const DIM: usize = 2 * N * P;

/// Weights 1/σ of the measured coordinates: positions and angles, and their rates if
/// measured. σ is floored at [`super::SIGMA_FLOOR`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// 1/σ_q.
    pub q: [f64; N],
    /// 1/σ_q̇, if the case measures q̇.
    pub qd: Option<[f64; N]>,
}

impl Weights {
    /// From the sensors' σ on q and q̇ (`velocity`: whether q̇ is measured).
    pub fn new(noise_std: &([f64; N], [f64; N]), velocity: bool) -> Self {
        let w = |s: &[f64; N]| s.map(|v| 1.0 / v.max(super::SIGMA_FLOOR));
        Self {
            q: w(&noise_std.0),
            qd: velocity.then(|| w(&noise_std.1)),
        }
    }
}

/// The data weight c(t)² of a Gauss–Newton law with tempering `tempering` (s; 0: off, c = 1)
/// and ramp shape `power` at time `t` for sensors sampled every `dt` s:
/// 1 + (1/dt − 1)·min(t/T, 1)^p.
#[inline]
pub fn data_weight(t: f64, dt: f64, tempering: f64, power: f64) -> f64 {
    if tempering > 0.0 {
        let r = (t / tempering).min(1.0);
        let r = if power == 1.0 { r } else { libm::pow(r, power) };
        1.0 + (1.0 / dt - 1.0) * r
    } else {
        1.0
    }
}

/// Ṡ into `ds` (both [`DIM`] long, `s` the current S) given the closed loop's Jacobian
/// `jac[i][j]` = ∂ẅ_i/∂z_j, z = [w, ẇ, Θ̂], at the model's (w, ẇ, Θ̂).
#[inline]
pub fn derivative(jac: &[[f64; JAC_INPUTS]; N], s: &[f64], ds: &mut [f64]) {
    for i in 0..N {
        for p in 0..P {
            ds[i * P + p] = s[(N + i) * P + p];
            let mut v = jac[i][2 * N + p];
            for j in 0..2 * N {
                v += jac[i][j] * s[j * P + p];
            }
            ds[(N + i) * P + p] = v;
        }
    }
}

/// The Gauss–Newton gradient Σ_i S_w,iᵀ e_i/σ_i² (+ S_ẇ,iᵀ ė_i/σ_q̇,i² if q̇ is measured)
/// for the errors `e` = q − w and `ed` = q̇ − ẇ (`ed` unused without q̇).
#[inline]
pub fn gradient(s: &[f64], e: &[f64; N], ed: &[f64; N], wt: &Weights) -> Theta {
    let at = |i: usize, p: usize| s[i * P + p];
    let mut g = [0.0; P];
    for i in 0..N {
        let ew = e[i] * wt.q[i] * wt.q[i];
        match &wt.qd {
            Some(wqd) => {
                let edw = ed[i] * wqd[i] * wqd[i];
                for p in 0..P {
                    g[p] += at(i, p) * ew + at(N + i, p) * edw;
                }
            }
            None => {
                for p in 0..P {
                    g[p] += at(i, p) * ew;
                }
            }
        }
    }
    g
}

/// The weighted sensitivity columns M = [S_wᵀ/σ_q, S_ẇᵀ/σ_q̇] (9×C: C = 12 with q̇
/// measured, 6 without) whose h·MMᵀ is the information of one step.
pub fn columns<const C: usize>(s: &[f64], wt: &Weights) -> nalgebra::SMatrix<f64, P, C> {
    let mut mm = nalgebra::SMatrix::<f64, P, C>::zeros();
    for i in 0..C {
        let w = if i < N {
            wt.q[i]
        } else {
            wt.qd.map_or(0.0, |qd| qd[i - N])
        };
        for p in 0..P {
            mm[(p, i)] = s[i * P + p] * w;
        }
    }
    mm
}
