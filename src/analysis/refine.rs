//! The batch refine of a run (`cloe run --refine`, `cloe family --refine`): after a run, each
//! CLOE case's estimate is refined by a batch output-error fit over the whole run's
//! measurements at their full weight.
//!
//! **Why.** The recursive Gauss–Newton laws under-weight the data on purpose (tempering,
//! stabilized forgetting, the residual gate; see [`crate::estimator::GaussNewton`]), so that
//! the first, poorly linearized seconds cannot throw Θ̂ off; the price is a final Θ̂ 1.5–2×
//! less efficient than the Cramér–Rao bound allows. Once the run is over and Θ̂ is close,
//! nothing stops a fit that weighs every sample as the sensors' specification says.
//!
//! **The fit** minimizes, started at the case's final recursive Θ̂,
//!
//! ```text
//! J(Θ) = Σ_k Σ_i (y_i(t_k) − w_i(t_k; Θ))² / σ_i²  +  (Θ − Θ̂(0))ᵀ P(0)⁻¹ (Θ − Θ̂(0))
//! ```
//!
//! over the samples k of the run (from `skip` seconds on) and the coordinates i the case
//! measures (Case 1: q and q̇; Cases 2/3: q), σ_i the sensor noise the estimators are told
//! (floored as theirs). Each sample weighs 1/σ², the information of a sampled sensor — not
//! the recursive law's continuous-noise weighting 1/(σ² dt⁻¹). P(0) is the case's
//! Gauss–Newton prior, diag((prior_sd·max(|θ̂_k(0)|, 0.1))²), θ9 with `prior_sd_g`; a
//! parameter the law holds (`prior_sd_g` = 0) stays held. w is **Case 1's model** (2), the
//! closed loop ẅ = Φ(w, ẇ, v)ᵀΘ with v = K f(q^d − w) + η — the same controller, reference
//! (without `reference.switch`, as the estimators see it) and η as the models in the run,
//! integrated by the same RK4 step, started where the case's model started
//! ([`crate::sim::simulation::model_starts`]) — **for Cases 2/3 too**: their admittance
//! filters are another parameterization of the same Θ, and with Θ held their model's
//! solution is that closed loop (see [`crate::estimator::filter`]); what tells the cases
//! apart in the fit is only what they measure, where they start and their prior.
//!
//! **Method.** Levenberg–Marquardt on the Gauss–Newton normal equations. One pass over the
//! run integrates w and its exact sensitivity S = ∂[w, ẇ]/∂Θ (the variational equation by
//! forward-mode dual numbers along S's nine columns, [`crate::model::ad::closed_loop_tangents`],
//! as the recursive laws do) with Θ held, accumulating J, JᵀJ = Σ SᵀS/σ² and Jᵀe per
//! sample. The normal matrix H = JᵀJ + P(0)⁻¹ is scaled by its diagonal before its
//! Cholesky factorization (a failed one is reported). A step is accepted only if J
//! decreases; otherwise the damping μ grows tenfold (from 10⁻³) and the step is retried.
//! The fit stops, converged, when the undamped step is below `step_tol` σ_k on every free
//! θ_k (σ from H⁻¹ at the current point); else after `max_iterations` trial steps, or when
//! no damping decreases J. A model that diverges under a trial Θ (a state non-finite or
//! beyond the estimators' output limit, or an attitude pole beyond RK4's stability) has
//! J = ∞: the step is rejected. The refined Θ̂'s σ is the square root of diag H⁻¹ at the end.

use crate::error::ConfigError;
use crate::estimator::contract::{CaseConfig, ModelStart, OUTPUT_LIMIT};
use crate::estimator::gauss_newton::GN_FLOOR;
use crate::estimator::sensitivity::{self, IDENTITY, Weights};
use crate::model::ad::closed_loop_tangents;
use crate::model::controller::{Exogenous, Gains};
use crate::model::integrator::{STAGE_TIME, rk4_step};
use crate::model::quadcopter::{N, P, THETA_G, Theta, attitude_stiffness};
use crate::monitor::metrics::theta_error_pct;
use crate::scenario::Scenario;
use crate::sim::drone::{Drone, DroneStep, ExoClock};
use nalgebra::{Cholesky, Const, SMatrix};
use serde::Serialize;

/// The refine's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RefineSettings {
    /// Largest number of trial steps (each one pass over the run).
    pub max_iterations: usize,
    /// Converged when the undamped step is below this many σ_k on every free θ_k.
    pub step_tol: f64,
    /// Samples before this time (s) are left out of J (the models' initial transient).
    pub skip: f64,
}

