//! Measurement latency (`noise.delay`): the sensors report the drone's state of D steps before,
//! D = round(delay / dt). The estimators' measurement at step k and RK4 stage j is the drone's
//! stage-j state of step k − D plus the noise of sample k; before step D the sensors report the
//! drone's state at t = 0. The latency is that of the measurements the estimators receive; the
//! drone's own controller (with `controller.feedback = "measured"`) flies on its sensors
//! without it.

use crate::inputs::step::PlantState;

/// The stage states of the last D steps, oldest first in ring order.
#[derive(Clone, Debug)]
pub struct Latency {
    ring: Vec<[PlantState; 4]>,
    /// The slot of step k − D at step k.
    next: usize,
}

impl Latency {
    /// The whole number of steps of `delay` (s) at step `dt` (s): the nearest one.
    pub fn steps(delay: f64, dt: f64) -> usize {
        if delay <= 0.0 {
            0
        } else {
            (delay / dt).round() as usize
        }
    }

    /// A latency of `steps` steps for a drone starting at `start`, or `None` for 0 steps.
    pub fn new(steps: usize, start: &PlantState) -> Option<Self> {
        (steps > 0).then(|| Self {
            ring: vec![[*start; 4]; steps],
            next: 0,
        })
    }

    /// D, in steps.
    pub fn depth(&self) -> usize {
        self.ring.len()
    }

    /// The stage states the sensors report at the current step: the drone's of D steps before
    /// (its state at t = 0 in all four before step D).
    #[inline]
    pub fn sensed(&self) -> &[PlantState; 4] {
        &self.ring[self.next]
    }

    /// Records the stage states of the step just taken (after [`Latency::sensed`] was read for
    /// it).
    #[inline]
    pub fn push(&mut self, stages: &[PlantState; 4]) {
        self.ring[self.next] = *stages;
        self.next = (self.next + 1) % self.ring.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sensors_report_the_state_of_d_steps_before() {
        let start = [0.5; 12];
        let stage = |k: usize| {
            core::array::from_fn::<PlantState, 4, _>(|j| [k as f64 + 0.1 * j as f64; 12])
        };
        for d in 1..5 {
            let mut l = Latency::new(d, &start).unwrap();
            for k in 0..20 {
                let want = if k < d { [start; 4] } else { stage(k - d) };
                assert_eq!(l.sensed(), &want, "step {k}, delay {d}");
                l.push(&stage(k));
            }
        }
        assert!(Latency::new(0, &start).is_none());
        assert_eq!(Latency::steps(0.005, 0.001), 5);
        assert_eq!(Latency::steps(0.0049, 0.001), 5);
        assert_eq!(Latency::steps(0.0, 0.001), 0);
        assert_eq!(Latency::steps(0.0004, 0.001), 0);
    }
}
