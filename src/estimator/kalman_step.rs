//! The steps of the augmented-state extended Kalman filter of [`super::kalman`]: the RK4
//! propagation of the mean with the exact transition F = ∂x_{k+1}/∂x_k (its motion rows S,
//! the variational equation integrated by the same RK4 stages), the prediction F P Fᵀ + Q_d,
//! the scalar measurement updates, the process noise. x = [q (6), q̇ (6), Θ (9)] (21), or
//! with a disturbance [q, q̇, Θ, d_x, d_y] (23): the functions take the state's dimension X as
//! a parameter; P is X×X, column-major. They work in place on the estimator's storage (x and
//! P side by side, [`filter_step_in`]); no allocation.
//!
//! **F by directions.** S's slopes (∂q̈/∂[q, q̇])·S + [0, ∂q̈/∂Θ] are one forward pass of
//! the closed loop with S's 21 columns as the directions ([`AccelModel::accel_along`],
//! [`crate::model::ad::closed_loop_tangents`]), instead of its 6×21 Jacobian times S.

use crate::model::ad::{Grad, closed_loop_in_grad, closed_loop_tangents, lagged_motors, seeded};
use crate::model::controller::{Exogenous, Gains};
use crate::model::integrator::{STAGE_OFFSET, STAGE_TIME};
use crate::model::quadcopter::{N, P, Theta};
use nalgebra::SMatrix;

/// Dimension of the filter state x = [q, q̇, Θ].
pub const NX: usize = 2 * N + P;
/// Dimension of the filter state with a constant horizontal disturbance, [q, q̇, Θ, d_x, d_y].
pub const NXD: usize = NX + 2;
/// Dimension of the motion part [q, q̇].
pub const NM: usize = 2 * N;
/// Covariance of the filter state.
pub type Cov = SMatrix<f64, NX, NX>;
/// Dimension of the dynamic part with the motors' lag, [q, q̇, ū].
pub const NML: usize = NM + 4;
/// Dimensions of the filter state with the motors' lag, [q, q̇, ū, Θ, τ], and with the
/// disturbance as well, [q, q̇, ū, Θ, d_x, d_y, τ].
pub const NXL: usize = NML + P + 1;
/// See [`NXL`].
pub const NXDL: usize = NXL + 2;
/// Sensitivity of the dynamic part ([q, q̇], or [q, q̇, ū]: M components) at a step's end to x
/// at its start (rows 0…M − 1 of the RK4 map's Jacobian; the rows of the constants Θ, d, τ are
/// [0 I]), for a state of dimension X.
pub type Sens<const X: usize = NX, const M: usize = NM> = SMatrix<f64, M, X>;

/// A model with constant parameters for a filter state of dimension X whose first M components
/// are its dynamic part — [q, q̇] (M = 12), a second-order model q̈ = a(stage, x), or [q, q̇, ū]
/// with the first-order ū̇ of the motors' lag (M = 16) — and the rest constants, at RK4 stage
/// `stage` of the current step. The drone's closed loop is one; a linear model is another (for
/// the tests against a hand-written Kalman filter).
pub trait AccelModel<const X: usize = NX, const M: usize = NM> {
    /// q̈ and ∂q̈/∂x at stage `stage` and filter state `x`.
    fn accel(&self, stage: usize, x: &[f64; X]) -> ([f64; N], [[f64; X]; N]);

    /// q̈ and the slopes of the q̇ rows of S = ∂(dynamic part)/∂x(t) (`s`, M rows), at stage
    /// `stage` and filter state `x`: J_dyn·S + [0, J_c] with J = ∂q̈/∂x; the derivatives of
    /// the components beyond [q, q̇] and their rows of Ṡ into `extra` (rows 12…M − 1; none for
    /// M = 12). By default the Jacobian of [`AccelModel::accel`] times S.
    fn accel_along(
        &self,
        stage: usize,
        x: &[f64; X],
        s: &[[f64; X]; M],
        _extra: &mut ([f64; M], [[f64; X]; M]),
    ) -> ([f64; N], [[f64; X]; N]) {
        let (a, jac) = self.accel(stage, x);
        let rows = core::array::from_fn(|i| {
            let mut row = [0.0; X];
            row[M..].copy_from_slice(&jac[i][M..]);
            for (jl, sl) in jac[i][..M].iter().zip(s) {
                for (v, sv) in row.iter_mut().zip(sl) {
                    *v += jl * sv;
                }
            }
            row
        });
        (a, rows)
    }
}

