//! Deviations from the estimators' model class and wrong noise models: an unmodelled
//! quadratic drag on the drone (`plant.quadratic_drag`), biased sensors (`noise.bias`) and a
//! noise level the estimators are told wrongly (`noise.assumed_scale`).
#![allow(clippy::needless_range_loop)]

use cloe_drone::estimator::{GaussNewton, Sensitivity, UpdateLaw};
use cloe_drone::inputs::noise::NoiseSource;
use cloe_drone::inputs::wind::Wind;
use cloe_drone::model::quadcopter::{N, Physical};
use cloe_drone::sim::drone::{
    exogenous, plant_closed_loop, plant_derivative, quadratic_drag_accel,
};
use cloe_drone::{Report, Scenario, Simulation};

/// The report of scenario `s` flown to its end.
fn report(s: &Scenario) -> Report {
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    Report::of(&sim)
}

/// `compare-robust` with its Kalman comparators alone (Cases 4 and 5), noise seed 1.
fn kalman_robust() -> Scenario {
    let mut s = Scenario::preset("compare-robust").unwrap();
    s.cases.physics.enabled = false;
    s.cases.admittance.enabled = false;
    s.cases.nested.enabled = false;
    s.seed = 1;
    s
}

/// `s` in a steady 3 m/s wind along x, without gusts.
fn in_wind(s: &Scenario) -> Scenario {
    let mut windy = s.clone();
    windy.plant.wind = Some(Wind {
        mean: [3.0, 0.0, 0.0],
        gust_sd: [0.0; 3],
        gust_time: 1.0,
    });
    windy
}

/// A state with a velocity in every direction.
fn state() -> [f64; 2 * N] {
    [
        1.0, -2.0, 5.0, 0.1, -0.05, 0.3, 3.0, -4.0, 1.5, 0.2, 0.1, -0.3,
    ]
}

#[test]
fn the_drones_acceleration_differs_from_the_regressors_by_exactly_the_drag_term() {
    let s = Scenario::paper();
    let theta = s.theta_true();
    let y = state();
    let exo = exogenous(&s, 12.3);
    let c = 0.05;
    let (dy, cl) = plant_closed_loop(&s.controller, &theta, c, &y, &exo);
    // The model class: q̈ = Φ(q, q̇, u)ᵀ Θ, without the drag.
    let model = cl.phi.apply(&theta);
    for i in 0..N {
        assert!((cl.accel[i] - model[i]).abs() <= 1e-12 * model[i].abs().max(1.0));
    }
    let v = [y[6], y[7], y[8]];
    let d = quadratic_drag_accel(c, theta[0], &v);
    for i in 0..3 {
        assert_eq!(dy[N + i], cl.accel[i] + d[i], "coordinate {i}");
    }
    for i in 3..N {
        assert_eq!(
            dy[N + i],
            cl.accel[i],
            "the drag does not act on the angles"
        );
    }
    // The drag term is −c/m·‖v‖·v: opposite to v, quadratic in the speed.
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    for i in 0..3 {
        let want = -c * theta[0] * speed * v[i];
        assert!((d[i] - want).abs() <= 1e-15 * want.abs());
        assert!(d[i] * v[i] < 0.0);
    }
    // In physical terms, on the paper's drone: the Section V equations plus −c‖v‖v/m.
    let p = Physical {
        mass: 1.0 / theta[0],
        drag: theta[1] / theta[0],
        ixx: 1.0 / theta[2],
        iyy: 1.0 / theta[3],
        izz: 1.0 / theta[4],
        g: theta[8],
    };
    let q: [f64; N] = y[..N].try_into().unwrap();
    let qd: [f64; N] = y[N..].try_into().unwrap();
    let phys = p.acceleration(&q, &qd, &cl.u);
    for i in 0..3 {
        let want = phys[i] - c / p.mass * speed * v[i];
        assert!((dy[N + i] - want).abs() < 1e-9, "coordinate {i}");
    }
    // c = 0 is the model class exactly.
    let (dy0, _) = plant_closed_loop(&s.controller, &theta, 0.0, &y, &exo);
    assert_eq!(dy0, plant_derivative(&s.controller, &theta, &y, &exo));
}

