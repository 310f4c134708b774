//! The Kalman comparators (Cases 4 and 5, `src/estimator/kalman.rs`) against independent
//! references: a hand-written linear Kalman filter where the extended filter is exact, central
//! finite differences of the RK4 map for its transition matrix, the χ² distribution of the
//! normalized estimation error over seeds, and P's symmetry and positive definiteness.

use cloe_drone::Scenario;
use cloe_drone::Simulation;
use cloe_drone::estimator::kalman::{
    AccelModel, ClosedLoopModel, Cov, NM, NML, NX, NXD, NXDL, NXL, filter_step, process_noise,
    propagate,
};
use cloe_drone::model::controller::{Exogenous, Gains};
use cloe_drone::model::quadcopter::N;
use cloe_drone::scenario::InitialEstimate;
use nalgebra::{DMatrix, DVector, SMatrix};

/// A small deterministic generator for the tests' own draws (SplitMix64 + Box–Muller).
struct Draw(u64);

impl Draw {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    #[allow(clippy::disallowed_methods)]
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.unit().max(1e-300), self.unit());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// q̈ = J x: a linear model (stable PD-like diagonal plus couplings and a Θ input).
struct Linear {
    j: [[f64; NX]; N],
}

impl Linear {
    fn new(d: &mut Draw) -> Self {
        let mut j = [[0.0; NX]; N];
        for (i, row) in j.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = 0.3 * (d.unit() - 0.5);
                if c == i {
                    *v -= 4.0 + i as f64;
                }
                if c == N + i {
                    *v -= 3.0;
                }
            }
        }
        Self { j }
    }
}

impl AccelModel for Linear {
    fn accel(&self, _stage: usize, x: &[f64; NX]) -> ([f64; N], [[f64; NX]; N]) {
        let a = core::array::from_fn(|i| (0..NX).map(|c| self.j[i][c] * x[c]).sum());
        (a, self.j)
    }
}

/// The linear filter written out: F = RK4's polynomial of hA, batch update in Joseph form
/// with an explicit inverse, P⁻ = F P Fᵀ + Q_d (all with dynamic matrices, nothing shared
/// with the crate but the model's matrix).
#[allow(clippy::too_many_arguments)]
fn hand_kf(
    lin: &Linear,
    x: &mut DVector<f64>,
    p: &mut DMatrix<f64>,
    z: Option<&[f64]>,
    r: &[f64],
    h: f64,
    accel_sd: &[f64; N],
    walk_sd: &[f64; 9],
) {
    if let Some(z) = z {
        let m = z.len();
        let mut hm = DMatrix::zeros(m, NX);
        for i in 0..m {
            hm[(i, i)] = 1.0;
        }
        let rm = DMatrix::from_diagonal(&DVector::from_column_slice(&r[..m]));
        let s = &hm * &*p * hm.transpose() + &rm;
        let k = &*p * hm.transpose() * s.try_inverse().unwrap();
        let nu = DVector::from_column_slice(z) - &hm * &*x;
        *x += &k * nu;
        let a = DMatrix::identity(NX, NX) - &k * &hm;
        *p = &a * &*p * a.transpose() + &k * rm * k.transpose();
    }
    let mut am = DMatrix::zeros(NX, NX);
    for i in 0..N {
        am[(i, N + i)] = 1.0;
        for c in 0..NX {
            am[(N + i, c)] = lin.j[i][c];
        }
    }
    let ha = am * h;
    let ha2 = &ha * &ha;
    let ha3 = &ha2 * &ha;
    let ha4 = &ha3 * &ha;
    let f = DMatrix::identity(NX, NX) + &ha + ha2 / 2.0 + ha3 / 6.0 + ha4 / 24.0;
    let mut qd = DMatrix::zeros(NX, NX);
    for i in 0..N {
        let s2 = accel_sd[i] * accel_sd[i];
        qd[(i, i)] = s2 * h.powi(3) / 3.0;
        qd[(i, N + i)] = s2 * h * h / 2.0;
        qd[(N + i, i)] = s2 * h * h / 2.0;
        qd[(N + i, N + i)] = s2 * h;
    }
    for k in 0..9 {
        qd[(NM + k, NM + k)] = walk_sd[k] * walk_sd[k] * h;
    }
    *x = &f * &*x;
    *p = &f * &*p * f.transpose() + qd;
}

