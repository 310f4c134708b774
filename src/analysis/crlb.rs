//! The Cramér–Rao lower bound of a run: the smallest standard deviation with which *any*
//! unbiased estimator could learn each θ_k from the measurements the run produces — the
//! physical limit against which the estimators' |Θ̃_k| are to be read.
//!
//! **Fisher information.** The measurements are y_i(t_j) = x_i(t_j; Θ) + n_ij, one sample per
//! integration step (the noise is drawn per step, so dt is also the sensor period), with
//! independent Gaussian n_ij of standard deviation σ_i (the scenario's noise). Then
//! F = Σ_j Σ_i s_i(t_j) s_i(t_j)ᵀ / σ_i², with s_i = ∂x_i/∂Θ the sensitivity of the drone's
//! noise-free trajectory. Two sensor sets: positions and angles q (what Cases 2 and 3
//! measure) and the full state q, q̇ (Case 1). A coordinate without noise is left out (its
//! information is unbounded; the bound in the directions it informs is 0).
//!
//! **Sensitivities** by central differences of whole trajectories: for each θ_k the drone
//! is flown with Θ ± δ_k e_k (δ_k = [`REL_STEP`]·max(|θ_k|, 1)), all 2·9 drones in lockstep,
//! and s = (x⁺ − x⁻)/(2δ_k) at every sample. The controller's dependence on Θ (its model in
//! the desired-angle derivatives) is included, because the perturbed drone is simulated
//! whole. Truncation error O(δ²) ≈ 1e-10 relative, rounding ≈ ε/δ ≈ 1e-11: far below what
//! the bound needs.
//!
//! **Bound.** With D = diag(max(|θ_k|, 1)), the scaled information F_n = D F D is
//! eigen-decomposed; directions with eigenvalue below [`NULL_EIGEN`]·λ_max are not excited by
//! the run. A parameter with more than [`NULL_SHARE`] of its unit vector in those directions
//! is reported as not identifiable (`None`); the others get σ_k = D_k·((F_n⁺)_kk)^½ (the
//! pseudo-inverse on the excited subspace).

use crate::error::ConfigError;
use crate::model::quadcopter::{N, P, Theta};
use crate::scenario::{PlantSpec, Scenario};
use crate::sim::drone::{Drone, DroneStep};
use nalgebra::{SMatrix, SymmetricEigen};
use serde::Serialize;

/// Relative step of the central differences.
pub const REL_STEP: f64 = 1e-5;
/// Eigenvalues of the scaled information below this fraction of the largest are unexcited.
pub const NULL_EIGEN: f64 = 1e-10;
/// Share of a parameter's unit vector in the unexcited directions above which it is not
/// identifiable.
pub const NULL_SHARE: f64 = 1e-6;

/// Fisher information of a run for the two sensor sets.
#[derive(Clone, Debug, PartialEq)]
pub struct Fisher {
    /// From positions and angles q only (Cases 2, 3).
    pub positions: [[f64; P]; P],
    /// From q and q̇ (Case 1).
    pub full_state: [[f64; P]; P],
    /// Samples accumulated.
    pub samples: u64,
}

/// The Cramér–Rao bound from one sensor set (q, or q and q̇), per parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorBound {
    /// 1-σ bound of θ_k (in θ_k's unit); `None` if θ_k is not identifiable from the run.
    pub sigma: [Option<f64>; P],
    /// Eigenvalues of the scaled information D F D, ascending.
    pub eigenvalues: [f64; P],
}

impl SensorBound {
    /// |θ̂_k − θ_k| / σ_k: the error of `theta_hat` against `theta` in units of the bound
    /// (`None` where θ_k has no σ).
    pub fn in_sigmas(&self, theta_hat: &Theta, theta: &Theta) -> [Option<f64>; P] {
        core::array::from_fn(|k| self.sigma[k].map(|s| (theta_hat[k] - theta[k]).abs() / s))
    }

    /// σ_k as Table II measures errors: in % of |θ_k|, or 100·σ_k where θ_k = 0 (θ8).
    pub fn pct(&self, theta: &Theta) -> [Option<f64>; P] {
        core::array::from_fn(|k| {
            self.sigma[k].map(|s| 100.0 * s / crate::monitor::metrics::table2_scale(theta[k]))
        })
    }
}