/// The constant seeds of a state of dimension X with a dynamic part of M components.
struct Seeds<const X: usize, const M: usize>;

impl<const X: usize, const M: usize> Seeds<X, M> {
    /// S at a step's start: [I 0].
    const S0: [[f64; X]; M] = {
        let mut m = [[0.0; X]; M];
        let mut i = 0;
        while i < M {
            m[i][i] = 1.0;
            i += 1;
        }
        m
    };
    /// The tangents of Θ in x: row k is e_{M+k}.
    const THETA: [[f64; X]; P] = {
        let mut m = [[0.0; X]; P];
        let mut k = 0;
        while k < P {
            m[k][M + k] = 1.0;
            k += 1;
        }
        m
    };
}

/// One RK4 step of the mean and of the transition's motion rows: returns x(t + h) and
/// S = ∂[q, q̇](t + h)/∂x(t), the exact Jacobian of the RK4 map (the Jacobian of the model
/// at each of the four stage states). Freezing it at the step's start instead (one Jacobian
/// per step) was measured to change entries of the roll and pitch rate rows of F by up to
/// 20 % at the state of the transition test (tests/kalman.rs): the attitude loop is too fast
/// for that at dt = 1 ms.
pub fn propagate<const X: usize, const M: usize>(
    x: &[f64; X],
    h: f64,
    model: &impl AccelModel<X, M>,
) -> ([f64; X], Sens<X, M>) {
    // S as rows (row-major arrays), from S0 = [I 0].
    let s0 = &Seeds::<X, M>::S0;
    let mut xs = *x;
    let mut ss = *s0;
    let mut acc_x = [0.0; M];
    let mut acc_s = [[0.0; X]; M];
    let mut extra = ([0.0; M], [[0.0; X]; M]);
    const WEIGHT: [f64; 4] = [1.0, 2.0, 2.0, 1.0];
    for stage in 0..4 {
        let (a, rows) = model.accel_along(stage, &xs, &ss, &mut extra);
        // Slopes: d[q, q̇] = [q̇, a]; dS = A_top · [S; 0 I] (rows of q: S's rows of q̇; rows
        // of q̇: J_dyn·S + [0, J_c] = `rows`; the rest of the dynamic part `extra`),
        // accumulated with the RK4 weights.
        let w = WEIGHT[stage];
        for i in 0..N {
            acc_x[i] += w * xs[N + i];
            acc_x[N + i] += w * a[i];
            axpy(&mut acc_s[i], w, &ss[N + i]);
            axpy(&mut acc_s[N + i], w, &rows[i]);
        }
        for i in NM..M {
            acc_x[i] += w * extra.0[i];
            axpy(&mut acc_s[i], w, &extra.1[i]);
        }
        if stage < 3 {
            // The next stage's state x + c·k: the q rows read the q̇ rows' slopes (the
            // current stage's q̇) before those are overwritten.
            let c = STAGE_OFFSET[stage + 1] * h;
            for i in 0..N {
                xs[i] = x[i] + c * xs[N + i];
                xs[N + i] = x[N + i] + c * a[i];
            }
            for i in NM..M {
                xs[i] = x[i] + c * extra.0[i];
            }
            let (sq, sqd) = ss.split_at_mut(N);
            for i in 0..N {
                shifted(&mut sq[i], &s0[i], c, &sqd[i]);
                shifted(&mut sqd[i], &s0[N + i], c, &rows[i]);
            }
            for i in NM..M {
                shifted(&mut ss[i], &s0[i], c, &extra.1[i]);
            }
        }
    }
    let mut next = *x;
    let mut sens = Sens::<X, M>::zeros();
    let sens_cols = sens.as_mut_slice();
    for i in 0..M {
        next[i] = x[i] + h / 6.0 * acc_x[i];
        for j in 0..X {
            sens_cols[i + j * M] = s0[i][j] + h / 6.0 * acc_s[i][j];
        }
    }
    (next, sens)
}

