//! Analytic identities: the regressor form against the physical equations, the integrator's
//! observed order, and the solution parameterizations of Theorems 2 and 4 against the
//! integrated plant.
#![allow(clippy::needless_range_loop)]
// Test-side reference values may use the platform's math library.
#![allow(clippy::disallowed_methods)]

use cloe_drone::estimator::ModelStart;
use cloe_drone::estimator::admittance::{self, AdmittanceFilter};
use cloe_drone::estimator::nested::{self, NestedFilter};
use cloe_drone::inputs::excitation::{Excitation, Sine};
use cloe_drone::inputs::noise::Gaussian;
use cloe_drone::inputs::reference::YawReference;
use cloe_drone::model::controller::closed_loop;
use cloe_drone::model::integrator::{STAGE_OFFSET, rk4_step};
use cloe_drone::model::quadcopter::{N, P, Physical, Regressor};
use cloe_drone::scenario::{InitialEstimate, ModelStartChoice, NoiseConfig};
use cloe_drone::sim::drone::{exogenous, plant_derivative};
use cloe_drone::{Scenario, Simulation};

const PLANT_DIM: usize = 2 * N;

/// A drone away from rest and rotating, so every transient term and every Coriolis term of
/// (18)/(27) matters.
fn moving_start(s: &mut Scenario) {
    s.initial_state.q = [0.3, -0.2, 0.5, 0.05, -0.04, 0.1];
    s.initial_state.qdot = [0.2, -0.1, 0.3, 0.1, 0.05, -0.1];
    s.reference.yaw = YawReference::Sine {
        amplitude: 0.3,
        period: 7.0,
        phase: 0.2,
        offset: 0.0,
    };
}

fn noise_free() -> NoiseConfig {
    NoiseConfig {
        position_mean_abs: [0.0; N],
        velocity_mean_abs: [0.0; N],
        ..NoiseConfig::default()
    }
}

#[test]
fn regressor_matches_physical_equations() {
    let phys = Physical {
        mass: 0.56,
        drag: 0.1,
        ixx: 0.0142,
        iyy: 0.0157,
        izz: 0.0284,
        g: 9.81,
    };
    let theta = phys.theta();
    let mut g = Gaussian::new(2024);
    for _ in 0..1000 {
        let q: [f64; N] = core::array::from_fn(|i| if i < 3 { 5.0 } else { 1.0 } * g.sample());
        let qd: [f64; N] = core::array::from_fn(|_| 2.0 * g.sample());
        let u: [f64; 4] = core::array::from_fn(|i| if i == 0 { 6.0 } else { 1.0 } * g.sample());
        let phi = Regressor::new(&q, &qd, &u);
        let sparse = phi.apply(&theta);
        // Dense Φᵀ Θ through nalgebra, independent of the sparse bookkeeping.
        let dense = nalgebra::SMatrix::<f64, N, P>::from_fn(|r, c| phi.to_dense()[r][c])
            * nalgebra::SVector::<f64, P>::from_column_slice(&theta);
        let direct = phys.acceleration(&q, &qd, &u);
        for i in 0..N {
            let scale = 1.0 + direct[i].abs();
            assert!((sparse[i] - direct[i]).abs() <= 1e-12 * scale, "row {i}");
            assert!((dense[i] - direct[i]).abs() <= 1e-12 * scale, "row {i}");
        }
    }
}

/// Final plant state of a noise-free run of `horizon` seconds at step `dt`.
fn plant_at(dt: f64, horizon: f64) -> [f64; PLANT_DIM] {
    let mut s = Scenario::preset("case1").unwrap();
    moving_start(&mut s);
    s.noise = noise_free();
    s.dt = dt;
    s.horizon = horizon;
    s.record_every = 1_000_000;
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    *sim.plant_state()
}

