//! Run-time monitors of the theory's assumptions.
//!
//! **Persistent excitation** (Lemma 1, eq. 4): the Gram matrix S = ∫ M Mᵀ dτ of the regressor
//! M each update law actually uses (Φ_w in (5), A·H in (22), h3 in (28)), accumulated over
//! consecutive windows of `window` seconds (a block-sliding window: the report shows the last
//! complete window). Per window it gives λ_min and λ_max of S, the condition number of the
//! diagonally normalized S (scale-free), and per parameter:
//! - `gain_efolds[k]` = Γ_k·S_kk: how many e-foldings a decoupled gradient law could make on
//!   θ̃_k in one window (for Cases 2/3, where e ≈ A·H·Θ̃, exactly the linearized rate);
//! - `independent[k]` = 1/(S_n⁻¹)_kk ∈ [0, 1], with S_n the normalized S: the fraction of
//!   column k's energy not explained by the other columns (1 − R²), small when two parameters
//!   are nearly collinear (at hover 1/m and g are only seen through g·m);
//! - `excited[k]`: Γ_k·S_kk·independent_k ≥ [`EXCITED_EFOLDS`].
//!
//! **Lyapunov functions**: V of Theorem 1 (eq. 9) for Case 1 and W of Theorem 3 (eq. 23) for
//! Cases 2/3, evaluated against the true Θ and the true, noise-free state.

use crate::model::quadcopter::UpdateRegressor;
use crate::model::quadcopter::{COL, N, NNZ, P, ROW, Theta};
use nalgebra::{SMatrix, SymmetricEigen};
use serde::Serialize;

/// Effective e-foldings per window above which a parameter counts as excited.
pub const EXCITED_EFOLDS: f64 = 1.0;

/// Statistics of one completed window.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExcitationReport {
    /// End of the window (s).
    pub t_end: f64,
    /// Window length (s).
    pub window: f64,
    /// Smallest and largest eigenvalue of S.
    pub lambda_min: f64,
    /// See `lambda_min`.
    pub lambda_max: f64,
    /// λ_max/λ_min of the diagonally normalized S over the parameters with a nonzero
    /// diagonal; `None` if fewer than two have one.
    pub condition: Option<f64>,
    /// S_kk.
    pub diagonal: Theta,
    /// Γ_k·S_kk (with the schedule's Γ at the window's end).
    pub gain_efolds: Theta,
    /// 1/(S_n⁻¹)_kk, 0 for a zero column.
    pub independent: Theta,
    /// Γ_k·S_kk·independent_k ≥ [`EXCITED_EFOLDS`].
    pub excited: [bool; P],
}

/// Pairs (a, b), a ≤ b, of nonzeros of M in the same row: the only products that reach
/// S = Σ M Mᵀ, since M has the sparsity of Φᵀ (21 of them).
const PAIRS: [(usize, usize); 21] = {
    let mut out = [(0, 0); 21];
    let mut n = 0;
    let mut a = 0;
    while a < NNZ {
        let mut b = a;
        while b < NNZ {
            if ROW[a] == ROW[b] {
                out[n] = (a, b);
                n += 1;
            }
            b += 1;
        }
        a += 1;
    }
    assert!(n == 21);
    out
};

/// Block-window accumulator of S for one case.
#[derive(Clone, Debug)]
pub struct ExcitationMonitor {
    window_steps: u64,
    h: f64,
    steps: u64,
    /// Σ m_a m_b over the window for each of [`PAIRS`].
    acc: [f64; PAIRS.len()],
    last: Option<ExcitationReport>,
}

impl ExcitationMonitor {
    /// A monitor with windows of `window` seconds for steps of `h` seconds.
    pub fn new(window: f64, h: f64) -> Self {
        Self {
            window_steps: ((window / h).round() as u64).max(1),
            h,
            steps: 0,
            acc: [0.0; PAIRS.len()],
            last: None,
        }
    }

    /// Adds one step: S += M Mᵀ·h (rectangle rule at the step's start). `gamma` is the
    /// update law's Γ now; `t_end` the time at the end of the step (s).
    #[inline]
    pub fn add(&mut self, m: &UpdateRegressor, gamma: &Theta, t_end: f64) {
        for (acc, &(a, b)) in self.acc.iter_mut().zip(PAIRS.iter()) {
            *acc += m[a] * m[b];
        }
        self.steps += 1;
        if self.steps.is_multiple_of(self.window_steps) {
            let mut s = [[0.0; P]; P];
            for (acc, &(a, b)) in self.acc.iter().zip(PAIRS.iter()) {
                let v = acc * self.h;
                s[COL[a]][COL[b]] += v;
                if a != b {
                    s[COL[b]][COL[a]] += v;
                }
            }
            self.last = Some(analyse(&s, gamma, t_end, self.window_steps as f64 * self.h));
            self.acc = [0.0; PAIRS.len()];
        }
    }

