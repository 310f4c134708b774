//! Forecasts (`forecast`, `src/forecast.rs`): with the true Θ, no noise and the true state
//! the forecast is the drone's future; a wrong Θ̂ forecasts worse than the true Θ from the
//! same state; the constant-velocity anchor is exact on a straight constant-velocity flight
//! segment's definition; bad fields are named.

use cloe_drone::scenario::{InitialEstimate, ModelStartChoice};
use cloe_drone::sim::forecast::ForecastConfig;
use cloe_drone::{Report, Scenario, Simulation};

fn noise_free(mut s: Scenario) -> Scenario {
    s.noise.position_mean_abs = [0.0; 6];
    s.noise.velocity_mean_abs = [0.0; 6];
    s
}

fn forecasting(mut s: Scenario) -> Scenario {
    s.horizon = 30.0;
    s.forecast = ForecastConfig {
        enabled: true,
        every: 0.5,
        horizons: vec![0.5, 2.0, 5.0],
        start: 5.0,
    };
    s
}

#[test]
fn with_the_true_parameters_and_state_the_forecast_is_the_drones_future() {
    // A moving yaw so that every parameter acts; Case 1 and the full Kalman filter, started
    // at the truth with Θ̂ = Θ and no noise: their state stays the drone's.
    let mut s = forecasting(noise_free(Scenario::all_nine().only_case(1)));
    s.cases.kalman_full.enabled = true;
    s.model_start = ModelStartChoice::Truth;
    s.initial_estimate = InitialEstimate::Values(s.theta_true());
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let r = Report::of(&sim);
    for c in &r.cases {
        let f = c.forecast.as_ref().expect("forecast on");
        assert_eq!(f.len(), 3);
        for h in f {
            // Forecasts from t = 5 s every 0.5 s whose time the 30 s run reached.
            let expected = ((30.0 - 5.0 - h.horizon_s) / 0.5).floor() as u64 + 1;
            assert!(
                h.forecasts + 1 >= expected && h.forecasts <= expected,
                "{} forecasts",
                h.forecasts
            );
            let worst = |v: &Option<[f64; 6]>| v.unwrap().iter().fold(0.0_f64, |a, b| a.max(*b));
            assert!(
                worst(&h.rms) <= 1e-9,
                "case {} at {} s: {:?}",
                c.case,
                h.horizon_s,
                h.rms
            );
            assert!(worst(&h.rms_true_theta) <= 1e-9, "{:?}", h.rms_true_theta);
        }
    }
}

#[test]
fn a_wrong_estimate_forecasts_worse_than_the_true_parameters_from_the_same_state() {
    // Case 1 with the paper's law from Θ̂(0) = 0.5·Θ, no noise: at 5 s its θ̂5…θ̂7 are still
    // at half their truth, so its forecasts are worse than the true-Θ anchor.
    let mut s = forecasting(noise_free(Scenario::all_nine().only_case(1)));
    s.forecast.start = 2.0;
    s.horizon = 10.0;
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let r = Report::of(&sim);
    for h in r.cases[0].forecast.as_ref().unwrap() {
        let (m, t) = (
            h.rms_position_m.unwrap(),
            h.rms_position_true_theta_m.unwrap(),
        );
        assert!(
            m > 1.5 * t,
            "at {} s: forecast {m} vs true Θ {t}",
            h.horizon_s
        );
        // Noise-free, the constant-velocity anchor is q + H·q̇ of the truth: it misses the
        // circle's curvature, ≈ H²/2 · |p̈|, nonzero.
        assert!(h.rms_position_constant_velocity_m.unwrap() > 0.0);
    }
}

