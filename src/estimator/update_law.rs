//! Update laws for Θ̂: the paper's fixed diagonal Γ (eq. 5, 22, 28) and the options beyond
//! it — projection onto a box, annealing, a staged start per parameter, normalization, and
//! least squares with a bounded covariance — with their validation, and [`Gain`], the one
//! gain type every estimator steps with.

use crate::error::{ConfigError, check_all, check_range};
use crate::model::quadcopter::{N, NNZ, P, THETA_G, Theta, UpdateRegressor};
use serde::{Deserialize, Serialize};

/// Box constraints for parameter projection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower bounds of θ̂1…θ̂9.
    pub lower: Theta,
    /// Upper bounds of θ̂1…θ̂9.
    pub upper: Theta,
}

/// Gain annealing Γ(t) = Γ / (1 + max(t − start, 0)/time).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Anneal {
    /// Time the annealing begins (s).
    pub start: f64,
    /// Time constant of the 1/(1 + τ/time) decay (s).
    pub time: f64,
}

/// Modifications of an update law beyond the paper's fixed Γ (all off by default, which is
/// the paper's law): gain scheduling (annealing after a transient, a staged start per
/// parameter) and projection onto a box, a standard robust-adaptive modification.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UpdateLaw {
    /// After each step Θ̂ is projected (clipped) onto [lower, upper]; with a box, the update
    /// is the projection of the gradient law onto it (for a step small against the box).
    pub projection: Option<Bounds>,
    /// Optional annealing of Γ.
    pub anneal: Option<Anneal>,
    /// θ̂_k is frozen (Γ_k = 0) while t < `freeze_until[k]` (s).
    pub freeze_until: Theta,
    /// Case 1 only: the angle rows of e + ė and Φ_w enter the update through the high-pass
    /// s/(s + ω) with this ω (rad/s).
    pub high_pass_angles: Option<f64>,
    /// Normalized gradient: the update is divided by 1 + μ‖M‖²_F (M the update regressor).
    pub normalize: Option<f64>,
    /// Least squares: the update gain is a covariance P (P(0) = diag Γ) instead of Γ.
    pub least_squares: Option<LeastSquares>,
    /// A Gauss–Newton (recursive prediction-error) law, scale-free, with no Γ (see
    /// [`GaussNewton`]); Cases 2/3 with the exact sensitivity only.
    pub gauss_newton: Option<GaussNewton>,
}

