//! The tracking of the drone's parameter changes (`plant.events`) and the intent-change
//! alarms (`alarm`) as text tables.

use super::numbers::fmt_fixed;
use crate::analysis::report::Report;
use crate::analysis::tracking::{EventTracking, RECOVERY_BAND_PCT};
use crate::model::quadcopter::THETA_NAMES;
use std::fmt::Write as _;

/// One row per event, case and changed parameter: the truth before and after, the recovery
/// time (within [`RECOVERY_BAND_PCT`] % and staying), the peak and the integrated error.
pub fn format_tracking(events: &[EventTracking]) -> String {
    let mut s = String::new();
    if events.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "\nTracking of the drone's parameter changes (recovery: back within {RECOVERY_BAND_PCT} % \
         of the new truth and staying, from the event's end)"
    );
    let _ = writeln!(
        s,
        "{:<22} {:>5} {:<15} {:>11} {:>11} {:>10} {:>10} {:>12}",
        "event (s)", "case", "θ_k", "before", "after", "recovery s", "peak %", "∫ err %·s"
    );
    for e in events {
        let span = if e.start == e.end {
            format!("#{} step at {}", e.event, e.start)
        } else {
            format!("#{} ramp {}–{}", e.event, e.start, e.end)
        };
        for c in &e.cases {
            for p in &c.params {
                let rec = p
                    .recovery_s
                    .map_or_else(|| "not".to_string(), |r| format!("{r:.2}"));
                let name = format!("θ{} {}", p.theta, THETA_NAMES[p.theta - 1]);
                let _ = writeln!(
                    s,
                    "{span:<22} {:>5} {name:<15} {} {} {rec:>10} {} {}",
                    c.case,
                    fmt_fixed(p.truth_before, 5, 11),
                    fmt_fixed(p.truth_after, 5, 11),
                    fmt_fixed(p.peak_error_pct, 2, 10),
                    fmt_fixed(p.integrated_error_pct_s, 2, 12)
                );
            }
        }
    }
    s
}

/// Per case with the detector on: its alarms, the detection delay after the reference
/// switch and the false alarms (before it) per hour monitored. Empty with the detector off.
pub fn format_alarms(report: &Report) -> String {
    let mut s = String::new();
    for c in &report.cases {
        let Some(a) = &c.alarm else { continue };
        if s.is_empty() {
            s.push_str(
                "\nIntent-change alarms (windowed χ² of the output error against its baseline)\n",
            );
        }
        let delay = match (a.switch_at, a.detection_delay_s) {
            (None, _) => "no switch".to_string(),
            (Some(t), Some(d)) => format!("switch at {t} s detected after {d:.3} s"),
            (Some(t), None) => format!("switch at {t} s not detected"),
        };
        let rate = if a.monitored_h > 0.0 {
            format!("{:.2}/h", a.false_alarms as f64 / a.monitored_h)
        } else {
            "n/a".to_string()
        };
        let times: Vec<String> = a.times.iter().take(10).map(|t| format!("{t:.3}")).collect();
        let more = if a.times.len() > 10 { ", …" } else { "" };
        let _ = writeln!(
            s,
            "  Case {}: {delay}; {} false alarm(s) in {:.4} h monitored ({rate}); alarms at [{}{more}] s",
            c.case,
            a.false_alarms,
            a.monitored_h,
            times.join(", ")
        );
    }
    s
}
