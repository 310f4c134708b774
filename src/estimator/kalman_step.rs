//! The steps of the augmented-state extended Kalman filter of [`super::kalman`]: the RK4
//! propagation of the mean with the exact transition F = ∂x_{k+1}/∂x_k (its motion rows S,
//! the variational equation integrated by the same RK4 stages), the prediction F P Fᵀ + Q_d,
//! the scalar measurement updates, the process noise. x = [q (6), q̇ (6), Θ (9)] (21);
//! P is 21×21, column-major. The functions work in place on the estimator's storage (x and
//! P side by side, [`filter_step_in`]); no allocation.
//!
//! **F by directions.** S's slopes (∂q̈/∂[q, q̇])·S + [0, ∂q̈/∂Θ] are one forward pass of
//! the closed loop with S's 21 columns as the directions ([`AccelModel::accel_along`],
//! [`crate::model::ad::closed_loop_tangents`]), instead of its 6×21 Jacobian times S.

use crate::model::ad::closed_loop_tangents;
use crate::model::controller::{Exogenous, Gains};
use crate::model::integrator::{STAGE_OFFSET, STAGE_TIME};
use crate::model::quadcopter::{N, P, Theta};
use nalgebra::{SMatrix, SMatrixView};

/// Dimension of the filter state x = [q, q̇, Θ].
pub const NX: usize = 2 * N + P;
/// Dimension of the motion part [q, q̇].
pub const NM: usize = 2 * N;
/// Covariance of the filter state.
pub type Cov = SMatrix<f64, NX, NX>;
/// Sensitivity of [q, q̇] at a step's end to x at its start (rows 0…11 of the RK4 map's
/// Jacobian; the rows of Θ are [0 I]).
pub type Sens = SMatrix<f64, NM, NX>;

/// A second-order model with constant parameters: q̈ = a(stage, x) and its Jacobian
/// ∂q̈/∂x (6×21), at RK4 stage `stage` of the current step. The drone's closed loop is one;
/// a linear model is another (for the tests against a hand-written Kalman filter).
pub trait AccelModel {
    /// q̈ and ∂q̈/∂x at stage `stage` and filter state `x`.
    fn accel(&self, stage: usize, x: &[f64; NX]) -> ([f64; N], [[f64; NX]; N]);

    /// q̈ and the slopes of the q̇ rows of S = ∂[q, q̇]/∂x(t) (`s`: rows q then q̇), at stage
    /// `stage` and filter state `x`: J_[q,q̇]·S + [0, J_Θ] with J = ∂q̈/∂x. By default the
    /// Jacobian of [`AccelModel::accel`] times S.
    fn accel_along(
        &self,
        stage: usize,
        x: &[f64; NX],
        s: &[[f64; NX]; NM],
    ) -> ([f64; N], [[f64; NX]; N]) {
        let (a, jac) = self.accel(stage, x);
        let rows = core::array::from_fn(|i| {
            let mut row = [0.0; NX];
            row[NM..].copy_from_slice(&jac[i][NM..]);
            for (jl, sl) in jac[i][..NM].iter().zip(s) {
                for (v, sv) in row.iter_mut().zip(sl) {
                    *v += jl * sv;
                }
            }
            row
        });
        (a, rows)
    }
}

/// One RK4 step of the mean and of the transition's motion rows: returns x(t + h) and
/// S = ∂[q, q̇](t + h)/∂x(t), the exact Jacobian of the RK4 map (the Jacobian of the model
/// at each of the four stage states). Freezing it at the step's start instead (one Jacobian
/// per step) was measured to change entries of the roll and pitch rate rows of F by up to
/// 20 % at the state of the transition test (tests/kalman.rs): the attitude loop is too fast
/// for that at dt = 1 ms.
pub fn propagate(x: &[f64; NX], h: f64, model: &impl AccelModel) -> ([f64; NX], Sens) {
    // S as rows (row-major arrays): S0 = [I 0].
    let s0: [[f64; NX]; NM] =
        core::array::from_fn(|i| core::array::from_fn(|j| (i == j) as u8 as f64));
    let mut xs = *x;
    let mut ss = s0;
    let mut acc_x = [0.0; NM];
    let mut acc_s = [[0.0; NX]; NM];
    const WEIGHT: [f64; 4] = [1.0, 2.0, 2.0, 1.0];
    for stage in 0..4 {
        let (a, rows) = model.accel_along(stage, &xs, &ss);
        // Slopes: d[q, q̇] = [q̇, a]; dS = A_top · [S; 0 I] (rows of q: S's rows of q̇; rows
        // of q̇: J_[q,q̇]·S + [0, J_Θ]).
        let mut kx = [0.0; NM];
        let mut ks = [[0.0; NX]; NM];
        kx[..N].copy_from_slice(&xs[N..NM]);
        kx[N..].copy_from_slice(&a);
        ks[..N].copy_from_slice(&ss[N..]);
        ks[N..].copy_from_slice(&rows);
        let w = WEIGHT[stage];
        for i in 0..NM {
            acc_x[i] += w * kx[i];
            for (acc, k) in acc_s[i].iter_mut().zip(&ks[i]) {
                *acc += w * k;
            }
        }
        if stage < 3 {
            let c = STAGE_OFFSET[stage + 1] * h;
            for i in 0..NM {
                xs[i] = x[i] + c * kx[i];
                for ((v, s), k) in ss[i].iter_mut().zip(&s0[i]).zip(&ks[i]) {
                    *v = s + c * k;
                }
            }
        }
    }
    let mut next = *x;
    let mut sens = Sens::zeros();
    for i in 0..NM {
        next[i] = x[i] + h / 6.0 * acc_x[i];
        for j in 0..NX {
            sens[(i, j)] = s0[i][j] + h / 6.0 * acc_s[i][j];
        }
    }
    (next, sens)
}

