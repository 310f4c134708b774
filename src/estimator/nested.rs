//! Case 3: CLOE with the nested admittance parameterization (Section IV).
//!
//! With K_a = Λ², B_a = 2Λ (24), Theorem 4 writes the solution of (1) as (27):
//!
//! ```text
//! q(t) = (I + Λτ)e^{−Λτ} q(t0) + τ e^{−Λτ} q̇(t0) + l3 + h3 Θ,
//! l̇3 = −Λ l3 + l4,  l̇4 = −Λ l4 + B_a q̇ + K_a q,  ḣ3 = −Λ h3 + h4,  ḣ4 = −Λ h4 + Φᵀ   (26)
//! ```
//!
//! w is formed as described in [`super::filter`], with
//! `ẇ = Ṫ + (−Λ l3 + l4) + (−Λ h3 + h4)Θ̂ + h3 Θ̂̇`, explicit in the state.
//! Update law (28): Θ̂̇ = Γ h3ᵀ e.
//! State layout: `[l3 (6), l4 (6), h3 (13), h4 (13), Θ̂ (9)]`.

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

/// Case 3's description.
pub const INFO: CaseInfo = CaseInfo {
    number: 3,
    key: "nested",
    name: "nested admittance",
    label: "C3",
    measures: "q",
    measures_velocity: false,
    summary: "w = right-hand side of (27) with nested filters Λ (26), update Θ̂̇ = Γ h3ᵀ e (eq. 28)",
    paper: Some(crate::model::paper::CASE3),
    theory: &["lyapunov"],
    cost: 8200,
};

/// Case 3 settings (Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct NestedCase {
    /// Run this case.
    pub enabled: bool,
    /// Diagonal of Γ in (28).
    #[cfg_attr(
        not(target_arch = "wasm32"),
        schemars(inner(range(min = 0.0, max = 1e7)))
    )]
    pub gamma: Theta,
    /// Modifications of the update law (default: none, the paper's law).
    pub law: UpdateLaw,
    /// Diagonal of Λ (1/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e4})))]
    pub lambda: [f64; N],
}

impl Default for NestedCase {
    fn default() -> Self {
        Self {
            enabled: true,
            gamma: [20.0, 20.0, 4000.0, 4000.0, 4000.0, 20.0, 20.0, 20.0, 2000.0],
            law: UpdateLaw::default(),
            lambda: [5.0, 5.0, 5.0, 100.0, 100.0, 100.0],
        }
    }
}

impl CaseConfig for NestedCase {
    case_basics!(&INFO, held_by: law);
    fn validate(&self, path: &str, horizon: f64) -> Result<(), ConfigError> {
        validate_gamma(path, &self.gamma)?;
        check_all(&format!("{path}.lambda"), &self.lambda, 0.0, 1e4, true)?;
        self.law
            .validate(&format!("{path}.law"), horizon, LawTarget::Filter)
    }
    fn stiffness(&self) -> f64 {
        self.lambda.iter().fold(0.0, |m, v| m.max(*v))
    }
    fn build(&self, b: &Build) -> Box<dyn Estimator> {
        super::filter::build(b, self.gamma, &self.law, NestedFilter::new(self.lambda))
    }
}

/// Case 3 estimator: the filter estimator over the nested filters.
pub type Nested = FilterEstimator<NestedFilter, N>;

const L3: usize = 0;
const L4: usize = N;
const H3: usize = 2 * N;
const H4: usize = 2 * N + NNZ;
/// Dimension of the filter state [l3, l4, h3, h4].
pub const FILTER_DIM: usize = super::filter::FILTER_DIM;

/// The nested filters of Theorem 4 for a diagonal Λ > 0.
#[derive(Clone, Debug, PartialEq)]
pub struct NestedFilter {
    lam: [f64; N],
}

impl NestedFilter {
    /// Filters for the diagonal of Λ.
    pub fn new(lam: [f64; N]) -> Self {
        Self { lam }
    }

    /// Transient terms of (27) and their derivative at τ = t − t0.
    pub fn transient(&self, tau: f64, start: &ModelStart) -> ([f64; N], [f64; N]) {
        let e = self.lam.map(|l| libm::exp(-l * tau));
        self.transient_of(tau, &e, start)
    }

    /// Λ's diagonal (rates of [`super::decay::Decay`]).
    pub fn decay_rates(&self) -> [f64; N] {
        self.lam
    }