impl Default for RefineSettings {
    fn default() -> Self {
        Self {
            max_iterations: 10,
            step_tol: 1e-3,
            skip: 0.0,
        }
    }
}

/// The measurements of a run as the estimators saw them: y_k = q(t_k) + n_k and
/// q̇(t_k) + n_k at every sample k = 0…steps, and where the models started.
#[derive(Clone, Debug)]
pub struct Measurements {
    /// The effective scenario the run used ([`Scenario::effective`]).
    scenario: Scenario,
    /// [y_q, y_q̇] per sample.
    samples: Vec<[f64; 2 * N]>,
    /// Model starts: (measuring q̇, measuring q only).
    starts: (ModelStart, ModelStart),
}

impl Measurements {
    /// Flies the drone of scenario `s` (validated; the run's own seed) again, exactly as the
    /// run did (its inputs and noise are seeded, and no estimator acts on it), recording every
    /// sample: 96 bytes per step. Errs if `s` is invalid or the drone diverges.
    pub fn fly(s: &Scenario) -> Result<Self, ConfigError> {
        s.validate()?;
        let scenario = s.effective();
        let mut drone = Drone::new(&scenario);
        let steps = scenario.steps();
        let first = drone.sample();
        let starts = crate::sim::simulation::model_starts(&scenario, &first, drone.noise());
        let mut samples = Vec::with_capacity(steps as usize + 1);
        let mut buf = DroneStep::default();
        for k in 0..=steps {
            let (sm, noise) = (drone.sample(), drone.noise());
            samples.push(core::array::from_fn(|i| {
                if i < N {
                    sm.y[i]
                } else {
                    sm.qd[i - N] + noise.qd[i - N]
                }
            }));
            if k == steps {
                break;
            }
            drone.step(&mut buf);
            if let Some(f) = drone.failure() {
                return Err(ConfigError::relation("plant", f.reason.clone()));
            }
        }
        Ok(Self {
            scenario,
            samples,
            starts,
        })
    }

    /// Samples recorded (steps + 1).
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The effective scenario of the run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

/// One case's batch problem: its data, weights, start and prior.
#[derive(Clone, Debug)]
pub struct Problem<'a> {
    meas: &'a Measurements,
    gains: &'a Gains,
    /// 1/σ of the measured coordinates.
    weights: Weights,
    start: ModelStart,
    /// Θ̂(0), the prior's mean.
    prior: Theta,
    /// diag P(0)⁻¹ (0 for a held parameter).
    prior_info: Theta,
    /// The parameters fitted (not held).
    free: [bool; P],
    /// First sample in J.
    from: usize,
}

/// What one pass over the run gives at a Θ: the data term of J and its normal equations.
#[derive(Clone, Debug, PartialEq)]
pub struct Pass {
    /// Σ_k Σ_i (e_i/σ_i)².
    pub cost_data: f64,
    /// JᵀJ = Σ_k Σ_i S_iᵀ S_i / σ_i².
    pub jtj: [[f64; P]; P],
    /// Jᵀe = Σ_k Σ_i S_iᵀ e_i / σ_i² (e = y − w).
    pub jte: Theta,
}

/// State of one pass: [w, ẇ, S (12×9, row-major)].
const Z: usize = 2 * N + sensitivity::DIM;

impl<'a> Problem<'a> {
    /// The problem of `case` (of `meas`'s scenario) whose Gauss–Newton law gives the prior;
    /// samples before `skip` s left out. Errs for a case without a Gauss–Newton law (no
    /// prior covariance to weigh Θ̂(0) by).
    pub fn new(meas: &'a Measurements, case: &dyn CaseConfig, skip: f64) -> Result<Self, String> {
        let s = &meas.scenario;
        let gn = case
            .gauss_newton()
            .ok_or("the case runs no Gauss–Newton law: no prior covariance P(0)")?;
        let velocity = case.info().measures_velocity;
        let prior = s.theta0();
        let held = case.held();
        let prior_info = core::array::from_fn(|k| {
            let sd = match gn.prior_sd_g {
                Some(g) if k == THETA_G => g,
                _ => gn.prior_sd,
            } * prior[k].abs().max(GN_FLOOR);
            if held[k] || sd <= 0.0 {
                0.0
            } else {
                1.0 / (sd * sd)
            }
        });
        let from = if skip > 0.0 {
            libm::ceil(skip / s.dt) as usize
        } else {
            0
        };
        if from >= meas.len() {
            return Err(format!("no sample after the {skip} s skipped"));
        }
        Ok(Self {
            meas,
            gains: &s.controller,
            weights: Weights::new(&s.noise.assumed_std(), velocity),
            start: if velocity {
                meas.starts.0
            } else {
                meas.starts.1
            },
            prior,
            prior_info,
            free: core::array::from_fn(|k| !held[k]),
            from,
        })
    }

