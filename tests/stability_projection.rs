//! The stability projection of an update law (`stability_projection`): θ̂3…θ̂5 held where the
//! model's attitude loop is stable and within RK4's range, checked against the closed-form
//! inverse of the attitude pole, on a run whose Case 3 left RK4's range without it, and on a
//! run where it never acts (bit for bit the law without it).

use cloe_drone::analysis::family;
use cloe_drone::model::integrator::MAX_DT_TIMES_LAMBDA;
use cloe_drone::{Report, Scenario, Simulation};

/// `robust`'s laws on the paper's attitude flight (ψ^d = 0, the printed attitude law), on
/// drone 7 of family seed 1 with noise seed 1, Case 3 alone, for 45 s: the drone's θ3 has no
/// bound from positions and angles on this flight, and Case 3's θ̂3 wanders until the model's
/// attitude pole leaves RK4's range at about 39 s.
fn wandering_case3(projection: bool) -> Scenario {
    let members = family::draw(8, 1);
    let m = &members[7];
    let mut base = Scenario::preset("robust").unwrap();
    base.use_paper_attitude();
    let mut s = family::adapt(&base, m).only_case(3);
    s.seed = m.noise_seed(1);
    s.horizon = 45.0;
    s.cases.nested.law.stability_projection = projection;
    s
}

/// θ at which s² + θ·k_d·s + θ·k_p has the root −λ: θ = λ²/(k_d·λ − k_p) (the larger root
/// for λ ≫ k_p/k_d), the independent inverse of the bisection in the gain.
fn theta_at_pole(lambda: f64, kp: f64, kd: f64) -> f64 {
    lambda * lambda / (kd * lambda - kp)
}

#[test]
fn the_stability_projection_keeps_a_wandering_model_integrable() {
    let mut sim = Simulation::new(wandering_case3(false)).unwrap();
    sim.run_to_end();
    let r = Report::of(&sim);
    let reason = &r.cases[0]
        .divergence
        .as_ref()
        .expect("diverges without")
        .reason;
    assert!(reason.contains("RK4"), "{reason}");
    assert_eq!(r.cases[0].stability_projections, 0);

    let mut sim = Simulation::new(wandering_case3(true)).unwrap();
    let eff = sim.effective_scenario().clone();
    let (h, g) = (eff.dt, &eff.controller);
    let limit: [f64; 3] = core::array::from_fn(|j| {
        theta_at_pole(MAX_DT_TIMES_LAMBDA / h, g.kp_att[j], g.kd_att[j]) / g.attitude_scale(j)
    });
    let gain_limit = sim.cases()[0]
        .estimator
        .update_law()
        .unwrap()
        .0
        .inertia_max();
    for j in 0..3 {
        assert!(
            (gain_limit[j] - limit[j]).abs() <= 1e-9 * limit[j],
            "axis {j}: {} against {}",
            gain_limit[j],
            limit[j]
        );
    }
    let mut peak: f64 = 0.0;
    while !sim.done() {
        sim.step_once();
        let th = sim.cases()[0].estimator.theta_hat();
        for j in 0..3 {
            assert!(
                (0.0..=gain_limit[j]).contains(&th[2 + j]),
                "θ̂{} = {}",
                j + 3,
                th[2 + j]
            );
        }
        peak = peak.max(th[2]);
    }
    let r = Report::of(&sim);
    let c = &r.cases[0];
    assert!(!c.diverged, "{:?}", c.divergence);
    assert!(c.stability_projections > 0);
    assert_eq!(peak, gain_limit[0], "θ̂3 reached its limit");
}

#[test]
fn the_stability_projection_changes_nothing_where_it_does_not_act() {
    let run = |projection: bool| {
        let mut s = Scenario::preset("robust").unwrap();
        s.horizon = 20.0;
        for law in s.cases.cloe_laws_mut() {
            law.stability_projection = projection;
        }
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        Report::of(&sim)
    };
    let (with, without) = (run(true), run(false));
    for (a, b) in with.cases.iter().zip(&without.cases) {
        assert_eq!(a.stability_projections, 0);
        assert_eq!(a.theta_hat, b.theta_hat, "Case {}", a.case);
    }
}
