//! A constant horizontal disturbance d = [d_x, d_y] (m/s²) estimated beside Θ̂ by Case 1's
//! Gauss–Newton law ([`super::gauss_newton::GaussNewton::disturbance`]): the model becomes
//! ẅ = Φ_wᵀ Θ̂ + [d̂_x, d̂_y, 0, 0, 0, 0], what a mean wind does to a drone with linear drag
//! (θ2·w on x and y). Its controller does not see d̂, as the drone's does not see the wind.
//!
//! Its sensitivity S_d = ∂[w, ẇ]/∂d̂ (12×2) obeys the variational equation of
//! [`super::sensitivity`] with ∂ẅ/∂d̂ = [I₂; 0] in place of ∂ẅ/∂Θ̂, and is carried by the
//! same dual-number pass as S (two more directions, [`derivative_along`]). d̂ is fitted by a
//! Gauss–Newton law of its own on the same data and weights: information
//! R_d(0) = I/σ_d², R_d growing by h·c²·Σ_i S_d,iᵀ S_d,i/σ_i² per step (decaying toward R_d(0)
//! under stabilized forgetting, with the prior's pull toward d = 0), ḋ̂ = R_d⁻¹ (c² Σ_i S_d,iᵀ
//! e_i/σ_i² − λ R_d(0) d̂). The two laws are coupled through the model, not through a joint
//! covariance: each steps as if the other's estimate were exact (block Gauss–Newton).
//! d̂ fits the raw output errors, never the prefiltered ones: a constant force lives at the
//! low frequencies a prefilter removes.

use super::sensitivity::Weights;
use crate::model::ad::closed_loop_with_tangents;
use crate::model::controller::{ClosedLoop, Exogenous, Gains};
use crate::model::quadcopter::{N, P, Theta};

/// Number of disturbance components (x, y).
pub const DIST: usize = 2;
/// Number of state components of S_d (12×2).
pub const SENS_DIM: usize = 2 * N * DIST;
/// State components the disturbance adds to Case 1's: d̂, then S_d (row-major, rows w then ẇ).
pub const STATE_DIM: usize = DIST + SENS_DIM;

/// The directions of the dual numbers: S's nine columns, S_d's two, and in WebAssembly a zero
/// twelfth so that every operation works on whole f64x2 pairs (see the sensitivity's lanes).
const LANES: usize = if cfg!(target_arch = "wasm32") {
    P + DIST + 1
} else {
    P + DIST
};

/// The tangents of Θ̂ with respect to itself along the [`LANES`] directions: the identity on
/// the first nine, zero on the disturbance's (Θ̂ does not depend on d̂).
const THETA_TANGENTS: [[f64; LANES]; P] = {
    let mut m = [[0.0; LANES]; P];
    let mut k = 0;
    while k < P {
        m[k][k] = 1.0;
        k += 1;
    }
    m
};

/// [`crate::estimator::sensitivity::derivative_along`] with the disturbance: Ṡ into `ds` and Ṡ_d into `dsd`
/// from one dual-number pass at the model's (w, ẇ, Θ̂); returns the closed loop (without d̂,
/// which the caller adds to ẅ). S's lanes are computed by the same operations as without the
/// disturbance, so Ṡ is the same bit for bit.
#[inline]
pub fn derivative_along(
    gains: &Gains,
    theta: &Theta,
    (w, wd): (&[f64; N], &[f64; N]),
    exo: &Exogenous,
    (s, sd): (&[f64], &[f64]),
    (ds, dsd): (&mut [f64], &mut [f64]),
) -> ClosedLoop {
    let row = |i: usize| -> [f64; LANES] {
        let mut r = [0.0; LANES];
        r[..P].copy_from_slice(&s[i * P..(i + 1) * P]);
        r[P..P + DIST].copy_from_slice(&sd[i * DIST..(i + 1) * DIST]);
        r
    };
    let dq: [[f64; LANES]; N] = core::array::from_fn(row);
    let dqd: [[f64; LANES]; N] = core::array::from_fn(|i| row(N + i));
    let (cl, dacc) =
        closed_loop_with_tangents(gains, (theta, &THETA_TANGENTS), (w, &dq), (wd, &dqd), exo);
    ds[..N * P].copy_from_slice(&s[N * P..2 * N * P]);
    dsd[..N * DIST].copy_from_slice(&sd[N * DIST..SENS_DIM]);
    for i in 0..N {
        ds[(N + i) * P..(N + i + 1) * P].copy_from_slice(&dacc[i][..P]);
        for k in 0..DIST {
            let direct = if i == k { 1.0 } else { 0.0 };
            dsd[(N + i) * DIST + k] = dacc[i][P + k] + direct;
        }
    }
    cl
}

