//! Report records: Table II (parameter estimates), Table III (mean absolute output error),
//! and what the paper does not report but a user needs: the error of the inferred
//! trajectory against the true, noise-free state, the noise attenuation ratio, the
//! excitation monitor and the drone's peaks. Formatting lives in [`crate::output`].

use crate::analysis::crlb::CramerRaoBound;
use crate::analysis::refine::{Measurements, RefineSettings, Refined, refine_cases};
use crate::error::Divergence;
use crate::estimator::case_info;
use crate::estimator::{CaseConfig, CaseInfo};
use crate::model::quadcopter::{N, P, Theta};
use crate::monitor::alarm::AlarmSummary;
use crate::monitor::diagnostics::Diagnostics;
use crate::monitor::metrics::{CaseMetrics, Peaks, theta_error_pct};
use crate::monitor::theory::ExcitationReport;
use crate::scenario::Scenario;
use crate::sim::forecast::HorizonReport;
use crate::sim::simulation::Simulation;
use serde::Serialize;

/// Report of one case.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaseReport {
    /// Case number (1, 2, 3, …).
    pub case: u8,
    /// "physics", "admittance", "nested admittance", ….
    pub name: &'static str,
    /// Θ.
    pub theta_true: Theta,
    /// Θ̂ now.
    pub theta_hat: Theta,
    /// |Θ̃_k| in % (θ8: 100·absolute), as Table II.
    pub theta_err_pct: Theta,
    /// The 1-σ the case states for Θ̂ (θ's units; 0 where held): √diag of a Gauss–Newton
    /// law's covariance or of a Kalman filter's Θ block; absent for a law without a covariance
    /// (the paper's). What a user is told Θ̂ is good to, to be read against `crlb_pct`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theta_sd: Option<Theta>,
    /// The constant horizontal disturbance the case estimated beside Θ̂ (m/s², with its
    /// stated σ), when it estimates one (`gauss_newton.disturbance`, a Kalman case's
    /// `disturbance`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<crate::estimator::contract::DisturbanceEstimate>,
    /// The motor lag the case estimated beside Θ̂ (s, with its stated σ), when its law
    /// estimates one (`gauss_newton.motor_lag`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_lag: Option<crate::estimator::contract::MotorLagEstimate>,
    /// The sensor latency the case estimated beside Θ̂ (s, with its stated σ), when its law
    /// estimates one (`gauss_newton.latency`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency: Option<crate::estimator::contract::LatencyEstimate>,
    /// Table III: mean |y − w| per coordinate.
    pub mean_abs_error: [f64; N],
    /// RMS(w − q_true) per coordinate (m, rad), over every sample from `metrics_start` on.
    pub rms_error_vs_truth: [f64; N],
    /// RMS(y − q_true) (m, rad): the noise that was drawn, over the same samples.
    pub rms_noise: [f64; N],
    /// RMS(w − q_true) / RMS(y − q_true) (dimensionless); below 1 means the model attenuates
    /// the noise. `None` (JSON `null`) for a noise-free coordinate.
    pub noise_attenuation: [Option<f64>; N],
    /// RMS(w − q_true) per coordinate (m, rad) over the second half of the run: the samples
    /// of `rms_error_vs_truth` whose time t (= step·dt) is ≥ horizon/2 (horizon = steps·dt,
    /// [`Report::horizon`]), so past the initial transient. 0 before any such sample.
    pub rms_error_vs_truth_late: [f64; N],
    /// RMS(y − q_true) (m, rad) over the same second-half samples.
    pub rms_noise_late: [f64; N],
    /// `rms_error_vs_truth_late / rms_noise_late` (dimensionless) over the second half;
    /// `None` (JSON `null`) for a noise-free coordinate or before any such sample.
    pub noise_attenuation_late: [Option<f64>; N],
    /// Number of samples the metrics cover.
    pub samples: u64,
    /// Number of those in the second half (t ≥ horizon/2).
    pub samples_late: u64,
    /// True if the case was stopped.
    pub diverged: bool,
    /// Why and when, if stopped.
    pub divergence: Option<Divergence>,
    /// Persistent-excitation monitor of the last completed window (`None` before the
    /// first window ends).
    pub excitation: Option<ExcitationReport>,
    /// The parameters the case holds at the prior instead of estimating (θ9 = g when its
    /// settings say gravity is known); only present when one is.
    #[serde(skip_serializing_if = "none_held")]
    pub held: [bool; P],
    /// The Cramér–Rao bound of the run for this case's sensors (1 σ, in % as Table II;
    /// `null` for a parameter the run cannot identify or the case holds, given those it
    /// holds), when computed (`--crlb`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crlb_pct: Option<[Option<f64>; P]>,
    /// |θ̂_k − θ_k| / σ_k: the error in units of the bound, when computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<[Option<f64>; P]>,
    /// The stated 1-σ of the case's prior around Θ̂(0) (θ_k's unit; 0 where held), for a
    /// case whose law starts from a prior covariance (Gauss–Newton, Kalman).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior_sd: Option<Theta>,
    /// Covariance steps of the case's update law whose matrix could not be factorized (its P
    /// then kept as it was; see [`crate::estimator::AdaptationGain::factorization_failures`]);
    /// 0 on a healthy run and for a law without a covariance.
    pub factorization_failures: u64,
    /// Covariance resets of its Gauss–Newton law (`covariance_reset`: a persistent output
    /// error taken for a change of the drone; 0 without the option).
    pub covariance_resets: u64,
    /// Steps at which the law's stability projection clipped θ̂3…θ̂5 (`stability_projection`:
    /// the model's attitude loop kept stable and within RK4's range; 0 without the option).
    pub stability_projections: u64,
    /// When an intent-change alarm held the case's estimates (`alarm.hold`; s), if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimates_held_at: Option<f64>,
    /// The posterior (van Trees) bound of a case with a prior, when the bound is computed:
    /// σ_k of (F + P(0)⁻¹)⁻¹ (1 σ, % as Table II), F the run's information for the case's
    /// sensors and P(0) = diag(`prior_sd`²); finite wherever the prior is, so it also bounds
    /// the parameters the run does not excite (there it is about the prior's σ).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub posterior_pct: Option<[Option<f64>; P]>,
    /// |θ̂_k − θ_k| / σ_k of the posterior bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency_posterior: Option<[Option<f64>; P]>,
    /// The intent-change alarms of this case against the reference switch (with
    /// `alarm.enabled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alarm: Option<AlarmSummary>,
    /// Forecast errors per horizon, with their anchors (with `forecast.enabled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forecast: Option<Vec<HorizonReport>>,
    /// Whether the case's model explains the data ([`crate::monitor::diagnostics`]): its output
    /// error over the second half, white and at the assumed noise level or not; present once
    /// the run is done and the case did not diverge.
    pub diagnostics: Option<Diagnostics>,
    /// The batch refine of the estimate over the whole run at full weight (`--refine`,
    /// [`crate::analysis::refine`]); only for a case with a Gauss–Newton law.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refined: Option<Refined>,
}

