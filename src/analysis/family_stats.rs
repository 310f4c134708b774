//! A drone family's statistics: per case the spread (median, mean, worst) of each figure over
//! the runs, read against an efficient estimator's, and every run's own record.

use crate::analysis::report::Report;
use crate::model::quadcopter::P;
use serde::Serialize;

/// The median of |θ̃|/σ for an efficient unbiased estimator: that of |Z|, Z standard normal
/// (Φ⁻¹(0.75)).
pub const EFFICIENT_MEDIAN: f64 = 0.674_489_75;

/// The mean of |θ̃|/σ for an efficient unbiased estimator: E|Z| = √(2/π).
pub const EFFICIENT_MEAN: f64 = 0.797_884_56;

/// A bound (1 σ, % of |θ_k|) below which a run is said to determine a parameter
/// ([`CaseFamily::efficiency_determined`], [`well_determined`]); above it the prior (off by up
/// to 2×, σ ≈ 50 %) still weighs, and an estimate is pulled toward it, not held to the bound.
pub const WELL_DETERMINED_PCT: f64 = 5.0;

/// The bound (1 σ, absolute) below which a run determines θ8 = (Ixx − Iyy)/Izz.
pub const WELL_DETERMINED_THETA8: f64 = 0.05;

/// Whether a run whose bound on θ_k is `bound_pct` (1 σ in % as Table II: of |θ_k|, or 100·σ
/// where θ_k = 0) determines θ_k: below [`WELL_DETERMINED_PCT`] % of |θ_k|, and for θ8 below
/// [`WELL_DETERMINED_THETA8`] absolute. θ8 of a near-symmetric drone is near 0, so a bound in
/// % of it says nothing of whether the data determine it; its prior's σ is relative to the
/// sum of its two terms' magnitudes, (Ixx + Iyy)/Izz ≈ 1 ([`crate::model::quadcopter::
/// prior_scale`]), and 0.05 absolute is 5 % of that (on the paper's drone, where θ8 = 0, the
/// same as 5 % of Table II's 100·absolute).
pub fn well_determined(
    k: usize,
    bound_pct: f64,
    theta_true: &crate::model::quadcopter::Theta,
) -> bool {
    if k != 7 {
        return bound_pct < WELL_DETERMINED_PCT;
    }
    bound_pct / 100.0 * crate::monitor::metrics::table2_scale(theta_true[k])
        < WELL_DETERMINED_THETA8
}

/// Median, mean and worst of one figure over the family's runs. For |θ̃|/σ read them against
/// an efficient unbiased estimator's: |θ̃|/σ is then the absolute value of a standard normal,
/// of median [`EFFICIENT_MEDIAN`] and mean [`EFFICIENT_MEAN`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// Median over the runs that did not diverge (`null` if all did): the upper median
    /// (element n/2 of the sorted values).
    pub median: Option<f64>,
    /// Mean over the same runs.
    pub mean: Option<f64>,
    /// Largest value.
    pub worst: Option<f64>,
    /// (member, seed) of the largest value.
    pub worst_run: Option<(usize, u64)>,
}

impl Spread {
    fn of(values: &[((usize, u64), f64)]) -> Self {
        let mut v: Vec<f64> = values.iter().map(|x| x.1).collect();
        v.sort_by(f64::total_cmp);
        let worst = values.iter().max_by(|a, b| a.1.total_cmp(&b.1));
        Self {
            median: (!v.is_empty()).then(|| v[v.len() / 2]),
            mean: (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64),
            worst: worst.map(|w| w.1),
            worst_run: worst.map(|w| w.0),
        }
    }
}

/// Per component (parameter or coordinate), the spread of `f(report)[k]` over `runs`
/// (`None` values left out).
fn spreads<const K: usize>(
    runs: &[&((usize, u64), Report)],
    f: impl Fn(&Report) -> [Option<f64>; K],
) -> Vec<Spread> {
    (0..K)
        .map(|k| {
            let v: Vec<_> = runs
                .iter()
                .filter_map(|r| f(&r.1)[k].map(|x| (r.0, x)))
                .collect();
            Spread::of(&v)
        })
        .collect()
}