/// The Cramér–Rao bound of one run, for both sensor sets.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CramerRaoBound {
    /// From q only (what Cases 2 and 3 see).
    pub positions: SensorBound,
    /// From q and q̇ (what Case 1 sees).
    pub full_state: SensorBound,
    /// Samples of the run.
    pub samples: u64,
    /// The Fisher information and Θ it came from (for the bounds given held parameters).
    #[serde(skip)]
    source: Option<Box<(Fisher, Theta)>>,
}

impl CramerRaoBound {
    /// The bound of a run of scenario `s` (its drone, noise, horizon and dt).
    pub fn of(s: &Scenario) -> Result<Self, ConfigError> {
        let mut run = FisherRun::new(s)?;
        while !run.advance(u64::MAX)? {}
        Ok(run.bound())
    }

    /// The bound from the Fisher information `f` of a run of parameters `theta`.
    pub fn from_fisher(f: &Fisher, theta: &Theta) -> Self {
        Self {
            positions: bound(&f.positions, theta),
            full_state: bound(&f.full_state, theta),
            samples: f.samples,
            source: Some(Box::new((f.clone(), *theta))),
        }
    }

    /// The bound of the sensor set a case uses, for an estimator that holds the parameters
    /// `held` at their true values (g known): the bound of the others given those
    /// (the inverse of the information's block of the others), `None` for the held ones.
    /// Equal to [`CramerRaoBound::for_case`] when nothing is held.
    pub fn for_case_given(&self, measures_velocity: bool, held: &[bool; P]) -> SensorBound {
        let plain = self.for_case(measures_velocity);
        match &self.source {
            Some(src) if held.iter().any(|&h| h) => {
                let (f, theta) = &**src;
                let f = if measures_velocity {
                    &f.full_state
                } else {
                    &f.positions
                };
                bound_given(f, theta, held)
            }
            _ => plain.clone(),
        }
    }

    /// The posterior (van Trees) bound of a case with a Gaussian prior of 1-σ `prior_sd`
    /// around its Θ̂(0) that holds the parameters `held`: σ_k of (F + diag(prior_sd)⁻²)⁻¹ on
    /// the others' block, F the information of the case's sensor set ([`posterior`]). Without
    /// the information (a bound built by hand) every σ is `None`.
    pub fn posterior_for_case(
        &self,
        measures_velocity: bool,
        held: &[bool; P],
        prior_sd: &Theta,
    ) -> SensorBound {
        match &self.source {
            Some(src) => {
                let f = if measures_velocity {
                    &src.0.full_state
                } else {
                    &src.0.positions
                };
                posterior(f, held, prior_sd)
            }
            None => SensorBound {
                sigma: [None; P],
                eigenvalues: [0.0; P],
            },
        }
    }

    /// The bound of the sensor set a case uses.
    pub fn for_case(&self, measures_velocity: bool) -> &SensorBound {
        if measures_velocity {
            &self.full_state
        } else {
            &self.positions
        }
    }
}

/// The drone of a scenario flown with Θ ± δ_k e_k for every k, in lockstep, one step at a
/// time: the central differences of their states are the trajectory sensitivities.
struct Perturbed {
    delta: Theta,
    drones: Vec<Drone>,
    buf: DroneStep,
    step: u64,
    steps: u64,
}

impl Perturbed {
    /// `s` validated; its effective scenario's drone perturbed.
    fn new(s: &Scenario) -> Result<Self, ConfigError> {
        s.validate()?;
        let s = &s.effective();
        let theta = s.theta_true();
        let delta: Theta = core::array::from_fn(|k| REL_STEP * theta[k].abs().max(1.0));
        let mut drones = Vec::with_capacity(2 * P);
        for k in 0..P {
            for sign in [1.0, -1.0] {
                let mut p = s.clone();
                let mut th = theta;
                th[k] += sign * delta[k];
                p.plant.spec = PlantSpec::Theta(th);
                drones.push(Drone::new(&p));
            }
        }
        Ok(Self {
            delta,
            drones,
            buf: DroneStep::default(),
            step: 0,
            steps: s.steps(),
        })
    }

