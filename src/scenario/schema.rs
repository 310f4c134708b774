//! The scenario's JSON Schema (draft 2020-12), derived from the config types, their serde
//! attributes and their doc comments (`cloe schema` prints it; the book's scenario reference
//! is generated from it). It states the JSON's shape, the defaults and the simple ranges;
//! the relations between fields (dt against the stiffest pole, lower ≤ upper, a window of at
//! least dt) stay in [`Scenario::validate`]. Native only: the wasm build has no schema.

use super::config::Scenario;

/// The JSON Schema of [`Scenario`] as a JSON value.
pub fn json_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(Scenario)).expect("a schema is JSON")
}