    /// The parameters fitted (not held).
    pub fn free(&self) -> [bool; P] {
        self.free
    }

    /// The prior's term of J at `theta`.
    pub fn prior_cost(&self, theta: &Theta) -> f64 {
        (0..P)
            .map(|k| self.prior_info[k] * (theta[k] - self.prior[k]).powi(2))
            .sum()
    }

    /// Whether the model with `theta` stays inside RK4's stability region (its attitude
    /// poles, as the run's divergence check).
    fn stable(&self, theta: &Theta) -> bool {
        let h = self.meas.scenario.dt;
        theta.iter().all(|v| v.is_finite())
            && (0..3).all(|j| {
                let lam =
                    attitude_stiffness(theta[2 + j], self.gains.kp_att[j], self.gains.kd_att[j]);
                lam * h <= crate::sim::case_run::RK4_REAL_LIMIT
            })
    }

    /// Integrates the model with `theta` held over the run, calling `visit(k, z)` at every
    /// sample k (z = [w, ẇ, S]); `None` if the model diverges.
    fn integrate(&self, theta: &Theta, mut visit: impl FnMut(usize, &[f64; Z])) -> Option<()> {
        if !self.stable(theta) {
            return None;
        }
        let s = &self.meas.scenario;
        let mut z = [0.0; Z];
        z[..N].copy_from_slice(&self.start.q0);
        z[N..2 * N].copy_from_slice(&self.start.qd0);
        let mut exo = ExoClock::new(s);
        let last = self.meas.len() - 1;
        for k in 0..=last {
            visit(k, &z);
            if k == last {
                break;
            }
            let x = exo.next_step();
            rk4_step(&mut z, s.dt, |st, zk, dz| {
                model_derivative(self.gains, theta, zk, &x[STAGE_TIME[st]], dz);
            });
            let bad = |v: &f64| !v.is_finite();
            if z[..N].iter().any(|v| v.abs() > OUTPUT_LIMIT) || z.iter().any(bad) {
                return None;
            }
        }
        Some(())
    }

    /// The model's [w, ẇ] at every sample with `theta` held (`None` if it diverges).
    pub fn trajectory(&self, theta: &Theta) -> Option<Vec<[f64; 2 * N]>> {
        let mut out = Vec::with_capacity(self.meas.len());
        self.integrate(theta, |_, z| out.push(z[..2 * N].try_into().unwrap()))?;
        Some(out)
    }

    /// The residuals (y_i − w_i)/σ_i of every sample in J, coordinate by coordinate
    /// (`None` if the model diverges).
    pub fn residuals(&self, theta: &Theta) -> Option<Vec<f64>> {
        let rows = self.rows();
        let tr = self.trajectory(theta)?;
        let mut out = Vec::new();
        for (k, w) in tr.iter().enumerate().skip(self.from) {
            for (i, &wt) in rows.iter().enumerate() {
                out.push((self.meas.samples[k][i] - w[i]) * wt);
            }
        }
        Some(out)
    }

    /// 1/σ of each row of [q, q̇] in J (0: not measured).
    fn rows(&self) -> [f64; 2 * N] {
        let qd = self.weights.qd.unwrap_or([0.0; N]);
        core::array::from_fn(|i| if i < N { self.weights.q[i] } else { qd[i - N] })
    }

    /// One pass at `theta`: J's data term and the normal equations (`None` if the model
    /// diverges).
    pub fn pass(&self, theta: &Theta) -> Option<Pass> {
        let rows = self.rows();
        let mut p = Pass {
            cost_data: 0.0,
            jtj: [[0.0; P]; P],
            jte: [0.0; P],
        };
        self.integrate(theta, |k, z| {
            if k < self.from {
                return;
            }
            let y = &self.meas.samples[k];
            for (i, &wt) in rows.iter().enumerate().filter(|r| *r.1 != 0.0) {
                let e = (y[i] - z[i]) * wt;
                p.cost_data += e * e;
                let r: [f64; P] = core::array::from_fn(|a| z[2 * N + i * P + a] * wt);
                for a in 0..P {
                    p.jte[a] += r[a] * e;
                    for b in a..P {
                        p.jtj[a][b] += r[a] * r[b];
                    }
                }
            }
        })?;
        for a in 0..P {
            for b in 0..a {
                p.jtj[a][b] = p.jtj[b][a];
            }
        }
        Some(p)
    }
}

