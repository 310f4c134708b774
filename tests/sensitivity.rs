//! The exact sensitivity's right-hand side Ṡ = [S_ẇ; (∂ẅ/∂[w, ẇ]) S + ∂ẅ/∂Θ̂] evaluated as
//! nine directions of one forward pass (`sensitivity::derivative_along`, what the
//! Gauss–Newton cases step with) against the variational equation as written: the closed
//! loop's full 6×21 Jacobian (`ad::closed_loop_jacobian`) times S (`sensitivity::derivative`,
//! the reference kept for this test).
#![allow(clippy::needless_range_loop)]

use cloe_drone::estimator::sensitivity::{DIM, derivative, derivative_along};
use cloe_drone::model::ad::{JAC_INPUTS, closed_loop_jacobian};
use cloe_drone::model::controller::{ClosedLoop, Exogenous, Gains, ReferenceSample, closed_loop};
use cloe_drone::model::quadcopter::{N, P, THETA_PAPER, Theta};

/// A deterministic pseudo-random number in [−1, 1] from an index.
fn noise(k: usize) -> f64 {
    libm::sin(12.9898 * k as f64 + 78.233 * libm::sin(0.37 * k as f64))
}

/// A state of the model near the paper's flight: positions within metres, angles within
/// 0.3 rad, rates, Θ̂ within ±40 % of the paper's, an exogenous input with a moving reference
/// and excitation, and an S whose rows span five decades (as S's do over a run).
fn sample(k: usize) -> (Theta, [f64; N], [f64; N], Exogenous, Vec<f64>) {
    let mut n = 1000 * k;
    let mut r = || {
        n += 1;
        noise(n)
    };
    let theta: Theta = core::array::from_fn(|p| THETA_PAPER[p] * (1.0 + 0.4 * r()) + 0.05 * r());
    let q: [f64; N] = core::array::from_fn(|i| if i < 3 { 2.0 * r() } else { 0.3 * r() });
    let qd: [f64; N] = core::array::from_fn(|_| r());
    let reference = ReferenceSample {
        pos: core::array::from_fn(|_| core::array::from_fn(|_| r())),
        yaw: core::array::from_fn(|_| 0.2 * r()),
    };
    let exo = Exogenous {
        t: 3.0 + r(),
        reference,
        eta: core::array::from_fn(|_| 0.5 * r()),
        eta_dot: core::array::from_fn(|_| 0.5 * r()),
    };
    let s: Vec<f64> = (0..DIM)
        .map(|j| r() * libm::pow(10.0, 2.0 * r() + (j % 3) as f64 - 2.0))
        .collect();
    (theta, q, qd, exo, s)
}

/// Over 200 states, with the printed thrust law and with a mass factor: the rows Ṡ_w = S_ẇ
/// are S's, bit for bit, and each entry of Ṡ_ẇ equals the Jacobian's product to 1e-12 of the
/// magnitude of the sum it is (Σ_j |J_ij S_jp| + |J_i,Θp|: the bound of a reordered
/// floating-point sum, the only way the two evaluations differ).
#[test]
fn directional_sensitivity_equals_the_jacobian_times_s() {
    let mut worst = 0.0_f64;
    for mass in [None, Some(0.8)] {
        let gains = Gains {
            mass,
            ..Gains::default()
        };
        for k in 0..200 {
            let (theta, q, qd, exo, s) = sample(k);
            let (_, jac): (_, [[f64; JAC_INPUTS]; N]) =
                closed_loop_jacobian(&gains, &theta, &q, &qd, &exo);
            let (mut want, mut got) = (vec![0.0; DIM], vec![0.0; DIM]);
            derivative(&jac, &s, &mut want);
            derivative_along(&gains, &theta, (&q, &qd), &exo, &s, &mut got);
            assert_eq!(got[..N * P], want[..N * P], "Ṡ_w = S_ẇ");
            for i in 0..N {
                for p in 0..P {
                    let mut size = jac[i][2 * N + p].abs();
                    for j in 0..2 * N {
                        size += (jac[i][j] * s[j * P + p]).abs();
                    }
                    let (a, b) = (got[(N + i) * P + p], want[(N + i) * P + p]);
                    assert!(a.is_finite() && b.is_finite());
                    let rel = (a - b).abs() / size.max(f64::MIN_POSITIVE);
                    worst = worst.max(rel);
                    assert!(
                        rel <= 1e-12,
                        "state {k}, mass {mass:?}: Ṡ_ẇ[{i}][{p}] = {a:e} vs {b:e} (size {size:e})"
                    );
                }
            }
        }
    }
    eprintln!("largest difference: {worst:.2e} of the sum's magnitude");
}

/// The closed loop the directional pass returns (the model's input, Φᵀ, q̈ and desired
/// angles, which the Gauss–Newton cases step with instead of a second evaluation) is
/// `controller::closed_loop`'s, bit for bit, over 200 states and four controller variants
/// (printed law, mass factor, inertia factor, both).
#[test]
fn the_directional_pass_gives_the_closed_loop_bit_for_bit() {
    for (mass, inertia) in [
        (None, None),
        (Some(0.8), None),
        (None, Some([0.004, 0.005, 0.009])),
        (Some(0.5), Some([0.01, 0.01, 0.02])),
    ] {
        let gains = Gains {
            mass,
            inertia,
            ..Gains::default()
        };
        for k in 0..200 {
            let (theta, q, qd, exo, s) = sample(k);
            let want = closed_loop(&gains, &theta, &q, &qd, &exo);
            let mut ds = vec![0.0; DIM];
            let got = derivative_along(&gains, &theta, (&q, &qd), &exo, &s, &mut ds);
            let bits = |c: &ClosedLoop| {
                let mut v: Vec<u64> =
                    c.u.iter()
                        .chain(&c.phi.0)
                        .chain(&c.accel)
                        .map(|x| x.to_bits())
                        .collect();
                for j in &c.desired {
                    v.extend([j.v, j.d1, j.d2].map(f64::to_bits));
                }
                v
            };
            assert_eq!(
                bits(&got),
                bits(&want),
                "state {k}, mass {mass:?}, inertia {inertia:?}"
            );
        }
    }
}
