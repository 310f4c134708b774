//! The Gauss–Newton law with the exact sensitivity in every CLOE case: the sensitivity each
//! case integrates against central differences of its own model, identification from
//! positions and angles alone (Cases 2/3), and the settings' validation.
#![allow(clippy::needless_range_loop)]

mod common;

use cloe_drone::estimator::GN_FLOOR;
use cloe_drone::estimator::{GaussNewton, Sensitivity, UpdateLaw};
use cloe_drone::model::quadcopter::{N, P, Theta};
use cloe_drone::scenario::{InitialEstimate, NoiseConfig};
use cloe_drone::{Report, Scenario, Simulation};

fn law(prior_sd: f64) -> UpdateLaw {
    UpdateLaw {
        gauss_newton: Some(GaussNewton::new(prior_sd, Sensitivity::Exact)),
        ..UpdateLaw::default()
    }
}

/// The paper's flight with case `case` alone, for `horizon` s, starting from `theta0`.
fn one_case(case: u8, horizon: f64, theta0: Theta, law: UpdateLaw) -> Scenario {
    let mut s = Scenario::preset(&format!("case{case}")).unwrap();
    s.horizon = horizon;
    s.initial_estimate = InitialEstimate::Values(theta0);
    s.cases.physics.law = law.clone();
    s.cases.admittance.law = law.clone();
    s.cases.nested.law = law;
    s
}

/// Offset of S in a case's state under the Gauss–Newton law with the exact sensitivity.
fn sens_offset(case: u8) -> usize {
    match case {
        1 => cloe_drone::estimator::physics::BASE_DIM,
        _ => cloe_drone::estimator::filter::DIM,
    }
}

/// With Θ̂ held (P(0) ≈ 0: prior σ 1e-12 relative), the S = ∂w/∂Θ̂ a case integrates equals
/// central differences of that case's model output w with respect to Θ̂(0), the model run
/// with the paper's law and Γ = 0, after 3 s of the paper's flight: to 1e-6 of each
/// column's largest entry. For Cases 2/3 w is formed by their filters (20)/(27), so this
/// also checks that S, the closed loop's sensitivity, is that of the filter-formed output.
#[test]
fn each_case_integrates_the_sensitivity_of_its_own_model() {
    for case in 1..=3u8 {
        let s = one_case(
            case,
            3.0,
            Scenario::preset("paper").unwrap().theta0(),
            law(1e-12),
        );
        let theta0 = s.theta0();
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        let est = &sim.cases()[0].estimator;
        let th = est.theta_hat();
        for k in 0..P {
            assert!(
                (th[k] - theta0[k]).abs() <= 1e-9 * theta0[k].abs().max(1.0),
                "Θ̂ held"
            );
        }
        let off = sens_offset(case);
        let sens: Vec<f64> = est.state()[off..off + 2 * N * P].to_vec();
        let output = |theta: Theta| {
            let mut s = one_case(case, 3.0, theta, UpdateLaw::default());
            s.cases.physics.gamma = [0.0; P];
            s.cases.admittance.gamma = [0.0; P];
            s.cases.nested.gamma = [0.0; P];
            let mut sim = Simulation::new(s).unwrap();
            sim.run_to_end();
            sim.cases()[0].estimator.output()
        };
        common::assert_sensitivity_matches(&sens, theta0, output, &format!("Case {case}"));
    }
}

