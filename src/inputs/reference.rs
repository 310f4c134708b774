//! Desired trajectory q^d of Section V: positions x^d, y^d, z^d (with derivatives up to the
//! fourth, which the exact desired-angle derivatives need) and the user-defined yaw ψ^d.

use crate::error::{ConfigError, check_all, check_range};
pub use crate::model::controller::ReferenceSample;
use serde::{Deserialize, Serialize};

/// Desired position trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PositionReference {
    /// Section V: x^d = −2 + 2cos(2πt/20), y^d = 2sin(2πt/20),
    /// z^d = 3t²/30² − 2t³/30³ for t < 30 s, else 1 m.
    Paper,
    /// Hold a fixed point (m). Used to check the hover offset of the printed thrust law.
    Hover(
        #[cfg_attr(not(target_arch = "wasm32"), schemars(inner(range(min = -1e4, max = 1e4))))]
        [f64; 3],
    ),
}

/// Desired yaw ψ^d (rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum YawReference {
    /// ψ^d = value (the paper uses 0).
    Constant(
        #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = -10.0, max = 10.0)))] f64,
    ),
    /// ψ^d = offset + amplitude·sin(2πt/period + phase).
    Sine {
        /// Amplitude (rad).
        #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = -3.0, max = 3.0)))]
        amplitude: f64,
        /// Period (s), > 0.
        #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 0.0)))]
        period: f64,
        /// Phase (rad).
        #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = -1e3, max = 1e3)))]
        phase: f64,
        /// Offset (rad).
        #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = -10.0, max = 10.0)))]
        offset: f64,
    },
}

/// The reference q^d of Section V: desired positions and yaw, and an optional switch of the
/// drone's position reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Reference {
    /// Desired positions (m).
    pub position: PositionReference,
    /// Desired yaw (rad).
    pub yaw: YawReference,
    /// An intent change: from `at` on, the drone flies another position reference, while the
    /// estimators' models keep this one (what the observer assumes). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub switch: Option<ReferenceSwitch>,
}

/// The drone's new position reference from time `at` (s) on (`reference.switch`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ReferenceSwitch {
    /// Time of the switch (s), in [0, horizon].
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0)))]
    pub at: f64,
    /// The position reference flown from then on (yaw unchanged).
    pub position: PositionReference,
}

impl Default for Reference {
    fn default() -> Self {
        Self {
            position: PositionReference::Paper,
            yaw: YawReference::Constant(0.0),
            switch: None,
        }
    }
}

/// Period of the paper's circle (s).
const CIRCLE_PERIOD: f64 = 20.0;
/// Duration of the paper's altitude ramp (s).
const RAMP: f64 = 30.0;

