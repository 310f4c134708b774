//! WebAssembly bindings (compiled only for `wasm32`): a thin layer that converts types and
//! holds state. All numbers come from the same core as the CLI, so the page and `cloe run`
//! give the same bits for the same scenario.
//!
//! ```js
//! import init, { Playground, caseInfo, labels } from './pkg/cloe_drone.js';
//! await init();
//! const pg = new Playground({ horizon: 20, seed: 3 });   // missing fields take defaults
//! while (!pg.done()) pg.step(5000);
//! const t = pg.t(0), x = pg.trueState(0, 0), w1x = pg.output(0, 0, 0);
//! console.log(pg.report());
//! // A change of one case's settings re-runs that case only, against the recorded drone:
//! const s = pg.scenario(); s.cases.admittance.gamma[0] = 40;
//! pg.update(s);            // → { drone: false, cases: [2] }
//! ```
//!
//! Exports: `Playground` (stepwise runs, history getters, `update`), `SweepRunner` (one
//! scenario over seeds, with the core's statistics), `CramerRao` (the bound of a run, stepwise,
//! applied to estimates), `FamilyRunner` (`cloe family`, one run or
//! chunk of a drone's bound at a time), and the free functions
//! `defaultScenario`, `preset` (every name of `presetNames`), `presetNames`,
//! `validateScenario`, `normalizeScenario`, `caseInfo`, `labels`, `paperTables`.
//!
//! Errors: every throwing function throws a JS `Error` whose `message` names the field and
//! the allowed range and which carries `field` (a JSON path such as
//! `cases.admittance.lambda2[2]`, "" for the whole scenario) and `kind`
//! (`out_of_range`, `invalid_value`, `relation`, `wrong_type`, `unknown_field`, `not_json`;
//! `index` for a bad series index).
//!
//! Series getters copy the decimated history from index `from` on (so a page can fetch
//! only what is new since its last frame) into a fresh `Float64Array`.

use crate::analysis::report::Report;
use crate::error::{ConfigError, ErrorKind};
use crate::estimator::case_infos;
use crate::model::quadcopter::{COORD_NAMES, N, P, THETA_NAMES};
use crate::output::history_csv;
use crate::scenario::Scenario;
use crate::sim::simulation::Simulation;
use js_sys::Float64Array;
use serde::Serialize;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(start)]
fn start() {
    console_error_panic_hook::set_once();
}

/// A JS `Error` with `message`, `field` and `kind`.
fn js_error(message: &str, field: &str, kind: &str) -> JsValue {
    let err = js_sys::Error::new(message);
    let _ = js_sys::Reflect::set(&err, &"field".into(), &field.into());
    let _ = js_sys::Reflect::set(&err, &"kind".into(), &kind.into());
    err.into()
}

fn config_error(e: &ConfigError) -> JsValue {
    js_error(&e.to_string(), &e.field, e.kind.name())
}

fn to_js<T: Serialize + ?Sized>(v: &T) -> Result<JsValue, JsValue> {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| js_error(&format!("cannot convert to JS: {e}"), "", "internal"))
}

/// Parses a JS scenario object; `undefined`/`null` give the defaults.
///
/// The object goes through `JSON.stringify` and [`Scenario::from_json`], the very parser of
/// the CLI, rather than `serde_wasm_bindgen::Deserializer`: that deserializer reads only the
/// known fields of a struct, so it would silently accept unknown (mistyped) fields that the
/// CLI rejects. NaN and ±Infinity become `null` in JSON and are rejected with the field name.
fn scenario_from_js(value: JsValue) -> Result<Scenario, ConfigError> {
    if value.is_undefined() || value.is_null() {
        return Ok(Scenario::default());
    }
    let bad = |message: &str| ConfigError::new("", ErrorKind::NotJson(message.into()));
    if !value.is_object() || js_sys::Array::is_array(&value) {
        return Err(bad("the scenario must be an object"));
    }
    let text = js_sys::JSON::stringify(&value)
        .map_err(|_| bad("the scenario cannot be converted to JSON (cyclic or BigInt?)"))?;
    Scenario::from_json(&String::from(text))
}

fn slice_from(v: &[f64], from: usize) -> Float64Array {
    Float64Array::from(&v[from.min(v.len())..])
}