/// A Gauss–Newton law (recursive prediction error, Ljung & Söderström): Θ̂̇ = P Σ_i ψ_iᵀ e_i/σ_i²
/// over the measured coordinates, P⁻¹ growing by h·Σ_i ψ_iᵀψ_i/σ_i² per step, with ψ the
/// sensitivity of the predicted measurement to Θ̂ and σ the sensor noise. Case 1 measures q
/// and q̇ and may use either sensitivity (see [`Sensitivity`]); Cases 2/3 measure q and use the
/// exact one, that of the closed loop their filters solve (see [`super::filter`]).
/// P(0) = diag((prior_sd·|θ̂_k(0)|)²): the prior's uncertainty, not a tuned Γ. Forgetting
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
#[serde(deny_unknown_fields)]
pub struct GaussNewton {
    /// 1-σ uncertainty of the prior Θ̂(0), relative (e.g. 0.5 for a factor of about 1.6).
    pub prior_sd: f64,
    /// 1-σ uncertainty of the prior's g (θ̂9(0)), relative, ≥ 0; absent: `prior_sd`. 0: g is
    /// known and θ̂9 held at the prior's (P's row and column 9 are 0, and P is the covariance
    /// of θ1…θ8 given g). Gravity is known: anywhere on the Earth's surface it is within
    /// 0.3 % of 9.81 m/s². A small σ > 0 did not hold θ̂9: the law had no pull toward the
    /// prior, and a large output error moves θ̂9 by many σ through its correlations in P
    /// (measured: θ̂9 1.4 % off with σ = 0.01 %; before the prior's pull of stabilized
    /// forgetting, which acts at its rate λ only, and not re-measured with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_sd_g: Option<f64>,
    /// Forgetting rate λ ≥ 0 (1/s).
    #[serde(default)]
    pub forgetting: f64,
    /// Forgetting stops while trace P ≥ this factor × trace P(0).
    #[serde(default = "one")]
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
    /// dominate it. (Before 2026-12-14, fifth session, the pull was missing: in directions a
    /// run barely excites Θ̂ then random-walked under the data weight with nothing to bring
    /// it back — measured: θ̂3 from 215 to 600 within 10 s on a small-inertia drone whose
    /// θ3 has no bound, until the model's attitude loop left RK4's stability region.)
    #[serde(default)]
    pub stabilized_forgetting: f64,
    /// A residual gate (absent: off): coordinate i's data weight is divided by
    /// max(1, r_i/κ), r_i the windowed mean of (e_i/σ_i)² (see [`ResidualGate`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual_gate: Option<ResidualGate>,
    /// Tempering T ≥ 0 (s; 0: off): the data's weight grows from the continuous-noise
    /// weighting 1/σ² at t = 0 to the sampled sensors' 1/(σ² dt) at t ≥ T, linearly in t:
    /// every weight is multiplied by c(t)² = 1 + (1/dt − 1)·min(t/T, 1). Early, when the
    /// sensitivity is small and the linearization far from the truth, the prior holds Θ̂;
    /// from T on P is the covariance the sampled noise implies and the prior weighs what
    /// `prior_sd` says (see "What P is" above).
    #[serde(default)]
    pub tempering: f64,
    /// Shape p ≥ 1 of the tempering ramp (default 1: linear): c(t)² = 1 + (1/dt − 1)·min(t/T, 1)^p,
    /// so p = 2 stays near the continuous-noise weighting for the first seconds (c² ≈ 1.5 at
    /// t = 0.85 s for T = 60 s and dt = 1 ms, against 15 for p = 1) and reaches the sampled
    /// noise's at T all the same.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub tempering_power: f64,
    /// Which sensitivity ψ: of the error dynamics (3) (cheap, approximate) or the exact one
    /// of the model's closed loop (forward-mode Jacobians; ≈ 16× the cost of Case 1's step).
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
            tempering: 0.0,
            tempering_power: 1.0,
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
#[serde(deny_unknown_fields)]
pub struct ResidualGate {
    /// κ ≥ 1: the mean squared normalized error a coordinate may reach before its weight is
    /// reduced.
    pub ratio: f64,
    /// Window of the exponential mean (s, > 0).
    pub window: f64,
}

/// The sensitivity a Gauss–Newton law integrates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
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

/// Least-squares gain with bounded covariance: between steps P⁻¹ grows by h·M Mᵀ (the exact
/// solution of Ṗ = −P M Mᵀ P for M constant over the step, by the Woodbury identity), then
/// P is multiplied by e^{λh} (forgetting) while trace P < `max_trace`, which bounds P.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeastSquares {
    /// Forgetting rate λ ≥ 0 (1/s).
    pub forgetting: f64,
    /// Upper bound of trace P beyond which forgetting stops.
    pub max_trace: f64,
}

/// The gain of an update law: Γ (diagonal) with its schedule, normalization, or a
/// least-squares covariance. Stepping does not allocate.
#[derive(Clone, Debug)]
pub struct Gain {
    gamma: Theta,
    law: UpdateLaw,
    /// `law.is_plain()`, cached for the hot path.
    plain: bool,
    /// Covariance P of the least-squares or Gauss–Newton law.
    p: Option<[[f64; P]; P]>,
    /// trace P(0) of the Gauss–Newton law.
    p0_trace: f64,
    /// Under stabilized forgetting: the information P⁻¹ and the prior's, diag P(0)⁻¹.
    info: Option<Box<([[f64; P]; P], Theta)>>,
    /// Parameters the Gauss–Newton law holds at the prior (θ9 with `prior_sd_g` = 0).
    known: [bool; P],
    /// The prior Θ̂(0) of the Gauss–Newton law (its stabilized forgetting pulls toward it).
    prior: Theta,
}