    /// Transient terms of (27) and their derivative at τ given `e` = e^{−Λτ}.
    pub fn transient_of(&self, tau: f64, e: &[f64; N], start: &ModelStart) -> ([f64; N], [f64; N]) {
        let mut tr = [0.0; N];
        let mut trd = [0.0; N];
        for i in 0..N {
            let l = self.lam[i];
            let e = e[i];
            tr[i] = (1.0 + l * tau) * e * start.q0[i] + tau * e * start.qd0[i];
            trd[i] = -l * l * tau * e * start.q0[i] + (1.0 - l * tau) * e * start.qd0[i];
        }
        (tr, trd)
    }

    /// h3 (13 nonzeros).
    #[inline]
    pub fn h3<'a>(&self, f: &'a [f64]) -> &'a [f64; NNZ] {
        f[H3..H3 + NNZ].try_into().unwrap()
    }

    /// The right-hand side of (27): T + l3 + h3 Θ.
    pub fn solution(&self, f: &[f64], tr: &[f64; N], theta: &Theta) -> [f64; N] {
        let ht = sparse_apply(self.h3(f), theta);
        let mut w = [0.0; N];
        for i in 0..N {
            w[i] = tr[i] + f[L3 + i] + ht[i];
        }
        w
    }

    /// Filter derivatives (26a–d) driven by (q, q̇) and Φᵀ(q, q̇, u).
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
            let l = self.lam[i];
            df[L3 + i] = -l * f[L3 + i] + f[L4 + i];
            df[L4 + i] = -l * f[L4 + i] + 2.0 * l * qd[i] + l * l * q[i];
        }
        for k in 0..NNZ {
            let l = self.lam[ROW[k]];
            df[H3 + k] = -l * f[H3 + k] + f[H4 + k];
            df[H4 + k] = -l * f[H4 + k] + phi.0[k];
        }
    }
}

impl FilterMath<N> for NestedFilter {
    #[inline(always)]
    fn info(&self) -> &'static CaseInfo {
        &INFO
    }
    #[inline(always)]
    fn decay_rates(&self) -> [f64; N] {
        self.lam
    }
    #[inline(always)]
    fn transient_from(&self, tau: f64, e: &[f64; N], start: &ModelStart) -> ([f64; N], [f64; N]) {
        self.transient_of(tau, e, start)
    }
    #[inline(always)]
    fn solution(&self, f: &[f64], tr: &[f64; N], theta: &Theta) -> [f64; N] {
        NestedFilter::solution(self, f, tr, theta)
    }
    /// h3.
    #[inline(always)]
    fn regressor(&self, f: &[f64]) -> UpdateRegressor {
        *self.h3(f)
    }
    /// h3ᵀ e (28).
    #[inline(always)]
    fn gradient(&self, f: &[f64], e: &[f64; N]) -> Theta {
        sparse_apply_transpose(self.h3(f), e)
    }
    /// ẇ = Ṫ + (−Λ l3 + l4) + (−Λ h3 + h4)Θ̂ + h3 Θ̂̇, the exact derivative of (27).
    #[inline(always)]
    fn rate(&self, y: &[f64], trd: &[f64; N], th: &Theta, thd: &Theta) -> [f64; N] {
        let mut h3d = [0.0; NNZ];
        for k in 0..NNZ {
            h3d[k] = -self.lam[ROW[k]] * y[H3 + k] + y[H4 + k];
        }
        let hd_th = sparse_apply(&h3d, th);
        let h_thd = sparse_apply(self.h3(y), thd);
        let mut wd = [0.0; N];
        for i in 0..N {
            wd[i] = trd[i] - self.lam[i] * y[L3 + i] + y[L4 + i] + hd_th[i] + h_thd[i];
        }
        wd
    }
    #[inline(always)]
    fn filter_rhs(&self, f: &[f64], q: &[f64; N], qd: &[f64; N], phi: &Regressor, df: &mut [f64]) {
        NestedFilter::filter_rhs(self, f, q, qd, phi, df);
    }
    /// h3 with ḣ3 = −Λ h3 + h4, ḣ4 = −Λ h4 + 1 from 0: h3 = (1 − e − Λτ e)/Λ² (e = e^{−Λτ}),
    /// and its derivative τ e.
    #[inline(always)]
    fn constant_response(&self, tau: f64, e: &[f64; N], row: usize) -> (f64, f64) {
        let (l, e) = (self.lam[row], e[row]);
        ((1.0 - e - l * tau * e) / (l * l), tau * e)
    }
}
