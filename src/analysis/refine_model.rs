//! The batch refine's data and model ([`crate::analysis::refine`]): the run's measurements
//! flown again, and one case's problem — one pass over the run integrating Case 1's model
//! with its exact sensitivity to the fitted parameters x = [Θ, z0] (z0 = [w(0), ẇ(0)], the
//! model's initial state), accumulating J's data term, JᵀJ and Jᵀe per sample.
//!
//! **The initial state as a nuisance.** A model started at the first (noisy) sample carries
//! that sample's noise through its closed loop: the attitude loop's slow pole sits at
//! k_p/k_d ≈ 0.27 rad/s whatever the inertia, so a 1-σ start error in an angle decays with
//! τ ≈ 3.7 s, and over those thousands of samples it biases the fit (measured on the
//! `robust` preset, Case 1 alone, seed 1: θ2 2.75 σ of the bound off with the start held,
//! 0.44 σ with the model started at the truth). So z0 is fitted too, with no prior (sample
//! 0's own residual already weighs it) — its measured components: w(0), and ẇ(0) for a case
//! that measures q̇ (Cases 2/3 start at rest, which is their assumption, not a measurement;
//! fitting their ẇ(0) too widened the refined σ of θ2 = A/m by 24 % on the `robust` flight,
//! whose drone does start at rest). Its sensitivity ∂z/∂z0, the closed loop's state
//! transition, decays with the same poles: it is propagated (12 more dual-number directions,
//! 21 in all) only over the first `window` seconds, after which it is below
//! e^{−0.27·window} of its start (0.5 % at 20 s) and its columns are dropped; the rest of the
//! run carries Θ's nine. With `window` = 0 z0 is held at the case's start.

use crate::error::ConfigError;
use crate::estimator::contract::{CaseConfig, ModelStart, OUTPUT_LIMIT};
use crate::estimator::sensitivity::Weights;
use crate::model::ad::closed_loop_tangents;
use crate::model::controller::{Exogenous, Gains};
use crate::model::integrator::{STAGE_TIME, rk4_step};
use crate::model::quadcopter::{N, P, Theta};
use crate::scenario::Scenario;
use crate::sim::drone::{Drone, DroneStep, ExoClock};

/// Number of fitted quantities: Θ (9), then z0 = [w(0), ẇ(0)] (12).
pub const Q: usize = P + 2 * N;

/// The fitted quantities x = [Θ, z0].
pub type Params = [f64; Q];

/// Largest record of measurements the refine keeps (bytes; 144 per step, the measurements and
/// the true q): 1.8 million steps, 31 min at 1 ms.
pub const MEASUREMENT_BUDGET: usize = 256 << 20;

/// The measurements of a run as the estimators saw them: y_k = q(t_k) + n_k and
/// q̇(t_k) + n_k at every sample k = 0…steps, and where the models started.
#[derive(Clone, Debug)]
pub struct Measurements {
    /// The effective scenario the run used ([`Scenario::effective`]).
    scenario: Scenario,
    /// [y_q, y_q̇] per sample.
    samples: Vec<[f64; 2 * N]>,
    /// The true q per sample: only to report how far the refined model's trajectory is from
    /// it ([`Problem::rms_error_vs_truth`]), never in the fit.
    truth: Vec<[f64; N]>,
    /// Model starts: (measuring q̇, measuring q only).
    starts: (ModelStart, ModelStart),
}

impl Measurements {
    /// Flies the drone of scenario `s` (validated; the run's own seed) again, exactly as the
    /// run did (its inputs and noise are seeded, and no estimator acts on it), recording every
    /// sample and the true q: 144 bytes per step. Errs if `s` is invalid, its record would exceed
    /// [`MEASUREMENT_BUDGET`], or the drone diverges.
    pub fn fly(s: &Scenario) -> Result<Self, ConfigError> {
        s.validate()?;
        let scenario = s.effective();
        let steps = scenario.steps();
        let bytes = (steps as usize + 1).saturating_mul(core::mem::size_of::<[f64; 3 * N]>());
        if bytes > MEASUREMENT_BUDGET {
            return Err(ConfigError::relation(
                "horizon",
                format!(
                    "the refine keeps every sample ({} MB for {steps} steps), beyond its budget \
                     of {} MB: shorten the horizon or enlarge dt",
                    bytes >> 20,
                    MEASUREMENT_BUDGET >> 20
                ),
            ));
        }
        let mut drone = Drone::new(&scenario);
        let starts = crate::sim::simulation::model_starts(&scenario, &drone.sample());
        let mut samples = Vec::with_capacity(steps as usize + 1);
        let mut truth = Vec::with_capacity(steps as usize + 1);
        let mut buf = DroneStep::default();
        for k in 0..=steps {
            let sm = drone.sample();
            truth.push(sm.q);
            samples.push(core::array::from_fn(|i| {
                if i < N { sm.y[i] } else { sm.yd[i - N] }
            }));
            if k == steps {
                break;
            }
            drone.step(&mut buf);
            if let Some(f) = drone.failure() {
                return Err(ConfigError::relation("plant", f.reason.clone()));
            }
        }
        Ok(Self {
            scenario,
            samples,
            truth,
            starts,
        })
    }

