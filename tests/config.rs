//! Bad scenarios are rejected with an error naming the field; good ones round-trip.
#![allow(clippy::needless_range_loop)]

use cloe_drone::Scenario;

/// (JSON, field the error must name, a word the message must contain).
const BAD: &[(&str, &str, &str)] = &[
    (r#"{"dt": 0}"#, "dt", "(0"),
    (r#"{"dt": -0.001}"#, "dt", "(0"),
    (r#"{"dt": 0.005}"#, "dt", "stiffest pole"),
    (r#"{"dt": "fast"}"#, "dt", "invalid type"),
    (r#"{"horizon": 0}"#, "horizon", "(0"),
    (r#"{"horizon": 1e9}"#, "horizon", "3600"),
    (r#"{"dt": 0.0001, "horizon": 3000}"#, "horizon", "steps"),
    (
        r#"{"dt": 1e-9}"#,
        "dt",
        "dt ≥ 5.000e-6 s for horizon = 100 s",
    ),
    (
        r#"{"dt": 0.001, "horizon": 0.0004}"#,
        "horizon",
        "horizon ≥ 5.000e-4 s for dt = 1.000e-3 s",
    ),
    (r#"{"seed": 9007199254740993}"#, "seed", "9007199254740991"),
    (r#"{"seed": -1}"#, "seed", "invalid value"),
    (r#"{"record_every": 0}"#, "record_every", "[1,"),
    (r#"{"metrics_start": 200}"#, "metrics_start", "horizon"),
    (r#"{"bogus": 1}"#, "bogus", "unknown field"),
    (
        r#"{"cases": {"physics": {"gama": [1]}}}"#,
        "cases.physics.gama",
        "unknown field",
    ),
    (
        r#"{"cases": {"physics": {"gamma": [1, 2, 3]}}}"#,
        "cases.physics.gamma",
        "length",
    ),
    (
        r#"{"cases": {"physics": {"gamma": [20,20,2000,2000,2000,20,20,20,-1]}}}"#,
        "cases.physics.gamma[8]",
        "[0,",
    ),
    (
        r#"{"cases": {"admittance": {"lambda1": [20,20,20,20,20,0]}}}"#,
        "cases.admittance.lambda1[5]",
        "(0",
    ),
    (
        r#"{"cases": {"admittance": {"lambda2": [2,2,20,2,2,2]}}}"#,
        "cases.admittance.lambda2[2]",
        "Λ1 ≠ Λ2",
    ),
    (
        r#"{"cases": {"nested": {"lambda": [5,5,5,100,100,5000]}}}"#,
        "dt",
        "stiffest pole",
    ),
    (
        r#"{"cases": {"physics": {"enabled": false}, "admittance": {"enabled": false}, "nested": {"enabled": false}}}"#,
        "cases",
        "at least one",
    ),
    (
        r#"{"plant": {"theta": [0,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81]}}"#,
        "plant.theta[0]",
        "1/m",
    ),
    (
        r#"{"plant": {"physical": {"mass": -1, "drag": 0.1, "ixx": 0.01, "iyy": 0.01, "izz": 0.02, "g": 9.81}}}"#,
        "plant.physical.mass",
        "(0",
    ),
    (
        r#"{"plant": {"physical": {"mass": 1}}}"#,
        "plant.physical",
        "missing field",
    ),
    (r#"{"plant": {"mass": 1}}"#, "plant.mass", "unknown field"),
    (
        r#"{"reference": {"position": "paper", "yaw": {"constant": 0}, "switch": {"at": 500, "position": {"hover": [0,0,1]}}}}"#,
        "reference.switch.at",
        "horizon",
    ),
    (
        r#"{"reference": {"position": "paper", "yaw": {"constant": 0}, "switch": {"at": 5, "position": {"hover": [0,0,1e9]}}}}"#,
        "reference.switch.position.hover[2]",
        "[-10000",
    ),
    (r#"{"alarm": {"threshold": 1}}"#, "alarm.threshold", "(1"),
    (r#"{"alarm": {"window": 0.0001}}"#, "alarm.window", "window"),
    (
        r#"{"alarm": {"window": 1, "baseline": 0.5}}"#,
        "alarm.baseline",
        "baseline",
    ),
    (
        r#"{"alarm": {"floor": [0,1,1,1,1,1]}}"#,
        "alarm.floor[0]",
        "(0",
    ),
    (
        r#"{"alarm": {"treshold": 5}}"#,
        "alarm.treshold",
        "unknown field",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": -1, "scale": {"mass": 0.7}}]}}"#,
        "plant.events[0].at",
        "[0,",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": 200, "scale": {"mass": 0.7}}]}}"#,
        "plant.events[0].at",
        "horizon",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": 10, "scale": {"weight": 0.7}}]}}"#,
        "plant.events[0].scale.weight",
        "unknown field",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": 10, "scale": {"mass": 0}}]}}"#,
        "plant.events[0].scale.mass",
        "(0",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": 10, "scale": {"ixx": -0.5}}]}}"#,
        "plant.events[0].scale.ixx",
        "(0",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": 10, "scale": {}}]}}"#,
        "plant.events[0].scale",
        "at least one",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": 50, "scale": {"mass": 0.7}}, {"at": 10, "scale": {"mass": 1.2}}]}}"#,
        "plant.events[1]",
        "sorted",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"from": 10, "to": 30, "scale": {"drag": 2}}, {"at": 20, "scale": {"mass": 0.7}}]}}"#,
        "plant.events[1]",
        "overlap",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"from": 30, "to": 10, "scale": {"drag": 2}}]}}"#,
        "plant.events[0].to",
        "from < to",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": 5, "from": 10, "to": 30, "scale": {"drag": 2}}]}}"#,
        "plant.events[0]",
        "a step",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"to": 30, "scale": {"drag": 2}}]}}"#,
        "plant.events[0]",
        "a ramp",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "quadratic_drag": -0.1}}"#,
        "plant.quadratic_drag",
        "[0,",
    ),
    (r#"{"plant": {}}"#, "plant", "exactly one"),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "wind": {"mean": [0, 60, 0]}}}"#,
        "plant.wind.mean[1]",
        "50",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "wind": {"gust_sd": [1, 1, 1], "gust_time": 0.0001}}}"#,
        "plant.wind.gust_time",
        "dt",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "motor_lag": 2}}"#,
        "plant.motor_lag",
        "[0, 1]",
    ),
    (
        r#"{"plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "motor_lag": 0.0002}}"#,
        "plant.motor_lag",
        "dt ≤ 2τ",
    ),
    (
        r#"{"controller": {"feedback": "guessed"}}"#,
        "controller.feedback",
        "measured",
    ),
    (
        r#"{"noise": {"bias": [0,0,0,0,0,0,0,0,0,0,0,1e9]}}"#,
        "noise.bias[11]",
        "1000",
    ),
    (r#"{"noise": {"bias": [0,0,0]}}"#, "noise.bias", "length"),
    (
        r#"{"noise": {"assumed_scale": 0}}"#,
        "noise.assumed_scale",
        "(0",
    ),
    (r#"{"noise": {"delay": -0.001}}"#, "noise.delay", "[0, 1]"),
    (r#"{"noise": {"delay": 2}}"#, "noise.delay", "[0, 1]"),
    (
        r#"{"initial_state": {"q": [0,0,0,2,0,0]}}"#,
        "initial_state.q[3]",
        "1.2",
    ),
    (
        r#"{"noise": {"position_mean_abs": [0.1,0.1,0.005,0.005,0.005,-0.005]}}"#,
        "noise.position_mean_abs[5]",
        "[0,",
    ),
    (
        r#"{"excitation": {"force": [{"amplitude": 1, "frequency": 900}]}}"#,
        "excitation.force[0].frequency",
        "ω·dt",
    ),
    (
        r#"{"excitation": {"tau_psi": [{"amplitude": 1e300, "frequency": 1}]}}"#,
        "excitation.tau_psi[0].amplitude",
        "finite",
    ),
    (
        r#"{"excitation": {"tau_phi": [{"frequency": 1}]}}"#,
        "excitation.tau_phi[0]",
        "amplitude",
    ),
    (
        r#"{"reference": {"yaw": {"sine": {"amplitude": 0.5, "period": 0, "phase": 0, "offset": 0}}}}"#,
        "reference.yaw.sine.period",
        "(0",
    ),
    (
        r#"{"initial_estimate": {"values": [1,2,3,4,5,6,7,8,1e300]}}"#,
        "initial_estimate.values[8]",
        "finite",
    ),
    (
        r#"{"controller": {"kd_att": [6.9, 6.9, 0]}}"#,
        "controller.kd_att[2]",
        "(0",
    ),
    (
        r#"{"cases": {"nested": {"law": {"high_pass_angles": 5}}}}"#,
        "cases.nested.law.high_pass_angles",
        "only Case 1",
    ),
    (
        r#"{"cases": {"physics": {"law": {"high_pass_angles": -1}}}}"#,
        "cases.physics.law.high_pass_angles",
        "(0",
    ),
    (
        r#"{"cases": {"admittance": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "prefilter": 0}}}}}"#,
        "cases.admittance.law.gauss_newton.prefilter",
        "(0, 100]",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "prefilter": 1}}}}}"#,
        "cases.physics.law.gauss_newton.prefilter",
        "exact sensitivity",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "disturbance": 1}}}}}"#,
        "cases.physics.law.gauss_newton.disturbance",
        "exact sensitivity",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "disturbance": -1}}}}}"#,
        "cases.physics.law.gauss_newton.disturbance",
        "(0, 100]",
    ),
    (
        r#"{"cases": {"kalman_full": {"motor_lag": {"prior": 2, "sd": 0.01}}}}"#,
        "cases.kalman_full.motor_lag.prior",
        "[0, 1]",
    ),
    (
        r#"{"cases": {"kalman_full": {"disturbance_walk": 0.1}}}"#,
        "cases.kalman_full.disturbance_walk",
        "needs the disturbance",
    ),
    (
        r#"{"cases": {"kalman_position": {"disturbance": 0}}}"#,
        "cases.kalman_position.disturbance",
        "(0, 100]",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "motor_lag": {"prior": 0.01, "sd": 0.01}}}}}}"#,
        "cases.physics.law.gauss_newton.motor_lag",
        "exact sensitivity",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "motor_lag": {"prior": -0.01, "sd": 0.01}}}}}}"#,
        "cases.physics.law.gauss_newton.motor_lag.prior",
        "[0, 1]",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "latency": {"prior": 0.002, "sd": 0.002}}}}}}"#,
        "cases.physics.law.gauss_newton.latency",
        "exact",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "latency": {"prior": 0.002, "sd": 0.5}}}}}}"#,
        "cases.physics.law.gauss_newton.latency.sd",
        "0.1",
    ),
    (
        r#"{"cases": {"admittance": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "latency": {"prior": 0.002, "sd": 0.002}}}}}}"#,
        "cases.admittance.law.gauss_newton.latency",
        "Case 1",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "observer": 200}}}}}"#,
        "cases.physics.law.gauss_newton.observer",
        "(0, 100]",
    ),
    (
        r#"{"cases": {"nested": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "observer": 3}}}}}"#,
        "cases.nested.law.gauss_newton.observer",
        "Case 1",
    ),
    (
        r#"{"cases": {"physics": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "observer": 3, "disturbance": 1}}}}}"#,
        "cases.physics.law.gauss_newton.observer",
        "disturbance",
    ),
    (
        r#"{"cases": {"nested": {"law": {"gauss_newton": {"prior_sd": 0.5, "sensitivity": "exact", "motor_lag": {"prior": 0.01, "sd": 0}}}}}}"#,
        "cases.nested.law.gauss_newton.motor_lag.sd",
        "(0, 1]",
    ),
    (
        r#"{"cases": {"physics": {"law": {"anneal": {"start": 10, "time": 0}}}}}"#,
        "cases.physics.law.anneal.time",
        "(0",
    ),
    (
        r#"{"cases": {"admittance": {"law": {"projection": {"lower": [1,1,1,1,1,1,1,1,1], "upper": [2,2,2,2,2,2,2,2,0]}}}}}"#,
        "cases.admittance.law.projection.upper[8]",
        "lower[8]",
    ),
    (r#"{"monitor_window": 0}"#, "monitor_window", "[dt,"),
    (r#"[1, 2]"#, "", "JSON object"),
    (r#"{"dt": 0.001"#, "", "EOF"),
];

#[test]
fn each_bad_field_is_named() {
    for (json, field, word) in BAD {
        let e = Scenario::from_json(json).expect_err(json);
        let msg = e.to_string();
        assert!(
            e.field == *field || (field.is_empty() && (e.field.is_empty() || e.field == ".")),
            "{json}: expected field `{field}`, got `{}` ({msg})",
            e.field
        );
        assert!(msg.contains(word), "{json}: message lacks `{word}`: {msg}");
        assert!(!msg.contains('\n'), "one line: {msg}");
    }
}

#[test]
fn partial_configs_take_defaults_and_presets_are_valid() {
    let s = Scenario::from_json(r#"{"seed": 7, "cases": {"nested": {"enabled": false}}}"#).unwrap();
    assert_eq!(s.seed, 7);
    assert!(!s.cases.nested.enabled);
    assert_eq!(s.cases.physics, Scenario::default().cases.physics);
    for p in Scenario::PRESETS {
        let s = Scenario::preset(p).unwrap();
        s.validate().unwrap();
        assert_eq!(Scenario::from_json(&s.to_json()).unwrap(), s);
    }
    assert!(Scenario::preset("nope").is_none());
    // Physical quantities give the printed Θ to print precision.
    let s = Scenario::from_json(
        r#"{"plant": {"physical": {"mass": 0.56, "drag": 0.1, "ixx": 0.0142, "iyy": 0.0142, "izz": 0.0284, "g": 9.81}}}"#,
    )
    .unwrap();
    let t = s.theta_true();
    assert!((t[0] - 1.7857).abs() < 1e-4 && (t[2] - 70.4225).abs() < 1e-3);
}

#[test]
fn history_beyond_the_memory_budget_is_refused_naming_record_every() {
    use cloe_drone::scenario::validate::MAX_HISTORY_BYTES;
    // Every field within its own range, but 1.8e7 samples × 64 series × 8 bytes ≈ 8.6 GB.
    let json = r#"{"horizon": 3600, "dt": 0.0002, "record_every": 1}"#;
    let e = Scenario::from_json(json).expect_err(json);
    let msg = e.to_string();
    assert_eq!(e.field, "record_every", "{msg}");
    for word in ["record_every", "horizon", "dt", "MB", "1000000]"] {
        assert!(msg.contains(word), "message lacks `{word}`: {msg}");
    }
    assert!(!msg.contains('\n'), "one line: {msg}");
    // The smallest record_every the message names is accepted, one less is not.
    let lo: u32 = msg
        .split("must be in [")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no lower bound in: {msg}"));
    let with = |k: u32| format!(r#"{{"horizon": 3600, "dt": 0.0002, "record_every": {k}}}"#);
    let ok = Scenario::from_json(&with(lo)).expect("the named lower bound is accepted");
    assert!(ok.history_bytes() <= MAX_HISTORY_BYTES);
    assert!(Scenario::from_json(&with(lo - 1)).is_err());
    // The default scenario is far below the budget; its series count is 1 + 12 + per case.
    let d = Scenario::default();
    assert!(d.history_bytes() < MAX_HISTORY_BYTES / 100);
    let per_case: u64 = d
        .cases
        .all()
        .iter()
        .filter(|c| c.enabled())
        .map(|c| 15 + c.info().theory.len() as u64)
        .sum();
    assert_eq!(d.history_series(), 13 + per_case);
}

/// Numbers survive the scenario's JSON exactly (serde_json's `float_roundtrip`): without it
/// a value such as 0.010650005325002663 came back one unit in the last place off, so a shared
/// link or a saved scenario could change a run.
#[test]
fn numbers_round_trip_through_json_exactly() {
    let vals = [
        0.010650005325002663,
        0.1 + 0.2,
        1.0 / 3.0,
        2.0f64.sqrt(),
        1e-300,
        6.02e5,
        0.7280058240465923,
        0.035499967340030046,
        0.019880009940004967,
    ];
    let mut s = Scenario::paper();
    s.initial_estimate = cloe_drone::scenario::InitialEstimate::Values(vals);
    let back = Scenario::from_json(&s.to_json()).unwrap();
    assert_eq!(back, s);
}
