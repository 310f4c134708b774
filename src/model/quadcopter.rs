//! The quadcopter of Section V: parameters Θ, the regressor Φ and the dynamics
//! `q̈ = Φ(q, q̇, u)ᵀ Θ` (eq. 1).
//!
//! Coordinates `q = [x, y, z, φ, θ, ψ]` (m, m, m, rad, rad, rad), inputs
//! `u = [F, τφ, τθ, τψ]` in the paper's units (F in N-equivalent, torques in the paper's
//! mixed units, see the README). The Coriolis terms are *subtracted*, as printed.

use super::jet::Scalar;
use serde::{Deserialize, Serialize};

/// Number of configuration coordinates `n`.
pub const N: usize = 6;
/// Number of parameters `p`.
pub const P: usize = 9;
/// Index of g (θ9) in Θ: the parameter a case may hold when gravity is known.
pub const THETA_G: usize = P - 1;

/// Parameter vector Θ = [1/m, A/m, 1/Ixx, 1/Iyy, 1/Izz, (Iyy−Izz)/Ixx, (Izz−Ixx)/Iyy,
/// (Ixx−Iyy)/Izz, g] (Section V).
pub type Theta = [f64; P];

/// The truth as printed in Table II (consistent only to ≈3e-6; used as printed).
pub const THETA_PAPER: Theta = [
    1.7857, 0.1786, 70.4225, 70.4225, 35.2113, -1.0, 1.0, 0.0, 9.81,
];

/// The scale of each θ_k a prior's relative σ applies to: |θ_k|, except for the inertia
/// ratios θ6…θ8, each a difference of two ratios of inverse inertias (θ6 = θ3/θ4 − θ3/θ5,
/// θ7 = θ4/θ5 − θ4/θ3, θ8 = θ5/θ3 − θ5/θ4), whose scale is the sum of the two terms'
/// magnitudes. A σ relative to the difference itself claims the most certainty where the
/// terms nearly cancel: a prior whose inertias are off by a factor 2 can be off on θ6 by
/// several times its value. Where θ3…θ5 are not all positive and finite, |θ_k| for every k.
pub fn prior_scale(theta: &Theta) -> Theta {
    let inv = [theta[2], theta[3], theta[4]];
    if !inv.iter().all(|v| v.is_finite() && *v > 0.0) {
        return theta.map(f64::abs);
    }
    let term = |a: usize, b: usize| inv[a] / inv[b];
    core::array::from_fn(|k| match k {
        5 => term(0, 1) + term(0, 2),
        6 => term(1, 2) + term(1, 0),
        7 => term(2, 0) + term(2, 1),
        _ => theta[k].abs(),
    })
}

/// Names of θ1…θ9 for reports.
pub const THETA_NAMES: [&str; P] = [
    "1/m",
    "A/m",
    "1/Ixx",
    "1/Iyy",
    "1/Izz",
    "(Iyy-Izz)/Ixx",
    "(Izz-Ixx)/Iyy",
    "(Ixx-Iyy)/Izz",
    "g",
];

/// Names of the coordinates of q.
pub const COORD_NAMES: [&str; N] = ["x", "y", "z", "phi", "theta", "psi"];

/// A drone described by physical quantities (SI units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Physical {
    /// Mass m (kg).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 0.0)))]
    pub mass: f64,
    /// Drag coefficient A = A_x = A_y = A_z (kg/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = 0.0, max = 1e6)))]
    pub drag: f64,
    /// Moments of inertia (kg m²).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 0.0)))]
    pub ixx: f64,
    /// See `ixx`.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 0.0)))]
    pub iyy: f64,
    /// See `ixx`.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e6), extend("exclusiveMinimum" = 0.0)))]
    pub izz: f64,
    /// Gravitational acceleration (m/s²).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(min = -1e3, max = 1e3)))]
    pub g: f64,
}

impl Physical {
    /// Checks each quantity (`field` = its JSON path, e.g. `plant.physical`): mass and
    /// inertias > 0, drag ≥ 0, |g| ≤ 1000.
    pub fn validate(&self, field: &str) -> Result<(), crate::error::ConfigError> {
        use crate::error::check_range;
        let f = |k: &str| format!("{field}.{k}");
        check_range(&f("mass"), self.mass, 0.0, 1e6, true)?;
        check_range(&f("drag"), self.drag, 0.0, 1e6, false)?;
        check_range(&f("ixx"), self.ixx, 0.0, 1e6, true)?;
        check_range(&f("iyy"), self.iyy, 0.0, 1e6, true)?;
        check_range(&f("izz"), self.izz, 0.0, 1e6, true)?;
        check_range(&f("g"), self.g, -1e3, 1e3, false)
    }