/// The family's statistics for one case.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaseFamily {
    /// Case number.
    pub case: u8,
    /// Runs (members × seeds).
    pub runs: usize,
    /// (member, seed) of the runs where this case diverged (left out of the statistics).
    pub diverged: Vec<(usize, u64)>,
    /// The time each of those runs diverged at (s), in the order of `diverged`.
    pub diverged_at: Vec<f64>,
    /// (member, seed) of the runs, of those that did not diverge, whose model the diagnostics
    /// found not to explain the data ([`crate::monitor::diagnostics`]).
    pub flagged: Vec<(usize, u64)>,
    /// |Θ̃_k| in % (Table II's measure), per parameter.
    pub theta_err_pct: Vec<Spread>,
    /// The parameters the case holds at the prior (θ9 = g when it knows gravity; its bound
    /// and efficiency are then absent and the others' are given it); only present when one is.
    #[serde(skip_serializing_if = "crate::analysis::report::none_held")]
    pub held: [bool; P],
    /// With `--crlb`: the Cramér–Rao bound of each run for this case's sensors (1 σ, % as
    /// Table II), per parameter, over the runs where it is identifiable.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crlb_pct: Option<Vec<Spread>>,
    /// With `--crlb`: |Θ̃_k|/σ_k, per parameter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<Vec<Spread>>,
    /// With `--crlb`: |Θ̃_k|/σ_k over the runs whose bound determines θ_k
    /// ([`well_determined`]: σ_k below 5 % of |θ_k|, θ8's below 0.05), so that a run whose
    /// flight does not excite θ_k does not count against the estimator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency_determined: Option<Vec<Spread>>,
    /// With `--crlb`, for a case with a prior covariance: the posterior (van Trees) bound of
    /// each run (1 σ, %; [`crate::analysis::report::CaseReport::posterior_pct`]), per parameter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub posterior_pct: Option<Vec<Spread>>,
    /// With `--crlb`, for a case with a prior: |Θ̃_k|/σ_k of the posterior bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency_posterior: Option<Vec<Spread>>,
    /// Runs whose update law could not factorize its covariance at some step (the count of
    /// such steps is in each run's `factorization_failures`).
    pub factorization_failed: Vec<(usize, u64)>,
    /// Runs whose Gauss–Newton law reset its covariance (`covariance_reset`), with how many
    /// times: ((drone, seed), resets).
    pub covariance_reset: Vec<((usize, u64), u64)>,
    /// Runs in which the law's stability projection acted (`stability_projection`), with on
    /// how many steps: ((drone, seed), steps).
    pub stability_projected: Vec<((usize, u64), u64)>,
    /// RMS(w − q_true)/RMS(y − q_true) per coordinate (< 1: the inferred trajectory is closer
    /// to the truth than the sensors), over the runs where the coordinate is noisy.
    pub noise_attenuation: Vec<Spread>,
    /// The same ratio over the second half of each run (samples at t ≥ horizon/2, the
    /// report's `noise_attenuation_late`), past the initial transient.
    pub noise_attenuation_late: Vec<Spread>,
}

/// One run of a family: its drone and seed, and per case what it estimated.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunRecord {
    /// Index of the drone in `members`.
    pub member: usize,
    /// Noise seed.
    pub seed: u64,
    /// The run's scenario seed, its own realization of the noise ([`Member::noise_seed`]):
    /// `cloe run` with the drone's scenario and this seed flies the run again.
    ///
    /// [`Member::noise_seed`]: crate::analysis::family::Member::noise_seed
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_seed: Option<u64>,
    /// Whether the simulated drone diverged.
    pub drone_diverged: bool,
    /// Per enabled case.
    pub cases: Vec<RunCase>,
}

