//! The known excitation η of Lemma 1, added to the plant's input u and to every estimated
//! model's input v (the paper declares η scalar but adds it to u ∈ ℝ⁴; we give each of the
//! four input channels its own sum of sines).

use serde::{Deserialize, Serialize};

/// One term `amplitude · sin(frequency · t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sine {
    /// Amplitude in the channel's unit (F or τ as in Section V).
    pub amplitude: f64,
    /// Angular frequency (rad/s).
    pub frequency: f64,
    /// Phase (rad).
    #[serde(default)]
    pub phase: f64,
}

impl Sine {
    /// Shorthand constructor.
    pub const fn new(amplitude: f64, frequency: f64, phase: f64) -> Self {
        Self {
            amplitude,
            frequency,
            phase,
        }
    }
}

/// η per input channel, each a sum of sines.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Excitation {
    /// Added to the thrust F.
    pub force: Vec<Sine>,
    /// Added to τφ.
    pub tau_phi: Vec<Sine>,
    /// Added to τθ.
    pub tau_theta: Vec<Sine>,
    /// Added to τψ.
    pub tau_psi: Vec<Sine>,
}

/// Largest number of sines per channel accepted by validation (bounds the cost of a step).
pub const MAX_SINES: usize = 16;

impl Default for Excitation {
    /// The project's default excitation (the paper does not print one): a few incommensurate
    /// sines per channel at 0.5–9 rad/s, small against the control effort (hover thrust ≈
    /// 5.5, PD torques up to ≈ 1), so the flight stays close to the reference. With ψ^d = 0
    /// the yaw channel gets its own excitation; without it θ5…θ8 would have no effect on the
    /// outputs at all. See the README, "Interpretation choices".
    fn default() -> Self {
        Self {
            force: vec![Sine::new(0.5, 1.3, 0.0), Sine::new(0.5, 3.7, 1.0)],
            tau_phi: vec![Sine::new(0.5, 2.1, 0.0), Sine::new(0.5, 7.3, 0.5)],
            tau_theta: vec![Sine::new(0.5, 2.6, 0.3), Sine::new(0.5, 8.9, 1.2)],
            tau_psi: vec![Sine::new(0.5, 1.7, 0.7), Sine::new(0.5, 5.3, 2.0)],
        }
    }
}

impl Excitation {
    /// No excitation at all.
    pub fn none() -> Self {
        Self {
            force: Vec::new(),
            tau_phi: Vec::new(),
            tau_theta: Vec::new(),
            tau_psi: Vec::new(),
        }
    }

    /// The channels in input order [F, τφ, τθ, τψ].
    pub fn channels(&self) -> [&[Sine]; 4] {
        [&self.force, &self.tau_phi, &self.tau_theta, &self.tau_psi]
    }

    /// η(t) and η̇(t) for the four channels.
    pub fn eval(&self, t: f64) -> ([f64; 4], [f64; 4]) {
        let mut eta = [0.0; 4];
        let mut eta_dot = [0.0; 4];
        for (c, sines) in self.channels().iter().enumerate() {
            for s in sines.iter() {
                let arg = s.frequency * t + s.phase;
                eta[c] += s.amplitude * libm::sin(arg);
                eta_dot[c] += s.amplitude * s.frequency * libm::cos(arg);
            }
        }
        (eta, eta_dot)
    }
}
