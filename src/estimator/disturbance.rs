//! A constant horizontal disturbance d = [d_x, d_y] (m/s²) estimated beside Θ̂ by Case 1's
//! Gauss–Newton law ([`super::gauss_newton::GaussNewton::disturbance`]): the model becomes
//! ẅ = Φ_wᵀ Θ̂ + [d̂_x, d̂_y, 0, 0, 0, 0], what a mean wind does to a drone with linear drag
//! (θ2·w on x and y). Its controller does not see d̂, as the drone's does not see the wind.
//!
//! Its sensitivity S_d = ∂[w, ẇ]/∂d̂ (12×2) obeys the variational equation of
//! [`super::sensitivity`] with ∂ẅ/∂d̂ = [I₂; 0] in place of ∂ẅ/∂Θ̂, and is carried by the
//! same dual-number pass as S (two more directions, [`derivative_along`]). d̂ is fitted on the
//! same data and weights: its information R_dd (prior R_d(0) = I/σ_d², d = 0) and its
//! cross-information R_θd with Θ̂ grow by h·c²·Σ_i (S_d,iᵀ S_d,i, S_iᵀ S_d,i)/σ_i² per step
//! (decaying under stabilized forgetting, with the prior's pull toward d = 0), and the joint
//! Gauss–Newton step on [Θ, d] is taken by block elimination against Θ̂'s own covariance P
//! ([`DisturbanceLaw::joint_step`]), so that Θ̂'s law is otherwise as it is.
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
const THETA_TANGENTS: [[f64; LANES]; P] = super::sensitivity::theta_tangents();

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

/// The law of d̂ and its coupling to Θ̂'s: the information R_dd (prior R_d(0) = I/σ_d²), the
/// cross-information R_θd with Θ̂, and, from Θ̂'s covariance P after each step's information,
/// K = P R_θd and the inverse of the Schur complement S = R_dd − R_θdᵀ P R_θd — the covariance
/// of d̂ in the joint information of [Θ, d].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceLaw {
    r: [[f64; DIST]; DIST],
    r0: f64,
    cross: [[f64; DIST]; P],
    k: [[f64; DIST]; P],
    s_inv: [[f64; DIST]; DIST],
    /// Stabilized forgetting λ (1/s; 0: none).
    lambda: f64,
}

/// The inverse of a symmetric 2×2 matrix, if positive definite.
fn inverse(m: &[[f64; DIST]; DIST]) -> Option<[[f64; DIST]; DIST]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    (det.is_finite() && det > 0.0 && m[0][0] > 0.0).then(|| {
        [
            [m[1][1] / det, -m[0][1] / det],
            [-m[1][0] / det, m[0][0] / det],
        ]
    })
}

impl DisturbanceLaw {
    /// The prior d = 0 with σ `sd` (m/s², > 0) on each component, uncorrelated with Θ̂;
    /// stabilized forgetting `lambda` (1/s, ≥ 0) as Θ̂'s law.
    pub fn new(sd: f64, lambda: f64) -> Self {
        let r0 = 1.0 / (sd * sd);
        Self {
            r: [[r0, 0.0], [0.0, r0]],
            r0,
            cross: [[0.0; DIST]; P],
            k: [[0.0; DIST]; P],
            s_inv: [[1.0 / r0, 0.0], [0.0, 1.0 / r0]],
            lambda,
        }
    }

    /// A step's information over `h` s: S_d at the step's start (`sd`) weighted by `wt` and
    /// √c2 (`c2` the data weight), against Θ̂'s weighted columns `m` (9×C, √c2 included, as
    /// Θ̂'s law takes them); then K and S⁻¹ from Θ̂'s covariance `p` after the same step
    /// (none: d̂ alone). The cross-information decays with the rest under stabilized
    /// forgetting (its prior is 0).
    pub fn accumulate<const C: usize>(
        &mut self,
        sd: &[f64],
        m: &nalgebra::SMatrix<f64, P, C>,
        (wt, c2): (&Weights, f64),
        h: f64,
        p: Option<&[[f64; P]; P]>,
    ) {
        let c = c2.sqrt();
        let md: [[f64; C]; DIST] = core::array::from_fn(|k| {
            core::array::from_fn(|i| {
                let w = if i < N {
                    wt.q[i]
                } else {
                    wt.qd.map_or(0.0, |qd| qd[i - N])
                };
                sd[i * DIST + k] * w * c
            })
        });
        let dot = |a: &[f64; C], b: &dyn Fn(usize) -> f64| (0..C).map(|i| a[i] * b(i)).sum::<f64>();
        for a in 0..DIST {
            for b in 0..DIST {
                let prior = if a == b { self.r0 } else { 0.0 };
                let add = dot(&md[a], &|i| md[b][i]);
                self.r[a][b] += h * (add - self.lambda * (self.r[a][b] - prior));
            }
            for j in 0..P {
                let add = dot(&md[a], &|i| m[(j, i)]);
                self.cross[j][a] += h * (add - self.lambda * self.cross[j][a]);
            }
        }
        self.k = match p {
            Some(p) => core::array::from_fn(|j| {
                core::array::from_fn(|a| (0..P).map(|l| p[j][l] * self.cross[l][a]).sum())
            }),
            None => [[0.0; DIST]; P],
        };
        let schur: [[f64; DIST]; DIST] = core::array::from_fn(|a| {
            core::array::from_fn(|b| {
                self.r[a][b] - (0..P).map(|j| self.cross[j][a] * self.k[j][b]).sum::<f64>()
            })
        });
        if let Some(inv) = inverse(&schur).or_else(|| inverse(&self.r)) {
            self.s_inv = inv;
        }
    }

