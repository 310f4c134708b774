//! Statistics across seeds as text (`cloe sweep`).

use super::numbers::{fmt_fixed, fmt_num};
use crate::analysis::sweep::Sweep;
use crate::estimator::case_info;
use crate::model::quadcopter::{COORD_NAMES, N, THETA_NAMES};
use std::fmt::Write as _;

/// A sweep as text: per case, |Θ̃_k| % and Table III as mean ± sd, worst value and seed.
pub fn format_sweep(sw: &Sweep) -> String {
    let mut s = String::new();
    let (first, last) = (
        sw.seeds.first().copied().unwrap_or(0),
        sw.seeds.last().copied().unwrap_or(0),
    );
    let _ = writeln!(s, "Sweep over {} seeds ({first}…{last})", sw.seeds.len());
    for c in &sw.cases {
        let name = case_info(c.case).map_or("unknown", |i| i.name);
        let _ = writeln!(s, "\nCase {} ({name})", c.case);
        if !c.diverged_seeds.is_empty() {
            let _ = writeln!(
                s,
                "  diverged for {} seeds: {:?} (left out below)",
                c.diverged_seeds.len(),
                c.diverged_seeds
            );
        }
        if let Some(a) = &c.alarm {
            sweep_alarm(&mut s, a);
        }
        if c.diverged_seeds.len() == c.seeds {
            continue;
        }
        sweep_case(&mut s, c);
    }
    s
}

fn sweep_alarm(s: &mut String, a: &crate::monitor::alarm::AlarmSweep) {
    if a.switch_seeds > 0 {
        let delay = match (a.delay_mean_s, a.delay_worst_s) {
            (Some(m), Some((w, seed))) => {
                format!(", delay mean {m:.3} s, worst {w:.3} s (seed {seed})")
            }
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "  intent-change alarm: switch detected in {}/{} seeds, within 1 s in {}{delay}{}",
            a.detected,
            a.switch_seeds,
            a.detected_within_1s,
            if a.missed_seeds.is_empty() {
                String::new()
            } else {
                format!("; missed seeds {:?}", a.missed_seeds)
            }
        );
    }
    let rate = a
        .false_alarms_per_h
        .map_or_else(|| "n/a".to_string(), |r| format!("{r:.2}/h"));
    let _ = writeln!(
        s,
        "  false alarms: {} in {:.3} h of monitored flight ({rate})",
        a.false_alarms, a.monitored_h
    );
}

fn sweep_case(s: &mut String, c: &crate::analysis::sweep::CaseSweep) {
    let _ = writeln!(
        s,
        "  {:<18} {:>20} {:>10} {:>6}",
        "parameter", "|err| % mean ± sd", "worst", "seed"
    );
    for (k, st) in c.theta_err_pct.iter().enumerate() {
        let _ = write!(
            s,
            "  θ{:<2} {:<14} {:>20} {} {:>6}",
            k + 1,
            THETA_NAMES[k],
            format!("{} ± {}", fmt_fixed(st.mean, 2, 0), fmt_fixed(st.sd, 2, 0)),
            fmt_fixed(st.max, 2, 10),
            st.worst_seed
        );
        if let (Some(b), Some(e)) = (&c.crlb_pct, &c.efficiency) {
            match (b[k], &e[k]) {
                (Some(b), Some(e)) => {
                    let _ = write!(
                        s,
                        "   CRLB {:>9} %, |θ̃|/σ {} ± {} (median {}, worst {})",
                        fmt_num(b),
                        fmt_fixed(e.mean, 1, 0),
                        fmt_fixed(e.sd, 1, 0),
                        fmt_fixed(e.median, 1, 0),
                        fmt_fixed(e.max, 1, 0)
                    );
                }
                _ if c.held[k] => s.push_str("   held (user's choice)"),
                _ => s.push_str("   CRLB –"),
            }
        }
        s.push('\n');
    }
    if c.efficiency.is_some() {
        let _ = writeln!(
            s,
            "  |θ̃|/σ of an efficient unbiased estimator: mean {:.3}, median {:.3}",
            crate::analysis::family::EFFICIENT_MEAN,
            crate::analysis::family::EFFICIENT_MEDIAN
        );
    }
    let _ = writeln!(
        s,
        "  {:<18} {:>20} {:>10} {:>22}",
        "Table III", "mean ± sd", "worst", "RMS(w − q) mean ± sd"
    );
    for i in 0..N {
        let (m, r) = (&c.mean_abs_error[i], &c.rms_error_vs_truth[i]);
        let _ = writeln!(
            s,
            "  e{} {:<15} {:>20} {} {:>22}",
            i + 1,
            COORD_NAMES[i],
            format!("{} ± {}", fmt_fixed(m.mean, 4, 0), fmt_fixed(m.sd, 4, 0)),
            fmt_fixed(m.max, 4, 10),
            format!("{} ± {}", fmt_fixed(r.mean, 4, 0), fmt_fixed(r.sd, 4, 0))
        );
    }
}
