//! Beyond the paper: the persistent-excitation monitor, the "all nine" presets, the update-law
//! options (projection, schedules, normalization, least squares) and the Lyapunov functions and
//! practical bound of Theorems 1 and 3.
#![allow(clippy::needless_range_loop)]
// Test-side reference values may use the platform's math library.
#![allow(clippy::disallowed_methods)]

use cloe_drone::estimator::{Anneal, ProjectionBox, UpdateLaw};
use cloe_drone::model::quadcopter::{N, P};
use cloe_drone::scenario::{InitialEstimate, NoiseConfig};
use cloe_drone::{Scenario, Simulation};

fn run(s: Scenario) -> Simulation {
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    sim
}

fn noise_free(s: &mut Scenario) {
    s.noise = NoiseConfig {
        position_mean_abs: [0.0; N],
        velocity_mean_abs: [0.0; N],
        ..NoiseConfig::default()
    };
}

/// On the paper's presets the yaw-related parameters θ5…θ7 are reported unexcited in every
/// case; on the "all nine" scenario Case 1's monitor reports them excited.
#[test]
fn monitor_sees_the_unexcited_yaw_axis() {
    let mut s = Scenario::paper();
    s.horizon = 20.0;
    let r = cloe_drone::Report::of(&run(s));
    for c in &r.cases {
        let e = c.excitation.as_ref().expect("a window completed");
        assert_eq!(e.t_end, 20.0);
        for k in 4..7 {
            assert!(
                !e.excited[k],
                "paper case {} θ{} excited: {:?}",
                c.case,
                k + 1,
                e
            );
        }
        // The paper's Case 1 does excite 1/m, 1/Ixx, 1/Iyy, g.
        if c.case == 1 {
            for k in [0, 2, 3, 8] {
                assert!(e.excited[k], "paper case 1 θ{} unexcited: {:?}", k + 1, e);
            }
        }
    }
    let mut s = Scenario::preset("nine-case1").unwrap();
    s.horizon = 30.0;
    let r = cloe_drone::Report::of(&run(s));
    let e = r.cases[0].excitation.as_ref().unwrap();
    for k in 0..P {
        if k == 7 {
            continue; // θ8's column φ̇θ̇ is small; it is identified through its tiny truth.
        }
        assert!(e.excited[k], "nine θ{} unexcited: {e:?}", k + 1);
    }
}

/// Noise-free "all nine" Case 1 converges on all nine parameters, the error decreasing.
#[test]
fn noise_free_all_nine_case1_converges_on_all_nine() {
    let mut s = Scenario::preset("nine-case1").unwrap();
    noise_free(&mut s);
    let theta = s.theta_true();
    let sim = run(s);
    let h = sim.history();
    let err = |k: usize, t: f64| {
        let i = h.t.iter().position(|&x| x >= t).unwrap();
        let v = h.cases[0].theta[k][i];
        if theta[k] == 0.0 {
            (v - theta[k]).abs()
        } else {
            (v - theta[k]).abs() / theta[k].abs()
        }
    };
    for k in 0..P {
        assert!(err(k, 200.0) < 0.01, "θ{}: {}", k + 1, err(k, 200.0));
        assert!(err(k, 200.0) <= err(k, 60.0), "θ{} got worse", k + 1);
    }
    for k in 0..P {
        if theta[k] != 0.0 {
            assert!(err(k, 200.0) < 0.1 * err(k, 0.0), "θ{}", k + 1);
        }
    }
}

fn tight_box(theta: &[f64; P]) -> ProjectionBox {
    let lower = core::array::from_fn(|k| {
        if theta[k] == 0.0 {
            -0.01
        } else {
            theta[k] - 0.05 * theta[k].abs()
        }
    });
    let upper = core::array::from_fn(|k| {
        if theta[k] == 0.0 {
            0.01
        } else {
            theta[k] + 0.05 * theta[k].abs()
        }
    });
    ProjectionBox { lower, upper }
}