#[test]
fn plant_error_shrinks_with_fourth_order() {
    let horizon = 4.0;
    // dt·λ for the stiff attitude pole (≈ 487 rad/s) is 0.49 at the largest step: inside
    // RK4's asymptotic range.
    let reference = plant_at(6.25e-5, horizon);
    let dts = [1e-3, 5e-4, 2.5e-4];
    let errs: Vec<f64> = dts
        .iter()
        .map(|&dt| {
            let y = plant_at(dt, horizon);
            y.iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (order - 4.0).abs() < 0.3,
            "observed order {order}, errors {errs:?}"
        );
    }
}

/// Integrates the plant jointly with filters driven by its (q, q̇, Φ(q, q̇, u)) and returns
/// the largest |q(t) − solution(t)| over the run.
fn max_parameterization_error<const F: usize, const M: usize>(
    filter_rhs: impl Fn(&[f64], &[f64; N], &[f64; N], &Regressor, &mut [f64]),
    solution: impl Fn(&[f64], f64, &ModelStart) -> [f64; N],
) -> f64 {
    assert_eq!(M, PLANT_DIM + F);
    let mut s = Scenario::paper();
    moving_start(&mut s);
    let theta = s.theta_true();
    let start = ModelStart {
        q0: s.initial_state.q,
        qd0: s.initial_state.qdot,
    };
    let h = 1e-3;
    let mut y = [0.0; M];
    y[..N].copy_from_slice(&s.initial_state.q);
    y[N..PLANT_DIM].copy_from_slice(&s.initial_state.qdot);
    let mut worst: f64 = 0.0;
    for k in 0..8000 {
        let t0 = k as f64 * h;
        rk4_step(&mut y, h, |stage, yk, dy| {
            let exo = exogenous(&s, t0 + STAGE_OFFSET[stage] * h);
            let p: &[f64; PLANT_DIM] = yk[..PLANT_DIM].try_into().unwrap();
            let q: &[f64; N] = yk[..N].try_into().unwrap();
            let qd: &[f64; N] = yk[N..PLANT_DIM].try_into().unwrap();
            let dp = plant_derivative(&s.controller, &theta, p, &exo);
            dy[..PLANT_DIM].copy_from_slice(&dp);
            let cl = closed_loop(&s.controller, &theta, q, qd, &exo);
            filter_rhs(&yk[PLANT_DIM..], q, qd, &cl.phi, &mut dy[PLANT_DIM..]);
        });
        let tau = (k + 1) as f64 * h;
        let w = solution(&y[PLANT_DIM..], tau, &start);
        for i in 0..N {
            worst = worst.max((w[i] - y[i]).abs());
        }
    }
    worst
}

#[test]
fn theorem2_parameterization_reproduces_plant() {
    let s = Scenario::paper();
    let theta = s.theta_true();
    let f = AdmittanceFilter::new(s.cases.admittance.lambda1, s.cases.admittance.lambda2);
    let err = max_parameterization_error::<
        { admittance::FILTER_DIM },
        { PLANT_DIM + admittance::FILTER_DIM },
    >(
        |fs, q, qd, phi, df| f.filter_rhs(fs, q, qd, phi, df),
        |fs, tau, start| {
            let (tr, _) = f.transient(tau, start);
            f.solution(fs, &tr, &theta)
        },
    );
    assert!(err <= 1e-6, "max |q − (18)| = {err:e}");
}

#[test]
fn theorem4_parameterization_reproduces_plant() {
    let s = Scenario::paper();
    let theta = s.theta_true();
    let f = NestedFilter::new(s.cases.nested.lambda);
    let err =
        max_parameterization_error::<{ nested::FILTER_DIM }, { PLANT_DIM + nested::FILTER_DIM }>(
            |fs, q, qd, phi, df| f.filter_rhs(fs, q, qd, phi, df),
            |fs, tau, start| {
                let (tr, _) = f.transient(tau, start);
                f.solution(fs, &tr, &theta)
            },
        );
    assert!(err <= 1e-6, "max |q − (27)| = {err:e}");
}

