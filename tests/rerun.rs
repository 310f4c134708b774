//! Incremental re-runs: `Simulation::update` re-runs only the cases whose settings changed,
//! against the recorded drone, and gives the bits of a fresh run of the new scenario.

use cloe_drone::scenario::InitialEstimate;
use cloe_drone::{Report, Scenario, Simulation};

fn base() -> Scenario {
    let mut s = Scenario::paper();
    s.horizon = 3.0;
    s.record_every = 7;
    s.seed = 9;
    s.monitor_window = 1.0;
    s
}

/// Steps `sim` to `steps` and checks it equals a fresh recording run of its scenario there,
/// then that both stay equal to the horizon.
fn assert_same_as_fresh(mut sim: Simulation, steps: u64, what: &str) {
    let mut fresh = Simulation::new(sim.scenario().clone()).unwrap();
    fresh.step_n(steps);
    assert_eq!(sim.steps_taken(), fresh.steps_taken(), "{what}");
    assert_eq!(sim.history(), fresh.history(), "{what}: history");
    assert_eq!(Report::of(&sim), Report::of(&fresh), "{what}: report");
    sim.run_to_end();
    fresh.run_to_end();
    assert_eq!(sim.history(), fresh.history(), "{what}: history at the end");
    assert_eq!(
        Report::of(&sim),
        Report::of(&fresh),
        "{what}: report at the end"
    );
}

