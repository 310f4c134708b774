//! The exact output sensitivity of an estimated model, for the Gauss–Newton laws
//! ([`super::gauss_newton::GaussNewton`] with [`super::Sensitivity::Exact`]).
//!
//! Every CLOE model is, with Θ̂ held, the closed loop ẅ = Φ(w, ẇ, v)ᵀ Θ̂ with
//! v = K f(q^d − w) + η (eq. 2; Cases 2/3 form the same solution through their filters,
//! see [`super::filter`]). Its sensitivity S = ∂[w, ẇ]/∂Θ̂ (12×9) obeys the variational
//! equation
//!
//! ```text
//! Ṡ_w = S_ẇ,   Ṡ_ẇ = (∂ẅ/∂[w, ẇ]) S + ∂ẅ/∂Θ̂,   S(t0) = 0,
//! ```
//!
//! the controller's dependence on Θ̂ included. Its right-hand side is evaluated by forward-mode
//! dual numbers ([`crate::model::ad`]) carrying S's nine columns as directions
//! ([`derivative_along`]), not by forming the closed loop's Jacobian and multiplying. It is integrated by the same RK4 step as the
//! model, stored row-major (`S[i][p]` at `i·P + p`, rows w then ẇ) inside the estimator's
//! state. The Gauss–Newton gradient is Σ_i S_iᵀ e_i/σ_i² over the measured coordinates and
//! the information added per step is h·Σ_i S_iᵀ S_i/σ_i².

use crate::model::ad::{JAC_INPUTS, closed_loop_with_tangents};
use crate::model::controller::{ClosedLoop, Exogenous, Gains};
use crate::model::quadcopter::{N, P, Theta};

/// The coordinate z in q.
const Z: usize = 2;

/// Number of state components of S (12×9).
pub const DIM: usize = 2 * N * P;

/// Weights 1/σ of the measured coordinates: positions and angles, and their rates if
/// measured. σ is floored at [`super::contract::SIGMA_FLOOR`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// 1/σ_q.
    pub q: [f64; N],
    /// 1/σ_q̇, if the case measures q̇.
    pub qd: Option<[f64; N]>,
}

impl Weights {
    /// From the sensors' σ on q and q̇ (`velocity`: whether q̇ is measured).
    pub fn new(noise_std: &([f64; N], [f64; N]), velocity: bool) -> Self {
        let w = |s: &[f64; N]| s.map(|v| 1.0 / v.max(super::contract::SIGMA_FLOOR));
        Self {
            q: w(&noise_std.0),
            qd: velocity.then(|| w(&noise_std.1)),
        }
    }
}

/// The weights a Gauss–Newton law steps with: the sensors' 1/σ (`base`) and, under a
/// [`super::gauss_newton::ResidualGate`], those weights reduced per coordinate by the gate (`now`; equal
/// to `base` without a gate); and the watch of a [`super::gauss_newton::CovarianceReset`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataWeights {
    base: Weights,
    /// The weights of the current step.
    pub now: Weights,
    gate: Option<super::gauss_newton::ResidualGate>,
    /// r_i: the windowed mean of (e_i/σ_i)², q's coordinates then q̇'s.
    power: [f64; 2 * N],
    reset: Option<super::gauss_newton::CovarianceReset>,
    /// The covariance reset's r_i (its own window).
    watch: [f64; 2 * N],
    /// The time from which the reset watches (its hold after the start or the last reset).
    watch_from: f64,
}

impl DataWeights {
    /// The sensors' weights `base`, gated by `gate` if given, watched for a change by `reset`.
    pub fn new(
        base: Weights,
        gate: Option<super::gauss_newton::ResidualGate>,
        reset: Option<super::gauss_newton::CovarianceReset>,
    ) -> Self {
        Self {
            base,
            now: base,
            gate,
            power: [1.0; 2 * N],
            reset,
            watch: [1.0; 2 * N],
            watch_from: reset.map_or(0.0, |r| r.hold),
        }
    }

