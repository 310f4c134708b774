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
//! applied to estimates), `Refiner` (the batch refine of a finished run, a case at a time, as
//! `cloe run --refine`), `FamilyRunner` (`cloe family`, one run or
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

mod convert;
mod cramer_rao;
mod family_runner;
mod functions;
mod playground;
mod refiner;
mod sweep_runner;

pub use cramer_rao::CramerRao;
pub use family_runner::FamilyRunner;
pub use functions::*;
pub use playground::Playground;
pub use refiner::Refiner;
pub use sweep_runner::SweepRunner;
