//! Errors as data. Configuration errors name the field (a JSON path such as
//! `cases.admittance.lambda1[2]`) and what is wrong with it ([`ErrorKind`]), so that the CLI prints one line, the wasm layer
//! throws an `Error` carrying `.field` and `.kind`, and the page marks the control. Each
//! subsystem validates its own config beside its type with the helpers here. A case or drone that
//! diverges during a run is stopped with a [`Divergence`] (when and why).

use serde::Serialize;
use std::fmt;

/// What is wrong with a field.
#[derive(Clone, Debug, PartialEq)]
pub enum ErrorKind {
    /// A number outside its allowed interval (or not finite).
    OutOfRange {
        /// Lower bound.
        lo: f64,
        /// Upper bound (inclusive).
        hi: f64,
        /// The lower bound is excluded.
        open_lo: bool,
        /// The value given.
        got: f64,
        /// What the field is, or why the range (shown after the range), if anything.
        note: Option<String>,
    },
    /// A value of the right type but not allowed (an integer out of range, a list too long).
    InvalidValue(String),
    /// A relation between fields does not hold (Λ1 ≠ Λ2, lower ≤ upper, dt against the
    /// stiffest pole, at least one case).
    Relation(String),
    /// The JSON has the wrong shape for the field: wrong type, unknown or missing field,
    /// unknown variant (serde's message).
    WrongType(String),
    /// A field the scenario does not have (serde's message).
    UnknownField(String),
    /// The text is not JSON, or the top level is not an object.
    NotJson(String),
}

impl ErrorKind {
    /// A stable machine-readable name: `out_of_range`, `invalid_value`, `relation`,
    /// `wrong_type`, `unknown_field`, `not_json`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::OutOfRange { .. } => "out_of_range",
            Self::InvalidValue(_) => "invalid_value",
            Self::Relation(_) => "relation",
            Self::WrongType(_) => "wrong_type",
            Self::UnknownField(_) => "unknown_field",
            Self::NotJson(_) => "not_json",
        }
    }
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::OutOfRange {
                lo,
                hi,
                open_lo,
                got,
                note,
            } => {
                let lb = if *open_lo { "(" } else { "[" };
                write!(f, "must be a finite number in {lb}{lo}, {hi}], got {got}")?;
                match note {
                    Some(n) => write!(f, " ({n})"),
                    None => Ok(()),
                }
            }
            Self::InvalidValue(m)
            | Self::Relation(m)
            | Self::WrongType(m)
            | Self::UnknownField(m)
            | Self::NotJson(m) => f.write_str(m),
        }
    }
}

/// A configuration error naming the field and what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    /// Path of the offending field ("" for the whole scenario).
    pub field: String,
    /// What is wrong.
    pub kind: ErrorKind,
}

impl ConfigError {
    /// An error of `kind` at `field`.
    pub fn new(field: impl Into<String>, kind: ErrorKind) -> Self {
        Self {
            field: field.into(),
            kind,
        }
    }

    /// What is wrong and the allowed range (without the field).
    pub fn message(&self) -> String {
        self.kind.to_string()
    }

    /// A [`ErrorKind::Relation`] error.
    pub fn relation(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(field, ErrorKind::Relation(message.into()))
    }

    /// An [`ErrorKind::InvalidValue`] error.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(field, ErrorKind::InvalidValue(message.into()))
    }

    /// Adds (or replaces) the note of an out-of-range error.
    pub fn with_note(mut self, text: impl Into<String>) -> Self {
        if let ErrorKind::OutOfRange { note, .. } = &mut self.kind {
            *note = Some(text.into());
        }
        self
    }

    /// From a deserialization error at `path`: unknown fields, wrong types, missing fields.
    pub fn from_serde(path: String, message: String) -> Self {
        let kind = if message.starts_with("unknown field") {
            ErrorKind::UnknownField(message)
        } else {
            ErrorKind::WrongType(message)
        };
        Self::new(path, kind)
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() || self.field == "." {
            write!(f, "invalid scenario: {}", self.kind)
        } else {
            write!(f, "invalid scenario field `{}`: {}", self.field, self.kind)
        }
    }
}

impl std::error::Error for ConfigError {}

/// Checks that `v` is finite and within [lo, hi] (the lower bound excluded if `open_lo`).
pub fn check_range(
    field: &str,
    v: f64,
    lo: f64,
    hi: f64,
    open_lo: bool,
) -> Result<(), ConfigError> {
    let ok = v.is_finite() && (if open_lo { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            ErrorKind::OutOfRange {
                lo,
                hi,
                open_lo,
                got: v,
                note: None,
            },
        ))
    }
}

/// [`check_range`] for every element, naming `field[i]`.
pub fn check_all(
    field: &str,
    vs: &[f64],
    lo: f64,
    hi: f64,
    open_lo: bool,
) -> Result<(), ConfigError> {
    for (i, &v) in vs.iter().enumerate() {
        check_range(&format!("{field}[{i}]"), v, lo, hi, open_lo)?;
    }
    Ok(())
}

/// Why a case was stopped.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Divergence {
    /// Time at which the state was found non-finite or exploding (s).
    pub time: f64,
    /// Human-readable reason naming the offending quantity.
    pub reason: String,
}