fn check_index(name: &str, v: usize, len: usize) -> Result<(), JsValue> {
    if v < len {
        Ok(())
    } else {
        let msg = format!(
            "{name} must be an integer in [0, {}], got {v}",
            len.saturating_sub(1)
        );
        Err(js_error(&msg, name, "index"))
    }
}

/// A running scenario for the page. It records the drone (within a memory budget) so that
/// `update` can re-run single cases.
#[wasm_bindgen]
pub struct Playground {
    sim: Simulation,
}

#[wasm_bindgen]
impl Playground {
    /// Builds and validates a scenario (a plain object; missing fields take the defaults).
    /// Throws an `Error` naming the field and the allowed range (with `.field`, `.kind`).
    #[wasm_bindgen(constructor)]
    pub fn new(scenario: JsValue) -> Result<Playground, JsValue> {
        let s = scenario_from_js(scenario).map_err(|e| config_error(&e))?;
        let sim = Simulation::recording(s).map_err(|e| config_error(&e))?;
        Ok(Self { sim })
    }

    /// Replaces the scenario, re-running only what the change affects (see
    /// `Simulation::update`): returns `{ drone, cases }`, `drone` true if everything
    /// restarted at t = 0, `cases` the case numbers re-run. The result equals a fresh
    /// `Playground` of the new scenario stepped to the same time, bit for bit. Throws like
    /// the constructor (the old run is kept).
    pub fn update(&mut self, scenario: JsValue) -> Result<JsValue, JsValue> {
        let s = scenario_from_js(scenario).map_err(|e| config_error(&e))?;
        let rerun = self.sim.update(s).map_err(|e| config_error(&e))?;
        to_js(&rerun)
    }

    /// Whether the drone is recorded (single-case re-runs possible; false beyond the
    /// memory budget of the recording).
    #[wasm_bindgen(js_name = isRecording)]
    pub fn is_recording(&self) -> bool {
        self.sim.is_recording()
    }

    /// Advances up to `n` integration steps of all cases; returns the number taken.
    pub fn step(&mut self, n: u32) -> u32 {
        self.sim.step_n(n as u64) as u32
    }

    /// Runs to the horizon (blocking; the page prefers `step` across frames or a worker).
    #[wasm_bindgen(js_name = runToEnd)]
    pub fn run_to_end(&mut self) {
        self.sim.run_to_end();
    }

