//! The batch refine's results as text (`cloe run --refine`, `cloe family --refine`).

use super::numbers::{fmt_fixed, fmt_num};
use crate::analysis::refine::Refined;
use crate::analysis::refine_family::RefinedFamily;
use crate::analysis::report::{CaseReport, Report};
use crate::model::quadcopter::{P, THETA_NAMES};
use std::fmt::Write as _;

/// The "Refined" table of a run: per refined case, Θ̂, |Θ̃| % and (with the bound) |Θ̃|/σ of
/// the batch fit, then its iterations, convergence and J before and after. Empty when no case
/// was refined.
pub fn format_refined(report: &Report) -> String {
    let cases: Vec<_> = report
        .cases
        .iter()
        .filter_map(|c| c.refined.as_ref().map(|r| (c, r)))
        .collect();
    let mut s = String::new();
    if cases.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "\nRefined: batch output-error fit over the whole run at full weight, from each case's \
         final Θ̂ (|θ̃|/σ: in units of the bound, with --crlb)"
    );
    let _ = write!(s, "{:<3} {:<14}", "k", "parameter");
    for (c, _) in &cases {
        let _ = write!(
            s,
            " | {:>11} {:>9} {:>7}",
            format!("Case {} θ̂", c.case),
            "|err| %",
            "|θ̃|/σ"
        );
    }
    s.push('\n');
    for k in 0..P {
        let _ = write!(s, "θ{:<2} {:<14}", k + 1, THETA_NAMES[k]);
        for (_, r) in &cases {
            let eff = r
                .efficiency
                .and_then(|e| e[k])
                .map_or("–".to_string(), |v| fmt_fixed(v, 2, 0));
            let _ = write!(
                s,
                " | {:>11} {:>9} {:>7}",
                fmt_num(r.theta_hat[k]),
                fmt_fixed(r.theta_err_pct[k], 3, 9),
                eff
            );
        }
        s.push('\n');
    }
    let cost = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.6e}"));
    for (c, r) in &cases {
        let _ = writeln!(
            s,
            "  Case {}: {} trial step{}, {}; J {} → {} over {} samples{}",
            c.case,
            r.iterations,
            if r.iterations == 1 { "" } else { "s" },
            if r.converged {
                "converged"
            } else {
                "not converged"
            },
            cost(r.cost_before),
            cost(r.cost_after),
            r.samples,
            r.note.as_ref().map_or(String::new(), |n| format!(" ({n})"))
        );
        fit_notes(&mut s, c, r);
    }
    s
}

/// Under a case's fit line: the shared fit, the smoothed trajectory's error and the refined
/// model's verdict, where there are.
fn fit_notes(s: &mut String, c: &CaseReport, r: &Refined) {
    if let Some(sc) = r.start_case.filter(|&n| n != c.case) {
        let _ = writeln!(
            s,
            "    the same batch problem as Case {sc}: one fit, from Case {sc}'s Θ̂ (lower J)"
        );
    }
    if let Some(rms) = r.rms_error_vs_truth {
        let list = |v: &[f64]| v.iter().map(|&x| fmt_num(x)).collect::<Vec<_>>().join(" ");
        let _ = writeln!(
            s,
            "    RMS(w − q_true) x y z φ θ ψ: smoothed (refined model) {} | recursive model {}",
            list(&rms),
            list(&c.rms_error_vs_truth)
        );
    }
    if let Some(d) = &r.diagnostics {
        let _ = writeln!(s, "    refined model: {}", d.summary);
    }
}

/// The refined statistics of a family, per case: the median and worst |Θ̃| % and (with the
/// bound) |Θ̃|/σ, overall and where σ < 5 %, and the fits' convergence.
pub fn format_refined_family(refined: &[RefinedFamily]) -> String {
    let mut s = String::new();
    let show = |v: Option<f64>| v.map_or("–".to_string(), |v| fmt_fixed(v, 2, 0));
    for r in refined {
        let _ = writeln!(
            s,
            "\nCase {} refined: {} of {} fits converged (trial steps median {}, most {}){}",
            r.case,
            r.converged,
            r.refined,
            r.iterations.0,
            r.iterations.1,
            if r.not_converged.is_empty() {
                String::new()
            } else {
                format!("; not converged (drone, seed): {:?}", r.not_converged)
            }
        );
        let _ = writeln!(
            s,
            "  {:<18} {:>10} {:>10} {:>12} {:>10} {:>13} {:>13}",
            "parameter",
            "median %",
            "worst %",
            "|θ̃|/σ med.",
            "worst",
            "med., σ < 5%",
            "worst, σ < 5%"
        );
        for k in 0..P {
            let st = &r.theta_err_pct[k];
            let e = r.efficiency.as_ref().map(|e| &e[k]);
            let d = r.efficiency_determined.as_ref().map(|e| &e[k]);
            let _ = writeln!(
                s,
                "  θ{:<2} {:<14} {:>10} {:>10} {:>12} {:>10} {:>13} {:>13}",
                k + 1,
                THETA_NAMES[k],
                show(st.median),
                show(st.worst),
                show(e.and_then(|e| e.median)),
                show(e.and_then(|e| e.worst)),
                show(d.and_then(|e| e.median)),
                show(d.and_then(|e| e.worst))
            );
        }
        let att: Vec<String> = r
            .noise_attenuation
            .iter()
            .map(|a| {
                let num = |v: Option<f64>| v.map_or("–".to_string(), fmt_num);
                format!("{}/{}", num(a.median), num(a.worst))
            })
            .collect();
        let _ = writeln!(
            s,
            "  smoothed trajectory RMS(w − q_true)/RMS(noise), median/worst, x y z φ θ ψ: {}",
            att.join("  ")
        );
        let _ = writeln!(
            s,
            "  refined models the diagnostics flag: {} of {}{}",
            r.flagged.len(),
            r.refined,
            if r.flagged.is_empty() {
                String::new()
            } else {
                format!(" (drone, seed): {:?}", r.flagged)
            }
        );
    }
    s
}
