//! The batch refine of a run (`cloe run --refine`, `cloe family --refine`): after a run, each
//! CLOE case's estimate is refined by a batch output-error fit over the whole run's
//! measurements at their full weight.
//!
//! **Why.** The recursive Gauss–Newton laws under-weight the data on purpose (tempering,
//! stabilized forgetting, the residual gate; see [`crate::estimator::GaussNewton`]), so that
//! the first, poorly linearized seconds cannot throw Θ̂ off; the price is a final Θ̂ 1.5–2×
//! less efficient than the Cramér–Rao bound allows. Once the run is over and Θ̂ is close,
//! nothing stops a fit that weighs every sample as the sensors' specification says.
//!
//! **The fit** minimizes, started at the case's final recursive Θ̂,
//!
//! ```text
//! J(Θ) = Σ_k Σ_i (y_i(t_k) − w_i(t_k; Θ))² / σ_i²  +  (Θ − Θ̂(0))ᵀ P(0)⁻¹ (Θ − Θ̂(0))
//! ```
//!
//! over the samples k of the run (from `skip` seconds on) and the coordinates i the case
//! measures (Case 1: q and q̇; Cases 2/3: q), σ_i the sensor noise the estimators are told
//! (floored as theirs). Each sample weighs 1/σ², the information of a sampled sensor — not
//! the recursive law's continuous-noise weighting dt/σ² per step, 1/dt times less. The model's
//! initial state z0 = [w(0), ẇ(0)] is fitted beside Θ where it came from a measurement
//! ([`crate::analysis::refine_model`]: held at the noisy first sample, the fit was 17 σ off on
//! θ2 for the median run of the tuning family). P(0) is the case's
//! Gauss–Newton prior, diag((prior_sd·max(s_k, 0.1))²) (s_k: [`crate::model::quadcopter::prior_scale`]), θ9 with `prior_sd_g`; a
//! parameter the law holds (`prior_sd_g` = 0) stays held. w is **Case 1's model** (2), the
//! closed loop ẅ = Φ(w, ẇ, v)ᵀΘ with v = K f(q^d − w) + η — the same controller, reference
//! (without `reference.switch`, as the estimators see it) and η as the models in the run,
//! integrated by the same RK4 step, started where the case's model started
//! ([`crate::sim::simulation::model_starts`]) — **for Cases 2/3 too**: their admittance
//! filters are another parameterization of the same Θ, and with Θ held their model's
//! solution is that closed loop (see [`crate::estimator::filter`]); what tells the cases
//! apart in the fit is only what they measure, where they start and their prior.
//!
//! **Method.** Levenberg–Marquardt on the Gauss–Newton normal equations. One pass over the
//! run integrates w and its exact sensitivity S = ∂[w, ẇ]/∂Θ (the variational equation by
//! forward-mode dual numbers along S's nine columns, [`crate::model::ad::closed_loop_tangents`],
//! as the recursive laws do) with Θ held, accumulating J, JᵀJ = Σ SᵀS/σ² and Jᵀe per
//! sample. The normal matrix H = JᵀJ + P(0)⁻¹ is scaled by its diagonal before its
//! Cholesky factorization (a failed one is reported). A step is accepted only if J
//! decreases; otherwise the damping μ grows tenfold (from 10⁻³) and the step is retried.
//! The fit stops, converged, when the undamped step δ is short in the data's information
//! metric, √(δᵀ JᵀJ δ) ≤ `step_tol`: it would move the fit by less than that many σ of the
//! bound in any direction the run determines (a parameter the run does not determine may
//! still move by a fraction of its prior σ: measured on the `robust` preset, θ5 = 1/Izz,
//! which no yaw torque excites, oscillates by ±0.3 prior σ from step to step while θ1…θ4
//! have settled to 10⁻⁴ σ; on the tuning family, `step_tol` 0.2 and 0.05 give the same
//! statistics to two decimals, 0.2 in fewer steps); else after `max_iterations` trial steps,
//! or when no damping decreases J. A model that diverges under a trial Θ (a state non-finite or
//! beyond the estimators' output limit, or an attitude pole beyond RK4's stability) has
//! J = ∞: the step is rejected. The refined Θ̂'s σ is the square root of diag H⁻¹ at the end.

pub use crate::analysis::refine_model::{Measurements, Params, Pass, Problem, Q};
use crate::estimator::contract::CaseConfig;
use crate::model::quadcopter::{N, P, Theta};
use crate::monitor::metrics::theta_error_pct;
use nalgebra::{Cholesky, Const, SMatrix};
use serde::Serialize;