    /// Restarts the same scenario from t = 0.
    pub fn reset(&mut self) {
        let s = self.sim.scenario().clone();
        self.sim =
            Simulation::recording(s).expect("a scenario that validated once validates again");
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// True at the horizon or when every case has stopped.
    pub fn done(&self) -> bool {
        self.sim.done()
    }

    /// Fraction of the run done, in [0, 1].
    pub fn progress(&self) -> f64 {
        self.sim.steps_taken() as f64 / self.sim.steps_total() as f64
    }

    /// Steps taken so far.
    #[wasm_bindgen(js_name = stepsTaken)]
    pub fn steps_taken(&self) -> f64 {
        self.sim.steps_taken() as f64
    }

    /// Total steps of the run.
    #[wasm_bindgen(js_name = stepsTotal)]
    pub fn steps_total(&self) -> f64 {
        self.sim.steps_total() as f64
    }

    /// The complete scenario (with defaults filled in) as a plain object.
    pub fn scenario(&self) -> Result<JsValue, JsValue> {
        to_js(self.sim.scenario())
    }

    /// Tables II/III, RMS against the truth, noise attenuation and divergence, now.
    pub fn report(&self) -> Result<JsValue, JsValue> {
        to_js(&Report::of(&self.sim))
    }

    /// How each case tracked the drone's parameter changes so far (`cloe run --json`'s
    /// `tracking`: per event of `plant.events` its `start`, `end`, `window_end` and per case
    /// and changed parameter the recovery time, peak and integrated error); `[]` without events.
    pub fn tracking(&self) -> Result<JsValue, JsValue> {
        to_js(&crate::analysis::tracking::tracking(&self.sim))
    }

    /// As `report()`, with the Cramér–Rao bound of the run for each case's sensors
    /// (`crlb_pct`) and each estimate's error in units of it (`efficiency`). Flies the drone
    /// 18 more times (≈ 5 runs of the drone alone): call it in a worker for long runs.
    #[wasm_bindgen(js_name = reportWithBound)]
    pub fn report_with_bound(&self) -> Result<JsValue, JsValue> {
        let bound =
            crate::analysis::crlb::Crlb::of(self.sim.scenario()).map_err(|e| config_error(&e))?;
        let mut r = Report::of(&self.sim);
        r.add_crlb(&bound);
        to_js(&r)
    }

    /// Case numbers of the enabled cases, in the order of the case indices used by the
    /// series getters.
    #[wasm_bindgen(js_name = caseNumbers)]
    pub fn case_numbers(&self) -> Vec<u8> {
        self.sim.case_numbers()
    }

    /// Number of history samples recorded so far.
    #[wasm_bindgen(js_name = historyLength)]
    pub fn history_length(&self) -> usize {
        self.sim.history().t.len()
    }

    /// Sample times (s) from index `from`.
    pub fn t(&self, from: usize) -> Float64Array {
        slice_from(&self.sim.history().t, from)
    }

    /// True q_coord (coord 0…5 = x, y, z, φ, θ, ψ) from index `from`.
    #[wasm_bindgen(js_name = trueState)]
    pub fn true_state(&self, coord: usize, from: usize) -> Result<Float64Array, JsValue> {
        check_index("coord", coord, N)?;
        Ok(slice_from(&self.sim.history().q[coord], from))
    }

    /// Measured q_coord from index `from`.
    pub fn measured(&self, coord: usize, from: usize) -> Result<Float64Array, JsValue> {
        check_index("coord", coord, N)?;
        Ok(slice_from(&self.sim.history().y[coord], from))
    }

    /// The drone's true θ_k (k = 0…8) from index `from`, when it changes during the run
    /// (`plant.events`); empty otherwise (the truth is then the report's `theta_true`).
    #[wasm_bindgen(js_name = thetaTrue)]
    pub fn theta_true(&self, k: usize, from: usize) -> Result<Float64Array, JsValue> {
        check_index("k", k, P)?;
        Ok(slice_from(&self.sim.history().theta_true[k], from))
    }

    /// Model output w_coord of case index `case` (see `caseNumbers`) from index `from`.
    /// A diverged case's series ends where it stopped.
    pub fn output(&self, case: usize, coord: usize, from: usize) -> Result<Float64Array, JsValue> {
        let h = self.sim.history();
        check_index("case", case, h.cases.len())?;
        check_index("coord", coord, N)?;
        Ok(slice_from(&h.cases[case].w[coord], from))
    }

    /// θ̂_k (k = 0…8) of case index `case` from index `from`.
    #[wasm_bindgen(js_name = thetaHat)]
    pub fn theta_hat(&self, case: usize, k: usize, from: usize) -> Result<Float64Array, JsValue> {
        let h = self.sim.history();
        check_index("case", case, h.cases.len())?;
        check_index("k", k, P)?;
        Ok(slice_from(&h.cases[case].theta[k], from))
    }

    /// The Lyapunov function of case index `case` (its theory series 0: V of eq. 9 for
    /// Case 1, W of eq. 23 for Cases 2/3) from index `from`.
    pub fn lyapunov(&self, case: usize, from: usize) -> Result<Float64Array, JsValue> {
        self.theory(case, 0, from)
    }

    /// Theory series `which` of case index `case`, in the order of that case's
    /// `caseInfo().theory` names (Case 1: 0 lyapunov, 1 E_norm = ‖E‖ against the truth,
    /// 2 mu1 = Theorem 1's practical bound), from index `from`. A series without values is
    /// empty.
    pub fn theory(&self, case: usize, which: usize, from: usize) -> Result<Float64Array, JsValue> {
        let h = self.sim.history();
        check_index("case", case, h.cases.len())?;
        let c = &h.cases[case];
        check_index("which", which, c.theory.len())?;
        Ok(slice_from(&c.theory[which], from))
    }

    /// The recorded paths of case index `case`'s forecasts of the longest horizon (with
    /// `forecast.enabled`; see `forecast::ForecastPaths`), as one `Float64Array`:
    /// `[n, m, t_0, …, t_{n−1}, x, y, z, x, y, z, …]` — `n` paths of `m` points each, path i
    /// issued at `t_i` (s) from the case's inferred position (its first point), points every
    /// `record_every` steps ahead and the last one at the longest horizon; `[0, 0]` without
    /// forecasts. NaN where a roll-out left the model's range.
    #[wasm_bindgen(js_name = forecastPaths)]
    pub fn forecast_paths(&self, case: usize) -> Result<Float64Array, JsValue> {
        let cases = self.sim.cases();
        check_index("case", case, cases.len())?;
        let Some(f) = cases[case].forecaster.as_ref() else {
            return Ok(Float64Array::from(&[0.0, 0.0][..]));
        };
        let p = f.paths();
        let mut out = Vec::with_capacity(2 + p.times.len() + p.values.len());
        out.push(p.times.len() as f64);
        out.push(p.points as f64);
        out.extend_from_slice(p.times);
        out.extend_from_slice(p.values);
        Ok(Float64Array::from(&out[..]))
    }

    /// The decimated history as CSV (same format as `cloe --csv`).
    pub fn csv(&self) -> String {
        history_csv(&self.sim)
    }
}

/// One scenario run over several seeds, one `run(seed)` call at a time (so a worker can
/// report progress and be stopped), with the core's statistics (`cloe sweep`'s).
#[wasm_bindgen]
pub struct SweepRunner {
    scenario: Scenario,
    results: Vec<(u64, Report)>,
}

#[wasm_bindgen]
impl SweepRunner {
    /// Validates the scenario (its seed is replaced by each run's).
    #[wasm_bindgen(constructor)]
    pub fn new(scenario: JsValue) -> Result<SweepRunner, JsValue> {
        let scenario = scenario_from_js(scenario).map_err(|e| config_error(&e))?;
        Ok(Self {
            scenario,
            results: Vec::new(),
        })
    }

