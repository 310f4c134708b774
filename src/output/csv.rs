//! The decimated history as CSV.

use crate::quadcopter::{COORD_NAMES, N, P};
use crate::simulation::Simulation;
use std::fmt::Write as _;

/// The decimated history as CSV: t, true q, measured q, then per case w, Θ̂ and its theory
/// series (`case{n}_lyapunov`: V for Case 1, W for Cases 2/3, against the truth; Case 1
/// also `case1_E_norm` and `case1_mu1`, Theorem 1's ‖E‖ and practical bound). A diverged
/// case's cells are empty after it stopped.
pub fn history_csv(sim: &Simulation) -> String {
    let h = sim.history();
    let cases = sim.case_numbers();
    let mut s = String::from("t");
    for n in COORD_NAMES {
        let _ = write!(s, ",{n}_true");
    }
    for n in COORD_NAMES {
        let _ = write!(s, ",{n}_meas");
    }
    for (c, ch) in cases.iter().zip(&h.cases) {
        for n in COORD_NAMES {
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
        let _ = write!(s, "{}", h.t[r]);
        for i in 0..N {
            let _ = write!(s, ",{}", h.q[i][r]);
        }
        for i in 0..N {
            let _ = write!(s, ",{}", h.y[i][r]);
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
