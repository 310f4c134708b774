//! Case 1's disturbance observer (`gauss_newton.observer`): the sensitivity it integrates
//! against central differences of its own predictor, what it does in gusts, and its
//! validation.
#![allow(clippy::needless_range_loop)]

mod common;

use cloe_drone::estimator::{GaussNewton, MotorLagPrior, Sensitivity, UpdateLaw};
use cloe_drone::inputs::wind::Wind;
use cloe_drone::model::quadcopter::{N, P, Theta};
use cloe_drone::scenario::InitialEstimate;
use cloe_drone::{Report, Scenario, Simulation};

/// Gusts of σ 1, 1, 0.5 m/s with a 2-s correlation time, no mean wind.
fn gusts() -> Wind {
    Wind {
        mean: [0.0; 3],
        gust_sd: [1.0, 1.0, 0.5],
        gust_time: 2.0,
    }
}

/// The `robust` flight with Case 1 alone, in gusts, for `horizon` s, from `theta0`, its law a
/// Gauss–Newton one of prior σ `prior_sd` with the observer at 2 rad/s, the prefilter and
/// the motor lag (its σ 1e-12: τ̂ held at 15 ms) behind a 20-ms lag.
fn gusty(horizon: f64, theta0: Theta, prior_sd: f64) -> Scenario {
    gusty_lagged(horizon, theta0, prior_sd, 0.015)
}

/// [`gusty`] with τ̂ held at `tau` (s).
fn gusty_lagged(horizon: f64, theta0: Theta, prior_sd: f64, tau: f64) -> Scenario {
    let mut s = Scenario::robust().only_case(1);
    s.horizon = horizon;
    s.plant.wind = Some(gusts());
    s.initial_estimate = InitialEstimate::Values(theta0);
    s.prior_adapted = false;
    s.plant.motor_lag = 0.02;
    let mut gn = GaussNewton::new(prior_sd, Sensitivity::Exact);
    gn.observer = Some(2.0);
    gn.prefilter = Some(1.0);
    gn.motor_lag = Some(MotorLagPrior {
        prior: tau,
        sd: 1e-12,
    });
    s.cases.physics.law = UpdateLaw {
        gauss_newton: Some(gn),
        ..UpdateLaw::default()
    };
    s
}

/// With Θ̂ held (prior σ 1e-12 relative), the S = ∂w/∂Θ̂ Case 1 integrates with the observer
/// equals central differences of its predictor's output w with respect to Θ̂(0) — the model
/// corrected by the same noisy measurements in the same gusts — after 3 s: to 1e-6 of each
/// row's largest entry (scaled by |θ_p|). The measurements do not depend on Θ̂, so S is exact.
#[test]
fn the_observer_s_sensitivity_is_that_of_its_predictor() {
    let theta0 = Scenario::robust().theta0();
    let output = |theta: Theta| {
        let mut sim = Simulation::new(gusty(3.0, theta, 1e-12)).unwrap();
        sim.run_to_end();
        let est = &sim.cases()[0].estimator;
        (est.output(), est.state().to_vec(), est.theta_hat())
    };
    let (_, state, held) = output(theta0);
    for k in 0..P {
        assert!((held[k] - theta0[k]).abs() <= 1e-9 * theta0[k].abs().max(1.0));
    }
    let off = cloe_drone::estimator::physics::BASE_DIM;
    let sens = &state[off..off + 2 * N * P];
    common::assert_sensitivity_matches(sens, theta0, |th| output(th).0, "the observer");
}

/// The same for the motor lag's column of the nuisance parameters' sensitivity S_n =
/// ∂w/∂τ̂, which the observer's terms reach too: against central differences of w with
/// respect to the held τ̂, to 1e-6 of the largest entry.
#[test]
fn the_observer_s_lag_sensitivity_is_that_of_its_predictor() {
    use cloe_drone::estimator::{nuisance::DYN, nuisance::TAU, nuisance_model, observer};
    let theta0 = Scenario::robust().theta0();
    let run = |tau: f64| {
        let mut sim = Simulation::new(gusty_lagged(3.0, theta0, 1e-12, tau)).unwrap();
        sim.run_to_end();
        let est = &sim.cases()[0].estimator;
        (est.output(), est.state().to_vec())
    };
    let (tau, d) = (0.015, 1e-7);
    let (_, state) = run(tau);
    let tail = state.len() - nuisance_model::STATE_DIM - observer::DIM;
    let column: Vec<f64> = (0..N)
        .map(|i| state[tail + nuisance_model::S_N + i * DYN + TAU])
        .collect();
    let (up, down) = (run(tau + d).0, run(tau - d).0);
    let fd: Vec<f64> = (0..N).map(|i| (up[i] - down[i]) / (2.0 * d)).collect();
    let scale = fd.iter().fold(1e-12_f64, |m, v| m.max(v.abs()));
    assert!(scale > 1e-3, "the lag moves w: {fd:?}");
    for i in 0..N {
        assert!(
            (column[i] - fd[i]).abs() <= 1e-6 * scale,
            "∂w{i}/∂τ: S_n {:.9e}, central difference {:.9e}",
            column[i],
            fd[i]
        );
    }
}

