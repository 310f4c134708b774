//! The known excitation η of Lemma 1, added to the plant's input u and to every estimated
//! model's input v (the paper declares η scalar but adds it to u ∈ ℝ⁴; we give each of the
//! four input channels its own sum of sines).

use crate::error::{ConfigError, check_range};
use serde::{Deserialize, Serialize};

/// One term `amplitude · sin(frequency · t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Sine {
    /// Amplitude in the channel's unit (F or τ as in Section V).
    pub amplitude: f64,
    /// Angular frequency (rad/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0)))]
    pub frequency: f64,
    /// Phase (rad).
    #[serde(default)]
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = -1e3, max = 1e3)))]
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
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Excitation {
    /// Added to the thrust F.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(length(max = 16)))]
    pub force: Vec<Sine>,
    /// Added to τφ.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(length(max = 16)))]
    pub tau_phi: Vec<Sine>,
    /// Added to τθ.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(length(max = 16)))]
    pub tau_theta: Vec<Sine>,
    /// Added to τψ.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(length(max = 16)))]
    pub tau_psi: Vec<Sine>,
}

/// Largest number of sines per channel accepted by validation (bounds the cost of a step).
pub const MAX_SINES: usize = 16;

impl Default for Excitation {
    /// The project's default excitation (the paper prints none), chosen from the loop
    /// dynamics (README, "Interpretation choices"):
    ///
    /// - F: 2 sin 1.3t + 2 sin(3.7t + 1) + 2 sin(9.1t + 2), around the altitude loop's
    ///   bandwidth, so that 1/m and g separate (at hover only g·m is seen).
    /// - τφ: 4 sin 12t + sin(41t + 1) + sin(127t + 2) + sin(331t + 0.5), and τθ likewise at
    ///   13.7, 47, 139, 293 rad/s: the attitude loop s² + θ3·k_d·s + θ3·k_p has poles near
    ///   −0.27 and −487 rad/s and the angles depend on 1/I only near the fast pole, hence the
    ///   comb up to a few hundred rad/s. Roll/pitch stay within ≈ 5.5°.
    /// - τψ: none. With ψ^d = 0 the yaw axis is not excited, as in the paper, and θ5…θ8
    ///   have no effect on the outputs (Table II's "cannot excite that axis").
    fn default() -> Self {
        Self {
            force: vec![
                Sine::new(2.0, 1.3, 0.0),
                Sine::new(2.0, 3.7, 1.0),
                Sine::new(2.0, 9.1, 2.0),
            ],
            tau_phi: vec![
                Sine::new(4.0, 12.0, 0.0),
                Sine::new(1.0, 41.0, 1.0),
                Sine::new(1.0, 127.0, 2.0),
                Sine::new(1.0, 331.0, 0.5),
            ],
            tau_theta: vec![
                Sine::new(4.0, 13.7, 0.5),
                Sine::new(1.0, 47.0, 0.3),
                Sine::new(1.0, 139.0, 1.1),
                Sine::new(1.0, 293.0, 2.2),
            ],
            tau_psi: Vec::new(),
        }
    }
}

/// Largest accepted ω·dt for an excitation sine (≥ 12 steps per period).
pub const MAX_OMEGA_DT: f64 = 0.5;

impl Excitation {
    /// Names of the input channels, as the JSON fields.
    pub const CHANNELS: [&'static str; 4] = ["force", "tau_phi", "tau_theta", "tau_psi"];

    /// Checks every sine for steps of `dt` seconds (`field` = `excitation`).
    pub fn validate(&self, field: &str, dt: f64) -> Result<(), ConfigError> {
        for (c, sines) in self.channels().iter().enumerate() {
            let f = format!("{field}.{}", Self::CHANNELS[c]);
            if sines.len() > MAX_SINES {
                return Err(ConfigError::invalid(
                    f,
                    format!("at most {MAX_SINES} sines per channel, got {}", sines.len()),
                ));
            }
            for (i, s) in sines.iter().enumerate() {
                check_range(
                    &format!("{f}[{i}].amplitude"),
                    s.amplitude,
                    -1e4,
                    1e4,
                    false,
                )?;
                check_range(
                    &format!("{f}[{i}].frequency"),
                    s.frequency,
                    0.0,
                    MAX_OMEGA_DT / dt,
                    false,
                )
                .map_err(|e| e.with_note(format!("rad/s; ω·dt ≤ {MAX_OMEGA_DT}")))?;
                check_range(&format!("{f}[{i}].phase"), s.phase, -1e3, 1e3, false)?;
            }
        }
        Ok(())
    }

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
                let (sin, cos) = libm::sincos(s.frequency * t + s.phase);
                eta[c] += s.amplitude * sin;
                eta_dot[c] += s.amplitude * s.frequency * cos;
            }
        }
        (eta, eta_dot)
    }
}