    /// Runs the scenario with `seed` (an integer in [0, 2⁵³ − 1]) and returns its report.
    pub fn run(&mut self, seed: f64) -> Result<JsValue, JsValue> {
        let mut s = self.scenario.clone();
        if !(seed >= 0.0 && seed.fract() == 0.0 && seed <= crate::scenario::MAX_SEED as f64) {
            let msg = format!(
                "seed must be an integer in [0, {}], got {seed}",
                crate::scenario::MAX_SEED
            );
            return Err(js_error(&msg, "seed", "invalid_value"));
        }
        s.seed = seed as u64;
        let mut sim = Simulation::new(s).map_err(|e| config_error(&e))?;
        sim.run_to_end();
        let report = Report::of(&sim);
        let out = to_js(&report)?;
        self.results.push((seed as u64, report));
        Ok(out)
    }

    /// Statistics over the seeds run so far, in seed order (as `cloe sweep --json`).
    pub fn stats(&self) -> Result<JsValue, JsValue> {
        let mut r = self.results.clone();
        r.sort_by_key(|x| x.0);
        to_js(&crate::analysis::sweep::aggregate(&r))
    }
}

/// The Cramér–Rao bound of a run (`crate::analysis::crlb`), computed a chunk of steps at a time
/// (`step`, so that a worker can report progress and be stopped) and then applied to the
/// estimates of any run it covers (the same drone: a change of seed or of a case's settings
/// keeps it).
#[wasm_bindgen]
pub struct CramerRao {
    scenario: Scenario,
    run: crate::analysis::crlb::FisherRun,
    crlb: Option<crate::analysis::crlb::Crlb>,
}

#[derive(serde::Deserialize)]
struct EstimateIn {
    case: u8,
    theta_hat: [f64; P],
}

#[derive(serde::Deserialize)]
struct ReportIn {
    cases: Vec<EstimateIn>,
}

#[wasm_bindgen]
impl CramerRao {
    /// Prepares the bound of a run of `scenario` (validates it; no flight yet): then `step`
    /// until it returns true. Throws an `Error` with `.field` for an invalid scenario.
    #[wasm_bindgen(constructor)]
    pub fn new(scenario: JsValue) -> Result<CramerRao, JsValue> {
        let scenario = scenario_from_js(scenario).map_err(|e| config_error(&e))?;
        let run = crate::analysis::crlb::FisherRun::new(&scenario).map_err(|e| config_error(&e))?;
        Ok(Self {
            scenario,
            run,
            crlb: None,
        })
    }

