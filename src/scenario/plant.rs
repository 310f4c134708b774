//! The drone's configuration (`plant`): its parameters (Θ or physical quantities), their
//! schedule over the flight (`events`, see [`crate::inputs::schedule`]) and its deviations
//! from the estimators' model class: an unmodelled quadratic drag (`quadratic_drag`), the
//! wind (`wind`, see [`crate::inputs::wind`]) and a lag of its motors (`motor_lag`). Only the
//! simulated drone uses `events` and the deviations; the estimators' model class does not
//! have them.

use crate::inputs::schedule::PlantEvent;
use crate::inputs::wind::Wind;
use crate::model::quadcopter::{Physical, THETA_PAPER, Theta};
use serde::{Deserialize, Serialize};

/// The drone's true parameters, as Θ or as physical quantities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PlantSpec {
    /// Θ directly (θ1…θ9 of Section V).
    Theta(Theta),
    /// Mass, drag, inertias and g; Θ is computed from them.
    Physical(Physical),
}

impl Default for PlantSpec {
    fn default() -> Self {
        Self::Theta(THETA_PAPER)
    }
}

/// The simulated drone's configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PlantJson", into = "PlantJson")]
pub struct Plant {
    /// Its parameters at t = 0 (`{"theta": [9]}` or `{"physical": {…}}`).
    pub spec: PlantSpec,
    /// Steps and ramps of its physical quantities (default none: Θ constant).
    pub events: Vec<PlantEvent>,
    /// c (kg/m) of an unmodelled drag force −c·‖v‖·v on the translational dynamics (v = ṗ):
    /// the drone's q̈ gets −c·θ1·‖v‖·v on x, y, z (θ1 = 1/m of the moment); 0 = none. With
    /// `wind`, v is the airspeed ṗ − w.
    pub quadratic_drag: f64,
    /// The wind the drone flies in (none: still air). Its drag acts on the airspeed ṗ − w.
    pub wind: Option<Wind>,
    /// Time constant τ (s) of a first-order lag from the commanded to the delivered thrust
    /// and torques, u̇ = (u_c − u)/τ, starting at u = u_c; 0 = none.
    pub motor_lag: f64,
}

impl From<PlantSpec> for Plant {
    fn from(spec: PlantSpec) -> Self {
        Self {
            spec,
            ..Self::default()
        }
    }
}

/// The JSON Schema of the JSON form ([`PlantJson`]): one object with exactly one of `theta`
/// and `physical`, and the optional `events`, `quadratic_drag`, `wind` and `motor_lag`. Written by hand because
/// `Plant` serializes through `PlantJson`, whose derived schema would allow both or neither.
#[cfg(not(target_arch = "wasm32"))]
impl schemars::JsonSchema for Plant {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Plant".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut physical = generator.subschema_for::<Physical>();
        physical.insert(
            "description".into(),
            "The drone as physical quantities; Θ is computed from them.".into(),
        );
        let event = generator.subschema_for::<PlantEvent>();
        let mut wind = generator.subschema_for::<Wind>();
        wind.insert(
            "description".into(),
            "The wind the drone flies in (default none: still air): its mean and seeded \
             Gauss–Markov gusts; the drone's drag acts on the airspeed ṗ − w."
                .into(),
        );
        let paper: Vec<String> = THETA_PAPER.iter().map(|v| v.to_string()).collect();
        let paper = paper.join(", ");
        let description = format!(
            "The simulated drone: its parameters at t = 0, their schedule over the flight \
             and its deviations from the model class (drag, wind, motor lag). Without a \
             `plant`, the paper's drone: `{{\"theta\": [{paper}]}}` (Table II)."
        );
        schemars::json_schema!({
            "description": description,
            "type": "object",
            "properties": {
                "theta": {
                    "description": "Θ directly (θ1…θ9 of Section V: 1/m, A/m, 1/Ixx, 1/Iyy, \
                        1/Izz, (Iyy−Izz)/Ixx, (Izz−Ixx)/Iyy, (Ixx−Iyy)/Izz, g); θ1, θ3, θ4, \
                        θ5 > 0, θ2 ≥ 0.",
                    "type": "array",
                    "items": {"type": "number", "minimum": -1e6, "maximum": 1e6},
                    "minItems": 9,
                    "maxItems": 9
                },
                "physical": physical,
                "events": {
                    "description": "Steps and ramps of the drone's physical quantities, \
                        sorted and not overlapping (default none: Θ constant).",
                    "type": "array",
                    "items": event,
                    "default": []
                },
                "quadratic_drag": {
                    "description": "c (kg/m) of an unmodelled drag force −c·‖v‖·v on the \
                        translational dynamics (v = ṗ): the drone's q̈ gets −c·θ1·‖v‖·v on x, \
                        y, z; 0 = none. With `wind`, v is the airspeed ṗ − w.",
                    "type": "number",
                    "minimum": 0.0,
                    "maximum": 1e3,
                    "default": 0.0
                },
                "wind": wind,
                "motor_lag": {
                    "description": "Time constant τ (s) of a first-order lag from the \
                        commanded to the delivered thrust and torques, u̇ = (u_c − u)/τ, \
                        starting at u = u_c; 0 = none, else at least dt/2.",
                    "type": "number",
                    "minimum": 0.0,
                    "maximum": 1.0,
                    "default": 0.0
                }
            },
            "additionalProperties": false,
            "oneOf": [{"required": ["theta"]}, {"required": ["physical"]}]
        })
    }
}

/// The JSON form: one object with `theta` or `physical`, and the optional fields.
#[derive(Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct PlantJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    theta: Option<Theta>,
    #[serde(skip_serializing_if = "Option::is_none")]
    physical: Option<Physical>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    events: Vec<PlantEvent>,
    #[serde(skip_serializing_if = "is_zero")]
    quadratic_drag: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    wind: Option<Wind>,
    #[serde(skip_serializing_if = "is_zero")]
    motor_lag: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl TryFrom<PlantJson> for Plant {
    type Error = String;
    fn try_from(j: PlantJson) -> Result<Self, String> {
        let spec = match (j.theta, j.physical) {
            (Some(t), None) => PlantSpec::Theta(t),
            (None, Some(p)) => PlantSpec::Physical(p),
            _ => {
                return Err(
                    "the plant needs exactly one of `theta` (9 numbers) or `physical` ({mass, drag, ixx, iyy, izz, g})"
                        .into(),
                );
            }
        };
        Ok(Self {
            spec,
            events: j.events,
            quadratic_drag: j.quadratic_drag,
            wind: j.wind,
            motor_lag: j.motor_lag,
        })
    }
}

impl From<Plant> for PlantJson {
    fn from(p: Plant) -> Self {
        let (theta, physical) = match p.spec {
            PlantSpec::Theta(t) => (Some(t), None),
            PlantSpec::Physical(p) => (None, Some(p)),
        };
        Self {
            theta,
            physical,
            events: p.events,
            quadratic_drag: p.quadratic_drag,
            wind: p.wind,
            motor_lag: p.motor_lag,
        }
    }
}
