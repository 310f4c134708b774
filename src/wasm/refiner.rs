//! `Refiner`: the batch refine of a finished run, one case (with the cases that share its
//! fit) at a time.

use super::convert::*;
use crate::analysis::refine::{
    Measurements, RefineSettings, Refined, problem_groups, refine_group,
};
use crate::estimator::CaseConfig;
use crate::model::quadcopter::Theta;
use wasm_bindgen::prelude::*;

/// The batch refine of a run ([`crate::analysis::refine`], as `cloe run --refine`): the drone
/// flown again to record its measurements, then each Gauss–Newton case's final Θ̂ refined by
/// `step`, a case at a time (cases posing the same batch problem, Cases 2 and 3 on every
/// preset, in the same step: they share one fit), so that a worker can report progress and be
/// stopped between cases. `results` equals the `refined` of `cloe run --refine --json` for
/// the same scenario and estimates (without `efficiency`, which needs the bound).
#[wasm_bindgen]
pub struct Refiner {
    meas: Measurements,
    /// (case number, final Θ̂, diverged) of the report's Gauss–Newton cases, in its order.
    cases: Vec<(u8, Theta, bool)>,
    /// What each `step` refines: the cases of one batch problem (a diverged case alone), in
    /// the order of their first case.
    groups: Vec<Vec<usize>>,
    next: usize,
    out: Vec<Option<Refined>>,
    settings: RefineSettings,
}

#[derive(serde::Serialize)]
struct RefinedOut<'a> {
    case: u8,
    refined: &'a Refined,
}

/// Case `number`'s settings in `meas`'s scenario (a case of the report, checked in `new`).
fn config(meas: &Measurements, number: u8) -> &dyn CaseConfig {
    let all = meas.scenario().cases.all();
    all.into_iter()
        .find(|c| c.info().number == number)
        .expect("a case of the scenario")
}

#[wasm_bindgen]
impl Refiner {
    /// Prepares the refine of a finished run of `scenario` whose report is `report` (only
    /// `cases[i].case`, `.theta_hat` and `.diverged` are read; the cases without a
    /// Gauss–Newton law are left out), flying the drone again (about one run of the drone
    /// alone). Throws an `Error` with `.field` for an invalid scenario, a report whose cases
    /// are not the scenario's, a run too long to record or a drone that diverges.
    #[wasm_bindgen(constructor)]
    pub fn new(scenario: JsValue, report: JsValue) -> Result<Refiner, JsValue> {
        let scenario = scenario_from_js(scenario).map_err(|e| config_error(&e))?;
        let estimates = estimates_from_js(report)?;
        let meas = Measurements::fly(&scenario).map_err(|e| config_error(&e))?;
        let configs = meas.scenario().cases.all();
        let mut cases = Vec::new();
        for c in &estimates {
            let Some(cfg) = configs.iter().find(|k| k.info().number == c.case) else {
                return Err(js_error(
                    &format!("case {} is not a case of the scenario", c.case),
                    "report",
                    "invalid_value",
                ));
            };
            if cfg.gauss_newton().is_some() {
                cases.push((c.case, c.theta_hat, c.diverged));
            }
        }
        let settings = RefineSettings::default();
        let live: Vec<usize> = (0..cases.len()).filter(|&i| !cases[i].2).collect();
        let live_configs: Vec<&dyn CaseConfig> =
            live.iter().map(|&i| config(&meas, cases[i].0)).collect();
        let mut groups: Vec<Vec<usize>> = problem_groups(&meas, &live_configs, &settings)
            .into_iter()
            .map(|g| g.into_iter().map(|k| live[k]).collect())
            .collect();
        groups.extend((0..cases.len()).filter(|&i| cases[i].2).map(|i| vec![i]));
        groups.sort_by_key(|g| g[0]);
        let out = vec![None; cases.len()];
        Ok(Self {
            meas,
            cases,
            groups,
            next: 0,
            out,
            settings,
        })
    }

    /// The Gauss–Newton cases to refine, in the report's order.
    #[wasm_bindgen(js_name = caseNumbers)]
    pub fn case_numbers(&self) -> Vec<u8> {
        self.cases.iter().map(|c| c.0).collect()
    }

    /// Refines the next case not yet refined, with every later case that poses the same batch
    /// problem (one shared fit); a diverged case gets a note instead. True once every case is
    /// refined.
    pub fn step(&mut self) -> bool {
        let Some(group) = self.groups.get(self.next) else {
            return true;
        };
        self.next += 1;
        let first = self.cases[group[0]];
        let r = if first.2 {
            let truth = self.meas.scenario().theta_true();
            Refined::not_started(&first.1, &truth, "the case diverged".into())
        } else {
            let members: Vec<(&dyn CaseConfig, Theta)> = group
                .iter()
                .map(|&j| (config(&self.meas, self.cases[j].0), self.cases[j].1))
                .collect();
            refine_group(&self.meas, &members, &self.settings)
        };
        for &j in group {
            self.out[j] = Some(r.clone());
        }
        self.done()
    }

    /// Whether every case is refined.
    pub fn done(&self) -> bool {
        self.out.iter().all(|r| r.is_some())
    }

    /// Fraction of the cases refined, in [0, 1] (1 with no case to refine).
    pub fn progress(&self) -> f64 {
        if self.out.is_empty() {
            return 1.0;
        }
        self.out.iter().filter(|r| r.is_some()).count() as f64 / self.out.len() as f64
    }

    /// The refined cases so far: `[{ case, refined: { theta_hat, sd, theta_err_pct,
    /// initial_state, rms_error_vs_truth, iterations, converged, cost_before, cost_after,
    /// samples, note, start_case } }]` (`efficiency` null: no bound here).
    pub fn results(&self) -> Result<JsValue, JsValue> {
        let out: Vec<RefinedOut> = self
            .cases
            .iter()
            .zip(&self.out)
            .filter_map(|(c, r)| r.as_ref().map(|refined| RefinedOut { case: c.0, refined }))
            .collect();
        to_js(&out)
    }
}
