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
use crate::sim::simulation::Simulation;
use serde::Serialize;
use std::time::Instant;

/// Configurations measured, in order: name, preset, and the one case kept (0: the preset's
/// cases as they are).
pub const CONFIGS: [(&str, &str, u8); 9] = [
    ("case1", "case1", 0),
    ("case2", "case2", 0),
    ("case3", "case3", 0),
    ("all", "paper", 0),
    ("gn", "robust", 1),
    ("gn2", "robust", 2),
    ("gn3", "robust", 3),
    ("ekf_qqd", "compare", 4),
    ("ekf_q", "compare", 5),
];

/// The scenario of a configuration of [`CONFIGS`].
pub fn scenario(preset: &str, only: u8) -> Scenario {
    let s = Scenario::preset(preset).expect("known preset");
    if only == 0 { s } else { s.only_case(only) }
}

/// Result for one configuration.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// "case1", "case2", "case3", "all", "gn", "gn2", "gn3" (the `robust` preset with Case 1,
    /// 2 or 3 alone: the Gauss–Newton law and the exact sensitivity), "ekf_qqd", "ekf_q" (Case 4 or 5, the
    /// Kalman comparators, alone on the paper's flight), or "rerunN" (a re-run of case N
    /// alone).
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

/// Benchmarks one configuration: `preset`, with only case `only` if not 0.
pub fn measure(config: &str, preset: &str, only: u8, reps: usize) -> BenchResult {
    let scenario = scenario(preset, only);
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

/// Benchmarks an incremental re-run: on a finished, recording run of every case of the
/// `compare` preset (the paper's flight), the time of [`Simulation::update`] re-enabling case
/// `number` after it was switched off (which rebuilds and replays that case alone against the
/// recorded drone; the same work as after a change of its settings).
pub fn measure_rerun(number: u8, reps: usize) -> BenchResult {
    let on = Scenario::preset("compare").expect("known preset");
    let mut off = on.clone();
    for c in off.cases.all_mut() {
        if c.info().number == number {
            c.set_enabled(false);
        }
    }
    let mut sim = Simulation::recording(on.clone()).expect("valid preset");
    sim.run_to_end();
    let steps = sim.steps_total();
    let bytes = history_bytes(&sim);
    let mut times: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let _ = sim.update(off.clone()).expect("valid");
            let next = on.clone();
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
    measure_selected(&config_names(), reps)
}

/// Every configuration's name: those of [`CONFIGS`], then `rerunN` for every registered case.
pub fn config_names() -> Vec<String> {
    let mut names: Vec<String> = CONFIGS.iter().map(|(c, _, _)| c.to_string()).collect();
    names.extend(
        crate::estimator::case_infos()
            .iter()
            .map(|i| format!("rerun{}", i.number)),
    );
    names
}

/// Benchmarks the configurations `names` (each one of [`config_names`]), in the order of
/// [`config_names`]. An unknown name is an error naming it and the allowed names.
pub fn measure_only(names: &[String], reps: usize) -> Result<Vec<BenchResult>, String> {
    let all = config_names();
    if let Some(bad) = names.iter().find(|n| !all.contains(n)) {
        return Err(format!(
            "--only: unknown configuration `{bad}`; allowed: {}",
            all.join(", ")
        ));
    }
    let keep: Vec<String> = all.into_iter().filter(|n| names.contains(n)).collect();
    Ok(measure_selected(&keep, reps))
}

fn measure_selected(names: &[String], reps: usize) -> Vec<BenchResult> {
    names
        .iter()
        .map(|name| match CONFIGS.iter().find(|(c, _, _)| c == name) {
            Some((c, p, only)) => measure(c, p, *only, reps),
            None => {
                let number = name
                    .trim_start_matches("rerun")
                    .parse()
                    .expect("a case number");
                measure_rerun(number, reps)
            }
        })
        .collect()
}
