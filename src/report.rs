//! Metrics and reports: Table II (parameter estimates), Table III (mean absolute output
//! error), and what the paper does not report but a user needs: the error of the inferred
//! trajectory against the true, noise-free state and the noise attenuation ratio.

use crate::estimator::Divergence;
use crate::quadcopter::{COORD_NAMES, N, P, THETA_NAMES, THETA_PAPER, Theta};
use crate::simulation::Simulation;
use serde::Serialize;
use std::fmt::Write as _;

/// Table II of the paper: Θ̂ at the end of the run for Cases 1, 2, 3.
pub const PAPER_TABLE_II: [Theta; 3] = [
    [
        1.7884, 0.1779, 70.3938, 70.421, 16.9372, -2.2023, 3.7435, -0.003, 9.8254,
    ],
    [
        2.2918, -0.2201, 42.0474, 44.2255, 23.8476, 0.1437, 0.1191, -0.002, 12.6004,
    ],
    [
        2.2253, -0.1783, 41.1249, 115.7439, 8.0798, 0.1011, 0.0998, 0.087, 12.2338,
    ],
];

/// Table III of the paper: mean |e_i| for Cases 1, 2, 3.
pub const PAPER_TABLE_III: [[f64; N]; 3] = [
    [0.0995, 0.0996, 0.0050, 0.0051, 0.0050, 0.0050],
    [0.1376, 0.1137, 0.0050, 0.0303, 0.0175, 0.0050],
    [0.1340, 0.1091, 0.0050, 0.0280, 0.0195, 0.0053],
];

/// Names of the cases.
pub fn case_name(case: u8) -> &'static str {
    match case {
        1 => "physics",
        2 => "admittance",
        3 => "nested admittance",
        _ => "unknown",
    }
}

/// Parameter error as Table II prints it: relative in % where the truth is nonzero,
/// 100·|θ̂ − θ| where it is zero (θ8; the paper prints θ̂8 = −0.003 as 0.3).
pub fn theta_error_pct(truth: &Theta, est: &Theta) -> Theta {
    core::array::from_fn(|k| {
        let d = (est[k] - truth[k]).abs();
        if truth[k] != 0.0 {
            100.0 * d / truth[k].abs()
        } else {
            100.0 * d
        }
    })
}

/// Running sums over the samples of one case.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseMetrics {
    /// Number of samples.
    pub n: u64,
    /// Σ |y − w| (Table III).
    pub sum_abs_meas: [f64; N],
    /// Σ (w − q)².
    pub sum_sq_truth: [f64; N],
    /// Σ (y − q)² (the noise actually drawn).
    pub sum_sq_noise: [f64; N],
}

impl CaseMetrics {
    /// Adds one sample: true q, measured y, model output w.
    #[inline]
    pub fn add(&mut self, q: &[f64; N], y: &[f64; N], w: &[f64; N]) {
        self.n += 1;
        for i in 0..N {
            self.sum_abs_meas[i] += (y[i] - w[i]).abs();
            self.sum_sq_truth[i] += (w[i] - q[i]) * (w[i] - q[i]);
            self.sum_sq_noise[i] += (y[i] - q[i]) * (y[i] - q[i]);
        }
    }

    fn per_sample(&self, f: impl Fn(usize) -> f64) -> [f64; N] {
        let n = self.n.max(1) as f64;
        core::array::from_fn(|i| f(i) / n)
    }
}

/// Divergence details in a report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DivergenceReport {
    /// Time of detection (s).
    pub time: f64,
    /// What was found.
    pub reason: String,
}

/// Report of one case.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaseReport {
    /// 1, 2 or 3.
    pub case: u8,
    /// "physics", "admittance", "nested admittance".
    pub name: &'static str,
    /// Θ.
    pub theta_true: Theta,
    /// Θ̂ now.
    pub theta_hat: Theta,
    /// |Θ̃_k| in % (θ8: 100·absolute), as Table II.
    pub theta_err_pct: Theta,
    /// Table III: mean |y − w| per coordinate.
    pub mean_abs_error: [f64; N],
    /// RMS(w − q_true) per coordinate.
    pub rms_error_vs_truth: [f64; N],
    /// RMS(y − q_true): the noise that was drawn.
    pub rms_noise: [f64; N],
    /// RMS(w − q_true) / RMS(y − q_true); below 1 means the model attenuates the noise.
    /// `None` (JSON `null`) for a noise-free coordinate.
    pub noise_attenuation: [Option<f64>; N],
    /// Number of samples the metrics cover.
    pub samples: u64,
    /// True if the case was stopped.
    pub diverged: bool,
    /// Why and when, if stopped.
    pub divergence: Option<DivergenceReport>,
    /// Persistent-excitation monitor of the last completed window (`None` before the
    /// first window ends).
    pub excitation: Option<crate::monitor::ExcitationReport>,
}