/// The refine's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RefineSettings {
    /// Largest number of trial steps (each one pass over the run).
    pub max_iterations: usize,
    /// Converged when the undamped step's length in the data's information metric,
    /// √(δᵀ JᵀJ δ), is below this: the step would move the fit by less than this many σ of
    /// the bound in any direction the run determines.
    pub step_tol: f64,
    /// Samples before this time (s) are left out of J.
    pub skip: f64,
    /// The model's initial state z0 is fitted too, its sensitivity propagated over this
    /// window (s) from the start (see [`crate::analysis::refine_model`]); 0: z0 held at the
    /// case's model start.
    pub initial_state_window: f64,
}

impl Default for RefineSettings {
    fn default() -> Self {
        Self {
            max_iterations: 10,
            step_tol: 0.2,
            skip: 0.0,
            initial_state_window: 20.0,
        }
    }
}

/// The normal matrix H (+ μ on the scaled diagonal) of the free quantities, scaled by its
/// diagonal D = diag(H)^-½ and factored: held rows and columns are the identity's.
struct Factor {
    chol: Cholesky<f64, Const<Q>>,
    d: Params,
}

impl Factor {
    /// `None` if a free diagonal entry is not positive or the factorization fails.
    fn new(h: &[[f64; Q]; Q], free: &[bool; Q], mu: f64) -> Option<Self> {
        let mut d = [0.0; Q];
        for k in (0..Q).filter(|&k| free[k]) {
            if !(h[k][k] > 0.0 && h[k][k].is_finite()) {
                return None;
            }
            d[k] = 1.0 / h[k][k].sqrt();
        }
        let m = SMatrix::<f64, Q, Q>::from_fn(|i, j| match (free[i], free[j]) {
            (true, true) => d[i] * h[i][j] * d[j] + if i == j { mu } else { 0.0 },
            _ if i == j => 1.0,
            _ => 0.0,
        });
        Some(Self {
            chol: m.cholesky()?,
            d,
        })
    }

    /// H⁻¹g (0 on the held quantities).
    fn solve(&self, g: &Params) -> Params {
        let gs = nalgebra::SVector::<f64, Q>::from_fn(|k, _| self.d[k] * g[k]);
        let x = self.chol.solve(&gs);
        core::array::from_fn(|k| self.d[k] * x[k])
    }

    /// √diag H⁻¹ of the free quantities.
    fn sd(&self, free: &[bool; Q]) -> [Option<f64>; Q] {
        let inv = self.chol.inverse();
        core::array::from_fn(|k| free[k].then(|| self.d[k] * inv[(k, k)].max(0.0).sqrt()))
    }
}

/// The refined estimate of one case.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Refined {
    /// Θ̂ at the end of the fit (the recursive one if no step was accepted).
    pub theta_hat: Theta,
    /// Its σ from the final normal matrix: √diag (JᵀJ + P(0)⁻¹)⁻¹ (the initial state, when
    /// fitted, marginalized); `null` for a held parameter or where the matrix could not be
    /// factored.
    pub sd: [Option<f64>; P],
    /// |Θ̃_k| in % (θ8: 100·absolute), as Table II.
    pub theta_err_pct: Theta,
    /// |θ̂_k − θ_k| / (the run's Cramér–Rao bound σ_k), with the bound (`--crlb`).
    pub efficiency: Option<[Option<f64>; P]>,
    /// The model's fitted initial state [w(0), ẇ(0)], when fitted.
    pub initial_state: Option<[f64; 2 * N]>,
    /// RMS(w − q_true) per coordinate (m, rad) of the refined model's trajectory, from the
    /// refined Θ̂ and initial state, over the samples a case's `rms_error_vs_truth` counts:
    /// the smoothed trajectory ([`Problem::rms_error_vs_truth`]); `null` where no fit started
    /// or the refined model diverges.
    pub rms_error_vs_truth: Option<[f64; N]>,
    /// Whether the refined model explains the data: the verdict of
    /// [`crate::monitor::diagnostics`] on its output error over the run's second half, as the
    /// case's own `diagnostics` judges the recursive model ([`Problem::diagnostics`]); `null`
    /// where no fit started or the refined model diverges.
    pub diagnostics: Option<crate::monitor::diagnostics::Diagnostics>,
    /// Trial steps taken (passes over the run after the first).
    pub iterations: usize,
    /// Whether the last undamped step was shorter than `step_tol` (in the data's metric).
    pub converged: bool,
    /// J at the recursive Θ̂ (`null` if its model diverged or the fit could not start).
    pub cost_before: Option<f64>,
    /// J at the refined Θ̂.
    pub cost_after: Option<f64>,
    /// Samples in J.
    pub samples: usize,
    /// Why the fit stopped unconverged or did not start (`null` when converged).
    pub note: Option<String>,
    /// The case whose recursive Θ̂ started the fit: this case's own, or, where cases pose the
    /// same batch problem ([`Problem::same_as`]; on every preset Cases 2 and 3), the one whose
    /// estimate fits the data best (lowest J): such cases share one fit ([`refine_cases`]).
    /// `null` where no fit started.
    pub start_case: Option<u8>,
}

