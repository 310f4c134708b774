//! The drone and the enabled cases stepped together, with metrics, monitors and a
//! decimated history; and incremental re-runs: [`Simulation::update`] re-runs only the
//! cases whose settings changed, against the recorded drone ([`Tape`]).
//!
//! Timeline of one step k (t_k = k·dt): the measurement y_k = q(t_k) + n_k is sampled
//! (metrics accumulated, history recorded every `record_every` steps), then the drone and
//! every live estimator take one joint RK4 step to t_{k+1}, the estimators seeing
//! q(t) + n_k over the step. The run takes `steps()` steps and samples N + 1 instants.

use crate::error::ConfigError;
use crate::error::Divergence;
use crate::estimator::{Build, CaseConfig, ModelStart};
use crate::inputs::step::PlantState;
use crate::model::quadcopter::{N, P, Theta};
use crate::monitor::alarm::Detector;
use crate::monitor::metrics::{CaseMetrics, Peaks};
use crate::monitor::theory::ExcitationMonitor;
use crate::scenario::{ModelStartChoice, Scenario};
use crate::sim::case_run::{CaseRun, Window};
use crate::sim::drone::{Drone, DroneStep, ExoClock, Sample};
use crate::sim::forecast::Forecaster;
use crate::sim::history::{CaseHistory, History};
use crate::sim::tape::Tape;

/// What [`Simulation::update`] re-ran.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Rerun {
    /// True if the drone (and so every case) was re-run from t = 0.
    pub drone: bool,
    /// Numbers of the cases re-run from t = 0 (rebuilt and replayed).
    pub cases: Vec<u8>,
}

/// A running scenario.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// The scenario as given (what [`Simulation::scenario`] returns).
    given: Scenario,
    /// What the run uses: [`Scenario::effective`] of `given`.
    scenario: Scenario,
    steps: u64,
    drone: Drone,
    /// Whether the drone is to be recorded (see [`Simulation::recording`]).
    record: bool,
    /// The drone as recorded for re-runs (`None` if not asked for or over budget).
    tape: Option<Tape>,
    cases: Vec<CaseRun>,
    history: History,
    /// The drone's current step, as the estimators see it (a buffer reused every step).
    buf: Box<DroneStep>,
}

impl Simulation {
    /// Validates the scenario and sets up the run at t = 0 (first sample taken).
    pub fn new(scenario: Scenario) -> Result<Self, ConfigError> {
        Self::build(scenario, false)
    }

    /// As [`Simulation::new`], also recording the drone (a [`Tape`], if within its budget)
    /// so that [`Simulation::update`] can re-run single cases.
    pub fn recording(scenario: Scenario) -> Result<Self, ConfigError> {
        Self::build(scenario, true)
    }

    fn build(given: Scenario, record: bool) -> Result<Self, ConfigError> {
        given.validate()?;
        let scenario = given.effective();
        let drone = Drone::new(&scenario);
        let steps = scenario.steps();
        let tape = if record {
            Tape::new(&drone, steps)
        } else {
            None
        };
        let capacity = history_capacity(&scenario);
        let series = || Vec::with_capacity(capacity);
        let varying = !scenario.plant.events.is_empty();
        let mut sim = Self {
            history: History {
                t: series(),
                q: core::array::from_fn(|_| series()),
                y: core::array::from_fn(|_| series()),
                theta_true: core::array::from_fn(|_| Vec::new()),
                cases: Vec::new(),
            },
            steps,
            drone,
            record,
            tape,
            cases: Vec::new(),
            buf: Box::default(),
            given,
            scenario,
        };
        let numbers: Vec<u8> = enabled(&sim.scenario).map(|c| c.info().number).collect();
        for n in numbers {
            let (run, hist) = sim.new_case(n);
            sim.cases.push(run);
            sim.history.cases.push(hist);
        }
        if varying {
            sim.history.theta_true = core::array::from_fn(|_| series());
        }
        sim.observe();
        Ok(sim)
    }

    /// Builds case number `number` at t = 0 (before its first sample).
    fn new_case(&self, number: u8) -> (CaseRun, CaseHistory) {
        let s = &self.scenario;
        let config = s
            .cases
            .all()
            .into_iter()
            .find(|c| c.info().number == number)
            .expect("a registered case");
        // The first sample: the drone's current one at t = 0, else from the tape.
        let first = match &self.tape {
            Some(t) => t.first_sample(self.drone.state()),
            None => {
                debug_assert_eq!(self.drone.steps_taken(), 0);
                self.drone.sample()
            }
        };
        let (start_full, start_partial) = model_starts(s, &first);
        let build = Build {
            dt: s.dt,
            gains: &s.controller,
            theta0: s.theta0(),
            start_full,
            start_partial,
            monitor_window: s.monitor_window,
            noise_std: s.noise.assumed_std(),
            truth_theta: s.theta_true(),
        };
        let run = CaseRun {
            estimator: config.build(&build),
            metrics: CaseMetrics::default(),
            divergence: None,
            monitor: ExcitationMonitor::new(s.monitor_window, s.dt),
            detector: s
                .alarm
                .enabled
                .then(|| Detector::new(&s.alarm, &s.noise.assumed_std().0, s.dt)),
            forecaster: s.forecast.enabled.then(|| Forecaster::new(s)),
            held_at: None,
        };
        let hist = CaseHistory::new(config.info().theory, history_capacity(s));
        (run, hist)
    }

