//! A drone family with the batch refine (`cloe family --refine`): each run as
//! [`crate::analysis::family::run`]'s, then every case with a Gauss–Newton law refined
//! ([`crate::analysis::refine`]); the refined estimates get the same statistics as the
//! recursive ones — [`family::aggregate`] of the runs' reports with each case's Θ̂, |Θ̃| % and
//! |Θ̃|/σ replaced by the refined ones — under each case's `refined` in the JSON.

use crate::analysis::crlb::CramerRaoBound;
use crate::analysis::family::{self, Family, Member, Spread};
use crate::analysis::refine::{Measurements, RefineSettings};
use crate::analysis::report::Report;
use crate::error::ConfigError;
use serde::Serialize;

/// The refined estimates' statistics of one case over the family's runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RefinedFamily {
    /// Case number.
    pub case: u8,
    /// Runs refined (those where the case did not diverge).
    pub refined: usize,
    /// Of those, the fits that converged.
    pub converged: usize,
    /// (member, seed) of the fits that did not converge (their last accepted Θ̂ is counted).
    pub not_converged: Vec<(usize, u64)>,
    /// Median and largest number of trial steps.
    pub iterations: (usize, usize),
    /// |Θ̃_k| in % of the refined Θ̂, per parameter.
    pub theta_err_pct: Vec<Spread>,
    /// With `--crlb`: the refined |Θ̃_k|/σ_k, per parameter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<Vec<Spread>>,
    /// With `--crlb`: the same over the runs whose bound determines θ_k
    /// ([`family::well_determined`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency_determined: Option<Vec<Spread>>,
    /// The smoothed trajectory's RMS(w − q_true)/RMS(y − q_true) per coordinate (the refined
    /// model's trajectory, [`crate::analysis::refine::Refined::rms_error_vs_truth`]), as the
    /// case's `noise_attenuation`.
    pub noise_attenuation: Vec<Spread>,
    /// (member, seed) of the runs whose refined model the diagnostics find inadequate
    /// ([`crate::analysis::refine::Refined::diagnostics`]), as the case's `flagged`.
    pub flagged: Vec<(usize, u64)>,
}

/// `report` with each refined case's Θ̂, |Θ̃| %, |Θ̃|/σ and trajectory errors replaced by its
/// refined ones.
fn swapped(report: &Report) -> Report {
    let mut r = report.clone();
    for c in r.cases.iter_mut() {
        if let Some(f) = &c.refined {
            c.theta_hat = f.theta_hat;
            c.theta_err_pct = f.theta_err_pct;
            if c.efficiency.is_some() {
                c.efficiency = f.efficiency;
            }
            c.diagnostics = f.diagnostics.clone();
            if let Some(rms) = f.rms_error_vs_truth {
                c.rms_error_vs_truth = rms;
                c.noise_attenuation = core::array::from_fn(|i| {
                    (c.rms_noise[i] > 0.0).then(|| rms[i] / c.rms_noise[i])
                });
            }
        }
    }
    r
}

/// The refined statistics of every case that has refined runs, from the runs' reports
/// (`results` as [`family::aggregate`] takes them).
pub fn aggregate_refined(
    members: &[Member],
    seeds: &[u64],
    results: &[((usize, u64), Report)],
    crlb: bool,
) -> Vec<RefinedFamily> {
    let swapped: Vec<_> = results.iter().map(|(id, r)| (*id, swapped(r))).collect();
    let stats = family::aggregate(members, seeds, &swapped, crlb);
    stats
        .cases
        .into_iter()
        .enumerate()
        .filter_map(|(c, st)| {
            let fits: Vec<_> = results
                .iter()
                .filter(|r| !r.1.cases[c].diverged)
                .filter_map(|r| r.1.cases[c].refined.as_ref().map(|f| (r.0, f)))
                .collect();
            if fits.is_empty() {
                return None;
            }
            let mut it: Vec<usize> = fits.iter().map(|f| f.1.iterations).collect();
            it.sort_unstable();
            let not_converged: Vec<_> = fits
                .iter()
                .filter(|f| !f.1.converged)
                .map(|f| f.0)
                .collect();
            Some(RefinedFamily {
                case: st.case,
                refined: fits.len(),
                converged: fits.len() - not_converged.len(),
                not_converged,
                iterations: (it[it.len() / 2], it[it.len() - 1]),
                theta_err_pct: st.theta_err_pct,
                efficiency: st.efficiency,
                efficiency_determined: st.efficiency_determined,
                noise_attenuation: st.noise_attenuation,
                flagged: st.flagged,
            })
        })
        .collect()
}