/// The `robust` preset (the paper's drone, a prior off by 20–40 % per physical quantity, the
/// paper's noise, seed 1) with its Gauss–Newton law (stabilized forgetting 0.03 1/s with the
/// prior's pull, the residual gate, tempered over 60 s) in Cases 2 and 3, which see
/// positions and angles only: on its flight, which turns the drone in yaw, all nine within
/// 5 % (θ8, whose truth is 0, within 0.05; measured: θ1, θ2, θ9 ≤ 0.03 %, θ3…θ7 ≤ 2.2 %, θ8
/// 0.016). On the paper's attitude flight (ψ^d = 0, [`Scenario::use_paper_attitude`]) 1/m,
/// A/m and g within 1 % (measured 0.0002 % and 0.015–0.018 %), while θ6, θ7, which that
/// flight leaves unexcited (ψ̇ ≈ 0; the bound calls them not identifiable), move by less than
/// 10⁻³ of their prior σ (measured 3·10⁻⁴: with the sampled noise's data weight from 60 s on,
/// 1000× the untempered one, the tiny information they do get moves them).
#[test]
fn gauss_newton_identifies_from_positions_and_angles_alone() {
    let run = |paper_attitude: bool| {
        let mut s = Scenario::preset("robust").unwrap();
        if paper_attitude {
            s.use_paper_attitude();
        }
        s.cases.physics.enabled = false;
        assert!(s.cases.admittance.law.gauss_newton.is_some());
        assert!(s.cases.nested.law.gauss_newton.is_some());
        let gn_sd = s.cases.admittance.law.gauss_newton.unwrap().prior_sd;
        let (theta, theta0) = (s.theta_true(), s.theta0());
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        let scale = cloe_drone::model::quadcopter::prior_scale(&theta0);
        let prior_sd: Theta = scale.map(|v| gn_sd * v.max(GN_FLOOR));
        (Report::of(&sim), theta, theta0, prior_sd)
    };
    let (r, theta, _, _) = run(false);
    assert_eq!(r.cases.len(), 2);
    for c in &r.cases {
        assert!(!c.diverged, "Case {} diverged", c.case);
        for k in 0..P {
            let err = (c.theta_hat[k] - theta[k]).abs();
            let (got, limit) = if k == 7 {
                (err, 0.05)
            } else {
                (err / theta[k].abs(), 0.05)
            };
            assert!(got < limit, "Case {}: θ{} off by {got:.4}", c.case, k + 1);
        }
    }
    let (r, theta, theta0, prior_sd) = run(true);
    for c in &r.cases {
        assert!(!c.diverged, "Case {} diverged", c.case);
        let th = c.theta_hat;
        for k in [0, 1, 8] {
            let rel = (th[k] - theta[k]).abs() / theta[k].abs();
            assert!(
                rel < 0.01,
                "Case {}: θ{} {:.3} % off",
                c.case,
                k + 1,
                100.0 * rel
            );
        }
        // θ6, θ7 multiply θ̇ψ̇ and φ̇ψ̇, ψ̇ ≈ 0 here (θ5 is excited a little, through θ8φ̇θ̇).
        for k in 5..7 {
            let moved = (th[k] - theta0[k]).abs() / prior_sd[k];
            assert!(
                moved <= 1e-3,
                "Case {}: θ{} moved {moved:.2e} prior σ",
                c.case,
                k + 1
            );
        }
    }
}

/// The covariance takes the step's information before the step's update of Θ̂ (as a
/// discrete recursive least squares does), so that the gain over a step never exceeds what
/// the information allows: noise-free (σ floored at 1e-3), the `robust` preset's Case 1
/// converges to 0.1 % on θ1, θ3, θ4, θ9 and 0.5 % on θ2 — with the update taken first it diverged at
/// t = 0.125 s (θ̂5 driven to −426, the model's attitude pole beyond RK4's stability limit).
#[test]
fn noise_free_gauss_newton_case1_converges_from_the_robust_prior() {
    let mut s = Scenario::preset("robust").unwrap();
    s.noise = NoiseConfig {
        position_mean_abs: [0.0; N],
        velocity_mean_abs: [0.0; N],
        ..NoiseConfig::default()
    };
    let theta = s.theta_true();
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let r = Report::of(&sim);
    assert!(!r.cases[0].diverged, "{:?}", r.cases[0].divergence);
    for (k, tol) in [(0, 1e-3), (1, 5e-3), (2, 1e-3), (3, 1e-3), (8, 1e-3)] {
        let rel = (r.cases[0].theta_hat[k] - theta[k]).abs() / theta[k].abs();
        assert!(rel < tol, "θ{} {:.4} % off", k + 1, 100.0 * rel);
    }
}

/// Case 1's covariance P now.
fn covariance(sim: &Simulation) -> [[f64; P]; P] {
    *sim.cases()[0]
        .estimator
        .update_law()
        .unwrap()
        .0
        .covariance()
        .unwrap()
}