    /// Samples recorded (steps + 1).
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The effective scenario of the run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

/// What one pass over the run gives at an x: J's data term and its normal equations.
#[derive(Clone, Debug, PartialEq)]
pub struct Pass {
    /// Σ_k Σ_i (e_i/σ_i)².
    pub cost_data: f64,
    /// JᵀJ = Σ_k Σ_i s_iᵀ s_i / σ_i² (s_i = ∂w_i/∂x).
    pub jtj: [[f64; Q]; Q],
    /// Jᵀe = Σ_k Σ_i s_iᵀ e_i / σ_i² (e = y − w).
    pub jte: Params,
}

/// State of a pass with `K` sensitivity directions: [w, ẇ, S (12×K, row-major)].
const fn dim(k: usize) -> usize {
    2 * N + 2 * N * k
}
/// Over the nuisance window: Θ's and z0's directions.
const Z_FULL: usize = dim(Q);
/// After it: Θ's only.
const Z_THETA: usize = dim(P);

/// One case's batch problem: its data, weights, start, prior and which quantities are fitted.
#[derive(Clone, Debug)]
pub struct Problem<'a> {
    meas: &'a Measurements,
    gains: &'a Gains,
    /// 1/σ of [q, q̇] (0: not measured).
    rows: [f64; 2 * N],
    /// The case's model start: x's z0 at the start of the fit.
    pub start: ModelStart,
    /// Θ̂(0), the prior's mean.
    pub prior: Theta,
    /// diag P(0)⁻¹ on Θ (0 for a held parameter), 0 on z0 (no prior).
    pub prior_info: Params,
    /// The quantities fitted (Θ not held; z0 when a nuisance).
    pub free: [bool; Q],
    /// First sample in J.
    pub from: usize,
    /// Samples over which z0's sensitivity is propagated (0: z0 held).
    window: usize,
}

impl<'a> Problem<'a> {
    /// The problem of `case` (of `meas`'s scenario) whose Gauss–Newton law gives the prior;
    /// samples before `skip` s left out of J; z0 fitted with its sensitivity over the first
    /// `window` s (0: held at the case's start). Errs for a case without a Gauss–Newton law
    /// (no prior covariance to weigh Θ̂(0) by) or with no sample left.
    pub fn new(
        meas: &'a Measurements,
        case: &dyn CaseConfig,
        skip_s: f64,
        window_s: f64,
    ) -> Result<Self, String> {
        let s = &meas.scenario;
        if case.gauss_newton().is_none() {
            return Err("the case runs no Gauss–Newton law: no prior covariance P(0)".into());
        }
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !ok(skip_s) || !ok(window_s) {
            return Err(format!(
                "the skipped time ({skip_s} s) and the initial state's window ({window_s} s) \
                 must be finite and ≥ 0"
            ));
        }
        let velocity = case.info().measures_velocity;
        let measured = s.model_start == crate::scenario::ModelStartChoice::Measured;
        let prior = s.theta0();
        let held = case.held();
        // The law's own P(0) (the Gauss–Newton prior's σ, `UpdateLaw::prior_sd`).
        let prior_sd = case.prior_sd(&prior).unwrap_or([0.0; P]);
        let prior_info = core::array::from_fn(|k| {
            if k >= P || held[k] {
                return 0.0;
            }
            let sd = prior_sd[k];
            if sd > 0.0 { 1.0 / (sd * sd) } else { 0.0 }
        });
        let samples = |t: f64| libm::ceil(t / s.dt) as usize;
        let (from, window) = (samples(skip_s), samples(window_s).min(meas.len()));
        if from >= meas.len() {
            return Err(format!("no sample after the {skip_s} s skipped"));
        }
        // Nothing of the start measured: z0 held, and its sensitivity not propagated.
        let window = if measured { window } else { 0 };
        let w = Weights::new(&s.noise.assumed_std(), velocity);
        let qd = w.qd.unwrap_or([0.0; N]);
        Ok(Self {
            meas,
            gains: &s.controller,
            rows: core::array::from_fn(|i| if i < N { w.q[i] } else { qd[i - N] }),
            start: if velocity {
                meas.starts.0
            } else {
                meas.starts.1
            },
            prior,
            prior_info,
            free: core::array::from_fn(|k| match k {
                k if k < P => !held[k],
                // The start's measured components only: w(0) from the first sample, ẇ(0)
                // too for a case that measures q̇ (one measuring q only starts at rest, an
                // assumption, not a measurement; under `model_start: truth` nothing is
                // measured).
                k => window > 0 && measured && (k < P + N || velocity),
            }),
            from,
            window,
        })
    }