/// acc ← acc + w·k, entry by entry.
#[inline(always)]
fn axpy<const X: usize>(acc: &mut [f64; X], w: f64, k: &[f64; X]) {
    for (a, k) in acc.iter_mut().zip(k) {
        *a += w * k;
    }
}

/// v ← s + c·k, entry by entry.
#[inline(always)]
fn shifted<const X: usize>(v: &mut [f64; X], s: &[f64; X], c: f64, k: &[f64; X]) {
    for ((v, s), k) in v.iter_mut().zip(s).zip(k) {
        *v = s + c * k;
    }
}

/// P⁻ = F P Fᵀ + Q_d with F = [S; 0 I], in place on `p` (column-major, X² long), using
/// the structure (the rows of the constants are [0 I]): T = S P; P⁻ = [[T Sᵀ, T_c],
/// [T_cᵀ, P_cc]] + Q_d, the motion block symmetrized. Reads only the **upper triangle** of `p`
/// (what the measurement updates keep current) and writes all of it, so P⁻ is exactly
/// symmetric. Each entry of T and of T Sᵀ is its sum over the inner index taken in order, the
/// first product first.
pub fn predict_covariance_in<const X: usize, const M: usize>(
    p: &mut [f64],
    s: &Sens<X, M>,
    qd: &SMatrix<f64, X, X>,
) {
    const {
        assert!(
            M.is_multiple_of(2),
            "the dynamic part has an even dimension"
        )
    };
    assert_eq!(p.len(), X * X, "P is X × X");
    let s_cols: &[[f64; M]; X] = s.as_slice().as_chunks::<M>().0.try_into().unwrap();
    let q = qd.as_slice();
    // T's columns: T e_j = Σ_k S e_k P(k, j), two columns per pass over S; P's upper
    // triangle is mirrored first, so that P e_j is P's column j as stored.
    mirror_upper::<X>(p);
    let p_cols: &mut [[f64; X]] = p.as_chunks_mut::<X>().0;
    let mut t = [[0.0; M]; X];
    for j in (0..X - 1).step_by(2) {
        [t[j], t[j + 1]] = combination2(s_cols, [&p_cols[j], &p_cols[j + 1]]);
    }
    if X % 2 == 1 {
        t[X - 1] = combination2(s_cols, [&p_cols[X - 1]; 2])[0];
    }
    // (T Sᵀ) e_j = Σ_k T e_k S(j, k).
    let mut s_rows = [[0.0; X]; M];
    for (k, col) in s_cols.iter().enumerate() {
        for (row, v) in s_rows.iter_mut().zip(col) {
            row[k] = *v;
        }
    }
    let mut tl = [[0.0; M]; M];
    for j in (0..M).step_by(2) {
        [tl[j], tl[j + 1]] = combination2(&t, [&s_rows[j], &s_rows[j + 1]]);
    }
    for j in 0..M {
        for i in 0..M {
            p_cols[j][i] = 0.5 * (tl[j][i] + tl[i][j]) + q[i + j * X];
        }
    }
    for j in M..X {
        for i in 0..M {
            p_cols[j][i] = t[j][i] + q[i + j * X];
            p_cols[i][j] = t[j][i] + q[j + i * X];
        }
        for i in M..=j {
            let v = p_cols[j][i];
            p_cols[j][i] = v + q[i + j * X];
            p_cols[i][j] = v + q[j + i * X];
        }
    }
}

/// The two linear combinations Σ_k c_k v_k of the columns `v`, c = `c[0]` and `c[1]`, in
/// one pass over `v`; each entry summed in order of k, the first product first.
#[inline(always)]
fn combination2<const X: usize, const M: usize>(
    v: &[[f64; M]; X],
    c: [&[f64; X]; 2],
) -> [[f64; M]; 2] {
    let [mut acc0, mut acc1] = c.map(|c| v[0].map(|x| x * c[0]));
    for k in 1..X {
        let (c0, c1) = (c[0][k], c[1][k]);
        for ((a0, a1), x) in acc0.iter_mut().zip(acc1.iter_mut()).zip(&v[k]) {
            *a0 += x * c0;
            *a1 += x * c1;
        }
    }
    [acc0, acc1]
}

