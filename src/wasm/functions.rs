//! The free functions: default scenario, presets, validation, normalization, the cases'
//! descriptions, labels and the paper's tables.

use super::convert::*;
use crate::estimator::case_infos;
use crate::model::quadcopter::{COORD_NAMES, N, P, THETA_NAMES};
use crate::scenario::Scenario;
use serde::Serialize;
use wasm_bindgen::prelude::*;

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
