//! A run's report as text (the CLI's `cloe run` and `cloe paper`), one function per table:
//! Tables II and III, the Cramér–Rao bound, attenuation, excitation, divergences, peaks.

use super::numbers::{fmt_fixed, fmt_num};
use crate::analysis::report::{CaseReport, Report};
use crate::estimator::case_info;
use crate::model::paper::PaperFigures;
use crate::model::quadcopter::{COORD_NAMES, N, P, THETA_NAMES, THETA_PAPER};
use crate::monitor::metrics::theta_error_pct;
use std::fmt::Write as _;

/// The paper's figures for a reported case, when they are to be shown.
fn paper_of(c: &CaseReport, paper: bool) -> Option<PaperFigures> {
    if paper {
        case_info(c.case).and_then(|i| i.paper)
    } else {
        None
    }
}

fn bracket_note(paper: bool) -> &'static str {
    if paper {
        " (paper's value in brackets)"
    } else {
        ""
    }
}

/// Tables II and III, the noise attenuation, the excitation monitor, divergences and the
/// drone's peaks as text; the paper's values beside ours (for the cases the paper covers)
/// when `paper` is true (meaningful only for the paper's scenario).
pub fn format_tables(report: &Report, paper: bool) -> String {
    let mut s = String::new();
    table2(&mut s, report, paper);
    disturbances(&mut s, report);
    crlb(&mut s, report);
    s.push('\n');
    table3(&mut s, report, paper);
    s.push('\n');
    attenuation(&mut s, report);
    adequacy(&mut s, report);
    forecasts(&mut s, report);
    excitation(&mut s, report);
    divergences(&mut s, report);
    peaks(&mut s, report);
    s
}

/// The nuisance parameters each case estimated beside Θ̂ (with `gauss_newton.disturbance`,
/// `gauss_newton.motor_lag` or `gauss_newton.latency`).
fn disturbances(s: &mut String, report: &Report) {
    for c in &report.cases {
        // The time constants (s), each with its stated σ, printed in ms.
        let times = [
            ("sensor latency", "δ", c.latency.map(|l| (l.value, l.sd))),
            ("motor lag", "τ", c.motor_lag.map(|l| (l.value, l.sd))),
        ];
        for (name, symbol, estimate) in times {
            let Some((value, sd)) = estimate else {
                continue;
            };
            let _ = writeln!(
                s,
                "Case {}: {name} estimated beside Θ̂ {symbol} = {} ± {} ms",
                c.case,
                fmt_num(1e3 * value),
                fmt_num(1e3 * sd)
            );
        }
        let Some(d) = &c.disturbance else { continue };
        let _ = writeln!(
            s,
            "Case {}: constant disturbance estimated beside Θ̂ d_x = {} ± {}, d_y = {} ± {} m/s²",
            c.case,
            fmt_num(d.value[0]),
            fmt_num(d.sd[0]),
            fmt_num(d.value[1]),
            fmt_num(d.sd[1])
        );
    }
}

/// Forecast errors per case and horizon (with `forecast.enabled`).
fn forecasts(s: &mut String, report: &Report) {
    if report.cases.iter().all(|c| c.forecast.is_none()) {
        return;
    }
    let _ = writeln!(
        s,
        "Forecasts: RMS of the position error ‖p̂ − p‖ (m) at each horizon [forecasts scored; \
         diverged], beside the same inferred state with the true Θ and the constant-velocity \
         extrapolation q_meas + H·q̇_meas:"
    );
    let m = |v: Option<f64>| v.map_or("–".to_string(), |v| fmt_fixed(v, 4, 0));
    for c in &report.cases {
        let Some(f) = &c.forecast else { continue };
        let _ = write!(s, "  Case {}:", c.case);
        for h in f {
            let _ = write!(
                s,
                " H={} s {} (true Θ {}, const. velocity {}) [{}; {}]",
                h.horizon_s,
                m(h.rms_position_m),
                m(h.rms_position_true_theta_m),
                m(h.rms_position_constant_velocity_m),
                h.forecasts,
                h.diverged
            );
        }
        s.push('\n');
    }
    s.push('\n');
}

/// Table II: Θ̂ and |Θ̃| % per case.
fn table2(s: &mut String, report: &Report, paper: bool) {
    let cases = &report.cases;
    let _ = writeln!(
        s,
        "Table II: parameter estimates at t = {:.3} s{}; Θ̂(0) = {}",
        report.time,
        bracket_note(paper),
        report.theta0
    );
    let _ = write!(s, "{:<3} {:<14} {:>9}", "k", "parameter", "true");
    for c in cases {
        let _ = write!(
            s,
            " | {:>26} {:>17}",
            format!("Case {} θ̂", c.case),
            "|err| %"
        );
    }
    s.push('\n');
    for k in 0..P {
        let truth = cases.first().map_or(THETA_PAPER[k], |c| c.theta_true[k]);
        let _ = write!(
            s,
            "θ{:<2} {:<14} {:>9}",
            k + 1,
            THETA_NAMES[k],
            fmt_num(truth)
        );
        for c in cases {
            table2_cell(s, c, k, paper);
        }
        s.push('\n');
    }
}

