//! The scenario's JSON Schema (`cloe schema`) against a real validator: every preset and the
//! default scenario validate, and documents with a wrong field (an unknown key, a wrong type,
//! a value outside an enum or a stated range) fail both the schema and the scenario's own
//! parser.
//!
//! The validator is Python's `jsonschema` (the reference implementation, draft 2020-12),
//! which the machine's Python has: no compile cost, where the `jsonschema` crate as a
//! dev-dependency added minutes to a clean test build.
// The schema is native only (`scenario::schema`).
#![cfg(not(target_arch = "wasm32"))]

use cloe_drone::Scenario;
use cloe_drone::scenario::schema::json_schema;
use serde_json::{Value, json};
use std::process::Command;

/// Checks the schema and validates each document; prints one list of messages per document.
const VALIDATE: &str = r#"
import json, sys
from jsonschema import Draft202012Validator
schema = json.load(open(sys.argv[1]))
Draft202012Validator.check_schema(schema)
validator = Draft202012Validator(schema)
docs = json.load(open(sys.argv[2]))
print(json.dumps([["/".join(map(str, e.absolute_path)) + ": " + e.message
                   for e in validator.iter_errors(d)] for d in docs]))
"#;

/// The validator's messages for each of `docs` against the scenario's schema (empty: valid);
/// `tag` names the test's temporary files.
fn errors(tag: &str, docs: &[Value]) -> Vec<Vec<String>> {
    let dir = std::env::temp_dir().join(format!("cloe-schema-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let schema = dir.join(format!("schema-{tag}.json"));
    let list = dir.join(format!("docs-{tag}.json"));
    std::fs::write(&schema, json_schema().to_string()).unwrap();
    std::fs::write(&list, Value::from(docs.to_vec()).to_string()).unwrap();
    let out = Command::new("python3")
        .args(["-c", VALIDATE])
        .arg(&schema)
        .arg(&list)
        .output()
        .expect("python3 runs (the schema tests need Python 3 with the jsonschema module)");
    assert!(
        out.status.success(),
        "the validator failed (needs Python 3 with the jsonschema module, 4.18 or later): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one list of messages per document")
}

#[test]
fn every_preset_and_the_default_validate() {
    let mut names = vec!["default"];
    names.extend(Scenario::PRESETS);
    let mut docs: Vec<Value> = names
        .iter()
        .map(|&n| {
            let s = Scenario::preset(n).unwrap_or_default();
            serde_json::from_str(&s.to_json()).unwrap()
        })
        .collect();
    // Every field has a default.
    names.push("{}");
    docs.push(json!({}));
    for (name, e) in names.iter().zip(errors("presets", &docs)) {
        assert!(e.is_empty(), "{name}: {e:?}");
    }
}

/// Documents both the schema and `Scenario::from_value` accept: every alternative of the
/// choices, explicit nulls of the options, the plant as physical quantities with events.
#[test]
fn the_alternatives_validate_and_parse() {
    let physical =
        json!({"mass": 0.8, "drag": 0.1, "ixx": 0.02, "iyy": 0.02, "izz": 0.04, "g": 9.81});
    let docs = [
        json!({"plant": {"physical": physical, "events": [{"at": 10, "scale": {"mass": 0.7}},
               {"from": 20, "to": 30, "scale": {"drag": 1.5}}], "quadratic_drag": 0.1}}),
        json!({"reference": {"position": {"hover": [0, 0, 1]},
               "yaw": {"sine": {"amplitude": 0.5, "period": 10, "phase": 0, "offset": 0}},
               "switch": {"at": 50, "position": "paper"}}}),
        json!({"initial_estimate": {"physical": physical}, "prior_adapted": true}),
        json!({"initial_estimate": {"values": [1, 0.1, 50, 50, 30, -1, 1, 0, 9.8]},
               "model_start": "truth"}),
        json!({"controller": {"mass": null}, "cases": {"physics": {"law": {"projection": null,
               "anneal": {"start": 10, "time": 5}}}}}),
        json!({"cases": {"nested": {"law": {"gauss_newton": {"prior_sd": 0.5,
               "sensitivity": "exact", "residual_gate": {"ratio": 2, "window": 1}}}},
               "kalman_full": {"enabled": true, "prior_sd_g": 0}}}),
        json!({"alarm": {"enabled": true}, "forecast": {"enabled": true, "horizons": [1, 2]},
               "excitation": {"force": [{"amplitude": 1, "frequency": 2}]}}),
    ];
    for (doc, e) in docs.iter().zip(errors("alternatives", &docs)) {
        assert!(e.is_empty(), "{doc}: {e:?}");
        Scenario::from_value(doc.clone()).unwrap_or_else(|e| panic!("{doc}: {e}"));
    }
}

/// Documents the schema rejects, and so does the scenario's parser.
#[test]
fn a_wrong_field_fails_the_schema_and_the_parser() {
    let docs = [
        // Unknown keys, at the top and nested.
        json!({"sed": 1}),
        json!({"cases": {"physics": {"gama": [1, 1, 1, 1, 1, 1, 1, 1, 1]}}}),
        json!({"cases": {"admittance": {"law": {"gauss_newton": {"prior_sd": 0.5, "lag": 1}}}}}),
        json!({"plant": {"theta": [1, 0.1, 70, 70, 35, -1, 1, 0, 9.81], "mass": 1}}),
        // Wrong types and lengths.
        json!({"dt": "0.001"}),
        json!({"seed": 1.5}),
        json!({"seed": -1}),
        json!({"cases": {"physics": {"gamma": [1, 2]}}}),
        json!({"cases": {"nested": {"enabled": "yes"}}}),
        json!({"excitation": {"force": [{"frequency": 2}]}}),
        json!({"initial_estimate": {"scale": [0.5]}}),
        // Values outside an enum.
        json!({"model_start": "guess"}),
        json!({"reference": {"position": "circle"}}),
        json!({"cases": {"nested": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "approx"}}}}}),
        json!({"initial_estimate": {"guess": 0.5}}),
        // The plant needs exactly one of theta and physical.
        json!({"plant": {}}),
        json!({"plant": {"theta": [1, 0.1, 70, 70, 35, -1, 1, 0, 9.81],
               "physical": {"mass": 1, "drag": 0, "ixx": 1, "iyy": 1, "izz": 1, "g": 9.81}}}),
        // Outside a stated range.
        json!({"dt": 0.5}),
        json!({"dt": 0}),
        json!({"horizon": 7200}),
        json!({"record_every": 0}),
        json!({"controller": {"kp_pos": [0, 1, 1]}}),
        json!({"cases": {"physics": {"gamma": [-1, 1, 1, 1, 1, 1, 1, 1, 1]}}}),
        json!({"alarm": {"threshold": 1}}),
    ];
    for (doc, e) in docs.iter().zip(errors("wrong", &docs)) {
        assert!(!e.is_empty(), "the schema accepts {doc}");
        assert!(
            Scenario::from_value(doc.clone()).is_err(),
            "the parser accepts {doc}"
        );
    }
}

#[test]
fn the_schema_states_the_serde_attributes() {
    let s = json_schema();
    let defs = &s["$defs"];
    // deny_unknown_fields on every object of fields.
    assert_eq!(s["additionalProperties"], json!(false));
    for (name, def) in defs.as_object().unwrap() {
        if def.get("properties").is_some() {
            assert_eq!(def["additionalProperties"], json!(false), "{name}");
        }
    }
    // Defaults from serde(default), e.g. the scenario's dt and Case 1's Γ.
    assert_eq!(s["properties"]["dt"]["default"], json!(0.001));
    assert_eq!(
        defs["PhysicsCase"]["properties"]["gamma"]["default"],
        json!([20.0, 20.0, 2000.0, 2000.0, 2000.0, 20.0, 20.0, 20.0, 20.0])
    );
    // A required field (no default) stays required.
    let sine_required = defs["Sine"]["required"].as_array().unwrap();
    assert!(sine_required.contains(&json!("amplitude")));
    assert!(!sine_required.contains(&json!("phase")));
    // snake_case variants.
    assert!(s.to_string().contains("\"error_dynamics\""));
}
