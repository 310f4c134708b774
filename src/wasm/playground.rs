//! `Playground`: a running scenario for the page, stepwise, with its history getters and
//! incremental re-runs (`update`).

use super::convert::*;
use crate::analysis::report::Report;
use crate::model::quadcopter::{N, P};
use crate::output::history_csv;
use crate::sim::simulation::Simulation;
use js_sys::Float64Array;
use wasm_bindgen::prelude::*;

/// A running scenario for the page. Made with `new`, it records the drone (within a memory
/// budget) so that `update` can re-run single cases; made with `unrecorded`, it does not
/// (a Playground that is only played, stepped and exported: no tape in memory).
#[wasm_bindgen]
pub struct Playground {
    sim: Simulation,
    record: bool,
}

impl Playground {
    fn build(scenario: JsValue, record: bool) -> Result<Playground, JsValue> {
        let s = scenario_from_js(scenario).map_err(|e| config_error(&e))?;
        let sim = if record {
            Simulation::recording(s)
        } else {
            Simulation::new(s)
        };
        let sim = sim.map_err(|e| config_error(&e))?;
        Ok(Self { sim, record })
    }
}

#[wasm_bindgen]
impl Playground {
    /// Builds and validates a scenario (a plain object; missing fields take the defaults).
    /// Throws an `Error` naming the field and the allowed range (with `.field`, `.kind`).
    #[wasm_bindgen(constructor)]
    pub fn new(scenario: JsValue) -> Result<Playground, JsValue> {
        Self::build(scenario, true)
    }

    /// As `new`, without recording the drone: `update` then re-runs everything.
    pub fn unrecorded(scenario: JsValue) -> Result<Playground, JsValue> {
        Self::build(scenario, false)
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
        let sim = if self.record {
            Simulation::recording(s)
        } else {
            Simulation::new(s)
        };
        self.sim = sim.expect("a scenario that validated once validates again");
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
        let bound = crate::analysis::crlb::CramerRaoBound::of(self.sim.scenario())
            .map_err(|e| config_error(&e))?;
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