#[test]
fn bad_forecast_fields_are_named() {
    let bad = [
        (
            r#"{"forecast": {"enabled": true, "horizons": []}}"#,
            "forecast.horizons",
        ),
        (
            r#"{"forecast": {"enabled": true, "horizons": [2, 1]}}"#,
            "forecast.horizons[1]",
        ),
        (
            r#"{"forecast": {"enabled": true, "every": 0}}"#,
            "forecast.every",
        ),
        (
            r#"{"forecast": {"enabled": true, "start": 1000}}"#,
            "forecast.start",
        ),
        (
            r#"{"forecast": {"enabled": true, "horizons": [1, 2, 3, 4, 5]}}"#,
            "forecast.horizons",
        ),
        (
            r#"{"forecast": {"enabled": true, "horizons": [-1]}}"#,
            "forecast.horizons[0]",
        ),
    ];
    for (json, field) in bad {
        let e = Scenario::from_json(json).unwrap_err();
        assert_eq!(e.field, field, "{json}: {e}");
    }
    // Off, its defaults are not checked against a short run.
    let mut s = Scenario::paper();
    s.horizon = 3.0;
    assert!(s.validate().is_ok());
}

/// The forecast paths of the page's ghost curves (`Forecaster::paths`): each recorded path of
/// the longest horizon starts at the case's inferred position at its issue time, has a point
/// every `record_every` steps and one at the horizon, and that one is the forecast scored there.
#[test]
fn the_recorded_forecast_paths_start_at_the_inferred_position_and_end_at_the_scored_forecast() {
    let mut s = Scenario::paper();
    s.cases.kalman_full.enabled = true;
    s.horizon = 20.0;
    s.record_every = 20;
    // 2.37 s = 2370 steps: not a multiple of record_every, so the last interval is shorter.
    s.forecast = ForecastConfig {
        enabled: true,
        every: 1.0,
        horizons: vec![0.5, 2.37],
        start: 5.0,
    };
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    let h = sim.history();
    assert_eq!(sim.cases().len(), 4);
    for (c, run) in sim.cases().iter().enumerate() {
        let p = run.forecaster.as_ref().expect("forecast on").paths();
        // Issued at 5, 6, …, 19 s (the steps of the run), every one recorded.
        assert_eq!(p.times, (5..20).map(f64::from).collect::<Vec<_>>());
        assert_eq!(p.points, 2370 / 20 + 2);
        assert_eq!(p.every_steps, 20);
        assert_eq!(p.values.len(), p.times.len() * p.points * 3);
        for (i, &t) in p.times.iter().enumerate() {
            let r =
                h.t.iter()
                    .position(|&x| (x - t).abs() < 1e-9)
                    .expect("a sample");
            let first = &p.values[3 * i * p.points..][..3];
            for (k, v) in first.iter().enumerate() {
                let w = h.cases[c].w[k][r];
                assert!(
                    (v - w).abs() <= 1e-12,
                    "case {c}, path {i}, coordinate {k}: {v} vs {w}"
                );
            }
            let path = &p.values[3 * i * p.points..][..3 * p.points];
            assert!(path.iter().all(|v| v.is_finite()), "case {c}, path {i}");
        }
    }
    // One forecast (at 5.01 s, due at 7.38 s, a history sample): its path's last point is the
    // forecast scored at 2.37 s, |p̂ − q| = the RMS of that one forecast.
    s.forecast.start = 5.01;
    s.forecast.every = 100.0;
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let r = Report::of(&sim);
    let h = sim.history();
    let due =
        h.t.iter()
            .position(|&x| (x - 7.38).abs() < 1e-9)
            .expect("a sample");
    for (c, run) in sim.cases().iter().enumerate() {
        let p = run.forecaster.as_ref().unwrap().paths();
        assert_eq!(p.times, [5.01]);
        let last = &p.values[3 * (p.points - 1)..][..3];
        let scored = &r.cases[c].forecast.as_ref().unwrap()[1];
        assert_eq!(scored.forecasts, 1);
        let rms = scored.rms.unwrap();
        for (k, v) in last.iter().enumerate() {
            let err = (v - h.q[k][due]).abs();
            assert!(
                (err - rms[k]).abs() <= 1e-12,
                "case {}, coordinate {k}: |p̂ − q| = {err}, scored {}",
                r.cases[c].case,
                rms[k]
            );
        }
    }
}