    /// x at the start of the fit for the estimate `theta`: [`theta`, the case's start].
    pub fn params(&self, theta: &Theta) -> Params {
        core::array::from_fn(|k| match k {
            k if k < P => theta[k],
            k if k < P + N => self.start.q0[k - P],
            k => self.start.qd0[k - P - N],
        })
    }

    /// The prior's term of J at `x`.
    pub fn prior_cost(&self, x: &Params) -> f64 {
        (0..P)
            .map(|k| self.prior_info[k] * (x[k] - self.prior[k]).powi(2))
            .sum()
    }

    /// Whether `other` is the same batch problem: the same measurements, controller, weights,
    /// model start, prior, fitted quantities and samples (then the fits differ only where they
    /// start). On every preset Cases 2 and 3 pose the same problem: both measure q, start at
    /// rest at the first sample and share the Gauss–Newton prior.
    pub fn same_as(&self, other: &Problem) -> bool {
        core::ptr::eq(self.meas, other.meas)
            && self.gains == other.gains
            && self.rows == other.rows
            && self.start == other.start
            && self.prior == other.prior
            && self.prior_info == other.prior_info
            && self.free == other.free
            && (self.from, self.window) == (other.from, other.window)
    }

    /// Integrates the model alone (no sensitivities, about a tenth of a [`Problem::pass`])
    /// with x's Θ from x's z0, calling `visit(k, [w, ẇ])` at every sample k; `None` if it
    /// diverges.
    fn simulate(&self, x: &Params, mut visit: impl FnMut(usize, &[f64; 2 * N])) -> Option<()> {
        if !self.stable(x) {
            return None;
        }
        let theta: Theta = x[..P].try_into().unwrap();
        let mut exo = ExoClock::new(&self.meas.scenario);
        let mut z = [0.0; dim(0)];
        z.copy_from_slice(&x[P..]);
        let last = self.meas.len() - 1;
        for k in 0..=last {
            visit(k, &z);
            if k < last {
                self.step::<0, { dim(0) }>(&theta, &mut z, &exo.next_step())?;
            }
        }
        Some(())
    }

    /// J at `x` (its data term and the prior's), from the model alone, bit for bit the
    /// `cost_data` of [`Problem::pass`] plus [`Problem::prior_cost`]; `None` if the model
    /// diverges.
    pub fn cost(&self, x: &Params) -> Option<f64> {
        // Summed as the pass sums: the data term first, the prior's added last.
        let mut cost = 0.0;
        self.simulate(x, |k, z| {
            if k < self.from {
                return;
            }
            let y = &self.meas.samples[k];
            for (i, &wt) in self.rows.iter().enumerate().filter(|r| *r.1 != 0.0) {
                let e = (y[i] - z[i]) * wt;
                cost += e * e;
            }
        })?;
        Some(cost + self.prior_cost(x))
    }

    /// RMS(w − q_true) per coordinate of the model's trajectory at `x` over the samples from
    /// the scenario's `metrics_start` on, as a case's `rms_error_vs_truth` (m, rad); `None`
    /// if the model diverges. At the refined x this is the smoothed trajectory's error: for a
    /// drone without process noise the fixed-interval (Rauch–Tung–Striebel) smoother's
    /// estimate is the model's trajectory from the initial state fitted to every sample —
    /// exactly so for a linear model with Q = 0; the refine fits z0 and Θ together, on the
    /// nonlinear model.
    pub fn rms_error_vs_truth(&self, x: &Params) -> Option<[f64; N]> {
        let s = &self.meas.scenario;
        let (mut sum, mut n) = ([0.0; N], 0u64);
        self.simulate(x, |k, z| {
            if (k as f64) * s.dt >= s.metrics_start {
                n += 1;
                for i in 0..N {
                    let e = z[i] - self.meas.truth[k][i];
                    sum[i] += e * e;
                }
            }
        })?;
        let n = n.max(1) as f64;
        Some(sum.map(|v| (v / n).sqrt()))
    }