/// One covariance step of the least-squares and Gauss–Newton laws: P⁻¹ += h·MMᵀ by the
/// Woodbury identity (P − PM(I/h + MᵀPM)⁻¹MᵀP, symmetrized), then P ·= e^{λh} while
/// trace P < `max_trace`. Unchanged if I/h + MᵀPM is singular.
fn covariance_step<const C: usize>(
    p: &mut [[f64; P]; P],
    mm: &nalgebra::SMatrix<f64, P, C>,
    h: f64,
    max_trace: f64,
    forgetting: f64,
) {
    use nalgebra::SMatrix;
    let pm = SMatrix::<f64, P, P>::from_fn(|i, j| p[i][j]);
    let pmm = pm * mm;
    let x = SMatrix::<f64, C, C>::identity() / h + mm.transpose() * pmm;
    let Some(xi) = x.try_inverse() else { return };
    let mut next = pm - pmm * xi * pmm.transpose();
    next = (next + next.transpose()) * 0.5;
    if next.trace() < max_trace {
        next *= libm::exp(forgetting * h);
    }
    for i in 0..P {
        for j in 0..P {
            p[i][j] = next[(i, j)];
        }
    }
}

/// The P×P matrix `m(i, j)` with the rows and columns of the `held` parameters replaced by
/// the identity's: its inverse's other block is the inverse of `m`'s block of the others.
fn held_as_identity(
    held: &[bool; P],
    m: impl Fn(usize, usize) -> f64,
) -> nalgebra::SMatrix<f64, P, P> {
    nalgebra::SMatrix::<f64, P, P>::from_fn(|i, j| match (held[i], held[j]) {
        (false, false) => m(i, j),
        _ => f64::from(u8::from(i == j)),
    })
}

/// Smallest |θ̂_k(0)| a Gauss–Newton prior scales with (a prior of 0 still gets an
/// uncertainty).
pub const GN_FLOOR: f64 = 0.1;

impl Gain {
    /// The gain for diagonal `gamma` and `law`; under [`GaussNewton`], P(0) from the prior
    /// `theta0` (Γ unused).
    pub fn with_prior(gamma: Theta, law: UpdateLaw, theta0: &Theta) -> Self {
        let mut g = Self::new(gamma, law);
        if let Some(gn) = g.law.gauss_newton {
            let mut p = [[0.0; P]; P];
            for k in 0..P {
                let sd = match gn.prior_sd_g {
                    Some(g) if k == THETA_G => g,
                    _ => gn.prior_sd,
                };
                let s = sd * theta0[k].abs().max(GN_FLOOR);
                p[k][k] = s * s;
            }
            g.p0_trace = (0..P).map(|k| p[k][k]).sum();
            g.prior = *theta0;
            g.known = g.law.held();
            if gn.stabilized_forgetting > 0.0 {
                // A held parameter's row and column of the information are replaced by the
                // identity's before inversion (see `after_step_gauss_newton`).
                let r0: Theta =
                    core::array::from_fn(|k| if g.known[k] { 1.0 } else { 1.0 / p[k][k] });
                let mut r = [[0.0; P]; P];
                for k in 0..P {
                    r[k][k] = r0[k];
                }
                g.info = Some(Box::new((r, r0)));
            }
            g.p = Some(p);
        }
        g
    }

    /// The gain for diagonal `gamma` and `law`.
    pub fn new(gamma: Theta, law: UpdateLaw) -> Self {
        let p = law.least_squares.map(|_| {
            let mut p = [[0.0; P]; P];
            for k in 0..P {
                p[k][k] = gamma[k];
            }
            p
        });
        Self {
            gamma,
            plain: law.is_plain(),
            law,
            p,
            p0_trace: 0.0,
            info: None,
            known: [false; P],
            prior: [0.0; P],
        }
    }

    /// The Gauss–Newton law's gradient of its cost from the data's gradient `data`
    /// (Σ_i ψ_iᵀ e_i/σ_i²) at the data weight `c2` (tempering; 1 without): c²·`data`, and under
    /// stabilized forgetting (rate λ) plus the prior's pull −λ P(0)⁻¹ (Θ̂ − Θ̂(0)) (held
    /// parameters left alone), so that P times it is the recursive minimizer of the cost whose
    /// Hessian P⁻¹ is (see [`GaussNewton::stabilized_forgetting`]).
    #[inline]
    pub fn gauss_newton_gradient(&self, data: Theta, c2: f64, theta_hat: &Theta) -> Theta {
        let mut grad = if c2 != 1.0 {
            data.map(|v| v * c2)
        } else {
            data
        };
        if let (Some(info), Some(gn)) = (&self.info, &self.law.gauss_newton) {
            let (lambda, r0) = (gn.stabilized_forgetting, &info.1);
            for k in 0..P {
                if !self.known[k] {
                    grad[k] -= lambda * r0[k] * (theta_hat[k] - self.prior[k]);
                }
            }
        }
        grad
    }

