//! Plant and estimators stepped together, with metrics and a decimated history.
//!
//! Timeline of one step k (t_k = k·dt): the measurement y_k = q(t_k) + n_k is sampled
//! (noise drawn, metrics accumulated, history recorded every `record_every` steps), then the
//! plant and every live estimator take one joint RK4 step to t_{k+1}, the estimators seeing
//! q(t) + n_k over the step. The run takes `steps()` steps and samples N + 1 instants.

use crate::controller::{ClosedLoop, Exogenous, Gains, closed_loop};
use crate::estimator::admittance::Admittance;
use crate::estimator::nested::Nested;
use crate::estimator::physics::Physics;
use crate::estimator::{Divergence, Estimator, ModelStart, PlantState, StepContext};
use crate::excitation::StageClock;
use crate::integrator::{STAGE_TIME, rk4_step};
use crate::monitor::{
    ExcitationMonitor, PracticalBound, closed_loop_gains, lyapunov_v, lyapunov_w,
};
use crate::noise::{MeasurementNoise, NoiseSource};
use crate::quadcopter::{N, P, Theta, attitude_stiffness};
use crate::reference::ReferenceSample;
use crate::report::{CaseMetrics, CaseReport, Peaks, Report};
use crate::scenario::{ConfigError, ModelStartChoice, Scenario};

/// Decimated time series of one case. A diverged case stops recording, so its series may be
/// shorter than [`History::t`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseHistory {
    /// Model output w, one series per coordinate.
    pub w: [Vec<f64>; N],
    /// Θ̂, one series per parameter.
    pub theta: [Vec<f64>; P],
    /// V (eq. 9) for Case 1, W (eq. 23) for Cases 2/3, against the truth.
    pub lyapunov: Vec<f64>,
    /// Case 1: ‖E‖ = ‖(‖e‖, ‖ė‖)‖ against the truth (empty for Cases 2/3).
    pub error_norm: Vec<f64>,
    /// Case 1: Theorem 1's practical bound μ1 (empty for Cases 2/3).
    pub mu1: Vec<f64>,
}

/// Decimated time series of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// True q.
    pub q: [Vec<f64>; N],
    /// Measured q.
    pub y: [Vec<f64>; N],
    /// Per enabled case, in case order.
    pub cases: Vec<CaseHistory>,
}

/// One running estimator with its bookkeeping.
#[derive(Clone, Debug)]
pub struct CaseRun {
    /// The estimator.
    pub estimator: Estimator,
    /// Error sums.
    pub metrics: CaseMetrics,
    /// Set when the case was stopped.
    pub divergence: Option<Divergence>,
    /// Persistent-excitation monitor of its update regressor.
    pub monitor: ExcitationMonitor,
    /// Theorem 1's practical bound (Case 1 only).
    pub bound: Option<PracticalBound>,
}

/// A running scenario.
#[derive(Clone, Debug)]
pub struct Simulation {
    scenario: Scenario,
    theta: Theta,
    steps: u64,
    step: u64,
    plant: PlantState,
    noise_source: NoiseSource,
    noise: MeasurementNoise,
    cases: Vec<CaseRun>,
    history: History,
    plant_failure: Option<Divergence>,
    /// η at the stage times, by rotations (see [`StageClock`]).
    clock: StageClock,
    /// The reference at the end of the previous step (= the start of this one).
    reference_next: ReferenceSample,
    /// Peak inputs and angles of the drone so far.
    peaks: Peaks,
    /// K1, K2 of the error dynamics (3) (diagonals).
    gains_k: ([f64; N], [f64; N]),
}

/// Reference and excitation of scenario `s` at time `t` (s), evaluated directly (the
/// simulation itself uses the equivalent [`StageClock`]).
pub fn exogenous(s: &Scenario, t: f64) -> Exogenous {
    let (eta, eta_dot) = s.excitation.eval(t);
    Exogenous {
        t,
        reference: s.reference.sample(t),
        eta,
        eta_dot,
    }
}