impl Refined {
    /// No fit: Θ̂ left at `start`, with the reason.
    pub fn not_started(start: &Theta, truth: &Theta, note: String) -> Self {
        Self {
            theta_hat: *start,
            sd: [None; P],
            theta_err_pct: theta_error_pct(truth, start),
            efficiency: None,
            initial_state: None,
            rms_error_vs_truth: None,
            diagnostics: None,
            iterations: 0,
            converged: false,
            cost_before: None,
            cost_after: None,
            samples: 0,
            note: Some(note),
            start_case: None,
        }
    }
}

/// The normal equations' right-hand side at `x`: Jᵀe − P(0)⁻¹(Θ − Θ̂(0)), 0 on held
/// quantities.
fn gradient(pb: &Problem, pass: &Pass, x: &Params) -> Params {
    core::array::from_fn(|k| match k {
        k if !pb.free[k] => 0.0,
        k if k < P => pass.jte[k] - pb.prior_info[k] * (x[k] - pb.prior[k]),
        k => pass.jte[k],
    })
}

/// H = JᵀJ + P(0)⁻¹.
fn hessian(pb: &Problem, pass: &Pass) -> [[f64; Q]; Q] {
    let mut h = pass.jtj;
    for k in 0..Q {
        h[k][k] += pb.prior_info[k];
    }
    h
}

/// The state of a fit: the current x, its pass and J.
struct Current {
    x: Params,
    pass: Pass,
    cost: f64,
}

/// Tries damped steps from `cur` along the normal equations (`g` their right-hand side,
/// `step` the undamped step), the damping `mu` growing tenfold from 10⁻³ after each step that
/// does not decrease J, until one does (then `cur` moves there and μ shrinks) or the trial
/// steps run out; counts them in `iterations`. Whether a step was accepted.
fn descend(
    pb: &Problem,
    cur: &mut Current,
    (g, step): (&Params, &Params),
    mu: &mut f64,
    iterations: &mut usize,
    max: usize,
) -> bool {
    while *iterations < max && *mu <= 1e8 {
        *iterations += 1;
        let trial = if *mu == 0.0 {
            Some(*step)
        } else {
            Factor::new(&hessian(pb, &cur.pass), &pb.free, *mu).map(|f| f.solve(g))
        };
        let cand: Option<Params> = trial.map(|d| core::array::from_fn(|k| cur.x[k] + d[k]));
        if let Some((x, p)) = cand.and_then(|c| pb.pass(&c).map(|p| (c, p))) {
            let cost = p.cost_data + pb.prior_cost(&x);
            if cost < cur.cost {
                *cur = Current { x, pass: p, cost };
                *mu = if *mu <= 1e-3 { 0.0 } else { *mu / 10.0 };
                return true;
            }
        }
        *mu = if *mu == 0.0 { 1e-3 } else { *mu * 10.0 };
    }
    false
}

/// Fits `pb` from the estimate `start` (see the module documentation); `truth` only for
/// the reported error. Never panics; a fit that cannot start or stops unconverged says why
/// in `note`.
pub fn fit(pb: &Problem, start: &Theta, truth: &Theta, settings: &RefineSettings) -> Refined {
    let x0 = pb.params(start);
    let Some(pass) = pb.pass(&x0) else {
        return Refined::not_started(start, truth, "the model diverges at the start Θ̂".into());
    };
    let cost_before = pass.cost_data + pb.prior_cost(&x0);
    let mut cur = Current {
        x: x0,
        pass,
        cost: cost_before,
    };
    let (mut mu, mut iterations, mut sd) = (0.0, 0, [None; Q]);
    let note = loop {
        let Some(f) = Factor::new(&hessian(pb, &cur.pass), &pb.free, 0.0) else {
            break Some("the normal matrix could not be factored".to_string());
        };
        sd = f.sd(&pb.free);
        let g = gradient(pb, &cur.pass, &cur.x);
        let step = f.solve(&g);
        // The step's length in the data's information metric, √(δᵀ JᵀJ δ): how far it moves
        // the fit in units of the bound (the prior's σ does not count: a parameter the run
        // does not determine may still move by a fraction of its prior σ).
        let jtj = &cur.pass.jtj;
        let length: f64 = (0..Q)
            .flat_map(|a| (0..Q).map(move |b| (a, b)))
            .map(|(a, b)| step[a] * jtj[a][b] * step[b])
            .sum::<f64>()
            .max(0.0)
            .sqrt();
        if length <= settings.step_tol {
            break None;
        }
        let max = settings.max_iterations;
        if !descend(pb, &mut cur, (&g, &step), &mut mu, &mut iterations, max) {
            break Some(if iterations >= max {
                format!("{max} trial steps without convergence")
            } else {
                "no damped step decreases J".to_string()
            });
        }
    };
    let theta: Theta = cur.x[..P].try_into().unwrap();
    Refined {
        theta_hat: theta,
        sd: core::array::from_fn(|k| sd[k]),
        theta_err_pct: theta_error_pct(truth, &theta),
        efficiency: None,
        initial_state: pb.free[P].then(|| cur.x[P..].try_into().unwrap()),
        rms_error_vs_truth: pb.rms_error_vs_truth(&cur.x),
        diagnostics: pb.diagnostics(&cur.x),
        iterations,
        converged: note.is_none(),
        cost_before: Some(cost_before),
        cost_after: Some(cur.cost),
        samples: pb.samples(),
        note,
        start_case: None,
    }
}

