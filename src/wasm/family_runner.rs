//! `FamilyRunner`: the drone family of `cloe family`, one run or chunk of a bound at a time.

use super::convert::*;
use serde::Serialize;
use wasm_bindgen::prelude::*;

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
    /// `false`, or absent: false) also each drone's Cramér–Rao bound (as `--crlb`); with
    /// `reality` true (absent: false) each drone flies in a world of its own (as `--reality`:
    /// wind, quadratic drag, motor lag, sensor bias, the controller on its measurements; the
    /// same drones and priors). Throws an `Error` with `.field` (`drones`, `family_seed`,
    /// `seeds`, `crlb`, `reality`, or the scenario field, for a drone whose adapted scenario is
    /// invalid).
    #[wasm_bindgen(constructor)]
    pub fn new(
        config: JsValue,
        drones: f64,
        family_seed: f64,
        seeds: f64,
        crlb: JsValue,
        reality: JsValue,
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
        let crlb = optional_bool("crlb", &crlb)?;
        let members = if optional_bool("reality", &reality)? {
            crate::analysis::family::draw_reality(n, fs, 0.0)
        } else {
            crate::analysis::family::draw(n, fs)
        };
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

/// An optional boolean argument `name`: absent (`undefined`, `null`) is false; anything but a
/// boolean is an `Error` with `.field` = `name`.
fn optional_bool(name: &str, v: &JsValue) -> Result<bool, JsValue> {
    if v.is_undefined() || v.is_null() {
        return Ok(false);
    }
    v.as_bool().ok_or_else(|| {
        let got = v.js_typeof().as_string().unwrap_or_default();
        let msg = format!("{name} must be true or false (or absent), got a {got}");
        js_error(&msg, name, "wrong_type")
    })
}
