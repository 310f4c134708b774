//! The second-half metrics (`rms_error_vs_truth_late`, `rms_noise_late`,
//! `noise_attenuation_late`): recomputed here from a history recorded every step, over the
//! samples at t ≥ horizon/2 (and t ≥ `metrics_start`), independently of the accumulator;
//! and kept right by the incremental re-runs of `Simulation::update`.

use cloe_drone::{Report, Scenario, Simulation};

fn base() -> Scenario {
    let mut s = Scenario::paper();
    s.horizon = 3.0;
    s.record_every = 1;
    s.seed = 5;
    s.monitor_window = 1.0;
    s
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
        "{what}: {a:e} (accumulated) vs {b:e} (from the history)"
    );
}

/// Checks the late fields of `sim`'s report against its history (recorded every step).
fn assert_late_matches_history(sim: &Simulation, what: &str) {
    let r = Report::of(sim);
    let h = sim.history();
    let start = sim.effective_scenario().metrics_start;
    let half = r.horizon / 2.0;
    assert_eq!(
        h.t.len() as u64,
        sim.steps_taken() + 1,
        "{what}: every step"
    );
    for (c, ch) in r.cases.iter().zip(&h.cases) {
        let late: Vec<usize> = (0..ch.w[0].len())
            .filter(|&k| h.t[k] >= half && h.t[k] >= start)
            .collect();
        assert_eq!(c.samples_late, late.len() as u64, "{what}: case {}", c.case);
        for i in 0..6 {
            let rms = |f: &dyn Fn(usize) -> f64| {
                (late.iter().map(|&k| f(k) * f(k)).sum::<f64>() / late.len().max(1) as f64).sqrt()
            };
            let truth = rms(&|k| ch.w[i][k] - h.q[i][k]);
            let noise = rms(&|k| h.y[i][k] - h.q[i][k]);
            let w = format!("{what}: case {} coordinate {i}", c.case);
            close(c.rms_error_vs_truth_late[i], truth, &w);
            close(c.rms_noise_late[i], noise, &w);
            match c.noise_attenuation_late[i] {
                Some(a) => close(a, truth / noise, &w),
                None => assert!(noise == 0.0, "{w}: no ratio with noise {noise}"),
            }
        }
    }
}

#[test]
fn the_second_half_rms_equals_the_rms_of_the_recorded_history() {
    let mut sim = Simulation::new(base()).unwrap();
    // Before the half: no late sample yet.
    sim.step_n(1000);
    assert_late_matches_history(&sim, "at 1 s");
    assert!(
        Report::of(&sim)
            .cases
            .iter()
            .all(|c| c.samples_late == 0 && c.noise_attenuation_late.iter().all(Option::is_none))
    );
    sim.step_n(1200);
    assert_late_matches_history(&sim, "at 2.2 s");
    sim.run_to_end();
    assert_late_matches_history(&sim, "at the end");
    let r = Report::of(&sim);
    for c in &r.cases {
        // 1.5 s … 3 s at 1 ms, both ends included.
        assert_eq!(c.samples_late, 1501, "case {}", c.case);
        assert!(c.samples_late < c.samples);
        // The whole run's figures are not the second half's.
        assert_ne!(c.rms_error_vs_truth, c.rms_error_vs_truth_late);
    }
}

#[test]
fn a_metrics_window_starting_after_the_half_bounds_the_second_half() {
    let mut s = base();
    s.metrics_start = 2.0;
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    assert_late_matches_history(&sim, "metrics_start 2 s");
    let r = Report::of(&sim);
    for c in &r.cases {
        // Every sample of the window is then in the second half: the same figures.
        assert_eq!(c.samples_late, c.samples);
        assert_eq!(c.rms_error_vs_truth_late, c.rms_error_vs_truth);
        assert_eq!(c.noise_attenuation_late, c.noise_attenuation);
    }
}

#[test]
fn an_incremental_update_gives_the_second_half_of_a_fresh_run() {
    type Edit = (&'static str, fn(&mut Scenario));
    let edits: [Edit; 2] = [
        ("Case 2 Γ", |s| s.cases.admittance.gamma[0] = 40.0),
        ("metrics window", |s| s.metrics_start = 1.0),
    ];
    // Updated before the half, past it, and at the end.
    for at in [700, 2100, u64::MAX] {
        for (what, edit) in edits {
            let mut sim = Simulation::recording(base()).unwrap();
            sim.step_n(at);
            let mut next = base();
            edit(&mut next);
            let rerun = sim.update(next.clone()).unwrap();
            assert!(!rerun.drone, "{what}: only cases re-run");
            let mut fresh = Simulation::new(next).unwrap();
            fresh.step_n(sim.steps_taken());
            let what = format!("{what}, updated at step {}", sim.steps_taken());
            assert_eq!(Report::of(&sim), Report::of(&fresh), "{what}");
            sim.run_to_end();
            fresh.run_to_end();
            let (a, b) = (Report::of(&sim), Report::of(&fresh));
            assert_eq!(a, b, "{what}: at the end");
            assert!(a.cases.iter().all(|c| c.samples_late == 1501), "{what}");
            assert_late_matches_history(&sim, &what);
        }
    }
}
