//! A CLOE case's model extended by its dynamic nuisance parameters [d_x, d_y, τ] of n
//! ([`super::nuisance`]) — Case 1's ODE, and the closed loop whose solution Cases 2/3's filters
//! form ([`super::filter`]):
//!
//! - a constant horizontal disturbance: ẅ = Φ(w, ẇ, ū)ᵀ Θ̂ + [d̂_x, d̂_y, 0, 0, 0, 0]; the
//!   model's controller does not see d̂, as the drone's does not see the wind;
//! - a first-order motor lag: the model's motors deliver ū, τ̂ ū̇ = v − ū, with v = [F, τφ, τθ,
//!   τψ] its controller's command (eq. 2's v), and Φ is formed of ū instead of v — what
//!   `plant.motor_lag` does to the drone. The model starts with ū = v (a drone already
//!   flying). τ̂ ≥ 0. **Choice: a lag shorter than the step.** RK4 on ū is accurate for
//!   h/τ ≲ 1 and unstable beyond 2.78, so ū's own time constant is max(τ̂, τ_f) with τ_f
//!   one step, and below τ_f the motors deliver the blend ū_eff = v − (τ̂/τ_f)(v − ū): to
//!   first order in τ̂ the lag's v − τ̂ v̇ (ū ≈ v − τ_f v̇), continuous in τ̂, and at τ̂ = 0
//!   exactly the model without a lag — so a drone without one costs nothing. (A floor
//!   τ̂ ≥ h/2 would bias a drone without a lag: θ3…θ5 ≈ 0.9 % off on the `robust` flight,
//!   about 30 times their bound.)
//!
//! Its sensitivity, over the extended state [w, ẇ, ū], is S = ∂[w, ẇ]/∂Θ̂ as without the
//! extension ([`super::sensitivity`]) plus S_ū,Θ = ∂ū/∂Θ̂ (4×9) and S_n = ∂[w, ẇ, ū]/∂n
//! (16×3), all from one dual-number pass whose directions are S's nine columns and S_n's three
//! (12 lanes, whole f64x2 pairs in WebAssembly). Their variational equations come from the
//! pass itself: ∂ẅ/∂d̂ = [I₂; 0] is added to S_n's ẇ rows, and ū̇ = (v − ū)/τ̂ evaluated in
//! dual numbers with τ̂'s own direction gives S_ū's and S_n's ū rows, −(v − ū)/τ̂² on τ
//! included. Without a lag ū is not a state (its rows stay 0) and Φ is formed of v, so S's
//! lanes are the sensitivity's bit for bit.
//!
//! State layout (after the case's own states): `[n̂ (4: d_x, d_y, τ, δ), S_n (16×3), ū (4), S_ū,Θ (4×9)]`,
//! row-major, S_n's rows w, ẇ, then ū.

use super::nuisance::{DIST, DYN, Q, TAU};
use crate::model::ad::{Grad, closed_loop_in_grad, lagged_motors, regressor_accel as accel};
use crate::model::controller::{ClosedLoop, Exogenous, Gains};
use crate::model::quadcopter::{N, P, Regressor, Theta};

/// The model's inputs [F, τφ, τθ, τψ].
const U: usize = 4;
/// Rows of S_n: w, ẇ, ū.
const ROWS: usize = 2 * N + U;
/// Offset of n̂ in the extension's states.
pub const VALUES: usize = 0;
/// Offset of S_n.
pub const S_N: usize = VALUES + Q;
/// Offset of ū.
const UBAR: usize = S_N + ROWS * DYN;
/// Offset of S_ū,Θ.
const S_UBAR: usize = UBAR + U;
/// States the extension adds to a case's.
pub const STATE_DIM: usize = S_UBAR + U * P;

/// The dual numbers' directions: S's nine columns, then S_n's three.
const LANES: usize = P + DYN;

/// The tangents of Θ̂ with respect to itself along the [`LANES`] directions.
const THETA_TANGENTS: [[f64; LANES]; P] = super::sensitivity::theta_tangents();

/// What the model is extended by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extension {
    /// ẍ, ÿ gain d̂.
    pub disturbance: bool,
    /// The motors lag by τ̂, if the model has the lag: the smallest time constant τ_f (s)
    /// of ū's own state (below it, the blend of the module's documentation).
    pub lag_floor: Option<f64>,
}