/// CPU time (s) of a family's runs and of their refines (the drone flown again included).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timing {
    /// The runs ([`family::run_one`]).
    pub runs_s: f64,
    /// Their refines.
    pub refine_s: f64,
}

/// One run of the family refined: [`family::run_one`], then [`Report::add_refined`] over the
/// run's measurements (none if the drone diverged); with the time each took.
pub fn run_one_refined(
    adapted: &crate::scenario::Scenario,
    noise_seed: u64,
    bound: Option<&CramerRaoBound>,
    settings: &RefineSettings,
) -> (Report, Timing) {
    let t0 = std::time::Instant::now();
    let mut r = family::run_one(adapted, noise_seed, bound);
    let runs_s = t0.elapsed().as_secs_f64();
    if !r.plant_diverged {
        let mut s = adapted.clone();
        s.seed = noise_seed;
        if let Ok(meas) = Measurements::fly(&s) {
            r.add_refined(&meas, bound, settings);
        }
    }
    let refine_s = t0.elapsed().as_secs_f64() - runs_s;
    (r, Timing { runs_s, refine_s })
}

/// As [`family::run`], each run refined ([`run_one_refined`]): the family's statistics, the
/// refined ones per case, and the CPU time of the runs and of the refines.
pub fn run(
    base: &crate::scenario::Scenario,
    members: &[Member],
    seeds: &[u64],
    threads: usize,
    crlb: bool,
    settings: &RefineSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Family, Vec<RefinedFamily>, Timing), ConfigError> {
    let scenarios = family::prepare(base, members)?;
    let jobs: Vec<_> = members
        .iter()
        .enumerate()
        .flat_map(|(pos, m)| seeds.iter().map(move |&seed| ((m.index, seed), pos)))
        .collect();
    let total = jobs.len() + if crlb { members.len() } else { 0 };
    let bounds: Option<Vec<Option<CramerRaoBound>>> = crlb.then(|| {
        family::parallel(&scenarios, threads, &|d, _| progress(d, total), |s| {
            CramerRaoBound::of(s).ok()
        })
        .into_iter()
        .map(|(_, b)| b)
        .collect()
    });
    let first = if crlb { members.len() } else { 0 };
    let on_run = |d: usize, _: usize| progress(first + d, total);
    let mut timing = Timing::default();
    let results: Vec<((usize, u64), Report)> =
        family::parallel(&jobs, threads, &on_run, |&((index, seed), pos)| {
            let bound = bounds.as_ref().and_then(|b| b[pos].as_ref());
            let noise = members[pos].noise_seed(seed);
            let (r, t) = run_one_refined(&scenarios[pos], noise, bound, settings);
            ((index, seed), r, t)
        })
        .into_iter()
        .map(|(_, (id, r, t))| {
            timing.runs_s += t.runs_s;
            timing.refine_s += t.refine_s;
            (id, r)
        })
        .collect();
    let refined = aggregate_refined(members, seeds, &results, crlb);
    let fam = family::aggregate(members, seeds, &results, crlb);
    Ok((fam, refined, timing))
}

/// The JSON of `family` with each case's `refined` statistics (from `refined`, by case
/// number) under it.
pub fn document(family: &Family, refined: &[RefinedFamily]) -> serde_json::Value {
    let mut v = serde_json::to_value(family).expect("a family serializes");
    if let Some(cases) = v.get_mut("cases").and_then(|c| c.as_array_mut()) {
        for c in cases.iter_mut() {
            let n = c.get("case").and_then(|n| n.as_u64());
            if let Some(r) = refined.iter().find(|r| Some(r.case as u64) == n) {
                let r = serde_json::to_value(r).expect("refined statistics serialize");
                c.as_object_mut().map(|o| o.insert("refined".into(), r));
            }
        }
    }
    v
}