/// The law of d̂: its information R_d and prior information R_d(0) = I/σ_d².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceLaw {
    r: [[f64; DIST]; DIST],
    r0: f64,
    /// R_d⁻¹ after the current step's information.
    p: [[f64; DIST]; DIST],
    /// Stabilized forgetting λ (1/s; 0: none).
    lambda: f64,
}

impl DisturbanceLaw {
    /// The prior d = 0 with σ `sd` (m/s², > 0) on each component; stabilized forgetting
    /// `lambda` (1/s, ≥ 0) as Θ̂'s law.
    pub fn new(sd: f64, lambda: f64) -> Self {
        let r0 = 1.0 / (sd * sd);
        Self {
            r: [[r0, 0.0], [0.0, r0]],
            r0,
            p: [[1.0 / r0, 0.0], [0.0, 1.0 / r0]],
            lambda,
        }
    }

    /// The step's information from S_d at its start (`sd`), weighted by `wt` and the data
    /// weight `c2`, over a step of `h` s; then R_d⁻¹. q̇'s rows count when `wt` measures q̇.
    pub fn accumulate(&mut self, sd: &[f64], wt: &Weights, c2: f64, h: f64) {
        let mut add = [[0.0; DIST]; DIST];
        for i in 0..2 * N {
            let w = if i < N {
                wt.q[i]
            } else {
                wt.qd.map_or(0.0, |qd| qd[i - N])
            };
            let row = &sd[i * DIST..(i + 1) * DIST];
            for a in 0..DIST {
                for b in 0..DIST {
                    add[a][b] += row[a] * row[b] * w * w;
                }
            }
        }
        for a in 0..DIST {
            for b in 0..DIST {
                let prior = if a == b { self.r0 } else { 0.0 };
                self.r[a][b] += h * (c2 * add[a][b] - self.lambda * (self.r[a][b] - prior));
            }
        }
        let det = self.r[0][0] * self.r[1][1] - self.r[0][1] * self.r[1][0];
        if det.is_finite() && det > 0.0 {
            self.p = [
                [self.r[1][1] / det, -self.r[0][1] / det],
                [-self.r[1][0] / det, self.r[0][0] / det],
            ];
        }
    }

    /// ḋ̂ for the errors `e` = q − w and `ed` = q̇ − ẇ (used if `wt` measures q̇), S_d `sd`,
    /// the data weight `c2` and the estimate `d`.
    pub fn rate(
        &self,
        (e, ed): (&[f64; N], &[f64; N]),
        sd: &[f64],
        wt: &Weights,
        c2: f64,
        d: &[f64],
    ) -> [f64; DIST] {
        let mut g = [0.0; DIST];
        for i in 0..N {
            let ew = e[i] * wt.q[i] * wt.q[i];
            let edw = wt.qd.map_or(0.0, |qd| ed[i] * qd[i] * qd[i]);
            for k in 0..DIST {
                g[k] += sd[i * DIST + k] * ew + sd[(N + i) * DIST + k] * edw;
            }
        }
        let g: [f64; DIST] = core::array::from_fn(|k| c2 * g[k] - self.lambda * self.r0 * d[k]);
        core::array::from_fn(|a| self.p[a][0] * g[0] + self.p[a][1] * g[1])
    }