/// d/dt [w, ẇ, S] of the model with Θ held: ẅ from the closed loop, Ṡ from the variational
/// equation along S's nine columns ([`sensitivity::derivative_along`]'s, with ẅ kept).
#[inline]
fn model_derivative(
    gains: &Gains,
    theta: &Theta,
    z: &[f64; Z],
    exo: &Exogenous,
    dz: &mut [f64; Z],
) {
    let w: &[f64; N] = z[..N].try_into().unwrap();
    let wd: &[f64; N] = z[N..2 * N].try_into().unwrap();
    let s = &z[2 * N..];
    let row = |i: usize| -> [f64; P] { s[i * P..(i + 1) * P].try_into().unwrap() };
    let dq: [[f64; P]; N] = core::array::from_fn(row);
    let dqd: [[f64; P]; N] = core::array::from_fn(|i| row(N + i));
    let (acc, dacc) = closed_loop_tangents(gains, (theta, &IDENTITY), (w, &dq), (wd, &dqd), exo);
    dz[..N].copy_from_slice(wd);
    dz[N..2 * N].copy_from_slice(&acc);
    dz[2 * N..2 * N + N * P].copy_from_slice(&s[N * P..]);
    for i in 0..N {
        dz[2 * N + (N + i) * P..2 * N + (N + i + 1) * P].copy_from_slice(&dacc[i]);
    }
}

/// The normal matrix H (+ μ on the scaled diagonal) of the free parameters, scaled by its
/// diagonal D = diag(H)^-½ and factored: held rows and columns are the identity's.
struct Factor {
    chol: Cholesky<f64, Const<P>>,
    d: Theta,
}

impl Factor {
    /// `None` if a free diagonal entry is not positive or the factorization fails.
    fn new(h: &[[f64; P]; P], free: &[bool; P], mu: f64) -> Option<Self> {
        let mut d = [0.0; P];
        for k in (0..P).filter(|&k| free[k]) {
            if !(h[k][k] > 0.0 && h[k][k].is_finite()) {
                return None;
            }
            d[k] = 1.0 / h[k][k].sqrt();
        }
        let m = SMatrix::<f64, P, P>::from_fn(|i, j| match (free[i], free[j]) {
            (true, true) => d[i] * h[i][j] * d[j] + if i == j { mu } else { 0.0 },
            _ if i == j => 1.0,
            _ => 0.0,
        });
        Some(Self {
            chol: m.cholesky()?,
            d,
        })
    }

    /// H⁻¹g (0 on the held parameters).
    fn solve(&self, g: &Theta) -> Theta {
        let gs = nalgebra::SVector::<f64, P>::from_fn(|k, _| self.d[k] * g[k]);
        let x = self.chol.solve(&gs);
        core::array::from_fn(|k| self.d[k] * x[k])
    }

    /// √diag H⁻¹ of the free parameters.
    fn sd(&self, free: &[bool; P]) -> [Option<f64>; P] {
        let inv = self.chol.inverse();
        core::array::from_fn(|k| free[k].then(|| self.d[k] * inv[(k, k)].max(0.0).sqrt()))
    }
}

/// The refined estimate of one case.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Refined {
    /// Θ̂ at the end of the fit (the recursive one if no step was accepted).
    pub theta_hat: Theta,
    /// Its σ from the final normal matrix: √diag (JᵀJ + P(0)⁻¹)⁻¹; `null` for a held
    /// parameter or where the matrix could not be factored.
    pub sd: [Option<f64>; P],
    /// |Θ̃_k| in % (θ8: 100·absolute), as Table II.
    pub theta_err_pct: Theta,
    /// |θ̂_k − θ_k| / (the run's Cramér–Rao bound σ_k), with the bound (`--crlb`).
    pub efficiency: Option<[Option<f64>; P]>,
    /// Trial steps taken (passes over the run after the first).
    pub iterations: usize,
    /// Whether the last undamped step was below `step_tol` σ on every free parameter.
    pub converged: bool,
    /// J at the recursive Θ̂ (`null` if its model diverged or the fit could not start).
    pub cost_before: Option<f64>,
    /// J at the refined Θ̂.
    pub cost_after: Option<f64>,
    /// Samples in J (× coordinates measured: J's data term has this many squares per
    /// coordinate).
    pub samples: usize,
    /// Why the fit stopped unconverged or did not start (`null` when converged).
    pub note: Option<String>,
}