    /// Flies the 18 perturbed drones up to `n` more steps (the whole bound costs about 5 runs
    /// of the drone alone); true once the bound is computed. Throws with `field` "plant" if a
    /// perturbed drone diverges. The result equals `reportWithBound()`'s whatever the chunks.
    pub fn step(&mut self, n: u32) -> Result<bool, JsValue> {
        if self.crlb.is_none() && self.run.advance(n as u64).map_err(|e| config_error(&e))? {
            self.crlb = Some(self.run.bound());
        }
        Ok(self.crlb.is_some())
    }

    /// Whether the bound is computed.
    pub fn done(&self) -> bool {
        self.crlb.is_some()
    }

    /// Fraction of the flight done, in [0, 1].
    pub fn progress(&self) -> f64 {
        self.run.progress()
    }

    /// Whether the bound is also that of a run of `scenario` (`Scenario::same_bound`).
    pub fn covers(&self, scenario: JsValue) -> Result<bool, JsValue> {
        let s = scenario_from_js(scenario).map_err(|e| config_error(&e))?;
        Ok(self.scenario.same_bound(&s))
    }

    /// Table II's bound columns for the cases of `report` (a `report()` of a run this bound
    /// covers; only `cases[i].case` and `.theta_hat` are read): `[{ case, measures_velocity,
    /// crlb_pct: [9], efficiency: [9] }]`, `null` entries for a parameter that is not
    /// identifiable. Throws before the bound is computed.
    pub fn columns(&self, report: JsValue) -> Result<JsValue, JsValue> {
        let Some(crlb) = &self.crlb else {
            return Err(js_error(
                "the bound is not computed yet: call step() until it returns true",
                "",
                "invalid_value",
            ));
        };
        let r: ReportIn = serde_wasm_bindgen::from_value(report).map_err(|e| {
            js_error(
                &format!("the report must have cases with case and theta_hat: {e}"),
                "report",
                "wrong_type",
            )
        })?;
        let theta = self.scenario.theta_true();
        let cols: Vec<_> = r
            .cases
            .iter()
            .map(|c| {
                let held = self.scenario.cases.held(c.case);
                crate::analysis::report::BoundColumns::of(crlb, c.case, &theta, &c.theta_hat, &held)
            })
            .collect();
        to_js(&cols)
    }

    /// Samples the Fisher information sums over so far (the run's integration steps + 1 once
    /// done).
    pub fn samples(&self) -> f64 {
        self.run.fisher().samples as f64
    }
}

/// Largest family the page's `FamilyRunner` accepts, and most noise seeds per drone.
const MAX_DRONES: f64 = 50.0;
const MAX_FAMILY_SEEDS: f64 = 10.0;

/// The drone family of `cloe family`, one piece of work at a time (so a worker can report
/// progress and be stopped; `crate::analysis::family::Stepwise`), with the core's statistics (`cloe
/// family --json`'s, and with the bound `cloe family --crlb --json`'s).
#[wasm_bindgen]
pub struct FamilyRunner {
    family: crate::analysis::family::Stepwise,
}

fn integer_arg(name: &str, v: f64, lo: f64, hi: f64) -> Result<f64, JsValue> {
    if v >= lo && v <= hi && v.fract() == 0.0 {
        Ok(v)
    } else {
        let msg = format!("{name} must be an integer in [{lo}, {hi}], got {v}");
        Err(js_error(&msg, name, "out_of_range"))
    }
}

/// Largest chunk of a bound's integration steps per `FamilyRunner.step`.
const MAX_BOUND_CHUNK: f64 = 1e9;

#[wasm_bindgen]
impl FamilyRunner {
    /// `drones` drones (an integer in [1, 50]) drawn from `family_seed` (as `cloe family
    /// --seed`), each flown by `config` adapted to it from its prior, for `seeds` noise seeds
    /// (an integer in [1, 10]) from `config.seed` on (as `--first`); with `crlb` true (`true`,
    /// `false`, or absent: false) also each drone's Cramér–Rao bound (as `--crlb`). Throws an
    /// `Error` with `.field` (`drones`, `family_seed`, `seeds`, `crlb`, or the scenario field,
    /// for a drone whose adapted scenario is invalid).
    #[wasm_bindgen(constructor)]
    pub fn new(
        config: JsValue,
        drones: f64,
        family_seed: f64,
        seeds: f64,
        crlb: JsValue,
    ) -> Result<FamilyRunner, JsValue> {
        let base = scenario_from_js(config).map_err(|e| config_error(&e))?;
        let n = integer_arg("drones", drones, 1.0, MAX_DRONES)? as usize;
        let fs = integer_arg(
            "family_seed",
            family_seed,
            0.0,
            crate::scenario::MAX_SEED as f64,
        )? as u64;
        let k = integer_arg("seeds", seeds, 1.0, MAX_FAMILY_SEEDS)? as u64;
        let crlb = if crlb.is_undefined() || crlb.is_null() {
            false
        } else {
            crlb.as_bool().ok_or_else(|| {
                let got = crlb.js_typeof().as_string().unwrap_or_default();
                let msg = format!("crlb must be true or false (or absent), got a {got}");
                js_error(&msg, "crlb", "wrong_type")
            })?
        };
        let members = crate::analysis::family::draw(n, fs);
        let seeds: Vec<u64> = (0..k).map(|i| base.seed.saturating_add(i)).collect();
        let family = crate::analysis::family::Stepwise::new(&base, &members, &seeds, crlb)
            .map_err(|e| config_error(&e))?;
        Ok(Self { family })
    }