/// Largest |w − q| per case over a noise-free, 8 s run from a moving start with Θ̂ frozen at
/// `estimate` and the models started at the drone's true initial state.
fn frozen_error(dt: f64, estimate: InitialEstimate) -> Vec<f64> {
    let mut s = Scenario::paper();
    moving_start(&mut s);
    s.noise = noise_free();
    s.dt = dt;
    s.horizon = 8.0;
    s.record_every = 1;
    s.initial_estimate = estimate;
    s.model_start = ModelStartChoice::Truth;
    s.cases.physics.gamma = [0.0; P];
    s.cases.admittance.gamma = [0.0; P];
    s.cases.nested.gamma = [0.0; P];
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let h = sim.history();
    assert_eq!(h.cases.len(), 3);
    h.cases
        .iter()
        .map(|ch| {
            let mut worst: f64 = 0.0;
            for i in 0..N {
                assert_eq!(ch.w[i].len(), h.t.len());
                for (w, q) in ch.w[i].iter().zip(&h.q[i]) {
                    worst = worst.max((w - q).abs());
                }
            }
            worst
        })
        .collect()
}

fn frozen_true_error(dt: f64) -> Vec<f64> {
    frozen_error(dt, InitialEstimate::Values(Scenario::paper().theta_true()))
}

/// With Θ̂ frozen at the truth, no noise and the true initial state, every case's model
/// output w equals the drone's q: to ≤ 1e-6 at dt = 0.5 ms, and the difference at 1 ms is
/// RK4 truncation (it falls by ≥ 8× when dt halves; the models integrate the same ODE in
/// other coordinates than the plant).
#[test]
fn frozen_true_models_reproduce_plant() {
    let coarse = frozen_true_error(1e-3);
    let fine = frozen_true_error(5e-4);
    for c in 0..3 {
        assert!(
            fine[c] <= 1e-6,
            "case {}: max |w − q| = {:e}",
            c + 1,
            fine[c]
        );
        assert!(
            coarse[c] <= 1e-5,
            "case {}: max |w − q| = {:e}",
            c + 1,
            coarse[c]
        );
        if coarse[c] > 1e-12 {
            assert!(
                coarse[c] / fine[c] >= 8.0,
                "case {}: not truncation error: {:e} at 1 ms, {:e} at 0.5 ms",
                c + 1,
                coarse[c],
                fine[c]
            );
        }
    }
}

/// The same models started from the truth but with Θ̂ off by 10 % do *not* reproduce the
/// plant: the identity above is not vacuous.
#[test]
fn wrong_frozen_models_do_not_reproduce_plant() {
    for (c, worst) in frozen_error(1e-3, InitialEstimate::Scale(0.9))
        .iter()
        .enumerate()
    {
        assert!(*worst > 1e-3, "case {}: max |w − q| = {worst:e}", c + 1);
    }
}

/// The controller's exact desired-angle derivatives agree with finite differences of φ^d, θ^d
/// along the flown trajectory.
#[test]
fn desired_angle_derivatives_are_exact_along_the_trajectory() {
    let mut s = Scenario::preset("case1").unwrap();
    moving_start(&mut s);
    s.excitation = Excitation {
        force: vec![Sine::new(1.0, 2.0, 0.0)],
        tau_phi: vec![Sine::new(0.5, 3.0, 0.0)],
        tau_theta: vec![Sine::new(0.5, 2.5, 0.0)],
        tau_psi: vec![Sine::new(0.5, 1.5, 0.0)],
    };
    let theta = s.theta_true();
    let h = 1e-4;
    let mut y = [0.0; PLANT_DIM];
    y[..N].copy_from_slice(&s.initial_state.q);
    y[N..].copy_from_slice(&s.initial_state.qdot);
    let desired = |y: &[f64; PLANT_DIM], t: f64| {
        let q: &[f64; N] = y[..N].try_into().unwrap();
        let qd: &[f64; N] = y[N..].try_into().unwrap();
        closed_loop(&s.controller, &theta, q, qd, &exogenous(&s, t)).desired
    };
    let mut hist = Vec::new();
    for k in 0..30_000 {
        let t0 = k as f64 * h;
        hist.push(desired(&y, t0));
        rk4_step(&mut y, h, |stage, yk, dy| {
            *dy = plant_derivative(
                &s.controller,
                &theta,
                yk,
                &exogenous(&s, t0 + STAGE_OFFSET[stage] * h),
            );
        });
    }
    let mut worst1: f64 = 0.0;
    let mut worst2: f64 = 0.0;
    // Skip the first 0.2 s, where the fast attitude mode (≈ 487 rad/s) of the moving start
    // makes higher derivatives too large for a finite-difference check at this step.
    for k in (2000..hist.len() - 1).step_by(97) {
        for a in 0..2 {
            let fd1 = (hist[k + 1][a].v - hist[k - 1][a].v) / (2.0 * h);
            let fd2 = (hist[k + 1][a].d1 - hist[k - 1][a].d1) / (2.0 * h);
            worst1 = worst1.max((fd1 - hist[k][a].d1).abs());
            worst2 = worst2.max((fd2 - hist[k][a].d2).abs());
        }
    }
    assert!(worst1 < 1e-5, "first derivative mismatch {worst1:e}");
    assert!(worst2 < 1e-3, "second derivative mismatch {worst2:e}");
}