    /// Whether the gate or the reset needs the output errors (see [`DataWeights::observe`]).
    #[inline]
    pub fn gated(&self) -> bool {
        self.gate.is_some() || self.reset.is_some()
    }

    /// Takes the output errors `e` = q − w (and `ed` = q̇ − ẇ, used only if q̇ is measured) at
    /// a step's start, at time `t`, into r_i over a step of `h` s, and sets `now`: 1/σ_i
    /// divided by √max(1, r_i/κ). Under a covariance reset, also into the reset's r_i; true
    /// when one exceeds its κ at t past the hold: the caller resets P, and every r_i here
    /// restarts at 1 and the hold again. No-op (false) with neither.
    pub fn observe(&mut self, e: &[f64; N], ed: &[f64; N], h: f64, t: f64) -> bool {
        let z: [f64; 2 * N] = core::array::from_fn(|i| {
            if i < N {
                e[i] * self.base.q[i]
            } else {
                self.base.qd.map_or(0.0, |w| ed[i - N] * w[i - N])
            }
        });
        let rows = if self.base.qd.is_some() { 2 * N } else { N };
        if let Some(gate) = self.gate {
            let a = (h / gate.window).min(1.0);
            for i in 0..rows {
                self.power[i] += a * (z[i] * z[i] - self.power[i]);
            }
            let w = |i: usize, base: f64| base / (self.power[i] / gate.ratio).max(1.0).sqrt();
            self.now.q = core::array::from_fn(|i| w(i, self.base.q[i]));
            if let Some(base) = &self.base.qd {
                self.now.qd = Some(core::array::from_fn(|i| w(N + i, base[i])));
            }
        }
        let Some(reset) = self.reset else {
            return false;
        };
        let a = (h / reset.window).min(1.0);
        for i in 0..rows {
            self.watch[i] += a * (z[i] * z[i] - self.watch[i]);
        }
        if t < self.watch_from || !self.watch[..rows].iter().any(|&r| r > reset.ratio) {
            return false;
        }
        self.watch = [1.0; 2 * N];
        self.power = [1.0; 2 * N];
        self.now = self.base;
        self.watch_from = t + reset.hold;
        true
    }
}

/// The data weight c(t)² of a Gauss–Newton law with tempering `tempering` (s; 0: off, c = 1)
/// and ramp shape `power` at time `t` for sensors sampled every `dt` s:
/// 1 + (1/dt − 1)·min(t/T, 1)^p.
#[inline]
pub fn data_weight(t: f64, dt: f64, tempering: f64, power: f64) -> f64 {
    if tempering > 0.0 {
        let r = (t / tempering).min(1.0);
        let r = if power == 1.0 { r } else { libm::pow(r, power) };
        1.0 + (1.0 / dt - 1.0) * r
    } else {
        1.0
    }
}

/// Ṡ into `ds` (both [`DIM`] long, `s` the current S) at the model's (w, ẇ, Θ̂): S's nine
/// columns propagated through the closed loop as nine directions of one forward pass
/// ([`crate::model::ad::closed_loop_tangents`] seeded by the rows of S_w and S_ẇ, and the identity for Θ̂), so
/// that Ṡ_ẇ = (∂ẅ/∂[w, ẇ]) S + ∂ẅ/∂Θ̂ comes out without the 6×21 Jacobian being formed. It
/// equals [`derivative`] of that Jacobian up to the order of the floating-point sums.
/// Returns the model's closed loop at (w, ẇ), the values of the same pass (equal bit for bit
/// to [`crate::model::controller::closed_loop`]'s), so that the model's own right-hand side
/// needs no second evaluation.
#[inline]
pub fn derivative_along(
    gains: &Gains,
    theta: &Theta,
    (w, wd): (&[f64; N], &[f64; N]),
    exo: &Exogenous,
    s: &[f64],
    ds: &mut [f64],
) -> ClosedLoop {
    let row = |i: usize| -> [f64; LANES] {
        let mut r = [0.0; LANES];
        r[..P].copy_from_slice(&s[i * P..(i + 1) * P]);
        r
    };
    let dq: [[f64; LANES]; N] = core::array::from_fn(row);
    let dqd: [[f64; LANES]; N] = core::array::from_fn(|i| row(N + i));
    let (cl, dacc) =
        closed_loop_with_tangents(gains, (theta, &IDENTITY_PADDED), (w, &dq), (wd, &dqd), exo);
    ds[..N * P].copy_from_slice(&s[N * P..2 * N * P]);
    for i in 0..N {
        ds[(N + i) * P..(N + i + 1) * P].copy_from_slice(&dacc[i][..P]);
    }
    cl
}