/// P⁻ = F P Fᵀ + Q_d with F = [S; 0 I], in place on `p` (column-major, NX² long), using
/// the structure (Θ rows of F are [0 I]): T = S P; P⁻ = [[T Sᵀ, T_Θ], [T_Θᵀ, P_ΘΘ]] + Q_d,
/// the motion block symmetrized.
pub fn predict_covariance_in(p: &mut [f64], s: &Sens, qd: &Cov) {
    let t: SMatrix<f64, NM, NX> = s * SMatrixView::<f64, NX, NX>::from_slice(p);
    let tl: SMatrix<f64, NM, NM> = t * s.transpose();
    for j in 0..NM {
        for i in 0..NM {
            p[i + j * NX] = 0.5 * (tl[(i, j)] + tl[(j, i)]);
        }
    }
    for j in NM..NX {
        for i in 0..NM {
            p[i + j * NX] = t[(i, j)];
            p[j + i * NX] = t[(i, j)];
        }
    }
    for (v, q) in p.iter_mut().zip(qd.as_slice()) {
        *v += q;
    }
}

/// [`predict_covariance_in`] on a copy of `p`.
pub fn predict_covariance(p: &Cov, s: &Sens, qd: &Cov) -> Cov {
    let mut out = *p;
    predict_covariance_in(out.as_mut_slice(), s, qd);
    out
}

/// Measurement update with the scalar observation z = x_i + v, v ~ N(0, r), in Joseph form
/// written out: K = P e_i / s with s = P_ii + r, x ← x + K (z − x_i),
/// P ← (I − K e_iᵀ) P (I − K e_iᵀ)ᵀ + r K Kᵀ = P − K pᵀ − p Kᵀ + s K Kᵀ (p = P e_i). The
/// expansion equals the product for any K, so an error in K enters P only to second order;
/// but it is evaluated as a sum, where with K = p/s the last two terms cancel the second to
/// rounding, so in floating point it behaves as the standard update P − p pᵀ/s: it does not,
/// as the product form does, keep P positive semi-definite by construction. The filter's
/// consistency tests (NEES) and its divergence check (a non-positive diagonal of P stops
/// the case) are what guard it.
/// Reads and writes only the **upper triangle** of `p` (entries (a, b), a ≤ b; the lower one
/// is left stale): call [`mirror_upper`] after the last update. O(n²/2). Returns the
/// normalized innovation squared (z − x_i)²/s.
/// `p` is P column-major (NX² long).
pub fn update_scalar_upper(x: &mut [f64; NX], ps: &mut [f64], i: usize, z: f64, r: f64) -> f64 {
    // p = P e_i from the upper triangle: P(a, i) = P(min, max).
    let col: [f64; NX] = core::array::from_fn(|a| {
        let (lo, hi) = if a <= i { (a, i) } else { (i, a) };
        ps[lo + hi * NX]
    });
    let s = col[i] + r;
    let k: [f64; NX] = col.map(|v| v / s);
    let nu = z - x[i];
    for (xa, ka) in x.iter_mut().zip(&k) {
        *xa += ka * nu;
    }
    for (b, column) in ps.chunks_exact_mut(NX).enumerate() {
        let (pb, kb) = (col[b], k[b]);
        for ((v, ka), pa) in column[..=b].iter_mut().zip(&k).zip(&col) {
            *v = *v - (ka * pb + pa * kb) + s * (ka * kb);
        }
    }
    nu * nu / s
}

/// Copies the upper triangle of `p` (column-major, NX² long) onto its lower one (P exactly
/// symmetric).
pub fn mirror_upper(p: &mut [f64]) {
    for b in 0..NX {
        for a in 0..b {
            p[b + a * NX] = p[a + b * NX];
        }
    }
}

