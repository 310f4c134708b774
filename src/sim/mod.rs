//! The simulated drone and the cases stepped with it: the drone's closed loop and its tape,
//! the simulation (history, incremental re-runs) and the forecasts of inferred trajectories.

pub mod case_run;
pub mod drone;
pub mod forecast;
pub mod history;
pub mod simulation;
pub mod tape;
pub mod world;

pub use drone::Drone;
pub use simulation::Simulation;
