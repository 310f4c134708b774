//! The simulated drone's deviations from the estimators' model class beyond the quadratic
//! drag: the wind its drag acts against (`plant.wind`), a first-order lag of its motors
//! (`plant.motor_lag`) and a controller that flies on the measured state
//! (`controller.feedback = "measured"`). A drone with none of them is simulated by
//! [`crate::sim::drone::plant_closed_loop`] as before, bit for bit; with any of them, by
//! [`World::derivative`] on the extended state [q, q̇, u_delivered].

use crate::inputs::noise::MeasurementNoise;
use crate::inputs::wind::Gusts;
use crate::model::controller::{Exogenous, Feedback, Gains, closed_loop};
use crate::model::quadcopter::{N, Regressor, Theta};
use crate::scenario::Scenario;

/// The acceleration of the unmodelled drag force −c·‖v‖·v (c in kg/m, v the airspeed
/// [ẋ, ẏ, ż] − w in m/s) on a drone with θ1 = 1/m: −c·θ1·‖v‖·v (m/s²).
#[inline]
pub fn quadratic_drag_accel(c: f64, theta1: f64, v: &[f64; 3]) -> [f64; 3] {
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|vi| -c * theta1 * speed * vi)
}

/// Size of the extended state [q (6), q̇ (6), u delivered (4)].
pub const M: usize = 2 * N + 4;

/// The extended state [q, q̇, u delivered] (m, rad, m/s, rad/s, then N and N·m).
pub type WorldState = [f64; M];

/// The q and q̇ parts of the extended state `y`.
fn position_velocity(y: &WorldState) -> (&[f64; N], &[f64; N]) {
    (y[..N].try_into().unwrap(), y[N..2 * N].try_into().unwrap())
}

/// The deviations of one scenario's drone, and the wind's state.
#[derive(Clone, Debug)]
pub struct World {
    /// Motor time constant τ (s); 0 = the command is delivered at once.
    lag: f64,
    /// c (kg/m) of the quadratic drag −c·‖v − w‖·(v − w).
    quadratic_drag: f64,
    /// The controller flies on q + n, q̇ + n̆ (the sample held over the step).
    measured: bool,
    gusts: Option<Gusts>,
}

impl World {
    /// The deviations of (validated) scenario `s`, or `None` if it has none of the three.
    pub fn new(s: &Scenario) -> Option<Self> {
        let measured = s.controller.feedback == Feedback::Measured;
        if s.plant.wind.is_none() && s.plant.motor_lag == 0.0 && !measured {
            return None;
        }
        Some(Self {
            lag: s.plant.motor_lag,
            quadratic_drag: s.plant.quadratic_drag,
            measured,
            gusts: s.plant.wind.as_ref().map(|w| Gusts::new(w, s.seed, s.dt)),
        })
    }

    /// The wind of the current step (m/s), held over it.
    pub fn wind(&self) -> [f64; 3] {
        self.gusts.as_ref().map_or([0.0; 3], Gusts::now)
    }

    /// Moves the wind to the next step.
    pub fn advance(&mut self) {
        if let Some(g) = self.gusts.as_mut() {
            g.advance();
        }
    }

    /// The extended state at the start of a flight from [q, q̇] = `plant`: the motors
    /// deliver what the controller commands then (a drone already flying, not one whose
    /// motors spin up at t = 0).
    pub fn start(
        &self,
        gains: &Gains,
        theta: &Theta,
        plant: &[f64; 2 * N],
        exo: &Exogenous,
        noise: &MeasurementNoise,
    ) -> WorldState {
        let mut y = [0.0; M];
        y[..2 * N].copy_from_slice(plant);
        let u = self.command(gains, theta, &y, exo, noise);
        y[2 * N..].copy_from_slice(&u);
        y
    }

    /// The controller's command [F, τφ, τθ, τψ] at the extended state `y`: on the true
    /// state, or on the measured one (`noise` added).
    fn command(
        &self,
        gains: &Gains,
        theta: &Theta,
        y: &WorldState,
        exo: &Exogenous,
        noise: &MeasurementNoise,
    ) -> [f64; 4] {
        let (q, qd) = position_velocity(y);
        let (mut q, mut qd) = (*q, *qd);
        if self.measured {
            for i in 0..N {
                q[i] += noise.q[i];
                qd[i] += noise.qd[i];
            }
        }
        closed_loop(gains, theta, &q, &qd, exo).u
    }

    /// d/dt of the extended state under wind `w` (m/s): q̈ = Φ(q, q̇, u)ᵀΘ + θ2·w on x, y, z
    /// (the model's linear drag −θ2·q̇ acts on the airspeed q̇ − w) plus the quadratic drag
    /// on the airspeed; u̇ = (u_c − u)/τ with u_c the controller's command (with τ = 0, u =
    /// u_c and u̇ = 0). Also returns u_c.
    pub fn derivative(
        &self,
        gains: &Gains,
        theta: &Theta,
        y: &WorldState,
        exo: &Exogenous,
        noise: &MeasurementNoise,
        w: &[f64; 3],
    ) -> (WorldState, [f64; 4]) {
        let command = self.command(gains, theta, y, exo, noise);
        let (q, qd) = position_velocity(y);
        let delivered: [f64; 4] = if self.lag > 0.0 {
            y[2 * N..].try_into().unwrap()
        } else {
            command
        };
        let mut acc = Regressor::new(q, qd, &delivered).apply(theta);
        for i in 0..3 {
            acc[i] += theta[1] * w[i];
        }
        if self.quadratic_drag != 0.0 {
            let air = [qd[0] - w[0], qd[1] - w[1], qd[2] - w[2]];
            let d = quadratic_drag_accel(self.quadratic_drag, theta[0], &air);
            for i in 0..3 {
                acc[i] += d[i];
            }
        }
        let mut dy = [0.0; M];
        dy[..N].copy_from_slice(qd);
        dy[N..2 * N].copy_from_slice(&acc);
        if self.lag > 0.0 {
            for j in 0..4 {
                dy[2 * N + j] = (command[j] - delivered[j]) / self.lag;
            }
        }
        (dy, command)
    }
}