/// How long after the run's first parameter change Case 1's θ̂1 came back within 5 % of the
/// new truth (`None`: no change, or no recovery).
fn theta1_recovery(sim: &Simulation) -> Option<f64> {
    let tracking = cloe_drone::analysis::tracking::tracking(sim);
    tracking.first().and_then(|t| {
        t.cases[0]
            .params
            .iter()
            .find(|q| q.theta == 1)
            .unwrap()
            .recovery_s
    })
}

/// Stabilized forgetting (`stabilized_forgetting` λ): P never exceeds P(0) (P(0) − P positive
/// semidefinite), the directions the flight does not excite (θ6, θ7) stay at the prior, and on the
/// `payload` preset (30 % of the mass dropped at 60 s) θ̂1 comes back within 5 % of the new
/// truth, which the law without forgetting never does (its P has collapsed by then).
#[test]
fn stabilized_forgetting_bounds_the_covariance_and_tracks_a_payload_drop() {
    let recovery = |lambda: f64| {
        let mut s = Scenario::preset("payload").unwrap();
        let gn = s.cases.physics.law.gauss_newton.as_mut().unwrap();
        gn.stabilized_forgetting = lambda;
        // Forgetting alone (without the preset's covariance reset).
        gn.tempering = 0.0;
        gn.covariance_reset = None;
        let mut sim = Simulation::new(s).unwrap();
        let p0 = covariance(&sim);
        sim.run_to_end();
        let p = covariance(&sim);
        let r = Report::of(&sim);
        assert!(!r.cases[0].diverged);
        let d = nalgebra::SMatrix::<f64, P, P>::from_fn(|i, j| p0[i][j] - p[i][j]);
        let min_eig = d.symmetric_eigen().eigenvalues.min();
        let scale = (0..P).fold(0.0_f64, |m, k| m.max(p0[k][k]));
        (min_eig / scale, p, p0, theta1_recovery(&sim))
    };
    let (min_eig, p, p0, rec) = recovery(0.3);
    assert!(
        min_eig >= -1e-9,
        "P exceeds P(0): λ_min(P(0) − P) = {min_eig:.3e}·max P(0)"
    );
    for k in 5..7 {
        assert!(
            (p[k][k] - p0[k][k]).abs() <= 1e-6 * p0[k][k],
            "θ{} left its prior: {} of {}",
            k + 1,
            p[k][k],
            p0[k][k]
        );
    }
    let rec = rec.expect("θ̂1 recovers with stabilized forgetting");
    assert!(rec < 30.0, "recovery {rec} s");
    let (.., none) = recovery(0.0);
    assert_eq!(none, None, "without forgetting θ̂1 does not recover");
}

/// Covariance resetting on the `payload` preset's Case 1 (seed 1, shortened to 75 s): one
/// reset after the drop, θ̂1 back within 5 % of the new truth within 10 s, g held at its
/// estimate from the reset on; without the reset θ̂1 is still more than 20 % off at 75 s;
/// without the drop no reset. Bad settings name their field.
#[test]
fn a_covariance_reset_tracks_a_payload_drop_and_stays_quiet_without_one() {
    let run = |reset: bool, drop: bool| {
        let mut s = Scenario::preset("payload").unwrap().only_case(1);
        s.horizon = 75.0;
        if !drop {
            s.plant.events.clear();
        }
        if !reset {
            s.cases
                .physics
                .law
                .gauss_newton
                .as_mut()
                .unwrap()
                .covariance_reset = None;
        }
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        let (rec, p) = (theta1_recovery(&sim), covariance(&sim));
        (Report::of(&sim), rec, p)
    };
    let (r, rec, p) = run(true, true);
    let c = &r.cases[0];
    assert!(!c.diverged);
    assert_eq!(c.covariance_resets, 1);
    let rec = rec.expect("θ̂1 recovers after the reset");
    assert!(rec <= 10.0, "recovery {rec} s");
    assert!(c.theta_err_pct[0] < 5.0, "θ1 {} % off", c.theta_err_pct[0]);
    assert!(
        (0..P).all(|k| p[8][k] == 0.0 && p[k][8] == 0.0),
        "g held after the reset"
    );
    let (r, rec, _) = run(false, true);
    assert_eq!((r.cases[0].covariance_resets, rec), (0, None));
    assert!(
        r.cases[0].theta_err_pct[0] > 20.0,
        "θ1 {} % off",
        r.cases[0].theta_err_pct[0]
    );
    let (r, _, _) = run(true, false);
    assert_eq!(r.cases[0].covariance_resets, 0);
    for (field, bad) in [("ratio", 1.0), ("window", 0.0), ("hold", -1.0)] {
        let mut s = Scenario::preset("payload").unwrap();
        let reset = s
            .cases
            .physics
            .law
            .gauss_newton
            .as_mut()
            .unwrap()
            .covariance_reset
            .as_mut()
            .unwrap();
        match field {
            "ratio" => reset.ratio = bad,
            "window" => reset.window = bad,
            _ => reset.hold = bad,
        }
        let e = s.validate().unwrap_err();
        assert_eq!(
            e.field,
            format!("cases.physics.law.gauss_newton.covariance_reset.{field}")
        );
    }
}