    fn record_due(&self, step: u64) -> bool {
        step.is_multiple_of(self.scenario.record_every as u64) || step == self.steps
    }

    /// The sums a sample at time `t` (= step·dt) enters: the whole run's from
    /// `metrics_start` on, the second half's where also t ≥ horizon/2 (horizon = steps·dt,
    /// the report's).
    fn window(&self, t: f64) -> Window {
        let metrics = t >= self.scenario.metrics_start;
        Window {
            metrics,
            late: metrics && t >= self.late_start(),
        }
    }

    /// Start of the second half of the run: horizon/2 (s), horizon = steps·dt.
    pub fn late_start(&self) -> f64 {
        self.steps as f64 * self.scenario.dt / 2.0
    }

    /// Accumulates metrics of the current sample and records history when due.
    fn observe(&mut self) {
        let step = self.drone.steps_taken();
        let record = self.record_due(step);
        let s = self.drone.sample();
        let theta = *self.drone.theta();
        if record {
            self.history.t.push(s.t);
            for i in 0..N {
                self.history.q[i].push(s.q[i]);
                self.history.y[i].push(s.y[i]);
            }
            if !self.scenario.plant.events.is_empty() {
                for k in 0..P {
                    self.history.theta_true[k].push(theta[k]);
                }
            }
        }
        let window = self.window(s.t);
        for (run, hist) in self.cases.iter_mut().zip(self.history.cases.iter_mut()) {
            run.observe(&s, &theta, window, hist, record);
        }
    }

    /// Advances by one integration step (no-op when done).
    pub fn step_once(&mut self) {
        if self.done() {
            return;
        }
        let h = self.scenario.dt;
        let d = &mut *self.buf;
        self.drone.step(d);
        if let Some(tape) = self.tape.as_mut() {
            tape.record(d);
        }
        let ctx = d.context();
        for run in self.cases.iter_mut() {
            run.step(&ctx, (d.t, d.t_next), h, &self.scenario.controller);
        }
        if let Some(f) = self.drone.failure() {
            for run in self.cases.iter_mut().filter(|r| r.divergence.is_none()) {
                run.divergence = Some(f.clone());
            }
            return;
        }
        self.observe();
    }

