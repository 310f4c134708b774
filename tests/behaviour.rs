//! Behaviour of whole runs: convergence of the estimates, the altitude offset implied by the
//! printed thrust law, determinism, divergence handling.
#![allow(clippy::needless_range_loop)]

use cloe_drone::inputs::excitation::Excitation;
use cloe_drone::inputs::reference::PositionReference;
use cloe_drone::model::quadcopter::{N, P};
use cloe_drone::scenario::{InitialEstimate, NoiseConfig};
use cloe_drone::{Scenario, Simulation};

fn noise_free(s: &mut Scenario) {
    s.noise = NoiseConfig {
        position_mean_abs: [0.0; N],
        velocity_mean_abs: [0.0; N],
        ..NoiseConfig::default()
    };
}

fn run(s: Scenario) -> Simulation {
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    sim
}

/// Noise-free paper scenario with the default excitation: the parameters the excitation
/// reaches converge, the yaw-related ones (ψ ≡ 0: their regressor columns vanish or multiply a
/// zero error) do not move at all, nothing diverges, and Case 1's trajectory error against
/// the truth ends far below the measurement noise the default scenario would add.
#[test]
fn noise_free_paper_run_converges_where_excited() {
    let mut s = Scenario::paper();
    noise_free(&mut s);
    s.metrics_start = 50.0;
    let theta = s.theta_true();
    let theta0 = s.theta0();
    let sim = run(s);
    let report = cloe_drone::Report::of(&sim);
    assert_eq!(report.cases.len(), 3);
    let rel = |k: usize, v: f64| (v - theta[k]).abs() / theta[k].abs();
    for c in &report.cases {
        assert!(!c.diverged, "case {} diverged: {:?}", c.case, c.divergence);
        let th = c.theta_hat;
        match c.case {
            1 => {
                for k in [0, 1, 2, 3, 8] {
                    assert!(rel(k, th[k]) < 0.02, "case 1 θ{}: {}", k + 1, th[k]);
                }
                for k in 4..8 {
                    assert!(
                        (th[k] - theta0[k]).abs() < 1e-12,
                        "case 1 θ{} moved without yaw excitation: {} → {}",
                        k + 1,
                        theta0[k],
                        th[k]
                    );
                }
            }
            _ => {
                // From 50 % off to well below: 1/m, A/m and g are reached by the position
                // loop through the admittance filters.
                for k in [0, 1, 8] {
                    assert!(rel(k, th[k]) < 0.2, "case {} θ{}: {}", c.case, k + 1, th[k]);
                }
            }
        }
    }
    // Case 1 against the truth over the second half, against the default noise level σ.
    let sigma = NoiseConfig::default().std().0;
    let c1 = &report.cases[0];
    for i in 0..N {
        assert!(
            c1.rms_error_vs_truth[i] < 0.2 * sigma[i],
            "coordinate {i}: RMS(w − q) = {} vs σ = {}",
            c1.rms_error_vs_truth[i],
            sigma[i]
        );
    }
    // The estimates improved monotonically in the large: error at the end well below the
    // error at 20 s, which is below the start.
    let h = sim.history();
    let at = |case: usize, k: usize, t: f64| {
        let idx = h.t.iter().position(|&x| x >= t).unwrap();
        rel(k, h.cases[case].theta[k][idx])
    };
    for k in [0, 2, 3] {
        assert!(at(0, k, 100.0) < at(0, k, 20.0) && at(0, k, 20.0) < 0.5);
    }
}

/// Without a mass factor in the thrust law, the drone hovers where θ1 (r_z + g) = θ9, i.e.
/// (g − θ9/θ1)/k_pz = g(1/θ1 − 1)/k_pz ≈ 6.104 m above the z reference.
#[test]
fn printed_thrust_law_hovers_above_the_reference() {
    let mut s = Scenario::preset("case1").unwrap();
    noise_free(&mut s);
    s.excitation = Excitation::none();
    s.reference.position = PositionReference::Hover([0.5, -0.5, 1.0]);
    s.horizon = 60.0;
    let th = s.theta_true();
    let expected = (s.controller.g - th[8] / th[0]) / s.controller.kp_pos[2];
    assert!((expected - 6.104).abs() < 1e-3, "{expected}");
    let sim = run(s);
    let z = sim.plant_state()[2];
    assert!(
        (z - 1.0 - expected).abs() < 1e-6,
        "z = {z}, expected {}",
        1.0 + expected
    );
    assert!((sim.plant_state()[0] - 0.5).abs() < 1e-6);

    // On the paper's reference the same offset holds on average once z^d = 1.
    let mut s = Scenario::preset("case1").unwrap();
    noise_free(&mut s);
    let sim = run(s);
    let h = sim.history();
    let zs: Vec<f64> =
        h.t.iter()
            .zip(&h.q[2])
            .filter(|(t, _)| **t >= 50.0)
            .map(|(_, z)| z - 1.0)
            .collect();
    let mean = zs.iter().sum::<f64>() / zs.len() as f64;
    assert!((mean - expected).abs() < 0.05, "mean offset {mean}");
}