/// Cases 2/3 take only the exact sensitivity (the error-dynamics one is Case 1's); the
/// error names the field.
#[test]
fn filter_cases_reject_the_error_dynamics_sensitivity() {
    let mut s = Scenario::preset("paper").unwrap();
    let mut l = law(0.5);
    l.gauss_newton.as_mut().unwrap().sensitivity = Sensitivity::ErrorDynamics;
    s.cases.admittance.law = l.clone();
    let e = s.validate().unwrap_err();
    assert_eq!(e.field, "cases.admittance.law.gauss_newton.sensitivity");
    assert!(e.to_string().contains("exact"), "{e}");
    let mut s = Scenario::preset("paper").unwrap();
    s.cases.nested.law = l;
    assert_eq!(
        s.validate().unwrap_err().field,
        "cases.nested.law.gauss_newton.sensitivity"
    );
    let mut s = Scenario::preset("paper").unwrap();
    s.cases.nested.law = law(0.5);
    s.validate().unwrap();
}

/// Tempering's data weight: 1 at t = 0 and without tempering, the sampled sensors' 1/dt from
/// t = T on, linear in between.
#[test]
fn tempering_ramps_the_data_weight_to_the_sampled_noise() {
    use cloe_drone::estimator::sensitivity::data_weight;
    let dt = 1e-3;
    assert_eq!(data_weight(0.0, dt, 60.0, 1.0), 1.0);
    assert_eq!(data_weight(37.0, dt, 0.0, 1.0), 1.0);
    assert!((data_weight(30.0, dt, 60.0, 1.0) - (1.0 + 999.0 / 2.0)).abs() < 1e-9);
    assert!((data_weight(60.0, dt, 60.0, 1.0) - 1000.0).abs() < 1e-9);
    assert!((data_weight(90.0, dt, 60.0, 1.0) - 1000.0).abs() < 1e-9);
    // A quadratic ramp: a quarter of the way at half the time, the same end.
    assert!((data_weight(30.0, dt, 60.0, 2.0) - (1.0 + 999.0 / 4.0)).abs() < 1e-9);
    assert!((data_weight(60.0, dt, 60.0, 2.0) - 1000.0).abs() < 1e-9);
    assert_eq!(data_weight(0.0, dt, 60.0, 2.0), 1.0);
    let mut s = Scenario::preset("robust").unwrap();
    s.cases.physics.law.gauss_newton.as_mut().unwrap().tempering = -1.0;
    assert_eq!(
        s.validate().unwrap_err().field,
        "cases.physics.law.gauss_newton.tempering"
    );
    // The residual gate: κ ≥ 1, a window in (0, horizon].
    for (ratio, window, field) in [
        (0.5, 1.0, "ratio"),
        (2.0, 0.0, "window"),
        (2.0, 1e4, "window"),
    ] {
        let mut s = Scenario::preset("robust").unwrap();
        let gn = s.cases.nested.law.gauss_newton.as_mut().unwrap();
        gn.residual_gate = Some(cloe_drone::estimator::ResidualGate { ratio, window });
        let err = s.validate().unwrap_err();
        assert_eq!(
            err.field,
            format!("cases.nested.law.gauss_newton.residual_gate.{field}")
        );
    }
}