    /// Θ of Section V from the physical quantities.
    pub fn theta(&self) -> Theta {
        let Self {
            mass: m,
            drag: a,
            ixx,
            iyy,
            izz,
            g,
        } = *self;
        [
            1.0 / m,
            a / m,
            1.0 / ixx,
            1.0 / iyy,
            1.0 / izz,
            (iyy - izz) / ixx,
            (izz - ixx) / iyy,
            (ixx - iyy) / izz,
            g,
        ]
    }

    /// The Section V equations written directly in the physical quantities, independent of
    /// the regressor form (used to test it).
    pub fn acceleration(&self, q: &[f64; N], qd: &[f64; N], u: &[f64; 4]) -> [f64; N] {
        let (sphi, cphi) = (libm::sin(q[3]), libm::cos(q[3]));
        let (sth, cth) = (libm::sin(q[4]), libm::cos(q[4]));
        let (spsi, cpsi) = (libm::sin(q[5]), libm::cos(q[5]));
        let (m, a) = (self.mass, self.drag);
        let f = u[0];
        [
            f / m * (cpsi * sth * cphi + spsi * sphi) - a / m * qd[0],
            f / m * (spsi * sth * cphi - cpsi * sphi) - a / m * qd[1],
            f / m * (cth * cphi) - a / m * qd[2] - self.g,
            u[1] / self.ixx - (self.iyy - self.izz) / self.ixx * qd[4] * qd[5],
            u[2] / self.iyy - (self.izz - self.ixx) / self.iyy * qd[3] * qd[5],
            u[3] / self.izz - (self.ixx - self.iyy) / self.izz * qd[3] * qd[4],
        ]
    }
}

/// Number of structural nonzeros of Φᵀ (6×9).
pub const NNZ: usize = 13;

/// A sparse 6×9 matrix with the sparsity of Φᵀ, stored by its 13 nonzeros in the order of
/// [`ROW`]/[`COL`]: the matrix M whose transpose an update law multiplies the error with
/// (Φ_w in (5), A·H in (22), h3 in (28)).
pub type UpdateRegressor = [f64; NNZ];
/// Row (coordinate) of each nonzero of Φᵀ.
pub const ROW: [usize; NNZ] = [0, 0, 1, 1, 2, 2, 2, 3, 3, 4, 4, 5, 5];
/// Column (parameter) of each nonzero of Φᵀ.
pub const COL: [usize; NNZ] = [0, 1, 0, 1, 0, 1, 8, 2, 5, 3, 6, 4, 7];

/// The regressor Φᵀ(q, q̇, u) ∈ ℝ^{6×9} stored by its 13 structural nonzeros in the
/// order of [`ROW`]/[`COL`]:
///
/// ```text
/// ẍ = θ1·F·b_x − θ2·ẋ            b = [cψ sθ cφ + sψ sφ,
/// ÿ = θ1·F·b_y − θ2·ẏ                 sψ sθ cφ − cψ sφ,
/// z̈ = θ1·F·b_z − θ2·ż − θ9            cθ cφ]
/// φ̈ = θ3·τφ − θ6·θ̇ψ̇
/// θ̈ = θ4·τθ − θ7·φ̇ψ̇
/// ψ̈ = θ5·τψ − θ8·φ̇θ̇
/// ```
///
/// Because the pattern is fixed, the admittance filters (17b), (26c–d) of a sparse input are
/// sparse with the same pattern when Λ is diagonal, so every filter state is stored the same way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Regressor(pub [f64; NNZ]);

impl Regressor {
    /// Φᵀ from the state and the input, given the thrust direction `b` (see [`thrust_direction`]).
    #[inline]
    pub fn from_parts(b: &[f64; 3], qd: &[f64; N], u: &[f64; 4]) -> Self {
        let f = u[0];
        Self([
            f * b[0],
            -qd[0],
            f * b[1],
            -qd[1],
            f * b[2],
            -qd[2],
            -1.0,
            u[1],
            -qd[4] * qd[5],
            u[2],
            -qd[3] * qd[5],
            u[3],
            -qd[3] * qd[4],
        ])
    }

    /// Φᵀ(q, q̇, u).
    pub fn new(q: &[f64; N], qd: &[f64; N], u: &[f64; 4]) -> Self {
        Self::from_parts(&thrust_direction(q[3], q[4], q[5]), qd, u)
    }

    /// `Φᵀ Θ` ∈ ℝ⁶.
    #[inline]
    pub fn apply(&self, theta: &Theta) -> [f64; N] {
        sparse_apply(&self.0, theta)
    }

