//! Conversions between JS values and the core's types: errors as JS `Error`s carrying
//! `field` and `kind`, scenarios parsed by the CLI's own parser, series as `Float64Array`s.

use crate::error::{ConfigError, ErrorKind};
use crate::scenario::Scenario;
use js_sys::Float64Array;
use serde::Serialize;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(start)]
fn start() {
    console_error_panic_hook::set_once();
}

/// A JS `Error` with `message`, `field` and `kind`.
pub(super) fn js_error(message: &str, field: &str, kind: &str) -> JsValue {
    let err = js_sys::Error::new(message);
    let _ = js_sys::Reflect::set(&err, &"field".into(), &field.into());
    let _ = js_sys::Reflect::set(&err, &"kind".into(), &kind.into());
    err.into()
}

pub(super) fn config_error(e: &ConfigError) -> JsValue {
    js_error(&e.to_string(), &e.field, e.kind.name())
}

pub(super) fn to_js<T: Serialize + ?Sized>(v: &T) -> Result<JsValue, JsValue> {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| js_error(&format!("cannot convert to JS: {e}"), "", "internal"))
}

/// Parses a JS scenario object; `undefined`/`null` give the defaults.
///
/// The object goes through `JSON.stringify` and [`Scenario::from_json`], the very parser of
/// the CLI, rather than `serde_wasm_bindgen::Deserializer`: that deserializer reads only the
/// known fields of a struct, so it would silently accept unknown (mistyped) fields that the
/// CLI rejects. NaN and ±Infinity become `null` in JSON and are rejected with the field name.
pub(super) fn scenario_from_js(value: JsValue) -> Result<Scenario, ConfigError> {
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

/// One case's estimate of a report given back by JS (`report().cases[i]`): only these fields
/// are read.
#[derive(serde::Deserialize)]
pub(super) struct EstimateIn {
    pub case: u8,
    pub theta_hat: [f64; crate::model::quadcopter::P],
    #[serde(default)]
    pub diverged: bool,
}

/// The cases of a report given back by JS; a JS `Error` with `field` "report" if it has none.
pub(super) fn estimates_from_js(report: JsValue) -> Result<Vec<EstimateIn>, JsValue> {
    #[derive(serde::Deserialize)]
    struct ReportIn {
        cases: Vec<EstimateIn>,
    }
    let r: ReportIn = serde_wasm_bindgen::from_value(report).map_err(|e| {
        js_error(
            &format!("the report must have cases with case and theta_hat: {e}"),
            "report",
            "wrong_type",
        )
    })?;
    Ok(r.cases)
}

pub(super) fn slice_from(v: &[f64], from: usize) -> Float64Array {
    Float64Array::from(&v[from.min(v.len())..])
}

pub(super) fn check_index(name: &str, v: usize, len: usize) -> Result<(), JsValue> {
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
