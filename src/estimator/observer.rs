//! A disturbance observer on the horizontal position loop of Case 1's model: the model is
//! no longer free-running in x and y but a predictor whose acceleration is corrected by its own
//! output error, so that a time-varying force it cannot represent (gusts, a wind that changes)
//! does not carry its position, and through its controller its desired attitude, away from the
//! drone's.
//!
//! For j = x, y, with e = q − w and ė = q̇ − ẇ measured:
//! ẅ_j = Φ_wᵀ Θ̂ + c_j, c_j = ζ_j + a2 ė_j, ζ̇_j = a0 e_j + a1 ė_j.
//!
//! **Choice of the gains.** Linearized about the reference with the attitude loop taken as
//! immediate, the drone flies q̈ = r̈ + k_d(ṙ − q̇) + k_p(r − q) + d (d the disturbance) and the
//! model the same law on w with c for d, so e obeys ë = −k_p e − k_d ė + d − c. Without noise c
//! is a0 ∫e + a1 e + a2 ė, and the error's characteristic polynomial s³ + (k_d + a2)s² +
//! (k_p + a1)s + a0, set to (s + ω)³: a0 = ω³, a1 = 3ω² − k_p, a2 = 3ω − k_d, each at least 0
//! (for ω below max(k_d/3, √(k_p/3)) the position loop's own gain is kept). A disturbance
//! varying slower than about ω is followed.
//!
//! **Choice of where the noise enters.** The model's controller flies on w, so the noise the
//! correction puts into w reaches the model's desired attitude and the attitude errors the
//! inertias are fitted to. The position error therefore enters only through the integrator ζ:
//! the proportional term a1 is taken on ė inside it (a1 ∫ė = a1 e without noise), so the
//! position noise reaches the acceleration integrated once. Measured on the `robust` flight in
//! the model class at ω = 3 rad/s (mean |θ̃|/σ over seeds 1–3): with c = ζ + a1 e + a2 ė,
//! ζ̇ = a0 e, θ4 and θ7 were 23 and 32 σ off, with this form 3.5 and 5.4 σ; at ω = 2 rad/s θ3
//! is 4.5 σ off, and 0.8 σ with the x and y sensors' noise 100 times smaller, so what is left
//! is that noise. z has none: a constant vertical acceleration is g's (θ9) to the model.
//!
//! The measurements do not depend on Θ̂, so the sensitivities stay exact: ∂c/∂Θ̂ = S_ζ − a2 S_q̇
//! adds to the acceleration rows of Ṡ, with Ṡ_ζ = −a0 S_q − a1 S_q̇ (S_q, S_q̇ the rows of x or
//! y of S = ∂[w, ẇ]/∂Θ̂); likewise for the nuisance parameters' S_n.
//!
//! State layout: `[ζ (2), S_ζ,Θ (2×9), S_ζ,n (2×3)]`, row-major.

use super::nuisance::DYN;
use crate::model::controller::Gains;
use crate::model::quadcopter::{N, P};

/// Coordinates observed: x, y.
const AXES: usize = 2;
/// Offset of S_ζ,Θ.
const S_TH: usize = AXES;
/// Offset of S_ζ,n.
const S_N: usize = S_TH + AXES * P;
/// States the observer adds.
pub const DIM: usize = S_N + AXES * DYN;

/// The observer's gains (see the module's documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observer {
    a0: f64,
    a1: f64,
    a2: f64,
}

/// The rows of a sensitivity `s` of width `W` (S: 12×9, S_n's w and ẇ rows: 12×3) an observed
/// coordinate `j` reads: its position's and its velocity's.
#[inline(always)]
fn rows<const W: usize>(s: &[f64], j: usize) -> (&[f64], &[f64]) {
    (&s[j * W..(j + 1) * W], &s[(N + j) * W..(N + j + 1) * W])
}

impl Observer {
    /// The observer of bandwidth `omega` (rad/s) for the position gains of `gains`.
    pub fn new(omega: f64, gains: &Gains) -> Self {
        let (kp, kd) = gains.per_coordinate();
        // The two horizontal axes share the gains in every preset; x's are used for both
        // when they differ.
        Self {
            a0: omega * omega * omega,
            a1: (3.0 * omega * omega - kp[0]).max(0.0),
            a2: (3.0 * omega - kd[0]).max(0.0),
        }
    }

    /// The correction c of ẍ and ÿ for the rate errors `ed` = q̇ − ẇ and the observer's
    /// states `obs`.
    #[inline]
    pub fn injection(&self, obs: &[f64], ed: &[f64; N]) -> [f64; AXES] {
        core::array::from_fn(|j| obs[j] + self.a2 * ed[j])
    }

    /// The observer's derivatives into `dobs` and its terms of Ṡ's and Ṡ_n's acceleration
    /// rows added to `ds` (12×9) and `dsn` (S_n's rows, 3 wide), for the errors `e` = q − w,
    /// `ed` = q̇ − ẇ and the sensitivities `s`, `sn` at the stage.
    #[inline]
    pub fn derivatives(
        &self,
        (obs, e, ed): (&[f64], &[f64; N], &[f64; N]),
        (s, sn): (&[f64], &[f64]),
        (ds, dsn, dobs): (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        for j in 0..AXES {
            dobs[j] = self.a0 * e[j] + self.a1 * ed[j];
            let acc = &mut ds[(N + j) * P..(N + j + 1) * P];
            self.sensitivities(rows::<P>(s, j), obs, S_TH + j * P, acc, dobs);
            let acc = &mut dsn[(N + j) * DYN..(N + j + 1) * DYN];
            self.sensitivities(rows::<DYN>(sn, j), obs, S_N + j * DYN, acc, dobs);
        }
    }

    /// One observed coordinate's sensitivities (Θ̂'s or n's, as wide as `acc`): ∂c/∂· added
    /// to the acceleration row `acc`, the derivative of S_ζ's row at offset `at` of `obs`, from
    /// the position and velocity rows `(sq, sqd)`.
    #[inline(always)]
    fn sensitivities(
        &self,
        (sq, sqd): (&[f64], &[f64]),
        obs: &[f64],
        at: usize,
        acc: &mut [f64],
        dobs: &mut [f64],
    ) {
        for k in 0..acc.len() {
            acc[k] += obs[at + k] - self.a2 * sqd[k];
            dobs[at + k] = -self.a0 * sq[k] - self.a1 * sqd[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// The gains place the linearized error's poles at −ω three times: the characteristic
    /// polynomial's coefficients against (s + ω)³'s.
    #[test]
    fn gains_place_a_triple_pole() {
        let gains = Scenario::paper().controller;
        let (kp, kd) = gains.per_coordinate();
        for omega in [1.0, 2.0, 5.0] {
            let o = Observer::new(omega, &gains);
            assert!((kd[0] + o.a2 - 3.0 * omega).abs() < 1e-12);
            assert!((kp[0] + o.a1 - 3.0 * omega * omega).abs() < 1e-12);
            assert!((o.a0 - omega.powi(3)).abs() < 1e-12);
        }
    }
}