/// Discretized process noise of one step of size `h`: white q̈ noise of spectral density
/// `accel_sd²` per coordinate ([[h³/3, h²/2], [h²/2, h]]·σ_a²) and a random walk of
/// intensity `walk_sd²` on each θ_k (h·σ_θ²).
pub fn process_noise(h: f64, accel_sd: &[f64; N], walk_sd: &Theta) -> Cov {
    let mut q = Cov::zeros();
    for i in 0..N {
        let s2 = accel_sd[i] * accel_sd[i];
        q[(i, i)] = s2 * h * h * h / 3.0;
        q[(i, N + i)] = s2 * h * h / 2.0;
        q[(N + i, i)] = s2 * h * h / 2.0;
        q[(N + i, N + i)] = s2 * h;
    }
    for k in 0..P {
        q[(NM + k, NM + k)] = walk_sd[k] * walk_sd[k] * h;
    }
    q
}

/// One filter step: the measurement update with `z` (channel i of `z` observes x_i, with
/// variance `r[i]`; `None`: no measurement this step), then the prediction over `h` with
/// `model` and the process noise `qd`. Returns the summed normalized innovations squared
/// of the update (0 without one). [`filter_step_in`] on separate x and P, exposed so that
/// the tests can run it on a linear model against a hand-written Kalman filter.
pub fn filter_step(
    x: &mut [f64; NX],
    p: &mut Cov,
    z: Option<&[f64]>,
    r: &[f64],
    h: f64,
    model: &impl AccelModel,
    qd: &Cov,
) -> f64 {
    filter_step_in(x, p.as_mut_slice(), z, r, h, model, qd)
}

/// The whole step of [`super::kalman::KalmanEstimator`] (see [`filter_step`]) in place on x
/// and on P column-major (`p`, NX² long): the estimator's storage, x and P side by side.
pub fn filter_step_in(
    x: &mut [f64; NX],
    p: &mut [f64],
    z: Option<&[f64]>,
    r: &[f64],
    h: f64,
    model: &impl AccelModel,
    qd: &Cov,
) -> f64 {
    let mut nis = 0.0;
    if let Some(z) = z {
        for (i, (&zi, &ri)) in z.iter().zip(r).enumerate() {
            nis += update_scalar_upper(x, p, i, zi, ri);
        }
        mirror_upper(p);
    }
    let (next, sens) = propagate(x, h, model);
    *x = next;
    predict_covariance_in(p, &sens, qd);
    nis
}

/// The drone's closed loop (the controller structure evaluated on the filter's estimate,
/// the known reference and η) as an [`AccelModel`] over one step: `exo` holds the
/// exogenous inputs at t, t + h/2, t + h.
#[derive(Clone, Copy, Debug)]
pub struct ClosedLoopModel<'a> {
    /// The controller's gains.
    pub gains: &'a Gains,
    /// Reference and η at the step's three distinct stage times.
    pub exo: &'a [Exogenous; 3],
}

/// The filter state `x` as its parts q, q̇ and Θ.
fn parts(x: &[f64; NX]) -> (&[f64; N], &[f64; N], &Theta) {
    (
        x[..N].try_into().unwrap(),
        x[N..NM].try_into().unwrap(),
        x[NM..].try_into().unwrap(),
    )
}

impl AccelModel for ClosedLoopModel<'_> {
    fn accel(&self, stage: usize, x: &[f64; NX]) -> ([f64; N], [[f64; NX]; N]) {
        let (q, qd, th) = parts(x);
        crate::model::ad::closed_loop_jacobian(self.gains, th, q, qd, &self.exo[STAGE_TIME[stage]])
    }

    /// One forward pass with S's columns as the directions: the tangents of q and q̇ are S's
    /// rows, those of Θ the unit vectors e_{12+k} (Θ is constant over the step).
    fn accel_along(
        &self,
        stage: usize,
        x: &[f64; NX],
        s: &[[f64; NX]; NM],
    ) -> ([f64; N], [[f64; NX]; N]) {
        let (q, qd, th) = parts(x);
        let dq: &[[f64; NX]; N] = s[..N].try_into().unwrap();
        let dqd: &[[f64; NX]; N] = s[N..].try_into().unwrap();
        let exo = &self.exo[STAGE_TIME[stage]];
        closed_loop_tangents(self.gains, (th, &THETA_SEEDS), (q, dq), (qd, dqd), exo)
    }
}

/// The tangents of Θ in x: row k is e_{12+k}.
const THETA_SEEDS: [[f64; NX]; P] = {
    let mut m = [[0.0; NX]; P];
    let mut k = 0;
    while k < P {
        m[k][NM + k] = 1.0;
        k += 1;
    }
    m
};
