//! `SweepRunner`: one scenario over several noise seeds, with the core's statistics.

use super::convert::*;
use crate::analysis::report::Report;
use crate::scenario::Scenario;
use crate::sim::simulation::Simulation;
use wasm_bindgen::prelude::*;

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
