//! A family of drones to evaluate identification on drones nobody tuned it for
//! (`cloe family`).
//!
//! **Draws** (seeded, [`draw`]): mass log-uniform in [0.3, 3] kg, drag/mass (θ2) uniform in
//! [0.05, 0.5] 1/s, Ixx log-uniform in [0.003, 0.06] kg·m², Iyy/Ixx uniform in [0.8, 1.25],
//! Izz/Ixx uniform in [1.5, 2.5], g = 9.81; and a **prior** per drone: each physical
//! quantity (not g) off by a factor log-uniform in [1/2, 2].
//!
//! **Adapting a scenario to a drone** ([`adapt`]) sets the drawn drone as `plant`, its prior
//! as `initial_estimate` and turns `prior_adapted` on: everything else that depends on the
//! drone is then derived from the prior only, never from the true drone (see
//! [`Scenario::effective`]: η scaled by the prior's mass and inertias, dt from the prior's
//! fastest attitude pole — dt·λ ≤ 2 for a true drone up to 2× stiffer than the prior, the
//! largest prior error drawn — and projection boxes around the prior).

use crate::analysis::report::Report;
use crate::error::ConfigError;
use crate::model::quadcopter::{P, Physical};
use crate::scenario::{InitialEstimate, PlantSpec, Scenario};
use crate::sim::simulation::Simulation;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use serde::Serialize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One drawn drone and the prior a user would start from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Member {
    /// Index in the family (0-based).
    pub index: usize,
    /// The true drone.
    pub drone: Physical,
    /// The guess of it.
    pub prior: Physical,
    /// The world it flies in (a reality family, [`crate::analysis::reality`]), or none: the
    /// model class.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reality: Option<crate::analysis::reality::Reality>,
}

pub use crate::scenario::prior::paper_drone;

struct Draws(Xoshiro256PlusPlus);

impl Draws {
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        libm::exp(self.uniform(libm::log(lo), libm::log(hi)))
    }
}

/// `n` drones and their priors drawn from `seed` (see the module documentation).
pub fn draw(n: usize, seed: u64) -> Vec<Member> {
    let mut d = Draws(Xoshiro256PlusPlus::seed_from_u64(seed));
    (0..n)
        .map(|index| {
            let mass = d.log_uniform(0.3, 3.0);
            let drag = mass * d.uniform(0.05, 0.5);
            let ixx = d.log_uniform(0.003, 0.06);
            let iyy = ixx * d.uniform(0.8, 1.25);
            let izz = ixx * d.uniform(1.5, 2.5);
            let drone = Physical {
                mass,
                drag,
                ixx,
                iyy,
                izz,
                g: 9.81,
            };
            let mut off = || d.log_uniform(0.5, 2.0);
            let prior = Physical {
                mass: mass * off(),
                drag: drag * off(),
                ixx: ixx * off(),
                iyy: iyy * off(),
                izz: izz * off(),
                g: 9.81,
            };
            Member {
                index,
                drone,
                prior,
                reality: None,
            }
        })
        .collect()
}

/// `base` set to fly `m`'s drone from `m`'s prior: `plant` the drawn drone,
/// `initial_estimate` its prior, `prior_adapted` on, so that everything else that depends on
/// the drone is derived from the prior ([`Scenario::effective`]); in a reality family, in
/// `m`'s world.
pub fn adapt(base: &Scenario, m: &Member) -> Scenario {
    let mut s = base.clone();
    s.plant = PlantSpec::Physical(m.drone).into();
    s.initial_estimate = InitialEstimate::Physical(m.prior);
    s.prior_adapted = true;
    if let Some(r) = &m.reality {
        crate::analysis::reality::apply(&mut s, r);
    }
    s
}

/// As [`draw`], each drone in a world of its own ([`crate::analysis::reality::draw`]).
pub fn draw_reality(n: usize, seed: u64) -> Vec<Member> {
    let worlds = crate::analysis::reality::draw(n, seed);
    draw(n, seed)
        .into_iter()
        .zip(worlds)
        .map(|(m, r)| Member {
            reality: Some(r),
            ..m
        })
        .collect()
}