    /// The drones and priors: `[{ index, drone: { mass, drag, ixx, iyy, izz, g }, prior }]`.
    pub fn members(&self) -> Result<JsValue, JsValue> {
        to_js(self.family.members())
    }

    /// The noise seeds of each drone.
    pub fn seeds(&self) -> Vec<f64> {
        self.family.seeds().iter().map(|&s| s as f64).collect()
    }

    /// Whether the runner computes the bound.
    #[wasm_bindgen(js_name = withBound)]
    pub fn with_bound(&self) -> bool {
        self.family.with_bound()
    }

    /// Runs in all (drones × seeds).
    pub fn total(&self) -> usize {
        self.family.total_runs()
    }

    /// Runs done so far.
    #[wasm_bindgen(js_name = runsDone)]
    pub fn runs_done(&self) -> usize {
        self.family.runs_done()
    }

    /// Bounds in all: the number of drones with the bound, else 0.
    #[wasm_bindgen(js_name = boundsTotal)]
    pub fn bounds_total(&self) -> usize {
        self.family.total_bounds()
    }

    /// Bounds settled so far, plus the fraction done of the one in progress.
    #[wasm_bindgen(js_name = boundsDone)]
    pub fn bounds_done(&self) -> f64 {
        self.family.bounds_done()
    }

    /// The next piece of work, in the order of `cloe family` (drone by drone: with the bound
    /// first up to `n` integration steps of its bound — an integer in [1, 10⁹]; the whole bound
    /// is one run's steps for each of 18 perturbed drones — then its runs, seeds within):
    /// `{ kind: 'bound', member, progress, done }` or `{ kind: 'run', member, seed }`, or
    /// `null` when all are done. A drone whose perturbed flight diverges gets no bound (as
    /// in the CLI).
    pub fn step(&mut self, n: f64) -> Result<JsValue, JsValue> {
        let n = integer_arg("n", n, 1.0, MAX_BOUND_CHUNK)? as u64;
        match self.family.step(n) {
            Some(w) => to_js(&w),
            None => Ok(JsValue::NULL),
        }
    }

    /// Runs the next (drone, seed) to the horizon (first finishing the drone's bound, with the
    /// bound), in the order of `cloe family`; returns `{ member, seed }` of the run, or `null`
    /// when all are done.
    #[wasm_bindgen(js_name = runNext)]
    pub fn run_next(&mut self) -> Result<JsValue, JsValue> {
        loop {
            match self.family.step(u64::MAX) {
                None => return Ok(JsValue::NULL),
                Some(crate::analysis::family::Work::Run { member, seed }) => {
                    #[derive(Serialize)]
                    struct Done {
                        member: usize,
                        seed: u64,
                    }
                    return to_js(&Done { member, seed });
                }
                Some(crate::analysis::family::Work::Bound { .. }) => {}
            }
        }
    }