#[test]
fn quadratic_drag_changes_the_flight_and_defaults_to_none() {
    let mut s = Scenario::paper().only_case(1);
    s.horizon = 5.0;
    let run = |s: &Scenario| {
        let mut sim = Simulation::new(s.clone()).unwrap();
        sim.run_to_end();
        (sim.history().clone(), Report::of(&sim))
    };
    let (h0, r0) = run(&s);
    s.plant.quadratic_drag = 0.0;
    assert_eq!(run(&s).0, h0);
    s.plant.quadratic_drag = 0.2;
    let (h1, r1) = run(&s);
    assert_ne!(h1.q, h0.q);
    assert_ne!(r1.cases[0].theta_hat, r0.cases[0].theta_hat);
}

#[test]
fn a_bias_shifts_every_measurement_by_exactly_the_bias() {
    let (sq, sqd) = ([0.1, 0.1, 0.005, 0.005, 0.005, 0.005], [0.05; 6]);
    let bias: [f64; 12] = core::array::from_fn(|i| 0.01 * (i as f64 + 1.0) - 0.05);
    let bq: [f64; 6] = core::array::from_fn(|i| bias[i]);
    let bqd: [f64; 6] = core::array::from_fn(|i| bias[6 + i]);
    let mut plain = NoiseSource::new(3, sq, sqd);
    let mut biased = NoiseSource::new(3, sq, sqd).with_bias(Some((bq, bqd)));
    for _ in 0..100 {
        let (a, b) = (plain.draw(), biased.draw());
        for i in 0..6 {
            assert_eq!(b.q[i], a.q[i] + bq[i]);
            assert_eq!(b.qd[i], a.qd[i] + bqd[i]);
        }
    }
    // Through a run: the drone is the same, each measured q is shifted by its bias.
    let mut s = Scenario::paper().only_case(2);
    s.horizon = 2.0;
    let mut sb = s.clone();
    sb.noise.bias = bias;
    assert!(
        !s.same_drone(&sb),
        "the bias is part of the drone's sensors"
    );
    let (mut a, mut b) = (
        Simulation::new(s).unwrap(),
        Simulation::new(sb.clone()).unwrap(),
    );
    a.run_to_end();
    b.run_to_end();
    let (ha, hb) = (a.history(), b.history());
    assert_eq!(ha.q, hb.q);
    for i in 0..N {
        for r in 0..ha.t.len() {
            let shift = hb.y[i][r] - ha.y[i][r];
            assert!(
                (shift - bias[i]).abs() < 1e-12,
                "q{i} at sample {r}: {shift}"
            );
        }
    }
    // Table III's noise RMS sees the bias: RMS(y − q) ≥ |b| per coordinate.
    let rb = Report::of(&b);
    for i in 0..N {
        assert!(rb.cases[0].rms_noise[i] >= bias[i].abs() * 0.99);
    }
    // A zero bias is the default, and leaves the scenario's JSON as it was.
    let json = Scenario::paper().to_json();
    assert!(!json.contains("bias") && !json.contains("assumed_scale"));
    assert!(sb.to_json().contains("bias"));
}

#[test]
fn the_assumed_noise_level_reaches_the_estimators_and_the_diagnostics_only() {
    let mut s = Scenario::paper().only_case(1);
    s.horizon = 20.0;
    let noise = s.noise.clone();
    let mut told = noise.clone();
    told.assumed_scale = 1.0 / 3.0;
    let (q, qd) = noise.std();
    let (tq, tqd) = told.assumed_std();
    for i in 0..6 {
        assert_eq!(tq[i], q[i] / 3.0);
        assert_eq!(tqd[i], qd[i] / 3.0);
    }
    assert_eq!(noise.assumed_std(), noise.std());
    let run = |s: &Scenario| {
        let mut sim = Simulation::new(s.clone()).unwrap();
        sim.run_to_end();
        (sim.history().clone(), Report::of(&sim))
    };
    // The paper's law does not weight by σ: the assumed level changes nothing.
    let mut paper_told = s.clone();
    paper_told.noise = told.clone();
    let (h0, mut r0) = run(&s);
    let (h1, mut r1) = run(&paper_told);
    assert_eq!(h0, h1);
    // The diagnostics judge the output error against the noise the user states: 3× smaller
    // assumed σ, 3× the level; the same whiteness.
    let (d0, d1) = (
        r0.cases[0].diagnostics.take().unwrap(),
        r1.cases[0].diagnostics.take().unwrap(),
    );
    for (a, b) in d0.coordinates.iter().zip(&d1.coordinates) {
        assert!(
            (b.level / a.level - 3.0).abs() < 1e-12,
            "{}: {} vs {}",
            a.name,
            a.level,
            b.level
        );
        assert_eq!(a.ljung_box, b.ljung_box);
    }
    assert_eq!(r0, r1);
    // The Gauss–Newton law weights the error by 1/σ: the same drone and measurements, other
    // estimates.
    s.cases.physics.law = UpdateLaw {
        gauss_newton: Some(GaussNewton::new(0.5, Sensitivity::Exact)),
        ..UpdateLaw::default()
    };
    let mut gn_told = s.clone();
    gn_told.noise = told;
    let (h2, r2) = run(&s);
    let (h3, r3) = run(&gn_told);
    assert_eq!(h2.q, h3.q);
    assert_eq!(h2.y, h3.y);
    assert_ne!(r2.cases[0].theta_hat, r3.cases[0].theta_hat);
}