    /// The last completed window, if any.
    pub fn last(&self) -> Option<&ExcitationReport> {
        self.last.as_ref()
    }
}

/// Eigen-analysis of one window's S.
pub fn analyse(s: &[[f64; P]; P], gamma: &Theta, t_end: f64, window: f64) -> ExcitationReport {
    let m = SMatrix::<f64, P, P>::from_fn(|i, j| s[i][j]);
    let eig = SymmetricEigen::new(m).eigenvalues;
    let (lambda_min, lambda_max) = eig
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let diagonal: Theta = core::array::from_fn(|k| s[k][k]);
    let max_diag = diagonal.iter().cloned().fold(0.0, f64::max);
    // Normalize over the columns that carry energy (a zero column is simply unexcited);
    // dead columns become identity rows, a separate block that changes neither the live
    // block's inverse nor its extreme eigenvalues (a unit-diagonal PSD matrix has λ_min ≤ 1
    // ≤ λ_max). Fixed-size: no allocation.
    let live: [bool; P] = core::array::from_fn(|k| diagonal[k] > 1e-14 * max_diag.max(1e-300));
    let n_live = live.iter().filter(|&&l| l).count();
    let mut independent = [0.0; P];
    let mut condition = None;
    if n_live > 0 {
        let sn = SMatrix::<f64, P, P>::from_fn(|i, j| match (live[i], live[j]) {
            (true, true) => s[i][j] / (diagonal[i] * diagonal[j]).sqrt(),
            _ => f64::from(u8::from(i == j)),
        });
        let e = SymmetricEigen::new(sn);
        let lmax = e.eigenvalues.max();
        let floor = lmax * 1e-15;
        let lmin = e.eigenvalues.min().max(0.0);
        if n_live >= 2 {
            condition = Some(if lmin > floor {
                lmax / lmin
            } else {
                f64::INFINITY
            });
        }
        for k in (0..P).filter(|&k| live[k]) {
            // (S_n⁻¹)_kk = Σ_j V_kj² / λ_j (eigenvalues floored: a singular S gives ≈ 0).
            let inv: f64 = (0..P)
                .map(|j| e.eigenvectors[(k, j)].powi(2) / e.eigenvalues[j].max(floor))
                .sum();
            independent[k] = (1.0 / inv).clamp(0.0, 1.0);
        }
    }
    let gain_efolds: Theta = core::array::from_fn(|k| gamma[k] * diagonal[k]);
    ExcitationReport {
        t_end,
        window,
        lambda_min,
        lambda_max,
        condition: condition.filter(|c| c.is_finite()),
        diagonal,
        gain_efolds,
        independent,
        excited: core::array::from_fn(|k| gain_efolds[k] * independent[k] >= EXCITED_EFOLDS),
    }
}

/// V of eq. (9), ½ėᵀė + ½Θ̃ᵀΓ⁻¹Θ̃ + ½eᵀ(K1 + K2)e + eᵀė, with e = q − w against the true,
/// noise-free q, frozen parameters (Γ_k = 0) left out of the Θ̃ term, and `k1`, `k2` the
/// diagonals of K1, K2 from [`closed_loop_gains`] (the paper leaves K1, K2 unknown).
pub fn lyapunov_v(
    e: &[f64; N],
    ed: &[f64; N],
    theta: &Theta,
    theta_hat: &Theta,
    gamma: &Theta,
    k1: &[f64; N],
    k2: &[f64; N],
) -> f64 {
    lyapunov_v_state(e, ed, k1, k2) + lyapunov_w(theta, theta_hat, gamma)
}

/// The error part of V (eq. 9): ½ėᵀė + ½eᵀ(K1 + K2)e + eᵀė.
pub fn lyapunov_v_state(e: &[f64; N], ed: &[f64; N], k1: &[f64; N], k2: &[f64; N]) -> f64 {
    let mut v = 0.0;
    for i in 0..N {
        v += 0.5 * ed[i] * ed[i] + 0.5 * (k1[i] + k2[i]) * e[i] * e[i] + e[i] * ed[i];
    }
    v
}