/// [`predict_covariance_in`] on a copy of `p`.
pub fn predict_covariance<const X: usize, const M: usize>(
    p: &SMatrix<f64, X, X>,
    s: &Sens<X, M>,
    qd: &SMatrix<f64, X, X>,
) -> SMatrix<f64, X, X> {
    let mut out = *p;
    predict_covariance_in(out.as_mut_slice(), s, qd);
    out
}

/// Measurement update with the scalar observation z = x_i + v, v ~ N(0, r), the standard
/// form: K = P e_i / s with s = P_ii + r, x ← x + K (z − x_i), P ← P − K pᵀ (p = P e_i),
/// one product and one subtraction per entry. (The Joseph form written out as a sum,
/// P − K pᵀ − p Kᵀ + s K Kᵀ, is the same update in floating point: with K = p/s its last two
/// terms cancel to rounding, at 3.5 × the operations. Only its product form keeps P positive
/// semi-definite by construction.) The filter's consistency tests (NEES) and its divergence
/// check (a non-positive diagonal of P stops the case) are what guard P.
/// Reads the **upper triangle** of `p` (entries (a, b), a ≤ b) and updates it; the columns
/// are updated four at a time (K_a read once for the four) down to the last one's diagonal,
/// so a few entries just below the diagonal are written too. The lower triangle is never
/// read: [`predict_covariance_in`] reads the upper one only and writes both (or call
/// [`mirror_upper`]). O(n²/2). Returns the normalized innovation squared (z − x_i)²/s.
/// `p` is P column-major (X² long).
pub fn update_scalar_upper<const X: usize>(
    x: &mut [f64; X],
    ps: &mut [f64],
    i: usize,
    z: f64,
    r: f64,
) -> f64 {
    assert_eq!(ps.len(), X * X, "P is X × X");
    // p = P e_i from the upper triangle: column i down to the diagonal, then row i.
    let mut col = [0.0; X];
    col[..=i].copy_from_slice(&ps[i * X..=i * X + i]);
    for (a, c) in col.iter_mut().enumerate().skip(i + 1) {
        *c = ps[i + a * X];
    }
    let s = col[i] + r;
    let k: [f64; X] = col.map(|v| v / s);
    let nu = z - x[i];
    for (xa, ka) in x.iter_mut().zip(&k) {
        *xa += ka * nu;
    }
    // Columns b … b + 3 (b a multiple of 4) in one pass over K, all down to row b + 3; the
    // last column alone.
    let cols = ps.as_chunks_mut::<X>().0;
    let whole = (X - 1) / 4 * 4;
    for b in (0..whole).step_by(4) {
        update_columns::<4, X>(cols, b, b + 4, (&k, &col));
    }
    for b in whole..X {
        update_columns::<1, X>(cols, b, b + 1, (&k, &col));
    }
    nu * nu / s
}

/// The scalar update of columns b … b + G − 1 of P (`cols`), rows 0 … `len` − 1: entry (a, c)
/// becomes P_ac − K_a p_c, the columns side by side so that K_a is read once for the G of
/// them.
#[inline(always)]
fn update_columns<const G: usize, const X: usize>(
    cols: &mut [[f64; X]],
    b: usize,
    len: usize,
    (k, p): (&[f64; X], &[f64; X]),
) {
    let mut vs: [&mut [f64; X]; G] = cols
        .get_disjoint_mut(core::array::from_fn(|g| b + g))
        .expect("columns of P");
    let pc: [f64; G] = core::array::from_fn(|g| p[b + g]);
    // Two rows per vector operation, then the odd row left over.
    let len = len.min(X);
    let (kp, kr) = k[..len].as_chunks::<2>();
    for (a, ka) in kp.iter().enumerate() {
        for (v, &c) in vs.iter_mut().zip(&pc) {
            let v = &mut v[2 * a..2 * a + 2];
            v[0] -= ka[0] * c;
            v[1] -= ka[1] * c;
        }
    }
    for ka in kr {
        for (v, &c) in vs.iter_mut().zip(&pc) {
            v[len - 1] -= ka * c;
        }
    }
}