/// The prediction-error prefilter keeps a constant sensor bias out of the estimate: on the
/// `robust` preset's Case 2 (positions and angles measured, seed 1), a bias of one σ on every
/// coordinate of q throws 1/Iyy (θ4) hundreds of percent off without it (the model explains
/// the offsets through the inertias); through L(s) = s/(s + 1 rad/s) the estimate is where
/// it is without any bias (measured: θ4 0.20 % against 430 %; θ3 1.01 %, 1.02 % without the bias).
/// Without a bias the prefilter costs little here (θ1, θ3, θ4, θ9 within 2 % either way). Absent, a scenario's JSON does not name it.
#[test]
fn the_prefilter_keeps_a_constant_bias_out_of_the_estimate() {
    let mut s = Scenario::robust().only_case(2);
    s.seed = 1;
    let (sq, _) = s.noise.std();
    let run = |s: &Scenario| report(s).cases[0].theta_err_pct;
    let mut biased = s.clone();
    biased.noise.bias[..N].copy_from_slice(&sq);
    let mut filtered = biased.clone();
    fn law(s: &mut Scenario) -> &mut GaussNewton {
        s.cases.admittance.law.gauss_newton.as_mut().unwrap()
    }
    law(&mut filtered).prefilter = Some(1.0);
    let mut clean_filtered = s.clone();
    law(&mut clean_filtered).prefilter = Some(1.0);
    let (without, with) = (run(&biased), run(&filtered));
    assert!(
        without[3] > 50.0,
        "without the prefilter θ4 is {} % off",
        without[3]
    );
    for k in [0, 2, 3, 8] {
        assert!(
            with[k] < 2.0,
            "θ{} {} % off through the prefilter",
            k + 1,
            with[k]
        );
    }
    let clean = run(&clean_filtered);
    for k in [0, 2, 3, 8] {
        assert!(
            clean[k] < 2.0,
            "θ{} {} % off through the prefilter, no bias",
            k + 1,
            clean[k]
        );
    }
    assert!(!s.to_json().contains("prefilter"));
    assert!(filtered.to_json().contains("prefilter"));
}

/// A mean wind is a constant force the model class does not have: on the `robust` preset's
/// Case 1 (seed 1) a 3 m/s wind along x throws 1/Iyy (θ4) hundreds of percent off — the drone
/// flies tilted against the wind and the model, without it, explains the tilt through the
/// inertias. Estimating a constant horizontal disturbance beside Θ̂
/// (`gauss_newton.disturbance`, its step joint with Θ̂'s) gives the model the force: θ1, θ3,
/// θ4 come back to the model class's level (measured: 0.000, 0.03, 0.03 %; without a wind
/// 0.002, 0.04, 0.03 %), and d̂_x is the wind's θ2·w to 1 % (measured: 0.5358 against
/// 0.5358 m/s²) within a few of its stated σ. Without a wind, d̂ stays near 0 (within its prior
/// σ's hundredth) and Θ̂ where it is without the option.
#[test]
fn a_disturbance_beside_theta_takes_a_mean_wind() {
    let mut s = Scenario::robust().only_case(1);
    s.seed = 1;
    let run = |s: &Scenario| report(s).cases.remove(0);
    let windy = in_wind(&s);
    let mut fitted = windy.clone();
    fitted
        .cases
        .physics
        .law
        .gauss_newton
        .as_mut()
        .unwrap()
        .disturbance = Some(1.0);
    let (without, with) = (run(&windy), run(&fitted));
    assert!(without.disturbance.is_none());
    assert!(
        without.theta_err_pct[3] > 50.0,
        "θ4 {} % off",
        without.theta_err_pct[3]
    );
    for k in [0, 2, 3] {
        assert!(
            with.theta_err_pct[k] < 0.2,
            "θ{} {} % off",
            k + 1,
            with.theta_err_pct[k]
        );
    }
    let d = with.disturbance.unwrap();
    let force = s.theta_true()[1] * 3.0;
    assert!(
        (d.value[0] / force - 1.0).abs() < 0.01,
        "d̂_x {} vs θ2·w {force}",
        d.value[0]
    );
    assert!(d.value[1].abs() < 0.05 * force, "d̂_y {}", d.value[1]);
    // The stated σ is the joint covariance's: the error within a few of it.
    assert!(
        (d.value[0] - force).abs() < 5.0 * d.sd[0],
        "d̂_x {} ± {}",
        d.value[0],
        d.sd[0]
    );
    assert!(
        d.value[1].abs() < 5.0 * d.sd[1],
        "d̂_y {} ± {}",
        d.value[1],
        d.sd[1]
    );
    // Still air: d̂ near 0, Θ̂ as without the option.
    let mut still = s.clone();
    still
        .cases
        .physics
        .law
        .gauss_newton
        .as_mut()
        .unwrap()
        .disturbance = Some(1.0);
    let (a, b) = (run(&s), run(&still));
    let d = b.disturbance.unwrap();
    assert!(d.value.iter().all(|v| v.abs() < 0.01), "{:?}", d.value);
    for k in [0, 2, 3, 4, 8] {
        assert!(
            b.theta_err_pct[k] < 0.1,
            "θ{} {} %",
            k + 1,
            b.theta_err_pct[k]
        );
        assert!(a.theta_err_pct[k] < 0.1);
    }
}