#[test]
fn on_a_linear_model_the_filter_equals_a_hand_written_kalman_filter() {
    let mut d = Draw(7);
    let lin = Linear::new(&mut d);
    let (h, accel_sd, walk_sd) = (0.01, [0.3; N], [0.02; 9]);
    let qd = process_noise::<NX, NM>(h, &accel_sd, &walk_sd);
    let r: Vec<f64> = (0..NM).map(|i| 0.01 * (1.0 + i as f64)).collect();
    for channels in [NM, N] {
        let mut x = [0.0; NX];
        let mut p = Cov::identity();
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = d.normal();
            p[(i, i)] = 0.5 + i as f64 / NX as f64;
        }
        let mut hx = DVector::from_column_slice(&x);
        let mut hp = DMatrix::from_column_slice(NX, NX, p.as_slice());
        let mut truth = x.map(|v| v + 0.3 * d.normal());
        for step in 0..300 {
            let z: Vec<f64> = (0..channels)
                .map(|i| truth[i] + r[i].sqrt() * d.normal())
                .collect();
            let z = (step % 3 != 1).then_some(&z[..]);
            filter_step(&mut x, &mut p, z, &r, h, &lin, &qd);
            hand_kf(&lin, &mut hx, &mut hp, z, &r, h, &accel_sd, &walk_sd);
            truth = propagate(&truth, h, &lin).0;
        }
        let scale_x = hx.amax();
        for i in 0..NX {
            assert!(
                (x[i] - hx[i]).abs() <= 1e-9 * scale_x,
                "{channels} channels: x[{i}] {} vs {}",
                x[i],
                hx[i]
            );
            for j in 0..NX {
                let (a, b) = (p[(i, j)], hp[(i, j)]);
                assert!(
                    (a - b).abs() <= 1e-9 * hp.amax(),
                    "{channels} channels: P[{i}][{j}] {a} vs {b}"
                );
            }
        }
    }
}

#[test]
fn the_transition_matrix_is_the_jacobian_of_the_rk4_map() {
    let gains = Gains::default();
    let s = Scenario::all_nine();
    let theta = s.theta_true();
    // A state away from hover, with the "all nine" excitation's inputs at t = 3 s.
    let exo: [Exogenous; 3] = core::array::from_fn(|k| {
        let t = 3.0 + 0.0005 * k as f64;
        let mut e = Exogenous {
            t,
            ..Default::default()
        };
        e.reference.pos[0] = [1.0, 0.3, -0.2, 0.1, 0.0];
        e.reference.pos[2] = [6.0, 0.0, 0.1, 0.0, 0.0];
        e.reference.yaw = [0.3, 0.2, -0.1];
        e.eta = [0.5, 2.0, -3.0, 1.0];
        e.eta_dot = [1.0, 20.0, 10.0, -5.0];
        e
    });
    let model = ClosedLoopModel {
        gains: &gains,
        exo: &exo,
        lag_floor: 1e-3,
    };
    check_transition::<NX, NM>(&model, &theta, &[]);
    // With the disturbance's two states (d̂ away from 0): their columns of F too.
    check_transition::<NXD, NM>(&model, &theta, &[0.3, -0.2]);
    // With the motors' lag (ū after q̇, τ̂ last), τ̂ above and below the floor of one step
    // (the blend), without and with the disturbance.
    for tau in [0.02, 0.0004] {
        check_transition::<NXL, NML>(&model, &theta, &[tau]);
        check_transition::<NXDL, NML>(&model, &theta, &[0.3, -0.2, tau]);
    }
}