/// A bound (1 σ, %) below which a run is said to determine a parameter
/// ([`CaseFamily::efficiency_determined`]); above it the prior (off by up to 2×, σ ≈ 50 %)
/// still weighs, and an estimate is pulled toward it, not held to the bound.
pub const WELL_DETERMINED_PCT: f64 = 5.0;

/// Median and worst of one figure over the family's runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// Median over the runs that did not diverge (`null` if all did).
    pub median: Option<f64>,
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
    /// With `--crlb`: |Θ̃_k|/σ_k over the runs where the bound σ_k is below
    /// [`WELL_DETERMINED_PCT`]: where a run determines θ_k at all, so that a run whose
    /// flight does not excite θ_k does not count against the estimator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency_determined: Option<Vec<Spread>>,
    /// RMS(w − q_true)/RMS(y − q_true) per coordinate (< 1: the inferred trajectory is closer
    /// to the truth than the sensors), over the runs where the coordinate is noisy.
    pub noise_attenuation: Vec<Spread>,
    /// The same ratio over the second half of each run (samples at t ≥ horizon/2, the
    /// report's `noise_attenuation_late`), past the initial transient.
    pub noise_attenuation_late: Vec<Spread>,
}

/// Result of `cloe family`.
#[derive(Clone, Debug, Serialize)]
pub struct Family {
    /// The drones and priors.
    pub members: Vec<Member>,
    /// Noise seeds per drone.
    pub seeds: Vec<u64>,
    /// Per enabled case.
    pub cases: Vec<CaseFamily>,
    /// Largest |φ|, |θ| of any drone (degrees) in the runs whose simulated drone did not
    /// diverge (0 if every drone did). A drone that tilts beyond 90° has diverged (it
    /// flipped), so this is at most 90°.
    pub peak_roll_pitch_deg: f64,
    /// (member, seed) whose simulated drone diverged.
    pub drone_diverged: Vec<(usize, u64)>,
}

/// Runs `jobs` on `threads` threads, in any order; `progress(done, total)` after each.
pub(crate) fn parallel<J: Sync, R: Send>(
    jobs: &[J],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    f: impl Fn(&J) -> R + Sync,
) -> Vec<(usize, R)> {
    if threads <= 1 {
        // In this thread (also where threads cannot be spawned: WebAssembly).
        return jobs
            .iter()
            .enumerate()
            .map(|(i, job)| {
                let r = f(job);
                progress(i + 1, jobs.len());
                (i, r)
            })
            .collect();
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let out = Mutex::new(Vec::with_capacity(jobs.len()));
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, jobs.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let r = f(job);
                    out.lock().unwrap().push((i, r));
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, jobs.len());
                }
            });
        }
    });
    let mut out = out.into_inner().unwrap();
    out.sort_by_key(|r| r.0);
    out
}

/// `base` adapted to each of `members` ([`adapt`]), each validated: an invalid one is an
/// error naming the field and the drone.
pub fn prepare(base: &Scenario, members: &[Member]) -> Result<Vec<Scenario>, ConfigError> {
    members
        .iter()
        .map(|m| {
            let s = adapt(base, m);
            s.validate().map_err(|e| {
                ConfigError::relation(
                    e.field.clone(),
                    format!("family drone {}: {}", m.index, e.message()),
                )
            })?;
            Ok(s)
        })
        .collect()
}

/// One run of a family: `adapted` (from [`prepare`]) with noise seed `seed`, to the horizon,
/// with the bound `bound` added to its report if given.
pub fn run_one(
    adapted: &Scenario,
    seed: u64,
    bound: Option<&crate::analysis::crlb::CramerRaoBound>,
) -> Report {
    let mut s = adapted.clone();
    s.seed = seed;
    let mut sim = Simulation::new(s).expect("validated by prepare");
    sim.run_to_end();
    let mut r = Report::of(&sim);
    if let Some(b) = bound {
        r.add_crlb(b);
    }
    r
}