/// Copies the upper triangle of `p` (column-major, X² long) onto its lower one (P exactly
/// symmetric).
pub fn mirror_upper<const X: usize>(p: &mut [f64]) {
    for b in 0..X {
        for a in 0..b {
            p[b + a * X] = p[a + b * X];
        }
    }
}

/// Discretized process noise of one step of size `h`: white q̈ noise of spectral density
/// `accel_sd²` per coordinate ([[h³/3, h²/2], [h²/2, h]]·σ_a²) and a random walk of
/// intensity `walk_sd²` on each θ_k (h·σ_θ²); the constants beyond Θ (the disturbance) none.
/// Θ starts at component M of x (after the dynamic part); the motors' ū (M = 16) have none.
pub fn process_noise<const X: usize, const M: usize>(
    h: f64,
    accel_sd: &[f64; N],
    walk_sd: &Theta,
) -> SMatrix<f64, X, X> {
    let mut q = SMatrix::<f64, X, X>::zeros();
    for i in 0..N {
        let s2 = accel_sd[i] * accel_sd[i];
        q[(i, i)] = s2 * h * h * h / 3.0;
        q[(i, N + i)] = s2 * h * h / 2.0;
        q[(N + i, i)] = s2 * h * h / 2.0;
        q[(N + i, N + i)] = s2 * h;
    }
    for k in 0..P {
        q[(M + k, M + k)] = walk_sd[k] * walk_sd[k] * h;
    }
    q
}

/// One filter step: the measurement update with `z` (channel i of `z` observes x_i, with
/// variance `r[i]`; `None`: no measurement this step), then the prediction over `h` with
/// `model` and the process noise `qd`. Returns the summed normalized innovations squared
/// of the update (0 without one). [`filter_step_in`] on separate x and P, exposed so that
/// the tests can run it on a linear model against a hand-written Kalman filter.
pub fn filter_step<const X: usize, const M: usize>(
    x: &mut [f64; X],
    p: &mut SMatrix<f64, X, X>,
    z: Option<&[f64]>,
    r: &[f64],
    h: f64,
    model: &impl AccelModel<X, M>,
    qd: &SMatrix<f64, X, X>,
) -> f64 {
    filter_step_in(x, p.as_mut_slice(), z, r, h, model, qd)
}

/// The whole step of [`super::kalman::KalmanEstimator`] (see [`filter_step`]) in place on x
/// and on P column-major (`p`, X² long): the estimator's storage, x and P side by side. The
/// updates keep P's upper triangle current; the prediction reads it and writes P whole.
pub fn filter_step_in<const X: usize, const M: usize>(
    x: &mut [f64; X],
    p: &mut [f64],
    z: Option<&[f64]>,
    r: &[f64],
    h: f64,
    model: &impl AccelModel<X, M>,
    qd: &SMatrix<f64, X, X>,
) -> f64 {
    let mut nis = 0.0;
    if let Some(z) = z {
        for (i, (&zi, &ri)) in z.iter().zip(r).enumerate() {
            nis += update_scalar_upper(x, p, i, zi, ri);
        }
    }
    let (next, sens) = propagate(x, h, model);
    *x = next;
    predict_covariance_in(p, &sens, qd);
    nis
}

/// The drone's closed loop (the controller structure evaluated on the filter's estimate,
/// the known reference and η) as an [`AccelModel`] over one step: `exo` holds the
/// exogenous inputs at t, t + h/2, t + h. The filter state's layout follows from its
/// dimensions: [q, q̇, Θ] ([`NX`]), with [d_x, d_y] after Θ ([`NXD`]), with the motors'
/// lag [q, q̇, ū, Θ, τ] ([`NXL`]) and both ([`NXDL`]).
#[derive(Clone, Copy, Debug)]
pub struct ClosedLoopModel<'a> {
    /// The controller's gains.
    pub gains: &'a Gains,
    /// Reference and η at the step's three distinct stage times.
    pub exo: &'a [Exogenous; 3],
    /// With the motors' lag: the smallest time constant τ_f (s) of ū's own state, one step
    /// (below it the motors deliver the blend v − (τ̂/τ_f)(v − ū), as the Gauss–Newton
    /// law's lag, [`super::nuisance_model`]).
    pub lag_floor: f64,
}