/// `cases` (of `meas`'s scenario) grouped by the batch problem they pose
/// ([`Problem::same_as`]): lists of indices into `cases`, each in order, the groups in the order
/// of their first case; a case whose problem cannot be made is a group of its own.
pub fn problem_groups(
    meas: &Measurements,
    cases: &[&dyn CaseConfig],
    settings: &RefineSettings,
) -> Vec<Vec<usize>> {
    let problems: Vec<Option<Problem>> = cases
        .iter()
        .map(|c| Problem::new(meas, *c, settings.skip, settings.initial_state_window).ok())
        .collect();
    let mut grouped = vec![false; cases.len()];
    let mut groups = Vec::new();
    for i in 0..cases.len() {
        if grouped[i] {
            continue;
        }
        let group: Vec<usize> = match &problems[i] {
            None => vec![i],
            Some(pb) => (i..cases.len())
                .filter(|&j| !grouped[j] && problems[j].as_ref().is_some_and(|o| o.same_as(pb)))
                .collect(),
        };
        for &j in &group {
            grouped[j] = true;
        }
        groups.push(group);
    }
    groups
}

/// One fit for `cases` ((case, its recursive Θ̂) of `meas`'s scenario, posing the same batch
/// problem: a group of [`problem_groups`]). The fit is a function of the problem (data,
/// weights, start, prior) and of where it starts, so it starts at whichever of their estimates
/// has the lowest J (evaluated without sensitivities; a tie goes to the earlier case), and
/// its `start_case` names that case.
pub fn refine_group(
    meas: &Measurements,
    cases: &[(&dyn CaseConfig, Theta)],
    settings: &RefineSettings,
) -> Refined {
    let truth = meas.scenario().theta_true();
    let (first, theta) = cases[0];
    let pb = match Problem::new(meas, first, settings.skip, settings.initial_state_window) {
        Ok(pb) => pb,
        Err(e) => return Refined::not_started(&theta, &truth, e),
    };
    let start = if cases.len() == 1 {
        0
    } else {
        let cost = |j: usize| pb.cost(&pb.params(&cases[j].1)).unwrap_or(f64::INFINITY);
        let costs: Vec<f64> = (0..cases.len()).map(cost).collect();
        (0..cases.len()).fold(0, |b, k| if costs[k] < costs[b] { k } else { b })
    };
    let mut r = fit(&pb, &cases[start].1, &truth, settings);
    if r.cost_before.is_some() {
        r.start_case = Some(cases[start].0.info().number);
    }
    r
}

/// Refines `cases` ((case, its recursive Θ̂) of `meas`'s scenario) with one fit per distinct
/// batch problem ([`problem_groups`], [`refine_group`]): cases that pose the same problem
/// share the fit. The results come in the order of `cases`.
pub fn refine_cases(
    meas: &Measurements,
    cases: &[(&dyn CaseConfig, Theta)],
    settings: &RefineSettings,
) -> Vec<Refined> {
    let configs: Vec<&dyn CaseConfig> = cases.iter().map(|c| c.0).collect();
    let mut out: Vec<Option<Refined>> = vec![None; cases.len()];
    for group in problem_groups(meas, &configs, settings) {
        let members: Vec<(&dyn CaseConfig, Theta)> = group.iter().map(|&j| cases[j]).collect();
        let r = refine_group(meas, &members, settings);
        for &j in &group {
            out[j] = Some(r.clone());
        }
    }
    out.into_iter()
        .map(|r| r.expect("every case in a group"))
        .collect()
}

/// Refines case `case` (a case of `meas`'s scenario) from its recursive estimate `start`.
pub fn refine_case(
    meas: &Measurements,
    case: &dyn CaseConfig,
    start: &Theta,
    settings: &RefineSettings,
) -> Refined {
    refine_group(meas, &[(case, *start)], settings)
}
