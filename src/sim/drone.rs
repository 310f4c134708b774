//! The simulated drone: its closed loop (Section V's controller on the true Θ), the
//! exogenous inputs (reference and η) at the RK4 stage times, the seeded measurement noise,
//! its peaks and its own divergence check (its [`Tape`](super::tape::Tape) records what the
//! estimators saw of it, so that a case can be re-run alone against the same drone).
//!
//! Timeline of one step k (t_k = k·dt): the sample y_k = q(t_k) + n_k was taken; the drone
//! takes one RK4 step to t_{k+1}; the estimators step with q(t) + n_k held over the step;
//! then n_{k+1} is drawn (unless the drone diverged). With `noise.delay` the sensors report
//! q(t − D·dt) in place of q(t) ([`crate::inputs::latency`]).

use crate::error::Divergence;
use crate::inputs::excitation::StageClock;
use crate::inputs::latency::Latency;
use crate::inputs::noise::{MeasurementNoise, NoiseSource};
use crate::inputs::reference::{Reference, ReferenceSample};
use crate::inputs::schedule::Schedule;
use crate::inputs::step::{PlantState, StepContext, Truth};
use crate::model::controller::{ClosedLoop, Exogenous, Gains, closed_loop};
use crate::model::integrator::{STAGE_TIME, rk4_step};
use crate::model::quadcopter::{N, Theta};
use crate::monitor::metrics::Peaks;
use crate::scenario::Scenario;
pub use crate::sim::world::quadratic_drag_accel;
use crate::sim::world::{World, WorldState};

/// The drone's closed-loop vector field: d/dt [q, q̇] = [q̇, Φ(q, q̇, u)ᵀ Θ] with u from the
/// controller of Section V (the model class of the estimators: no unmodelled drag).
#[inline]
pub fn plant_derivative(
    gains: &Gains,
    theta: &Theta,
    y: &PlantState,
    exo: &Exogenous,
) -> PlantState {
    plant_closed_loop(gains, theta, 0.0, y, exo).0
}

/// The drone's vector field with an unmodelled quadratic drag c (kg/m; 0 = none, then
/// exactly [`plant_derivative`]), together with the controller's evaluation (u, Φ, and
/// q̈ = ΦᵀΘ of the model class, without the drag) it came from. The controller does not
/// know the drag: its desired-angle derivatives use ΦᵀΘ.
#[inline]
pub fn plant_closed_loop(
    gains: &Gains,
    theta: &Theta,
    quadratic_drag: f64,
    y: &PlantState,
    exo: &Exogenous,
) -> (PlantState, ClosedLoop) {
    let q: &[f64; N] = y[..N].try_into().unwrap();
    let qd: &[f64; N] = y[N..].try_into().unwrap();
    let cl = closed_loop(gains, theta, q, qd, exo);
    let mut dy = [0.0; 2 * N];
    dy[..N].copy_from_slice(qd);
    dy[N..].copy_from_slice(&cl.accel);
    if quadratic_drag != 0.0 {
        let d = quadratic_drag_accel(quadratic_drag, theta[0], &[qd[0], qd[1], qd[2]]);
        for i in 0..3 {
            dy[N + i] += d[i];
        }
    }
    (dy, cl)
}

/// Reference and excitation of scenario `s` at time `t` (s), evaluated directly, as the
/// estimators see them (without `reference.switch`; the simulation itself uses the
/// equivalent [`ExoClock`]).
pub fn exogenous(s: &Scenario, t: f64) -> Exogenous {
    let (eta, eta_dot) = s.excitation.eval(t);
    Exogenous {
        t,
        reference: s.reference.sample(t),
        eta,
        eta_dot,
    }
}

/// The exogenous inputs at the three stage times of consecutive steps (η by the rotations
/// of [`StageClock`], the reference sampled at t + h/2 and t + h and carried over).
#[derive(Clone, Debug)]
pub struct ExoClock {
    clock: StageClock,
    reference: Reference,
    /// The reference at the end of the previous step (= the start of this one).
    next: ReferenceSample,
    h: f64,
    step: u64,
    /// The drone's reference (with `reference.switch`), not the estimators'.
    flown: bool,
}