/// θ̂_k and |θ̃_k| % of one case, with the paper's values in brackets if shown.
fn table2_cell(s: &mut String, c: &CaseReport, k: usize, paper: bool) {
    let (est, pct) = (c.theta_hat[k], c.theta_err_pct[k]);
    match paper_of(c, paper) {
        Some(p) => {
            let pp = theta_error_pct(&THETA_PAPER, &p.table2)[k];
            let _ = write!(
                s,
                " | {:>11} [{:>12}] {:>7} [{:>7}]",
                fmt_num(est),
                fmt_num(p.table2[k]),
                fmt_fixed(pct, 2, 7),
                fmt_fixed(pp, 2, 7)
            );
        }
        None => {
            let _ = write!(s, " | {:>26} {:>17}", fmt_num(est), fmt_fixed(pct, 2, 17));
        }
    }
}

/// The Cramér–Rao bound and each estimate's error in units of it, if computed.
fn crlb(s: &mut String, report: &Report) {
    if report.cases.iter().all(|c| c.crlb_pct.is_none()) {
        return;
    }
    let _ = writeln!(
        s,
        "Cramér–Rao bound of the run (1 σ in % as Table II, for each case's sensors, given \
         what the case holds; – = not identifiable) and |θ̃_k|/σ_k:"
    );
    for c in &report.cases {
        let (Some(b), Some(e)) = (&c.crlb_pct, &c.efficiency) else {
            continue;
        };
        let _ = write!(s, "  Case {}:", c.case);
        for k in 0..P {
            match (b[k], e[k]) {
                _ if c.held[k] => {
                    let _ = write!(s, " θ{}=held", k + 1);
                }
                (Some(b), Some(e)) => {
                    let _ = write!(s, " θ{}={} ({}σ)", k + 1, fmt_num(b), fmt_fixed(e, 1, 0));
                }
                _ => {
                    let _ = write!(s, " θ{}=–", k + 1);
                }
            }
        }
        s.push('\n');
        posterior_line(s, c);
        stated_line(s, c);
    }
}

/// The 1-σ the case states for Θ̂ (its law's covariance), in % as Table II, and |θ̃_k| in
/// units of it, under its Cramér–Rao line, when it states one.
fn stated_line(s: &mut String, c: &crate::analysis::report::CaseReport) {
    let Some(sd) = &c.theta_sd else {
        return;
    };
    let _ = write!(s, "    stated by its law (√diag P):");
    for k in 0..P {
        if c.held[k] || sd[k] <= 0.0 {
            let _ = write!(s, " θ{}=held", k + 1);
            continue;
        }
        let pct = 100.0 * sd[k] / crate::monitor::metrics::table2_scale(c.theta_true[k]);
        let z = (c.theta_hat[k] - c.theta_true[k]).abs() / sd[k];
        let _ = write!(s, " θ{}={} ({}σ)", k + 1, fmt_num(pct), fmt_fixed(z, 1, 0));
    }
    s.push('\n');
}

/// A case's posterior (van Trees) bound with its prior, (F + P(0)⁻¹)⁻¹, under its
/// Cramér–Rao line, when it has a prior covariance.
fn posterior_line(s: &mut String, c: &crate::analysis::report::CaseReport) {
    let (Some(p), Some(e)) = (&c.posterior_pct, &c.efficiency_posterior) else {
        return;
    };
    let _ = write!(s, "    with its prior (posterior bound):");
    for k in 0..P {
        match (p[k], e[k]) {
            (Some(p), Some(e)) => {
                let _ = write!(s, " θ{}={} ({}σ)", k + 1, fmt_num(p), fmt_fixed(e, 1, 0));
            }
            _ => {
                let _ = write!(s, " θ{}=held", k + 1);
            }
        }
    }
    s.push('\n');
}

