//! A drone family's statistics as text (`cloe family`).

use super::numbers::{fmt_fixed, fmt_num};
use crate::estimator::case_info;
use crate::model::quadcopter::{COORD_NAMES, THETA_NAMES};
use std::fmt::Write as _;

/// A family run as text: per case, |Θ̃_k| % median and worst (with its drone and seed),
/// divergences, and the drones' peak roll/pitch.
pub fn format_family(f: &crate::analysis::family::Family) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Family of {} drones × {} seeds; largest roll/pitch {:.1}° (of the drones that did not diverge)",
        f.members.len(),
        f.seeds.len(),
        f.peak_roll_pitch_deg
    );
    if f.members.iter().any(|m| m.reality.is_some()) {
        let _ = writeln!(
            s,
            "  in a world that is not the model, drawn per drone: wind up to 3 m/s with gusts up \
             to 1 m/s, quadratic drag up to 0.1 kg/m, motor lag up to 30 ms, sensor bias up to \
             1 σ, the controller on its measurements (each drone's in --json)"
        );
        let late = f
            .members
            .iter()
            .filter_map(|m| m.reality.as_ref())
            .map(|r| r.delay);
        let late = late.fold(0.0, f64::max);
        if late > 0.0 {
            let _ = writeln!(
                s,
                "  and a sensor latency up to {:.1} ms (the largest drawn)",
                1e3 * late
            );
        }
    }
    if !f.drone_diverged.is_empty() {
        let _ = writeln!(
            s,
            "  simulated drone diverged (drone, seed): {:?}",
            f.drone_diverged
        );
    }
    for c in &f.cases {
        let name = case_info(c.case).map_or("unknown", |i| i.name);
        let _ = writeln!(s, "\nCase {} ({name}): {} runs", c.case, c.runs);
        if !c.diverged.is_empty() {
            let _ = writeln!(
                s,
                "  diverged in {} runs (drone, seed): {:?} (left out below)",
                c.diverged.len(),
                c.diverged
            );
        }
        let _ = writeln!(
            s,
            "  model found inadequate (output error coloured or above the noise) in {} of {} runs{}",
            c.flagged.len(),
            c.runs - c.diverged.len(),
            if c.flagged.is_empty() {
                String::new()
            } else {
                format!(" (drone, seed): {:?}", c.flagged)
            }
        );
        family_case(&mut s, c);
    }
    s
}

fn family_case(s: &mut String, c: &crate::analysis::family::CaseFamily) {
    let bound = c.crlb_pct.is_some();
    let _ = write!(
        s,
        "  {:<18} {:>10} {:>10} {:>14}",
        "parameter", "median %", "worst %", "(drone, seed)"
    );
    let posterior = c.posterior_pct.is_some();
    if bound {
        let _ = write!(
            s,
            " {:>12} {:>12} {:>6} {:>8} {:>13}",
            "CRLB med. %", "|θ̃|/σ med.", "mean", "worst", "worst, σ < 5%"
        );
    }
    if posterior {
        let _ = write!(s, " {:>12} {:>8}", "post. med. %", "|θ̃|/σp");
    }
    s.push('\n');
    let show = |v: Option<f64>| v.map_or("–".to_string(), |v| fmt_fixed(v, 2, 0));
    for (k, st) in c.theta_err_pct.iter().enumerate() {
        let run = st
            .worst_run
            .map_or("–".to_string(), |(m, seed)| format!("({m}, {seed})"));
        let _ = write!(
            s,
            "  θ{:<2} {:<14} {:>10} {:>10} {:>14}",
            k + 1,
            THETA_NAMES[k],
            show(st.median),
            show(st.worst),
            run
        );
        if c.held[k] && bound {
            let _ = write!(s, " {:>12}", "held");
        } else if let (Some(b), Some(e)) = (&c.crlb_pct, &c.efficiency) {
            let show4 = |v: Option<f64>| v.map_or("–".to_string(), fmt_num);
            let determined = c.efficiency_determined.as_ref().and_then(|d| d[k].worst);
            let _ = write!(
                s,
                " {:>12} {:>12} {:>6} {:>8} {:>13}",
                show4(b[k].median),
                show(e[k].median),
                show(e[k].mean),
                show(e[k].worst),
                show(determined)
            );
        }
        if let (Some(p), Some(e), false) = (&c.posterior_pct, &c.efficiency_posterior, c.held[k]) {
            let show4 = |v: Option<f64>| v.map_or("–".to_string(), fmt_num);
            let _ = write!(s, " {:>12} {:>8}", show4(p[k].median), show(e[k].median));
        }
        s.push('\n');
    }
    family_notes(s, c, bound);
    let spreads = |s: &mut String, v: &[crate::analysis::family::Spread]| {
        for (i, st) in v.iter().enumerate() {
            let _ = write!(
                s,
                " {}={}/{}",
                COORD_NAMES[i],
                st.median.map_or("–".into(), |v| fmt_fixed(v, 3, 0)),
                st.worst.map_or("–".into(), |v| fmt_fixed(v, 3, 0))
            );
        }
        s.push('\n');
    };
    let _ = write!(s, "  RMS(w − q_true)/RMS(y − q_true), median / worst:");
    spreads(s, &c.noise_attenuation);
    let _ = write!(s, "    second half (t ≥ horizon/2), median / worst:  ");
    spreads(s, &c.noise_attenuation_late);
}

/// The notes under a case's table: the efficient estimator's |θ̃|/σ to read the columns
/// against (with the bound) and the runs whose covariance could not be factorized.
fn family_notes(s: &mut String, c: &crate::analysis::family::CaseFamily, bound: bool) {
    if bound {
        let _ = writeln!(
            s,
            "  |θ̃|/σ of an efficient unbiased estimator: median {:.3}, mean {:.3} (σ the bound; \
             σp the posterior bound with the case's prior, (F + P(0)⁻¹)⁻¹)",
            crate::analysis::family::EFFICIENT_MEDIAN,
            crate::analysis::family::EFFICIENT_MEAN
        );
    }
    if !c.factorization_failed.is_empty() {
        let _ = writeln!(
            s,
            "  covariance factorization failed at some step in {} runs (drone, seed): {:?}",
            c.factorization_failed.len(),
            c.factorization_failed
        );
    }
    if !c.covariance_reset.is_empty() {
        let _ = writeln!(
            s,
            "  covariance reset in {} runs ((drone, seed), resets): {:?}",
            c.covariance_reset.len(),
            c.covariance_reset
        );
    }
    if !c.stability_projected.is_empty() {
        let _ = writeln!(
            s,
            "  stability projection acted in {} runs ((drone, seed), steps): {:?}",
            c.stability_projected.len(),
            c.stability_projected
        );
    }
}
