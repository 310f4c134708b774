//! The estimators ("cases"): the contract they implement, the registry, one file per case.

pub mod admittance;
pub mod contract;
pub mod decay;
pub mod filter;
pub mod gain;
pub mod gauss_newton;
pub mod information;
pub mod kalman;
pub mod kalman_full;
pub mod kalman_position;
pub mod kalman_step;
pub mod law_validation;
pub mod nested;
pub mod nuisance;
pub mod nuisance_model;
pub mod nuisance_state;
pub mod observer;
pub mod output_delay;
pub mod physics;
mod physics_exact;
pub mod registry;
pub mod sensitivity;
pub mod stability;
pub mod update_law;

pub use contract::*;
pub use decay::Decay;
pub use gain::AdaptationGain;
pub use gauss_newton::{
    CovarianceReset, GN_FLOOR, GaussNewton, LatencyPrior, MotorLagPrior, ResidualGate, Sensitivity,
};
pub use law_validation::LawTarget;
pub use registry::{case_info, case_infos};
pub use stability::StabilityProjection;
pub use update_law::{Anneal, LeastSquares, ProjectionBox, UpdateLaw};

use serde::{Deserialize, Serialize};

registry::registry! {
    /// Case 1, physics parameterization.
    physics: physics::PhysicsCase,
    /// Case 2, admittance parameterization.
    admittance: admittance::AdmittanceCase,
    /// Case 3, nested admittance parameterization.
    nested: nested::NestedCase,
    /// Case 4, extended Kalman filter measuring q and q̇ (not in the paper).
    kalman_full: kalman_full::KalmanFullCase,
    /// Case 5, extended Kalman filter measuring q (not in the paper).
    kalman_position: kalman_position::KalmanPositionCase,
}
