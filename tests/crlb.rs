//! The Cramér–Rao bound of a run: the trajectory sensitivities against the analytic hover
//! offset, the bound against the spread of an efficient estimator, and what the paper's run
//! cannot identify.
#![allow(clippy::needless_range_loop)]

use cloe_drone::analysis::crlb::{CramerRaoBound, bound, trajectory_sensitivity};
use cloe_drone::inputs::excitation::Excitation;
use cloe_drone::inputs::noise::Gaussian;
use cloe_drone::inputs::reference::PositionReference;
use cloe_drone::model::quadcopter::P;
use cloe_drone::scenario::Scenario;

/// At hover without excitation the drone settles at z = z^d + (g_c − θ9/θ1)/k_p (the printed
/// thrust law has no mass factor), so ∂z/∂θ1 → θ9/(θ1² k_p) and ∂z/∂θ9 → −1/(θ1 k_p), and
/// nothing else moves z.
#[test]
fn hover_sensitivities_match_the_analytic_offset() {
    let mut s = Scenario::paper();
    s.reference.position = PositionReference::Hover([0.0, 0.0, 1.0]);
    s.excitation = Excitation::none();
    s.horizon = 60.0;
    let th = s.theta_true();
    let kp = s.controller.kp_pos[2];
    let mut end = [[0.0; P]; 12];
    trajectory_sensitivity(&s, |_, sens| end = *sens).unwrap();
    let dz1 = th[8] / (th[0] * th[0] * kp);
    let dz9 = -1.0 / (th[0] * kp);
    assert!(
        (end[2][0] - dz1).abs() <= 1e-6 * dz1.abs(),
        "∂z/∂θ1 = {} vs {dz1}",
        end[2][0]
    );
    assert!(
        (end[2][8] - dz9).abs() <= 1e-6 * dz9.abs(),
        "∂z/∂θ9 = {} vs {dz9}",
        end[2][8]
    );
    for k in [1, 2, 3, 4, 5, 6, 7] {
        assert!(end[2][k].abs() < 1e-9, "∂z/∂θ{} = {}", k + 1, end[2][k]);
    }
    // At rest, the velocity sensitivities vanish.
    assert!(end[8][0].abs() < 1e-6 && end[8][8].abs() < 1e-6);
}

/// Linear regression y = X θ + e with e ~ N(0, σ²): the least-squares estimate is efficient,
/// its covariance is σ²(XᵀX)⁻¹, exactly the bound of F = XᵀX/σ². Over 400 noise draws the
/// sample variance of each estimate must match the bound within the χ² spread (6 σ of the
/// variance ratio for 399 degrees of freedom); a column of zeros is not identifiable.
#[test]
fn the_bound_equals_the_spread_of_an_efficient_estimator() {
    const M: usize = 60;
    let sigma = 0.3;
    let theta = [1.7, 0.18, 70.0, 70.0, 35.0, -1.0, 1.0, 0.0, 9.81];
    // Columns of different scales and some correlation; column 4 (θ5) is zero.
    let x = |j: usize, k: usize| -> f64 {
        if k == 4 {
            return 0.0;
        }
        let t = j as f64 * 0.1;
        libm::sin(t * (k as f64 + 1.0) + 0.3 * k as f64) * 10f64.powi(k as i32 % 3 - 1) + 0.2 * t
    };
    let mut f = [[0.0; P]; P];
    for j in 0..M {
        for a in 0..P {
            for b in 0..P {
                f[a][b] += x(j, a) * x(j, b) / (sigma * sigma);
            }
        }
    }
    let bd = bound(&f, &theta);
    assert!(bd.sigma[4].is_none(), "a zero column is not identifiable");
    // Least squares on the 8 live columns, 400 times.
    let live: Vec<usize> = (0..P).filter(|&k| k != 4).collect();
    let xm = nalgebra::DMatrix::from_fn(M, live.len(), |j, c| x(j, live[c]));
    let pinv = (xm.transpose() * &xm).try_inverse().unwrap() * xm.transpose();
    let mut g = Gaussian::new(42);
    let runs = 400;
    let mut est = vec![Vec::new(); live.len()];
    for _ in 0..runs {
        let y = nalgebra::DVector::from_fn(M, |j, _| {
            live.iter().map(|&k| x(j, k) * theta[k]).sum::<f64>() + sigma * g.sample()
        });
        let th = &pinv * y;
        for c in 0..live.len() {
            est[c].push(th[c]);
        }
    }
    let dof = (runs - 1) as f64;
    for (c, &k) in live.iter().enumerate() {
        let mean = est[c].iter().sum::<f64>() / runs as f64;
        let var = est[c].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / dof;
        let ratio = var / bd.sigma[k].unwrap().powi(2);
        let sd = (2.0 / dof).sqrt();
        assert!(
            (ratio - 1.0).abs() < 6.0 * sd,
            "θ{}: variance / bound² = {ratio}",
            k + 1
        );
    }
}