pub(crate) fn none_held(h: &[bool; P]) -> bool {
    !h.iter().any(|&v| v)
}

impl CaseReport {
    /// Builds the report of one case (holding nothing; see [`CaseReport::held`]).
    pub fn new(
        info: &CaseInfo,
        truth: &Theta,
        est: &Theta,
        m: &CaseMetrics,
        divergence: Option<&Divergence>,
    ) -> Self {
        let rms_truth = m.per_sample(|i| m.sum_sq_truth[i]).map(f64::sqrt);
        let rms_noise = m.per_sample(|i| m.sum_sq_noise[i]).map(f64::sqrt);
        let (rms_truth_late, rms_noise_late) = m.late.rms();
        let ratio = |truth: &[f64; N], noise: &[f64; N]| -> [Option<f64>; N] {
            core::array::from_fn(|i| (noise[i] > 0.0).then(|| truth[i] / noise[i]))
        };
        Self {
            case: info.number,
            name: info.name,
            theta_true: *truth,
            theta_hat: *est,
            theta_err_pct: theta_error_pct(truth, est),
            theta_sd: None,
            disturbance: None,
            motor_lag: None,
            latency: None,
            mean_abs_error: m.per_sample(|i| m.sum_abs_meas[i]),
            rms_error_vs_truth: rms_truth,
            rms_noise,
            noise_attenuation: ratio(&rms_truth, &rms_noise),
            rms_error_vs_truth_late: rms_truth_late,
            rms_noise_late,
            noise_attenuation_late: ratio(&rms_truth_late, &rms_noise_late),
            samples: m.n,
            samples_late: m.late.n,
            diverged: divergence.is_some(),
            divergence: divergence.cloned(),
            excitation: None,
            held: [false; P],
            crlb_pct: None,
            efficiency: None,
            prior_sd: None,
            factorization_failures: 0,
            covariance_resets: 0,
            stability_projections: 0,
            estimates_held_at: None,
            posterior_pct: None,
            efficiency_posterior: None,
            alarm: None,
            forecast: None,
            diagnostics: None,
            refined: None,
        }
    }
}