impl ClosedLoopModel<'_> {
    /// The closed loop along S's rows `s` at stage `stage`, in X-lane dual numbers. With a
    /// disturbance q̈_x, q̈_y gain d_x, d_y (outside the controller, as a wind's drag acts on
    /// the drone), their tangents the unit vectors of d. With the lag (M = [`NML`]) the motors
    /// deliver ū (x's components 12…15) with τ̂ ū̇ = v − ū, v the controller's command, Φ is
    /// formed of what they deliver, and ū̇ with its tangents goes to `extra`; τ̂'s tangent is
    /// the last unit vector.
    fn along<const X: usize, const M: usize>(
        &self,
        stage: usize,
        x: &[f64; X],
        s: &[[f64; X]; M],
        extra: &mut ([f64; M], [[f64; X]; M]),
    ) -> ([f64; N], [[f64; X]; N]) {
        let lag = M == NML;
        let q: &[f64; N] = x[..N].try_into().unwrap();
        let qd: &[f64; N] = x[N..NM].try_into().unwrap();
        let th: &Theta = x[M..M + P].try_into().unwrap();
        let d = M + P..X - usize::from(lag);
        let dq: &[[f64; X]; N] = s[..N].try_into().unwrap();
        let dqd: &[[f64; X]; N] = s[N..NM].try_into().unwrap();
        let exo = &self.exo[STAGE_TIME[stage]];
        let seeds = &Seeds::<X, M>::THETA;
        let (mut a, mut rows) = if lag {
            let out = closed_loop_in_grad(self.gains, (th, seeds), (q, dq), (qd, dqd), exo);
            let ubar: [Grad<X>; 4] = seeded(
                x[NM..NML].try_into().unwrap(),
                s[NM..NML].try_into().unwrap(),
            );
            let (rates, delivered) = lagged_motors(&out.u, ubar, (x[X - 1], self.lag_floor), X - 1);
            for (j, rate) in rates.iter().enumerate() {
                (extra.0[NM + j], extra.1[NM + j]) = (rate.v, rate.g);
            }
            let (thg, qdg) = (seeded(th, seeds), seeded(qd, dqd));
            let acc = crate::model::ad::regressor_accel(&thg, &out.b, &qdg, &delivered);
            (acc.map(|v| v.v), acc.map(|v| v.g))
        } else {
            closed_loop_tangents(self.gains, (th, seeds), (q, dq), (qd, dqd), exo)
        };
        for (i, k) in d.enumerate() {
            a[i] += x[k];
            rows[i][k] += 1.0;
        }
        (a, rows)
    }
}

/// The [`AccelModel`] of each layout: the pass along S's rows ([`ClosedLoopModel::along`]);
/// the Jacobian, which only the tests ask for, as the pass along [I 0].
macro_rules! closed_loop_model {
    ($x:expr, $m:expr) => {
        impl AccelModel<{ $x }, { $m }> for ClosedLoopModel<'_> {
            fn accel(&self, stage: usize, x: &[f64; $x]) -> ([f64; N], [[f64; $x]; N]) {
                let mut extra = ([0.0; $m], [[0.0; $x]; $m]);
                self.along(stage, x, &Seeds::<{ $x }, { $m }>::S0, &mut extra)
            }

            fn accel_along(
                &self,
                stage: usize,
                x: &[f64; $x],
                s: &[[f64; $x]; $m],
                extra: &mut ([f64; $m], [[f64; $x]; $m]),
            ) -> ([f64; N], [[f64; $x]; N]) {
                self.along(stage, x, s, extra)
            }
        }
    };
}
closed_loop_model!(NX, NM);
closed_loop_model!(NXD, NM);
closed_loop_model!(NXL, NML);
closed_loop_model!(NXDL, NML);
