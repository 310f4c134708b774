//! WebAssembly bindings (compiled only for `wasm32`): a thin layer that converts types and
//! holds state. All numbers come from the same core as the CLI, so the page and `cloe run`
//! give the same bits for the same scenario.
//!
//! ```js
//! import init, { Playground, defaultScenario } from './pkg/cloe_drone.js';
//! await init();
//! const pg = new Playground({ horizon: 20, seed: 3 });   // missing fields take defaults
//! while (!pg.done()) pg.step(5000);
//! const t = pg.t(0), x = pg.trueState(0, 0), w1x = pg.output(0, 0, 0);
//! console.log(pg.report());
//! ```
//!
//! Series getters copy the decimated history from index `from` on (so a page can fetch
//! only what is new since its last frame) into a fresh `Float64Array`.

use crate::quadcopter::{N, P};
use crate::report::{PAPER_TABLE_II, PAPER_TABLE_III, history_csv};
use crate::{Scenario, Simulation};
use js_sys::Float64Array;
use serde::Serialize;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(start)]
fn start() {
    console_error_panic_hook::set_once();
}

fn to_js<T: Serialize + ?Sized>(v: &T) -> Result<JsValue, JsError> {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| JsError::new(&format!("cannot convert to JS: {e}")))
}

/// Parses a JS scenario object; `undefined`/`null` give the defaults.
///
/// The object goes through `JSON.stringify` and [`Scenario::from_json`], the very parser of
/// the CLI, rather than `serde_wasm_bindgen::Deserializer`: that deserializer reads only the
/// known fields of a struct, so it would silently accept unknown (mistyped) fields that the
/// CLI rejects. NaN and ±Infinity become `null` in JSON and are rejected with the field name.
fn scenario_from_js(value: JsValue) -> Result<Scenario, crate::ConfigError> {
    if value.is_undefined() || value.is_null() {
        return Ok(Scenario::default());
    }
    let bad = |message: String| crate::ConfigError {
        field: String::new(),
        message,
    };
    if !value.is_object() || js_sys::Array::is_array(&value) {
        return Err(bad("the scenario must be an object".into()));
    }
    let text = js_sys::JSON::stringify(&value)
        .map_err(|_| bad("the scenario cannot be converted to JSON (cyclic or BigInt?)".into()))?;
    Scenario::from_json(&String::from(text))
}

fn slice_from(v: &[f64], from: usize) -> Float64Array {
    Float64Array::from(&v[from.min(v.len())..])
}

/// A running scenario for the page.
#[wasm_bindgen]
pub struct Playground {
    sim: Simulation,
}

#[wasm_bindgen]
impl Playground {
    /// Builds and validates a scenario (a plain object; missing fields take the defaults).
    /// Throws an `Error` whose message names the field and the allowed range.
    #[wasm_bindgen(constructor)]
    pub fn new(scenario: JsValue) -> Result<Playground, JsError> {
        let s = scenario_from_js(scenario).map_err(|e| JsError::new(&e.to_string()))?;
        let sim = Simulation::new(s).map_err(|e| JsError::new(&e.to_string()))?;
        Ok(Self { sim })
    }

    /// Advances up to `n` integration steps of all cases; returns the number taken.
    pub fn step(&mut self, n: u32) -> u32 {
        self.sim.step_n(n as u64) as u32
    }

    /// Runs to the horizon (blocking; the page prefers `step` across frames).
    #[wasm_bindgen(js_name = runToEnd)]
    pub fn run_to_end(&mut self) {
        self.sim.run_to_end();
    }