impl Reference {
    /// Checks the hover point and the yaw reference (`field` = `reference`).
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        if let PositionReference::Hover(p) = &self.position {
            check_all(&format!("{field}.position.hover"), p, -1e4, 1e4, false)?;
        }
        if let Some(sw) = &self.switch {
            check_range(&format!("{field}.switch.at"), sw.at, 0.0, 1e6, false)?;
            if let PositionReference::Hover(p) = &sw.position {
                check_all(
                    &format!("{field}.switch.position.hover"),
                    p,
                    -1e4,
                    1e4,
                    false,
                )?;
            }
        }
        match self.yaw {
            YawReference::Constant(v) => {
                check_range(&format!("{field}.yaw.constant"), v, -10.0, 10.0, false)
            }
            YawReference::Sine {
                amplitude,
                period,
                phase,
                offset,
            } => {
                let f = |k: &str| format!("{field}.yaw.sine.{k}");
                check_range(&f("amplitude"), amplitude, -3.0, 3.0, false)?;
                check_range(&f("period"), period, 0.0, 1e6, true)?;
                check_range(&f("phase"), phase, -1e3, 1e3, false)?;
                check_range(&f("offset"), offset, -10.0, 10.0, false)
            }
        }
    }

    /// The reference and its derivatives at time `t` (s), as the estimators' models assume
    /// it (without the `switch`).
    pub fn sample(&self, t: f64) -> ReferenceSample {
        self.sample_with(&self.position, t)
    }

    /// The reference the drone flies at `t` (s): with a `switch`, its position from `at` on.
    pub fn sample_flown(&self, t: f64) -> ReferenceSample {
        match &self.switch {
            Some(sw) if t >= sw.at => self.sample_with(&sw.position, t),
            _ => self.sample(t),
        }
    }

    fn sample_with(&self, position: &PositionReference, t: f64) -> ReferenceSample {
        let pos = match position {
            PositionReference::Paper => {
                let w = 2.0 * core::f64::consts::PI / CIRCLE_PERIOD;
                let (s, c) = libm::sincos(w * t);
                let (w2, w3, w4) = (w * w, w * w * w, w * w * w * w);
                let x = [
                    -2.0 + 2.0 * c,
                    -2.0 * w * s,
                    -2.0 * w2 * c,
                    2.0 * w3 * s,
                    2.0 * w4 * c,
                ];
                let y = [
                    2.0 * s,
                    2.0 * w * c,
                    -2.0 * w2 * s,
                    -2.0 * w3 * c,
                    2.0 * w4 * s,
                ];
                let z = if t < RAMP {
                    let (a, b) = (3.0 / (RAMP * RAMP), 2.0 / (RAMP * RAMP * RAMP));
                    [
                        a * t * t - b * t * t * t,
                        2.0 * a * t - 3.0 * b * t * t,
                        2.0 * a - 6.0 * b * t,
                        -6.0 * b,
                        0.0,
                    ]
                } else {
                    [1.0, 0.0, 0.0, 0.0, 0.0]
                };
                [x, y, z]
            }
            PositionReference::Hover(p) => [
                [p[0], 0.0, 0.0, 0.0, 0.0],
                [p[1], 0.0, 0.0, 0.0, 0.0],
                [p[2], 0.0, 0.0, 0.0, 0.0],
            ],
        };
        let yaw = match self.yaw {
            YawReference::Constant(v) => [v, 0.0, 0.0],
            YawReference::Sine {
                amplitude,
                period,
                phase,
                offset,
            } => {
                let w = 2.0 * core::f64::consts::PI / period;
                let (s, c) = libm::sincos(w * t + phase);
                [
                    offset + amplitude * s,
                    amplitude * w * c,
                    -amplitude * w * w * s,
                ]
            }
        };
        ReferenceSample { pos, yaw }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_central_differences() {
        let r = Reference {
            switch: None,
            position: PositionReference::Paper,
            yaw: YawReference::Sine {
                amplitude: 0.5,
                period: 10.0,
                phase: 0.3,
                offset: 0.1,
            },
        };
        let h = 1e-5;
        for &t in &[0.7, 12.3, 29.0, 45.0] {
            let (a, b, c) = (r.sample(t - h), r.sample(t), r.sample(t + h));
            for i in 0..3 {
                for k in 0..4 {
                    let fd = (c.pos[i][k] - a.pos[i][k]) / (2.0 * h);
                    assert!((fd - b.pos[i][k + 1]).abs() < 1e-6, "t={t} i={i} k={k}");
                }
            }
            for k in 0..2 {
                let fd = (c.yaw[k] - a.yaw[k]) / (2.0 * h);
                assert!((fd - b.yaw[k + 1]).abs() < 1e-6);
            }
        }
        // Values of Section V.
        let s = r.sample(0.0);
        assert_eq!(s.pos[0][0], 0.0);
        assert_eq!(s.pos[2][0], 0.0);
        assert!((r.sample(30.0).pos[2][0] - 1.0).abs() < 1e-15);
        assert!((r.sample(29.999_999).pos[2][0] - 1.0).abs() < 1e-9);
    }
}
