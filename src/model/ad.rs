//! Forward-mode automatic differentiation: [`Grad<K>`], a value with its K partial
//! derivatives, a [`Scalar`] the controller and the vehicle model can be evaluated in
//! (`controller::closed_loop_in`), giving their exact Jacobians with respect to the state and
//! the parameters ([`closed_loop_jacobian`]). Transcendentals come from `libm`, as in the
//! `f64` path, so native and WebAssembly agree. Fixed-size, no allocation.

use crate::model::controller::{ClosedLoop, ClosedLoopIn, Exogenous, Gains, closed_loop_in};
use crate::model::jet::Scalar;
use crate::model::quadcopter::{N, P, Regressor, Theta};
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A value and its partial derivatives with respect to K inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grad<const K: usize> {
    /// Value.
    pub v: f64,
    /// ∂v/∂x_k.
    pub g: [f64; K],
}

impl<const K: usize> Grad<K> {
    /// Input number `k` with value `v` (its derivative is the unit vector e_k).
    pub fn var(v: f64, k: usize) -> Self {
        let mut g = [0.0; K];
        g[k] = 1.0;
        Self { v, g }
    }

    #[inline]
    fn chain(self, v: f64, d: f64) -> Self {
        Self {
            v,
            g: self.g.map(|x| d * x),
        }
    }
}

impl<const K: usize> Add for Grad<K> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            g: core::array::from_fn(|k| self.g[k] + o.g[k]),
        }
    }
}

impl<const K: usize> Sub for Grad<K> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self {
            v: self.v - o.v,
            g: core::array::from_fn(|k| self.g[k] - o.g[k]),
        }
    }
}

impl<const K: usize> Mul for Grad<K> {
    type Output = Self;
    #[inline]
    // The product rule adds.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, o: Self) -> Self {
        Self {
            v: self.v * o.v,
            g: core::array::from_fn(|k| self.g[k] * o.v + self.v * o.g[k]),
        }
    }
}

impl<const K: usize> Div for Grad<K> {
    type Output = Self;
    #[inline]
    // The quotient rule subtracts and multiplies.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Self) -> Self {
        let r = 1.0 / o.v;
        let v = self.v * r;
        Self {
            v,
            g: core::array::from_fn(|k| (self.g[k] - v * o.g[k]) * r),
        }
    }
}

impl<const K: usize> Neg for Grad<K> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            v: -self.v,
            g: self.g.map(|x| -x),
        }
    }
}

impl<const K: usize> Add<f64> for Grad<K> {
    type Output = Self;
    #[inline]
    fn add(self, o: f64) -> Self {
        Self {
            v: self.v + o,
            g: self.g,
        }
    }
}

impl<const K: usize> Sub<f64> for Grad<K> {
    type Output = Self;
    #[inline]
    fn sub(self, o: f64) -> Self {
        Self {
            v: self.v - o,
            g: self.g,
        }
    }
}

impl<const K: usize> Mul<f64> for Grad<K> {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        Self {
            v: self.v * o,
            g: self.g.map(|x| x * o),
        }
    }
}

impl<const K: usize> Scalar for Grad<K> {
    fn cst(v: f64) -> Self {
        Self { v, g: [0.0; K] }
    }
    fn val(self) -> f64 {
        self.v
    }
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = libm::sincos(self.v);
        (self.chain(s, c), self.chain(c, -s))
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s)
    }
    fn asin(self) -> Self {
        self.chain(libm::asin(self.v), 1.0 / (1.0 - self.v * self.v).sqrt())
    }
    fn atan(self) -> Self {
        self.chain(libm::atan(self.v), 1.0 / (1.0 + self.v * self.v))
    }
}

/// Number of inputs of the closed-loop Jacobian: q (6), q̇ (6), Θ (9).
pub const JAC_INPUTS: usize = 2 * N + P;

/// The closed loop's q̈ and its exact Jacobian at (q, q̇, Θ): `(accel, d_accel)` with
/// `d_accel[i][j]` = ∂q̈_i/∂z_j, z = [q, q̇, Θ] (the controller's dependence on Θ through its
/// model in the desired-angle derivatives included).
pub fn closed_loop_jacobian(
    gains: &Gains,
    theta: &Theta,
    q: &[f64; N],
    qd: &[f64; N],
    x: &Exogenous,
) -> ([f64; N], [[f64; JAC_INPUTS]; N]) {
    type G = Grad<JAC_INPUTS>;
    let qg: [G; N] = core::array::from_fn(|i| G::var(q[i], i));
    let qdg: [G; N] = core::array::from_fn(|i| G::var(qd[i], N + i));
    let tg: [G; P] = core::array::from_fn(|k| G::var(theta[k], 2 * N + k));
    let out = closed_loop_in(gains, &tg, &qg, &qdg, x);
    (out.accel.map(|a| a.v), out.accel.map(|a| a.g))
}

/// The closed loop's q̈ with its derivatives along `K` directions, in one forward pass:
/// `dq[i]`, `dqd[i]`, `dth[k]` are the tangents (derivatives along the K directions) of q_i,
/// q̇_i and θ_k. Returns q̈ and, per coordinate i, the K directional derivatives
/// Σ_j ∂q̈_i/∂z_j · dz_j (z = [q, q̇, Θ]): the Jacobian of [`closed_loop_jacobian`] applied to
/// the tangents without being formed. The values are those of [`closed_loop_jacobian`], bit
/// for bit; the derivatives equal its product with the tangents up to the order of the
/// floating-point sums (the chain rule applied forward operation by operation, and in reverse
/// through the roll and pitch laws, [`crate::model::adjoint`]).
pub fn closed_loop_tangents<const K: usize>(
    gains: &Gains,
    (theta, dth): (&Theta, &[[f64; K]; P]),
    (q, dq): (&[f64; N], &[[f64; K]; N]),
    (qd, dqd): (&[f64; N], &[[f64; K]; N]),
    x: &Exogenous,
) -> ([f64; N], [[f64; K]; N]) {
    let out = closed_loop_in_grad(gains, (theta, dth), (q, dq), (qd, dqd), x);
    (out.accel.map(|a| a.v), out.accel.map(|a| a.g))
}

