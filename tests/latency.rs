//! A latency of the sensors (`noise.delay`) and the Case 1 law that estimates one beside Θ̂
//! (`gauss_newton.latency`). Without the option a latency of one step takes the inertias tens
//! of percent off on the `robust` flight; with it δ̂ is the drone's latency within the σ the
//! law states and Θ̂ is back near its bound. Measured on seed 1 (the
//! [Deviations](../docs/src/model-deviations.md) chapter has seeds 1–3): at 1 ms θ3 39.9 %
//! without the option; with it δ̂ 1.000009 ± 0.0015 ms, θ3 within 1.2 bounds.

use cloe_drone::analysis::report::CaseReport;
use cloe_drone::estimator::LatencyPrior;
use cloe_drone::{Report, Scenario, Simulation};

/// The `robust` preset's Case 1 alone, noise seed 1, the sensors `delay` s late.
fn late(delay: f64) -> Scenario {
    let mut s = Scenario::robust().only_case(1);
    s.seed = 1;
    s.noise.delay = delay;
    s
}

/// `s` with Case 1's law estimating a latency (prior 2.5 ± 2.5 ms).
fn estimating(s: &Scenario) -> Scenario {
    let mut f = s.clone();
    let gn = f.cases.physics.law.gauss_newton.as_mut().unwrap();
    gn.latency = Some(LatencyPrior {
        prior: 0.0025,
        sd: 0.0025,
    });
    f
}

fn run(s: &Scenario) -> CaseReport {
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    Report::of(&sim).cases.remove(0)
}

#[test]
fn the_case_1_law_finds_the_latency_and_the_inertias_behind_it() {
    for delay in [0.001, 0.005] {
        let s = late(delay);
        let (without, with) = (run(&s), run(&estimating(&s)));
        assert!(without.latency.is_none());
        assert!(
            without.theta_err_pct[2] > 30.0,
            "θ3 {} % at {delay} s",
            without.theta_err_pct[2]
        );
        let lat = with.latency.unwrap();
        assert!(lat.sd < 5e-6, "σ_δ {} s", lat.sd);
        assert!(
            (lat.value - delay).abs() < 4.0 * lat.sd,
            "δ̂ {} ± {} s against {delay}",
            lat.value,
            lat.sd
        );
        assert!(
            with.theta_err_pct[0] < 0.01,
            "θ1 {} %",
            with.theta_err_pct[0]
        );
        for k in [2, 3, 4] {
            assert!(
                with.theta_err_pct[k] < 0.3,
                "θ{} {} % at {delay} s",
                k + 1,
                with.theta_err_pct[k]
            );
        }
        // The model it fitted explains the data it was given: its predicted measurement (the
        // output δ̂ earlier) leaves a white residual at the noise's level.
        assert!(with.diagnostics.as_ref().unwrap().adequate, "{delay} s");
    }
}

#[test]
fn without_a_latency_the_estimated_one_is_zero_and_theta_as_without_the_option() {
    let s = late(0.0);
    let (a, b) = (run(&s), run(&estimating(&s)));
    let lat = b.latency.unwrap();
    assert!(
        lat.value.abs() < 4.0 * lat.sd,
        "δ̂ {} ± {} s",
        lat.value,
        lat.sd
    );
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