/// The extension's rows `i` of S (9 wide) and S_n (3 wide) as one tangent.
#[inline(always)]
fn lanes(s: &[f64], sn: &[f64], i: usize) -> [f64; LANES] {
    let mut r = [0.0; LANES];
    r[..P].copy_from_slice(&s[i * P..(i + 1) * P]);
    r[P..].copy_from_slice(&sn[i * DYN..(i + 1) * DYN]);
    r
}

/// One dual-number pass at the model's (w, ẇ, Θ̂) and the extension's states `tail`: Ṡ into
/// `ds` (12×9, `s` the current S) and the derivatives of S_n, ū and S_ū,Θ into `dtail` (n̂'s
/// own are the caller's). Returns the closed loop: u the command v, Φ formed of what the
/// motors deliver (ū with a lag, v without) and q̈ = Φᵀ Θ̂ without d̂, which the caller adds.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn derivative_along(
    gains: &Gains,
    theta: &Theta,
    (w, wd): (&[f64; N], &[f64; N]),
    exo: &Exogenous,
    ext: &Extension,
    (s, tail): (&[f64], &[f64]),
    (ds, dtail): (&mut [f64], &mut [f64]),
) -> ClosedLoop {
    let sn = &tail[S_N..S_N + ROWS * DYN];
    let out = closed_loop_along(gains, theta, (w, wd), exo, (s, tail));
    let u = out.u.map(|a| a.v);
    let b = out.b.map(|a| a.v);
    let (acc, delivered) = match ext.lag_floor {
        None => {
            dtail[S_N + 2 * N * DYN..].fill(0.0);
            (out.accel, u)
        }
        Some(floor) => {
            let ubar: [Grad<LANES>; U] = core::array::from_fn(|j| Grad {
                v: tail[UBAR + j],
                g: ubar_lanes(tail, j),
            });
            let th: [Grad<LANES>; P] = core::array::from_fn(|k| Grad {
                v: theta[k],
                g: THETA_TANGENTS[k],
            });
            let qd: [Grad<LANES>; N] = core::array::from_fn(|i| Grad {
                v: wd[i],
                g: lanes(s, sn, N + i),
            });
            let tau_hat = tail[VALUES + TAU];
            let (rates, delivered) = lagged_motors(&out.u, ubar, (tau_hat, floor), P + TAU);
            for (j, rate) in rates.iter().enumerate() {
                put_ubar(dtail, j, rate);
            }
            (accel(&th, &out.b, &qd, &delivered), delivered.map(|a| a.v))
        }
    };
    ds[..N * P].copy_from_slice(&s[N * P..2 * N * P]);
    dtail[S_N..S_N + N * DYN].copy_from_slice(&sn[N * DYN..2 * N * DYN]);
    for i in 0..N {
        ds[(N + i) * P..(N + i + 1) * P].copy_from_slice(&acc[i].g[..P]);
        for k in 0..DYN {
            let direct = if ext.disturbance && i == k && k < DIST {
                1.0
            } else {
                0.0
            };
            dtail[S_N + (N + i) * DYN + k] = acc[i].g[P + k] + direct;
        }
    }
    ClosedLoop {
        u,
        phi: Regressor::from_parts(&b, wd, &delivered),
        accel: acc.map(|a| a.v),
        desired: out.desired,
    }
}

/// The closed loop in dual numbers at the model's (w, ẇ, Θ̂), its directions S's columns (`s`)
/// and S_n's (in `tail`).
#[inline(always)]
fn closed_loop_along(
    gains: &Gains,
    theta: &Theta,
    (w, wd): (&[f64; N], &[f64; N]),
    exo: &Exogenous,
    (s, tail): (&[f64], &[f64]),
) -> crate::model::controller::ClosedLoopIn<Grad<LANES>> {
    let sn = &tail[S_N..S_N + ROWS * DYN];
    let dq: [[f64; LANES]; N] = core::array::from_fn(|i| lanes(s, sn, i));
    let dqd: [[f64; LANES]; N] = core::array::from_fn(|i| lanes(s, sn, N + i));
    closed_loop_in_grad(gains, (theta, &THETA_TANGENTS), (w, &dq), (wd, &dqd), exo)
}

/// `x` into ū's component `j` of the extension's states (or their derivatives) `dst`: its
/// value, its Θ̂ directions into S_ū,Θ's row, its n directions into S_n's ū row.
#[inline(always)]
fn put_ubar(dst: &mut [f64], j: usize, x: &Grad<LANES>) {
    dst[UBAR + j] = x.v;
    dst[S_UBAR + j * P..S_UBAR + (j + 1) * P].copy_from_slice(&x.g[..P]);
    let row = S_N + (2 * N + j) * DYN;
    dst[row..row + DYN].copy_from_slice(&x.g[P..]);
}

