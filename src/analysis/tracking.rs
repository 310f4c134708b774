//! How each case tracks the drone's parameter changes (`plant.events`): per event, case and
//! parameter the event changed, the time until the estimate is back within 5 % of the new
//! truth and stays there, the peak error and the error integrated over the window after the
//! event. Computed from the recorded history (resolution record_every·dt), with Table II's
//! error measure (|θ̂_k − θ_k|/|θ_k| in %, 100·|θ̂_k − θ_k| for a zero truth) against the
//! truth of each sample.

use crate::inputs::schedule::changed;
use crate::model::quadcopter::{P, Theta};
use crate::monitor::metrics::theta_error_pct;
use crate::sim::simulation::Simulation;
use serde::Serialize;

/// The band (%) within which an estimate counts as recovered.
pub const RECOVERY_BAND_PCT: f64 = 5.0;

/// One parameter of one case after one event.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParamTracking {
    /// k of θ_k (1…9).
    pub theta: usize,
    /// The truth before the event.
    pub truth_before: f64,
    /// The truth at the event's end.
    pub truth_after: f64,
    /// Seconds from the event's end until the estimate is within [`RECOVERY_BAND_PCT`] of the
    /// truth and stays there to the window's end (0: it never left the band); `None` (JSON
    /// `null`) if it is outside the band at the window's end or the case stopped.
    pub recovery_s: Option<f64>,
    /// Largest error (%) in the window.
    pub peak_error_pct: f64,
    /// ∫ error dt over the window (% · s, rectangle rule on the history samples).
    pub integrated_error_pct_s: f64,
}

/// One case after one event.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaseTracking {
    /// Case number.
    pub case: u8,
    /// The parameters the event changed.
    pub params: Vec<ParamTracking>,
}

/// One event and how every case tracked it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EventTracking {
    /// Index in `plant.events`.
    pub event: usize,
    /// Its start (s).
    pub start: f64,
    /// Its end (s; = start for a step).
    pub end: f64,
    /// The window's end (s): the next event's start or the end of the run.
    pub window_end: f64,
    /// Per running case.
    pub cases: Vec<CaseTracking>,
}

/// Tracking of every event of `sim`'s scenario (empty without events).
pub fn tracking(sim: &Simulation) -> Vec<EventTracking> {
    let events = &sim.effective_scenario().plant.events;
    let h = sim.history();
    if events.is_empty() || h.t.is_empty() {
        return Vec::new();
    }
    let truth_at = |r: usize| -> Theta { core::array::from_fn(|k| h.theta_true[k][r]) };
    let last_t = *h.t.last().expect("non-empty");
    let numbers = sim.case_numbers();
    let mut out = Vec::new();
    for (i, e) in events.iter().enumerate() {
        let (start, end) = e.span();
        let window_end = events.get(i + 1).map_or(last_t, |n| n.span().0);
        // History rows: the last one before the event, those in [start, window_end].
        let rows: Vec<usize> = (0..h.t.len())
            .filter(|&r| h.t[r] >= start && h.t[r] <= window_end)
            .collect();
        let Some(&first) = rows.first() else { continue };
        let before = truth_at(first.saturating_sub(1));
        let after_row = rows
            .iter()
            .copied()
            .find(|&r| h.t[r] >= end)
            .unwrap_or(*rows.last().expect("non-empty"));
        let after = truth_at(after_row);
        let ks = changed(&before, &after);
        let cases = numbers
            .iter()
            .zip(&h.cases)
            .zip(sim.cases())
            .map(|((&case, ch), run)| CaseTracking {
                case,
                params: ks
                    .iter()
                    .map(|&k| {
                        let series = &ch.theta[k];
                        let errs: Vec<(f64, f64)> = rows
                            .iter()
                            .filter(|&&r| r < series.len())
                            .map(|&r| {
                                let mut est = [0.0; P];
                                est[k] = series[r];
                                let mut tr = [0.0; P];
                                tr[k] = h.theta_true[k][r];
                                (h.t[r], theta_error_pct(&tr, &est)[k])
                            })
                            .collect();
                        let complete = errs.len() == rows.len() && run.divergence.is_none();
                        param(k, &before, &after, &errs, end, complete)
                    })
                    .collect(),
            })
            .collect();
        out.push(EventTracking {
            event: i,
            start,
            end,
            window_end,
            cases,
        });
    }
    out
}

fn param(
    k: usize,
    before: &Theta,
    after: &Theta,
    errs: &[(f64, f64)],
    end: f64,
    complete: bool,
) -> ParamTracking {
    let peak = errs.iter().map(|e| e.1).fold(0.0, f64::max);
    let integrated = errs.windows(2).map(|w| w[0].1 * (w[1].0 - w[0].0)).sum();
    // The last sample outside the band; recovered at the next one.
    let last_bad = errs.iter().rposition(|e| e.1 > RECOVERY_BAND_PCT);
    let recovery_s = match last_bad {
        _ if !complete || errs.is_empty() => None,
        None => Some(0.0),
        Some(j) if j + 1 == errs.len() => None,
        Some(j) => Some((errs[j + 1].0 - end).max(0.0)),
    };
    ParamTracking {
        theta: k + 1,
        truth_before: before[k],
        truth_after: after[k],
        recovery_s,
        peak_error_pct: peak,
        integrated_error_pct_s: integrated,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errs(v: &[f64]) -> Vec<(f64, f64)> {
        v.iter().enumerate().map(|(i, &e)| (i as f64, e)).collect()
    }

    #[test]
    fn recovery_is_after_the_last_sample_outside_the_band() {
        let th = [1.0; P];
        // Out at 1 s, back at 2 s, out again at 3 s, back for good at 4 s.
        let p = param(
            0,
            &th,
            &th,
            &errs(&[1.0, 20.0, 4.0, 6.0, 4.9, 1.0]),
            0.5,
            true,
        );
        assert_eq!(p.recovery_s, Some(3.5));
        assert_eq!(p.peak_error_pct, 20.0);
        assert_eq!(p.integrated_error_pct_s, 1.0 + 20.0 + 4.0 + 6.0 + 4.9);
        // Never out: 0; out at the end, or a stopped case: not recovered.
        assert_eq!(
            param(0, &th, &th, &errs(&[1.0, 2.0]), 0.0, true).recovery_s,
            Some(0.0)
        );
        assert_eq!(
            param(0, &th, &th, &errs(&[1.0, 9.0]), 0.0, true).recovery_s,
            None
        );
        assert_eq!(
            param(0, &th, &th, &errs(&[9.0, 1.0]), 0.0, false).recovery_s,
            None
        );
    }
}
