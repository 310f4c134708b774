//! The drone's parameter schedule (`plant.events`): steps and linear ramps of its physical
//! quantities over time, so that the true Θ(t) changes during a flight (a payload picked up
//! or dropped, a slow drag drift). Only the drone is told; the estimators are not.
//!
//! An event multiplies quantities by factors (relative form): a **step**
//! `{"at": T, "scale": {"mass": 0.7}}` multiplies m by 0.7 from the first step k with
//! t_k = k·dt ≥ T on; a **ramp** `{"from": T0, "to": T1, "scale": {"drag": 1.5}}` multiplies A
//! by 1 + (1.5 − 1)·clamp((t_k − T0)/(T1 − T0), 0, 1). Factors of successive events compound.
//! Events must be sorted and must not overlap (each starts at or after the previous one's
//! end). Θ is held constant over each integration step at its value at the step's start
//! t_k (Θ changes at step granularity).
//!
//! Θ(t) from the factors f = (f_m, f_A, f_xx, f_yy, f_zz) and the drone's initial Θ⁰ (any Θ,
//! also one given directly; with every factor 1 it is Θ⁰ bit for bit):
//! θ1 = θ1⁰/f_m, θ2 = θ2⁰·f_A/f_m, θ3…θ5 = θ⁰/f_xx, θ⁰/f_yy, θ⁰/f_zz,
//! θ6 = (f_yy·θ6⁰ + (f_yy − f_zz)·θ3⁰/θ5⁰)/f_xx (= (f_yy·Iyy − f_zz·Izz)/(f_xx·Ixx)), θ7 and θ8
//! alike by cyclic permutation, θ9 = θ9⁰ (g does not change).

use crate::error::{ConfigError, check_range};
use crate::model::quadcopter::{P, Theta};
use serde::{Deserialize, Serialize};

/// Factors on the physical quantities (1 = unchanged; absent = 1).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Scale {
    /// Factor on the mass m, in (0, 100].
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub mass: Option<f64>,
    /// Factor on the drag coefficient A, in [0, 100].
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 100.0)))]
    pub drag: Option<f64>,
    /// Factor on Ixx, in (0, 100].
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub ixx: Option<f64>,
    /// Factor on Iyy, in (0, 100].
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub iyy: Option<f64>,
    /// Factor on Izz, in (0, 100].
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 100.0), extend("exclusiveMinimum" = 0.0)))]
    pub izz: Option<f64>,
}

/// Largest factor an event may apply.
pub const MAX_FACTOR: f64 = 100.0;

impl Scale {
    /// The factors as (f_m, f_A, f_xx, f_yy, f_zz).
    pub fn factors(&self) -> [f64; 5] {
        [self.mass, self.drag, self.ixx, self.iyy, self.izz].map(|f| f.unwrap_or(1.0))
    }

    fn validate(&self, field: &str) -> Result<(), ConfigError> {
        let names = ["mass", "drag", "ixx", "iyy", "izz"];
        let given = [self.mass, self.drag, self.ixx, self.iyy, self.izz];
        if given.iter().all(Option::is_none) {
            return Err(ConfigError::relation(
                field,
                "an event must scale at least one of mass, drag, ixx, iyy, izz",
            ));
        }
        for (name, f) in names.iter().zip(given) {
            if let Some(f) = f {
                // A mass or inertia must stay positive; a drag may vanish.
                let open = *name != "drag";
                check_range(&format!("{field}.{name}"), f, 0.0, MAX_FACTOR, open)?;
            }
        }
        Ok(())
    }
}

/// One event of `plant.events`: a step (`at`) or a linear ramp (`from`, `to`), times in s.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct PlantEvent {
    /// Time of a step (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0)))]
    pub at: Option<f64>,
    /// Start of a ramp (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0)))]
    pub from: Option<f64>,
    /// End of a ramp (s), > `from`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("exclusiveMinimum" = 0.0)))]
    pub to: Option<f64>,
    /// The factors reached at the event's end.
    pub scale: Scale,
}

