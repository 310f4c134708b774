//! Statistics across seeds (`cloe sweep`): one scenario run for N seeds in parallel threads,
//! reporting the mean, spread and worst seed of every Table II/III figure. Native: it
//! compiles for wasm32, where threads are unavailable; the page runs its sweep in a Web
//! Worker instead.

use crate::analysis::report::{CaseReport, Report};
use crate::error::ConfigError;
use crate::model::quadcopter::P;
use crate::monitor::alarm::{AlarmSummary, AlarmSweep};
use crate::scenario::{MAX_SEED, Scenario};
use crate::sim::simulation::Simulation;
use serde::Serialize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Mean, median, sample standard deviation, extremes and the seed of the largest value of a
/// figure (for |θ̃|/σ, an efficient unbiased estimator has mean 0.798 and median 0.674).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stat {
    /// Mean over the seeds.
    pub mean: f64,
    /// Median over the seeds (the upper median, element n/2 of the sorted values, as the
    /// family's).
    pub median: f64,
    /// Sample standard deviation (0 for one seed).
    pub sd: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Seed that gave the largest value.
    pub worst_seed: u64,
}

impl Stat {
    fn of(values: &[(u64, f64)]) -> Self {
        let n = values.len() as f64;
        let mean = values.iter().map(|v| v.1).sum::<f64>() / n;
        let var = if values.len() > 1 {
            values.iter().map(|v| (v.1 - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        let (mut min, mut max, mut worst_seed) = (f64::INFINITY, f64::NEG_INFINITY, 0);
        for &(seed, v) in values {
            min = min.min(v);
            if v > max {
                max = v;
                worst_seed = seed;
            }
        }
        let mut sorted: Vec<f64> = values.iter().map(|v| v.1).collect();
        sorted.sort_by(f64::total_cmp);
        Self {
            mean,
            median: sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN),
            sd: var.sqrt(),
            min,
            max,
            worst_seed,
        }
    }
}

/// Statistics of one case over the seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaseSweep {
    /// Case number.
    pub case: u8,
    /// Seeds run.
    pub seeds: usize,
    /// Seeds where this case diverged (their figures are left out of the statistics).
    pub diverged_seeds: Vec<u64>,
    /// |Θ̃_k| in % (Table II), per parameter.
    pub theta_err_pct: Vec<Stat>,
    /// The parameters the case holds at the prior (θ9 = g when it knows gravity: no bound, no
    /// efficiency); only present when one is.
    #[serde(skip_serializing_if = "crate::analysis::report::none_held")]
    pub held: [bool; P],
    /// Θ̂_k, per parameter.
    pub theta_hat: Vec<Stat>,
    /// Table III, per coordinate.
    pub mean_abs_error: Vec<Stat>,
    /// RMS(w − q_true), per coordinate.
    pub rms_error_vs_truth: Vec<Stat>,
    /// With the bound (`cloe sweep --crlb`): the Cramér–Rao bound of the run for this case's
    /// sensors (1 σ, % as Table II; the same for every seed, which changes only the noise
    /// draw), per parameter (`null`: not identifiable).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crlb_pct: Option<[Option<f64>; P]>,
    /// With the bound: |Θ̃_k|/σ_k over the seeds (`null` where not identifiable).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<Vec<Option<Stat>>>,
    /// Intent-change alarms across the seeds (every seed, also diverged ones; with
    /// `alarm.enabled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alarm: Option<AlarmSweep>,
}

/// Result of a sweep.
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    /// The seeds.
    pub seeds: Vec<u64>,
    /// One entry per enabled case.
    pub cases: Vec<CaseSweep>,
}

