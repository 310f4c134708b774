//! The decimated history as CSV.

use crate::model::quadcopter::{N, P};
use crate::sim::simulation::Simulation;
use std::fmt::Write as _;

/// Column names of the coordinates with their units: the angles as roll, pitch, yaw, so that
/// no column of the pitch angle θ reads like one of the parameters θ_k.
pub const COLUMNS: [&str; N] = ["x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"];

/// Decimals that write every multiple of `dt` exactly (3 for dt = 1 ms), at most 12.
fn decimals(dt: f64) -> usize {
    let mut x = dt;
    for d in 0..12 {
        if (x - x.round()).abs() <= 1e-9 * x.abs().max(1.0) {
            return d;
        }
        x *= 10.0;
    }
    12
}

/// The decimated history as CSV, units in the column names: `t_s`, the true and measured
/// coordinates (`x_true_m` … `yaw_meas_rad`), with `plant.events` the true Θ(t)
/// (`theta1_true` … `theta9_true`), then per case n its output (`casen_w_x_m` …),
/// its estimates `casen_theta1` … `casen_theta9` (in θ_k's own units, see the README) and its
/// theory series (`casen_lyapunov`: V for Case 1, W for Cases 2/3, against the truth; Case 1
/// also `case1_E_norm` and `case1_mu1`, Theorem 1's ‖E‖ and practical bound). Times are
/// written with the decimals of dt (3.82, not 3.8200000000000003); every other number in the
/// shortest form that reads back to the same f64. A diverged case's cells are empty after it
/// stopped.
pub fn history_csv(sim: &Simulation) -> String {
    let h = sim.history();
    let cases = sim.case_numbers();
    let td = decimals(sim.effective_scenario().dt);
    let mut s = String::from("t_s");
    for n in COLUMNS {
        let (name, unit) = n.split_once('_').expect("name_unit");
        let _ = write!(s, ",{name}_true_{unit}");
    }
    for n in COLUMNS {
        let (name, unit) = n.split_once('_').expect("name_unit");
        let _ = write!(s, ",{name}_meas_{unit}");
    }
    let varying = !h.theta_true[0].is_empty();
    if varying {
        for k in 0..P {
            let _ = write!(s, ",theta{}_true", k + 1);
        }
    }
    for (c, ch) in cases.iter().zip(&h.cases) {
        for n in COLUMNS {
            let _ = write!(s, ",case{c}_w_{n}");
        }
        for k in 0..P {
            let _ = write!(s, ",case{c}_theta{}", k + 1);
        }
        for name in ch.theory_names {
            let _ = write!(s, ",case{c}_{name}");
        }
    }
    s.push('\n');
    for r in 0..h.t.len() {
        let _ = write!(s, "{:.td$}", h.t[r]);
        for i in 0..N {
            let _ = write!(s, ",{}", h.q[i][r]);
        }
        for i in 0..N {
            let _ = write!(s, ",{}", h.y[i][r]);
        }
        if varying {
            for k in 0..P {
                let _ = write!(s, ",{}", h.theta_true[k][r]);
            }
        }
        for ch in &h.cases {
            for series in ch.w.iter().chain(ch.theta.iter()).chain(ch.theory.iter()) {
                match series.get(r) {
                    Some(v) => {
                        let _ = write!(s, ",{v}");
                    }
                    None => s.push(','),
                }
            }
        }
        s.push('\n');
    }
    s
}