/// The directions of the dual numbers of [`derivative_along`]: S's nine columns, and in
/// WebAssembly a zero tenth, so that every operation there works on whole f64x2 pairs
/// instead of four pairs and a lone scalar (measured: the Gauss–Newton step 12–20 % faster
/// in Node; natively the tenth lane costs more than it saves). Lanes are independent IEEE
/// operations, so S's nine come out with the same bits either way.
const LANES: usize = if cfg!(target_arch = "wasm32") {
    P + 1
} else {
    P
};

/// The tangents of Θ̂ with respect to itself along `L` ≥ P dual-number directions: the 9×9
/// identity on the first nine, zero on the rest (padding, or directions Θ̂ does not depend on).
pub(crate) const fn theta_tangents<const L: usize>() -> [[f64; L]; P] {
    let mut m = [[0.0; L]; P];
    let mut k = 0;
    while k < P {
        m[k][k] = 1.0;
        k += 1;
    }
    m
}

/// The tangents of Θ̂ with respect to itself: the 9×9 identity (and the zero tenth
/// direction of [`LANES`]).
const IDENTITY_PADDED: [[f64; LANES]; P] = theta_tangents();

/// Ṡ into `ds` (both [`DIM`] long, `s` the current S) given the closed loop's Jacobian
/// `jac[i][j]` = ∂ẅ_i/∂z_j, z = [w, ẇ, Θ̂], at the model's (w, ẇ, Θ̂): the variational
/// equation as written, Jacobian times S. The reference the tests hold
/// [`derivative_along`] to (the estimators step with that one).
#[inline]
pub fn derivative(jac: &[[f64; JAC_INPUTS]; N], s: &[f64], ds: &mut [f64]) {
    for i in 0..N {
        for p in 0..P {
            ds[i * P + p] = s[(N + i) * P + p];
            let mut v = jac[i][2 * N + p];
            for j in 0..2 * N {
                v += jac[i][j] * s[j * P + p];
            }
            ds[(N + i) * P + p] = v;
        }
    }
}

/// The Gauss–Newton gradient Σ_i S_w,iᵀ e_i/σ_i² (+ S_ẇ,iᵀ ė_i/σ_q̇,i² if q̇ is measured)
/// for the errors `e` = q − w and `ed` = q̇ − ẇ (`ed` unused without q̇).
#[inline]
pub fn gradient(s: &[f64], e: &[f64; N], ed: &[f64; N], wt: &Weights) -> Theta {
    let at = |i: usize, p: usize| s[i * P + p];
    let mut g = [0.0; P];
    for i in 0..N {
        let ew = e[i] * wt.q[i] * wt.q[i];
        match &wt.qd {
            Some(wqd) => {
                let edw = ed[i] * wqd[i] * wqd[i];
                for p in 0..P {
                    g[p] += at(i, p) * ew + at(N + i, p) * edw;
                }
            }
            None => {
                for p in 0..P {
                    g[p] += at(i, p) * ew;
                }
            }
        }
    }
    g
}