    /// Restarts the same scenario from t = 0.
    pub fn reset(&mut self) {
        let s = self.sim.scenario().clone();
        self.sim = Simulation::new(s).expect("a scenario that validated once validates again");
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
    pub fn scenario(&self) -> Result<JsValue, JsError> {
        to_js(self.sim.scenario())
    }

    /// Tables II/III, RMS against the truth, noise attenuation and divergence, now.
    pub fn report(&self) -> Result<JsValue, JsError> {
        to_js(&self.sim.report())
    }

    /// Case numbers (1, 2, 3) of the enabled cases, in the order of the case indices used by
    /// the series getters.
    #[wasm_bindgen(js_name = caseNumbers)]
    pub fn case_numbers(&self) -> Vec<u8> {
        self.sim
            .cases()
            .iter()
            .map(|c| c.estimator.case())
            .collect()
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
    pub fn true_state(&self, coord: usize, from: usize) -> Result<Float64Array, JsError> {
        check_index("coord", coord, N)?;
        Ok(slice_from(&self.sim.history().q[coord], from))
    }

    /// Measured q_coord from index `from`.
    pub fn measured(&self, coord: usize, from: usize) -> Result<Float64Array, JsError> {
        check_index("coord", coord, N)?;
        Ok(slice_from(&self.sim.history().y[coord], from))
    }

    /// Model output w_coord of case index `case` (see `caseNumbers`) from index `from`.
    /// A diverged case's series ends where it stopped.
    pub fn output(&self, case: usize, coord: usize, from: usize) -> Result<Float64Array, JsError> {
        let h = self.sim.history();
        check_index("case", case, h.cases.len())?;
        check_index("coord", coord, N)?;
        Ok(slice_from(&h.cases[case].w[coord], from))
    }

    /// θ̂_k (k = 0…8) of case index `case` from index `from`.
    #[wasm_bindgen(js_name = thetaHat)]
    pub fn theta_hat(&self, case: usize, k: usize, from: usize) -> Result<Float64Array, JsError> {
        let h = self.sim.history();
        check_index("case", case, h.cases.len())?;
        check_index("k", k, P)?;
        Ok(slice_from(&h.cases[case].theta[k], from))
    }

    /// V (eq. 9, Case 1) or W (eq. 23, Cases 2/3) of case index `case` from index `from`.
    pub fn lyapunov(&self, case: usize, from: usize) -> Result<Float64Array, JsError> {
        let h = self.sim.history();
        check_index("case", case, h.cases.len())?;
        Ok(slice_from(&h.cases[case].lyapunov, from))
    }

    /// Case 1 only: ‖E‖ (against the truth) and Theorem 1's practical bound μ1, from index
    /// `from` (`which` = 0 for ‖E‖, 1 for μ1); empty for Cases 2/3.
    pub fn theory(&self, case: usize, which: usize, from: usize) -> Result<Float64Array, JsError> {
        let h = self.sim.history();
        check_index("case", case, h.cases.len())?;
        check_index("which", which, 2)?;
        let c = &h.cases[case];
        Ok(slice_from(
            if which == 0 { &c.error_norm } else { &c.mu1 },
            from,
        ))
    }

    /// The decimated history as CSV (same format as `cloe --csv`).
    pub fn csv(&self) -> String {
        history_csv(&self.sim)
    }
}

fn check_index(name: &str, v: usize, len: usize) -> Result<(), JsError> {
    if v < len {
        Ok(())
    } else {
        Err(JsError::new(&format!(
            "{name} must be an integer in [0, {}], got {v}",
            len.saturating_sub(1)
        )))
    }
}

/// The default scenario as a plain object.
#[wasm_bindgen(js_name = defaultScenario)]
pub fn default_scenario() -> Result<JsValue, JsError> {
    to_js(&Scenario::default())
}

/// A named preset (`paper`, `case1`, `case2`, `case3`) as a plain object.
#[wasm_bindgen]
pub fn preset(name: &str) -> Result<JsValue, JsError> {
    match Scenario::preset(name) {
        Some(s) => to_js(&s),
        None => Err(JsError::new(&format!(
            "unknown preset `{name}`; one of {}",
            Scenario::PRESETS.join(", ")
        ))),
    }
}

/// `undefined` if the scenario is valid, else the error message (naming the field).
#[wasm_bindgen(js_name = validateScenario)]
pub fn validate_scenario(scenario: JsValue) -> Option<String> {
    scenario_from_js(scenario).err().map(|e| e.to_string())
}

/// The complete, validated scenario with defaults filled in; throws like the constructor.
#[wasm_bindgen(js_name = normalizeScenario)]
pub fn normalize_scenario(scenario: JsValue) -> Result<JsValue, JsError> {
    let s = scenario_from_js(scenario).map_err(|e| JsError::new(&e.to_string()))?;
    to_js(&s)
}

#[derive(Serialize)]
struct PaperTables {
    theta_true: [f64; P],
    table2: [[f64; P]; 3],
    table3: [[f64; N]; 3],
}

/// The paper's Tables II and III and its Θ, for display beside live results.
#[wasm_bindgen(js_name = paperTables)]
pub fn paper_tables() -> Result<JsValue, JsError> {
    to_js(&PaperTables {
        theta_true: crate::quadcopter::THETA_PAPER,
        table2: PAPER_TABLE_II,
        table3: PAPER_TABLE_III,
    })
}
