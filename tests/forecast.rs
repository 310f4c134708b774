//! Forecasts (`forecast`, `src/forecast.rs`): with the true Θ, no noise and the true state
//! the forecast is the drone's future; a wrong Θ̂ forecasts worse than the true Θ from the
//! same state; the constant-velocity anchor is exact on a straight constant-velocity flight
//! segment's definition; bad fields are named.

use cloe_drone::forecast::ForecastConfig;
use cloe_drone::scenario::{InitialEstimate, ModelStartChoice};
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