/// Steps between exact re-evaluations of the rotating phasors of [`StageClock`].
pub const RESYNC_STEPS: u64 = 1024;

/// One sine term as a rotating phasor (s, c) = (sin, cos)(ω t + φ).
#[derive(Clone, Debug)]
struct Phasor {
    channel: usize,
    amplitude: f64,
    omega: f64,
    phase: f64,
    /// (sin, cos)(ω h/2): rotation by half a step.
    half: (f64, f64),
    s: f64,
    c: f64,
}

/// η and η̇ at the three distinct RK4 stage times of consecutive steps.
///
/// Instead of 2 transcendental calls per sine and stage time, each term is advanced by
/// exact-arithmetic rotations through (sin, cos)(ω h/2), re-evaluated exactly every
/// [`RESYNC_STEPS`] steps (rounding drift stays below ≈ 1e-13 relative). Only IEEE
/// multiplications and additions are involved, so native and WebAssembly agree bit for bit.
/// Set-up allocates; stepping does not.
#[derive(Clone, Debug)]
pub struct StageClock {
    terms: Vec<Phasor>,
    h: f64,
    step: u64,
    /// Re-evaluate the phasors at the next step (after a [`StageClock::seek`]).
    resync_next: bool,
}

impl StageClock {
    /// A clock for `excitation` with step `h` (s), positioned at step 0.
    pub fn new(excitation: &Excitation, h: f64) -> Self {
        let mut terms = Vec::new();
        for (channel, sines) in excitation.channels().iter().enumerate() {
            for s in sines.iter() {
                terms.push(Phasor {
                    channel,
                    amplitude: s.amplitude,
                    omega: s.frequency,
                    phase: s.phase,
                    half: libm::sincos(0.5 * s.frequency * h),
                    s: 0.0,
                    c: 0.0,
                });
            }
        }
        Self {
            terms,
            h,
            step: 0,
            resync_next: false,
        }
    }

    /// Positions the clock at step `k` (its phasors re-evaluated at the next step).
    pub fn seek(&mut self, k: u64) {
        self.step = k;
        self.resync_next = true;
    }

    /// (η, η̇) at t_k, t_k + h/2, t_k + h for the current step k; then moves to step k + 1.
    pub fn next_step(&mut self) -> [([f64; 4], [f64; 4]); 3] {
        let mut out = [([0.0; 4], [0.0; 4]); 3];
        let resync = self.resync_next || self.step.is_multiple_of(RESYNC_STEPS);
        self.resync_next = false;
        let t = self.step as f64 * self.h;
        for p in self.terms.iter_mut() {
            if resync {
                (p.s, p.c) = libm::sincos(p.omega * t + p.phase);
            }
            let (sh, ch) = p.half;
            for (j, o) in out.iter_mut().enumerate() {
                if j > 0 {
                    let s = p.s * ch + p.c * sh;
                    p.c = p.c * ch - p.s * sh;
                    p.s = s;
                }
                o.0[p.channel] += p.amplitude * p.s;
                o.1[p.channel] += p.amplitude * p.omega * p.c;
            }
        }
        self.step += 1;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_matches_direct_evaluation() {
        let ex = Excitation::default();
        let h = 1e-3;
        let mut clock = StageClock::new(&ex, h);
        let mut worst: f64 = 0.0;
        for k in 0..5000u64 {
            let stages = clock.next_step();
            for (j, off) in [0.0, 0.5, 1.0].iter().enumerate() {
                let (eta, eta_dot) = ex.eval((k as f64 + off) * h);
                for c in 0..4 {
                    worst = worst.max((stages[j].0[c] - eta[c]).abs());
                    worst = worst.max((stages[j].1[c] - eta_dot[c]).abs() / 331.0);
                }
            }
        }
        assert!(worst < 1e-11, "{worst:e}");
    }
}
