//! Step-throughput benchmark of the default scenario (`cloe bench`; native: it compiles for
//! wasm32 but `std::time::Instant` is not available there, the wasm benchmark is
//! `scripts/bench-wasm.mjs`).
//!
//! For each configuration (each case alone with the drone, and all three together) it builds
//! the simulation (set-up, not timed), discards one full warm-up run, then times `reps` full
//! runs of the default scenario (100 s at dt = 1 ms, history recording included, as in the
//! page) and reports the median and spread. Times are wall-clock and drift on a shared
//! machine: compare ratios measured in one run (scripts/bench.sh), not absolute figures.

use crate::scenario::Scenario;
use crate::simulation::Simulation;
use serde::Serialize;
use std::time::Instant;

/// Configurations measured, in order: name and preset.
pub const CONFIGS: [(&str, &str); 5] = [
    ("case1", "case1"),
    ("case2", "case2"),
    ("case3", "case3"),
    ("all", "paper"),
    ("gn", "robust"),
];

/// Result for one configuration.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// "case1", "case2", "case3", "all", "gn" (the `robust` preset: Case 1 with the
    /// Gauss–Newton law and the exact sensitivity), or "rerunN" (a re-run of case N alone).
    pub config: String,
    /// Enabled cases.
    pub cases: usize,
    /// Integration steps per run.
    pub steps: u64,
    /// Median wall time of one full run (s).
    pub run_s_median: f64,
    /// Fastest and slowest run (s).
    pub run_s_min: f64,
    /// See `run_s_min`.
    pub run_s_max: f64,
    /// Median ns per integration step (drone + the enabled cases).
    pub ns_per_step: f64,
    /// Median ns per step divided by the number of cases.
    pub ns_per_case_step: f64,
    /// Steps per second at the median.
    pub steps_per_s: f64,
    /// Bytes of decimated history one run keeps.
    pub history_bytes: usize,
    /// Repetitions timed.
    pub reps: usize,
}

fn history_bytes(sim: &Simulation) -> usize {
    let h = sim.history();
    let series = 1
        + 2 * h.q.len()
        + h.cases.len() * (h.cases.first().map_or(0, |c| c.w.len() + c.theta.len()));
    series * h.t.len() * core::mem::size_of::<f64>()
}

/// Benchmarks one preset.
pub fn measure(config: &str, preset: &str, reps: usize) -> BenchResult {
    let scenario = Scenario::preset(preset).expect("known preset");
    let run = || {
        let mut sim = Simulation::new(scenario.clone()).expect("valid preset");
        let t0 = Instant::now();
        sim.run_to_end();
        (t0.elapsed().as_secs_f64(), sim)
    };
    let (_, warm) = run();
    let bytes = history_bytes(&warm);
    let cases = warm.cases().len();
    let steps = warm.steps_total();
    drop(warm);
    let mut times: Vec<f64> = (0..reps.max(1)).map(|_| run().0).collect();
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let ns = median * 1e9 / steps as f64;
    BenchResult {
        config: config.to_string(),
        cases,
        steps,
        run_s_median: median,
        run_s_min: times[0],
        run_s_max: times[times.len() - 1],
        ns_per_step: ns,
        ns_per_case_step: ns / cases as f64,
        steps_per_s: steps as f64 / median,
        history_bytes: bytes,
        reps: times.len(),
    }
}

/// Benchmarks an incremental re-run: on a finished, recording run of the paper's three
/// cases, the time of [`Simulation::update`] after a change of case `number`'s Γ (which
/// rebuilds and replays that case alone against the recorded drone). Alternates between
/// two values of Γ_1 so that every update has something to re-run.
pub fn measure_rerun(number: u8, reps: usize) -> BenchResult {
    let base = Scenario::paper();
    let mut sim = Simulation::recording(base.clone()).expect("valid preset");
    sim.run_to_end();
    let steps = sim.steps_total();
    let bytes = history_bytes(&sim);
    let key = crate::estimator::case_info(number)
        .expect("a registered case")
        .key;
    let variant = |k: usize| {
        let mut all = serde_json::to_value(&base.cases).expect("cases serialize");
        let g = all[key]["gamma"][0].as_f64().expect("a gamma");
        all[key]["gamma"][0] = (g * if k.is_multiple_of(2) { 1.5 } else { 1.0 }).into();
        let mut s = base.clone();
        s.cases = serde_json::from_value(all).expect("cases deserialize");
        s
    };
    let _ = sim.update(variant(0));
    let mut times: Vec<f64> = (1..=reps.max(1))
        .map(|k| {
            let next = variant(k);
            let t0 = Instant::now();
            let rerun = sim.update(next).expect("valid");
            let dt = t0.elapsed().as_secs_f64();
            assert_eq!(rerun.cases, vec![number], "one case re-run");
            dt
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let ns = median * 1e9 / steps as f64;
    BenchResult {
        config: format!("rerun{number}"),
        cases: 1,
        steps,
        run_s_median: median,
        run_s_min: times[0],
        run_s_max: times[times.len() - 1],
        ns_per_step: ns,
        ns_per_case_step: ns,
        steps_per_s: steps as f64 / median,
        history_bytes: bytes,
        reps: times.len(),
    }
}

/// Benchmarks every configuration of [`CONFIGS`], then the single-case re-runs
/// ([`measure_rerun`]) of every registered case.
pub fn measure_all(reps: usize) -> Vec<BenchResult> {
    let mut out: Vec<BenchResult> = CONFIGS.iter().map(|(c, p)| measure(c, p, reps)).collect();
    for info in crate::estimator::case_infos() {
        out.push(measure_rerun(info.number, reps));
    }
    out
}
