//! The decimated history of a run: the drone's true and measured q, its Θ(t), and per case
//! its output w, Θ̂, theory series and alarms.

use crate::model::quadcopter::{N, P};

/// Decimated time series of one case. A diverged case stops recording, so its series may be
/// shorter than [`History::t`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseHistory {
    /// Model output w, one series per coordinate.
    pub w: [Vec<f64>; N],
    /// The measurement of q the model predicts, where it is not w (a latency estimated);
    /// empty otherwise.
    pub predicted: [Vec<f64>; N],
    /// Θ̂, one series per parameter.
    pub theta: [Vec<f64>; P],
    /// The case's theory series, in the order of its `CaseInfo::theory` names (the first is
    /// its Lyapunov function: V of (9) for Case 1, W of (23) for Cases 2/3, against the
    /// truth). A series without values (e.g. μ1 where Theorem 1 does not apply) is empty.
    pub theory: Vec<Vec<f64>>,
    /// The names of `theory`.
    pub theory_names: &'static [&'static str],
    /// Times (s) of the intent-change alarms raised on this case (`alarm`; every step is
    /// tested, not only the recorded samples).
    pub alarms: Vec<f64>,
}

impl CaseHistory {
    pub(super) fn new(names: &'static [&'static str], capacity: usize) -> Self {
        let series = || Vec::with_capacity(capacity);
        Self {
            w: core::array::from_fn(|_| series()),
            predicted: core::array::from_fn(|_| Vec::new()),
            theta: core::array::from_fn(|_| series()),
            theory: names.iter().map(|_| series()).collect(),
            theory_names: names,
            alarms: Vec::new(),
        }
    }

    /// The theory series called `name` (empty if the case has none of that name).
    pub fn series(&self, name: &str) -> &[f64] {
        self.theory_names
            .iter()
            .position(|n| *n == name)
            .map_or(&[], |i| &self.theory[i])
    }
}

/// Decimated time series of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// True q.
    pub q: [Vec<f64>; N],
    /// Measured q.
    pub y: [Vec<f64>; N],
    /// The drone's true Θ(t), one series per parameter — recorded only when it changes
    /// (`plant.events`); empty otherwise (Θ is then the report's `theta_true` throughout).
    pub theta_true: [Vec<f64>; P],
    /// Per enabled case, in case order.
    pub cases: Vec<CaseHistory>,
}