/// With the thrust law scaled by a mass m_c (`controller.mass`), hover needs
/// θ1·m_c·(r_z + g) = θ9, i.e. k_pz (z^d − z) = g(m/m_c − 1): the drone hovers at the z
/// reference when m_c is its mass m, and g/(2 k_pz) above it when m_c = 2m. Scaling by
/// m_c = 1 kg is the printed law bit for bit; a bad m_c is refused naming the field.
#[test]
fn mass_scaled_thrust_law_hovers_at_the_reference() {
    let hover = |mass: Option<f64>| {
        let mut s = Scenario::preset("case1").unwrap();
        noise_free(&mut s);
        s.excitation = Excitation::none();
        s.reference.position = PositionReference::Hover([0.5, -0.5, 1.0]);
        s.horizon = 60.0;
        s.controller.mass = mass;
        let th = s.theta_true();
        let kpz = s.controller.kp_pos[2];
        let sim = run(s);
        (sim.plant_state()[2], th, kpz)
    };
    let (_, th, kpz) = hover(None);
    let m = 1.0 / th[0];
    let (z, ..) = hover(Some(m));
    assert!((z - 1.0).abs() < 1e-6, "m_c = m: z = {z}");
    let (z, ..) = hover(Some(2.0 * m));
    let up = th[8] / (2.0 * kpz);
    assert!(
        (z - 1.0 - up).abs() < 1e-6,
        "m_c = 2m: z = {z}, expected {}",
        1.0 + up
    );
    // m_c = 1 kg is the printed law, bit for bit.
    let mut a = Scenario::preset("case1").unwrap();
    a.horizon = 5.0;
    let mut b = a.clone();
    b.controller.mass = Some(1.0);
    assert_eq!(bits(&run(a)), bits(&run(b)));
    let mut s = Scenario::preset("case1").unwrap();
    s.controller.mass = Some(-1.0);
    assert_eq!(s.validate().unwrap_err().field, "controller.mass");
    // Under `prior_adapted` a given m_c is the prior's mass (never the true drone's).
    let mut r = Scenario::preset("robust").unwrap();
    r.controller.mass = Some(123.0);
    let InitialEstimate::Physical(prior) = r.initial_estimate else {
        panic!("robust has a physical prior")
    };
    assert_eq!(r.effective().controller.mass, Some(prior.mass));
}

/// With the attitude law scaled by inertias I_c (`controller.inertia`), each torque is I_c,j
/// times the printed law's (plus η); the model's attitude pole is that of θ·I_c with k_p, k_d
/// (k_d per unit inertia for a vehicle with these inertias). I_c = 1 is the printed law bit
/// for bit; a bad I_c is refused naming the field; under `prior_adapted` a given I_c is the
/// prior's inertias (never the true drone's).
#[test]
fn inertia_scaled_attitude_law() {
    use cloe_drone::model::controller::{Exogenous, closed_loop};
    let s = Scenario::preset("case1").unwrap();
    let th = s.theta_true();
    let x = Exogenous::default();
    let mut gains = s.controller.clone();
    gains.inertia = Some([2.0, 3.0, 4.0]);
    // Yaw at rest (ψ = ψ̇ = 0 = ψ^d, so ψ̈ and the desired roll and pitch are the same under
    // both laws), then yaw moving (τψ does not depend on the roll and pitch commands).
    for (psi, psid) in [(0.0, 0.0), (0.2, 0.4)] {
        let (q, qd) = (
            [0.1, -0.2, 0.3, 0.05, -0.04, psi],
            [0.3, 0.1, -0.2, 0.5, -0.3, psid],
        );
        let printed = closed_loop(&s.controller, &th, &q, &qd, &x).u;
        let scaled = closed_loop(&gains, &th, &q, &qd, &x).u;
        assert_eq!(scaled[0], printed[0]);
        let axes = if psi == 0.0 { 0..3 } else { 2..3 };
        for j in axes {
            let want = printed[1 + j] * [2.0, 3.0, 4.0][j];
            assert!(
                (scaled[1 + j] - want).abs() <= 1e-12 * want.abs(),
                "axis {j}"
            );
        }
    }
    gains.inertia = Some([1.0 / th[2], 1.0 / th[3], 1.0 / th[4]]);
    let pole =
        cloe_drone::model::quadcopter::attitude_stiffness(1.0, gains.kp_att[0], gains.kd_att[0]);
    assert!((gains.attitude_pole(th[2], 0) - pole).abs() < 1e-9 * pole);
    // I_c = 1 is the printed law, bit for bit.
    let mut a = Scenario::preset("case1").unwrap();
    a.horizon = 5.0;
    let mut b = a.clone();
    b.controller.inertia = Some([1.0; 3]);
    assert_eq!(bits(&run(a)), bits(&run(b)));
    let mut s = Scenario::preset("case1").unwrap();
    s.controller.inertia = Some([0.01, 0.0, 0.02]);
    assert_eq!(s.validate().unwrap_err().field, "controller.inertia[1]");
    let mut r = Scenario::preset("robust").unwrap();
    r.controller.inertia = Some([123.0; 3]);
    let InitialEstimate::Physical(prior) = r.initial_estimate else {
        panic!("robust has a physical prior")
    };
    let want = [prior.ixx, prior.iyy, prior.izz];
    assert_eq!(r.effective().controller.inertia, Some(want));
}