impl PlantEvent {
    /// A step at `at` s.
    pub fn step(at: f64, scale: Scale) -> Self {
        Self {
            at: Some(at),
            scale,
            ..Self::default()
        }
    }

    /// A ramp from `from` to `to` s.
    pub fn ramp(from: f64, to: f64, scale: Scale) -> Self {
        Self {
            from: Some(from),
            to: Some(to),
            scale,
            ..Self::default()
        }
    }

    /// (start, end) of the event (s); equal for a step. Call on a validated event.
    pub fn span(&self) -> (f64, f64) {
        match (self.at, self.from, self.to) {
            (Some(t), _, _) => (t, t),
            (None, Some(a), Some(b)) => (a, b),
            _ => (f64::NAN, f64::NAN),
        }
    }
}

/// Checks `plant.events` (`field` = `plant.events`) against the horizon (s): each event a
/// step or a ramp within [0, horizon], with valid factors, sorted and not overlapping.
pub fn validate_events(
    field: &str,
    events: &[PlantEvent],
    horizon: f64,
) -> Result<(), ConfigError> {
    let mut prev_end: f64 = 0.0;
    for (i, e) in events.iter().enumerate() {
        let f = format!("{field}[{i}]");
        let (start, end) = match (e.at, e.from, e.to) {
            (Some(t), None, None) => {
                check_range(&format!("{f}.at"), t, 0.0, horizon, false)
                    .map_err(|err| err.with_note("0 ≤ at ≤ horizon"))?;
                (t, t)
            }
            (None, Some(a), Some(b)) => {
                check_range(&format!("{f}.from"), a, 0.0, horizon, false)
                    .map_err(|err| err.with_note("0 ≤ from ≤ horizon"))?;
                check_range(&format!("{f}.to"), b, a, horizon, true)
                    .map_err(|err| err.with_note("from < to ≤ horizon"))?;
                (a, b)
            }
            _ => {
                return Err(ConfigError::relation(
                    f,
                    "an event is a step {\"at\": T, \"scale\": {…}} or a ramp \
                     {\"from\": T0, \"to\": T1, \"scale\": {…}}: give `at` alone or both `from` and `to`",
                ));
            }
        };
        e.scale.validate(&format!("{f}.scale"))?;
        if i > 0 && start < prev_end {
            return Err(ConfigError::relation(
                f,
                format!(
                    "events must be sorted and must not overlap: this one starts at {start} s, \
                     before the previous one ends ({prev_end} s)"
                ),
            ));
        }
        prev_end = end;
    }
    Ok(())
}

/// Θ of the drone with factors `f` = (f_m, f_A, f_xx, f_yy, f_zz) applied to `base` (see the
/// module's documentation); `base` itself when every factor is 1.
pub fn scaled_theta(base: &Theta, f: &[f64; 5]) -> Theta {
    if f.iter().all(|&v| v == 1.0) {
        return *base;
    }
    let [fm, fa, fx, fy, fz] = *f;
    let b = base;
    [
        b[0] / fm,
        b[1] * fa / fm,
        b[2] / fx,
        b[3] / fy,
        b[4] / fz,
        (fy * b[5] + (fy - fz) * b[2] / b[4]) / fx,
        (fz * b[6] + (fz - fx) * b[3] / b[2]) / fy,
        (fx * b[7] + (fx - fy) * b[4] / b[3]) / fz,
        b[8],
    ]
}

#[derive(Clone, Debug, PartialEq)]
struct Compiled {
    /// First step at which the event acts (a step: its full factor from here on).
    first_step: u64,
    /// Ramp times (s); `None` for a step.
    ramp: Option<(f64, f64)>,
    factors: [f64; 5],
}

/// The schedule of one run: Θ at every step.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    base: Theta,
    events: Vec<Compiled>,
    dt: f64,
}