/// W of eq. (23), ½Θ̃ᵀΓ⁻¹Θ̃ (frozen parameters left out).
pub fn lyapunov_w(theta: &Theta, theta_hat: &Theta, gamma: &Theta) -> f64 {
    (0..P)
        .filter(|&k| gamma[k] > 0.0)
        .map(|k| 0.5 * (theta[k] - theta_hat[k]).powi(2) / gamma[k])
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collinear_columns_are_not_independent() {
        // Columns 0 and 8 proportional (hover: F·b_z and −1 with constant F), column 1 free.
        let mut s = [[0.0; P]; P];
        s[0][0] = 25.0;
        s[8][8] = 1.0;
        s[0][8] = -5.0;
        s[8][0] = -5.0;
        s[1][1] = 2.0;
        let r = analyse(&s, &[1.0; P], 1.0, 1.0);
        assert!(
            r.independent[0] < 1e-6 && r.independent[8] < 1e-6,
            "{:?}",
            r.independent
        );
        assert!((r.independent[1] - 1.0).abs() < 1e-12);
        assert_eq!(r.independent[2], 0.0);
        assert!(r.excited[1] && !r.excited[0] && !r.excited[2]);
        assert!(
            r.condition.is_none(),
            "singular normalized S: {:?}",
            r.condition
        );
        // Slightly decorrelated: finite condition, small independence.
        s[8][8] = 1.01;
        let r = analyse(&s, &[1.0; P], 1.0, 1.0);
        assert!(r.independent[0] > 0.0 && r.independent[0] < 0.02);
        assert!(r.condition.unwrap() > 100.0);
    }
}

/// Theorem 1's practical bound, monitored along a Case 1 run against the truth.
///
/// From (3), ε_w = ë + K1 e + K2 ė + Φ_wᵀ Θ̃ (Θ̃ = Θ̂ − Θ, e = q − w against the true q,
/// K1, K2 from [`closed_loop_gains`]), evaluated at the start of every step. ε̄_w is the largest
/// ‖ε_w‖ of the last completed window, α = min(λ_min(K2 − I), λ_min(K1)), and the bound is
/// μ1 = √2 ε̄_w / α, against which ‖E‖ = ‖(‖e‖, ‖ė‖)‖ is recorded (`None` if K2 − I is not
/// positive definite, where Theorem 1 does not apply).
#[derive(Clone, Debug)]
pub struct PracticalBound {
    alpha: Option<f64>,
    window_steps: u64,
    steps: u64,
    eps_max: f64,
    eps_bar: Option<f64>,
}

impl PracticalBound {
    /// A monitor with `k1`, `k2` the diagonals of K1, K2.
    pub fn new(k1: &[f64; N], k2: &[f64; N], window: f64, h: f64) -> Self {
        let lmin = |v: &[f64; N]| v.iter().cloned().fold(f64::INFINITY, f64::min);
        let k2m1 = lmin(k2) - 1.0;
        Self {
            alpha: (k2m1 > 0.0).then(|| k2m1.min(lmin(k1))),
            window_steps: ((window / h).round() as u64).max(1),
            steps: 0,
            eps_max: 0.0,
            eps_bar: None,
        }
    }

    /// Adds ‖ε_w‖ of one step.
    pub fn add(&mut self, eps_norm: f64) {
        self.eps_max = self.eps_max.max(eps_norm);
        self.steps += 1;
        if self.steps.is_multiple_of(self.window_steps) {
            self.eps_bar = Some(self.eps_max);
            self.eps_max = 0.0;
        }
    }

    /// μ1 of the last completed window (before the first one: of the steps so far).
    pub fn mu1(&self) -> Option<f64> {
        let eps = self.eps_bar.unwrap_or(self.eps_max);
        self.alpha.map(|a| core::f64::consts::SQRT_2 * eps / a)
    }
}

/// The closed-loop PD gains K1 = diag(θ1k_p, θ3…5 k_p), K2 = diag(θ1k_d, θ3…5 k_d) that
/// the error dynamics (3) see, as used by [`lyapunov_v`] and [`PracticalBound`].
pub fn closed_loop_gains(theta: &Theta, kp: &[f64; N], kd: &[f64; N]) -> ([f64; N], [f64; N]) {
    let g = |i: usize| if i < 3 { theta[0] } else { theta[i - 1] };
    (
        core::array::from_fn(|i| g(i) * kp[i]),
        core::array::from_fn(|i| g(i) * kd[i]),
    )
}