/// Report of a run at some instant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Time reached (s).
    pub time: f64,
    /// Final time of the run (s).
    pub horizon: f64,
    /// Whether the run is over.
    pub done: bool,
    /// True if the simulated drone itself diverged (a state non-finite or beyond 10⁵, or
    /// |φ| or |θ| beyond 90°: it flipped).
    pub plant_diverged: bool,
    /// Peak inputs and angles of the drone.
    pub peaks: Peaks,
    /// Where Θ̂(0) came from, in words ([`theta0_note`]): "0.5 × truth, the paper's choice"
    /// for the paper's start, which is built from the true drone.
    pub theta0: String,
    /// One entry per enabled case.
    pub cases: Vec<CaseReport>,
}

/// Where a scenario's Θ̂(0) comes from, in words, so that a start built from the true drone
/// is never mistaken for a user's prior: `initial_estimate.scale` is a multiple of the truth
/// (0.5 is the paper's choice), `values` is given by hand, `physical` is a prior.
pub fn theta0_note(e: &crate::scenario::InitialEstimate) -> String {
    use crate::scenario::InitialEstimate;
    match e {
        InitialEstimate::Scale(s) if *s == 0.5 => "0.5 × truth, the paper's choice".to_string(),
        InitialEstimate::Scale(s) => format!("{s} × truth (built from the true drone)"),
        InitialEstimate::Values(_) => "given as values".to_string(),
        InitialEstimate::Physical(_) => {
            "the prior (physical quantities), not the drone".to_string()
        }
    }
}

impl Report {
    /// Tables II/III and the extra metrics of `sim` at its current time.
    pub fn of(sim: &Simulation) -> Self {
        let theta = sim.theta_true();
        let s = sim.effective_scenario();
        let switch_at = s.reference.switch.as_ref().map(|sw| sw.at);
        let alarms = |i: usize| {
            s.alarm.enabled.then(|| {
                let times = &sim.history().cases[i].alarms;
                AlarmSummary::new(times, s.alarm.start, switch_at, sim.time())
            })
        };
        Self {
            time: sim.time(),
            horizon: sim.steps_total() as f64 * sim.effective_scenario().dt,
            done: sim.done(),
            plant_diverged: sim.plant_failure().is_some(),
            peaks: sim.peaks(),
            theta0: theta0_note(&sim.scenario().initial_estimate),
            cases: sim
                .cases()
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let mut r = CaseReport::new(
                        c.estimator.info(),
                        theta,
                        &c.estimator.theta_hat(),
                        &c.metrics,
                        c.divergence.as_ref(),
                    );
                    r.excitation = c.monitor.last().cloned();
                    r.held = s.cases.held(r.case);
                    r.prior_sd = s.cases.prior_sd(r.case, &s.theta0());
                    r.theta_sd = c.estimator.theta_sd();
                    r.disturbance = c.estimator.disturbance();
                    r.motor_lag = c.estimator.motor_lag();
                    r.latency = c.estimator.latency();
                    let gain = c.estimator.update_law().map(|(g, _)| g);
                    r.factorization_failures = gain.map_or(0, |g| g.factorization_failures());
                    r.covariance_resets = gain.map_or(0, |g| g.covariance_resets());
                    r.stability_projections = gain.map_or(0, |g| g.stability_projections());
                    r.estimates_held_at = c.held_at;
                    r.alarm = alarms(i);
                    r.forecast = c.forecaster.as_ref().map(|f| f.report());
                    r.diagnostics = diagnostics(sim, i);
                    r
                })
                .collect(),
        }
    }
}