impl ExoClock {
    /// At step 0 of scenario `s`, as the estimators see it (the reference without its
    /// `switch`).
    pub fn new(s: &Scenario) -> Self {
        Self {
            clock: StageClock::new(&s.excitation, s.dt),
            reference: s.reference.clone(),
            next: s.reference.sample(0.0),
            h: s.dt,
            step: 0,
            flown: false,
        }
    }

    /// At step 0 of scenario `s`, as the drone flies it (with `reference.switch`).
    pub fn flown(s: &Scenario) -> Self {
        Self {
            next: s.reference.sample_flown(0.0),
            flown: true,
            ..Self::new(s)
        }
    }

    fn reference_at(&self, t: f64) -> ReferenceSample {
        if self.flown {
            self.reference.sample_flown(t)
        } else {
            self.reference.sample(t)
        }
    }

    /// Positions the clock at step `k` (for a forecast from that step).
    pub fn seek(&mut self, k: u64) {
        self.clock.seek(k);
        self.step = k;
        self.next = self.reference_at(k as f64 * self.h);
    }

    /// Exogenous inputs at t_k, t_k + h/2, t_k + h of the current step k; moves to k + 1.
    pub fn next_step(&mut self) -> [Exogenous; 3] {
        let h = self.h;
        let t = self.step as f64 * h;
        let eta = self.clock.next_step();
        let reference = [
            self.next,
            self.reference_at(t + 0.5 * h),
            self.reference_at(t + h),
        ];
        self.next = reference[2];
        self.step += 1;
        core::array::from_fn(|j| Exogenous {
            t: t + [0.0, 0.5, 1.0][j] * h,
            reference: reference[j],
            eta: eta[j].0,
            eta_dot: eta[j].1,
        })
    }
}

/// The drone at one sample.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// True q.
    pub q: [f64; N],
    /// True q̇.
    pub qd: [f64; N],
    /// Measured q (q + noise; with `noise.delay`, the sensed q of D steps before + noise).
    pub y: [f64; N],
    /// Measured q̇, as `y` (seen by Case 1 only).
    pub yd: [f64; N],
}

/// One step of the drone as the estimators see it.
#[derive(Clone, Copy, Debug, Default)]
pub struct DroneStep {
    /// Plant state at each RK4 stage.
    pub stages: [PlantState; 4],
    /// q̈ at each RK4 stage (the q̇ part of the stage's derivative; what the tape keeps).
    pub accel: [[f64; N]; 4],
    /// Exogenous inputs at t, t + h/2, t + h as the estimators see them (the reference
    /// without `reference.switch`).
    pub exo: [Exogenous; 3],
    /// Noise of the sample at the step's start, held over the step.
    pub noise: MeasurementNoise,
    /// With `noise.delay`, the stage states the sensors report (those of D steps before);
    /// `None`: the sensors report `stages`.
    pub sensed: Option<[PlantState; 4]>,
    /// Truth for the theory monitors.
    pub truth: Truth,
    /// Time at the step's start (s).
    pub t: f64,
    /// Time at its end (s).
    pub t_next: f64,
}

impl DroneStep {
    /// The estimators' view of the step.
    pub fn context(&self) -> StepContext<'_> {
        StepContext {
            plant: &self.stages,
            sensed: self.sensed.as_ref().unwrap_or(&self.stages),
            exo: &self.exo,
            noise: &self.noise,
            truth: &self.truth,
        }
    }
}

/// Largest |q| (m or rad) of the drone before the run is stopped.
const PLANT_LIMIT: f64 = 1e5;

/// Largest |φ|, |θ| (rad) of the drone before the run is stopped: beyond 90° the thrust points
/// down and the PD attitude law cannot bring the drone back (it flips).
pub const TILT_LIMIT: f64 = core::f64::consts::FRAC_PI_2;

/// The drone's own divergence check: every state component finite and within
/// [`PLANT_LIMIT`], and roll φ, pitch θ (state components 3, 4) within ±[`TILT_LIMIT`].
fn check_plant(y: &PlantState) -> Result<(), String> {
    for (i, v) in y.iter().enumerate() {
        if !v.is_finite() || v.abs() > PLANT_LIMIT {
            return Err(format!("state component {i} = {v:.3e}"));
        }
    }
    for (i, name) in [(3, "roll φ"), (4, "pitch θ")] {
        if y[i].abs() > TILT_LIMIT {
            return Err(format!(
                "{name} = {:.1}° beyond ±{:.0}° (flipped: the thrust points down, the attitude \
                 law cannot recover)",
                y[i].to_degrees(),
                TILT_LIMIT.to_degrees()
            ));
        }
    }
    Ok(())
}