/// Table III: mean |y − w|, with the RMS against the truth and the noise drawn.
fn table3(s: &mut String, report: &Report, paper: bool) {
    let cases = &report.cases;
    let _ = writeln!(
        s,
        "Table III: mean |y − w| between measurements and model output{}",
        bracket_note(paper)
    );
    let _ = write!(s, "{:<8}", "e_i");
    for c in cases {
        let _ = write!(s, " | {:>19}", format!("Case {}", c.case));
    }
    let _ = write!(s, " || RMS(w − q_true) per case; RMS(y − q_true)");
    s.push('\n');
    for i in 0..N {
        let _ = write!(s, "e{} {:<5}", i + 1, COORD_NAMES[i]);
        for c in cases {
            match paper_of(c, paper) {
                Some(p) => {
                    let _ = write!(
                        s,
                        " | {} [{}]",
                        fmt_fixed(c.mean_abs_error[i], 4, 8),
                        fmt_fixed(p.table3[i], 4, 8)
                    );
                }
                None => {
                    let _ = write!(s, " | {}", fmt_fixed(c.mean_abs_error[i], 4, 19));
                }
            }
        }
        let _ = write!(s, " ||");
        for c in cases {
            let _ = write!(s, " {}", fmt_fixed(c.rms_error_vs_truth[i], 4, 8));
        }
        let noise = cases.first().map_or(f64::NAN, |c| c.rms_noise[i]);
        let _ = write!(s, "; {}", fmt_fixed(noise, 4, 8));
        s.push('\n');
    }
}

/// RMS(w − q_true)/RMS(y − q_true) per case and coordinate, over the whole run and then
/// over its second half (t ≥ horizon/2).
fn attenuation(s: &mut String, report: &Report) {
    let _ = writeln!(
        s,
        "Noise attenuation RMS(w − q_true)/RMS(y − q_true) (< 1: the model is closer to the truth than the sensors):"
    );
    for c in &report.cases {
        let _ = write!(s, "  Case {}:", c.case);
        for i in 0..N {
            match c.noise_attenuation[i] {
                Some(a) => {
                    let _ = write!(s, " {}={}", COORD_NAMES[i], fmt_fixed(a, 3, 0));
                }
                None => {
                    let _ = write!(s, " {}=n/a (no noise)", COORD_NAMES[i]);
                }
            }
        }
        s.push('\n');
    }
    let half = report.horizon / 2.0;
    let _ = writeln!(
        s,
        "  second half, samples at t ≥ {half} s (past the initial transient):"
    );
    for c in &report.cases {
        let _ = write!(s, "  Case {}:", c.case);
        if c.samples_late == 0 {
            let _ = writeln!(s, " no sample at t ≥ {half} s");
            continue;
        }
        for i in 0..N {
            match c.noise_attenuation_late[i] {
                Some(a) => {
                    let _ = write!(s, " {}={}", COORD_NAMES[i], fmt_fixed(a, 3, 0));
                }
                None => {
                    let _ = write!(s, " {}=n/a (no noise)", COORD_NAMES[i]);
                }
            }
        }
        s.push('\n');
    }
}

/// Per case, whether its model explains the data (the output error's level and whiteness
/// over the second half, [`crate::monitor::diagnostics`]), with the figures of each
/// coordinate that fails; nothing before the run is done.
fn adequacy(s: &mut String, report: &Report) {
    use crate::monitor::diagnostics::{LAGS, LEVEL_LIMIT, WHITE_LIMIT};
    if !report.cases.iter().any(|c| c.diagnostics.is_some()) {
        return;
    }
    let _ = writeln!(
        s,
        "Model adequacy, output error y − w at t ≥ {} s: RMS/σ (assumed noise, limit {LEVEL_LIMIT}) and Ljung–Box Q over {LAGS} lags (χ²(20) if white, limit {WHITE_LIMIT}):",
        report.horizon / 2.0
    );
    for c in &report.cases {
        let Some(d) = &c.diagnostics else {
            let why = if c.diverged {
                "diverged"
            } else {
                "too few samples"
            };
            let _ = writeln!(s, "  Case {}: no verdict ({why})", c.case);
            continue;
        };
        let _ = write!(s, "  Case {}: {}", c.case, d.summary);
        let failing: Vec<String> = d
            .coordinates
            .iter()
            .filter(|x| !x.adequate)
            .map(|x| {
                format!(
                    "{} RMS/σ {} Q {}",
                    x.name,
                    fmt_fixed(x.level, 2, 0),
                    fmt_fixed(x.ljung_box, 0, 0)
                )
            })
            .collect();
        if !failing.is_empty() {
            let _ = write!(s, " ({})", failing.join("; "));
        }
        s.push('\n');
    }
}