/// [`closed_loop_tangents`] with the whole [`ClosedLoop`] of its values: the input, the
/// regressor Φᵀ and the desired angles as [`crate::model::controller::closed_loop`] gives
/// them, bit for bit (every operation of a [`Grad`] computes its value as the `f64` path
/// does), so that a model needing both evaluates its closed loop once per stage.
pub fn closed_loop_with_tangents<const K: usize>(
    gains: &Gains,
    (theta, dth): (&Theta, &[[f64; K]; P]),
    (q, dq): (&[f64; N], &[[f64; K]; N]),
    (qd, dqd): (&[f64; N], &[[f64; K]; N]),
    x: &Exogenous,
) -> (ClosedLoop, [[f64; K]; N]) {
    let out = closed_loop_in_grad(gains, (theta, dth), (q, dq), (qd, dqd), x);
    let u = out.u.map(|a| a.v);
    let b = out.b.map(|a| a.v);
    let cl = ClosedLoop {
        u,
        phi: Regressor::from_parts(&b, qd, &u),
        accel: out.accel.map(|a| a.v),
        desired: out.desired,
    };
    (cl, out.accel.map(|a| a.g))
}

/// Φ(q, q̇, u)ᵀ Θ in dual numbers, in the closed loop's order of operations
/// ([`crate::model::controller::closed_loop_in`]), given the thrust direction `b`.
#[inline(always)]
pub(crate) fn regressor_accel<const K: usize>(
    th: &[Grad<K>; P],
    b: &[Grad<K>; 3],
    qd: &[Grad<K>; N],
    u: &[Grad<K>; 4],
) -> [Grad<K>; N] {
    let f = th[0] * u[0];
    [
        f * b[0] - th[1] * qd[0],
        f * b[1] - th[1] * qd[1],
        f * b[2] - th[1] * qd[2] - th[8],
        th[2] * u[1] - th[5] * qd[4] * qd[5],
        th[3] * u[2] - th[6] * qd[3] * qd[5],
        th[4] * u[3] - th[7] * qd[3] * qd[4],
    ]
}

/// Dual numbers of values `v` with tangents `g`.
#[inline(always)]
pub(crate) fn seeded<const K: usize, const M: usize>(
    v: &[f64; M],
    g: &[[f64; K]; M],
) -> [Grad<K>; M] {
    core::array::from_fn(|i| Grad { v: v[i], g: g[i] })
}

/// First-order motors τ̂ ū̇ = v − ū: from the `command` v and what the motors deliver now
/// (`ubar`, their state), the rates ū̇ and what they deliver to Φ, with τ̂'s tangent the unit
/// vector of lane `lane`. **Below one step** (τ̂ < `floor` = τ_f) ū's own time constant is τ_f
/// and the motors deliver the blend v − (τ̂/τ_f)(v − ū): to first order in τ̂ the lag's
/// v − τ̂ v̇, continuous in τ̂, and exactly v at τ̂ = 0 (RK4 on ū is unstable for h/τ > 2.78).
/// Shared by the Gauss–Newton law's lagged model ([`crate::estimator::nuisance_model`]) and
/// the Kalman comparators' ([`crate::estimator::kalman_step::ClosedLoopModel`]).
#[inline(always)]
pub(crate) fn lagged_motors<const K: usize>(
    command: &[Grad<K>; 4],
    ubar: [Grad<K>; 4],
    (tau_hat, floor): (f64, f64),
    lane: usize,
) -> ([Grad<K>; 4], [Grad<K>; 4]) {
    // ū's time constant, and the share s of the lag the motors deliver (1 at τ̂ ≥ τ_f).
    let (tau, share) = match tau_hat >= floor {
        true => (Grad::var(tau_hat, lane), None),
        false => {
            let mut s = Grad::var(tau_hat / floor, lane);
            s.g[lane] = 1.0 / floor;
            (Grad::cst(floor), Some(s))
        }
    };
    let mut rates = ubar;
    let mut delivered = ubar;
    for j in 0..4 {
        let lead = command[j] - ubar[j];
        rates[j] = lead / tau;
        if let Some(s) = share {
            delivered[j] = command[j] - s * lead;
        }
    }
    (rates, delivered)
}

/// The closed loop in [`Grad<K>`] seeded by the given values and tangents: its input u, thrust
/// direction b and q̈ with their tangents.
#[inline(always)]
pub(crate) fn closed_loop_in_grad<const K: usize>(
    gains: &Gains,
    (theta, dth): (&Theta, &[[f64; K]; P]),
    (q, dq): (&[f64; N], &[[f64; K]; N]),
    (qd, dqd): (&[f64; N], &[[f64; K]; N]),
    x: &Exogenous,
) -> ClosedLoopIn<Grad<K>> {
    closed_loop_in(
        gains,
        &seeded(theta, dth),
        &seeded(q, dq),
        &seeded(qd, dqd),
        x,
    )
}