    /// The law's options.
    pub fn law(&self) -> &UpdateLaw {
        &self.law
    }

    /// Θ̂̇ = gain · `grad`, where `grad` = Mᵀ(error) of the update law and `m` its regressor.
    #[inline]
    pub fn apply(&self, grad: &Theta, m: &UpdateRegressor, t: f64) -> Theta {
        if self.plain {
            return core::array::from_fn(|k| self.gamma[k] * grad[k]);
        }
        let g = self.law.gain(&self.gamma, t);
        let scale = match self.law.normalize {
            Some(mu) => 1.0 / (1.0 + mu * m.iter().map(|v| v * v).sum::<f64>()),
            None => 1.0,
        };
        match &self.p {
            Some(p) => core::array::from_fn(|k| {
                if t < self.law.freeze_until[k] {
                    0.0
                } else {
                    scale * (0..P).map(|j| p[k][j] * grad[j]).sum::<f64>()
                }
            }),
            None => core::array::from_fn(|k| scale * g[k] * grad[k]),
        }
    }

    /// The parameter term of the Lyapunov functions V (9) and W (23) at time `t`: ½Θ̃ᵀΓ⁻¹Θ̃
    /// with the effective diagonal Γ (frozen parameters left out), or ½Θ̃ᵀP⁻¹Θ̃ under least
    /// squares, whose gain is the covariance P (Cholesky; the diagonal form if P is not
    /// positive definite); a parameter the law holds is left out.
    pub fn lyapunov_term(&self, theta: &Theta, theta_hat: &Theta, t: f64) -> f64 {
        if let Some(p) = &self.p {
            use nalgebra::SVector;
            let kn = &self.known;
            let pm = held_as_identity(kn, |i, j| p[i][j]);
            if let Some(ch) = pm.cholesky() {
                let tilde =
                    SVector::<f64, P>::from_fn(
                        |k, _| {
                            if kn[k] { 0.0 } else { theta[k] - theta_hat[k] }
                        },
                    );
                return 0.5 * tilde.dot(&ch.solve(&tilde));
            }
        }
        crate::monitor::theory::lyapunov_w(theta, theta_hat, &self.diagonal(t))
    }

    /// The least-squares covariance P, if the law has one.
    pub fn covariance(&self) -> Option<&[[f64; P]; P]> {
        self.p.as_ref()
    }

    /// Effective diagonal gain at `t` (diag P for least squares).
    pub fn diagonal(&self, t: f64) -> Theta {
        match &self.p {
            Some(p) => core::array::from_fn(|k| p[k][k]),
            None => self.law.gain(&self.gamma, t),
        }
    }

    /// After a step of `h` seconds with regressor `m`: updates the covariance, if any.
    pub fn after_step(&mut self, m: &UpdateRegressor, h: f64) {
        let (Some(p), Some(ls)) = (self.p.as_mut(), self.law.least_squares) else {
            return;
        };
        let mut mm = nalgebra::SMatrix::<f64, P, N>::zeros();
        for k in 0..NNZ {
            mm[(
                crate::model::quadcopter::COL[k],
                crate::model::quadcopter::ROW[k],
            )] = m[k];
        }
        covariance_step(p, &mm, h, ls.max_trace, ls.forgetting);
    }

    /// Projects `theta` onto the law's box, if any.
    #[inline]
    pub fn project(&self, theta: &mut [f64]) {
        self.law.project(theta);
    }

