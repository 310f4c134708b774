//! Case 2: CLOE with the admittance parameterization (Section III).
//!
//! With K_a = Λ1Λ2, B_a = Λ1 + Λ2 (14) and A = (Λ2 − Λ1)⁻¹, Theorem 2 writes the solution of
//! (1) as (18):
//!
//! ```text
//! q(t) = A(e^{−Λ1τ} − e^{−Λ2τ}) q̇(t0) + A(Λ2 e^{−Λ1τ} − Λ1 e^{−Λ2τ}) q(t0) + A L + A H Θ,
//! l̇_i = −Λ_i l_i + B_a q̇ + K_a q,   ḣ_i = −Λ_i h_i + Φᵀ,   L = l1 − l2,  H = h1 − h2   (17)
//! ```
//!
//! with τ = t − t0. Λ1, Λ2 are diagonal (as in Table I), so every filter keeps the sparsity
//! pattern of Φᵀ and is stored by its 13 nonzeros.
//!
//! w is formed as described in [`super::filter`]; because the filter inputs cancel in
//! l̇1 − l̇2 and ḣ1 − ḣ2, ẇ = Ṫ + A(−Λ1 l1 + Λ2 l2) + A(−Λ1 h1 + Λ2 h2)Θ̂ + A H Θ̂̇.
//! Update law (22): Θ̂̇ = Γ Hᵀ A e with e = q − w (positions and angles only).
//! State layout: `[l1 (6), l2 (6), h1 (13), h2 (13), Θ̂ (9)]`.

use super::contract::{Build, CaseConfig, CaseInfo, Estimator, ModelStart, case_basics};
use super::filter::{FilterEstimator, FilterMath};
use super::law_validation::{LawTarget, validate_gamma};
use super::update_law::UpdateLaw;
use crate::error::{ConfigError, check_all};
use crate::model::quadcopter::UpdateRegressor;
use crate::model::quadcopter::{
    N, NNZ, ROW, Regressor, Theta, sparse_apply, sparse_apply_transpose,
};
use serde::{Deserialize, Serialize};

/// Case 2's description.
pub const INFO: CaseInfo = CaseInfo {
    number: 2,
    key: "admittance",
    name: "admittance",
    label: "C2",
    measures: "q",
    measures_velocity: false,
    summary: "w = right-hand side of (20) with filters Λ1, Λ2 (17), update Θ̂̇ = Γ Hᵀ A e (eq. 22)",
    paper: Some(crate::model::paper::CASE2),
    theory: &["lyapunov"],
    cost: 9100,
};

/// Case 2 settings (Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct AdmittanceCase {
    /// Run this case.
    pub enabled: bool,
    /// Diagonal of Γ in (22).
    #[cfg_attr(
        not(target_arch = "wasm32"),
        schemars(inner(range(min = 0.0, max = 1e7)))
    )]
    pub gamma: Theta,
    /// Modifications of the update law (default: none, the paper's law).
    pub law: UpdateLaw,
    /// Diagonal of Λ1 (1/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e4})))]
    pub lambda1: [f64; N],
    /// Diagonal of Λ2 (1/s), Λ1 ≠ Λ2 entrywise.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e4})))]
    pub lambda2: [f64; N],
}

impl Default for AdmittanceCase {
    fn default() -> Self {
        Self {
            enabled: true,
            gamma: [20.0, 20.0, 4000.0, 4000.0, 4000.0, 20.0, 20.0, 20.0, 2000.0],
            law: UpdateLaw::default(),
            lambda1: [20.0; N],
            lambda2: [2.0; N],
        }
    }
}

impl CaseConfig for AdmittanceCase {
    case_basics!(&INFO, held_by: law);
    fn validate(&self, path: &str, horizon: f64) -> Result<(), ConfigError> {
        validate_gamma(path, &self.gamma)?;
        check_all(&format!("{path}.lambda1"), &self.lambda1, 0.0, 1e4, true)?;
        check_all(&format!("{path}.lambda2"), &self.lambda2, 0.0, 1e4, true)?;
        for i in 0..N {
            let (a, b) = (self.lambda1[i], self.lambda2[i]);
            if (a - b).abs() < 1e-3 * a.max(b) {
                return Err(ConfigError::relation(
                    format!("{path}.lambda2[{i}]"),
                    format!(
                        "must differ from lambda1[{i}] = {a} by at least 0.1 % (Theorem 2 needs Λ1 ≠ Λ2), got {b}"
                    ),
                ));
            }
        }
        self.law
            .validate(&format!("{path}.law"), horizon, LawTarget::Filter)
    }
    fn stiffness(&self) -> f64 {
        self.lambda1
            .iter()
            .chain(&self.lambda2)
            .fold(0.0, |m, v| m.max(*v))
    }
    fn build(&self, b: &Build) -> Box<dyn Estimator> {
        super::filter::build(
            b,
            self.gamma,
            &self.law,
            AdmittanceFilter::new(self.lambda1, self.lambda2),
        )
    }
}