/// The simulated drone with its inputs and sensors.
#[derive(Clone, Debug)]
pub struct Drone {
    gains: Gains,
    /// Θ of the current step (from `schedule`).
    theta: Theta,
    pub(super) schedule: Schedule,
    quadratic_drag: f64,
    /// The exogenous inputs the drone flies with, when they differ from the estimators'
    /// (`reference.switch`).
    flown: Option<ExoClock>,
    pub(super) h: f64,
    pub(super) step: u64,
    pub(super) plant: PlantState,
    exo: ExoClock,
    pub(super) noise_source: NoiseSource,
    pub(super) noise: MeasurementNoise,
    peaks: Peaks,
    failure: Option<Divergence>,
    /// Wind, motor lag or measured feedback, if the scenario has any, and the extended
    /// state [q, q̇, u delivered] they are simulated on.
    world: Option<(World, WorldState)>,
    /// The sensors' latency (`noise.delay`), if any.
    pub(super) latency: Option<Latency>,
}

impl Drone {
    /// The drone of a (validated) scenario at t = 0, its first noise sample drawn.
    pub fn new(s: &Scenario) -> Self {
        let (std_q, std_qd) = s.noise.std();
        let mut noise_source =
            NoiseSource::new(s.seed, std_q, std_qd).with_bias(s.noise.bias_parts());
        let noise = noise_source.draw();
        let mut plant = [0.0; 2 * N];
        plant[..N].copy_from_slice(&s.initial_state.q);
        plant[N..].copy_from_slice(&s.initial_state.qdot);
        let theta = s.schedule().theta_at(0);
        let world = World::new(s).map(|w| {
            let y = w.start(&s.controller, &theta, &plant, &exogenous(s, 0.0), &noise);
            (w, y)
        });
        let mut d = Self {
            gains: s.controller.clone(),
            theta: s.schedule().theta_at(0),
            schedule: s.schedule(),
            quadratic_drag: s.plant.quadratic_drag,
            flown: s.reference.switch.as_ref().map(|_| ExoClock::flown(s)),
            h: s.dt,
            step: 0,
            plant,
            exo: ExoClock::new(s),
            noise_source,
            noise,
            peaks: Peaks::default(),
            failure: None,
            world,
            latency: Latency::new(Latency::steps(s.noise.delay, s.dt), &plant),
        };
        d.track_angles();
        d
    }

    fn track_angles(&mut self) {
        for i in 0..3 {
            self.peaks.angle_deg[i] =
                self.peaks.angle_deg[i].max(self.plant[3 + i].abs().to_degrees());
        }
    }

    /// The current sample.
    pub fn sample(&self) -> Sample {
        let sensed = self
            .latency
            .as_ref()
            .map_or(&self.plant, |l| &l.sensed()[0]);
        sample_of(self.time(), &self.plant, sensed, &self.noise)
    }