    /// The verdict on the model at `x` ([`crate::monitor::diagnostics`]), as a run's own
    /// verdict on a case's model: the output error y_q − w over the samples the run records
    /// (every `record_every` steps) from the second half's start (t ≥ horizon/2) on, against
    /// the noise σ the estimators assume. `None` if the model diverges or there are too few
    /// samples. At the refined x this says whether the refined model explains the data.
    pub fn diagnostics(&self, x: &Params) -> Option<crate::monitor::diagnostics::Diagnostics> {
        let s = &self.meas.scenario;
        let last = self.meas.len() - 1;
        let every = s.record_every as usize;
        let late = last as f64 * s.dt / 2.0;
        let (mut t, mut e) = (
            Vec::new(),
            core::array::from_fn::<Vec<f64>, N, _>(|_| Vec::new()),
        );
        self.simulate(x, |k, z| {
            let tk = k as f64 * s.dt;
            if (k.is_multiple_of(every) || k == last) && tk >= late {
                t.push(tk);
                for i in 0..N {
                    e[i].push(self.meas.samples[k][i] - z[i]);
                }
            }
        })?;
        let (sigma, _) = s.noise.assumed_std();
        crate::monitor::diagnostics::diagnose(&t, &e, &sigma)
    }

    /// Samples in J.
    pub fn samples(&self) -> usize {
        self.meas.len() - self.from
    }

    /// Whether the model with `theta` stays inside RK4's stability region (its attitude
    /// poles, as the run's divergence check).
    fn stable(&self, x: &Params) -> bool {
        let h = self.meas.scenario.dt;
        x.iter().all(|v| v.is_finite())
            && (self.gains.attitude_poles(x))
                .iter()
                .all(|lam| lam * h <= crate::model::integrator::RK4_REAL_LIMIT)
    }

    /// Integrates the model with x's Θ held from x's z0 over the run, calling
    /// `visit(k, [w, ẇ], s)` at every sample k with s = ∂[w, ẇ]/∂x (12×Q; z0's columns 0
    /// after the window); `None` if the model diverges.
    fn integrate(
        &self,
        x: &Params,
        mut visit: impl FnMut(usize, &[f64; 2 * N], &[[f64; Q]; 2 * N]),
    ) -> Option<()> {
        if !self.stable(x) {
            return None;
        }
        let theta: Theta = x[..P].try_into().unwrap();
        let mut exo = ExoClock::new(&self.meas.scenario);
        let mut full = [0.0; Z_FULL];
        full[..2 * N].copy_from_slice(&x[P..]);
        for i in 0..2 * N {
            full[2 * N + i * Q + P + i] = 1.0;
        }
        let mut s = [[0.0; Q]; 2 * N];
        let last = self.meas.len() - 1;
        let switch = self.window;
        for k in 0..switch.min(last + 1) {
            for (i, row) in s.iter_mut().enumerate() {
                row.copy_from_slice(&full[2 * N + i * Q..2 * N + (i + 1) * Q]);
            }
            visit(k, full[..2 * N].try_into().unwrap(), &s);
            if k == last {
                return Some(());
            }
            self.step::<Q, Z_FULL>(&theta, &mut full, &exo.next_step())?;
        }
        let mut z = [0.0; Z_THETA];
        z[..2 * N].copy_from_slice(&full[..2 * N]);
        for i in 0..2 * N {
            z[2 * N + i * P..2 * N + (i + 1) * P]
                .copy_from_slice(&full[2 * N + i * Q..2 * N + i * Q + P]);
        }
        s = [[0.0; Q]; 2 * N];
        for k in switch..=last {
            for (i, row) in s.iter_mut().enumerate() {
                row[..P].copy_from_slice(&z[2 * N + i * P..2 * N + (i + 1) * P]);
            }
            visit(k, z[..2 * N].try_into().unwrap(), &s);
            if k == last {
                break;
            }
            self.step::<P, Z_THETA>(&theta, &mut z, &exo.next_step())?;
        }
        Some(())
    }