/// The first step k with k·dt ≥ t, t a multiple of dt counting as reached despite rounding
/// (t/dt within 1e-6 steps of an integer).
pub fn first_step_at(t: f64, dt: f64) -> u64 {
    (t / dt - 1e-6).ceil().max(0.0) as u64
}

impl Schedule {
    /// The schedule of the (validated) events with initial Θ `base` and step `dt` (s).
    pub fn new(base: Theta, events: &[PlantEvent], dt: f64) -> Self {
        let events = events
            .iter()
            .map(|e| {
                let (start, end) = e.span();
                Compiled {
                    first_step: first_step_at(start, dt),
                    ramp: e.from.map(|_| (start, end)),
                    factors: e.scale.factors(),
                }
            })
            .collect();
        Self { base, events, dt }
    }

    /// True if Θ never changes.
    pub fn is_constant(&self) -> bool {
        self.events.is_empty()
    }

    /// The compounded factors (f_m, f_A, f_xx, f_yy, f_zz) at step `k`.
    pub fn factors_at(&self, k: u64) -> [f64; 5] {
        let mut f = [1.0; 5];
        let t = k as f64 * self.dt;
        for e in &self.events {
            if k < e.first_step {
                break;
            }
            let p = match e.ramp {
                None => 1.0,
                Some((a, b)) => ((t - a) / (b - a)).clamp(0.0, 1.0),
            };
            for (fi, ei) in f.iter_mut().zip(e.factors) {
                *fi *= if p == 1.0 { ei } else { 1.0 + (ei - 1.0) * p };
            }
        }
        f
    }

    /// Θ at step `k` (held over the step from t_k to t_{k+1}).
    pub fn theta_at(&self, k: u64) -> Theta {
        if self.events.is_empty() || k < self.events[0].first_step {
            return self.base;
        }
        scaled_theta(&self.base, &self.factors_at(k))
    }

    /// Θ at the start (`base`) and at the end of every event: the values between which Θ(t)
    /// moves (for the stiffness check).
    pub fn extremes(&self) -> Vec<Theta> {
        let mut f = [1.0; 5];
        let mut out = vec![self.base];
        for e in &self.events {
            for (fi, ei) in f.iter_mut().zip(e.factors) {
                *fi *= ei;
            }
            out.push(scaled_theta(&self.base, &f));
        }
        out
    }
}

/// The parameters whose truth differs between `a` and `b` (0-based indices).
pub fn changed(a: &Theta, b: &Theta) -> Vec<usize> {
    (0..P).filter(|&k| a[k] != b[k]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::quadcopter::Physical;

    #[test]
    fn scaled_theta_is_the_scaled_drone() {
        let p = Physical {
            mass: 0.56,
            drag: 0.1,
            ixx: 0.0142,
            iyy: 0.015,
            izz: 0.0284,
            g: 9.81,
        };
        let f = [0.7, 1.3, 0.8, 0.9, 0.75];
        let q = Physical {
            mass: p.mass * f[0],
            drag: p.drag * f[1],
            ixx: p.ixx * f[2],
            iyy: p.iyy * f[3],
            izz: p.izz * f[4],
            g: p.g,
        };
        let (a, b) = (scaled_theta(&p.theta(), &f), q.theta());
        for k in 0..P {
            assert!(
                (a[k] - b[k]).abs() <= 1e-12 * b[k].abs().max(1.0),
                "θ{}",
                k + 1
            );
        }
        assert_eq!(scaled_theta(&p.theta(), &[1.0; 5]), p.theta());
    }

    #[test]
    fn first_step_is_the_first_at_or_after() {
        assert_eq!(first_step_at(60.0, 1e-3), 60_000);
        assert_eq!(first_step_at(0.0, 1e-3), 0);
        assert_eq!(first_step_at(0.0105, 1e-3), 11);
        assert_eq!(first_step_at(0.0095, 1e-3), 10);
        for k in [1u64, 7, 333, 12_345] {
            assert_eq!(first_step_at(k as f64 * 1e-3, 1e-3), k);
        }
    }
}