/// A change of the scenario: its name, the edit, the cases expected to re-run.
type Change = (&'static str, Box<dyn Fn(&mut Scenario)>, Vec<u8>);

fn changes() -> Vec<Change> {
    vec![
        (
            "Case 2 Γ",
            Box::new(|s| s.cases.admittance.gamma[0] = 40.0),
            vec![2],
        ),
        (
            "Case 1 law",
            Box::new(|s| s.cases.physics.law.normalize = Some(0.01)),
            vec![1],
        ),
        (
            "Case 3 Λ",
            Box::new(|s| s.cases.nested.lambda[3] = 50.0),
            vec![3],
        ),
        (
            "Case 1 off",
            Box::new(|s| s.cases.physics.enabled = false),
            vec![],
        ),
        (
            "shared Θ̂(0)",
            Box::new(|s| s.initial_estimate = InitialEstimate::Scale(0.7)),
            vec![1, 2, 3],
        ),
        (
            "forecasts",
            Box::new(|s| {
                s.forecast = cloe_drone::sim::forecast::ForecastConfig {
                    enabled: true,
                    every: 0.3,
                    horizons: vec![0.2, 0.9],
                    start: 0.5,
                }
            }),
            vec![1, 2, 3],
        ),
        (
            "metrics window",
            Box::new(|s| s.metrics_start = 1.0),
            vec![1, 2, 3],
        ),
    ]
}

#[test]
fn a_changed_case_is_rerun_alone_and_equals_a_fresh_run() {
    for at in [0, 1234, 3000] {
        for (what, change, expected) in changes() {
            let mut sim = Simulation::recording(base()).unwrap();
            sim.step_n(at);
            let mut next = base();
            change(&mut next);
            let rerun = sim.update(next).unwrap();
            assert!(!rerun.drone, "{what}");
            assert_eq!(rerun.cases, expected, "{what} at step {at}");
            assert_same_as_fresh(sim, at, &format!("{what} at step {at}"));
        }
    }
}

#[test]
fn a_kalman_comparator_is_rerun_alone_and_equals_a_fresh_run() {
    let compare = || {
        let mut s = base().with_kalman();
        s.horizon = 1.0;
        s
    };
    let mut sim = Simulation::recording(compare()).unwrap();
    sim.step_n(600);
    let mut next = compare();
    next.cases.kalman_position.accel_noise[2] = 0.01;
    let rerun = sim.update(next).unwrap();
    assert!(!rerun.drone);
    assert_eq!(rerun.cases, vec![5]);
    assert_same_as_fresh(sim, 600, "Case 5 process noise");
}

#[test]
fn enabling_a_case_replays_it_from_the_start() {
    let sub = base().only_case(2);
    let mut sim = Simulation::recording(sub).unwrap();
    sim.run_to_end();
    let rerun = sim.update(base()).unwrap();
    assert_eq!(rerun.cases, vec![1, 3]);
    assert_eq!(sim.case_numbers(), vec![1, 2, 3]);
    assert_same_as_fresh(sim, 3000, "enable 1 and 3");
}

#[test]
fn a_diverging_case_replays_its_divergence() {
    let mut sim = Simulation::recording(base()).unwrap();
    sim.run_to_end();
    let mut next = base();
    next.cases.physics.gamma = [1e7; 9];
    sim.update(next).unwrap();
    let r = Report::of(&sim);
    assert!(r.cases[0].diverged && !r.cases[1].diverged);
    assert_same_as_fresh(sim, 3000, "diverging Case 1");
}

#[test]
fn a_changed_drone_reruns_everything_from_the_start() {
    let mut sim = Simulation::recording(base()).unwrap();
    sim.step_n(500);
    for change in [
        |s: &mut Scenario| s.seed = 10,
        |s: &mut Scenario| s.noise.position_mean_abs[0] = 0.2,
        |s: &mut Scenario| s.excitation.force[0].amplitude = 3.0,
        |s: &mut Scenario| s.controller.kp_pos[0] = 0.8,
        |s: &mut Scenario| s.horizon = 2.0,
        |s: &mut Scenario| s.plant.quadratic_drag = 0.1,
        |s: &mut Scenario| s.noise.bias[7] = 0.01,
        |s: &mut Scenario| s.noise.assumed_scale = 0.5,
        |s: &mut Scenario| {
            s.plant.events = vec![cloe_drone::inputs::schedule::PlantEvent::step(
                1.0,
                cloe_drone::inputs::schedule::Scale {
                    mass: Some(0.9),
                    ..Default::default()
                },
            )]
        },
    ] {
        let mut next = base();
        change(&mut next);
        let rerun = sim.update(next).unwrap();
        assert!(rerun.drone);
        assert_eq!(rerun.cases, vec![1, 2, 3]);
        assert_eq!(sim.steps_taken(), 0);
        assert!(sim.is_recording());
    }
    // Without a recording, every update starts over.
    let mut plain = Simulation::new(base()).unwrap();
    plain.step_n(10);
    let mut next = base();
    next.cases.admittance.gamma[0] = 40.0;
    assert!(plain.update(next).unwrap().drone);
}

#[test]
fn an_invalid_update_keeps_the_run() {
    let mut sim = Simulation::recording(base()).unwrap();
    sim.step_n(100);
    let before = Report::of(&sim);
    let mut next = base();
    next.cases.nested.lambda[0] = -1.0;
    let e = sim.update(next).unwrap_err();
    assert_eq!(e.field, "cases.nested.lambda[0]");
    assert_eq!(Report::of(&sim), before);
}

#[test]
fn a_rerun_after_the_drone_diverged_equals_a_fresh_run() {
    let bad = || {
        let mut s = Scenario::from_json(
            r#"{"horizon": 10, "excitation": {"force": [{"amplitude": 10000, "frequency": 0.0, "phase": 1.5707963}]}}"#,
        )
        .unwrap();
        s.record_every = 3;
        s
    };
    let mut sim = Simulation::recording(bad()).unwrap();
    sim.run_to_end();
    assert!(sim.plant_failure().is_some() && sim.steps_taken() < sim.steps_total());
    let steps = sim.steps_taken();
    let mut next = bad();
    next.cases.admittance.gamma[0] = 40.0;
    assert_eq!(sim.update(next).unwrap().cases, vec![2]);
    assert_same_as_fresh(sim, steps, "after the drone diverged");
}

#[test]
fn a_rerun_against_a_drone_in_wind_with_motor_lag_and_events_equals_a_fresh_run() {
    let plants = [
        r#"{"theta": [1.7857, 0.1786, 70.4225, 70.4225, 35.2113, -1, 1, 0, 9.81], "wind": {"mean": [1.0, -0.5, 0.0], "gust_sd": [0.5, 0.5, 0.2], "gust_time": 2.0}, "motor_lag": 0.03, "quadratic_drag": 0.1}"#,
        r#"{"theta": [1.7857, 0.1786, 70.4225, 70.4225, 35.2113, -1, 1, 0, 9.81], "events": [{"at": 1.0, "scale": {"mass": 0.8}}]}"#,
    ];
    for plant in plants {
        let scenario = || {
            let mut s = base();
            s.plant = serde_json::from_str(plant).unwrap();
            s
        };
        let mut sim = Simulation::recording(scenario()).unwrap();
        sim.step_n(2500);
        let mut next = scenario();
        next.cases.physics.gamma[0] *= 2.0;
        next.cases.nested.lambda[3] = 50.0;
        let rerun = sim.update(next).unwrap();
        assert!(!rerun.drone);
        assert_eq!(rerun.cases, vec![1, 3]);
        assert_same_as_fresh(sim, 2500, plant);
    }
}