    /// d's gradient for the errors `e` = q − w and `ed` = q̇ − ẇ (used if `wt` measures q̇),
    /// S_d `sd`, the data weight `c2` and the estimate `d`: c² Σ_i S_d,iᵀ e_i/σ_i² − λ R_d(0) d̂.
    pub fn gradient(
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
        core::array::from_fn(|k| c2 * g[k] - self.lambda * self.r0 * d[k])
    }

    /// The joint Gauss–Newton step by block elimination, given Θ̂'s gradient `g` (its law's,
    /// prior pull included) and d's `gd`: ḋ̂ = S⁻¹(g_d − Kᵀ g) and the gradient
    /// g − R_θd ḋ̂ that Θ̂'s law turns into Θ̂̇ = P(g − R_θd ḋ̂) — together [Θ̂̇, ḋ̂] = R⁻¹[g, g_d]
    /// with R the joint information.
    pub fn joint_step(&self, g: &Theta, gd: &[f64; DIST]) -> (Theta, [f64; DIST]) {
        let v: [f64; DIST] =
            core::array::from_fn(|a| gd[a] - (0..P).map(|j| self.k[j][a] * g[j]).sum::<f64>());
        let dd: [f64; DIST] =
            core::array::from_fn(|a| self.s_inv[a][0] * v[0] + self.s_inv[a][1] * v[1]);
        let g2 =
            core::array::from_fn(|j| g[j] - self.cross[j][0] * dd[0] - self.cross[j][1] * dd[1]);
        (g2, dd)
    }

    /// On a covariance reset of Θ̂'s law (a drone that changed): the cross-information, built
    /// against the old Θ̂, goes back to its prior 0; d̂'s own information is kept (the wind is
    /// the place's, not the drone's). K and S⁻¹ follow at the next step's information.
    pub fn reset_cross(&mut self) {
        self.cross = [[0.0; DIST]; P];
        self.k = [[0.0; DIST]; P];
        if let Some(inv) = inverse(&self.r) {
            self.s_inv = inv;
        }
    }

    /// The σ of d̂ the law states: √diag S⁻¹ (m/s²), its marginal in the joint information.
    pub fn sd(&self) -> [f64; DIST] {
        core::array::from_fn(|k| self.s_inv[k][k].max(0.0).sqrt())
    }