/// The Kalman comparators' disturbance (`disturbance`: two more states, d_x and d_y, constant,
/// prior σ 1 m/s²) on `compare-robust`'s Cases 4 and 5 in a 3 m/s wind along x (seed 1). Without
/// it the filters' θ3 is 26 and 92 % off (measured); with it θ1, θ3, θ4 are back to the model
/// class's level (measured: Case 4 0.003, 0.026, 0.005 %; Case 5 0.0004, 0.66, 0.61 %) and d̂_x
/// is the wind's θ2·w within its stated σ (measured: 0.8 σ and 0.6 σ). In still air d̂ stays
/// within its σ of 0.
#[test]
fn the_kalman_comparators_take_a_mean_wind_as_a_state() {
    let s = kalman_robust();
    let run = |s: &Scenario| report(s).cases;
    let fitted = |mut s: Scenario| {
        s.cases.kalman_full.disturbance = Some(1.0);
        s.cases.kalman_position.disturbance = Some(1.0);
        s
    };
    let windy = in_wind(&s);
    let force = s.theta_true()[1] * 3.0;
    let without = run(&windy);
    assert!(without.iter().all(|c| c.disturbance.is_none()));
    assert!(
        without[0].theta_err_pct[2] > 10.0,
        "{:?}",
        without[0].theta_err_pct
    );
    assert!(
        without[1].theta_err_pct[2] > 50.0,
        "{:?}",
        without[1].theta_err_pct
    );
    for (c, limit) in run(&fitted(windy))
        .iter()
        .zip([[0.01, 0.1, 0.1], [0.01, 2.0, 2.0]])
    {
        for (k, lim) in [0, 2, 3].into_iter().zip(limit) {
            let e = c.theta_err_pct[k];
            assert!(e < lim, "Case {}: θ{} {e} % off", c.case, k + 1);
        }
        let d = c.disturbance.unwrap();
        assert!(
            (d.value[0] / force - 1.0).abs() < 0.01,
            "d̂_x {} vs {force}",
            d.value[0]
        );
        assert!((d.value[0] - force).abs() < 4.0 * d.sd[0], "d̂_x {:?}", d);
        assert!(d.value[1].abs() < 4.0 * d.sd[1], "d̂_y {:?}", d);
    }
    for c in run(&fitted(s)) {
        let d = c.disturbance.unwrap();
        assert!(
            (0..2).all(|i| d.value[i].abs() < 4.0 * d.sd[i]),
            "Case {}: {d:?}",
            c.case
        );
    }
}