/// Case 2 estimator: the filter estimator over the admittance filters.
pub type Admittance = FilterEstimator<AdmittanceFilter, { 2 * N }>;

const L1: usize = 0;
const L2: usize = N;
const H1: usize = 2 * N;
const H2: usize = 2 * N + NNZ;
/// Dimension of the filter state [l1, l2, h1, h2].
pub const FILTER_DIM: usize = super::filter::FILTER_DIM;

/// The admittance filters of Theorem 2 for diagonal Λ1 ≠ Λ2.
#[derive(Clone, Debug, PartialEq)]
pub struct AdmittanceFilter {
    lam1: [f64; N],
    lam2: [f64; N],
    /// Diagonal of A = (Λ2 − Λ1)⁻¹.
    a: [f64; N],
    ka: [f64; N],
    ba: [f64; N],
}

impl AdmittanceFilter {
    /// Filters for the diagonals of Λ1 and Λ2 (positive, pairwise different; validated by the
    /// scenario).
    pub fn new(lam1: [f64; N], lam2: [f64; N]) -> Self {
        let mut a = [0.0; N];
        let mut ka = [0.0; N];
        let mut ba = [0.0; N];
        for i in 0..N {
            a[i] = 1.0 / (lam2[i] - lam1[i]);
            ka[i] = lam1[i] * lam2[i];
            ba[i] = lam1[i] + lam2[i];
        }
        Self {
            lam1,
            lam2,
            a,
            ka,
            ba,
        }
    }

    /// Transient terms of (18) and their time derivative at τ = t − t0.
    pub fn transient(&self, tau: f64, start: &ModelStart) -> ([f64; N], [f64; N]) {
        let e = self.decay_rates().map(|l| libm::exp(-l * tau));
        self.transient_of(&e, start)
    }

    /// Λ1 and Λ2 diagonals as one array [λ1 (6), λ2 (6)] (rates of [`super::decay::Decay`]).
    pub fn decay_rates(&self) -> [f64; 2 * N] {
        core::array::from_fn(|i| {
            if i < N {
                self.lam1[i]
            } else {
                self.lam2[i - N]
            }
        })
    }

    /// Transient terms of (18) and their derivative given `e` = [e^{−Λ1τ}, e^{−Λ2τ}].
    pub fn transient_of(&self, e: &[f64; 2 * N], start: &ModelStart) -> ([f64; N], [f64; N]) {
        let mut tr = [0.0; N];
        let mut trd = [0.0; N];
        for i in 0..N {
            let (l1, l2, a) = (self.lam1[i], self.lam2[i], self.a[i]);
            let (e1, e2) = (e[i], e[N + i]);
            tr[i] = a * (l2 * e1 - l1 * e2) * start.q0[i] + a * (e1 - e2) * start.qd0[i];
            trd[i] = a * l1 * l2 * (e2 - e1) * start.q0[i] + a * (l2 * e2 - l1 * e1) * start.qd0[i];
        }
        (tr, trd)
    }

    /// The right-hand side of (18)/(20): T + A L + A H Θ.
    pub fn solution(&self, f: &[f64], tr: &[f64; N], theta: &Theta) -> [f64; N] {
        let h = self.h_matrix(f);
        let ht = sparse_apply(&h, theta);
        let mut w = [0.0; N];
        for i in 0..N {
            w[i] = tr[i] + self.a[i] * (f[L1 + i] - f[L2 + i] + ht[i]);
        }
        w
    }

    /// H = h1 − h2 (13 nonzeros).
    #[inline]
    pub fn h_matrix(&self, f: &[f64]) -> [f64; NNZ] {
        let mut h = [0.0; NNZ];
        for k in 0..NNZ {
            h[k] = f[H1 + k] - f[H2 + k];
        }
        h
    }