    /// After a step of `h` seconds, the Gauss–Newton covariance update P⁻¹ += h·MMᵀ with
    /// M = [ψᵀ/σ_q, ψ̇ᵀ/σ_q̇] (9×C: one column per measured coordinate, the sensitivity
    /// weighted by 1/σ; C = 12 with q̇ measured, 6 without), by the Woodbury identity, then
    /// the bounded forgetting; under stabilized forgetting (rate λ > 0)
    /// P⁻¹ ← f P⁻¹ + (1 − f) P(0)⁻¹ + h MMᵀ with f = e^{−λh}, and P its inverse (Cholesky;
    /// unchanged if not positive definite).
    pub fn after_step_gauss_newton<const C: usize>(
        &mut self,
        mm: &nalgebra::SMatrix<f64, P, C>,
        h: f64,
    ) {
        let (Some(p), Some(gn)) = (self.p.as_mut(), self.law.gauss_newton) else {
            return;
        };
        let Some(info) = self.info.as_mut() else {
            covariance_step(p, mm, h, gn.max_trace_factor * self.p0_trace, gn.forgetting);
            return;
        };
        let (r, r0) = &mut **info;
        let f = libm::exp(-gn.stabilized_forgetting * h);
        let add = mm * mm.transpose() * h;
        for i in 0..P {
            for j in 0..P {
                r[i][j] = f * r[i][j] + add[(i, j)] + if i == j { (1.0 - f) * r0[i] } else { 0.0 };
            }
        }
        // A held parameter's row and column are the identity's: the inverse's other block is
        // then the covariance of the rest given it; its own row and column of P stay 0.
        let kn = &self.known;
        let rm = held_as_identity(kn, |i, j| 0.5 * (r[i][j] + r[j][i]));
        if let Some(ch) = rm.cholesky() {
            let pm = ch.inverse();
            for i in 0..P {
                for j in 0..P {
                    p[i][j] = if kn[i] || kn[j] {
                        0.0
                    } else {
                        0.5 * (pm[(i, j)] + pm[(j, i)])
                    };
                }
            }
        }
    }

    /// End of an estimator step: projects the new Θ̂ and updates the covariance with the
    /// step's regressor `m0`.
    #[inline]
    pub fn finish(&mut self, theta: &mut [f64], m0: &UpdateRegressor, h: f64) {
        self.project(theta);
        self.after_step(m0, h);
    }
}

impl UpdateLaw {
    /// The parameters the law holds at the prior: θ9 under a Gauss–Newton law with
    /// `prior_sd_g` = 0.
    pub fn held(&self) -> [bool; P] {
        let g = self
            .gauss_newton
            .is_some_and(|gn| gn.prior_sd_g == Some(0.0));
        core::array::from_fn(|k| g && k == THETA_G)
    }

    /// True for the paper's law.
    pub fn is_plain(&self) -> bool {
        self.projection.is_none()
            && self.anneal.is_none()
            && self.freeze_until == [0.0; P]
            && self.high_pass_angles.is_none()
            && self.normalize.is_none()
            && self.least_squares.is_none()
            && self.gauss_newton.is_none()
    }

    /// Effective diagonal gain at time `t` (s).
    #[inline]
    pub fn gain(&self, gamma: &Theta, t: f64) -> Theta {
        let scale = match self.anneal {
            Some(a) if t > a.start => 1.0 / (1.0 + (t - a.start) / a.time),
            _ => 1.0,
        };
        core::array::from_fn(|k| {
            if t < self.freeze_until[k] {
                0.0
            } else {
                gamma[k] * scale
            }
        })
    }

    /// Projects `theta` onto the box, if any.
    #[inline]
    pub fn project(&self, theta: &mut [f64]) {
        if let Some(b) = &self.projection {
            for k in 0..P {
                theta[k] = theta[k].clamp(b.lower[k], b.upper[k]);
            }
        }
    }
}