    /// `sens[i][k]` = ∂x_i/∂θ_k of state component i (q then q̇) at the current sample.
    fn sensitivities(&self) -> [[f64; P]; 2 * N] {
        let mut sens = [[0.0; P]; 2 * N];
        for k in 0..P {
            let (a, b) = (self.drones[2 * k].state(), self.drones[2 * k + 1].state());
            for i in 0..2 * N {
                sens[i][k] = (a[i] - b[i]) / (2.0 * self.delta[k]);
            }
        }
        sens
    }

    /// One step of every perturbed drone; errs if one diverges.
    fn advance(&mut self) -> Result<(), ConfigError> {
        for d in self.drones.iter_mut() {
            d.step(&mut self.buf);
            if let Some(f) = d.failure() {
                return Err(ConfigError::relation(
                    "plant",
                    format!(
                        "the Cramér–Rao bound needs the drone flown with Θ perturbed by {REL_STEP:e} \
                         relative, and that drone diverged: {}",
                        f.reason
                    ),
                ));
            }
        }
        self.step += 1;
        Ok(())
    }
}

/// Flies the drone of `s` with Θ ± δ_k e_k for every k in lockstep and calls
/// `visit(step, sens)` at every sample, `sens[i][k]` = ∂x_i/∂θ_k of state component i
/// (q then q̇) by central differences. Errs if a perturbed drone diverges.
pub fn trajectory_sensitivity(
    s: &Scenario,
    mut visit: impl FnMut(u64, &[[f64; P]; 2 * N]),
) -> Result<(), ConfigError> {
    let mut p = Perturbed::new(s)?;
    loop {
        visit(p.step, &p.sensitivities());
        if p.step == p.steps {
            return Ok(());
        }
        p.advance()?;
    }
}

/// The same sensitivities by the forward sensitivity equations: with z = [q, q̇] and
/// S = ∂z/∂Θ (12×9), Ṡ = [∂q̇/∂Θ; (∂q̈/∂q) S_q + (∂q̈/∂q̇) S_q̇ + ∂q̈/∂Θ], the Jacobians exact by
/// forward-mode differentiation of the closed loop ([`crate::model::ad::closed_loop_jacobian`]),
/// integrated by the same RK4 step as the drone. Calls `visit(step, sens)` at every sample as
/// [`trajectory_sensitivity`] does (which it is tested against). One drone, but each stage
/// evaluates the closed loop in 21-component dual numbers.
pub fn forward_sensitivity(
    s: &Scenario,
    mut visit: impl FnMut(u64, &[[f64; P]; 2 * N]),
) -> Result<(), ConfigError> {
    use crate::model::ad::closed_loop_jacobian;
    use crate::model::integrator::{STAGE_TIME, rk4_step};
    s.validate()?;
    let s = &s.effective();
    let theta = s.theta_true();
    const D: usize = 2 * N + 2 * N * P;
    let mut y = [0.0; D];
    y[..N].copy_from_slice(&s.initial_state.q);
    y[N..2 * N].copy_from_slice(&s.initial_state.qdot);
    let sens_of = |y: &[f64; D]| -> [[f64; P]; 2 * N] {
        core::array::from_fn(|i| core::array::from_fn(|k| y[2 * N + i * P + k]))
    };
    let mut exo = crate::sim::drone::ExoClock::new(s);
    let steps = s.steps();
    for step in 0..=steps {
        visit(step, &sens_of(&y));
        if step == steps {
            break;
        }
        let x = exo.next_step();
        rk4_step(&mut y, s.dt, |k, yk, dy| {
            let q: [f64; N] = yk[..N].try_into().unwrap();
            let qd: [f64; N] = yk[N..2 * N].try_into().unwrap();
            let (acc, jac) =
                closed_loop_jacobian(&s.controller, &theta, &q, &qd, &x[STAGE_TIME[k]]);
            dy[..N].copy_from_slice(&qd);
            dy[N..2 * N].copy_from_slice(&acc);
            let sk = sens_of(yk);
            for i in 0..N {
                for p in 0..P {
                    // d/dt S_q = S_q̇.
                    dy[2 * N + i * P + p] = sk[N + i][p];
                    // d/dt S_q̇ = ∂q̈/∂z · S + ∂q̈/∂Θ.
                    let mut v = jac[i][2 * N + p];
                    for j in 0..2 * N {
                        v += jac[i][j] * sk[j][p];
                    }
                    dy[2 * N + (N + i) * P + p] = v;
                }
            }
        });
        if let Some(i) = y[..2 * N]
            .iter()
            .position(|v| !v.is_finite() || v.abs() > 1e5)
        {
            return Err(ConfigError::relation(
                "plant",
                format!(
                    "the drone diverged (state component {i}) while integrating its sensitivities"
                ),
            ));
        }
    }
    Ok(())
}

