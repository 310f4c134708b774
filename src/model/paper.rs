//! The paper's published figures: Table II (Θ̂ at the end of the run) and Table III (mean
//! |e_i|) for each of its three cases, shown beside ours for the paper's scenario. A case
//! the paper does not cover has no figures ([`crate::estimator::CaseInfo::paper`] is `None`).

use crate::model::quadcopter::{N, Theta};
use serde::Serialize;

/// One case's row of Tables II and III.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperFigures {
    /// Table II: Θ̂ at the end of the run.
    pub table2: Theta,
    /// Table III: mean |e_i| per coordinate.
    pub table3: [f64; N],
}

/// Case 1 (physics parameterization).
pub const CASE1: PaperFigures = PaperFigures {
    table2: [
        1.7884, 0.1779, 70.3938, 70.421, 16.9372, -2.2023, 3.7435, -0.003, 9.8254,
    ],
    table3: [0.0995, 0.0996, 0.0050, 0.0051, 0.0050, 0.0050],
};

/// Case 2 (admittance parameterization).
pub const CASE2: PaperFigures = PaperFigures {
    table2: [
        2.2918, -0.2201, 42.0474, 44.2255, 23.8476, 0.1437, 0.1191, -0.002, 12.6004,
    ],
    table3: [0.1376, 0.1137, 0.0050, 0.0303, 0.0175, 0.0050],
};

/// Case 3 (nested admittance parameterization).
pub const CASE3: PaperFigures = PaperFigures {
    table2: [
        2.2253, -0.1783, 41.1249, 115.7439, 8.0798, 0.1011, 0.0998, 0.087, 12.2338,
    ],
    table3: [0.1340, 0.1091, 0.0050, 0.0280, 0.0195, 0.0053],
};