/// F of [`propagate`] against central differences of the RK4 map, column by column, at a
/// state away from hover (for a state of dimension X whose dynamic part has M components: with
/// the lag, ū after q̇ away from the command; the constants after Θ `tail`).
fn check_transition<const X: usize, const M: usize>(
    model: &impl AccelModel<X, M>,
    theta: &[f64; 9],
    tail: &[f64],
) {
    let mut x = [0.0; X];
    x[..NM].copy_from_slice(&[
        0.8, -0.3, 6.2, 0.1, -0.15, 0.25, 0.4, 0.2, -0.1, 0.5, -0.3, 0.2,
    ]);
    x[NM..M].copy_from_slice(&[17.0, 0.02, -0.01, 0.005][..M - NM]);
    for k in 0..9 {
        x[M + k] = theta[k] * (1.0 + 0.1 * k as f64);
    }
    x[M + 9..].copy_from_slice(tail);
    let h = 1e-3;
    let (_, sens) = propagate(&x, h, model);
    // Tolerance relative to the entry, or to the column's largest entry for entries far below
    // it (the differences' rounding error is about ε·|x|/δ per column, not per entry).
    for c in 0..X {
        let col = (0..M).map(|r| sens[(r, c)].abs()).fold(0.0, f64::max);
        // τ̂ (below the floor, 0.4 ms) by a step of its own size's order.
        let d = 1e-5
            * x[c]
                .abs()
                .max(if c == X - 1 && M == NML { 1e-3 } else { 1e-1 });
        let (mut xp, mut xm) = (x, x);
        xp[c] += d;
        xm[c] -= d;
        let step = |x: &[f64; X]| propagate(x, h, model).0;
        let (fp, fm) = (step(&xp), step(&xm));
        for r in 0..M {
            let fd = (fp[r] - fm[r]) / (2.0 * d);
            let got = sens[(r, c)];
            // The differences' own rounding, about ε·|x_r|/δ (ū's thrust is ≈ 17).
            let rounding = 4.0 * f64::EPSILON * fp[r].abs().max(1.0) / d;
            assert!(
                (got - fd).abs() <= 1e-6 * got.abs().max(col) + rounding,
                "X = {X}: ∂x{r}/∂x{c}: {got} vs central difference {fd}"
            );
        }
    }
}

/// P of a Kalman case from its state (column 0 x̂, then P column-major).
fn covariance_of(state: &[f64]) -> SMatrix<f64, NX, NX> {
    SMatrix::<f64, NX, NX>::from_column_slice(&state[NX..NX + NX * NX])
}

fn kalman_only(mut s: Scenario) -> Scenario {
    s = s.with_kalman();
    s.cases.physics.enabled = false;
    s.cases.admittance.enabled = false;
    s.cases.nested.enabled = false;
    s
}

#[test]
fn covariance_stays_symmetric_positive_definite_and_runs_are_deterministic() {
    let mut s = kalman_only(Scenario::all_nine());
    s.horizon = 10.0;
    let mut a = Simulation::new(s.clone()).unwrap();
    let mut b = Simulation::new(s).unwrap();
    for _ in 0..100 {
        a.step_n(100);
        b.step_n(100);
        for (ca, cb) in a.cases().iter().zip(b.cases()) {
            let (sa, sb) = (ca.estimator.state(), cb.estimator.state());
            assert!(sa.iter().zip(sb).all(|(u, v)| u.to_bits() == v.to_bits()));
            let p = covariance_of(sa);
            assert_eq!(p, p.transpose(), "P is not exactly symmetric");
            assert!(p.cholesky().is_some(), "P is not positive definite");
        }
    }
    assert!(a.cases().iter().all(|c| c.divergence.is_none()));
}