/// The Kalman comparators' disturbance as a random walk (`disturbance_walk` 0.1 m/s² per √s)
/// follows gusts (σ 1, 1, 0.5 m/s, T = 2 s; `compare-robust`'s Case 4, seed 1): θ1, θ3, θ4 1.06,
/// 2.30, 1.61 % off with a constant d, 0.42, 0.63, 0.53 % with the walk (measured).
#[test]
fn the_full_state_filter_follows_gusts_with_a_walking_disturbance() {
    let mut s = kalman_robust();
    s.cases.kalman_position.enabled = false;
    s.plant.wind = Some(Wind {
        mean: [0.0; 3],
        gust_sd: [1.0, 1.0, 0.5],
        gust_time: 2.0,
    });
    s.cases.kalman_full.disturbance = Some(1.0);
    let run = |s: &Scenario| report(s).cases.remove(0);
    let constant = run(&s);
    assert!(
        constant.theta_err_pct[2] > 2.0,
        "{:?}",
        constant.theta_err_pct
    );
    s.cases.kalman_full.disturbance_walk = Some(0.1);
    let walking = run(&s);
    for (k, limit) in [(0, 0.5), (2, 1.0), (3, 1.0)] {
        let e = walking.theta_err_pct[k];
        assert!(e < limit, "θ{} {e} % off", k + 1);
        assert!(e < constant.theta_err_pct[k], "θ{}", k + 1);
    }
}

/// The Kalman comparators' motor lag (`motor_lag`, prior 15 ± 15 ms: five more states, ū and τ)
/// on `compare-robust`'s Cases 4 and 5 behind a 20 ms lag (seed 1). Without it Case 4's θ3 is
/// 63 % off (measured); with it θ1…θ5 are within 0.02 % (measured), Case 5's θ3, θ4 within
/// 0.04 and 0.76 %, and τ̂ is the drone's 20 ms (measured 19.997 ± 0.0013 and 20.02 ± 0.034 ms).
#[test]
fn the_kalman_comparators_take_a_motor_lag_as_states() {
    use cloe_drone::estimator::MotorLagPrior;
    let mut s = kalman_robust();
    s.plant.motor_lag = 0.02;
    let run = |s: &Scenario| report(s).cases;
    let without = run(&s);
    assert!(
        without[0].theta_err_pct[2] > 30.0,
        "{:?}",
        without[0].theta_err_pct
    );
    let lag = Some(MotorLagPrior {
        prior: 0.015,
        sd: 0.015,
    });
    s.cases.kalman_full.motor_lag = lag;
    s.cases.kalman_position.motor_lag = lag;
    for (c, limit) in run(&s).iter().zip([[0.1; 5], [0.01, 0.2, 2.0, 2.0, 1.0]]) {
        assert!(!c.diverged, "Case {}", c.case);
        for k in 0..5 {
            let e = c.theta_err_pct[k];
            assert!(e < limit[k], "Case {}: θ{} {e} % off", c.case, k + 1);
        }
        let tau = c.motor_lag.unwrap();
        assert!(
            (tau.value - 0.02).abs() < 1e-4,
            "Case {}: τ̂ {tau:?}",
            c.case
        );
        assert!(
            (tau.value - 0.02).abs() < 4.0 * tau.sd,
            "Case {}: τ̂ {tau:?}",
            c.case
        );
    }
}

/// A 20 ms motor lag the model does not have costs Case 1's `robust` law the inertias
/// (measured, seed 1: θ3, θ4, θ5 51.5, 34.9, 19.9 % off). Estimating the lag beside Θ̂
/// (`gauss_newton.motor_lag`, prior 15 ± 15 ms, its step joint with Θ̂'s) gives the model
/// the drone's motors: θ1…θ5 back to the model class's level (measured: 0.0001, 0.011, 0.011,
/// 0.013, 0.005 %) and τ̂ the drone's 20 ms to 10⁻⁴ (measured 19.998 ± 0.0025 ms). Without a
/// lag τ̂ goes to 0 (measured 0.0002 ms) and Θ̂ stays where it is without the option.
#[test]
fn a_motor_lag_beside_theta_takes_the_motors_lag() {
    use cloe_drone::estimator::MotorLagPrior;
    let mut s = Scenario::robust().only_case(1);
    s.seed = 1;
    let run = |s: &Scenario| report(s).cases.remove(0);
    let with_option = |s: &Scenario| {
        let mut f = s.clone();
        let gn = f.cases.physics.law.gauss_newton.as_mut().unwrap();
        gn.motor_lag = Some(MotorLagPrior {
            prior: 0.015,
            sd: 0.015,
        });
        f
    };
    let mut lagged = s.clone();
    lagged.plant.motor_lag = 0.02;
    let (without, with) = (run(&lagged), run(&with_option(&lagged)));
    assert!(without.motor_lag.is_none());
    for k in [2, 3, 4] {
        assert!(
            without.theta_err_pct[k] > 10.0,
            "θ{} {} %",
            k + 1,
            without.theta_err_pct[k]
        );
    }
    for k in 0..5 {
        assert!(
            with.theta_err_pct[k] < 0.05,
            "θ{} {} % off",
            k + 1,
            with.theta_err_pct[k]
        );
    }
    let tau = with.motor_lag.unwrap();
    assert!((tau.value / 0.02 - 1.0).abs() < 1e-3, "τ̂ {} s", tau.value);
    assert!(
        (tau.value - 0.02).abs() < 5.0 * tau.sd,
        "τ̂ {} ± {}",
        tau.value,
        tau.sd
    );
    // No lag: τ̂ near 0, Θ̂ as without the option.
    let (a, b) = (run(&s), run(&with_option(&s)));
    let tau = b.motor_lag.unwrap();
    assert!(tau.value < 1e-4, "τ̂ {} s", tau.value);
    for k in [0, 2, 3, 4, 8] {
        assert!(
            b.theta_err_pct[k] < 0.1,
            "θ{} {} %",
            k + 1,
            b.theta_err_pct[k]
        );
        assert!(a.theta_err_pct[k] < 0.1);
    }
}