/// In the paper's run ψ ≡ 0 and ψ̇ ≡ 0: θ5…θ7 multiply zero columns of Φ and cannot be
/// learned from any sensor; θ1, θ3, θ4, θ9 can, better with q̇ than without.
#[test]
fn the_paper_run_cannot_identify_the_yaw_parameters() {
    let mut s = Scenario::paper();
    s.horizon = 30.0;
    let c = CramerRaoBound::of(&s).unwrap();
    for b in [&c.positions, &c.full_state] {
        for k in 4..7 {
            assert!(
                b.sigma[k].is_none(),
                "θ{} identifiable: {:?}",
                k + 1,
                b.sigma[k]
            );
        }
        for k in [0, 2, 3, 8] {
            assert!(b.sigma[k].is_some(), "θ{} not identifiable", k + 1);
        }
    }
    for k in [0, 2, 3, 8] {
        assert!(c.full_state.sigma[k].unwrap() <= c.positions.sigma[k].unwrap());
    }
    assert_eq!(c.samples, s.steps() + 1);
}

/// A sweep with the bound reports the run's bound (seed-independent) and each seed's error in
/// its units, consistent with the individual reports.
#[test]
fn a_sweep_reports_the_efficiency_against_the_bound() {
    let mut s = Scenario::paper();
    s.horizon = 8.0;
    let seeds = [3, 4, 5];
    let sw = cloe_drone::analysis::sweep::sweep_with_crlb(&s, &seeds, 2, &|_, _| {}).unwrap();
    let bound = CramerRaoBound::of(&s).unwrap();
    let theta = s.theta_true();
    for c in &sw.cases {
        let velocity = c.case == 1;
        assert_eq!(c.crlb_pct.unwrap(), bound.for_case(velocity).pct(&theta));
        let eff = c.efficiency.as_ref().unwrap();
        let sigma0 = bound.for_case(velocity).sigma[0].unwrap();
        // The mean efficiency of θ1 is the mean |θ̃1| (from Table II's %) over σ1.
        let e0 = eff[0].as_ref().unwrap();
        let err_pct = &c.theta_err_pct[0];
        assert!((e0.mean - err_pct.mean / 100.0 * theta[0] / sigma0).abs() <= 1e-9 * e0.mean);
        assert!(eff[4].is_none(), "θ5 not identifiable");
    }
    // Without the bound, no such fields.
    let plain = cloe_drone::analysis::sweep::sweep(&s, &seeds, 2, &|_, _| {}).unwrap();
    assert!(
        plain
            .cases
            .iter()
            .all(|c| c.crlb_pct.is_none() && c.efficiency.is_none())
    );
}

/// The forward-mode Jacobian of the closed loop equals central differences of the `f64`
/// closed loop (≤ 1e-6 relative to the column's scale) at states along a flight, for q, q̇
/// and Θ, the controller's model dependence included; and its value is the `f64` path's.
#[test]
fn closed_loop_jacobian_matches_central_differences() {
    use cloe_drone::model::ad::closed_loop_jacobian;
    use cloe_drone::model::controller::closed_loop;
    use cloe_drone::sim::drone::exogenous;
    let mut s = Scenario::preset("nine").unwrap();
    s.horizon = 4.0;
    let theta = s.theta_true();
    let mut sim = cloe_drone::Simulation::new(s.clone()).unwrap();
    for _ in 0..4 {
        sim.step_n(900);
        let st = *sim.plant_state();
        let q: [f64; 6] = st[..6].try_into().unwrap();
        let qd: [f64; 6] = st[6..].try_into().unwrap();
        let x = exogenous(&s, sim.time());
        let (acc, jac) = closed_loop_jacobian(&s.controller, &theta, &q, &qd, &x);
        assert_eq!(acc, closed_loop(&s.controller, &theta, &q, &qd, &x).accel);
        for j in 0..21 {
            let h = 1e-6
                * if j < 12 {
                    1.0
                } else {
                    theta[j - 12].abs().max(1.0)
                };
            let at = |sign: f64| {
                let (mut q, mut qd, mut th) = (q, qd, theta);
                match j {
                    0..=5 => q[j] += sign * h,
                    6..=11 => qd[j - 6] += sign * h,
                    _ => th[j - 12] += sign * h,
                }
                closed_loop(&s.controller, &th, &q, &qd, &x).accel
            };
            let (a, b) = (at(1.0), at(-1.0));
            let scale = (0..6).map(|i| jac[i][j].abs()).fold(1.0, f64::max);
            for i in 0..6 {
                let fd = (a[i] - b[i]) / (2.0 * h);
                assert!(
                    (jac[i][j] - fd).abs() <= 1e-6 * scale,
                    "∂q̈{i}/∂z{j}: {} vs {fd}",
                    jac[i][j]
                );
            }
        }
    }
}

