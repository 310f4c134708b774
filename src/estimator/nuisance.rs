//! Nuisance parameters a CLOE case's Gauss–Newton law estimates beside Θ̂, n = [d_x, d_y, τ, δ]: a
//! constant horizontal disturbance d (m/s², [`crate::estimator::gauss_newton::GaussNewton::disturbance`]) — what a mean wind does
//! to a drone with linear drag (θ2·w) —, the time constant τ (s) of a first-order lag of
//! the motors ([`crate::estimator::gauss_newton::GaussNewton::motor_lag`]) and the sensors'
//! latency δ (s, [`crate::estimator::gauss_newton::GaussNewton::latency`]). The model d and τ
//! extend and their sensitivity S_n = ∂[w, ẇ, ū]/∂n are [`super::nuisance_model`]'s; δ delays
//! the model's output ([`super::output_delay`]); this is their law.
//!
//! n̂ is fitted on the same data and weights as Θ̂: its information R_nn (prior R_n(0) =
//! diag 1/σ², mean n̄: d = 0, τ the prior's) and its cross-information R_θn with Θ̂ grow by
//! h·c²·Σ_i (S_n,iᵀ S_n,i, S_iᵀ S_n,i)/σ_i² per step (decaying under stabilized forgetting,
//! with the prior's pull toward n̄), and the joint Gauss–Newton step on [Θ, n] is taken by
//! block elimination against Θ̂'s own covariance P ([`NuisanceLaw::joint_step`]), so that Θ̂'s
//! law is otherwise as it is. A component the law does not estimate has no sensitivity, no
//! gradient and a unit information of its own: it stays at its prior and couples to nothing.
//! n̂ fits the raw output errors, never the prefiltered ones: a constant force lives at the
//! low frequencies a prefilter removes.

use super::sensitivity::Weights;
use crate::model::quadcopter::{N, P, Theta};

/// Number of nuisance components: d_x, d_y, τ, δ.
pub const Q: usize = 4;
/// Those of them the model's dynamics carry (d_x, d_y, τ; δ acts on its output only).
pub const DYN: usize = 3;
/// The index of δ in n.
pub const LATENCY: usize = 3;
/// The disturbance's components (x, y).
pub const DIST: usize = 2;
/// The index of τ in n.
pub const TAU: usize = 2;

/// The prior of the nuisance parameters a law estimates: σ_d (m/s², each of x and y, mean 0)
/// of the disturbance, the motor lag's mean and σ (s), the latency's mean and σ (s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NuisancePrior {
    /// σ_d, if the law estimates a disturbance.
    pub disturbance_sd: Option<f64>,
    /// (τ̄, σ_τ), if the law estimates a motor lag.
    pub motor_lag: Option<(f64, f64)>,
    /// (δ̄, σ_δ), if the law estimates a latency.
    pub latency: Option<(f64, f64)>,
}

impl NuisancePrior {
    /// Which components the law estimates.
    pub fn active(&self) -> [bool; Q] {
        let d = self.disturbance_sd.is_some();
        [d, d, self.motor_lag.is_some(), self.latency.is_some()]
    }

    /// The prior's mean n̄.
    pub fn mean(&self) -> [f64; Q] {
        [
            0.0,
            0.0,
            self.motor_lag.map_or(0.0, |(tau, _)| tau),
            self.latency.map_or(0.0, |(delta, _)| delta),
        ]
    }

    /// The prior's information per component, 1/σ² (1 for one the law does not estimate).
    fn information(&self) -> [f64; Q] {
        let inv = |sd: Option<f64>| sd.map_or(1.0, |s| 1.0 / (s * s));
        let d = inv(self.disturbance_sd);
        let lag = inv(self.motor_lag.map(|(_, sd)| sd));
        [d, d, lag, inv(self.latency.map(|(_, sd)| sd))]
    }
}

/// The law of n̂ and its coupling to Θ̂'s: the information R_nn, the cross-information R_θn
/// with Θ̂, and, from Θ̂'s covariance P after each step's information, K = P R_θn and the
/// inverse of the Schur complement S = R_nn − R_θnᵀ P R_θn — the covariance of n̂ in the joint
/// information of [Θ, n].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NuisanceLaw {
    r: [[f64; Q]; Q],
    r0: [f64; Q],
    mean: [f64; Q],
    active: [bool; Q],
    cross: [[f64; Q]; P],
    k: [[f64; Q]; P],
    s_inv: [[f64; Q]; Q],
    /// Stabilized forgetting λ (1/s; 0: none).
    lambda: f64,
}