/// Over 20 seeds, Θ̂(0) drawn from the filter's own prior N(Θ, diag(σ²)) (σ 10 %) and the
/// model start from the first measurement: the normalized estimation error squared at the end
/// of a 20 s run of the paper's flight, averaged over the seeds, against the χ² 95 % interval
/// of 20·n degrees of freedom divided by 20 (n = 21 for the whole state, 12 for [q, q̇], 9 for
/// Θ).
///
/// What holds, and is asserted: neither filter is **overconfident** on [q, q̇] or on Θ (mean
/// NEES ≤ the interval's upper end), and the full-state filter is not overconfident on the
/// whole state. Measured (README): on [q, q̇] both are conservative (mean ≈ 5 for 12 dof:
/// the q̈ process noise they assume, σ_a = 0.001, has no counterpart in the drone, which is
/// exactly in the model class), on Θ the full filter is consistent (7.5 in [7.2, 11.0]).
/// What does not hold, and is reported instead of asserted: the q-only filter is
/// overconfident on the whole state (mean 321, five seeds above 500) — its error lies along a
/// direction of nearly −1 correlation between φ̇ (which it does not measure) and θ3 = 1/Ixx
/// that its covariance believes known to 1e-4 of the prior spread: the classical
/// inconsistency of an EKF linearized at its own wrong estimate (spurious information along a
/// direction the linearization makes look observable).
#[test]
fn nees_over_twenty_seeds_is_consistent_with_chi_square() {
    let base = kalman_only(Scenario::paper());
    let sd_rel = 0.1;
    let mut sums = [[0.0; 3]; 2];
    let seeds = 20;
    for seed in 1..=seeds {
        let mut s = base.clone();
        s.seed = seed;
        s.horizon = 20.0;
        s.cases.kalman_full.prior_sd_relative = sd_rel;
        s.cases.kalman_position.prior_sd_relative = sd_rel;
        let truth = s.theta_true();
        let mut d = Draw(1000 + seed);
        let floor = s.cases.kalman_full.prior_sd_absolute;
        let theta0 = truth.map(|t| t + (sd_rel * t.abs()).max(floor) * d.normal());
        s.initial_estimate = InitialEstimate::Values(theta0);
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        for (c, case) in sim.history().cases.iter().enumerate() {
            for (k, series) in case.theory.iter().enumerate() {
                sums[c][k] += series.last().unwrap() / seeds as f64;
            }
        }
    }
    // χ²(n·20)/20 95 % intervals (Wilson–Hilferty): 21 dof [18.26, 23.93], 12 dof
    // [9.96, 14.27], 9 dof [7.25, 10.96].
    let interval = |dof: f64| {
        let n = dof * seeds as f64;
        let q = |z: f64| n * (1.0 - 2.0 / (9.0 * n) + z * (2.0 / (9.0 * n)).sqrt()).powi(3);
        (q(-1.959964) / seeds as f64, q(1.959964) / seeds as f64)
    };
    for (c, name) in ["kalman_full", "kalman_position"].iter().enumerate() {
        for (k, dof) in [21.0, 12.0, 9.0].into_iter().enumerate() {
            let (lo, hi) = interval(dof);
            eprintln!(
                "{name} NEES[{k}] mean {:.3} (χ² 95 %: {lo:.2}–{hi:.2})",
                sums[c][k]
            );
        }
    }
    let checked = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2)];
    for (c, k) in checked {
        let name = ["kalman_full", "kalman_position"][c];
        let dof = [21.0, 12.0, 9.0][k];
        let (_, hi) = interval(dof);
        let m = sums[c][k];
        assert!(
            m <= hi,
            "{name}: mean NEES {m:.3} over {seeds} seeds above the χ² 95 % interval's upper end {hi:.2} ({dof} dof): overconfident"
        );
    }
}

/// Case 5's overconfidence on the whole state (see the test above) is mostly its
/// linearization at a wrong estimate: started at the true Θ, with the same prior covariance
/// (σ 10 %) and everything else as above, its mean NEES at the end is 25.9 (measured) against
/// the χ² interval's 18.3–23.9 for 21 dof, instead of 321 — still slightly overconfident
/// along the φ̇–θ3 direction although both of its blocks are conservative ([q, q̇] 3.5 for 12
/// dof, Θ 1.8 for 9; its P(0) claims a 10 % error that is not there). Asserted: at the true Θ
/// the whole-state NEES is within 1.5× the interval's upper end (it would be ≈ 13× if the
/// overconfidence did not come from the linearization point).
#[test]
fn case_5s_overconfidence_is_its_linearization_at_a_wrong_estimate() {
    let mut base = kalman_only(Scenario::paper());
    base.cases.kalman_full.enabled = false;
    let seeds = 20;
    let mut sum = [0.0; 3];
    for seed in 1..=seeds {
        let mut s = base.clone();
        s.seed = seed;
        s.horizon = 20.0;
        s.cases.kalman_position.prior_sd_relative = 0.1;
        s.initial_estimate = InitialEstimate::Values(s.theta_true());
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        let case = &sim.history().cases[0];
        for (k, series) in case.theory.iter().enumerate() {
            sum[k] += series.last().unwrap() / seeds as f64;
        }
    }
    eprintln!(
        "kalman_position started at the true Θ: mean NEES whole {:.3}, [q, q̇] {:.3}, Θ {:.3}",
        sum[0], sum[1], sum[2]
    );
    // χ²(21·20)/20's upper 95 % end (Wilson–Hilferty), as above.
    let n = 21.0 * seeds as f64;
    let hi =
        n * (1.0 - 2.0 / (9.0 * n) + 1.959964 * (2.0 / (9.0 * n)).sqrt()).powi(3) / seeds as f64;
    assert!(
        sum[0] <= 1.5 * hi,
        "whole-state NEES {:.3} above 1.5 × {hi:.2} even at the true Θ",
        sum[0]
    );
}