/// The disturbance's closed-form share of a filter case's w
/// (`FilterMath::constant_response`) is the case's own filters driven by a column of Φᵀ that
/// is 1 on one row (q and q̇ zero), integrated by RK4 from zero and read through the case's own
/// solution and rate with Θ the unit vector of that column: Cases 2 and 3, rows x and y.
#[test]
fn the_constant_response_is_the_filters_response_to_a_unit_column() {
    use cloe_drone::estimator::admittance::AdmittanceFilter;
    use cloe_drone::estimator::filter::{FILTER_DIM, FilterMath};
    use cloe_drone::estimator::nested::NestedFilter;
    use cloe_drone::model::quadcopter::{N, NNZ, P, Regressor};
    fn check<F: FilterMath<K>, const K: usize>(f: &F) {
        let rates = f.decay_rates();
        // Φᵀ's nonzeros 0 (row x) and 2 (row y) are both of column θ1.
        for (row, k) in [(0usize, 0usize), (1, 2)] {
            let mut phi = Regressor([0.0; NNZ]);
            phi.0[k] = 1.0;
            let mut theta = [0.0; P];
            theta[0] = 1.0;
            let rhs = |y: &[f64]| {
                let mut dy = vec![0.0; FILTER_DIM];
                f.filter_rhs(y, &[0.0; N], &[0.0; N], &phi, &mut dy);
                dy
            };
            let (h, mut y) = (1e-3, vec![0.0; FILTER_DIM]);
            let axpy = |y: &[f64], a: f64, d: &[f64]| -> Vec<f64> {
                y.iter().zip(d).map(|(y, d)| y + a * d).collect()
            };
            for step in 1..=3000 {
                let k1 = rhs(&y);
                let k2 = rhs(&axpy(&y, h / 2.0, &k1));
                let k3 = rhs(&axpy(&y, h / 2.0, &k2));
                let k4 = rhs(&axpy(&y, h, &k3));
                for j in 0..FILTER_DIM {
                    y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
                }
                if step % 500 == 0 {
                    let tau = step as f64 * h;
                    let e: [f64; K] = rates.map(|r| (-r * tau).exp());
                    let w = f.solution(&y, &[0.0; N], &theta)[row];
                    let wd = f.rate(&y, &[0.0; N], &theta, &[0.0; P])[row];
                    let (g, gd) = f.constant_response(tau, &e, row);
                    assert!(
                        (g - w).abs() < 1e-9 * w.abs().max(1e-3),
                        "row {row}, τ {tau}: {g} vs {w}"
                    );
                    assert!(
                        (gd - wd).abs() < 1e-9 * wd.abs().max(1e-3),
                        "row {row}, τ {tau}: {gd} vs {wd}"
                    );
                }
            }
        }
    }
    check(&AdmittanceFilter::new(
        [2.0, 2.5, 3.0, 4.0, 4.0, 4.0],
        [5.0, 6.0, 6.0, 8.0, 8.0, 9.0],
    ));
    check(&NestedFilter::new([3.0, 3.5, 4.0, 5.0, 5.0, 6.0]));
}