/// The family's statistics from its runs (`results`: ((member index, seed), report), in
/// job order; `crlb`: whether the reports carry the bound). With no run, no case.
pub fn aggregate(
    members: &[Member],
    seeds: &[u64],
    results: &[((usize, u64), Report)],
    crlb: bool,
) -> Family {
    let ncases = results.first().map_or(0, |r| r.1.cases.len());
    let cases = (0..ncases)
        .map(|c| {
            let ok: Vec<_> = results.iter().filter(|r| !r.1.cases[c].diverged).collect();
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
                efficiency_determined: crlb.then(|| {
                    spreads::<P>(&ok, |r| {
                        let (e, b) = (r.cases[c].efficiency, r.cases[c].crlb_pct);
                        core::array::from_fn(|k| {
                            match (e.and_then(|e| e[k]), b.and_then(|b| b[k])) {
                                (Some(e), Some(b)) if b < WELL_DETERMINED_PCT => Some(e),
                                _ => None,
                            }
                        })
                    })
                }),
                noise_attenuation: spreads(&ok, |r| r.cases[c].noise_attenuation),
                noise_attenuation_late: spreads(&ok, |r| r.cases[c].noise_attenuation_late),
            }
        })
        .collect();
    let peak = results
        .iter()
        .filter(|r| !r.1.plant_diverged)
        .map(|r| r.1.peaks.angle_deg[0].max(r.1.peaks.angle_deg[1]))
        .fold(0.0, f64::max);
    Family {
        members: members.to_vec(),
        seeds: seeds.to_vec(),
        cases,
        peak_roll_pitch_deg: peak,
        drone_diverged: results
            .iter()
            .filter(|r| r.1.plant_diverged)
            .map(|r| r.0)
            .collect(),
    }
}

/// Runs `base` adapted to each of `members`, for each noise seed of `seeds`, on `threads`
/// threads (1: in this thread); `progress(done, total)` after each run (and each bound). With `crlb`, also the Cramér–Rao bound
/// of each run (about 5 runs' worth of drone simulation per member; the bound does not depend
/// on the noise seed) and each estimate's error in units of it; a member whose drone itself
/// diverges has none.
pub fn run(
    base: &Scenario,
    members: &[Member],
    seeds: &[u64],
    threads: usize,
    crlb: bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Family, ConfigError> {
    let scenarios = prepare(base, members)?;
    let mut jobs = Vec::new();
    for (pos, m) in members.iter().enumerate() {
        for &seed in seeds {
            jobs.push(((m.index, seed), pos));
        }
    }
    // Progress counts the bounds (one per member, with `crlb`) and then the runs.
    let total = jobs.len() + if crlb { members.len() } else { 0 };
    // A member whose drone cannot be flown (it diverges: the printed controller does not
    // stabilize every drawn drone) gets no bound; its runs report the divergence.
    let bounds: Option<Vec<Option<crate::analysis::crlb::CramerRaoBound>>> = crlb.then(|| {
        parallel(&scenarios, threads, &|d, _| progress(d, total), |s| {
            crate::analysis::crlb::CramerRaoBound::of(s).ok()
        })
        .into_iter()
        .map(|(_, b)| b)
        .collect()
    });
    let first = if crlb { members.len() } else { 0 };
    let on_run = |d: usize, _: usize| progress(first + d, total);
    let results: Vec<((usize, u64), Report)> =
        parallel(&jobs, threads, &on_run, |&((index, seed), pos)| {
            let bound = bounds.as_ref().and_then(|b| b[pos].as_ref());
            ((index, seed), run_one(&scenarios[pos], seed, bound))
        })
        .into_iter()
        .map(|(_, r)| r)
        .collect();
    Ok(aggregate(members, seeds, &results, crlb))
}

/// What one call of [`Stepwise::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Work {
    /// Advanced the Cramér–Rao bound of drone `member`: `progress` of it done (in [0, 1]),
    /// `done` once it is settled (computed, or none because a perturbed drone diverged).
    Bound {
        /// Index of the drone.
        member: usize,
        /// Fraction of this bound's flight done.
        progress: f64,
        /// Whether the bound is settled.
        done: bool,
    },
    /// Ran (drone `member`, noise seed `seed`) to the horizon.
    Run {
        /// Index of the drone.
        member: usize,
        /// Noise seed.
        seed: u64,
    },
}