    /// The dense 6×9 matrix Φᵀ.
    pub fn to_dense(&self) -> [[f64; P]; N] {
        let mut m = [[0.0; P]; N];
        for k in 0..NNZ {
            m[ROW[k]][COL[k]] = self.0[k];
        }
        m
    }
}

/// `M Θ` for a 6×9 matrix `M` with the regressor's sparsity pattern (Φᵀ, H, h3, …).
#[inline]
pub fn sparse_apply(m: &[f64; NNZ], theta: &Theta) -> [f64; N] {
    let mut out = [0.0; N];
    for k in 0..NNZ {
        out[ROW[k]] += m[k] * theta[COL[k]];
    }
    out
}

/// `Mᵀ e` ∈ ℝ⁹ for a 6×9 matrix `M` with the regressor's sparsity pattern.
#[inline]
pub fn sparse_apply_transpose(m: &[f64; NNZ], e: &[f64; N]) -> Theta {
    let mut out = [0.0; P];
    for k in 0..NNZ {
        out[COL[k]] += m[k] * e[ROW[k]];
    }
    out
}

/// Thrust direction `b(φ, θ, ψ)`, the third column of the body-to-world rotation (Section V).
#[inline]
pub fn thrust_direction(phi: f64, theta: f64, psi: f64) -> [f64; 3] {
    thrust_axis(&[libm::sincos(phi), libm::sincos(theta), libm::sincos(psi)])
}

/// The thrust direction b of [`thrust_direction`] from the (sin, cos) of φ, θ and ψ, in any
/// [`Scalar`] (the controller's closed loop evaluates it on dual numbers, after computing
/// each angle's sine and cosine once).
#[inline(always)]
pub fn thrust_axis<S: Scalar>(&[(sphi, cphi), (sth, cth), (spsi, cpsi)]: &[(S, S); 3]) -> [S; 3] {
    [
        cpsi * sth * cphi + spsi * sphi,
        spsi * sth * cphi - cpsi * sphi,
        cth * cphi,
    ]
}

/// Largest real eigenvalue magnitude of the attitude loop s² + θ·k_d·s + θ·k_p, the stiffest
/// pole of the closed loop (rad/s). Used to bound the step size.
pub fn attitude_stiffness(theta_inertia: f64, kp: f64, kd: f64) -> f64 {
    let b = theta_inertia.abs() * kd;
    let c = theta_inertia.abs() * kp;
    let disc = b * b - 4.0 * c;
    if disc >= 0.0 {
        0.5 * (b + disc.sqrt())
    } else {
        c.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inertia ratios' scale is the sum of their terms' magnitudes ((Iyy + Izz)/Ixx for θ6,
    /// (Izz + Ixx)/Iyy for θ7, (Ixx + Iyy)/Izz for θ8), the others' |θ_k|; with an inverse
    /// inertia that is not positive, |θ_k| everywhere.
    #[test]
    fn the_prior_scale_of_an_inertia_ratio_is_its_terms() {
        let (ixx, iyy, izz) = (0.02, 0.025, 0.04);
        let p = Physical {
            mass: 1.5,
            drag: 0.3,
            ixx,
            iyy,
            izz,
            g: 9.8,
        };
        let (t, s) = (p.theta(), prior_scale(&p.theta()));
        let want = [(iyy + izz) / ixx, (izz + ixx) / iyy, (ixx + iyy) / izz];
        for k in 0..3 {
            assert!((s[5 + k] - want[k]).abs() < 1e-12 * want[k], "θ{}", 6 + k);
            assert!(s[5 + k] > t[5 + k].abs());
        }
        for k in (0..5).chain([8]) {
            assert_eq!(s[k], t[k].abs());
        }
        let mut bad = t;
        bad[3] = 0.0;
        assert_eq!(prior_scale(&bad), bad.map(f64::abs));
    }

    #[test]
    fn physical_theta_matches_paper_within_print_precision() {
        let p = Physical {
            mass: 0.56,
            drag: 0.1,
            ixx: 0.0142,
            iyy: 0.0142,
            izz: 0.0284,
            g: 9.81,
        };
        let t = p.theta();
        for k in 0..P {
            assert!(
                (t[k] - THETA_PAPER[k]).abs() <= 2e-4 * THETA_PAPER[k].abs().max(1.0),
                "θ{} {} vs {}",
                k + 1,
                t[k],
                THETA_PAPER[k]
            );
        }
    }

    #[test]
    fn stiffness_of_paper_attitude_loop() {
        let s = attitude_stiffness(70.4225, 1.8597, 6.9177);
        assert!((s - 486.9).abs() < 0.5, "{s}");
    }
}