    /// Filter derivatives (17a, 17b) driven by (q, q̇) and Φᵀ(q, q̇, u).
    #[inline]
    pub fn filter_rhs(
        &self,
        f: &[f64],
        q: &[f64; N],
        qd: &[f64; N],
        phi: &Regressor,
        df: &mut [f64],
    ) {
        for i in 0..N {
            let input = self.ba[i] * qd[i] + self.ka[i] * q[i];
            df[L1 + i] = -self.lam1[i] * f[L1 + i] + input;
            df[L2 + i] = -self.lam2[i] * f[L2 + i] + input;
        }
        for k in 0..NNZ {
            let r = ROW[k];
            df[H1 + k] = -self.lam1[r] * f[H1 + k] + phi.0[k];
            df[H2 + k] = -self.lam2[r] * f[H2 + k] + phi.0[k];
        }
    }
}

impl FilterMath<{ 2 * N }> for AdmittanceFilter {
    #[inline(always)]
    fn info(&self) -> &'static CaseInfo {
        &INFO
    }
    #[inline(always)]
    fn decay_rates(&self) -> [f64; 2 * N] {
        AdmittanceFilter::decay_rates(self)
    }
    #[inline(always)]
    fn transient_from(
        &self,
        _tau: f64,
        e: &[f64; 2 * N],
        start: &ModelStart,
    ) -> ([f64; N], [f64; N]) {
        self.transient_of(e, start)
    }
    #[inline(always)]
    fn solution(&self, f: &[f64], tr: &[f64; N], theta: &Theta) -> [f64; N] {
        AdmittanceFilter::solution(self, f, tr, theta)
    }
    /// A·H.
    #[inline(always)]
    fn regressor(&self, f: &[f64]) -> UpdateRegressor {
        let h = self.h_matrix(f);
        core::array::from_fn(|k| self.a[ROW[k]] * h[k])
    }
    /// Hᵀ A e (22).
    #[inline(always)]
    fn gradient(&self, f: &[f64], e: &[f64; N]) -> Theta {
        let ae: [f64; N] = core::array::from_fn(|i| self.a[i] * e[i]);
        sparse_apply_transpose(&self.h_matrix(f), &ae)
    }
    /// ẇ = Ṫ + A(−Λ1 l1 + Λ2 l2) + A(−Λ1 h1 + Λ2 h2)Θ̂ + A H Θ̂̇, the exact derivative of (20).
    #[inline(always)]
    fn rate(&self, y: &[f64], trd: &[f64; N], th: &Theta, thd: &Theta) -> [f64; N] {
        let mut hd = [0.0; NNZ];
        for k in 0..NNZ {
            let r = ROW[k];
            hd[k] = -self.lam1[r] * y[H1 + k] + self.lam2[r] * y[H2 + k];
        }
        let hd_th = sparse_apply(&hd, th);
        let h_thd = sparse_apply(&self.h_matrix(y), thd);
        let mut wd = [0.0; N];
        for i in 0..N {
            let ld = -self.lam1[i] * y[L1 + i] + self.lam2[i] * y[L2 + i];
            wd[i] = trd[i] + self.a[i] * (ld + hd_th[i] + h_thd[i]);
        }
        wd
    }
    #[inline(always)]
    fn filter_rhs(&self, f: &[f64], q: &[f64; N], qd: &[f64; N], phi: &Regressor, df: &mut [f64]) {
        AdmittanceFilter::filter_rhs(self, f, q, qd, phi, df);
    }
    /// A(h1 − h2) with ḣ_j = −Λ_j h_j + 1, h_j(t0) = 0: h_j = (1 − e^{−Λ_j τ})/Λ_j, and its
    /// derivative A(e^{−Λ1 τ} − e^{−Λ2 τ}).
    #[inline(always)]
    fn constant_response(&self, _tau: f64, e: &[f64; 2 * N], row: usize) -> (f64, f64) {
        let (e1, e2) = (e[row], e[N + row]);
        let (l1, l2) = (self.lam1[row], self.lam2[row]);
        let a = self.a[row];
        (a * ((1.0 - e1) / l1 - (1.0 - e2) / l2), a * (e1 - e2))
    }
}