impl Simulation {
    /// Validates the scenario and sets up the run at t = 0 (first sample taken).
    pub fn new(scenario: Scenario) -> Result<Self, ConfigError> {
        scenario.validate()?;
        let theta = scenario.theta_true();
        let (std_q, std_qd) = scenario.noise.std();
        let mut noise_source = NoiseSource::new(scenario.seed, std_q, std_qd);
        let noise = noise_source.draw();
        let mut plant = [0.0; 2 * N];
        plant[..N].copy_from_slice(&scenario.initial_state.q);
        plant[N..].copy_from_slice(&scenario.initial_state.qdot);

        let truth = ModelStart {
            q0: scenario.initial_state.q,
            qd0: scenario.initial_state.qdot,
        };
        let measured_q: [f64; N] = core::array::from_fn(|i| plant[i] + noise.q[i]);
        let measured_qd: [f64; N] = core::array::from_fn(|i| plant[N + i] + noise.qd[i]);
        let (start_full, start_partial) = match scenario.model_start {
            ModelStartChoice::Truth => (truth, truth),
            ModelStartChoice::Measured => (
                ModelStart {
                    q0: measured_q,
                    qd0: measured_qd,
                },
                ModelStart {
                    q0: measured_q,
                    qd0: [0.0; N],
                },
            ),
        };
        let th0 = scenario.theta0();
        let g = &scenario.controller;
        let c = &scenario.cases;
        let mut estimators = Vec::new();
        if c.physics.enabled {
            estimators.push(Estimator::Physics(Physics::new(
                g.clone(),
                c.physics.gamma,
                c.physics.law.clone(),
                th0,
                &start_full,
            )));
        }
        if c.admittance.enabled {
            estimators.push(Estimator::Admittance(Admittance::new(
                scenario.dt,
                g.clone(),
                c.admittance.gamma,
                c.admittance.law.clone(),
                c.admittance.lambda1,
                c.admittance.lambda2,
                th0,
                &start_partial,
            )));
        }
        if c.nested.enabled {
            estimators.push(Estimator::Nested(Nested::new(
                scenario.dt,
                g.clone(),
                c.nested.gamma,
                c.nested.law.clone(),
                c.nested.lambda,
                th0,
                &start_partial,
            )));
        }
        let gains_k = {
            let (kp, kd) = scenario.controller.per_coordinate();
            closed_loop_gains(&theta, &kp, &kd)
        };
        let steps = scenario.steps();
        let capacity = (steps / scenario.record_every as u64 + 2) as usize;
        let series = || Vec::with_capacity(capacity);
        let history = History {
            t: series(),
            q: core::array::from_fn(|_| series()),
            y: core::array::from_fn(|_| series()),
            cases: estimators
                .iter()
                .map(|_| CaseHistory {
                    w: core::array::from_fn(|_| series()),
                    theta: core::array::from_fn(|_| series()),
                    lyapunov: series(),
                    error_norm: series(),
                    mu1: series(),
                })
                .collect(),
        };
        let cases = estimators
            .into_iter()
            .map(|estimator| CaseRun {
                bound: matches!(estimator, Estimator::Physics(_)).then(|| {
                    PracticalBound::new(
                        &gains_k.0,
                        &gains_k.1,
                        scenario.monitor_window,
                        scenario.dt,
                    )
                }),
                estimator,
                metrics: CaseMetrics::default(),
                divergence: None,
                monitor: ExcitationMonitor::new(scenario.monitor_window, scenario.dt),
            })
            .collect();
        let clock = StageClock::new(&scenario.excitation, scenario.dt);
        let reference_next = scenario.reference.sample(0.0);
        let mut sim = Self {
            gains_k,
            peaks: Peaks::default(),
            clock,
            reference_next,
            scenario,
            theta,
            steps,
            step: 0,
            plant,
            noise_source,
            noise,
            cases,
            history,
            plant_failure: None,
        };
        sim.observe();
        Ok(sim)
    }