/// Cases 2 and 3 estimate the same nuisance parameters (their solution gains the filters'
/// closed-form response to the disturbance's constant column; their filters are driven by
/// what the lagged motors deliver). `robust` on seed 1, measured: in a 3 m/s wind θ3, θ4 193,
/// 56 % (Case 2) and 89, 70 % (Case 3) off without the disturbance, 0.38, 0.07 % and 0.12,
/// 0.43 % with it, d̂_x the wind's θ2·w to 10⁻⁴; behind a 20 ms lag θ3 10.2 and 14.6 % off
/// without the lag, 2.3 and 2.4 % with it, τ̂ 20.03 ± 0.07 ms.
#[test]
fn cases_2_and_3_take_a_mean_wind_and_a_motor_lag() {
    use cloe_drone::estimator::MotorLagPrior;
    let mut s = Scenario::robust();
    s.cases.physics.enabled = false;
    s.seed = 1;
    let run = |s: &Scenario| report(s).cases;
    let with = |s: &Scenario, d: bool, lag: bool| {
        let mut f = s.clone();
        for gn in [&mut f.cases.admittance.law, &mut f.cases.nested.law] {
            let gn = gn.gauss_newton.as_mut().unwrap();
            gn.disturbance = d.then_some(1.0);
            gn.motor_lag = lag.then_some(MotorLagPrior {
                prior: 0.015,
                sd: 0.015,
            });
        }
        f
    };
    let windy = in_wind(&s);
    let force = s.theta_true()[1] * 3.0;
    for (a, b) in run(&windy).iter().zip(run(&with(&windy, true, false))) {
        assert!(
            a.theta_err_pct[2] > 50.0,
            "Case {} θ3 {} %",
            a.case,
            a.theta_err_pct[2]
        );
        for k in [0, 2, 3] {
            assert!(
                b.theta_err_pct[k] < 1.0,
                "Case {} θ{} {} %",
                b.case,
                k + 1,
                b.theta_err_pct[k]
            );
        }
        let d = b.disturbance.unwrap();
        assert!(
            (d.value[0] / force - 1.0).abs() < 1e-3,
            "Case {} d̂_x {}",
            b.case,
            d.value[0]
        );
        assert!((d.value[0] - force).abs() < 5.0 * d.sd[0]);
    }
    let mut lagged = s.clone();
    lagged.plant.motor_lag = 0.02;
    for (a, b) in run(&lagged).iter().zip(run(&with(&lagged, false, true))) {
        assert!(
            a.theta_err_pct[2] > 8.0,
            "Case {} θ3 {} %",
            a.case,
            a.theta_err_pct[2]
        );
        assert!(
            b.theta_err_pct[2] < 4.0,
            "Case {} θ3 {} %",
            b.case,
            b.theta_err_pct[2]
        );
        assert!(
            b.theta_err_pct[0] < 0.05,
            "Case {} θ1 {} %",
            b.case,
            b.theta_err_pct[0]
        );
        let tau = b.motor_lag.unwrap();
        assert!(
            (tau.value / 0.02 - 1.0).abs() < 0.01,
            "Case {} τ̂ {}",
            b.case,
            tau.value
        );
        assert!((tau.value - 0.02).abs() < 5.0 * tau.sd);
    }
}