/// With tempering (60 s) and no stabilized forgetting, the `robust` laws on the paper's thrust
/// (`Scenario::use_paper_thrust`: the printed thrust law and the paper's thrust excitation;
/// seed 1): every case — Cases 2/3 from q alone — is within 4 σ of the run's Cramér–Rao bound
/// on every parameter the run identifies (measured: at most 1.9 σ), where untempered (measured
/// with g estimated) Case 1 is 30–50 σ off on θ1, θ2, θ9 and Cases 2/3 6–7 σ off on θ3, θ4
/// (their prior outweighs their data). And the law's P is then the covariance the sampled
/// noise implies: its σ is within a factor 3 of the bound. The preset knows g (θ̂9 held), so
/// the bound is that of θ1…θ8 given g; every case keeps the preset's quadratic ramp
/// (`tempering_power` 2) and residual gate.
#[test]
fn tempered_gauss_newton_reaches_the_cramer_rao_bound_on_the_robust_flight() {
    let mut s = Scenario::preset("robust").unwrap();
    // The paper's thrust: on the preset's own (3.5 N of thrust excitation instead of 6 N)
    // tempering alone leaves Case 1's θ2 at 5.5 σ, and the preset adds forgetting.
    s.use_paper_thrust();
    s.use_paper_attitude();
    for law in s.cases.cloe_laws_mut() {
        let gn = law.gauss_newton.as_mut().unwrap();
        gn.tempering = 60.0;
        // Tempering alone: the preset's forgetting keeps P at a 10-s window's covariance.
        gn.stabilized_forgetting = 0.0;
    }
    let bound = cloe_drone::analysis::crlb::CramerRaoBound::of(&s).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let mut r = Report::of(&sim);
    r.add_crlb(&bound);
    for (c, run) in r.cases.iter().zip(sim.cases()) {
        assert!(!c.diverged, "Case {} diverged", c.case);
        let eff = c.efficiency.unwrap();
        // The preset knows g: the bound of the others given it, as the efficiencies use.
        let sigma = &bound.for_case_given(c.case == 1, &c.held).sigma;
        let p = run.estimator.update_law().unwrap().0.covariance().unwrap();
        for k in 0..P {
            let (Some(e), Some(sd)) = (eff[k], sigma[k]) else {
                continue;
            };
            assert!(e < 4.0, "Case {}: θ{} {e:.1} σ of the bound", c.case, k + 1);
            let ratio = p[k][k].sqrt() / sd;
            assert!(
                (1.0 / 3.0..3.0).contains(&ratio),
                "Case {}: θ{}: P's σ {:.3e} against the bound {sd:.3e}",
                c.case,
                k + 1,
                p[k][k].sqrt()
            );
        }
    }
}

/// The `robust` preset as it is, on its own drone (seed 1): every case within 4 σ of the
/// run's Cramér–Rao bound (given g) on every parameter the run identifies — Cases 2/3 from
/// positions and angles alone, θ3 and θ4 included (measured: at most 2.0 σ, on θ8; θ3, θ4
/// 0.02–1.4 σ). With stabilized forgetting at 0.1 1/s and without the prior's pull, the
/// residual gate and Cases 2/3's tempering, Cases 2/3 are 6.7–7.5 σ off on θ3, θ4, held near
/// the prior.
#[test]
fn the_robust_preset_reaches_the_bound_in_every_case() {
    let s = Scenario::preset("robust").unwrap();
    let bound = cloe_drone::analysis::crlb::CramerRaoBound::of(&s).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let mut r = Report::of(&sim);
    r.add_crlb(&bound);
    for c in &r.cases {
        assert!(!c.diverged, "Case {} diverged", c.case);
        let eff = c.efficiency.unwrap();
        for k in 0..P {
            if let Some(e) = eff[k] {
                assert!(e < 4.0, "Case {}: θ{} {e:.2} σ of the bound", c.case, k + 1);
            }
        }
        // θ3 and θ4 are identified from this flight by every case.
        assert!(eff[2].is_some() && eff[3].is_some(), "Case {}", c.case);
    }
}

