//! Case 5 (not in the paper): the augmented-state extended Kalman filter of
//! [`super::kalman`] measuring q only — the comparator of Cases 2 and 3 (same sensors, same
//! prior, same controller structure and excitation; q̇ is inferred).

use super::contract::CaseInfo;
use super::kalman::{KalmanCase, Variant};

/// Case 5's description.
pub const INFO: CaseInfo = CaseInfo {
    number: 5,
    key: "kalman_position",
    name: "EKF on q",
    label: "K5",
    measures: "q",
    measures_velocity: false,
    summary: "extended Kalman filter on x = [q, q̇, Θ] measuring q only (not in the paper)",
    paper: None,
    theory: &["lyapunov", "nees_motion", "nees_theta"],
    cost: 20000,
};

/// Marker of the position-only variant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Position;

impl Variant for Position {
    const INFO: &'static CaseInfo = &INFO;
}

/// Case 5 settings.
pub type KalmanPositionCase = KalmanCase<Position>;