/// The prediction-error prefilter L(s) = s/(s + ω) of
/// [`super::gauss_newton::GaussNewton::prefilter`] applied to the rows of `x` (output errors,
/// `width` 1, or S, `width` P; rows in the order w then ẇ, each of the N coordinates
/// x, y, z, φ, θ, ψ) but z's: `lp` holds the low-passed rows, integrated with the
/// estimator's state (d lp/dt = ω (x − lp), into `dlp`), and `out` receives L x = x − lp; z's
/// rows pass as they are (their `dlp` 0), since the hover's static balance θ1·F = θ9 is what
/// z's low frequencies carry.
#[inline]
pub fn high_pass(
    omega: f64,
    width: usize,
    x: &[f64],
    lp: &[f64],
    dlp: &mut [f64],
    out: &mut [f64],
) {
    for r in 0..x.len() / width {
        let span = r * width..(r + 1) * width;
        let (x, lp) = (&x[span.clone()], &lp[span.clone()]);
        let (dlp, out) = (&mut dlp[span.clone()], &mut out[span]);
        if r % N == Z {
            dlp.fill(0.0);
            out.copy_from_slice(x);
            continue;
        }
        for j in 0..width {
            let hp = x[j] - lp[j];
            dlp[j] = omega * hp;
            out[j] = hp;
        }
    }
}