/// One case of one run ([`RunRecord`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunCase {
    /// Case number.
    pub case: u8,
    /// Whether it diverged (its Θ̂ is then where it stopped).
    pub diverged: bool,
    /// Θ̂ at the end.
    pub theta_hat: crate::model::quadcopter::Theta,
    /// |Θ̃_k| in % (Table II's measure).
    pub theta_err_pct: crate::model::quadcopter::Theta,
    /// The 1-σ the case states for Θ̂ (θ's units), where its law has a covariance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theta_sd: Option<crate::model::quadcopter::Theta>,
    /// The Cramér–Rao bound (1 σ, %), with `--crlb`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crlb_pct: Option<[Option<f64>; P]>,
    /// |Θ̃_k|/σ_k, with `--crlb`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<[Option<f64>; P]>,
    /// The posterior bound (1 σ, %), with `--crlb` for a case with a prior.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub posterior_pct: Option<[Option<f64>; P]>,
    /// Whether the diagnostics found its model adequate (`null`: diverged).
    pub adequate: Option<bool>,
    /// The disturbance it estimated beside Θ̂, with `gauss_newton.disturbance`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<crate::estimator::contract::DisturbanceEstimate>,
    /// The motor lag it estimated beside Θ̂, with `gauss_newton.motor_lag`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_lag: Option<crate::estimator::contract::MotorLagEstimate>,
    /// The sensor latency it estimated beside Θ̂, with `gauss_newton.latency`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency: Option<crate::estimator::contract::LatencyEstimate>,
    /// RMS(w − q_true) per coordinate (m, rad) of its inferred trajectory (the model's w, or
    /// a Kalman filter's estimate).
    pub rms_error_vs_truth: [f64; crate::model::quadcopter::N],
    /// The same for the refined model's trajectory, with `--refine`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refined_rms_error_vs_truth: Option<[f64; crate::model::quadcopter::N]>,
    /// The refined Θ̂, with `--refine`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refined_theta_hat: Option<crate::model::quadcopter::Theta>,
    /// The refined Θ̂'s own σ (√diag of the inverse normal matrix, in Θ's units), with
    /// `--refine`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refined_sd: Option<[Option<f64>; P]>,
    /// The refined |Θ̃_k|/σ_k (σ the Cramér–Rao bound), with `--refine --crlb`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refined_efficiency: Option<[Option<f64>; P]>,
}

impl RunRecord {
    /// The record of run `id` (drone index, seed), flown with the scenario seed `noise_seed`,
    /// from its report.
    pub fn of(id: (usize, u64), noise_seed: Option<u64>, r: &Report) -> Self {
        Self {
            member: id.0,
            seed: id.1,
            noise_seed,
            drone_diverged: r.plant_diverged,
            cases: r
                .cases
                .iter()
                .map(|c| RunCase {
                    case: c.case,
                    diverged: c.diverged,
                    theta_hat: c.theta_hat,
                    theta_err_pct: c.theta_err_pct,
                    theta_sd: c.theta_sd,
                    crlb_pct: c.crlb_pct,
                    efficiency: c.efficiency,
                    posterior_pct: c.posterior_pct,
                    adequate: c.diagnostics.as_ref().map(|d| d.adequate),
                    disturbance: c.disturbance,
                    motor_lag: c.motor_lag,
                    latency: c.latency,
                    rms_error_vs_truth: c.rms_error_vs_truth,
                    refined_rms_error_vs_truth: c
                        .refined
                        .as_ref()
                        .and_then(|f| f.rms_error_vs_truth),
                    refined_theta_hat: c.refined.as_ref().map(|f| f.theta_hat),
                    refined_sd: c.refined.as_ref().map(|f| f.sd),
                    refined_efficiency: c.refined.as_ref().and_then(|f| f.efficiency),
                })
                .collect(),
        }
    }
}