    /// One RK4 step of the state `z` with `K` directions; `None` if the model diverges.
    fn step<const K: usize, const Z: usize>(
        &self,
        theta: &Theta,
        z: &mut [f64; Z],
        x: &[Exogenous; 3],
    ) -> Option<()> {
        rk4_step(z, self.meas.scenario.dt, |st, zk, dz| {
            model_derivative::<K, Z>(self.gains, theta, zk, &x[STAGE_TIME[st]], dz);
        });
        let bad = z[..N].iter().any(|v| v.abs() > OUTPUT_LIMIT) || z.iter().any(|v| !v.is_finite());
        (!bad).then_some(())
    }

    /// The model's [w, ẇ] at every sample for `x` (`None` if it diverges).
    pub fn trajectory(&self, x: &Params) -> Option<Vec<[f64; 2 * N]>> {
        let mut out = Vec::with_capacity(self.meas.len());
        self.simulate(x, |_, w| out.push(*w))?;
        Some(out)
    }

    /// The residuals (y_i − w_i)/σ_i in J, sample by sample and coordinate by measured
    /// coordinate (`None` if the model diverges).
    pub fn residuals(&self, x: &Params) -> Option<Vec<f64>> {
        let tr = self.trajectory(x)?;
        let mut out = Vec::new();
        for (k, w) in tr.iter().enumerate().skip(self.from) {
            for (i, &wt) in self.rows.iter().enumerate().filter(|r| *r.1 != 0.0) {
                out.push((self.meas.samples[k][i] - w[i]) * wt);
            }
        }
        Some(out)
    }

    /// One pass at `x`: J's data term and the normal equations (`None` if the model
    /// diverges).
    pub fn pass(&self, x: &Params) -> Option<Pass> {
        let mut p = Pass {
            cost_data: 0.0,
            jtj: [[0.0; Q]; Q],
            jte: [0.0; Q],
        };
        let nuisance = self.window > 0;
        self.integrate(x, |k, w, s| {
            if k < self.from {
                return;
            }
            // z0's columns are 0 after the window: only Θ's block then.
            let n = if nuisance && k < self.window { Q } else { P };
            let y = &self.meas.samples[k];
            for (i, &wt) in self.rows.iter().enumerate().filter(|r| *r.1 != 0.0) {
                let e = (y[i] - w[i]) * wt;
                p.cost_data += e * e;
                let r: [f64; Q] = core::array::from_fn(|a| s[i][a] * wt);
                for a in 0..n {
                    p.jte[a] += r[a] * e;
                    for b in a..n {
                        p.jtj[a][b] += r[a] * r[b];
                    }
                }
            }
        })?;
        for a in 0..Q {
            for b in 0..a {
                p.jtj[a][b] = p.jtj[b][a];
            }
        }
        Some(p)
    }
}

/// d/dt [w, ẇ, S] of the model with Θ held, S along `K` directions (the first P of which
/// are Θ's): ẅ from the closed loop, Ṡ from the variational equation by forward-mode dual
/// numbers along S's columns (as [`crate::estimator::sensitivity::derivative_along`], ẅ kept).
#[inline]
fn model_derivative<const K: usize, const Z: usize>(
    gains: &Gains,
    theta: &Theta,
    z: &[f64; Z],
    exo: &Exogenous,
    dz: &mut [f64; Z],
) {
    let w: &[f64; N] = z[..N].try_into().unwrap();
    let wd: &[f64; N] = z[N..2 * N].try_into().unwrap();
    let s = &z[2 * N..];
    let row = |i: usize| -> [f64; K] { s[i * K..(i + 1) * K].try_into().unwrap() };
    let dq: [[f64; K]; N] = core::array::from_fn(row);
    let dqd: [[f64; K]; N] = core::array::from_fn(|i| row(N + i));
    let dth: [[f64; K]; P] =
        core::array::from_fn(|p| core::array::from_fn(|j| if j == p { 1.0 } else { 0.0 }));
    let (acc, dacc) = closed_loop_tangents(gains, (theta, &dth), (w, &dq), (wd, &dqd), exo);
    dz[..N].copy_from_slice(wd);
    dz[N..2 * N].copy_from_slice(&acc);
    dz[2 * N..2 * N + N * K].copy_from_slice(&s[N * K..]);
    for i in 0..N {
        dz[2 * N + (N + i) * K..2 * N + (N + i + 1) * K].copy_from_slice(&dacc[i]);
    }
}