    /// What d̂'s uncertainty adds to Θ̂'s variances: diag K S⁻¹ Kᵀ (the joint covariance's
    /// Θ block is P + K S⁻¹ Kᵀ).
    pub fn theta_variance_added(&self) -> Theta {
        core::array::from_fn(|j| {
            let k = &self.k[j];
            let t = [
                self.s_inv[0][0] * k[0] + self.s_inv[0][1] * k[1],
                self.s_inv[1][0] * k[0] + self.s_inv[1][1] * k[1],
            ];
            k[0] * t[0] + k[1] * t[1]
        })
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

    /// With no cross-information the joint step is d's own Gauss–Newton step: R_d starts at
    /// I/σ², gains the weighted S_dᵀS_d, and ḋ̂ = R_d⁻¹ g_d.
    #[test]
    fn without_coupling_the_step_is_d_s_own_gauss_newton_step() {
        let mut law = DisturbanceLaw::new(2.0, 0.0);
        assert_eq!(law.sd(), [2.0, 2.0]);
        let wt = Weights::new(&([0.5; N], [0.25; N]), false);
        let mut sd = vec![0.0; SENS_DIM];
        sd[0] = 1.0; // ∂w_x/∂d_x
        let zero = nalgebra::SMatrix::<f64, P, N>::zeros();
        law.accumulate(&sd, &zero, (&wt, 1.0), 0.1, None);
        // R_d,xx = 1/4 + 0.1·1·(1/0.5)² = 0.65; R_d,yy = 1/4.
        assert!((law.sd()[0] - (1.0f64 / 0.65).sqrt()).abs() < 1e-12);
        assert!((law.sd()[1] - 2.0).abs() < 1e-12);
        let mut e = [0.0; N];
        e[0] = 0.3;
        let gd = law.gradient((&e, &[0.0; N]), &sd, &wt, 1.0, &[0.0, 0.0]);
        let (g2, dd) = law.joint_step(&[0.0; P], &gd);
        assert!((dd[0] - 0.3 * 4.0 / 0.65).abs() < 1e-12, "{dd:?}");
        assert_eq!((dd[1], g2), (0.0, [0.0; P]));
    }

    /// Coupled to Θ̂ (its information diagonal here, columns sharing rows with S_d), the step
    /// equals the solve of the joint 11×11 information R [Θ̂̇, ḋ̂] = [g, g_d] (nalgebra's LU
    /// as the reference) and the stated σ are the joint covariance's; after a reset of Θ̂'s
    /// covariance it is d's own again.
    #[test]
    fn the_coupled_step_is_the_joint_solve_until_a_reset() {
        let wt = Weights::new(&([0.5; N], [0.25; N]), false);
        let mut law = DisturbanceLaw::new(1.0, 0.0);
        let rtt: [f64; P] = core::array::from_fn(|j| 2.0 + j as f64);
        let p: [[f64; P]; P] = core::array::from_fn(|j| {
            core::array::from_fn(|l| if j == l { 1.0 / rtt[j] } else { 0.0 })
        });
        let sd: Vec<f64> = (0..SENS_DIM)
            .map(|j| 0.1 * ((j * 3 % 7) as f64 - 3.0))
            .collect();
        let m =
            nalgebra::SMatrix::<f64, P, N>::from_fn(|j, i| 0.05 * ((j + 2 * i) % 5) as f64 - 0.1);
        law.accumulate(&sd, &m, (&wt, 1.0), 1.0, Some(&p));
        // The joint information, assembled as the law did.
        let mut r = nalgebra::SMatrix::<f64, { P + DIST }, { P + DIST }>::zeros();
        for j in 0..P {
            r[(j, j)] = rtt[j];
        }
        for a in 0..DIST {
            for b in 0..DIST {
                r[(P + a, P + b)] = law.r[a][b];
            }
            for j in 0..P {
                r[(j, P + a)] = law.cross[j][a];
                r[(P + a, j)] = law.cross[j][a];
            }
        }
        let g: Theta = core::array::from_fn(|j| 0.3 - 0.07 * j as f64);
        let gd = [0.4, -0.2];
        let (g2, dd) = law.joint_step(&g, &gd);
        let thd: Theta = core::array::from_fn(|j| (0..P).map(|l| p[j][l] * g2[l]).sum());
        let rhs =
            nalgebra::SVector::<f64, { P + DIST }>::from_fn(
                |i, _| if i < P { g[i] } else { gd[i - P] },
            );
        let want = r.lu().solve(&rhs).unwrap();
        for j in 0..P {
            assert!(
                (thd[j] - want[j]).abs() < 1e-12,
                "θ{j}: {} vs {}",
                thd[j],
                want[j]
            );
        }
        for a in 0..DIST {
            assert!((dd[a] - want[P + a]).abs() < 1e-12, "d{a}");
        }
        let cov = r.try_inverse().unwrap();
        for a in 0..DIST {
            assert!((law.sd()[a] - cov[(P + a, P + a)].sqrt()).abs() < 1e-12);
        }
        let added = law.theta_variance_added();
        for j in 0..P {
            assert!((p[j][j] + added[j] - cov[(j, j)]).abs() < 1e-12, "θ{j}");
        }
        // A reset of Θ̂'s covariance drops the coupling: the step is d's own again.
        law.reset_cross();
        let (g2, dd) = law.joint_step(&g, &gd);
        assert_eq!(g2, g);
        let own = inverse(&law.r).unwrap();
        for a in 0..DIST {
            assert!((dd[a] - (own[a][0] * gd[0] + own[a][1] * gd[1])).abs() < 1e-15);
        }
        assert_eq!(law.theta_variance_added(), [0.0; P]);
    }
}