    /// Advances one step, writing what the estimators see of it into `out` (a buffer reused
    /// from step to step: no copy of the stage states). If the drone diverges in this step,
    /// [`Drone::failure`] is set and no further noise is drawn.
    pub fn step(&mut self, out: &mut DroneStep) {
        let h = self.h;
        out.t = self.time();
        out.t_next = (self.step + 1) as f64 * h;
        out.exo = self.exo.next_step();
        out.noise = self.noise;
        out.sensed = self.latency.as_ref().map(|l| *l.sensed());
        out.truth.theta = self.theta;
        let (gains, theta, c) = (&self.gains, &self.theta, self.quadratic_drag);
        let own = self.flown.as_mut().map(ExoClock::next_step);
        let (stages, accel) = (&mut out.stages, &mut out.accel);
        let exo = own.as_ref().unwrap_or(&out.exo);
        let mut u0 = [0.0; 4];
        if let Some((world, y)) = self.world.as_mut() {
            let (wind, noise) = (world.wind(), &out.noise);
            let world_ref: &World = world;
            rk4_step(y, h, |k, yk, dy| {
                stages[k].copy_from_slice(&yk[..2 * N]);
                let u;
                (*dy, u) =
                    world_ref.derivative(gains, theta, yk, &exo[STAGE_TIME[k]], noise, &wind);
                accel[k].copy_from_slice(&dy[N..2 * N]);
                if k == 0 {
                    u0 = u;
                }
            });
            world.advance();
            self.plant.copy_from_slice(&y[..2 * N]);
        } else {
            rk4_step(&mut self.plant, h, |k, y, dy| {
                stages[k] = *y;
                let cl;
                (*dy, cl) = plant_closed_loop(gains, theta, c, y, &exo[STAGE_TIME[k]]);
                accel[k].copy_from_slice(&dy[N..]);
                if k == 0 {
                    u0 = cl.u;
                }
            });
        }
        out.truth.qdd0 = out.accel[0];
        if let Some(l) = self.latency.as_mut() {
            l.push(&out.stages);
        }
        for i in 0..4 {
            self.peaks.input[i] = self.peaks.input[i].max(u0[i].abs());
        }
        self.step += 1;
        if !self.schedule.is_constant() {
            self.theta = self.schedule.theta_at(self.step);
        }
        if let Err(reason) = check_plant(&self.plant) {
            self.failure = Some(Divergence {
                time: out.t_next,
                reason: format!("the simulated drone itself diverged: {reason}"),
            });
        } else {
            self.noise = self.noise_source.draw();
            self.track_angles();
        }
    }

    /// Steps taken.
    pub fn steps_taken(&self) -> u64 {
        self.step
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.h
    }

    /// The state [q, q̇].
    pub fn state(&self) -> &PlantState {
        &self.plant
    }

    /// The true Θ now (of the current step; it follows `plant.events`).
    pub fn theta(&self) -> &Theta {
        &self.theta
    }

    /// The noise of the current sample.
    pub fn noise(&self) -> &MeasurementNoise {
        &self.noise
    }

    /// Peak inputs and angles so far.
    pub fn peaks(&self) -> Peaks {
        self.peaks
    }

    /// Set when the drone itself diverged: a state component non-finite or beyond 10⁵, or
    /// |φ| or |θ| beyond 90° (it flipped).
    pub fn failure(&self) -> Option<&Divergence> {
        self.failure.as_ref()
    }
}

/// The sample at time `t` of a drone in state `plant` whose sensors report `sensed` (`plant`
/// itself without latency) plus `noise`.
pub(super) fn sample_of(
    t: f64,
    plant: &PlantState,
    sensed: &PlantState,
    noise: &MeasurementNoise,
) -> Sample {
    let q: [f64; N] = plant[..N].try_into().unwrap();
    let qd: [f64; N] = plant[N..].try_into().unwrap();
    Sample {
        t,
        q,
        qd,
        y: core::array::from_fn(|i| sensed[i] + noise.q[i]),
        yd: core::array::from_fn(|i| sensed[N + i] + noise.qd[i]),
    }
}

/// Instructions per step of the drone and the shared work (noise, η, reference, metrics):
/// callgrind, x86-64, comparable to `CaseInfo::cost` (for sharing cases among workers,
/// each of which simulates its own drone).
pub const DRONE_COST: u32 = 7300;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drone_tilted_beyond_90_degrees_has_diverged() {
        let mut y = [0.0; 2 * N];
        y[3] = 89.9_f64.to_radians();
        y[4] = -89.9_f64.to_radians();
        assert_eq!(check_plant(&y), Ok(()));
        y[3] = 91.0_f64.to_radians();
        let e = check_plant(&y).unwrap_err();
        assert!(e.starts_with("roll φ = 91.0° beyond ±90°"), "{e}");
        y[3] = 0.0;
        y[4] = -247.0_f64.to_radians();
        let e = check_plant(&y).unwrap_err();
        assert!(e.starts_with("pitch θ = -247.0° beyond ±90°"), "{e}");
        // Yaw may turn freely.
        y[4] = 0.0;
        y[5] = 4.0;
        assert_eq!(check_plant(&y), Ok(()));
    }
}
