//! The intent-change alarm: a reference switch the drone follows and the estimators' models
//! do not, and the detector on each case's output error (`src/alarm.rs`).
#![allow(clippy::needless_range_loop)]

use cloe_drone::inputs::reference::{PositionReference, ReferenceSwitch};
use cloe_drone::model::quadcopter::N;
use cloe_drone::scenario::NoiseConfig;
use cloe_drone::sim::drone::{Drone, DroneStep, ExoClock};
use cloe_drone::{Report, Scenario, Simulation};

fn noise_free(mut s: Scenario) -> Scenario {
    s.noise = NoiseConfig {
        position_mean_abs: [0.0; N],
        velocity_mean_abs: [0.0; N],
        ..NoiseConfig::default()
    };
    s
}

fn nominal() -> Scenario {
    let mut s = noise_free(Scenario::paper());
    s.alarm.enabled = true;
    s
}

fn switched(mut s: Scenario, at: f64) -> Scenario {
    s.reference.switch = Some(ReferenceSwitch {
        at,
        position: PositionReference::Hover([-2.0, 0.0, 2.0]),
    });
    s
}

#[test]
fn the_drone_flies_the_switch_and_the_estimators_see_the_old_reference() {
    let mut a = Scenario::paper();
    a.horizon = 3.0;
    let b = switched(a.clone(), 1.0);
    assert!(!a.same_drone(&b));
    let (mut da, mut db) = (Drone::new(&a), Drone::new(&b));
    let (mut sa, mut sb) = (DroneStep::default(), DroneStep::default());
    let mut old = ExoClock::new(&a);
    for k in 0..3000 {
        da.step(&mut sa);
        db.step(&mut sb);
        // What the estimators are given is the reference without the switch.
        assert_eq!(sb.exo, old.next_step(), "step {k}");
        if k < 999 {
            assert_eq!(
                da.state(),
                db.state(),
                "same flight before the switch, step {k}"
            );
        }
    }
    assert_ne!(
        da.state(),
        db.state(),
        "the drone followed the new reference"
    );
}

/// Measured (2026-12-14, noise-free paper flight from Θ̂(0) = 0.5·Θ, switch to a hover at
/// (−2, 0, 2) m at 60 s): no alarm before the switch; alarms 0.15 s (Case 1), 0.18 s (Case 2),
/// 0.18 s (Case 3) after it.
#[test]
fn noise_free_no_alarm_in_nominal_flight_and_the_switch_is_detected_within_half_a_second() {
    let mut sim = Simulation::new(nominal()).unwrap();
    sim.run_to_end();
    for (c, h) in sim.case_numbers().iter().zip(&sim.history().cases) {
        assert!(h.alarms.is_empty(), "Case {c}: {:?}", h.alarms);
    }
    let r = Report::of(&sim);
    assert!(
        r.cases
            .iter()
            .all(|c| c.alarm.as_ref().unwrap().false_alarms == 0)
    );

    let mut sim = Simulation::new(switched(nominal(), 60.0)).unwrap();
    sim.run_to_end();
    for (c, h) in sim.case_numbers().iter().zip(&sim.history().cases) {
        let first = *h
            .alarms
            .first()
            .unwrap_or_else(|| panic!("Case {c}: no alarm"));
        assert!(
            (60.0..=60.5).contains(&first),
            "Case {c}: first alarm at {first} s"
        );
    }
    let r = Report::of(&sim);
    for c in &r.cases {
        let a = c.alarm.as_ref().unwrap();
        assert_eq!(a.switch_at, Some(60.0));
        assert_eq!(a.false_alarms, 0);
        let d = a.detection_delay_s.unwrap();
        assert!(d > 0.05 && d <= 0.5, "Case {}: {d}", c.case);
    }
}

#[test]
fn without_the_detector_there_are_no_alarms_and_the_switch_alone_changes_only_the_drone() {
    let mut s = switched(Scenario::paper(), 1.0);
    s.horizon = 2.0;
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    assert!(sim.history().cases.iter().all(|h| h.alarms.is_empty()));
    assert!(Report::of(&sim).cases.iter().all(|c| c.alarm.is_none()));
    // The detector settings are the cases' (a shared case setting): a change re-runs every
    // case against the recorded drone, and equals a fresh run.
    let mut rec = Simulation::recording(s.clone()).unwrap();
    rec.run_to_end();
    let mut on = s.clone();
    on.alarm.enabled = true;
    on.alarm.start = 0.5;
    let rerun = rec.update(on.clone()).unwrap();
    assert!(!rerun.drone);
    assert_eq!(rerun.cases, vec![1, 2, 3]);
    let mut fresh = Simulation::new(on).unwrap();
    fresh.run_to_end();
    assert_eq!(rec.history(), fresh.history());
    assert_eq!(Report::of(&rec), Report::of(&fresh));
}

/// `alarm.hold` (the `intent` preset's): at a case's first alarm its update law stops — Θ̂
/// is the same at the end of the run as at the alarm, bit for bit — and the report gives the
/// time; the paper's Case 1, which keeps learning from the model's wrong reference without
/// it, then no longer diverges (without the hold it diverged at 78.4 s on seed 1). On the
/// nominal flight (no switch, no alarm) the option changes no bit.
#[test]
fn an_alarm_holds_the_estimates_and_keeps_the_intent_preset_from_diverging() {
    let run = |hold: bool| {
        let mut s = Scenario::preset("intent").unwrap();
        s.alarm.hold = hold;
        let mut sim = Simulation::new(s).unwrap();
        let mut at_alarm = vec![None; 3];
        while !sim.done() {
            sim.step_once();
            for (i, c) in sim.cases().iter().enumerate() {
                if c.held_at.is_some() && at_alarm[i].is_none() {
                    at_alarm[i] = Some(c.estimator.theta_hat());
                }
            }
        }
        (Report::of(&sim), at_alarm)
    };
    let (r, _) = run(false);
    assert!(r.cases[0].diverged, "Case 1 diverges without the hold");
    assert!(r.cases.iter().all(|c| c.estimates_held_at.is_none()));
    let (r, at_alarm) = run(true);
    let switch = cloe_drone::scenario::presets::INTENT_SWITCH_S;
    for (c, th) in r.cases.iter().zip(&at_alarm) {
        assert!(!c.diverged, "Case {} diverged", c.case);
        let t = c.estimates_held_at.expect("held");
        assert!(
            (switch..switch + 1.0).contains(&t),
            "Case {} held at {t}",
            c.case
        );
        assert_eq!(
            Some(c.theta_hat),
            *th,
            "Case {}: Θ̂ moved after the hold",
            c.case
        );
    }
    let nominal = |hold: bool| {
        let mut s = Scenario::preset("intent").unwrap();
        s.reference.switch = None;
        s.alarm.hold = hold;
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        Report::of(&sim)
    };
    let (a, b) = (nominal(true), nominal(false));
    for (x, y) in a.cases.iter().zip(&b.cases) {
        assert_eq!(x.estimates_held_at, None);
        assert_eq!(x.theta_hat, y.theta_hat);
    }
}