/// [`run`] one piece of work at a time, in one thread, so that a caller (the page's worker)
/// can report progress and stop between pieces: drone by drone, with `crlb` first its bound
/// (the same computation as [`run`]'s, a chunk of integration steps of the 18 perturbed drones
/// per [`step`](Stepwise::step)), then its runs seed by seed. [`family`](Stepwise::family)
/// equals [`run`]'s result, bit for bit, once every piece is done, whatever the chunks.
pub struct Stepwise {
    members: Vec<Member>,
    adapted: Vec<Scenario>,
    seeds: Vec<u64>,
    crlb: bool,
    /// The settled bounds, of members 0, 1, … in order.
    bounds: Vec<Option<crate::analysis::crlb::CramerRaoBound>>,
    /// The bound in progress (of member `bounds.len()`).
    fisher: Option<crate::analysis::crlb::FisherRun>,
    results: Vec<((usize, u64), Report)>,
}

impl Stepwise {
    /// `base` adapted to each of `members` ([`prepare`]: an invalid one is an error naming
    /// the field and the drone), for each noise seed of `seeds`, with the bound if `crlb`.
    pub fn new(
        base: &Scenario,
        members: &[Member],
        seeds: &[u64],
        crlb: bool,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            adapted: prepare(base, members)?,
            members: members.to_vec(),
            seeds: seeds.to_vec(),
            crlb,
            bounds: Vec::new(),
            fisher: None,
            results: Vec::new(),
        })
    }

    /// The drones and priors.
    pub fn members(&self) -> &[Member] {
        &self.members
    }

    /// The noise seeds of each drone.
    pub fn seeds(&self) -> &[u64] {
        &self.seeds
    }

    /// Whether the bound is computed.
    pub fn with_bound(&self) -> bool {
        self.crlb
    }

    /// Runs in all (drones × seeds).
    pub fn total_runs(&self) -> usize {
        self.members.len() * self.seeds.len()
    }

    /// Runs done.
    pub fn runs_done(&self) -> usize {
        self.results.len()
    }

    /// Bounds in all (one per drone with the bound, else 0).
    pub fn total_bounds(&self) -> usize {
        if self.crlb { self.members.len() } else { 0 }
    }

    /// Bounds settled, plus the fraction done of the one in progress.
    pub fn bounds_done(&self) -> f64 {
        self.bounds.len() as f64 + self.fisher.as_ref().map_or(0.0, |f| f.progress())
    }

    /// Whether every piece is done.
    pub fn is_done(&self) -> bool {
        self.results.len() == self.total_runs()
    }

    /// Does the next piece of work: with the bound, up to `bound_steps` integration steps
    /// (at least 1) of the next drone's bound if its runs are next and it is not settled;
    /// else the next run. `None` when everything is done.
    pub fn step(&mut self, bound_steps: u64) -> Option<Work> {
        let i = self.results.len();
        if i >= self.total_runs() {
            return None;
        }
        let pos = i / self.seeds.len();
        if self.crlb && self.bounds.len() == pos {
            // As `CramerRaoBound::of(s).ok()` in `run`, a chunk at a time.
            let settled = match &mut self.fisher {
                None => match crate::analysis::crlb::FisherRun::new(&self.adapted[pos]) {
                    Ok(f) => {
                        self.fisher = Some(f);
                        None
                    }
                    Err(_) => Some(None),
                },
                Some(f) => match f.advance(bound_steps.max(1)) {
                    Ok(true) => Some(Some(f.bound())),
                    Ok(false) => None,
                    Err(_) => Some(None),
                },
            };
            let progress = self.fisher.as_ref().map_or(1.0, |f| f.progress());
            let done = settled.is_some();
            if let Some(b) = settled {
                self.bounds.push(b);
                self.fisher = None;
            }
            return Some(Work::Bound {
                member: self.members[pos].index,
                progress: if done { 1.0 } else { progress },
                done,
            });
        }
        let seed = self.seeds[i % self.seeds.len()];
        let bound = self.bounds.get(pos).and_then(|b| b.as_ref());
        let id = (self.members[pos].index, seed);
        self.results
            .push((id, run_one(&self.adapted[pos], seed, bound)));
        Some(Work::Run { member: id.0, seed })
    }

    /// The family's statistics over the runs done so far ([`aggregate`]; with the bound,
    /// `crlb_pct` and `efficiency` per case and parameter).
    pub fn family(&self) -> Family {
        aggregate(&self.members, &self.seeds, &self.results, self.crlb)
    }
}