    /// Accumulates metrics of the current sample and records history when due.
    fn observe(&mut self) {
        let record =
            self.step.is_multiple_of(self.scenario.record_every as u64) || self.step == self.steps;
        let q: [f64; N] = self.plant[..N].try_into().unwrap();
        let qd: [f64; N] = self.plant[N..].try_into().unwrap();
        let y: [f64; N] = core::array::from_fn(|i| q[i] + self.noise.q[i]);
        let (k1, k2) = &self.gains_k;
        let t = self.time();
        if record {
            self.history.t.push(self.time());
            for i in 0..N {
                self.history.q[i].push(q[i]);
                self.history.y[i].push(y[i]);
            }
        }
        for i in 0..3 {
            self.peaks.angle_deg[i] = self.peaks.angle_deg[i].max(q[3 + i].abs().to_degrees());
        }
        let in_window = self.time() >= self.scenario.metrics_start;
        for (run, hist) in self.cases.iter_mut().zip(self.history.cases.iter_mut()) {
            if run.divergence.is_some() {
                continue;
            }
            let w = run.estimator.output();
            if in_window {
                run.metrics.add(&q, &y, &w);
            }
            if record {
                let th = run.estimator.theta_hat();
                for i in 0..N {
                    hist.w[i].push(w[i]);
                }
                for k in 0..P {
                    hist.theta[k].push(th[k]);
                }
                let gamma = run.estimator.gain().diagonal(t);
                hist.lyapunov.push(match &run.estimator {
                    Estimator::Physics(p) => {
                        let wd = p.output_rate();
                        let e: [f64; N] = core::array::from_fn(|i| q[i] - w[i]);
                        let ed: [f64; N] = core::array::from_fn(|i| qd[i] - wd[i]);
                        // ‖(‖e‖, ‖ė‖)‖ with sqrt only: f64::hypot is the platform's and would
                        // differ between native and WebAssembly builds.
                        let sq = |v: &[f64; N]| v.iter().map(|x| x * x).sum::<f64>();
                        hist.error_norm.push((sq(&e) + sq(&ed)).sqrt());
                        if let Some(mu) = run.bound.as_ref().and_then(|b| b.mu1()) {
                            hist.mu1.push(mu);
                        }
                        lyapunov_v(&e, &ed, &self.theta, &th, &gamma, k1, k2)
                    }
                    _ => lyapunov_w(&self.theta, &th, &gamma),
                });
            }
        }
    }

    /// Advances by one integration step (no-op when done).
    pub fn step_once(&mut self) {
        if self.done() {
            return;
        }
        let h = self.scenario.dt;
        let t = self.time();
        let eta = self.clock.next_step();
        let reference = [
            self.reference_next,
            self.scenario.reference.sample(t + 0.5 * h),
            self.scenario.reference.sample(t + h),
        ];
        self.reference_next = reference[2];
        let exo: [Exogenous; 3] = core::array::from_fn(|j| Exogenous {
            t: t + [0.0, 0.5, 1.0][j] * h,
            reference: reference[j],
            eta: eta[j].0,
            eta_dot: eta[j].1,
        });
        let mut stages = [[0.0; 2 * N]; 4];
        let gains = &self.scenario.controller;
        let theta = &self.theta;
        let mut u0 = [0.0; 4];
        let mut qdd0 = [0.0; N];
        let plant0 = self.plant;
        rk4_step(&mut self.plant, h, |k, y, dy| {
            stages[k] = *y;
            let cl;
            (*dy, cl) = plant_closed_loop(gains, theta, y, &exo[STAGE_TIME[k]]);
            if k == 0 {
                u0 = cl.u;
                qdd0 = cl.accel;
            }
        });
        for i in 0..4 {
            self.peaks.input[i] = self.peaks.input[i].max(u0[i].abs());
        }
        let ctx = StepContext {
            plant: &stages,
            exo: &exo,
            noise: &self.noise,
        };
        let t_next = (self.step + 1) as f64 * h;
        for run in self.cases.iter_mut() {
            if run.divergence.is_some() {
                continue;
            }
            // e, ė, Θ̂ at the step's start, for Theorem 1's ε_w.
            let before = match (&run.estimator, run.bound.is_some()) {
                (Estimator::Physics(p), true) => Some((p.output(), p.output_rate(), p.theta_hat())),
                _ => None,
            };
            run.estimator.step(h, &ctx);
            if let (Some((w, wd, th0)), Some(bound), Estimator::Physics(p)) =
                (before, run.bound.as_mut(), &run.estimator)
            {
                let (k1, k2) = &self.gains_k;
                let tilde: Theta = core::array::from_fn(|k| th0[k] - theta[k]);
                let phi_t = crate::quadcopter::sparse_apply(&p.regressor, &tilde);
                let mut n2 = 0.0;
                for i in 0..N {
                    let (e, ed) = (plant0[i] - w[i], plant0[N + i] - wd[i]);
                    let eps = (qdd0[i] - p.accel[i]) + k1[i] * e + k2[i] * ed + phi_t[i];
                    n2 += eps * eps;
                }
                bound.add(n2.sqrt());
            }
            let gamma = run.estimator.gain().diagonal(t);
            run.monitor
                .add(run.estimator.update_regressor(), &gamma, t_next);
            if let Err(reason) = run
                .estimator
                .check()
                .and_then(|()| check_model_stiffness(&run.estimator.theta_hat(), gains, h))
            {
                run.divergence = Some(Divergence {
                    time: t_next,
                    reason,
                });
            }
        }
        self.step += 1;
        if let Err(reason) = check_plant(&self.plant) {
            let d = Divergence {
                time: t_next,
                reason: format!("the simulated drone itself diverged: {reason}"),
            };
            for run in self.cases.iter_mut().filter(|r| r.divergence.is_none()) {
                run.divergence = Some(d.clone());
            }
            self.plant_failure = Some(d);
            return;
        }
        self.noise = self.noise_source.draw();
        self.observe();
    }