/// ū's row `j` of the tangent: S_ū,Θ's row, then S_n's ū row.
#[inline(always)]
fn ubar_lanes(tail: &[f64], j: usize) -> [f64; LANES] {
    let mut r = [0.0; LANES];
    r[..P].copy_from_slice(&tail[S_UBAR + j * P..S_UBAR + (j + 1) * P]);
    let row = S_N + (2 * N + j) * DYN;
    r[P..].copy_from_slice(&tail[row..row + DYN]);
    r
}

/// The extension's start with a lag: the motors deliver the command at the model's start,
/// ū = v(w, ẇ, Θ̂), and S_ū,Θ = ∂v/∂Θ̂ there (with S and S_n as they are, 0 at a start).
pub fn prime(
    gains: &Gains,
    theta: &Theta,
    (w, wd): (&[f64; N], &[f64; N]),
    exo: &Exogenous,
    s: &[f64],
    tail: &mut [f64],
) {
    let out = closed_loop_along(gains, theta, (w, wd), exo, (s, tail));
    for j in 0..U {
        put_ubar(tail, j, &out.u[j]);
    }
}

/// S_n's rows of w and ẇ (12×3) in the extension's states `tail`.
pub fn output_sensitivity(tail: &[f64]) -> &[f64] {
    &tail[S_N..S_N + 2 * N * DYN]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::sensitivity;
    use crate::model::controller::closed_loop;
    use crate::scenario::Scenario;
    use crate::sim::drone::exogenous;

    /// A state, a command time and tangents to differentiate along.
    struct At {
        gains: Gains,
        theta: Theta,
        exo: Exogenous,
        w: [f64; N],
        wd: [f64; N],
        s: Vec<f64>,
        tail: Vec<f64>,
    }

    fn at() -> At {
        let sc = Scenario::paper();
        let mut tail: Vec<f64> = (0..STATE_DIM)
            .map(|j| 0.02 * ((j * 5 % 11) as f64 - 5.0))
            .collect();
        tail[VALUES + TAU] = 0.02;
        let theta = sc.theta_true();
        let exo = exogenous(&sc, 3.7);
        let (w, wd) = (
            [0.3, -0.2, 1.1, 0.05, -0.04, 0.2],
            [0.5, 0.1, -0.3, 0.02, 0.01, -0.05],
        );
        // ū near the command, as it is in flight.
        let u = closed_loop(&sc.controller, &theta, &w, &wd, &exo).u;
        for j in 0..U {
            tail[UBAR + j] = u[j] * (1.0 + 0.05 * (j as f64 - 1.5));
        }
        At {
            gains: sc.controller.clone(),
            theta,
            exo,
            w,
            wd,
            s: (0..sensitivity::DIM)
                .map(|j| 0.01 * ((j * 7 % 13) as f64 - 6.0))
                .collect(),
            tail,
        }
    }

    /// ū's smallest time constant in the tests.
    const FLOOR: f64 = 5e-4;

    /// The lagged model's right-hand side in `f64`, as the simulated drone's world forms it:
    /// q̈ = Φ(w, ẇ, ū_eff)ᵀΘ + d, ū̇ = (v − ū)/max(τ, τ_f), with ū_eff = ū at τ ≥ τ_f and
    /// the blend v − (τ/τ_f)(v − ū) below.
    fn lagged(a: &At, th: &Theta, z: &[f64], tau: f64, d: [f64; 2]) -> ([f64; N], [f64; U]) {
        let w: [f64; N] = z[..N].try_into().unwrap();
        let wd: [f64; N] = z[N..2 * N].try_into().unwrap();
        let ubar: [f64; U] = z[2 * N..].try_into().unwrap();
        let v = closed_loop(&a.gains, th, &w, &wd, &a.exo).u;
        let share = (tau / FLOOR).min(1.0);
        let eff: [f64; U] = core::array::from_fn(|j| v[j] - share * (v[j] - ubar[j]));
        let mut acc = Regressor::new(&w, &wd, &eff).apply(th);
        acc[0] += d[0];
        acc[1] += d[1];
        (
            acc,
            core::array::from_fn(|j| (v[j] - ubar[j]) / tau.max(FLOOR)),
        )
    }

    /// Without a lag and a disturbance the extension leaves S's derivative bit for bit as the
    /// sensitivity's, the closed loop as the `f64` one, and ū's rows at 0; with a disturbance
    /// S_n's ẇ rows gain [I₂; 0].
    #[test]
    fn without_a_lag_s_is_the_sensitivity_s() {
        let a = at();
        let mut ds0 = vec![0.0; sensitivity::DIM];
        let (w, wd) = (&a.w, &a.wd);
        let cl0 =
            sensitivity::derivative_along(&a.gains, &a.theta, (w, wd), &a.exo, &a.s, &mut ds0);
        for disturbance in [false, true] {
            let ext = Extension {
                disturbance,
                lag_floor: None,
            };
            let (mut ds, mut dtail) = (vec![0.0; sensitivity::DIM], vec![7.0; STATE_DIM]);
            let cl = derivative_along(
                &a.gains,
                &a.theta,
                (w, wd),
                &a.exo,
                &ext,
                (&a.s, &a.tail),
                (&mut ds, &mut dtail),
            );
            assert_eq!(ds, ds0);
            assert_eq!(cl.accel, cl0.accel);
            assert_eq!(
                cl.accel,
                closed_loop(&a.gains, &a.theta, w, wd, &a.exo).accel
            );
            assert!(dtail[S_N + 2 * N * DYN..].iter().all(|&x| x == 0.0));
            // S_n's ẇ rows: the closed loop's Jacobian times S_n, plus [I₂; 0] with d.
            let zero_sn: Vec<f64> = {
                let mut t = a.tail.clone();
                t[S_N..S_N + ROWS * DYN].fill(0.0);
                t
            };
            let mut dzero = vec![0.0; STATE_DIM];
            derivative_along(
                &a.gains,
                &a.theta,
                (w, wd),
                &a.exo,
                &ext,
                (&a.s, &zero_sn),
                (&mut ds, &mut dzero),
            );
            for i in 0..N {
                for k in 0..DYN {
                    let unit = disturbance && i == k && k < DIST;
                    assert_eq!(dzero[S_N + (N + i) * DYN + k], if unit { 1.0 } else { 0.0 });
                }
            }
        }
    }

    /// With a lag, every derivative the pass gives is the central difference of the lagged
    /// model's `f64` right-hand side along the tangent it carries: for Θ̂'s column p, the
    /// state moved along S's and S_ū,Θ's column p with θ_p; for n's column k, along S_n's
    /// column k with n_k (τ's −(v − ū)/τ² and d's unit force included) — with τ̂ above ū's
    /// smallest time constant and below it (the blend).
    #[test]
    fn with_a_lag_the_pass_is_the_lagged_model_s_derivative() {
        for tau in [0.02, 0.3 * FLOOR] {
            let mut a = at();
            a.tail[VALUES + TAU] = tau;
            lagged_pass_against_central_differences(&a);
        }
    }

    fn lagged_pass_against_central_differences(a: &At) {
        let ext = Extension {
            disturbance: true,
            lag_floor: Some(FLOOR),
        };
        let (mut ds, mut dtail) = (vec![0.0; sensitivity::DIM], vec![0.0; STATE_DIM]);
        let cl = derivative_along(
            &a.gains,
            &a.theta,
            (&a.w, &a.wd),
            &a.exo,
            &ext,
            (&a.s, &a.tail),
            (&mut ds, &mut dtail),
        );
        let z0: Vec<f64> = [&a.w[..], &a.wd[..], &a.tail[UBAR..UBAR + U]].concat();
        let tau = a.tail[VALUES + TAU];
        let (acc0, rate0) = lagged(a, &a.theta, &z0, tau, [0.0; 2]);
        for i in 0..N {
            assert!((cl.accel[i] - acc0[i]).abs() <= 1e-12 * acc0[i].abs().max(1.0));
        }
        // Grad divides by multiplying with the reciprocal: the same to an ulp or two.
        for j in 0..U {
            assert!((dtail[UBAR + j] - rate0[j]).abs() <= 1e-14 * rate0[j].abs());
        }
        // Steps far smaller than τ̂'s distance to τ_f: within the branch τ̂ is in.
        let eps = 1e-6;
        let check = |name: &str, got: f64, fd: f64| {
            assert!(
                (got - fd).abs() <= 2e-6 * fd.abs().max(1.0),
                "τ̂ {tau}, {name}: {got} vs {fd}"
            );
        };
        for p in 0..P + DYN {
            // The direction: the state's tangent column and the parameter's unit step.
            let dz: Vec<f64> = (0..ROWS)
                .map(|r| match (p < P, r < 2 * N) {
                    (true, true) => a.s[r * P + p],
                    (true, false) => a.tail[S_UBAR + (r - 2 * N) * P + p],
                    (false, _) => a.tail[S_N + r * DYN + (p - P)],
                })
                .collect();
            let eval = |sign: f64| {
                let z: Vec<f64> = (0..ROWS).map(|r| z0[r] + sign * eps * dz[r]).collect();
                let mut th = a.theta;
                let mut d = [0.0; 2];
                let mut t = tau;
                match p {
                    p if p < P => th[p] += sign * eps,
                    p if p - P < DIST => d[p - P] = sign * eps,
                    _ => t += sign * eps,
                }
                lagged(a, &th, &z, t, d)
            };
            let ((ap, rp), (am, rm)) = (eval(1.0), eval(-1.0));
            for i in 0..N {
                let fd = (ap[i] - am[i]) / (2.0 * eps);
                let got = match p < P {
                    true => ds[(N + i) * P + p],
                    false => dtail[S_N + (N + i) * DYN + (p - P)],
                };
                check(&format!("ẅ{i} along {p}"), got, fd);
            }
            for j in 0..U {
                let fd = (rp[j] - rm[j]) / (2.0 * eps);
                let got = match p < P {
                    true => dtail[S_UBAR + j * P + p],
                    false => dtail[S_N + (2 * N + j) * DYN + (p - P)],
                };
                check(&format!("ū̇{j} along {p}"), got, fd);
            }
        }
    }

    /// At τ̂ = 0 the lagged model is the model without a lag: the same q̈ and Ṡ, bit for bit.
    #[test]
    fn at_no_lag_the_lagged_model_is_the_model() {
        let mut a = at();
        a.tail[VALUES + TAU] = 0.0;
        let (mut ds0, mut dtail0) = (vec![0.0; sensitivity::DIM], vec![0.0; STATE_DIM]);
        let (mut ds, mut dtail) = (vec![0.0; sensitivity::DIM], vec![0.0; STATE_DIM]);
        let mut ext = Extension {
            disturbance: true,
            lag_floor: None,
        };
        let (w, wd) = (&a.w, &a.wd);
        let (s, tail) = (&a.s[..], &a.tail[..]);
        let cl0 = derivative_along(
            &a.gains,
            &a.theta,
            (w, wd),
            &a.exo,
            &ext,
            (s, tail),
            (&mut ds0, &mut dtail0),
        );
        ext.lag_floor = Some(FLOOR);
        let cl = derivative_along(
            &a.gains,
            &a.theta,
            (w, wd),
            &a.exo,
            &ext,
            (s, tail),
            (&mut ds, &mut dtail),
        );
        assert_eq!(cl.accel, cl0.accel);
        assert_eq!(ds, ds0);
    }

    /// The start: ū is the command and S_ū,Θ its derivative in Θ̂ (central differences).
    #[test]
    fn a_lagged_model_starts_with_the_command_delivered() {
        let a = at();
        let s0 = vec![0.0; sensitivity::DIM];
        let mut tail = vec![0.0; STATE_DIM];
        prime(&a.gains, &a.theta, (&a.w, &a.wd), &a.exo, &s0, &mut tail);
        let v = closed_loop(&a.gains, &a.theta, &a.w, &a.wd, &a.exo).u;
        assert_eq!(&tail[UBAR..UBAR + U], &v[..]);
        let eps = 1e-6;
        for p in 0..P {
            let at_p = |sign: f64| {
                let mut th = a.theta;
                th[p] += sign * eps;
                closed_loop(&a.gains, &th, &a.w, &a.wd, &a.exo).u
            };
            let (up, um) = (at_p(1.0), at_p(-1.0));
            for j in 0..U {
                let fd = (up[j] - um[j]) / (2.0 * eps);
                let got = tail[S_UBAR + j * P + p];
                assert!(
                    (got - fd).abs() <= 1e-6 * fd.abs().max(1.0),
                    "{j},{p}: {got} vs {fd}"
                );
            }
        }
        assert!(tail[S_N..UBAR].iter().all(|&x| x == 0.0));
    }
}