/// The Fisher information of a run of `s` (see the module documentation). Flies 18 drones
/// (about 5 times the cost of the drone alone in a run).
pub fn fisher(s: &Scenario) -> Result<Fisher, ConfigError> {
    let mut run = FisherRun::new(s)?;
    while !run.advance(u64::MAX)? {}
    Ok(run.fisher())
}

/// The Fisher information of a run accumulated a few steps at a time ([`FisherRun::advance`]),
/// so that a caller (the page's worker) can report progress and be stopped between chunks.
/// The result equals [`fisher`]'s bit for bit, whatever the chunks.
pub struct FisherRun {
    theta: Theta,
    weights: [f64; 2 * N],
    drones: Perturbed,
    /// Upper triangles until done.
    sums: Fisher,
    done: bool,
}

impl FisherRun {
    /// Validates `s` and prepares the 18 perturbed drones (no step taken yet).
    pub fn new(s: &Scenario) -> Result<Self, ConfigError> {
        let drones = Perturbed::new(s)?;
        let (std_q, std_qd) = s.effective().noise.std();
        let weights = core::array::from_fn(|i| {
            let sd = if i < N { std_q[i] } else { std_qd[i - N] };
            if sd > 0.0 { 1.0 / (sd * sd) } else { 0.0 }
        });
        Ok(Self {
            theta: s.theta_true(),
            weights,
            drones,
            sums: Fisher {
                positions: [[0.0; P]; P],
                full_state: [[0.0; P]; P],
                samples: 0,
            },
            done: false,
        })
    }

    /// Accumulates up to `n` more samples (each one step of the 18 drones); true when the run
    /// is complete. Errs if a perturbed drone diverges.
    pub fn advance(&mut self, n: u64) -> Result<bool, ConfigError> {
        let mut left = n;
        while !self.done && left > 0 {
            let sens = self.drones.sensitivities();
            let out = &mut self.sums;
            for (i, si) in sens.iter().enumerate() {
                let w = self.weights[i];
                if w == 0.0 {
                    continue;
                }
                for a in 0..P {
                    for b in a..P {
                        let v = w * si[a] * si[b];
                        out.full_state[a][b] += v;
                        if i < N {
                            out.positions[a][b] += v;
                        }
                    }
                }
            }
            out.samples += 1;
            left -= 1;
            if self.drones.step == self.drones.steps {
                self.done = true;
            } else {
                self.drones.advance()?;
            }
        }
        Ok(self.done)
    }

    /// Fraction of the samples accumulated, in [0, 1].
    pub fn progress(&self) -> f64 {
        self.sums.samples as f64 / (self.drones.steps + 1) as f64
    }

    /// Whether every sample has been accumulated.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The information accumulated so far (the run's, once done), symmetric.
    pub fn fisher(&self) -> Fisher {
        let mut out = self.sums.clone();
        for m in [&mut out.positions, &mut out.full_state] {
            for a in 0..P {
                for b in 0..a {
                    m[a][b] = m[b][a];
                }
            }
        }
        out
    }

    /// The bound of the information accumulated so far (the run's, once done).
    pub fn bound(&self) -> CramerRaoBound {
        CramerRaoBound::from_fisher(&self.fisher(), &self.theta)
    }
}

