//! `CramerRao`: the Cramér–Rao bound of a run, computed in chunks of steps, applied to
//! estimates.

use super::convert::*;
use crate::scenario::Scenario;
use wasm_bindgen::prelude::*;

/// The Cramér–Rao bound of a run (`crate::analysis::crlb`), computed a chunk of steps at a time
/// (`step`, so that a worker can report progress and be stopped) and then applied to the
/// estimates of any run it covers (the same drone: a change of seed or of a case's settings
/// keeps it).
#[wasm_bindgen]
pub struct CramerRao {
    scenario: Scenario,
    run: crate::analysis::crlb::FisherRun,
    crlb: Option<crate::analysis::crlb::CramerRaoBound>,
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
        let cases = estimates_from_js(report)?;
        let theta = self.scenario.theta_true();
        let cols: Vec<_> = cases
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