fn bits(sim: &Simulation) -> Vec<u64> {
    let h = sim.history();
    let mut v: Vec<u64> = h.t.iter().map(|x| x.to_bits()).collect();
    for s in h.q.iter().chain(h.y.iter()) {
        v.extend(s.iter().map(|x| x.to_bits()));
    }
    for c in &h.cases {
        for s in c.w.iter().chain(c.theta.iter()) {
            v.extend(s.iter().map(|x| x.to_bits()));
        }
    }
    v
}

#[test]
fn same_seed_same_bits_other_seed_other_noise() {
    let mut s = Scenario::paper();
    s.horizon = 5.0;
    let a = run(s.clone());
    let b = run(s.clone());
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(cloe_drone::Report::of(&a), cloe_drone::Report::of(&b));
    s.seed = 2;
    let c = run(s);
    assert_ne!(a.history().y[0], c.history().y[0]);
    // The truth does not depend on the noise: the drone flies on the true state.
    assert_eq!(a.history().q[0], c.history().q[0]);
}

/// A huge Γ makes the estimates explode: the case is stopped with a reason, its report has
/// no NaN, and the other cases run on to the horizon.
#[test]
fn divergent_case_stops_and_says_so() {
    let mut s = Scenario::paper();
    s.horizon = 10.0;
    s.cases.physics.gamma = [1e7; P];
    let sim = run(s);
    let r = cloe_drone::Report::of(&sim);
    let c1 = &r.cases[0];
    assert!(c1.diverged);
    let d = c1.divergence.as_ref().unwrap();
    assert!(d.time < 10.0 && !d.reason.is_empty(), "{d:?}");
    for c in &r.cases {
        assert!(c.theta_hat.iter().all(|v| v.is_finite()));
        assert!(c.mean_abs_error.iter().all(|v| v.is_finite()));
    }
    assert!(!r.cases[1].diverged && !r.cases[2].diverged);
    assert!((r.time - 10.0).abs() < 1e-9);
    // Its history stops where it diverged.
    let h = sim.history();
    assert!(h.cases[0].w[0].len() < h.t.len());
}

/// Θ̂(0) = Θ with the true initial state and no noise: nothing to learn, and the estimates
/// stay at the truth up to integration error.
#[test]
fn estimates_started_at_truth_stay_there_without_noise() {
    let mut s = Scenario::paper();
    noise_free(&mut s);
    s.horizon = 20.0;
    s.initial_estimate = InitialEstimate::Scale(1.0);
    s.model_start = cloe_drone::scenario::ModelStartChoice::Truth;
    let theta = s.theta_true();
    let r = cloe_drone::Report::of(&run(s));
    for c in &r.cases {
        for k in 0..P {
            assert!(
                (c.theta_hat[k] - theta[k]).abs() <= 1e-6 * theta[k].abs().max(1.0),
                "case {} θ{}: {}",
                c.case,
                k + 1,
                c.theta_hat[k]
            );
        }
    }
}

/// A sweep's statistics equal those computed from the individual runs, in any thread count.
#[test]
fn sweep_statistics_match_individual_runs() {
    let mut s = Scenario::paper();
    s.horizon = 3.0;
    let seeds = [4u64, 9, 2];
    let none = |_: usize, _: usize| {};
    let a = cloe_drone::analysis::sweep::sweep(&s, &seeds, 2, &none).unwrap();
    let b = cloe_drone::analysis::sweep::sweep(&s, &seeds, 1, &none).unwrap();
    assert_eq!(a.cases, b.cases);
    assert_eq!(a.seeds, vec![2, 4, 9]);
    let runs: Vec<(u64, cloe_drone::analysis::report::Report)> = seeds
        .iter()
        .map(|&seed| {
            let mut s = s.clone();
            s.seed = seed;
            (seed, cloe_drone::Report::of(&run(s)))
        })
        .collect();
    for (c, cs) in a.cases.iter().enumerate() {
        for k in 0..P {
            let vals: Vec<f64> = runs.iter().map(|r| r.1.cases[c].theta_err_pct[k]).collect();
            let mean = vals.iter().sum::<f64>() / 3.0;
            assert!((cs.theta_err_pct[k].mean - mean).abs() <= 1e-12 * mean.abs().max(1.0));
            let (worst, _) = runs
                .iter()
                .map(|r| (r.0, r.1.cases[c].theta_err_pct[k]))
                .fold(
                    (0, f64::NEG_INFINITY),
                    |acc, x| if x.1 > acc.1 { x } else { acc },
                );
            assert_eq!(cs.theta_err_pct[k].worst_seed, worst);
        }
    }
    let mut bad = s.clone();
    bad.dt = 0.0;
    assert_eq!(
        cloe_drone::analysis::sweep::sweep(&bad, &seeds, 2, &none)
            .unwrap_err()
            .field,
        "dt"
    );
}