/// The inverse of a symmetric positive definite Q×Q matrix by its Cholesky factor L
/// (m = L Lᵀ, m⁻¹ = L⁻ᵀ L⁻¹), or `None` if it is not positive definite.
fn inverse(m: &[[f64; Q]; Q]) -> Option<[[f64; Q]; Q]> {
    let mut l = [[0.0; Q]; Q];
    for i in 0..Q {
        for j in 0..=i {
            let s = m[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    // L⁻¹, lower triangular, by forward substitution.
    let mut li = [[0.0; Q]; Q];
    for j in 0..Q {
        li[j][j] = 1.0 / l[j][j];
        for i in j + 1..Q {
            li[i][j] = -(j..i).map(|k| l[i][k] * li[k][j]).sum::<f64>() / l[i][i];
        }
    }
    Some(core::array::from_fn(|a| {
        core::array::from_fn(|b| (a.max(b)..Q).map(|k| li[k][a] * li[k][b]).sum())
    }))
}

/// The law's rows of w and ẇ (12×Q, row-major) from the model's S_n (`sn`, 12×[`DYN`]) and
/// the latency's column ∂ŷ/∂δ (`latency`, 12; zeros without one).
pub fn law_rows(sn: &[f64], latency: &[f64; 2 * N]) -> [f64; 2 * N * Q] {
    let mut r = [0.0; 2 * N * Q];
    for i in 0..2 * N {
        r[i * Q..i * Q + DYN].copy_from_slice(&sn[i * DYN..(i + 1) * DYN]);
        r[i * Q + LATENCY] = latency[i];
    }
    r
}

impl NuisanceLaw {
    /// The law of `prior`, uncorrelated with Θ̂ at the start; stabilized forgetting `lambda`
    /// (1/s, ≥ 0) as Θ̂'s law.
    pub fn new(prior: &NuisancePrior, lambda: f64) -> Self {
        let r0 = prior.information();
        let diag = |v: [f64; Q]| -> [[f64; Q]; Q] {
            core::array::from_fn(|a| core::array::from_fn(|b| if a == b { v[a] } else { 0.0 }))
        };
        Self {
            r: diag(r0),
            r0,
            mean: prior.mean(),
            active: prior.active(),
            cross: [[0.0; Q]; P],
            k: [[0.0; Q]; P],
            s_inv: diag(r0.map(|r| 1.0 / r)),
            lambda,
        }
    }

    /// Whether the law estimates component `a` of n.
    pub fn is_active(&self, a: usize) -> bool {
        self.active[a]
    }

    /// A step's information over `h` s: S_n's rows of w and ẇ at the step's start (`sn`, 12×Q
    /// row-major) weighted by `wt` and √c2 (`c2` the data weight), against Θ̂'s weighted
    /// columns `m` (9×C, √c2 included, as Θ̂'s law takes them); then K and S⁻¹ from Θ̂'s
    /// covariance `p` after the same step (none: n̂ alone). The cross-information decays with
    /// the rest under stabilized forgetting (its prior is 0).
    pub fn accumulate<const C: usize>(
        &mut self,
        sn: &[f64],
        m: &nalgebra::SMatrix<f64, P, C>,
        (wt, c2): (&Weights, f64),
        h: f64,
        p: Option<&[[f64; P]; P]>,
    ) {
        let c = c2.sqrt();
        let mn: [[f64; C]; Q] = core::array::from_fn(|k| {
            core::array::from_fn(|i| {
                let w = if i < N {
                    wt.q[i]
                } else {
                    wt.qd.map_or(0.0, |qd| qd[i - N])
                };
                sn[i * Q + k] * w * c
            })
        });
        let dot = |a: &[f64; C], b: &dyn Fn(usize) -> f64| (0..C).map(|i| a[i] * b(i)).sum::<f64>();
        for a in (0..Q).filter(|&a| self.active[a]) {
            for b in (0..Q).filter(|&b| self.active[b]) {
                let prior = if a == b { self.r0[a] } else { 0.0 };
                let add = dot(&mn[a], &|i| mn[b][i]);
                self.r[a][b] += h * (add - self.lambda * (self.r[a][b] - prior));
            }
            for j in 0..P {
                let add = dot(&mn[a], &|i| m[(j, i)]);
                self.cross[j][a] += h * (add - self.lambda * self.cross[j][a]);
            }
        }
        self.k = match p {
            Some(p) => core::array::from_fn(|j| {
                core::array::from_fn(|a| (0..P).map(|l| p[j][l] * self.cross[l][a]).sum())
            }),
            None => [[0.0; Q]; P],
        };
        let schur: [[f64; Q]; Q] = core::array::from_fn(|a| {
            core::array::from_fn(|b| {
                self.r[a][b] - (0..P).map(|j| self.cross[j][a] * self.k[j][b]).sum::<f64>()
            })
        });
        if let Some(inv) = inverse(&schur).or_else(|| inverse(&self.r)) {
            self.s_inv = inv;
        }
    }

    /// n's gradient for the errors `e` = q − w and `ed` = q̇ − ẇ (used if `wt` measures q̇),
    /// S_n's rows of w and ẇ `sn`, the data weight `c2` and the estimate `n`:
    /// c² Σ_i S_n,iᵀ e_i/σ_i² − λ R_n(0) (n̂ − n̄), 0 on a component the law does not estimate.
    pub fn gradient(
        &self,
        (e, ed): (&[f64; N], &[f64; N]),
        sn: &[f64],
        wt: &Weights,
        c2: f64,
        n: &[f64],
    ) -> [f64; Q] {
        let mut g = [0.0; Q];
        for i in 0..N {
            let ew = e[i] * wt.q[i] * wt.q[i];
            let edw = wt.qd.map_or(0.0, |qd| ed[i] * qd[i] * qd[i]);
            for k in 0..Q {
                g[k] += sn[i * Q + k] * ew + sn[(N + i) * Q + k] * edw;
            }
        }
        core::array::from_fn(|k| match self.active[k] {
            true => c2 * g[k] - self.lambda * self.r0[k] * (n[k] - self.mean[k]),
            false => 0.0,
        })
    }

    /// The joint Gauss–Newton step by block elimination, given Θ̂'s gradient `g` (its law's,
    /// prior pull included) and n's `gn`: ṅ̂ = S⁻¹(g_n − Kᵀ g) and the gradient g − R_θn ṅ̂
    /// that Θ̂'s law turns into Θ̂̇ = P(g − R_θn ṅ̂) — together [Θ̂̇, ṅ̂] = R⁻¹[g, g_n] with R
    /// the joint information.
    pub fn joint_step(&self, g: &Theta, gn: &[f64; Q]) -> (Theta, [f64; Q]) {
        let v: [f64; Q] =
            core::array::from_fn(|a| gn[a] - (0..P).map(|j| self.k[j][a] * g[j]).sum::<f64>());
        let dn: [f64; Q] = core::array::from_fn(|a| (0..Q).map(|b| self.s_inv[a][b] * v[b]).sum());
        let g2 = core::array::from_fn(|j| (0..Q).fold(g[j], |x, a| x - self.cross[j][a] * dn[a]));
        (g2, dn)
    }

    /// On a covariance reset of Θ̂'s law (a drone that changed): the cross-information, built
    /// against the old Θ̂, goes back to its prior 0; n̂'s own information is kept. K and S⁻¹
    /// follow at the next step's information.
    pub fn reset_cross(&mut self) {
        self.cross = [[0.0; Q]; P];
        self.k = [[0.0; Q]; P];
        if let Some(inv) = inverse(&self.r) {
            self.s_inv = inv;
        }
    }

    /// The σ of n̂ the law states: √diag S⁻¹ (m/s², m/s², s, s), its marginal in the joint
    /// information.
    pub fn sd(&self) -> [f64; Q] {
        core::array::from_fn(|k| self.s_inv[k][k].max(0.0).sqrt())
    }

    /// What n̂'s uncertainty adds to Θ̂'s variances: diag K S⁻¹ Kᵀ (the joint covariance's
    /// Θ block is P + K S⁻¹ Kᵀ).
    pub fn theta_variance_added(&self) -> Theta {
        core::array::from_fn(|j| {
            let k = &self.k[j];
            (0..Q)
                .map(|a| k[a] * (0..Q).map(|b| self.s_inv[a][b] * k[b]).sum::<f64>())
                .sum()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(sd_d: f64, tau: f64, sd_tau: f64) -> NuisancePrior {
        NuisancePrior {
            disturbance_sd: Some(sd_d),
            motor_lag: Some((tau, sd_tau)),
            latency: Some((0.002, 0.003)),
        }
    }

    /// With no cross-information the joint step is n's own Gauss–Newton step: R_n starts at
    /// diag 1/σ², gains the weighted S_nᵀS_n, and ṅ̂ = R_n⁻¹ g_n; a component the law does not
    /// estimate does not move.
    #[test]
    fn without_coupling_the_step_is_n_s_own_gauss_newton_step() {
        let only_d = NuisancePrior {
            disturbance_sd: Some(2.0),
            ..NuisancePrior::default()
        };
        let mut law = NuisanceLaw::new(&only_d, 0.0);
        assert_eq!(law.sd(), [2.0, 2.0, 1.0, 1.0]);
        let wt = Weights::new(&([0.5; N], [0.25; N]), false);
        let mut sn = vec![0.0; 2 * N * Q];
        sn[0] = 1.0; // ∂w_x/∂d_x
        sn[Q + TAU] = 0.7; // a τ column the law must ignore
        let zero = nalgebra::SMatrix::<f64, P, N>::zeros();
        law.accumulate(&sn, &zero, (&wt, 1.0), 0.1, None);
        // R_d,xx = 1/4 + 0.1·1·(1/0.5)² = 0.65; R_d,yy = 1/4.
        assert!((law.sd()[0] - (1.0f64 / 0.65).sqrt()).abs() < 1e-12);
        assert!((law.sd()[1] - 2.0).abs() < 1e-12);
        let mut e = [0.0; N];
        e[0] = 0.3;
        e[1] = -0.1;
        let gn = law.gradient((&e, &[0.0; N]), &sn, &wt, 1.0, &[0.0; Q]);
        assert_eq!(gn[TAU], 0.0);
        let (g2, dn) = law.joint_step(&[0.0; P], &gn);
        assert!((dn[0] - 0.3 * 4.0 / 0.65).abs() < 1e-12, "{dn:?}");
        assert_eq!((dn[1], dn[TAU], g2), (0.0, 0.0, [0.0; P]));
        // τ alone: its prior's mean and σ, its own information.
        let only_lag = NuisancePrior {
            motor_lag: Some((0.015, 0.01)),
            ..NuisancePrior::default()
        };
        let mut law = NuisanceLaw::new(&only_lag, 0.5);
        assert!((law.sd()[TAU] - 0.01).abs() < 1e-15);
        let mut sn = vec![0.0; 2 * N * Q];
        sn[3 * Q + TAU] = 2.0; // ∂φ/∂τ
        law.accumulate(&sn, &zero, (&wt, 1.0), 0.1, None);
        let r: f64 = 1e4 + 0.1 * 4.0 * 4.0;
        assert!((law.sd()[TAU] - (1.0 / r).sqrt()).abs() < 1e-15);
        e[3] = 0.01;
        // The prior's pull under stabilized forgetting, toward τ̄ = 0.015.
        let gn = law.gradient((&e, &[0.0; N]), &sn, &wt, 1.0, &[0.0, 0.0, 0.02, 0.0]);
        let want = 2.0 * 0.01 * 4.0 - 0.5 * 1e4 * 0.005;
        assert!((gn[TAU] - want).abs() < 1e-12, "{gn:?}");
        assert_eq!((gn[0], gn[1], gn[LATENCY]), (0.0, 0.0, 0.0));
    }

    /// Coupled to Θ̂ (its information diagonal here, columns sharing rows with S_n), the step
    /// equals the solve of the joint 12×12 information R [Θ̂̇, ṅ̂] = [g, g_n] (nalgebra's LU
    /// as the reference) and the stated σ are the joint covariance's; after a reset of Θ̂'s
    /// covariance it is n's own again.
    #[test]
    fn the_coupled_step_is_the_joint_solve_until_a_reset() {
        let wt = Weights::new(&([0.5; N], [0.25; N]), false);
        let mut law = NuisanceLaw::new(&all(1.0, 0.02, 0.05), 0.0);
        let rtt: [f64; P] = core::array::from_fn(|j| 2.0 + j as f64);
        let p: [[f64; P]; P] = core::array::from_fn(|j| {
            core::array::from_fn(|l| if j == l { 1.0 / rtt[j] } else { 0.0 })
        });
        let sn: Vec<f64> = (0..2 * N * Q)
            .map(|j| 0.1 * ((j * 3 % 7) as f64 - 3.0))
            .collect();
        let m =
            nalgebra::SMatrix::<f64, P, N>::from_fn(|j, i| 0.05 * ((j + 2 * i) % 5) as f64 - 0.1);
        law.accumulate(&sn, &m, (&wt, 1.0), 1.0, Some(&p));
        // The joint information, assembled as the law did.
        let mut r = nalgebra::SMatrix::<f64, { P + Q }, { P + Q }>::zeros();
        for j in 0..P {
            r[(j, j)] = rtt[j];
        }
        for a in 0..Q {
            for b in 0..Q {
                r[(P + a, P + b)] = law.r[a][b];
            }
            for j in 0..P {
                r[(j, P + a)] = law.cross[j][a];
                r[(P + a, j)] = law.cross[j][a];
            }
        }
        let g: Theta = core::array::from_fn(|j| 0.3 - 0.07 * j as f64);
        let gn = [0.4, -0.2, 0.1, 0.05];
        let (g2, dn) = law.joint_step(&g, &gn);
        let thd: Theta = core::array::from_fn(|j| (0..P).map(|l| p[j][l] * g2[l]).sum());
        let rhs =
            nalgebra::SVector::<f64, { P + Q }>::from_fn(
                |i, _| if i < P { g[i] } else { gn[i - P] },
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
        for a in 0..Q {
            assert!((dn[a] - want[P + a]).abs() < 1e-12, "n{a}");
        }
        let cov = r.try_inverse().unwrap();
        for a in 0..Q {
            assert!((law.sd()[a] - cov[(P + a, P + a)].sqrt()).abs() < 1e-12);
        }
        let added = law.theta_variance_added();
        for j in 0..P {
            assert!((p[j][j] + added[j] - cov[(j, j)]).abs() < 1e-12, "θ{j}");
        }
        // A reset of Θ̂'s covariance drops the coupling: the step is n's own again.
        law.reset_cross();
        let (g2, dn) = law.joint_step(&g, &gn);
        assert_eq!(g2, g);
        let own = inverse(&law.r).unwrap();
        for a in 0..Q {
            let want: f64 = (0..Q).map(|b| own[a][b] * gn[b]).sum();
            assert!((dn[a] - want).abs() < 1e-15);
        }
        assert_eq!(law.theta_variance_added(), [0.0; P]);
    }

    /// The Cholesky inverse against nalgebra's, and its refusal of an indefinite matrix.
    #[test]
    fn the_inverse_is_the_inverse() {
        let m = [
            [4.0, 1.0, 0.5, 0.1],
            [1.0, 3.0, -0.2, 0.3],
            [0.5, -0.2, 2.0, -0.4],
            [0.1, 0.3, -0.4, 1.5],
        ];
        let inv = inverse(&m).unwrap();
        let want = nalgebra::Matrix4::from_fn(|i, j| m[i][j])
            .try_inverse()
            .unwrap();
        for i in 0..Q {
            for j in 0..Q {
                assert!((inv[i][j] - want[(i, j)]).abs() < 1e-15);
            }
        }
        let mut bad = m;
        bad[0][1] = 5.0;
        bad[1][0] = 5.0;
        assert!(inverse(&bad).is_none());
    }

    /// The law's rows: S_n's columns, then the latency's.
    #[test]
    fn the_law_rows_put_the_latency_column_last() {
        let sn: Vec<f64> = (0..2 * N * DYN).map(|j| j as f64).collect();
        let lat: [f64; 2 * N] = core::array::from_fn(|i| -(i as f64) - 0.5);
        let r = law_rows(&sn, &lat);
        for i in 0..2 * N {
            for k in 0..DYN {
                assert_eq!(r[i * Q + k], sn[i * DYN + k]);
            }
            assert_eq!(r[i * Q + LATENCY], lat[i]);
        }
    }
}