/// `compare-robust` tells its Kalman comparators the q̈ noise of a drone in their model class
/// (σ_a = `ROBUST_KALMAN_ACCEL_NOISE`, 10⁻⁴, instead of the default 10⁻³, which makes the
/// filter discount what the all-nine flight's data say about the drag): on the worst Case 4
/// run of the family it was chosen on (family seed 4, drone 6, noise seed 3) the drag θ2 ends
/// 4.7 σ of the Cramér–Rao bound off with the default and within 3 σ with the preset's.
#[test]
fn compare_robusts_process_noise_keeps_case_4_near_the_bound() {
    use cloe_drone::analysis::crlb::CramerRaoBound;
    use cloe_drone::analysis::family;
    use cloe_drone::scenario::presets::ROBUST_KALMAN_ACCEL_NOISE;
    let base = Scenario::preset("compare-robust").unwrap();
    assert_eq!(
        base.cases.kalman_full.accel_noise,
        [ROBUST_KALMAN_ACCEL_NOISE; N]
    );
    let m = &family::draw(7, 4)[6];
    let mut s = family::adapt(&base.clone().only_case(4), m);
    s.seed = m.noise_seed(3);
    let bound = CramerRaoBound::of(&s).unwrap().full_state;
    let truth = s.theta_true();
    let drag_error = |accel_noise: f64| {
        let mut s = s.clone();
        s.cases.kalman_full.accel_noise = [accel_noise; N];
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        let r = cloe_drone::Report::of(&sim);
        assert!(!r.cases[0].diverged);
        bound.in_sigmas(&r.cases[0].theta_hat, &truth)[1].unwrap()
    };
    let (default, preset) = (drag_error(1e-3), drag_error(ROBUST_KALMAN_ACCEL_NOISE));
    eprintln!("Case 4's θ2: {default:.2} σ (σ_a 1e-3), {preset:.2} σ (the preset's)");
    assert!(default > 4.0, "the default's θ2 at {default:.2} σ");
    assert!(preset < 3.0, "the preset's θ2 at {preset:.2} σ");
}

/// What each case states for Θ̂ (`theta_sd`): a Kalman filter's is √diag of its P's Θ block,
/// a Gauss–Newton law's √diag of its covariance, and neither claims more certainty than the
/// posterior (van Trees) bound with its own prior allows (the floor any estimator with that
/// prior has); the EKF measuring q and q̇ states about that floor (efficient), and the paper's
/// laws state nothing.
#[test]
fn no_case_states_a_sigma_below_its_posterior_bound() {
    let mut s = Scenario::preset("compare-robust").unwrap();
    s.horizon = 30.0;
    let bound = cloe_drone::analysis::crlb::CramerRaoBound::of(&s).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end();
    let mut r = cloe_drone::Report::of(&sim);
    r.add_crlb(&bound);
    for c in &r.cases {
        let sd = c
            .theta_sd
            .expect("every case of compare-robust has a covariance");
        let post = c.posterior_pct.unwrap();
        for k in 0..9 {
            let Some(p) = post[k] else { continue };
            let t = c.theta_true[k];
            let stated = 100.0 * sd[k] / if t != 0.0 { t.abs() } else { 1.0 };
            assert!(
                stated >= 0.95 * p,
                "case {} θ{}: stated {stated} % < bound {p} %",
                c.case,
                k + 1
            );
            if c.case == 4 {
                assert!(
                    stated <= 1.3 * p,
                    "case 4 θ{}: stated {stated} %, bound {p} %",
                    k + 1
                );
            }
        }
    }
    let mut paper = Simulation::new(Scenario::paper()).unwrap();
    paper.step_n(10);
    let r = cloe_drone::Report::of(&paper);
    assert!(r.cases.iter().all(|c| c.theta_sd.is_none()));
}