/// The bound of the parameters not `held`, given the held ones (their σ `None`): the bound of
/// the information's block of the others. In the scaled information the held rows and
/// columns are replaced by those of λ_max·I (λ_max of the whole scaled information, so the
/// threshold of the unexcited directions is the same), which leaves the others'
/// eigen-decomposition, and so their σ, that of their own block; the returned eigenvalues
/// include λ_max once per held parameter.
pub fn bound_given(f: &[[f64; P]; P], theta: &Theta, held: &[bool; P]) -> SensorBound {
    let d: Theta = theta.map(|t| t.abs().max(1.0));
    let mut fg = [[0.0; P]; P];
    let lmax = SymmetricEigen::new(SMatrix::<f64, P, P>::from_fn(|i, j| d[i] * f[i][j] * d[j]))
        .eigenvalues
        .max();
    let lmax = if lmax > 0.0 { lmax } else { 1.0 };
    for i in 0..P {
        for j in 0..P {
            fg[i][j] = match (held[i], held[j]) {
                (false, false) => f[i][j],
                _ if i == j => lmax / (d[i] * d[i]),
                _ => 0.0,
            };
        }
    }
    let mut b = bound(&fg, theta);
    for k in 0..P {
        if held[k] {
            b.sigma[k] = None;
        }
    }
    b
}

/// The posterior bound of the parameters not `held` from the information `f` and a prior of
/// 1-σ `prior_sd` (a parameter with σ 0 counts as held): the diagonal of the inverse of
/// J = F + diag(prior_sd)⁻² on the others' block. J is positive definite, so every σ is
/// finite; it is factorized by Cholesky after scaling by its diagonal (D J D with
/// D = diag(J)^−½: a unit diagonal whatever the parameters' units), and a failed
/// factorization gives `None` throughout. The eigenvalues are D J D's, ascending.
pub fn posterior(f: &[[f64; P]; P], held: &[bool; P], prior_sd: &Theta) -> SensorBound {
    let free: [bool; P] = core::array::from_fn(|k| !held[k] && prior_sd[k] > 0.0);
    let j = SMatrix::<f64, P, P>::from_fn(|a, b| match (free[a], free[b]) {
        (true, true) if a == b => f[a][b] + 1.0 / (prior_sd[a] * prior_sd[a]),
        (true, true) => f[a][b],
        _ => 0.0,
    });
    let d: Theta = core::array::from_fn(|k| if free[k] { 1.0 / j[(k, k)].sqrt() } else { 0.0 });
    let js = SMatrix::<f64, P, P>::from_fn(|a, b| match (free[a], free[b]) {
        (true, true) => d[a] * j[(a, b)] * d[b],
        _ => f64::from(u8::from(a == b)),
    });
    let mut eigenvalues: Theta = core::array::from_fn(|k| SymmetricEigen::new(js).eigenvalues[k]);
    eigenvalues.sort_by(f64::total_cmp);
    let sigma = match js.cholesky() {
        Some(ch) => {
            let inv = ch.inverse();
            core::array::from_fn(|k| free[k].then(|| d[k] * inv[(k, k)].sqrt()))
        }
        None => [None; P],
    };
    SensorBound { sigma, eigenvalues }
}

/// The bound from a Fisher information `f` of parameters `theta` (see the module
/// documentation).
pub fn bound(f: &[[f64; P]; P], theta: &Theta) -> SensorBound {
    let d: Theta = theta.map(|t| t.abs().max(1.0));
    let fnorm = SMatrix::<f64, P, P>::from_fn(|i, j| d[i] * f[i][j] * d[j]);
    let eig = SymmetricEigen::new(fnorm);
    let lmax = eig.eigenvalues.max().max(0.0);
    let excited: [bool; P] =
        core::array::from_fn(|j| lmax > 0.0 && eig.eigenvalues[j] > NULL_EIGEN * lmax);
    let sigma = core::array::from_fn(|k| {
        let null_share: f64 = (0..P)
            .filter(|&j| !excited[j])
            .map(|j| eig.eigenvectors[(k, j)].powi(2))
            .sum();
        if null_share > NULL_SHARE {
            return None;
        }
        let var: f64 = (0..P)
            .filter(|&j| excited[j])
            .map(|j| eig.eigenvectors[(k, j)].powi(2) / eig.eigenvalues[j])
            .sum();
        Some(d[k] * var.sqrt())
    });
    let mut eigenvalues: Theta = core::array::from_fn(|j| eig.eigenvalues[j]);
    eigenvalues.sort_by(f64::total_cmp);
    SensorBound { sigma, eigenvalues }
}