impl Refined {
    /// No fit: Θ̂ left at `start`, with the reason.
    pub fn not_started(start: &Theta, truth: &Theta, note: String) -> Self {
        Self {
            theta_hat: *start,
            sd: [None; P],
            theta_err_pct: theta_error_pct(truth, start),
            efficiency: None,
            iterations: 0,
            converged: false,
            cost_before: None,
            cost_after: None,
            samples: 0,
            note: Some(note),
        }
    }
}

/// The normal equations' right-hand side at `theta`: Jᵀe − P(0)⁻¹(Θ − Θ̂(0)), 0 on held
/// parameters.
fn gradient(pb: &Problem, pass: &Pass, theta: &Theta) -> Theta {
    core::array::from_fn(|k| {
        if pb.free[k] {
            pass.jte[k] - pb.prior_info[k] * (theta[k] - pb.prior[k])
        } else {
            0.0
        }
    })
}

/// H = JᵀJ + P(0)⁻¹.
fn hessian(pb: &Problem, pass: &Pass) -> [[f64; P]; P] {
    let mut h = pass.jtj;
    for k in 0..P {
        h[k][k] += pb.prior_info[k];
    }
    h
}

/// Fits `pb` from `start` (see the module documentation); `truth` only for the reported
/// error. Never panics; a fit that cannot start or stops unconverged says why in `note`.
pub fn fit(pb: &Problem, start: &Theta, truth: &Theta, settings: &RefineSettings) -> Refined {
    let Some(mut cur) = pb.pass(start) else {
        return Refined::not_started(start, truth, "the model diverges at the start Θ̂".into());
    };
    let mut theta = *start;
    let mut cost = cur.cost_data + pb.prior_cost(&theta);
    let cost_before = cost;
    let (mut mu, mut iterations, mut sd) = (0.0, 0, [None; P]);
    let note = loop {
        let Some(f) = Factor::new(&hessian(pb, &cur), &pb.free, 0.0) else {
            break Some("the normal matrix could not be factored".to_string());
        };
        sd = f.sd(&pb.free);
        let g = gradient(pb, &cur, &theta);
        let step = f.solve(&g);
        let small = (0..P).all(|k| sd[k].is_none_or(|s| step[k].abs() <= settings.step_tol * s));
        if std::env::var("CLOE_REFINE_DEBUG").is_ok() {
            let r: Vec<String> = (0..P).map(|k| sd[k].map_or("-".into(), |s| format!("{:.2e}", step[k] / s))).collect();
            eprintln!("it {iterations} J {cost:.6e} mu {mu:e} step/sd {r:?} theta {theta:?}");
        }
        if small {
            break None;
        }
        let mut accepted = false;
        while iterations < settings.max_iterations && mu <= 1e8 {
            iterations += 1;
            let trial = if mu == 0.0 {
                Some(step)
            } else {
                Factor::new(&hessian(pb, &cur), &pb.free, mu).map(|f| f.solve(&g))
            };
            let cand: Option<Theta> = trial.map(|d| core::array::from_fn(|k| theta[k] + d[k]));
            let next = cand.and_then(|c| pb.pass(&c).map(|p| (c, p)));
            match next {
                Some((c, p)) if p.cost_data + pb.prior_cost(&c) < cost => {
                    cost = p.cost_data + pb.prior_cost(&c);
                    (theta, cur, accepted) = (c, p, true);
                    mu = if mu <= 1e-3 { 0.0 } else { mu / 10.0 };
                    break;
                }
                _ => mu = if mu == 0.0 { 1e-3 } else { mu * 10.0 },
            }
        }
        if !accepted {
            break Some(if iterations >= settings.max_iterations {
                format!(
                    "{} trial steps without convergence",
                    settings.max_iterations
                )
            } else {
                "no damped step decreases J".to_string()
            });
        }
    };
    Refined {
        theta_hat: theta,
        sd,
        theta_err_pct: theta_error_pct(truth, &theta),
        efficiency: None,
        iterations,
        converged: note.is_none(),
        cost_before: Some(cost_before),
        cost_after: Some(cost),
        samples: pb.meas.len() - pb.from,
        note,
    }
}

/// Refines case `case` (a case of `meas`'s scenario) from its recursive estimate `start`.
pub fn refine_case(
    meas: &Measurements,
    case: &dyn CaseConfig,
    start: &Theta,
    settings: &RefineSettings,
) -> Refined {
    let truth = meas.scenario.theta_true();
    match Problem::new(meas, case, settings.skip) {
        Ok(pb) => fit(&pb, start, &truth, settings),
        Err(e) => Refined::not_started(start, &truth, e),
    }
}