/// Starting at the truth with the paper's Case 1 law, noise drives θ̂ out of a ±5 % box;
/// with projection onto that box every recorded estimate stays inside.
#[test]
fn projection_keeps_estimates_in_their_box() {
    let mut s = Scenario::preset("case1").unwrap();
    s.horizon = 60.0;
    s.initial_estimate = InitialEstimate::Scale(1.0);
    let b = tight_box(&s.theta_true());
    let outside = |sim: &Simulation| {
        let th = &sim.history().cases[0].theta;
        (0..P)
            .flat_map(|k| th[k].iter().map(move |v| (k, *v)))
            .filter(|&(k, v)| v < b.lower[k] - 1e-12 || v > b.upper[k] + 1e-12)
            .count()
    };
    let free = run(s.clone());
    assert!(
        outside(&free) > 0,
        "the free run never left the box: the test would be vacuous"
    );
    s.cases.physics.law.projection = Some(b.clone());
    let boxed = run(s);
    assert_eq!(outside(&boxed), 0);
    assert!(!cloe_drone::Report::of(&boxed).cases[0].diverged);
}

#[test]
fn gain_schedule_freezes_then_anneals() {
    let law = UpdateLaw {
        projection: None,
        anneal: Some(Anneal {
            start: 30.0,
            time: 10.0,
        }),
        freeze_until: [0.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ..UpdateLaw::default()
    };
    let g = [2.0; P];
    assert_eq!(law.gain(&g, 10.0)[1], 0.0);
    assert_eq!(law.gain(&g, 10.0)[0], 2.0);
    assert_eq!(law.gain(&g, 25.0)[1], 2.0);
    assert!((law.gain(&g, 40.0)[0] - 1.0).abs() < 1e-15);
    assert!(UpdateLaw::default().is_plain() && !law.is_plain());
}

/// Theorems 1 and 3 bound V̇ and Ẇ by −α‖E‖² + (terms in ε_w, ε_h): once the transient has
/// passed, V (Case 1) and W (Cases 2/3) of a noise-free paper run decrease from one 5 s
/// sample to the next. Between samples they are *not* monotone: the approximation errors
/// ε_w, ε_h of the proofs are not zero (the models' filters and controllers run on w, not on
/// q), so V ripples by up to ≈ 1 % per 20 ms sample with the excitation; W's ripple is below
/// 1e-4 relative. The test checks both statements.
#[test]
fn lyapunov_functions_decrease_on_the_scale_of_seconds() {
    let mut s = Scenario::paper();
    noise_free(&mut s);
    let sim = run(s);
    let h = sim.history();
    let at = |c: usize, t: f64| {
        let i = h.t.iter().position(|&x| x >= t - 1e-9).unwrap();
        h.cases[c].series("lyapunov")[i]
    };
    for c in 0..3 {
        let samples: Vec<f64> = (4..=20).map(|j| at(c, 5.0 * j as f64)).collect();
        for w in samples.windows(2) {
            assert!(w[1] <= w[0], "case {}: {} → {}", c + 1, w[0], w[1]);
        }
        assert!(at(c, 100.0) < at(c, 0.0));
        let l = &h.cases[c].series("lyapunov");
        let ripple = l
            .windows(2)
            .skip(1000)
            .map(|w| (w[1] - w[0]) / w[0])
            .fold(f64::NEG_INFINITY, f64::max);
        let bound = if c == 0 { 0.05 } else { 1e-4 };
        assert!(
            ripple > 0.0,
            "case {}: exactly monotone, update the doc",
            c + 1
        );
        assert!(ripple < bound, "case {}: ripple {ripple}", c + 1);
    }
}

/// The optional high-pass of the angle rows (Case 1) leaves the noise-free paper run
/// converging on the parameters it excites.
#[test]
fn high_pass_option_still_converges() {
    let mut s = Scenario::preset("case1").unwrap();
    noise_free(&mut s);
    s.cases.physics.law.high_pass_angles = Some(5.0);
    let theta = s.theta_true();
    let r = cloe_drone::Report::of(&run(s));
    for k in [0, 1, 2, 3, 8] {
        let e = (r.cases[0].theta_hat[k] - theta[k]).abs() / theta[k].abs();
        assert!(e < 0.05, "θ{}: {e}", k + 1);
    }
}

#[test]
fn normalized_gradient_divides_the_plain_update() {
    use cloe_drone::estimator::AdaptationGain;
    let gamma = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
    let grad = [0.5, -1.0, 2.0, 0.1, -0.3, 0.7, 1.1, -2.0, 0.25];
    let m = [
        1.0, -2.0, 0.5, 3.0, 1.5, -1.0, 2.0, 0.3, 0.2, -0.4, 0.6, 1.0, -1.5,
    ];
    let plain = AdaptationGain::new(gamma, UpdateLaw::default()).apply(&grad, &m, 3.0);
    let mu = 0.01;
    let law = UpdateLaw {
        normalize: Some(mu),
        ..UpdateLaw::default()
    };
    let ng = AdaptationGain::new(gamma, law).apply(&grad, &m, 3.0);
    let norm2: f64 = m.iter().map(|v| v * v).sum();
    for k in 0..P {
        assert!((ng[k] - plain[k] / (1.0 + mu * norm2)).abs() < 1e-15 * plain[k].abs().max(1.0));
    }
}

/// The least-squares law keeps its covariance symmetric, positive definite and bounded by
/// max_trace (forgetting stops there). Without projection it drives θ̂3 beyond RK4's
/// stability limit within 1.4 s on this scenario (measured; the README reports it), so the
/// test runs it with the all-nine preset's physical box.
#[test]
fn least_squares_covariance_stays_bounded_and_positive() {
    use cloe_drone::estimator::LeastSquares;
    use nalgebra::{SMatrix, SymmetricEigen};
    let mut s = Scenario::preset("case1").unwrap();
    s.horizon = 20.0;
    let max_trace = 5000.0;
    s.cases.physics.law.least_squares = Some(LeastSquares {
        forgetting: 0.5,
        max_trace,
    });
    s.cases.physics.law.projection = Scenario::all_nine().cases.physics.law.projection;
    let theta = s.theta_true();
    let mut sim = Simulation::new(s).unwrap();
    let mut traces = Vec::new();
    while !sim.done() {
        sim.step_n(1000);
        let p = *sim.cases()[0]
            .estimator
            .update_law()
            .unwrap()
            .0
            .covariance()
            .unwrap();
        let m = SMatrix::<f64, P, P>::from_fn(|i, j| p[i][j]);
        for i in 0..P {
            for j in 0..P {
                assert!((p[i][j] - p[j][i]).abs() <= 1e-9 * m.norm());
            }
        }
        let eig = SymmetricEigen::new(m).eigenvalues;
        assert!(eig.min() > 0.0, "P not positive definite: {eig}");
        traces.push(m.trace());
    }
    let worst = traces.iter().cloned().fold(0.0, f64::max);
    // Forgetting multiplies by e^{λh} only while trace < max_trace.
    assert!(
        worst <= max_trace * (0.5f64 * 1e-3).exp() * (1.0 + 1e-9),
        "trace {worst}"
    );
    let r = cloe_drone::Report::of(&sim);
    assert!(!r.cases[0].diverged);
    // It does learn g·m at hover: θ9/θ1 close to the truth.
    let th = r.cases[0].theta_hat;
    assert!((th[8] / th[0] - theta[8] / theta[0]).abs() / (theta[8] / theta[0]) < 0.05);
}

/// Theorem 1: once the first monitor window has given ε̄_w, the error ‖E‖ of a noise-free
/// paper Case 1 run stays inside the practical bound μ1 = √2 ε̄_w/α (here with a wide
/// margin: the bound is conservative), and both series are recorded for Case 1 only.
#[test]
fn case1_error_stays_inside_theorem1_bound() {
    let mut s = Scenario::paper();
    noise_free(&mut s);
    s.horizon = 60.0;
    let sim = run(s);
    let h = sim.history();
    let c1 = &h.cases[0];
    assert_eq!(c1.series("E_norm").len(), h.t.len());
    assert_eq!(c1.series("mu1").len(), h.t.len());
    assert!(h.cases[1].series("E_norm").is_empty() && h.cases[2].series("mu1").is_empty());
    for (i, t) in h.t.iter().enumerate() {
        if *t >= 10.0 {
            assert!(
                c1.series("E_norm")[i] <= c1.series("mu1")[i],
                "t = {t}: ‖E‖ {} > μ1 {}",
                c1.series("E_norm")[i],
                c1.series("mu1")[i]
            );
        }
    }
    // The bound tightens as the estimates converge.
    let at = |t: f64| c1.series("mu1")[h.t.iter().position(|&x| x >= t).unwrap()];
    assert!(at(60.0) < at(15.0));
}

/// The Gauss–Newton law (Case 1, no Γ: P(0) from the prior's uncertainty, weights from the
/// sensor noise) converges on the excited parameters of a noise-free paper run, keeps P
/// symmetric positive definite and shrinking, and is refused where it does not apply.
#[test]
fn gauss_newton_law_converges_without_a_tuned_gain() {
    use cloe_drone::estimator::GaussNewton;
    let mut s = Scenario::preset("case1").unwrap();
    s.noise = NoiseConfig {
        position_mean_abs: [0.0; N],
        velocity_mean_abs: [0.0; N],
        ..NoiseConfig::default()
    };
    s.cases.physics.gamma = [0.0; P]; // unused by the law
    s.cases.physics.law.gauss_newton = Some(GaussNewton::new(0.5, Default::default()));
    let theta = s.theta_true();
    let mut sim = Simulation::new(s.clone()).unwrap();
    let p0 = *sim.cases()[0]
        .estimator
        .update_law()
        .unwrap()
        .0
        .covariance()
        .unwrap();
    sim.run_to_end();
    let r = cloe_drone::Report::of(&sim);
    assert!(!r.cases[0].diverged);
    // Measured: θ1 0.12 %, θ3 2.0 %, θ4 0.44 %, θ9 0.13 % (with the covariance step taken
    // after the update instead of before it, 0.08, 0.83, 0.002, 0.12 %: the approximate
    // sensitivity's result depends on the first second's steps).
    for (k, tol) in [(0, 0.005), (2, 0.03), (3, 0.01), (8, 0.005)] {
        let e = (r.cases[0].theta_hat[k] - theta[k]).abs() / theta[k].abs();
        assert!(e < tol, "θ{}: {:.3} % off", k + 1, 100.0 * e);
    }
    let p = *sim.cases()[0]
        .estimator
        .update_law()
        .unwrap()
        .0
        .covariance()
        .unwrap();
    let pm = nalgebra::SMatrix::<f64, P, P>::from_fn(|i, j| p[i][j]);
    assert!((pm - pm.transpose()).norm() <= 1e-12 * pm.norm());
    assert!(pm.cholesky().is_some(), "P positive definite");
    // The variances of the excited parameters shrink; those of θ5…θ7 (ψ ≡ 0) stay the prior's.
    for k in [0, 2, 3, 8] {
        assert!(
            p[k][k] < 1e-3 * p0[k][k],
            "θ{}: P {} of {}",
            k + 1,
            p[k][k],
            p0[k][k]
        );
    }
    for k in 4..7 {
        assert!(
            (p[k][k] - p0[k][k]).abs() <= 1e-6 * p0[k][k],
            "θ{}: {}",
            k + 1,
            p[k][k]
        );
    }
    // The error-dynamics sensitivity is Case 1's only, and not together with least squares.
    let mut bad = s.clone();
    bad.cases.nested.law.gauss_newton = s.cases.physics.law.gauss_newton;
    let e = bad.validate().unwrap_err();
    assert_eq!(e.field, "cases.nested.law.gauss_newton.sensitivity");
    let mut bad = s;
    bad.cases.physics.law.least_squares = Some(cloe_drone::estimator::LeastSquares {
        forgetting: 0.0,
        max_trace: 1.0,
    });
    assert_eq!(
        bad.validate().unwrap_err().field,
        "cases.physics.law.gauss_newton"
    );
}

/// With the exact sensitivity (forward-mode Jacobians of the model's closed loop) the
/// Gauss–Newton law identifies every excited parameter of a noise-free paper run within
/// 0.5 % (measured: at most 0.29 %, θ2), and 1/Ixx an order of magnitude better than the
/// error-dynamics sensitivity, which leaves it 2 % off at 100 s.
#[test]
fn gauss_newton_with_the_exact_sensitivity_identifies_the_drag() {
    use cloe_drone::estimator::{GaussNewton, Sensitivity};
    let mut s = Scenario::preset("case1").unwrap();
    s.noise = NoiseConfig {
        position_mean_abs: [0.0; N],
        velocity_mean_abs: [0.0; N],
        ..NoiseConfig::default()
    };
    let law = |sensitivity| GaussNewton::new(0.5, sensitivity);
    let theta = s.theta_true();
    let err = |sens| {
        let mut s = s.clone();
        s.cases.physics.law.gauss_newton = Some(law(sens));
        let r = cloe_drone::Report::of(&run(s));
        assert!(!r.cases[0].diverged);
        r.cases[0].theta_hat
    };
    let exact = err(Sensitivity::Exact);
    for k in [0, 1, 2, 3, 8] {
        let e = (exact[k] - theta[k]).abs() / theta[k].abs();
        assert!(e < 0.005, "θ{}: {:.3} % off", k + 1, 100.0 * e);
    }
    let approx = err(Sensitivity::ErrorDynamics);
    assert!(
        (approx[2] - theta[2]).abs() > 10.0 * (exact[2] - theta[2]).abs(),
        "the approximation is less accurate on θ3: {} against {}",
        approx[2],
        exact[2]
    );
}