/// Runs `scenario` for each seed of `seeds` on `threads` threads; `progress(done, total)` is
/// called after each run.
pub fn sweep(
    scenario: &Scenario,
    seeds: &[u64],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Sweep, ConfigError> {
    sweep_inner(scenario, seeds, threads, progress, None)
}

/// As [`sweep`], with the Cramér–Rao bound of the run (computed once: the seed changes only
/// the noise draw) and each seed's |Θ̃_k|/σ_k.
pub fn sweep_with_crlb(
    scenario: &Scenario,
    seeds: &[u64],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Sweep, ConfigError> {
    let bound = crate::analysis::crlb::CramerRaoBound::of(scenario)?;
    sweep_inner(scenario, seeds, threads, progress, Some(&bound))
}

fn sweep_inner(
    scenario: &Scenario,
    seeds: &[u64],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    bound: Option<&crate::analysis::crlb::CramerRaoBound>,
) -> Result<Sweep, ConfigError> {
    scenario.validate()?;
    if let Some(&s) = seeds.iter().find(|&&s| s > MAX_SEED) {
        return Err(ConfigError::invalid(
            "seed",
            format!("must be an integer in [0, {MAX_SEED}], got {s}"),
        ));
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<(u64, Report)>> = Mutex::new(Vec::with_capacity(seeds.len()));
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, seeds.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&seed) = seeds.get(i) else { break };
                    let mut s = scenario.clone();
                    s.seed = seed;
                    let mut sim = Simulation::new(s).expect("validated scenario");
                    sim.run_to_end();
                    let mut r = Report::of(&sim);
                    if let Some(b) = bound {
                        r.add_crlb(b);
                    }
                    results.lock().unwrap().push((seed, r));
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, seeds.len());
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    Ok(aggregate(&results))
}

/// Statistics of the reports of one scenario over several seeds (`(seed, report)`, in the
/// order they are to be listed; every report with the same cases).
pub fn aggregate(results: &[(u64, Report)]) -> Sweep {
    let ncases = results.first().map_or(0, |r| r.1.cases.len());
    let cases = (0..ncases)
        .map(|c| {
            let ok: Vec<(u64, &CaseReport)> = results
                .iter()
                .filter(|r| !r.1.cases[c].diverged)
                .map(|r| (r.0, &r.1.cases[c]))
                .collect();
            let stats = |f: &dyn Fn(&CaseReport, usize) -> f64, n: usize| -> Vec<Stat> {
                (0..n)
                    .map(|k| Stat::of(&ok.iter().map(|(s, r)| (*s, f(r, k))).collect::<Vec<_>>()))
                    .collect()
            };
            CaseSweep {
                case: results[0].1.cases[c].case,
                seeds: results.len(),
                diverged_seeds: results
                    .iter()
                    .filter(|r| r.1.cases[c].diverged)
                    .map(|r| r.0)
                    .collect(),
                theta_err_pct: stats(&|r, k| r.theta_err_pct[k], 9),
                held: results[0].1.cases[c].held,
                theta_hat: stats(&|r, k| r.theta_hat[k], 9),
                mean_abs_error: stats(&|r, k| r.mean_abs_error[k], 6),
                rms_error_vs_truth: stats(&|r, k| r.rms_error_vs_truth[k], 6),
                crlb_pct: results[0].1.cases[c].crlb_pct,
                efficiency: results[0].1.cases[c].efficiency.map(|_| {
                    (0..P)
                        .map(|k| {
                            let v: Vec<(u64, f64)> = ok
                                .iter()
                                .filter_map(|(s, r)| {
                                    r.efficiency.and_then(|e| e[k]).map(|e| (*s, e))
                                })
                                .collect();
                            (!v.is_empty()).then(|| Stat::of(&v))
                        })
                        .collect()
                }),
                alarm: results[0].1.cases[c].alarm.as_ref().map(|_| {
                    let runs: Vec<(u64, &AlarmSummary)> = results
                        .iter()
                        .filter_map(|r| r.1.cases[c].alarm.as_ref().map(|a| (r.0, a)))
                        .collect();
                    AlarmSweep::of(&runs)
                }),
            }
        })
        .collect();
    Sweep {
        seeds: results.iter().map(|r| r.0).collect(),
        cases,
    }
}