/// Holding g is an option a user chooses (`prior_sd_g` = 0): with it every CLOE case and
/// both Kalman comparators (`compare-robust`) hold θ̂9 at the prior's value bit for bit, and
/// the report says which parameter each case holds (only then is `held` in the JSON). The
/// preset itself holds nothing: it estimates g from the standard gravity's prior.
#[test]
fn holding_g_holds_it_in_every_case_and_says_so() {
    let mut s = Scenario::preset("compare-robust").unwrap();
    s.horizon = 3.0;
    let mut free = Simulation::new(s.clone()).unwrap();
    free.run_to_end();
    for c in &Report::of(&free).cases {
        assert!(!c.held.iter().any(|&h| h), "Case {} holds nothing", c.case);
        assert!(
            c.theta_hat[8] != s.theta0()[8],
            "Case {} estimates g",
            c.case
        );
    }
    for law in s.cases.cloe_laws_mut() {
        law.gauss_newton.as_mut().unwrap().prior_sd_g = Some(0.0);
    }
    s.cases.kalman_full.prior_sd_g = Some(0.0);
    s.cases.kalman_position.prior_sd_g = Some(0.0);
    let g = s.theta0()[8];
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let r = Report::of(&sim);
    assert_eq!(r.cases.len(), 5);
    for c in &r.cases {
        assert!(!c.diverged, "Case {} diverged", c.case);
        assert_eq!(c.theta_hat[8], g, "Case {}", c.case);
        assert!(
            c.held[8] && !c.held[..8].iter().any(|&h| h),
            "Case {}",
            c.case
        );
        assert!(
            c.theta_hat[0] != sim.scenario().theta0()[0],
            "Case {} learned 1/m",
            c.case
        );
    }
    let json = serde_json::to_value(&r).unwrap();
    assert!(json["cases"][0]["held"][8].as_bool().unwrap());
    // The sweep's statistics say so too.
    let sweep = cloe_drone::analysis::sweep::aggregate(&[(1, r.clone())]);
    assert!(sweep.cases.iter().all(|c| c.held[8]));
    // The paper's preset holds nothing, and says nothing about it.
    let mut p = Scenario::paper();
    p.horizon = 0.1;
    let mut sim = Simulation::new(p).unwrap();
    sim.run_to_end();
    let json = serde_json::to_value(Report::of(&sim)).unwrap();
    assert!(json["cases"][0].get("held").is_none());
}

/// Cases 2/3 of the `payload` preset (seed 1): with the covariance reset and the prior's
/// projection box both come back within 5 % of the new 1/m within 10 s of the drop (measured
/// 2.8 and 2.6 s) and stay there (Case 2 1.2 % off at 75 s); with the reset and without the
/// box Case 2 diverges (at 83.4 s)
/// after the reset (its drag θ̂2 absorbs the free-running model's error).
#[test]
fn with_the_prior_box_cases_2_and_3_track_the_payload_drop() {
    let run = |boxed: bool, horizon: f64| {
        let mut s = Scenario::preset("payload").unwrap();
        s.cases.physics.enabled = false;
        s.horizon = horizon;
        if !boxed {
            s.cases.admittance.law.projection = None;
            s.cases.nested.law.projection = None;
        }
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        let tracking = cloe_drone::analysis::tracking::tracking(&sim);
        let rec: Vec<Option<f64>> = tracking[0]
            .cases
            .iter()
            .map(|c| c.params.iter().find(|q| q.theta == 1).unwrap().recovery_s)
            .collect();
        (Report::of(&sim), rec)
    };
    let (r, rec) = run(true, 75.0);
    for (c, rec) in r.cases.iter().zip(&rec) {
        assert!(!c.diverged, "Case {} diverged", c.case);
        assert_eq!(c.covariance_resets, 1, "Case {}", c.case);
        let rec = rec.unwrap_or_else(|| panic!("Case {}: θ̂1 recovers", c.case));
        assert!(rec <= 10.0, "Case {}: recovery {rec} s", c.case);
        assert!(
            c.theta_err_pct[0] < 5.0,
            "Case {}: θ1 {} %",
            c.case,
            c.theta_err_pct[0]
        );
    }
    // Without the box Case 2 diverges at 83.4 s.
    let (r, _) = run(false, 100.0);
    assert!(r.cases[0].diverged, "Case 2 without the box");
}