    /// The σ of d̂ the law states: √diag R_d⁻¹ (m/s²).
    pub fn sd(&self) -> [f64; DIST] {
        core::array::from_fn(|k| self.p[k][k].sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::sensitivity;
    use crate::model::controller::closed_loop;
    use crate::scenario::Scenario;
    use crate::sim::drone::exogenous;

    /// The extra lanes leave S's derivative bit for bit as without them, and S_d's derivative
    /// is the central difference of the closed loop's ẅ + d along d (a direction of S_d's
    /// seeded as a unit step of d̂ on the state's tangent-free start: Ṡ_d,ẇ = [I₂; 0]).
    #[test]
    fn the_disturbance_lanes_leave_s_as_it_is_and_give_the_unit_force() {
        let s = Scenario::paper();
        let theta = s.theta_true();
        let exo = exogenous(&s, 3.7);
        let gains = s.controller.clone();
        let w = [0.3, -0.2, 1.1, 0.05, -0.04, 0.2];
        let wd = [0.5, 0.1, -0.3, 0.02, 0.01, -0.05];
        let sv: Vec<f64> = (0..sensitivity::DIM)
            .map(|j| 0.01 * ((j * 7 % 13) as f64 - 6.0))
            .collect();
        let mut ds0 = vec![0.0; sensitivity::DIM];
        let cl0 = sensitivity::derivative_along(&gains, &theta, (&w, &wd), &exo, &sv, &mut ds0);
        let sd = vec![0.0; SENS_DIM];
        let (mut ds, mut dsd) = (vec![0.0; sensitivity::DIM], vec![0.0; SENS_DIM]);
        let cl = derivative_along(
            &gains,
            &theta,
            (&w, &wd),
            &exo,
            (&sv, &sd),
            (&mut ds, &mut dsd),
        );
        assert_eq!(ds, ds0);
        assert_eq!(cl.accel, cl0.accel);
        assert_eq!(cl.accel, closed_loop(&gains, &theta, &w, &wd, &exo).accel);
        // S_d = 0: Ṡ_d,w = 0 and Ṡ_d,ẇ = ∂ẅ/∂d̂ = [I₂; 0].
        for i in 0..N {
            for k in 0..DIST {
                assert_eq!(dsd[i * DIST + k], 0.0);
                assert_eq!(dsd[(N + i) * DIST + k], if i == k { 1.0 } else { 0.0 });
            }
        }
        // With S_d ≠ 0 its ẇ rows are the closed loop's Jacobian times S_d plus [I₂; 0]:
        // central differences of ẅ along the tangent.
        let sd: Vec<f64> = (0..SENS_DIM)
            .map(|j| 0.02 * ((j * 5 % 11) as f64 - 5.0))
            .collect();
        derivative_along(
            &gains,
            &theta,
            (&w, &wd),
            &exo,
            (&sv, &sd),
            (&mut ds, &mut dsd),
        );
        for k in 0..DIST {
            let eps = 1e-6;
            let at = |sign: f64| {
                let wp: [f64; N] = core::array::from_fn(|i| w[i] + sign * eps * sd[i * DIST + k]);
                let wdp: [f64; N] =
                    core::array::from_fn(|i| wd[i] + sign * eps * sd[(N + i) * DIST + k]);
                closed_loop(&gains, &theta, &wp, &wdp, &exo).accel
            };
            let (a, b) = (at(1.0), at(-1.0));
            for i in 0..N {
                let fd = (a[i] - b[i]) / (2.0 * eps) + if i == k { 1.0 } else { 0.0 };
                let got = dsd[(N + i) * DIST + k];
                assert!(
                    (got - fd).abs() <= 1e-6 * fd.abs().max(1.0),
                    "row {i}, d{k}: {got} vs {fd}"
                );
            }
        }
    }

    /// R_d starts at I/σ², gains the weighted S_dᵀS_d, and d̂̇ is R_d⁻¹ times the gradient: a
    /// constant error on x with S_d's x row = 1 pulls d̂_x alone.
    #[test]
    fn the_law_of_d_is_the_gauss_newton_step_of_its_information() {
        let mut law = DisturbanceLaw::new(2.0, 0.0);
        assert_eq!(law.sd(), [2.0, 2.0]);
        let wt = Weights::new(&([0.5; N], [0.25; N]), false);
        let mut sd = vec![0.0; SENS_DIM];
        sd[0] = 1.0; // ∂w_x/∂d_x
        law.accumulate(&sd, &wt, 1.0, 0.1);
        // R_d,xx = 1/4 + 0.1·1·(1/0.5)² = 0.65; R_d,yy = 1/4.
        assert!((law.sd()[0] - (1.0f64 / 0.65).sqrt()).abs() < 1e-12);
        assert!((law.sd()[1] - 2.0).abs() < 1e-12);
        let mut e = [0.0; N];
        e[0] = 0.3;
        let rate = law.rate((&e, &[0.0; N]), &sd, &wt, 1.0, &[0.0, 0.0]);
        assert!((rate[0] - 0.3 * 4.0 / 0.65).abs() < 1e-12, "{rate:?}");
        assert_eq!(rate[1], 0.0);
    }
}
