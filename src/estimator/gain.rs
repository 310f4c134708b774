//! [`AdaptationGain`], the running gain of the update law every estimator steps with: the
//! diagonal Γ of the paper's law (eq. 5, 22, 28) with its schedule and normalization, or the
//! covariance P of a least-squares or Gauss–Newton law with its covariance step.

use super::stability::StabilityProjection;
use super::update_law::UpdateLaw;
use crate::model::controller::Gains;
use crate::model::quadcopter::{N, NNZ, P, Theta, UpdateRegressor};

/// The adaptation gain of an update law, the Γ of Θ̂̇ = Γ·(gradient) (eq. 5, 22, 28): the
/// diagonal Γ with its schedule and normalization, or the covariance P of a least-squares or
/// Gauss–Newton law. Not the controller's PD gains ([`crate::model::controller::Gains`]).
/// Stepping does not allocate.
#[derive(Clone, Debug)]
pub struct AdaptationGain {
    gamma: Theta,
    law: UpdateLaw,
    /// `law.is_plain()`, cached for the hot path.
    plain: bool,
    /// Covariance P of the least-squares or Gauss–Newton law.
    p: Option<[[f64; P]; P]>,
    /// Under stabilized forgetting: the information P⁻¹ and the prior's, diag P(0)⁻¹.
    information: Option<Box<([[f64; P]; P], Theta)>>,
    /// Parameters the Gauss–Newton law holds at the prior (θ9 with `prior_sd_g` = 0).
    held: [bool; P],
    /// The prior Θ̂(0) of the Gauss–Newton law (its stabilized forgetting pulls toward it).
    prior: Theta,
    /// Covariance steps whose factorization failed (P then kept as it was).
    failures: u64,
    /// diag P(0) of the Gauss–Newton law (what a covariance reset restores; its sum bounds
    /// the older forgetting).
    p0: Theta,
    /// Covariance resets so far.
    resets: u64,
    /// The stability projection, once its limits are set ([`AdaptationGain::limit_stiffness`]).
    stability: Option<StabilityProjection>,
    /// Set by [`AdaptationGain::hold`]: Θ̂̇ = 0 and the covariance unchanged from then on.
    holding: bool,
}

