//! The drone's mathematics: Θ and Φ (eq. 1), the PD controller of Section V, Taylor jets and
//! dual numbers for its exact derivatives, RK4, and the paper's published figures.

pub mod ad;
pub mod adjoint;
pub mod controller;
pub mod integrator;
pub mod jet;
pub mod paper;
pub mod quadcopter;

pub use controller::{Exogenous, Gains};
pub use quadcopter::{N, P, Physical, Theta};
