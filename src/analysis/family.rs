//! A family of drones to evaluate identification on drones nobody tuned it for
//! (`cloe family`).
//!
//! **Draws** (seeded, [`draw`]): mass log-uniform in [0.3, 3] kg, drag/mass (θ2) uniform in
//! [0.05, 0.5] 1/s, Ixx = m·r² with the radius of gyration r log-uniform in
//! [[`GYRATION_M`]] = [0.1, 0.2] m (the paper's drone has 0.159 m), Iyy/Ixx uniform in
//! [0.8, 1.25], Izz/Ixx uniform in [1.5, 2.5], and the local gravity g uniform in
//! [[`LOCAL_G`]] = [9.780, 9.832] m/s² (the range over the Earth's surface, equator to pole);
//! and a **prior** per drone: each physical quantity of the airframe off by a factor
//! log-uniform in [1/2, 2], g the standard gravity [`STANDARD_G`] = 9.806 65 m/s² (a user
//! who does not know where the drone flies states that, with the uncertainty the range
//! implies: see [`crate::scenario::prior::PRIOR_SD_G`]).
//!
//! **Adapting a scenario to a drone** ([`adapt`]) sets the drawn drone as `plant`, its prior
//! as `initial_estimate` and turns `prior_adapted` on: everything else that depends on the
//! drone is then derived from the prior only, never from the true drone (see
//! [`Scenario::effective`]: η scaled by the prior's mass and inertias, dt from the prior's
//! fastest attitude pole — dt·λ ≤ 2 for a true drone up to 2× stiffer than the prior, the
//! largest prior error drawn — and projection boxes around the prior).
//!
//! **Noise per run.** Each run (drone i, noise seed s) of a family drawn from seed F flies
//! with the scenario seed [`Member::noise_seed`], the top 53 bits of mix(mix(F, i), s): its measurement noise
//! (and gusts) are a realization of their own. With s itself as the scenario seed, every
//! drone of a family would see the same S noise sequences, and since the flight is scaled to
//! each drone alike, the same noise moves every drone's estimate alike: a family's
//! statistics over N × S runs would sample only S realizations (measured on the `robust`
//! preset: Case 1's θ4 at 0.5–0.9 σ of the bound on every drone with noise seed 1 and
//! 2.5–3.1 σ on five of six with seed 2).

use crate::analysis::family_stats::case_statistics;
pub use crate::analysis::family_stats::{
    CaseFamily, EFFICIENT_MEAN, EFFICIENT_MEDIAN, RunCase, RunRecord, Spread, WELL_DETERMINED_PCT,
    WELL_DETERMINED_THETA8, well_determined,
};
use crate::analysis::report::Report;
use crate::error::ConfigError;
use crate::model::quadcopter::Physical;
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
    /// Where this drone's noise seeds come from: mix(F, i) for drone i of the family drawn
    /// from seed F ([`Member::noise_seed`]). Not in the JSON (a 64-bit integer, beyond what a
    /// JavaScript number holds): each run's record carries its `noise_seed`.
    #[serde(skip)]
    pub noise_stream: u64,
}

/// Separates the noise streams from the drones' draws of the same family seed.
const NOISE_STREAM: u64 = 0x6e6f_6973_655f_7275; // "noise_ru"

/// mix(a, b) = SplitMix64(a ⊕ SplitMix64(b)), with SplitMix64's output function (Steele,
/// Lea & Flood 2014): seeds from nearby (a, b) are unrelated, in integer arithmetic alone
/// (the same bits natively and in WebAssembly).
fn mix(a: u64, b: u64) -> u64 {
    fn splitmix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    splitmix(a ^ splitmix(b))
}

impl Member {
    /// The scenario seed of this drone's run with noise seed `seed`: its own realization of
    /// the noise, distinct from every other drone's and family's (module documentation); 53
    /// bits, a valid scenario seed that a JavaScript number holds exactly.
    pub fn noise_seed(&self, seed: u64) -> u64 {
        mix(self.noise_stream, seed) >> 11
    }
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

/// The range of the family's radii of gyration about x (m): Ixx = m·r².
pub const GYRATION_M: [f64; 2] = [0.1, 0.2];

/// The range of the family's local gravity (m/s²): the Earth's surface, equator to pole.
pub const LOCAL_G: [f64; 2] = [9.780, 9.832];

pub use crate::scenario::prior::STANDARD_G;

/// `n` drones and their priors drawn from `seed` (see the module documentation).
pub fn draw(n: usize, seed: u64) -> Vec<Member> {
    let mut d = Draws(Xoshiro256PlusPlus::seed_from_u64(seed));
    (0..n)
        .map(|index| {
            let mass = d.log_uniform(0.3, 3.0);
            let drag = mass * d.uniform(0.05, 0.5);
            let r = d.log_uniform(GYRATION_M[0], GYRATION_M[1]);
            let ixx = mass * r * r;
            let iyy = ixx * d.uniform(0.8, 1.25);
            let izz = ixx * d.uniform(1.5, 2.5);
            let g = d.uniform(LOCAL_G[0], LOCAL_G[1]);
            let drone = Physical {
                mass,
                drag,
                ixx,
                iyy,
                izz,
                g,
            };
            let mut off = || d.log_uniform(0.5, 2.0);
            let prior = Physical {
                mass: mass * off(),
                drag: drag * off(),
                ixx: ixx * off(),
                iyy: iyy * off(),
                izz: izz * off(),
                g: STANDARD_G,
            };
            Member {
                index,
                drone,
                prior,
                reality: None,
                noise_stream: mix(seed ^ NOISE_STREAM, index as u64),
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

/// As [`draw`], each drone in a world of its own ([`crate::analysis::reality::draw`]), its
/// sensors' latency uniform in [0, `max_delay`] s.
pub fn draw_reality(n: usize, seed: u64, max_delay: f64) -> Vec<Member> {
    let worlds = crate::analysis::reality::draw(n, seed, max_delay);
    draw(n, seed)
        .into_iter()
        .zip(worlds)
        .map(|(m, r)| Member {
            reality: Some(r),
            ..m
        })
        .collect()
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
    /// Every run's own figures, in job order (drone by drone, seed by seed), so that a user
    /// can re-analyse the family: with `members` (the drone and its prior) they are the
    /// whole record.
    pub runs: Vec<RunRecord>,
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

/// One run of a family: `adapted` (from [`prepare`]) with the scenario seed `noise_seed` (the
/// member's [`Member::noise_seed`] of the run's noise seed), to the horizon, with the bound
/// `bound` added to its report if given.
pub fn run_one(
    adapted: &Scenario,
    noise_seed: u64,
    bound: Option<&crate::analysis::crlb::CramerRaoBound>,
) -> Report {
    let mut s = adapted.clone();
    s.seed = noise_seed;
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
    let cases = case_statistics(results, crlb);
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
        runs: results
            .iter()
            .map(|r| {
                let m = members.iter().find(|m| m.index == r.0.0);
                RunRecord::of(r.0, m.map(|m| m.noise_seed(r.0.1)), &r.1)
            })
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
            let noise = members[pos].noise_seed(seed);
            ((index, seed), run_one(&scenarios[pos], noise, bound))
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
        let noise = self.members[pos].noise_seed(seed);
        self.results
            .push((id, run_one(&self.adapted[pos], noise, bound)));
        Some(Work::Run { member: id.0, seed })
    }

    /// The family's statistics over the runs done so far ([`aggregate`]; with the bound,
    /// `crlb_pct` and `efficiency` per case and parameter).
    pub fn family(&self) -> Family {
        aggregate(&self.members, &self.seeds, &self.results, self.crlb)
    }
}
