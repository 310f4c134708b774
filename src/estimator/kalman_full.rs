//! Case 4 (not in the paper): the augmented-state extended Kalman filter of
//! [`super::kalman`] measuring q and q̇ — the comparator of Case 1 (same sensors, same
//! prior, same controller structure and excitation).

use super::contract::CaseInfo;
use super::kalman::{KalmanCase, Variant};

/// Case 4's description.
pub const INFO: CaseInfo = CaseInfo {
    number: 4,
    key: "kalman_full",
    name: "EKF on q, q̇",
    label: "K4",
    measures: "q, q̇",
    measures_velocity: true,
    summary: "extended Kalman filter on x = [q, q̇, Θ]: RK4 mean, exact RK4 Jacobian, channel-by-channel update (not in the paper)",
    paper: None,
    theory: &["lyapunov", "nees_motion", "nees_theta"],
    cost: 21000,
};

/// Marker of the full-state variant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Full;

impl Variant for Full {
    const INFO: &'static CaseInfo = &INFO;
}

/// Case 4 settings.
pub type KalmanFullCase = KalmanCase<Full>;
