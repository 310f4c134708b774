//! The drone's parameter schedule (`plant.events`): Θ(t) follows it at step granularity,
//! Table II is against the final truth, a tracking estimator recovers after a step, and a
//! schedule re-flies the drone on re-runs while one-case re-runs replay its Θ(t).
#![allow(clippy::needless_range_loop)]

use cloe_drone::analysis::tracking::tracking;
use cloe_drone::inputs::schedule::{PlantEvent, Scale};
use cloe_drone::model::quadcopter::{N, THETA_PAPER};
use cloe_drone::scenario::NoiseConfig;
use cloe_drone::scenario::prior::paper_drone;
use cloe_drone::{Report, Scenario, Simulation};

fn mass(f: f64) -> Scale {
    Scale {
        mass: Some(f),
        ..Scale::default()
    }
}

fn drag(f: f64) -> Scale {
    Scale {
        drag: Some(f),
        ..Scale::default()
    }
}

/// 10 s of the paper's flight, every step recorded: a step of m × 0.8 at 2 s and a ramp of
/// A × 2 from 4 to 8 s.
fn scheduled() -> Scenario {
    let mut s = Scenario::paper().only_case(1);
    s.horizon = 10.0;
    s.record_every = 1;
    s.plant.events = vec![
        PlantEvent::step(2.0, mass(0.8)),
        PlantEvent::ramp(4.0, 8.0, drag(2.0)),
    ];
    s
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn theta_follows_the_schedule_step_exactly_at_its_step_ramp_linear() {
    let s = scheduled();
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    let h = sim.history();
    let th1 = &h.theta_true[0];
    let th2 = &h.theta_true[1];
    assert_eq!(th1.len(), h.t.len());
    // The step: Θ of step k is the old one for k < 2000 and the new one from k = 2000 on.
    assert_eq!(th1[1999], THETA_PAPER[0]);
    assert_eq!(th1[2000], THETA_PAPER[0] / 0.8);
    assert!(th1[2000..].iter().all(|&v| v == THETA_PAPER[0] / 0.8));
    assert!(th1[..2000].iter().all(|&v| v == THETA_PAPER[0]));
    // θ2 = A/m: × 1/0.8 at the step, then × (1 + (t − 4)/4) on the ramp, × 2 after it.
    for (k, &t) in h.t.iter().enumerate() {
        let ramp = ((t - 4.0) / 4.0).clamp(0.0, 1.0);
        let m = if k >= 2000 { 0.8 } else { 1.0 };
        let want = THETA_PAPER[1] * (1.0 + ramp) / m;
        assert!(close(th2[k], want), "θ2 at t = {t}: {} vs {want}", th2[k]);
    }
    // Linear: equal increments over the ramp.
    let d1 = th2[5000] - th2[4000];
    let d2 = th2[6000] - th2[5000];
    assert!(close(d1, d2) && d1 > 0.0);
    // Nothing else moves (the inertias, θ9).
    for k in 2..9 {
        assert!(
            h.theta_true[k].iter().all(|&v| v == THETA_PAPER[k]),
            "θ{}",
            k + 1
        );
    }
}

#[test]
fn table_ii_is_against_the_final_truth() {
    let s = scheduled();
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    let r = Report::of(&sim);
    let fin = s.theta_final();
    assert_ne!(fin, s.theta_true());
    assert_eq!(r.cases[0].theta_true, fin);
    assert_eq!(*sim.theta_true(), fin);
    let est = r.cases[0].theta_hat;
    let want = 100.0 * (est[0] - fin[0]).abs() / fin[0];
    assert_eq!(r.cases[0].theta_err_pct[0], want);
}

#[test]
fn no_events_no_truth_series_and_no_tracking() {
    let mut s = Scenario::paper().only_case(1);
    s.horizon = 1.0;
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    assert!(sim.history().theta_true.iter().all(Vec::is_empty));
    assert!(tracking(&sim).is_empty());
}

/// Case 1 with the paper's law, noise-free, m × 0.8 at 50 s (θ1 = 1/m and θ2 = A/m change).
/// Measured (2026-12-14): θ1 back within 5 % and staying 11.1 s after the step, θ2 26.4 s.
#[test]
fn case1_recovers_a_mass_step_on_a_noise_free_run() {
    let mut s = Scenario::paper().only_case(1);
    s.noise = NoiseConfig {
        position_mean_abs: [0.0; N],
        velocity_mean_abs: [0.0; N],
        ..NoiseConfig::default()
    };
    s.plant.events = vec![PlantEvent::step(50.0, mass(0.8))];
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let t = tracking(&sim);
    assert_eq!(t.len(), 1);
    let params = &t[0].cases[0].params;
    let ks: Vec<usize> = params.iter().map(|p| p.theta).collect();
    assert_eq!(ks, vec![1, 2], "the step changes θ1 and θ2 only");
    let (p1, p2) = (&params[0], &params[1]);
    assert_eq!(p1.truth_after, THETA_PAPER[0] / 0.8);
    // The step sends θ̂1 20 % off the new truth (it was within 0.1 % of the old one).
    assert!(p1.peak_error_pct > 19.0, "{}", p1.peak_error_pct);
    let r1 = p1.recovery_s.expect("θ1 recovers");
    let r2 = p2.recovery_s.expect("θ2 recovers");
    assert!(r1 > 5.0 && r1 <= 15.0, "θ1 recovery {r1} s");
    assert!(r2 > 10.0 && r2 <= 35.0, "θ2 recovery {r2} s");
    let r = Report::of(&sim);
    assert!(r.cases[0].theta_err_pct[0] < 1.0);
}

#[test]
fn the_schedule_is_part_of_the_drone_and_replays_exactly() {
    let mut base = scheduled();
    base.record_every = 7;
    base.seed = 4;
    let mut both = base.clone();
    both.cases.nested.enabled = true;
    // A one-case change replays the case against the recorded drone and its Θ(t).
    let mut sim = Simulation::recording(both.clone()).unwrap();
    sim.step_n(6000);
    let mut next = both.clone();
    next.cases.physics.gamma[0] = 30.0;
    let rerun = sim.update(next.clone()).unwrap();
    assert!(!rerun.drone);
    assert_eq!(rerun.cases, vec![1]);
    let mut fresh = Simulation::new(next).unwrap();
    fresh.step_n(6000);
    assert_eq!(sim.history(), fresh.history());
    assert_eq!(Report::of(&sim), Report::of(&fresh));
    // Changing the schedule re-flies the drone.
    let mut other = both.clone();
    other.plant.events[0] = PlantEvent::step(3.0, mass(0.8));
    assert!(!both.same_drone(&other));
    assert!(sim.update(other).unwrap().drone);
}

#[test]
fn the_schedule_round_trips_through_json_and_presets_are_valid() {
    let s = Scenario::preset("payload").unwrap();
    s.validate().unwrap();
    let json = s.to_json();
    assert!(json.contains("\"events\""));
    assert_eq!(Scenario::from_json(&json).unwrap(), s);
    // Without events the plant's JSON is as before: only `theta` or `physical`.
    let plain = serde_json::to_value(&Scenario::paper().plant).unwrap();
    assert_eq!(plain.as_object().unwrap().len(), 1);
    // The payload's drop: m, Ixx, Iyy, Izz × 0.7; the drone after it is the paper's.
    let (fin, paper) = (s.theta_final(), paper_drone().theta());
    for k in 0..9 {
        assert!(
            (fin[k] - paper[k]).abs() <= 1e-12 * paper[k].abs().max(1.0),
            "θ{}",
            k + 1
        );
    }
}