/// One covariance step of the least-squares and Gauss–Newton laws: P⁻¹ += h·MMᵀ by the
/// Woodbury identity (P − PM(I/h + MᵀPM)⁻¹MᵀP, symmetrized), then P ·= e^{λh} while
/// trace P < `max_trace`. Unchanged, and `false` returned, if I/h + MᵀPM is singular.
fn covariance_step<const C: usize>(
    p: &mut [[f64; P]; P],
    mm: &nalgebra::SMatrix<f64, P, C>,
    h: f64,
    max_trace: f64,
    forgetting: f64,
) -> bool {
    use nalgebra::SMatrix;
    let pm = SMatrix::<f64, P, P>::from_fn(|i, j| p[i][j]);
    let pmm = pm * mm;
    let x = SMatrix::<f64, C, C>::identity() / h + mm.transpose() * pmm;
    let Some(xi) = x.try_inverse() else {
        return false;
    };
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
    true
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

impl AdaptationGain {
    /// The gain for diagonal `gamma` and `law`; under [`GaussNewton`](super::gauss_newton::GaussNewton), P(0) from the prior
    /// `theta0` (Γ unused).
    pub fn with_prior(gamma: Theta, law: UpdateLaw, theta0: &Theta) -> Self {
        let mut g = Self::new(gamma, law);
        if let Some(gn) = g.law.gauss_newton {
            let mut p = [[0.0; P]; P];
            let sd = g.law.prior_sd(theta0).expect("a Gauss–Newton law");
            for k in 0..P {
                p[k][k] = sd[k] * sd[k];
            }
            g.p0 = core::array::from_fn(|k| p[k][k]);
            g.prior = *theta0;
            g.held = g.law.held();
            if gn.stabilized_forgetting > 0.0 {
                // A held parameter's row and column of the information are replaced by the
                // identity's before inversion (see `after_step_gauss_newton`).
                let r0: Theta =
                    core::array::from_fn(|k| if g.held[k] { 1.0 } else { 1.0 / p[k][k] });
                let mut r = [[0.0; P]; P];
                for k in 0..P {
                    r[k][k] = r0[k];
                }
                g.information = Some(Box::new((r, r0)));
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
            information: None,
            held: [false; P],
            prior: [0.0; P],
            failures: 0,
            p0: [0.0; P],
            resets: 0,
            stability: None,
            holding: false,
        }
    }

    /// A covariance reset ([`super::gauss_newton::CovarianceReset`]): the airframe's block of
    /// P (θ1…θ8: mass, drag and inertias, what a change of the drone changes) back to P(0),
    /// and g (θ9: the place's, not the drone's) held from then on at its estimate (its row
    /// and column of P 0, as for `prior_sd_g` 0); under stabilized forgetting the information
    /// set to the prior's. Θ̂ is kept. No-op without a Gauss–Newton covariance.
    pub fn reset_covariance(&mut self) {
        let Some(p) = self.p.as_mut().filter(|_| self.law.gauss_newton.is_some()) else {
            return;
        };
        const G: usize = P - 1;
        self.held[G] = true;
        *p = [[0.0; P]; P];
        for k in (0..P).filter(|&k| !self.held[k]) {
            p[k][k] = self.p0[k];
        }
        if let Some(information) = self.information.as_mut() {
            let (r, r0) = &mut **information;
            r0[G] = 1.0;
            *r = [[0.0; P]; P];
            for k in 0..P {
                r[k][k] = r0[k];
            }
        }
        self.resets += 1;
    }

    /// The covariance resets so far (`covariance_resets` in the report).
    pub fn covariance_resets(&self) -> u64 {
        self.resets
    }

    /// The covariance steps so far whose matrix could not be factorized (P was then kept as
    /// it was); reported per case (`factorization_failures`), 0 on a healthy run.
    pub fn factorization_failures(&self) -> u64 {
        self.failures
    }

    /// The Gauss–Newton law's gradient of its cost from the data's gradient `data`
    /// (Σ_i ψ_iᵀ e_i/σ_i²) at the data weight `c2` (tempering; 1 without): c²·`data`, and under
    /// stabilized forgetting (rate λ) plus the prior's pull −λ P(0)⁻¹ (Θ̂ − Θ̂(0)) (held
    /// parameters left alone), so that P times it is the recursive minimizer of the cost whose
    /// Hessian P⁻¹ is (see
    /// [`GaussNewton::stabilized_forgetting`](super::gauss_newton::GaussNewton::stabilized_forgetting)).
    #[inline]
    pub fn gauss_newton_gradient(&self, data: Theta, c2: f64, theta_hat: &Theta) -> Theta {
        let mut grad = if c2 != 1.0 {
            data.map(|v| v * c2)
        } else {
            data
        };
        if let (Some(information), Some(gn)) = (&self.information, &self.law.gauss_newton) {
            let (lambda, r0) = (gn.stabilized_forgetting, &information.1);
            for k in 0..P {
                if !self.held[k] {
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

    /// Holds the estimates from now on: [`apply`](Self::apply) returns 0 and the covariance
    /// steps leave P as it is (`alarm.hold`).
    pub fn hold(&mut self) {
        self.holding = true;
    }

    /// Whether the estimates are held ([`hold`](Self::hold)).
    pub fn is_holding(&self) -> bool {
        self.holding
    }

    /// Θ̂̇ = gain · `grad`, where `grad` = Mᵀ(error) of the update law and `m` its regressor;
    /// 0 once held.
    #[inline]
    pub fn apply(&self, grad: &Theta, m: &UpdateRegressor, t: f64) -> Theta {
        if self.holding {
            return [0.0; P];
        }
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
            let held = &self.held;
            let pm = held_as_identity(held, |i, j| p[i][j]);
            if let Some(ch) = pm.cholesky() {
                let tilde = SVector::<f64, P>::from_fn(|k, _| {
                    if held[k] {
                        0.0
                    } else {
                        theta[k] - theta_hat[k]
                    }
                });
                return 0.5 * tilde.dot(&ch.solve(&tilde));
            }
        }
        crate::monitor::theory::lyapunov_w(theta, theta_hat, &self.diagonal(t))
    }

    /// The covariance P of a least-squares or Gauss–Newton law, if the law has one.
    pub fn covariance(&self) -> Option<&[[f64; P]; P]> {
        self.p.as_ref()
    }

    /// Effective diagonal gain at `t` (diag P for a least-squares or Gauss–Newton law).
    pub fn diagonal(&self, t: f64) -> Theta {
        match &self.p {
            Some(p) => core::array::from_fn(|k| p[k][k]),
            None => self.law.gain(&self.gamma, t),
        }
    }

    /// After a step of `h` seconds with regressor `m`: updates the covariance, if any.
    pub fn after_step(&mut self, m: &UpdateRegressor, h: f64) {
        if self.holding {
            return;
        }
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

    /// Sets the stability projection's limits for steps of `h` seconds under the controller
    /// `gains`, θ̂1's floor from its initial value `theta1_0` (a no-op unless the law's
    /// `stability_projection` is on; see [`StabilityProjection`]).
    pub fn limit_stiffness(&mut self, gains: &Gains, h: f64, theta1_0: f64) {
        if self.law.stability_projection {
            self.stability = Some(StabilityProjection::new(gains, h, theta1_0));
        }
    }

    /// The stability projection's upper ends of θ̂3…θ̂5 (∞ without it).
    pub fn inertia_max(&self) -> [f64; 3] {
        self.stability
            .as_ref()
            .map_or([f64::INFINITY; 3], |s| s.inertia_max())
    }

    /// The steps so far at which the stability projection clipped θ̂ (`stability_projections`
    /// in the report; 0 without it).
    pub fn stability_projections(&self) -> u64 {
        self.stability.as_ref().map_or(0, |s| s.steps())
    }

    /// Projects `theta` onto the law's box, if any, then through the stability projection.
    #[inline]
    pub fn project(&mut self, theta: &mut [f64]) {
        self.law.project(theta);
        if let Some(s) = self.stability.as_mut() {
            s.project(theta);
        }
    }

    /// After a step of `h` seconds, the Gauss–Newton covariance update P⁻¹ += h·MMᵀ with
    /// M = [ψᵀ/σ_q, ψ̇ᵀ/σ_q̇] (9×C: one column per measured coordinate, the sensitivity
    /// weighted by 1/σ; C = 12 with q̇ measured, 6 without), by the Woodbury identity, then
    /// the bounded forgetting; under stabilized forgetting (rate λ > 0)
    /// P⁻¹ ← f P⁻¹ + (1 − f) P(0)⁻¹ + h MMᵀ with f = e^{−λh}, and P its inverse
    /// ([`super::information`]: Gauss–Jordan on the diagonally scaled information; unchanged
    /// if not positive definite, counted in [`factorization_failures`](Self::factorization_failures)).
    pub fn after_step_gauss_newton<const C: usize>(
        &mut self,
        mm: &nalgebra::SMatrix<f64, P, C>,
        h: f64,
    ) {
        if self.holding {
            return;
        }
        let (Some(p), Some(gn)) = (self.p.as_mut(), self.law.gauss_newton) else {
            return;
        };
        let Some(information) = self.information.as_mut() else {
            let max_trace = gn.max_trace_factor * self.p0.iter().sum::<f64>();
            if !covariance_step(p, mm, h, max_trace, gn.forgetting) {
                self.failures += 1;
            }
            return;
        };
        let (r, r0) = &mut **information;
        let f = libm::exp(-gn.stabilized_forgetting * h);
        super::information::accumulate(r, r0, mm, h, f);
        // A held parameter's row and column of P stay 0: the rest is the covariance given it.
        // A failure (R not positive definite in floating point) keeps P and is counted.
        match super::information::covariance(r, &self.held) {
            Some(next) => *p = next,
            None => self.failures += 1,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::gauss_newton::{GN_FLOOR, GaussNewton, Sensitivity};
    use crate::estimator::update_law::LeastSquares;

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
        let mut g = AdaptationGain::new(gamma, law);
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
            let mut g = AdaptationGain::with_prior([1.0; P], law, &theta0);
            let h = 1e-3;
            let m = |step: usize| {
                SMatrix::<f64, P, 6>::from_fn(|p, c| {
                    libm::sin(0.37 * (step * 6 + c) as f64 + 1.1 * p as f64) * (1.0 + p as f64)
                })
            };
            // The information of θ1…θ8: prior, forgotten toward it, plus the data.
            let scale = crate::model::quadcopter::prior_scale(&theta0);
            let r0 = DMatrix::<f64>::from_fn(8, 8, |i, j| {
                if i == j {
                    1.0 / (0.5 * scale[i].max(GN_FLOOR)).powi(2)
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
        let mut g = AdaptationGain::with_prior([1.0; P], law, &theta0);
        let (h, steps) = (1e-3, 40_000);
        let scale = crate::model::quadcopter::prior_scale(&theta0);
        let sd0: Theta = core::array::from_fn(|k| 0.5 * scale[k].max(GN_FLOOR));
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