    /// Replaces the scenario and re-runs, from t = 0 up to the current time, only what the
    /// change affects: if the drone is the same ([`Scenario::same_drone`]) and was recorded,
    /// only the cases whose settings changed (all enabled cases if a shared case setting
    /// changed) are rebuilt and replayed against the [`Tape`]; unchanged cases keep their
    /// state; disabled ones are dropped. Otherwise everything restarts at t = 0. The result
    /// is bit for bit that of a fresh run of `next` stepped to the same time (tested).
    pub fn update(&mut self, next: Scenario) -> Result<Rerun, ConfigError> {
        next.validate()?;
        let given = next;
        let next = given.effective();
        let replay = self.tape.is_some() && self.scenario.same_drone(&next);
        if !replay {
            // The old tape goes first: the new run's is not held beside it (a WebAssembly
            // memory keeps the most it ever held).
            self.tape = None;
            *self = Self::build(given, self.record)?;
            return Ok(Rerun {
                drone: true,
                cases: self.case_numbers(),
            });
        }
        let shared_changed = !self.scenario.same_case_context(&next);
        let old_json = serde_json::to_value(&self.scenario.cases).expect("cases serialize");
        let new_json = serde_json::to_value(&next.cases).expect("cases serialize");
        let mut old: Vec<Option<(CaseRun, CaseHistory)>> = std::mem::take(&mut self.cases)
            .into_iter()
            .zip(std::mem::take(&mut self.history.cases))
            .map(Some)
            .collect();
        self.scenario = next;
        self.given = given;
        let mut rerun = Vec::new();
        let numbers: Vec<(u8, &'static str)> = enabled(&self.scenario)
            .map(|c| (c.info().number, c.info().key))
            .collect();
        for (number, key) in numbers {
            let kept = old
                .iter_mut()
                .find(|o| {
                    o.as_ref()
                        .is_some_and(|(r, _)| r.estimator.info().number == number)
                })
                .and_then(Option::take);
            let same = old_json.get(key) == new_json.get(key);
            match kept {
                Some(pair) if same && !shared_changed => {
                    self.cases.push(pair.0);
                    self.history.cases.push(pair.1);
                }
                _ => {
                    let (mut run, mut hist) = self.new_case(number);
                    self.replay(&mut run, &mut hist);
                    self.cases.push(run);
                    self.history.cases.push(hist);
                    rerun.push(number);
                }
            }
        }
        Ok(Rerun {
            drone: false,
            cases: rerun,
        })
    }

    /// Replays a freshly built case against the tape up to the current step.
    fn replay(&self, run: &mut CaseRun, hist: &mut CaseHistory) {
        let tape = self.tape.as_ref().expect("replay needs a tape");
        let now = self.drone.steps_taken() as usize;
        let h = self.scenario.dt;
        let mut exo = ExoClock::new(&self.scenario);
        let mut drone = tape.replay();
        loop {
            let k = drone.step();
            if k == now && self.drone.failure().is_some() {
                // The drone diverged in the last step: no sample after it.
                if run.divergence.is_none() {
                    run.divergence = self.drone.failure().cloned();
                }
                break;
            }
            let s = drone.sample(self.drone.state());
            let theta = drone.theta();
            let window = self.window(s.t);
            let record = self.record_due(k as u64);
            run.observe(&s, &theta, window, hist, record);
            if k == now {
                break;
            }
            let exo = exo.next_step();
            let (ctx, times) = drone.context(&exo);
            run.step(&ctx, times, h, &self.scenario.controller);
            drone.advance();
        }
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
        self.drone.steps_taken() >= self.steps
            || self.drone.failure().is_some()
            || self.cases.iter().all(|c| c.divergence.is_some())
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.drone.time()
    }

    /// Steps taken so far.
    pub fn steps_taken(&self) -> u64 {
        self.drone.steps_taken()
    }

    /// Total steps of the run.
    pub fn steps_total(&self) -> u64 {
        self.steps
    }

    /// The scenario as given.
    // The given scenario, not the effective one the field `scenario` holds.
    #[allow(clippy::misnamed_getters)]
    pub fn scenario(&self) -> &Scenario {
        &self.given
    }

    /// The scenario the run uses ([`Scenario::effective`] of the given one: the same unless
    /// `prior_adapted`).
    pub fn effective_scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The drone's state [q, q̇].
    pub fn plant_state(&self) -> &PlantState {
        self.drone.state()
    }

    /// The drone's true Θ now (at the end of the run: the final truth, Table II's).
    pub fn theta_true(&self) -> &Theta {
        self.drone.theta()
    }

    /// The drone's peak inputs and angles so far.
    pub fn peaks(&self) -> Peaks {
        self.drone.peaks()
    }

    /// The running cases.
    pub fn cases(&self) -> &[CaseRun] {
        &self.cases
    }

    /// Numbers of the running cases, in order.
    pub fn case_numbers(&self) -> Vec<u8> {
        self.cases
            .iter()
            .map(|c| c.estimator.info().number)
            .collect()
    }

    /// The decimated history.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Whether the drone is recorded (re-runs of single cases possible).
    pub fn is_recording(&self) -> bool {
        self.tape.is_some()
    }

    /// Set when the simulated drone itself diverged.
    pub fn plant_failure(&self) -> Option<&Divergence> {
        self.drone.failure()
    }
}

/// Where the estimated models of scenario `s` start, given the drone's first sample `first`:
/// (a case measuring q̇, a case measuring q only) — the true initial state under
/// `model_start: truth`; else the first measurement, with ẇ(t0) = 0 for a case that does not
/// measure q̇.
pub fn model_starts(s: &Scenario, first: &Sample) -> (ModelStart, ModelStart) {
    let truth = ModelStart {
        q0: s.initial_state.q,
        qd0: s.initial_state.qdot,
    };
    match s.model_start {
        ModelStartChoice::Truth => (truth, truth),
        ModelStartChoice::Measured => (
            ModelStart {
                q0: first.y,
                qd0: first.yd,
            },
            ModelStart {
                q0: first.y,
                qd0: [0.0; N],
            },
        ),
    }
}

/// The enabled cases of a scenario, in case order.
fn enabled(s: &Scenario) -> impl Iterator<Item = &dyn CaseConfig> {
    s.cases.all().into_iter().filter(|c| c.enabled())
}

fn history_capacity(s: &Scenario) -> usize {
    (s.steps() / s.record_every as u64 + 2) as usize
}