impl CaseReport {
    /// Builds the report of one case.
    pub fn new(
        case: u8,
        truth: &Theta,
        est: &Theta,
        m: &CaseMetrics,
        divergence: Option<&Divergence>,
    ) -> Self {
        let rms_truth = m.per_sample(|i| m.sum_sq_truth[i]).map(f64::sqrt);
        let rms_noise = m.per_sample(|i| m.sum_sq_noise[i]).map(f64::sqrt);
        Self {
            case,
            name: case_name(case),
            theta_true: *truth,
            theta_hat: *est,
            theta_err_pct: theta_error_pct(truth, est),
            mean_abs_error: m.per_sample(|i| m.sum_abs_meas[i]),
            rms_error_vs_truth: rms_truth,
            rms_noise,
            noise_attenuation: core::array::from_fn(|i| {
                (rms_noise[i] > 0.0).then(|| rms_truth[i] / rms_noise[i])
            }),
            samples: m.n,
            diverged: divergence.is_some(),
            divergence: divergence.map(|d| DivergenceReport {
                time: d.time,
                reason: d.reason.clone(),
            }),
            excitation: None,
        }
    }
}

/// Report of a run at some instant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Time reached (s).
    pub time: f64,
    /// Final time of the run (s).
    pub horizon: f64,
    /// Whether the run is over.
    pub done: bool,
    /// True if the simulated drone itself diverged.
    pub plant_diverged: bool,
    /// Peak inputs and angles of the drone.
    pub peaks: Peaks,
    /// One entry per enabled case.
    pub cases: Vec<CaseReport>,
}

/// Peaks of the drone's flight so far (is the excitation plausible?).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Peaks {
    /// max |u| per input [F, τφ, τθ, τψ] (excitation included), sampled every step.
    pub input: [f64; 4],
    /// max |φ|, |θ|, |ψ| (degrees).
    pub angle_deg: [f64; 3],
}

/// JSON document of a run: the scenario and the report.
#[derive(Serialize)]
pub struct RunDocument<'a> {
    /// The scenario that produced it.
    pub scenario: &'a crate::scenario::Scenario,
    /// The report, its fields (`cases`, `peaks`, `time`, …) at the top level as the CLI's
    /// `--json` contract wants.
    #[serde(flatten)]
    pub report: &'a Report,
}

fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// Tables II and III as text, with the paper's values beside ours when `paper` is true
/// (meaningful only for the paper's scenario).
pub fn format_tables(report: &Report, paper: bool) -> String {
    let mut s = String::new();
    let cases = &report.cases;
    let _ = writeln!(
        s,
        "Table II: parameter estimates at t = {:.3} s{}",
        report.time,
        if paper {
            " (paper's value in brackets)"
        } else {
            ""
        }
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
        let _ = write!(
            s,
            "θ{:<2} {:<14} {:>9}",
            k + 1,
            THETA_NAMES[k],
            fmt_num(cases.first().map_or(THETA_PAPER[k], |c| c.theta_true[k]))
        );
        for c in cases {
            let idx = c.case as usize - 1;
            let (est, pct) = (c.theta_hat[k], c.theta_err_pct[k]);
            if paper {
                let pe = PAPER_TABLE_II[idx][k];
                let pp = theta_error_pct(&THETA_PAPER, &PAPER_TABLE_II[idx])[k];
                let _ = write!(
                    s,
                    " | {:>11} [{:>12}] {:>7} [{:>7}]",
                    fmt_num(est),
                    fmt_num(pe),
                    format!("{pct:.2}"),
                    format!("{pp:.2}")
                );
            } else {
                let _ = write!(s, " | {:>26} {:>17}", fmt_num(est), format!("{pct:.2}"));
            }
        }
        s.push('\n');
    }
    s.push('\n');
    let _ = writeln!(
        s,
        "Table III: mean |y − w| between measurements and model output{}",
        if paper {
            " (paper's value in brackets)"
        } else {
            ""
        }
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
            let idx = c.case as usize - 1;
            if paper {
                let _ = write!(
                    s,
                    " | {:>8.4} [{:>8.4}]",
                    c.mean_abs_error[i], PAPER_TABLE_III[idx][i]
                );
            } else {
                let _ = write!(s, " | {:>19.4}", c.mean_abs_error[i]);
            }
        }
        let _ = write!(s, " ||");
        for c in cases {
            let _ = write!(s, " {:>8.4}", c.rms_error_vs_truth[i]);
        }
        let _ = write!(
            s,
            "; {:>8.4}",
            cases.first().map_or(f64::NAN, |c| c.rms_noise[i])
        );
        s.push('\n');
    }
    s.push('\n');
    let _ = writeln!(
        s,
        "Noise attenuation RMS(w − q_true)/RMS(y − q_true) (< 1: the model is closer to the truth than the sensors):"
    );
    for c in cases {
        let _ = write!(s, "  Case {}:", c.case);
        for i in 0..N {
            match c.noise_attenuation[i] {
                Some(a) => {
                    let _ = write!(s, " {}={a:.3}", COORD_NAMES[i]);
                }
                None => {
                    let _ = write!(s, " {}=n/a (no noise)", COORD_NAMES[i]);
                }
            }
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "\nPersistent excitation of the update regressor (Lemma 1), last {} window: \
         effective e-folds Γ_k·S_kk·(1 − R²_k) per parameter (≥ {} = excited, *)",
        cases
            .iter()
            .find_map(|c| c.excitation.as_ref())
            .map_or("(none yet)".to_string(), |e| format!("{:.0} s", e.window)),
        crate::monitor::EXCITED_EFOLDS
    );
    for c in cases {
        let Some(e) = &c.excitation else { continue };
        let _ = write!(s, "  Case {} (t = {:.0} s):", c.case, e.t_end);
        for k in 0..P {
            let eff = e.gain_efolds[k] * e.independent[k];
            let _ = write!(
                s,
                " θ{}={}{}",
                k + 1,
                if (1e-3..1e4).contains(&eff) {
                    format!("{eff:.3}")
                } else {
                    format!("{eff:.1e}")
                },
                if e.excited[k] { "*" } else { "" }
            );
        }
        let _ = writeln!(
            s,
            "; cond(S normalized) = {}",
            e.condition.map_or("∞".to_string(), |c| format!("{c:.3e}"))
        );
    }
    for c in cases {
        if let Some(d) = &c.divergence {
            let _ = writeln!(
                s,
                "Case {} DIVERGED at t = {:.3} s and was stopped: {}",
                c.case, d.time, d.reason
            );
        }
    }
    let p = &report.peaks;
    let _ = writeln!(
        s,
        "\nDrone peaks: |F| {:.2}, |τφ| {:.2}, |τθ| {:.2}, |τψ| {:.2}; |φ| {:.1}°, |θ| {:.1}°, |ψ| {:.1}°",
        p.input[0],
        p.input[1],
        p.input[2],
        p.input[3],
        p.angle_deg[0],
        p.angle_deg[1],
        p.angle_deg[2]
    );
    if report.plant_diverged {
        let _ = writeln!(
            s,
            "The simulated drone itself diverged; the run was stopped."
        );
    }
    s
}