/// The persistent-excitation monitor's last window per case.
fn excitation(s: &mut String, report: &Report) {
    let cases = &report.cases;
    let window = cases
        .iter()
        .find_map(|c| c.excitation.as_ref())
        .map_or("(none yet)".to_string(), |e| format!("{:.0} s", e.window));
    let _ = writeln!(
        s,
        "\nPersistent excitation of the update regressor (Lemma 1), last {window} window: \
         effective e-folds Γ_k·S_kk·(1 − R²_k) per parameter (≥ {} = excited, *)",
        crate::monitor::theory::EXCITED_EFOLDS
    );
    for c in cases {
        let Some(e) = &c.excitation else { continue };
        let _ = write!(s, "  Case {} (t = {:.0} s):", c.case, e.t_end);
        for k in 0..P {
            let eff = e.gain_efolds[k] * e.independent[k];
            let shown = if (1e-3..1e4).contains(&eff) {
                format!("{eff:.3}")
            } else {
                format!("{eff:.1e}")
            };
            let _ = write!(
                s,
                " θ{}={shown}{}",
                k + 1,
                if e.excited[k] { "*" } else { "" }
            );
        }
        let cond = e.condition.map_or("∞".to_string(), |c| format!("{c:.3e}"));
        let _ = writeln!(s, "; cond(S normalized) = {cond}");
    }
}

/// One line per stopped case, one per case whose law reset its covariance, and one per case
/// whose stability projection acted.
fn divergences(s: &mut String, report: &Report) {
    for c in &report.cases {
        if let Some(d) = &c.divergence {
            let _ = writeln!(
                s,
                "Case {} DIVERGED at t = {:.3} s and was stopped: {}",
                c.case, d.time, d.reason
            );
        }
        if c.covariance_resets > 0 {
            let n = c.covariance_resets;
            let _ = writeln!(
                s,
                "Case {}: {n} covariance reset{} (a persistent output error taken for a change \
                 of the drone)",
                c.case,
                if n == 1 { "" } else { "s" }
            );
        }
        if c.stability_projections > 0 {
            let _ = writeln!(
                s,
                "Case {}: the stability projection held θ̂3…θ̂5 at its limits on {} steps (the \
                 model's attitude loop kept within RK4's range; θ̂ there is the limit, not an \
                 estimate)",
                c.case, c.stability_projections
            );
        }
        if let Some(t) = c.estimates_held_at {
            let _ = writeln!(
                s,
                "Case {}: estimates held from t = {t:.3} s (intent-change alarm: the model no \
                 longer flies the drone's reference)",
                c.case
            );
        }
    }
}

/// The drone's peak inputs and angles, and whether it diverged.
fn peaks(s: &mut String, report: &Report) {
    let p = &report.peaks;
    let _ = writeln!(
        s,
        "\nDrone peaks: |F| {}, |τφ| {}, |τθ| {}, |τψ| {}; |φ| {}°, |θ| {}°, |ψ| {}°",
        fmt_fixed(p.input[0], 2, 0),
        fmt_fixed(p.input[1], 2, 0),
        fmt_fixed(p.input[2], 2, 0),
        fmt_fixed(p.input[3], 2, 0),
        fmt_fixed(p.angle_deg[0], 1, 0),
        fmt_fixed(p.angle_deg[1], 1, 0),
        fmt_fixed(p.angle_deg[2], 1, 0)
    );
    if report.plant_diverged {
        let _ = writeln!(
            s,
            "The simulated drone itself diverged; the run was stopped."
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The report of a 10 ms run of the paper's scenario.
    fn short_report() -> Report {
        let mut s = crate::scenario::Scenario::paper();
        s.horizon = 0.01;
        let mut sim = crate::sim::simulation::Simulation::new(s).unwrap();
        sim.run_to_end();
        Report::of(&sim)
    }

    #[test]
    fn a_diverged_case_keeps_table_two_and_three_readable() {
        let plain = format_tables(&short_report(), false);
        let mut r = short_report();
        r.cases[0].theta_err_pct[0] = 1.5405714940005195e88;
        r.cases[0].mean_abs_error[0] = 5.196e85;
        r.cases[0].rms_error_vs_truth[0] = 3.0e120;
        r.cases[0].noise_attenuation[0] = Some(2.0e119);
        let text = format_tables(&r, false);
        assert!(text.lines().all(|l| l.chars().count() < 400), "{text}");
        let widths = |text: &str, start: &str| {
            text.lines()
                .find(|l| l.starts_with(start))
                .map(|l| l.chars().count())
                .unwrap()
        };
        // The rows keep their widths.
        assert_eq!(widths(&text, "θ1 "), widths(&plain, "θ1 "), "{text}");
        assert_eq!(widths(&text, "e1 "), widths(&plain, "e1 "), "{text}");
        assert!(text.contains("1.541e88"), "{text}");
        assert!(text.contains("5.196e85"), "{text}");
        assert!(text.contains("x=2.000e119"), "{text}");
    }
}