    /// Statistics over the runs done so far (as `cloe family --json`, with the bound as
    /// `cloe family --crlb --json`): `{ members, seeds, cases: [{ case, runs, diverged,
    /// theta_err_pct: [{ median, worst, worst_run }], crlb_pct?, efficiency?,
    /// noise_attenuation, noise_attenuation_late }], peak_roll_pitch_deg, drone_diverged }`.
    pub fn stats(&self) -> Result<JsValue, JsValue> {
        to_js(&self.family.family())
    }
}

/// The default scenario as a plain object.
#[wasm_bindgen(js_name = defaultScenario)]
pub fn default_scenario() -> Result<JsValue, JsValue> {
    to_js(&Scenario::default())
}

/// A named preset (one of `presetNames()`) as a plain object.
#[wasm_bindgen]
pub fn preset(name: &str) -> Result<JsValue, JsValue> {
    match Scenario::preset(name) {
        Some(s) => to_js(&s),
        None => Err(js_error(
            &format!(
                "unknown preset `{name}`; one of {}",
                Scenario::PRESETS.join(", ")
            ),
            "",
            "invalid_value",
        )),
    }
}

/// The names `preset` accepts.
#[wasm_bindgen(js_name = presetNames)]
pub fn preset_names() -> Vec<String> {
    Scenario::PRESETS.iter().map(|s| s.to_string()).collect()
}

/// `undefined` if the scenario is valid, else the error message (naming the field).
#[wasm_bindgen(js_name = validateScenario)]
pub fn validate_scenario(scenario: JsValue) -> Option<String> {
    scenario_from_js(scenario).err().map(|e| e.to_string())
}

/// The complete, validated scenario with defaults filled in; throws like the constructor.
#[wasm_bindgen(js_name = normalizeScenario)]
pub fn normalize_scenario(scenario: JsValue) -> Result<JsValue, JsValue> {
    let s = scenario_from_js(scenario).map_err(|e| config_error(&e))?;
    to_js(&s)
}

/// Every registered case, enabled or not, in case-number order: `{ number, key, name,
/// label, measures, measures_velocity, summary, paper: { table2, table3 } | null, theory,
/// cost }` (see `CaseInfo`).
#[wasm_bindgen(js_name = caseInfo)]
pub fn case_info() -> Result<JsValue, JsValue> {
    to_js(&case_infos())
}

#[derive(Serialize)]
struct ThetaLabel {
    symbol: String,
    name: &'static str,
}

#[derive(Serialize)]
struct CoordLabel {
    name: &'static str,
    key: &'static str,
    unit: &'static str,
}

#[derive(Serialize)]
struct Labels {
    theta: Vec<ThetaLabel>,
    coords: Vec<CoordLabel>,
    #[serde(rename = "droneCost")]
    drone_cost: u32,
}

/// Names for the page: `{ theta: [{ symbol: "θ1", name: "1/m" }, …], coords: [{ name: "x",
/// key: "x", unit: "m" }, …], droneCost }` (`droneCost`: instructions per step of the
/// drone and the shared work, comparable to `caseInfo().cost`).
#[wasm_bindgen]
pub fn labels() -> Result<JsValue, JsValue> {
    const SHOWN: [&str; N] = ["x", "y", "z", "φ", "θ", "ψ"];
    const UNITS: [&str; N] = ["m", "m", "m", "rad", "rad", "rad"];
    to_js(&Labels {
        theta: (0..P)
            .map(|k| ThetaLabel {
                symbol: format!("θ{}", k + 1),
                name: THETA_NAMES[k],
            })
            .collect(),
        coords: (0..N)
            .map(|i| CoordLabel {
                name: SHOWN[i],
                key: COORD_NAMES[i],
                unit: UNITS[i],
            })
            .collect(),
        drone_cost: crate::sim::drone::DRONE_COST,
    })
}

#[derive(Serialize)]
struct PaperTables {
    theta_true: [f64; P],
    table2: Vec<[f64; P]>,
    table3: Vec<[f64; N]>,
}

/// The paper's Θ and, for the cases it covers (1, 2, 3, in order), its Tables II and III.
/// Prefer `caseInfo()[i].paper`, which is `null` for a case the paper does not cover.
#[wasm_bindgen(js_name = paperTables)]
pub fn paper_tables() -> Result<JsValue, JsValue> {
    let figures: Vec<_> = case_infos().iter().filter_map(|i| i.paper).collect();
    to_js(&PaperTables {
        theta_true: crate::model::quadcopter::THETA_PAPER,
        table2: figures.iter().map(|f| f.table2).collect(),
        table3: figures.iter().map(|f| f.table3).collect(),
    })
}