/// The forward sensitivity equations (exact Jacobians, RK4) give the trajectory sensitivities
/// of central differences of whole trajectories, ≤ 1e-6 of each parameter's largest value,
/// along a flight that excites every parameter.
#[test]
fn forward_sensitivities_match_trajectory_differences() {
    use cloe_drone::analysis::crlb::forward_sensitivity;
    let mut s = Scenario::preset("nine").unwrap();
    s.horizon = 3.0;
    let mut fd = Vec::new();
    trajectory_sensitivity(&s, |_, sens| fd.push(*sens)).unwrap();
    let mut fwd = Vec::new();
    forward_sensitivity(&s, |_, sens| fwd.push(*sens)).unwrap();
    assert_eq!(fd.len(), fwd.len());
    for k in 0..P {
        let scale = fd
            .iter()
            .flat_map(|m| m.iter().map(move |row| row[k].abs()))
            .fold(0.0, f64::max);
        assert!(scale > 0.0, "θ{} moves nothing", k + 1);
        for (a, b) in fd.iter().zip(&fwd) {
            for i in 0..12 {
                assert!(
                    (a[i][k] - b[i][k]).abs() <= 1e-6 * scale,
                    "∂x{i}/∂θ{}: {} vs {}",
                    k + 1,
                    a[i][k],
                    b[i][k]
                );
            }
        }
    }
}