impl UpdateLaw {
    /// Checks every option; `field` is the law's path (e.g. `cases.physics.law`), `horizon`
    /// the run's (bounds `freeze_until`), and `case1` whether the case is Case 1, the only
    /// one with `high_pass_angles` and the error-dynamics Gauss–Newton sensitivity.
    pub fn validate(&self, field: &str, horizon: f64, case1: bool) -> Result<(), ConfigError> {
        let high_pass = case1;
        if let Some(gn) = &self.gauss_newton {
            if !case1 && gn.sensitivity != Sensitivity::Exact {
                return Err(ConfigError::invalid(
                    format!("{field}.gauss_newton.sensitivity"),
                    "Cases 2 and 3 support only \"exact\" (the error-dynamics sensitivity is Case 1's)",
                ));
            }
            if self.least_squares.is_some()
                || self.normalize.is_some()
                || self.high_pass_angles.is_some()
            {
                return Err(ConfigError::relation(
                    format!("{field}.gauss_newton"),
                    "gauss_newton replaces least_squares, normalize and high_pass_angles: give only one",
                ));
            }
            check_range(
                &format!("{field}.gauss_newton.prior_sd"),
                gn.prior_sd,
                0.0,
                100.0,
                true,
            )?;
            if let Some(g) = gn.prior_sd_g {
                check_range(
                    &format!("{field}.gauss_newton.prior_sd_g"),
                    g,
                    0.0,
                    100.0,
                    false,
                )?;
            }
            check_range(
                &format!("{field}.gauss_newton.forgetting"),
                gn.forgetting,
                0.0,
                1e3,
                false,
            )?;
            check_range(
                &format!("{field}.gauss_newton.stabilized_forgetting"),
                gn.stabilized_forgetting,
                0.0,
                1e3,
                false,
            )?;
            check_range(
                &format!("{field}.gauss_newton.tempering"),
                gn.tempering,
                0.0,
                1e6,
                false,
            )?;
            check_range(
                &format!("{field}.gauss_newton.tempering_power"),
                gn.tempering_power,
                1.0,
                10.0,
                false,
            )?;
            if let Some(gate) = &gn.residual_gate {
                check_range(
                    &format!("{field}.gauss_newton.residual_gate.ratio"),
                    gate.ratio,
                    1.0,
                    1e6,
                    false,
                )?;
                check_range(
                    &format!("{field}.gauss_newton.residual_gate.window"),
                    gate.window,
                    0.0,
                    horizon.max(1e-3),
                    true,
                )?;
            }
            if gn.stabilized_forgetting > 0.0 && gn.forgetting > 0.0 {
                return Err(ConfigError::relation(
                    format!("{field}.gauss_newton.stabilized_forgetting"),
                    "stabilized forgetting replaces forgetting: give only one (set forgetting to 0)",
                ));
            }
            check_range(
                &format!("{field}.gauss_newton.max_trace_factor"),
                gn.max_trace_factor,
                0.0,
                1e6,
                true,
            )?;
        }
        if let Some(b) = &self.projection {
            check_all(
                &format!("{field}.projection.lower"),
                &b.lower,
                -1e6,
                1e6,
                false,
            )?;
            check_all(
                &format!("{field}.projection.upper"),
                &b.upper,
                -1e6,
                1e6,
                false,
            )?;
            for k in 0..P {
                if b.lower[k] > b.upper[k] {
                    return Err(ConfigError::relation(
                        format!("{field}.projection.upper[{k}]"),
                        format!("must be ≥ lower[{k}] = {}, got {}", b.lower[k], b.upper[k]),
                    ));
                }
            }
        }
        if let Some(a) = &self.anneal {
            check_range(&format!("{field}.anneal.start"), a.start, 0.0, 1e6, false)?;
            check_range(&format!("{field}.anneal.time"), a.time, 0.0, 1e6, true)?;
        }
        check_all(
            &format!("{field}.freeze_until"),
            &self.freeze_until,
            0.0,
            horizon.max(0.0) + 1e6,
            false,
        )?;
        if let Some(w) = self.high_pass_angles {
            if !high_pass {
                return Err(ConfigError::invalid(
                    format!("{field}.high_pass_angles"),
                    "only Case 1 (cases.physics.law) supports high_pass_angles",
                ));
            }
            check_range(&format!("{field}.high_pass_angles"), w, 0.0, 1e3, true)?;
        }
        if let Some(mu) = self.normalize {
            check_range(&format!("{field}.normalize"), mu, 0.0, 1e9, false)?;
        }
        if let Some(ls) = &self.least_squares {
            check_range(
                &format!("{field}.least_squares.forgetting"),
                ls.forgetting,
                0.0,
                1e3,
                false,
            )?;
            check_range(
                &format!("{field}.least_squares.max_trace"),
                ls.max_trace,
                0.0,
                1e12,
                true,
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Under least squares the parameter term of V/W is ½Θ̃ᵀP⁻¹Θ̃ with the covariance P
    /// (equal to the diagonal form at P(0) = diag Γ, different once P has off-diagonals).
    #[test]
    fn lyapunov_term_uses_the_covariance_under_least_squares() {
        let gamma = [2.0, 3.0, 500.0, 400.0, 300.0, 5.0, 6.0, 7.0, 8.0];
        let law = UpdateLaw {
            least_squares: Some(LeastSquares {
                forgetting: 0.0,
                max_trace: 1e9,
            }),
            ..UpdateLaw::default()
        };
        let mut g = Gain::new(gamma, law);
        let theta = [1.7, 0.18, 70.0, 70.0, 35.0, -1.0, 1.0, 0.0, 9.81];
        let est = [1.5, 0.2, 60.0, 75.0, 30.0, -0.5, 0.7, 0.1, 9.0];
        let plain = crate::monitor::theory::lyapunov_w(&theta, &est, &gamma);
        assert!((g.lyapunov_term(&theta, &est, 0.0) - plain).abs() <= 1e-12 * plain);
        let m: UpdateRegressor = core::array::from_fn(|k| 0.3 + 0.1 * k as f64);
        for _ in 0..50 {
            g.after_step(&m, 1e-3);
        }
        let p = g.covariance().unwrap();
        let pm = nalgebra::SMatrix::<f64, P, P>::from_fn(|i, j| p[i][j]);
        let tilde = nalgebra::SVector::<f64, P>::from_fn(|k, _| theta[k] - est[k]);
        let expect = 0.5 * (tilde.transpose() * pm.try_inverse().unwrap() * tilde)[0];
        let got = g.lyapunov_term(&theta, &est, 0.05);
        assert!(
            (got - expect).abs() <= 1e-9 * expect.abs(),
            "{got} vs {expect}"
        );
        assert!(
            (got - plain).abs() > 1e-6 * plain,
            "P moved away from diag Γ"
        );
    }

    /// With `prior_sd_g` = 0 the Gauss–Newton law holds θ̂9: P's row and column 9 stay 0 and
    /// the rest of P is the inverse of the information of θ1…θ8 alone (given g), with and
    /// without stabilized forgetting; the update never moves θ̂9.
    #[test]
    fn a_known_g_is_held_and_p_is_the_covariance_given_it() {
        use nalgebra::{DMatrix, SMatrix};
        let theta0 = [1.7, 0.18, 70.0, 70.0, 35.0, -1.0, 1.0, 0.1, 9.81];
        for lambda in [0.0, 0.3] {
            let mut gn = GaussNewton::new(0.5, Sensitivity::Exact);
            gn.prior_sd_g = Some(0.0);
            gn.stabilized_forgetting = lambda;
            let law = UpdateLaw {
                gauss_newton: Some(gn),
                ..UpdateLaw::default()
            };
            assert_eq!(
                law.held(),
                [false, false, false, false, false, false, false, false, true]
            );
            let mut g = Gain::with_prior([1.0; P], law, &theta0);
            let h = 1e-3;
            let m = |step: usize| {
                SMatrix::<f64, P, 6>::from_fn(|p, c| {
                    libm::sin(0.37 * (step * 6 + c) as f64 + 1.1 * p as f64) * (1.0 + p as f64)
                })
            };
            // The information of θ1…θ8: prior, forgotten toward it, plus the data.
            let r0 = DMatrix::<f64>::from_fn(8, 8, |i, j| {
                if i == j {
                    1.0 / (0.5 * theta0[i].abs().max(GN_FLOOR)).powi(2)
                } else {
                    0.0
                }
            });
            let mut r = r0.clone();
            let f = libm::exp(-lambda * h);
            for step in 0..200 {
                let mm = m(step);
                g.after_step_gauss_newton(&mm, h);
                let mu = DMatrix::<f64>::from_fn(8, 6, |i, c| mm[(i, c)]);
                r = if lambda > 0.0 {
                    &r * f + &r0 * (1.0 - f) + &mu * mu.transpose() * h
                } else {
                    &r + &mu * mu.transpose() * h
                };
            }
            let p = g.covariance().unwrap();
            let want = r.try_inverse().unwrap();
            for i in 0..P {
                for j in 0..P {
                    if i == 8 || j == 8 {
                        assert_eq!(p[i][j], 0.0, "P[{i}][{j}] (λ = {lambda})");
                    } else {
                        let w = want[(i, j)];
                        let tol = 1e-7 * (want[(i, i)] * want[(j, j)]).sqrt();
                        assert!(
                            (p[i][j] - w).abs() <= tol,
                            "P[{i}][{j}] = {} vs {w}",
                            p[i][j]
                        );
                    }
                }
            }
            let grad: Theta = core::array::from_fn(|k| 1.0 + k as f64);
            let d = g.apply(&grad, &[0.0; NNZ], 1.0);
            assert_eq!(d[8], 0.0);
            assert!(d[0] != 0.0);
            // V's parameter term leaves θ9 out (finite, not NaN, with P singular there).
            let mut off = theta0;
            off[8] = 9.0;
            let v = g.lyapunov_term(&theta0, &off, 1.0);
            assert_eq!(v, 0.0);
        }
    }

    /// Stabilized forgetting with the prior's pull is the recursive minimizer of its cost:
    /// on a linear regression y = ψᵀΘ (one measured coordinate), the law stepped through the
    /// public API (the information first, then Θ̂ += h·P(g + pull)) stays within O(h) of the
    /// batch minimizer Θ* = R⁻¹b of the discrete cost with the same forgetting, R and b
    /// recursed directly. θ2 is excited only in the first 5 s: the data move it ≥ half a prior
    /// σ toward its truth, then, forgotten, the minimizer returns to the prior, and so does Θ̂.
    #[test]
    fn stabilized_forgetting_with_the_pull_is_the_minimizer_of_its_cost() {
        use nalgebra::{DMatrix, DVector, SMatrix};
        let theta0 = [1.7, 0.18, 70.0, 70.0, 35.0, -1.0, 1.0, 0.1, 9.81];
        let truth: Theta = core::array::from_fn(|k| theta0[k] * if k < 3 { 1.4 } else { 1.0 });
        let lambda = 0.3;
        let mut gn = GaussNewton::new(0.5, Sensitivity::Exact);
        gn.stabilized_forgetting = lambda;
        let law = UpdateLaw {
            gauss_newton: Some(gn),
            ..UpdateLaw::default()
        };
        let mut g = Gain::with_prior([1.0; P], law, &theta0);
        let (h, steps) = (1e-3, 40_000);
        let sd0: Theta = core::array::from_fn(|k| 0.5 * theta0[k].abs().max(GN_FLOOR));
        let r0 =
            DMatrix::<f64>::from_fn(P, P, |i, j| if i == j { 1.0 / sd0[i].powi(2) } else { 0.0 });
        let th0 = DVector::<f64>::from_column_slice(&theta0);
        let (mut r, mut b) = (r0.clone(), &r0 * &th0);
        let f = libm::exp(-lambda * h);
        let mut theta = theta0;
        let mut after_excitation = 0.0;
        for step in 0..steps {
            let t = step as f64 * h;
            let mut psi = [0.0; P];
            psi[0] = 5.0 * (1.0 + libm::sin(1.3 * t));
            psi[2] = 0.002 * libm::cos(0.7 * t);
            if t < 5.0 {
                psi[1] = 30.0 * libm::sin(2.1 * t);
            }
            let y: f64 = (0..P).map(|k| psi[k] * truth[k]).sum();
            let mm = SMatrix::<f64, P, 1>::from_fn(|k, _| psi[k]);
            g.after_step_gauss_newton(&mm, h);
            let pred: f64 = (0..P).map(|k| psi[k] * theta[k]).sum();
            let data: Theta = core::array::from_fn(|k| psi[k] * (y - pred));
            let grad = g.gauss_newton_gradient(data, 1.0, &theta);
            let d = g.apply(&grad, &[0.0; NNZ], t);
            for k in 0..P {
                theta[k] += h * d[k];
            }
            let pv = DVector::<f64>::from_column_slice(&psi);
            r = &r * f + &r0 * (1.0 - f) + &pv * pv.transpose() * h;
            b = &b * f + &r0 * &th0 * (1.0 - f) + &pv * (y * h);
            if (t - 5.0).abs() < 0.5 * h {
                after_excitation = (theta[1] - theta0[1]) / sd0[1];
            }
        }
        let best = r.clone().try_inverse().unwrap() * &b;
        assert!(
            after_excitation > 0.5,
            "θ̂2 moved {after_excitation} prior σ by 5 s"
        );
        for k in 0..P {
            let dev = (theta[k] - best[k]).abs() / sd0[k];
            assert!(
                dev < 2e-3,
                "θ̂{} = {} vs the minimizer {} ({dev} prior σ)",
                k + 1,
                theta[k],
                best[k]
            );
        }
        let back = (theta[1] - theta0[1]).abs() / sd0[1];
        assert!(
            back < 0.01,
            "θ̂2 {back} prior σ from the prior after its data were forgotten"
        );
        // θ1 is excited throughout: it sits at its truth, not at the prior.
        let off = (theta[0] - truth[0]).abs() / (truth[0] - theta0[0]);
        assert!(
            off < 0.05,
            "θ̂1 = {} ({off} of the prior's error left)",
            theta[0]
        );
    }
}