    /// Advances by up to `n` steps; returns the number taken.
    pub fn step_n(&mut self, n: u64) -> u64 {
        let mut taken = 0;
        while taken < n && !self.done() {
            self.step_once();
            taken += 1;
        }
        taken
    }

    /// Runs to the horizon (or until every case has stopped).
    pub fn run_to_end(&mut self) {
        while !self.done() {
            self.step_once();
        }
    }

    /// True when the horizon is reached, the drone diverged, or every case has stopped.
    pub fn done(&self) -> bool {
        self.step >= self.steps
            || self.plant_failure.is_some()
            || self.cases.iter().all(|c| c.divergence.is_some())
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.scenario.dt
    }

    /// Steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        self.step
    }

    /// Total steps of the run.
    pub fn steps_total(&self) -> u64 {
        self.steps
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The drone's state [q, q̇].
    pub fn plant_state(&self) -> &PlantState {
        &self.plant
    }

    /// The running cases.
    pub fn cases(&self) -> &[CaseRun] {
        &self.cases
    }

    /// The decimated history.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Set when the simulated drone itself diverged.
    pub fn plant_failure(&self) -> Option<&Divergence> {
        self.plant_failure.as_ref()
    }

    /// Tables II/III and the extra metrics at the current time.
    pub fn report(&self) -> Report {
        Report {
            time: self.time(),
            horizon: self.steps as f64 * self.scenario.dt,
            done: self.done(),
            plant_diverged: self.plant_failure.is_some(),
            peaks: self.peaks,
            cases: self
                .cases
                .iter()
                .map(|c| {
                    let mut r = CaseReport::new(
                        c.estimator.case(),
                        &self.theta,
                        &c.estimator.theta_hat(),
                        &c.metrics,
                        c.divergence.as_ref(),
                    );
                    r.excitation = c.monitor.last().cloned();
                    r
                })
                .collect(),
        }
    }
}

/// The drone's closed-loop vector field: d/dt [q, q̇] = [q̇, Φ(q, q̇, u)ᵀ Θ] with u from the
/// controller of Section V.
#[inline]
pub fn plant_derivative(
    gains: &Gains,
    theta: &Theta,
    y: &PlantState,
    exo: &Exogenous,
) -> PlantState {
    plant_closed_loop(gains, theta, y, exo).0
}

/// [`plant_derivative`] together with the controller's evaluation (u, Φ, q̈) it came from.
#[inline]
pub fn plant_closed_loop(
    gains: &Gains,
    theta: &Theta,
    y: &PlantState,
    exo: &Exogenous,
) -> (PlantState, ClosedLoop) {
    let q: &[f64; N] = y[..N].try_into().unwrap();
    let qd: &[f64; N] = y[N..].try_into().unwrap();
    let cl = closed_loop(gains, theta, q, qd, exo);
    let mut dy = [0.0; 2 * N];
    dy[..N].copy_from_slice(qd);
    dy[N..].copy_from_slice(&cl.accel);
    (dy, cl)
}

/// RK4's stability limit on the negative real axis (h·λ).
const RK4_REAL_LIMIT: f64 = 2.785;

/// An estimate θ̂3…θ̂5 so large that the model's attitude pole θ̂·k_d leaves RK4's stability
/// region would blow up within a few steps: stop the case now with the reason.
fn check_model_stiffness(th: &Theta, gains: &Gains, h: f64) -> Result<(), String> {
    for j in 0..3 {
        let lam = attitude_stiffness(th[2 + j], gains.kp_att[j], gains.kd_att[j]);
        if lam * h > RK4_REAL_LIMIT {
            return Err(format!(
                "estimate θ̂{} = {:.4e} puts the model's attitude pole at {lam:.1} rad/s, beyond \
                 RK4's stability limit {:.1} rad/s for dt = {h}",
                j + 3,
                th[2 + j],
                RK4_REAL_LIMIT / h
            ));
        }
    }
    Ok(())
}

/// Largest |q| (m or rad) of the drone before the run is stopped.
const PLANT_LIMIT: f64 = 1e5;

fn check_plant(y: &PlantState) -> Result<(), String> {
    for (i, v) in y.iter().enumerate() {
        if !v.is_finite() || v.abs() > PLANT_LIMIT {
            return Err(format!("state component {i} = {v:.3e}"));
        }
    }
    Ok(())
}