#[test]
fn the_bound_in_chunks_equals_the_bound_in_one_go() {
    use cloe_drone::analysis::crlb::FisherRun;
    let s = Scenario::from_json(r#"{"horizon": 2, "seed": 3}"#).unwrap();
    let whole = CramerRaoBound::of(&s).unwrap();
    let mut run = FisherRun::new(&s).unwrap();
    let mut chunks = 0;
    while !run.advance(333).unwrap() {
        chunks += 1;
        assert!(run.progress() > 0.0 && run.progress() < 1.0 && !run.is_done());
    }
    assert!(chunks >= 5, "{chunks}");
    assert_eq!(run.progress(), 1.0);
    assert_eq!(run.bound(), whole);
    // Nothing more to do once done.
    assert!(run.advance(10).unwrap());
    assert_eq!(run.bound(), whole);
}

/// The bound given a held parameter (an estimator that knows g) is the bound of the others'
/// block of the information alone: σ_k = ((F_uu)⁻¹)_kk^½, here against a direct inverse of
/// that block, never above the bound without the parameter held, and `None` for the held one.
#[test]
fn the_bound_given_g_is_that_of_the_other_parameters_block() {
    use cloe_drone::analysis::crlb::bound_given;
    let theta = [1.7, 0.18, 70.0, 70.0, 35.0, -1.0, 1.0, 0.1, 9.81];
    // An information with strong correlation between θ1 and θ9 (the hover's 1/m–g direction).
    let col = |k: usize, j: usize| -> f64 {
        let t = j as f64 * 0.05;
        let base = libm::sin(t * (k as f64 + 1.3) + 0.7 * k as f64);
        if k == 8 {
            0.95 * libm::sin(t * 1.3) + 0.05 * base
        } else {
            base
        }
    };
    let mut f = [[0.0; P]; P];
    for j in 0..200 {
        for a in 0..P {
            for b in 0..P {
                f[a][b] += col(a, j) * col(b, j) * 1e4;
            }
        }
    }
    let mut held = [false; P];
    held[8] = true;
    let given = bound_given(&f, &theta, &held);
    let plain = bound(&f, &theta);
    assert!(given.sigma[8].is_none());
    let fuu = nalgebra::DMatrix::from_fn(8, 8, |i, j| f[i][j]);
    let inv = fuu.try_inverse().unwrap();
    for k in 0..8 {
        let want = inv[(k, k)].sqrt();
        let got = given.sigma[k].unwrap();
        assert!(
            (got - want).abs() <= 1e-8 * want,
            "θ{}: {got} vs {want}",
            k + 1
        );
        assert!(got <= plain.sigma[k].unwrap() * (1.0 + 1e-12));
    }
    // θ1 is strongly correlated with θ9: knowing g tightens its bound several-fold.
    assert!(given.sigma[0].unwrap() < 0.5 * plain.sigma[0].unwrap());
    // Nothing held: the plain bound.
    assert_eq!(bound_given(&f, &theta, &[false; P]), plain);
}

/// The posterior (van Trees) bound adds the prior's information to the run's: for a diagonal
/// information σ_k² = 1/(F_kk + 1/sd_k²) exactly; with a correlated information it is the
/// diagonal of (F + P(0)⁻¹)⁻¹ (checked against nalgebra's inverse of the unscaled matrix); a
/// held parameter or a σ of 0 gets none, and a very loose prior gives the Cramér–Rao bound.
#[test]
fn the_posterior_bound_adds_the_priors_information() {
    use cloe_drone::analysis::crlb::{bound, posterior};
    use nalgebra::SMatrix;
    let mut f = [[0.0; 9]; 9];
    let sd = [0.5, 0.1, 20.0, 20.0, 10.0, 0.5, 0.5, 0.1, 0.015];
    for k in 0..9 {
        f[k][k] = 10f64.powi(k as i32 - 2);
    }
    let p = posterior(&f, &[false; 9], &sd);
    for k in 0..9 {
        let want = (1.0 / (f[k][k] + 1.0 / (sd[k] * sd[k]))).sqrt();
        let got = p.sigma[k].unwrap();
        assert!(
            (got - want).abs() <= 1e-12 * want,
            "θ{}: {got} vs {want}",
            k + 1
        );
    }
    // A very loose prior: the Cramér–Rao bound (of the diagonal information).
    let loose = posterior(&f, &[false; 9], &[1e12; 9]);
    let crlb = bound(&f, &[1.7, 0.18, 70.0, 70.0, 35.0, -1.0, 1.0, 0.0, 9.81]);
    for k in 0..9 {
        let (a, b) = (loose.sigma[k].unwrap(), crlb.sigma[k].unwrap());
        assert!((a - b).abs() <= 1e-6 * b, "θ{}: {a} vs {b}", k + 1);
    }
    // Correlated: an information with a nearly unexcited direction (θ1, θ9 together).
    for (i, j, v) in [(0, 8, 0.999_999), (2, 3, 0.5), (1, 4, -0.3)] {
        f[i][j] = v * (f[i][i] * f[j][j]).sqrt();
        f[j][i] = f[i][j];
    }
    let j = SMatrix::<f64, 9, 9>::from_fn(|a, b| {
        f[a][b] + if a == b { 1.0 / (sd[a] * sd[a]) } else { 0.0 }
    });
    let inv = j.try_inverse().unwrap();
    let p = posterior(&f, &[false; 9], &sd);
    for k in 0..9 {
        let want = inv[(k, k)].sqrt();
        let got = p.sigma[k].unwrap();
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "θ{}: {got} vs {want}",
            k + 1
        );
    }
    // Held, or a σ of 0: none for that parameter.
    let mut held = [false; 9];
    held[8] = true;
    assert_eq!(posterior(&f, &held, &sd).sigma[8], None);
    let mut sd0 = sd;
    sd0[8] = 0.0;
    assert_eq!(posterior(&f, &[false; 9], &sd0).sigma[8], None);
}

/// The efficient estimator's reference figures are those of |Z|, Z standard normal: its
/// median m solves erf(m/√2) = 1/2, its mean is √(2/π).
#[test]
fn the_efficient_references_are_those_of_a_standard_normal() {
    use cloe_drone::analysis::family::{EFFICIENT_MEAN, EFFICIENT_MEDIAN};
    assert!((libm::erf(EFFICIENT_MEDIAN / 2f64.sqrt()) - 0.5).abs() < 1e-8);
    assert!((EFFICIENT_MEAN - (2.0 / std::f64::consts::PI).sqrt()).abs() < 1e-8);
}