/// The verdict on case `i`'s model once `sim` is done: its output error y − w (y − ŷ, the
/// measurement it predicts, with a latency estimated) over the samples at t ≥ the second
/// half's start, against the noise σ the estimators assume (positions and angles); none for
/// a diverged case or a run not done. A model corrected by its measurements (Case 1's
/// disturbance observer) is flagged as not assessed ([`Diagnostics::corrected_by_measurements`]).
fn diagnostics(sim: &Simulation, i: usize) -> Option<Diagnostics> {
    let c = &sim.cases()[i];
    if !sim.done() || c.divergence.is_some() {
        return None;
    }
    let corrected = c.estimator.corrected_by_measurements();
    let h = sim.history();
    let from = h.t.iter().position(|&t| t >= sim.late_start())?;
    let c = &h.cases[i];
    let w = if c.predicted[0].is_empty() {
        &c.w
    } else {
        &c.predicted
    };
    let n = h.t.len().min(w[0].len());
    let e: [Vec<f64>; N] =
        core::array::from_fn(|k| (from..n).map(|j| h.y[k][j] - w[k][j]).collect());
    let (sigma, _) = sim.effective_scenario().noise.assumed_std();
    let mut d = crate::monitor::diagnostics::diagnose(&h.t[from..n], &e, &sigma)?;
    if corrected {
        d.corrected_by_measurements();
    }
    Some(d)
}

impl Report {
    /// Adds the Cramér–Rao bound of the run to every case (its own sensor set) and each
    /// estimate's error in units of it.
    pub fn add_crlb(&mut self, crlb: &CramerRaoBound) {
        for c in self.cases.iter_mut() {
            let b = BoundColumns::of(crlb, c.case, &c.theta_true, &c.theta_hat, &c.held);
            c.crlb_pct = Some(b.crlb_pct);
            c.efficiency = Some(b.efficiency);
            if let Some(sd) = &c.prior_sd {
                let post = crlb.posterior_for_case(b.measures_velocity, &c.held, sd);
                c.posterior_pct = Some(post.pct(&c.theta_true));
                c.efficiency_posterior = Some(post.in_sigmas(&c.theta_hat, &c.theta_true));
            }
        }
    }
}