/// The report of `s` flown to its end.
fn report(s: &Scenario) -> Report {
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    Report::of(&sim)
}

/// In gusts (σ 1, 1, 0.5 m/s, T = 2 s) the free-running model's controller asks for other
/// angles than the drone's, and the inertias take the difference; the observer keeps the
/// model's position with the drone's. `robust` Case 1 with the prefilter and the motor lag,
/// seed 1, measured: with the constant disturbance θ3, θ4 7.2 and 1.6 % off; with the
/// observer at 2 rad/s instead 0.60 and 0.06 % (θ1 0.014 %, θ5 0.05 %).
#[test]
fn the_observer_keeps_gusts_out_of_the_inertias() {
    let mut s = Scenario::robust().only_case(1);
    s.seed = 1;
    s.plant.wind = Some(gusts());
    let law = |observer: bool| {
        let mut f = s.clone();
        let gn = f.cases.physics.law.gauss_newton.as_mut().unwrap();
        gn.prefilter = Some(1.0);
        gn.motor_lag = Some(MotorLagPrior {
            prior: 0.015,
            sd: 0.015,
        });
        match observer {
            true => gn.observer = Some(2.0),
            false => gn.disturbance = Some(1.0),
        }
        f
    };
    let (constant, observed) = (report(&law(false)), report(&law(true)));
    let (a, b) = (&constant.cases[0], &observed.cases[0]);
    assert!(
        a.theta_err_pct[2] > 5.0,
        "θ3 {} % with the constant disturbance",
        a.theta_err_pct[2]
    );
    // The residual tests do not apply to a corrected model: flagged, and said why.
    let d = b.diagnostics.as_ref().unwrap();
    assert!(
        !d.adequate && d.summary.contains("observer"),
        "{}",
        d.summary
    );
    for k in [0, 2, 3, 4] {
        assert!(
            b.theta_err_pct[k] < 1.5,
            "θ{} {} % with the observer",
            k + 1,
            b.theta_err_pct[k]
        );
    }
}

/// The observer is Case 1's, of the exact sensitivity, in (0, 100] rad/s, and neither beside
/// the constant disturbance nor the latency; each refusal names the field.
#[test]
fn the_observer_is_validated() {
    let with = |edit: &dyn Fn(&mut GaussNewton), case: u8| {
        let mut s = Scenario::robust().only_case(case);
        let law = match case {
            1 => &mut s.cases.physics.law,
            _ => &mut s.cases.admittance.law,
        };
        let gn = law.gauss_newton.as_mut().unwrap();
        gn.observer = Some(2.0);
        edit(gn);
        s.validate().err().map(|e| e.to_string())
    };
    assert_eq!(with(&|_| {}, 1), None);
    let err = with(&|_| {}, 2).unwrap();
    assert!(
        err.contains("gauss_newton.observer") && err.contains("Case 1"),
        "{err}"
    );
    let err = with(&|g| g.observer = Some(0.0), 1).unwrap();
    assert!(err.contains("observer"), "{err}");
    let err = with(&|g| g.observer = Some(1e3), 1).unwrap();
    assert!(err.contains("observer") && err.contains("100"), "{err}");
    let err = with(&|g| g.disturbance = Some(1.0), 1).unwrap();
    assert!(
        err.contains("observer") && err.contains("disturbance"),
        "{err}"
    );
    let err = with(
        &|g| {
            g.latency = Some(cloe_drone::estimator::LatencyPrior {
                prior: 0.002,
                sd: 0.002,
            })
        },
        1,
    )
    .unwrap();
    assert!(err.contains("observer") && err.contains("latency"), "{err}");
    let err = with(&|g| g.sensitivity = Sensitivity::ErrorDynamics, 1).unwrap();
    assert!(err.contains("observer"), "{err}");
}