/// Per case, the family's statistics from its runs (`results`: ((member index, seed), report),
/// in job order; `crlb`: whether the reports carry the bound). With no run, no case.
pub fn case_statistics(results: &[((usize, u64), Report)], crlb: bool) -> Vec<CaseFamily> {
    let ncases = results.first().map_or(0, |r| r.1.cases.len());
    (0..ncases)
        .map(|c| {
            let ok: Vec<_> = results.iter().filter(|r| !r.1.cases[c].diverged).collect();
            // The posterior bound exists for a case with a prior covariance.
            let posterior = crlb && results[0].1.cases[c].prior_sd.is_some();
            CaseFamily {
                case: results[0].1.cases[c].case,
                runs: results.len(),
                diverged: results
                    .iter()
                    .filter(|r| r.1.cases[c].diverged)
                    .map(|r| r.0)
                    .collect(),
                diverged_at: results
                    .iter()
                    .filter(|r| r.1.cases[c].diverged)
                    .map(|r| {
                        r.1.cases[c]
                            .divergence
                            .as_ref()
                            .map_or(f64::NAN, |d| d.time)
                    })
                    .collect(),
                flagged: ok
                    .iter()
                    .filter(|r| {
                        r.1.cases[c]
                            .diagnostics
                            .as_ref()
                            .is_some_and(|d| !d.adequate)
                    })
                    .map(|r| r.0)
                    .collect(),
                theta_err_pct: spreads(&ok, |r| r.cases[c].theta_err_pct.map(Some)),
                held: results[0].1.cases[c].held,
                crlb_pct: crlb.then(|| spreads(&ok, |r| r.cases[c].crlb_pct.unwrap_or([None; P]))),
                efficiency: crlb
                    .then(|| spreads(&ok, |r| r.cases[c].efficiency.unwrap_or([None; P]))),
                efficiency_determined: crlb
                    .then(|| spreads::<P>(&ok, |r| determined_efficiency(&r.cases[c]))),
                posterior_pct: posterior
                    .then(|| spreads(&ok, |r| r.cases[c].posterior_pct.unwrap_or([None; P]))),
                efficiency_posterior: posterior.then(|| {
                    spreads(&ok, |r| {
                        r.cases[c].efficiency_posterior.unwrap_or([None; P])
                    })
                }),
                factorization_failed: results
                    .iter()
                    .filter(|r| r.1.cases[c].factorization_failures > 0)
                    .map(|r| r.0)
                    .collect(),
                covariance_reset: results
                    .iter()
                    .filter(|r| r.1.cases[c].covariance_resets > 0)
                    .map(|r| (r.0, r.1.cases[c].covariance_resets))
                    .collect(),
                stability_projected: results
                    .iter()
                    .filter(|r| r.1.cases[c].stability_projections > 0)
                    .map(|r| (r.0, r.1.cases[c].stability_projections))
                    .collect(),
                noise_attenuation: spreads(&ok, |r| r.cases[c].noise_attenuation),
                noise_attenuation_late: spreads(&ok, |r| r.cases[c].noise_attenuation_late),
            }
        })
        .collect()
}

/// A case's |Θ̃_k|/σ_k where its run determines θ_k ([`well_determined`]), else `None`.
fn determined_efficiency(c: &crate::analysis::report::CaseReport) -> [Option<f64>; P] {
    let (e, b) = (c.efficiency, c.crlb_pct);
    core::array::from_fn(|k| match (e.and_then(|e| e[k]), b.and_then(|b| b[k])) {
        (Some(e), Some(b)) if well_determined(k, b, &c.theta_true) => Some(e),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::well_determined;
    use crate::model::quadcopter::THETA_PAPER;

    #[test]
    fn theta8_is_determined_by_an_absolute_bound() {
        // θ1…θ7, θ9: 5 % of |θ_k|.
        assert!(well_determined(0, 4.99, &THETA_PAPER));
        assert!(!well_determined(0, 5.01, &THETA_PAPER));
        // The paper's θ8 = 0: the bound is 100·σ, so 5 means σ = 0.05.
        assert!(well_determined(7, 4.99, &THETA_PAPER));
        assert!(!well_determined(7, 5.01, &THETA_PAPER));
        // θ8 = 0.01: a bound of 100 % of it is σ = 0.01, well below 0.05.
        let mut t = THETA_PAPER;
        t[7] = 0.01;
        assert!(well_determined(7, 100.0, &t));
        assert!(!well_determined(7, 501.0, &t));
    }
}