/// The weighted sensitivity columns M = [S_wᵀ/σ_q, S_ẇᵀ/σ_q̇] (9×C: C = 12 with q̇
/// measured, 6 without) whose h·MMᵀ is the information of one step.
pub fn columns<const C: usize>(s: &[f64], wt: &Weights) -> nalgebra::SMatrix<f64, P, C> {
    let mut mm = nalgebra::SMatrix::<f64, P, C>::zeros();
    for i in 0..C {
        let w = if i < N {
            wt.q[i]
        } else {
            wt.qd.map_or(0.0, |qd| qd[i - N])
        };
        for p in 0..P {
            mm[(p, i)] = s[i * P + p] * w;
        }
    }
    mm
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::ResidualGate;

    /// The gate leaves a coordinate explained to within the noise alone, divides the weight²
    /// of one the model misses by 10 σ by r/κ = 100/2 once the window has filled, and gives
    /// it back when the errors return to the noise's level; q and q̇ separately.
    #[test]
    fn the_residual_gate_weighs_a_missed_coordinate_by_its_error_level() {
        let sigma = ([0.5; N], [0.25; N]);
        let base = Weights::new(&sigma, true);
        let gate = ResidualGate {
            ratio: 2.0,
            window: 1.0,
        };
        let mut w = DataWeights::new(base, Some(gate), None);
        let h = 1e-3;
        // Errors of ±1 σ (r → 1 < κ): untouched.
        for k in 0..5000 {
            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
            w.observe(&[0.5 * s; N], &[0.25 * s; N], h, 0.0);
        }
        assert_eq!(w.now, base);
        // z missed by 10 σ and ẋ by 10 σ for 20 windows: weights ÷ √50, the rest untouched.
        for _ in 0..20_000 {
            let mut e = [0.5; N];
            e[2] = 5.0;
            let mut ed = [0.25; N];
            ed[0] = 2.5;
            w.observe(&e, &ed, h, 0.0);
        }
        let want = 1.0 / 50f64.sqrt();
        assert!(
            (w.now.q[2] / base.q[2] - want).abs() < 1e-6,
            "{}",
            w.now.q[2]
        );
        assert!((w.now.qd.unwrap()[0] / base.qd.unwrap()[0] - want).abs() < 1e-6);
        for i in [0, 1, 3, 4, 5] {
            assert_eq!(w.now.q[i], base.q[i]);
        }
        // Back to the noise: the weight returns.
        for _ in 0..20_000 {
            w.observe(&[0.5; N], &[0.25; N], h, 0.0);
        }
        assert_eq!(w.now, base);
        // Without a gate, `observe` changes nothing.
        let mut off = DataWeights::new(base, None, None);
        assert!(!off.observe(&[100.0; N], &[100.0; N], h, 0.0));
        assert_eq!(off.now, base);
        assert!(!off.gated());
    }

    /// The prefilter is s/(s + ω) on every row but z's: a unit step on a row passes as e^{−ωt}
    /// (the low-pass integrated here by explicit Euler at ω·h = 10⁻⁴, so to 10⁻⁴), a sinusoid
    /// far above ω passes with gain ≈ 1, z's rows pass unchanged; rows are `width` wide.
    #[test]
    fn the_prefilter_is_a_first_order_high_pass_on_every_row_but_z() {
        let (omega, h, width) = (2.0, 5e-5, 3);
        let rows = 2 * N;
        let mut lp = vec![0.0; rows * width];
        let (mut dlp, mut out) = (lp.clone(), lp.clone());
        let x = vec![1.0; rows * width];
        let steps = 10_000; // t = 0.5 s
        for _ in 0..steps {
            high_pass(omega, width, &x, &lp, &mut dlp, &mut out);
            for j in 0..lp.len() {
                lp[j] += h * dlp[j];
            }
        }
        high_pass(omega, width, &x, &lp, &mut dlp, &mut out);
        let want = libm::exp(-omega * h * steps as f64);
        for j in 0..x.len() {
            if (j / width) % N == Z {
                assert_eq!((out[j], dlp[j], lp[j]), (1.0, 0.0, 0.0), "z row, entry {j}");
            } else {
                assert!(
                    (out[j] - want).abs() < 1e-4,
                    "entry {j}: {} vs {want}",
                    out[j]
                );
            }
        }
        // A sinusoid at 100 ω: gain 100/√(100² + 1) after the transient.
        let (mut lp, mut peak) = (0.0f64, 0.0f64);
        let f = 100.0 * omega;
        for k in 0..200_000 {
            let t = k as f64 * h;
            let (mut d, mut o) = ([0.0], [0.0]);
            high_pass(omega, 1, &[libm::sin(f * t)], &[lp], &mut d, &mut o);
            lp += h * d[0];
            if t > 8.0 {
                peak = peak.max(o[0].abs());
            }
        }
        let gain = 100.0 / (100.0f64 * 100.0 + 1.0).sqrt();
        assert!((peak - gain).abs() < 2e-3, "{peak} vs {gain}");
    }

    /// The covariance reset's watch: errors at the noise's level never fire it; a coordinate
    /// missed by 6 σ (r → 36 > κ = 25) fires it once its window has filled past the hold, and
    /// while the error persists again each hold, never within one; before the first hold
    /// nothing fires.
    #[test]
    fn the_covariance_reset_fires_on_a_persistent_error_past_its_hold() {
        use crate::estimator::CovarianceReset;
        let base = Weights::new(&([0.5; N], [0.25; N]), false);
        let reset = CovarianceReset {
            ratio: 25.0,
            window: 0.5,
            hold: 2.0,
        };
        let mut w = DataWeights::new(base, None, Some(reset));
        assert!(w.gated());
        let h = 1e-3;
        let mut fired = Vec::new();
        let mut t = 0.0;
        let mut run = |w: &mut DataWeights, err: f64, secs: f64| {
            for _ in 0..(secs / h) as usize {
                let mut e = [0.5; N];
                e[2] = 0.5 * err;
                if w.observe(&e, &[0.0; N], h, t) {
                    fired.push(t);
                }
                t += h;
            }
        };
        // 6 σ from the start: not before the hold (2 s), then at once.
        run(&mut w, 6.0, 2.5);
        // The noise's level: nothing.
        run(&mut w, 1.0, 5.0);
        // 6 σ again at 7.5 s: fires when the window has filled (about 0.5 s·ln((36 − 1)/11)).
        run(&mut w, 6.0, 3.0);
        assert_eq!(fired.len(), 3, "{fired:?}");
        assert!((fired[0] - 2.0).abs() < 2e-3, "{fired:?}");
        assert!(fired[1] > 7.5 && fired[1] < 8.2, "{fired:?}");
        assert!((fired[2] - fired[1] - 2.0).abs() < 2e-3, "{fired:?}");
        // Without a gate the weights are the sensors'.
        assert_eq!(w.now, base);
    }
}