impl Report {
    /// Refines the estimate of every case with a Gauss–Newton law by the batch fit over the
    /// run's measurements `meas` ([`crate::analysis::refine`], from the case's final Θ̂; a
    /// diverged case gets a note instead), and with the bound `crlb` the refined estimate's
    /// error in units of it (as [`Report::add_crlb`] for the recursive one).
    pub fn add_refined(
        &mut self,
        meas: &Measurements,
        crlb: Option<&CramerRaoBound>,
        settings: &RefineSettings,
    ) {
        let configs = meas.scenario().cases.all();
        // The Gauss–Newton cases that did not diverge, refined together (cases posing the
        // same batch problem share one fit); a diverged one gets a note.
        let mut todo: Vec<(usize, &dyn CaseConfig)> = Vec::new();
        for (i, c) in self.cases.iter_mut().enumerate() {
            let Some(cfg) = configs.iter().find(|k| k.info().number == c.case) else {
                continue;
            };
            if cfg.gauss_newton().is_none() {
                continue;
            }
            if c.diverged {
                let r =
                    Refined::not_started(&c.theta_hat, &c.theta_true, "the case diverged".into());
                c.refined = Some(r);
            } else {
                todo.push((i, *cfg));
            }
        }
        let cases: Vec<(&dyn CaseConfig, Theta)> = todo
            .iter()
            .map(|&(i, cfg)| (cfg, self.cases[i].theta_hat))
            .collect();
        let fits = refine_cases(meas, &cases, settings);
        for (&(i, _), r) in todo.iter().zip(fits) {
            self.cases[i].refined = Some(r);
        }
        for c in self.cases.iter_mut() {
            let Some(r) = c.refined.as_mut() else {
                continue;
            };
            r.theta_err_pct = theta_error_pct(&c.theta_true, &r.theta_hat);
            r.efficiency = crlb.map(|b| {
                BoundColumns::of(b, c.case, &c.theta_true, &r.theta_hat, &c.held).efficiency
            });
        }
    }
}

/// The bound's two columns of Table II for one case: σ_k in % (as Table II) for the case's
/// own sensors, and |θ̂_k − θ_k|/σ_k; `None` where θ_k is not identifiable from the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoundColumns {
    /// Case number.
    pub case: u8,
    /// Whether the case's sensors include q̇ (then the bound is the full state's).
    pub measures_velocity: bool,
    /// The parameters the case holds (their σ `None`).
    pub held: [bool; P],
    /// σ_k in % of |θ_k| (100·σ_k where θ_k = 0).
    pub crlb_pct: [Option<f64>; P],
    /// |θ̂_k − θ_k| / σ_k.
    pub efficiency: [Option<f64>; P],
}

impl BoundColumns {
    /// The columns of case `case` with estimate `theta_hat` of `theta_true`, the case holding
    /// the parameters `held` (the bound is then the others' given those).
    pub fn of(
        crlb: &CramerRaoBound,
        case: u8,
        theta_true: &Theta,
        theta_hat: &Theta,
        held: &[bool; P],
    ) -> Self {
        let measures_velocity = case_info(case).is_some_and(|i| i.measures_velocity);
        let b = crlb.for_case_given(measures_velocity, held);
        Self {
            case,
            measures_velocity,
            held: *held,
            crlb_pct: b.pct(theta_true),
            efficiency: b.in_sigmas(theta_hat, theta_true),
        }
    }
}

/// JSON document of a run: the scenario and the report.
#[derive(Serialize)]
pub struct RunDocument<'a> {
    /// The scenario that produced it.
    pub scenario: &'a Scenario,
    /// The report, its fields (`cases`, `peaks`, `time`, …) at the top level as the CLI's
    /// `--json` contract wants.
    #[serde(flatten)]
    pub report: &'a Report,
    /// How each case tracked the drone's parameter changes (only with `plant.events`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tracking: Option<Vec<crate::analysis::tracking::EventTracking>>,
    /// Every intent-change alarm in time order (only with `alarm.enabled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alarms: Option<Vec<Alarm>>,
}

/// One intent-change alarm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Alarm {
    /// Time (s).
    pub time: f64,
    /// The case whose output error raised it.
    pub case: u8,
}

/// Every alarm of `sim`'s cases in time order (then by case).
pub fn alarms(sim: &Simulation) -> Vec<Alarm> {
    let mut out: Vec<Alarm> = sim
        .case_numbers()
        .iter()
        .zip(&sim.history().cases)
        .flat_map(|(&case, h)| h.alarms.iter().map(move |&time| Alarm { time, case }))
        .collect();
    out.sort_by(|a, b| a.time.total_cmp(&b.time).then(a.case.cmp(&b.case)));
    out
}