/// The decimated history as CSV: t, true q, measured q, then per case w, Θ̂ and the
/// Lyapunov function (V for Case 1, W for Cases 2/3, against the truth), and for Case 1
/// ‖E‖ and Theorem 1's practical bound μ1. A diverged
/// case's cells are empty after it stopped.
pub fn history_csv(sim: &Simulation) -> String {
    let h = sim.history();
    let cases: Vec<u8> = sim.cases().iter().map(|c| c.estimator.case()).collect();
    let mut s = String::from("t");
    for n in COORD_NAMES {
        let _ = write!(s, ",{n}_true");
    }
    for n in COORD_NAMES {
        let _ = write!(s, ",{n}_meas");
    }
    for c in &cases {
        for n in COORD_NAMES {
            let _ = write!(s, ",case{c}_w_{n}");
        }
        for k in 0..P {
            let _ = write!(s, ",case{c}_theta{}", k + 1);
        }
        let _ = write!(s, ",case{c}_lyapunov");
        if *c == 1 {
            let _ = write!(s, ",case1_E_norm,case1_mu1");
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
        for (ch, c) in h.cases.iter().zip(&cases) {
            let theory: &[&Vec<f64>] = if *c == 1 {
                &[&ch.error_norm, &ch.mu1]
            } else {
                &[]
            };
            for series in
                ch.w.iter()
                    .chain(ch.theta.iter())
                    .chain([&ch.lyapunov])
                    .chain(theory.iter().copied())
            {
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

/// A sweep as text: per case, |Θ̃_k| % and Table III as mean ± sd, worst value and seed.
pub fn format_sweep(sw: &crate::sweep::Sweep) -> String {
    let mut s = String::new();
    let (first, last) = (
        sw.seeds.first().copied().unwrap_or(0),
        sw.seeds.last().copied().unwrap_or(0),
    );
    let _ = writeln!(s, "Sweep over {} seeds ({first}…{last})", sw.seeds.len());
    for c in &sw.cases {
        let _ = writeln!(s, "\nCase {} ({})", c.case, case_name(c.case));
        if !c.diverged_seeds.is_empty() {
            let _ = writeln!(
                s,
                "  diverged for {} seeds: {:?} (left out below)",
                c.diverged_seeds.len(),
                c.diverged_seeds
            );
        }
        if c.diverged_seeds.len() == c.seeds {
            continue;
        }
        let _ = writeln!(
            s,
            "  {:<18} {:>20} {:>10} {:>6}",
            "parameter", "|err| % mean ± sd", "worst", "seed"
        );
        for (k, st) in c.theta_err_pct.iter().enumerate() {
            let _ = writeln!(
                s,
                "  θ{:<2} {:<14} {:>20} {:>10.2} {:>6}",
                k + 1,
                THETA_NAMES[k],
                format!("{:.2} ± {:.2}", st.mean, st.sd),
                st.max,
                st.worst_seed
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
                "  e{} {:<15} {:>20} {:>10.4} {:>22}",
                i + 1,
                COORD_NAMES[i],
                format!("{:.4} ± {:.4}", m.mean, m.sd),
                m.max,
                format!("{:.4} ± {:.4}", r.mean, r.sd)
            );
        }
    }
    s
}
