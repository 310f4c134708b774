//! Whether a case's model explains the data: its output error e = y − w (measured minus model
//! output, per coordinate) over the run's second half, the part past the initial transient.
//! If the model class is right and Θ̂ has converged, e is the sensor noise: white, and at the
//! noise level the estimators are told (`noise.assumed_scale` × the true σ). A world the model
//! does not have (wind, drag, lag, bias) leaves a coloured part in e, and a wrong noise level a
//! level away from 1. Two statistics per coordinate:
//!
//! - the **level** RMS(e)/σ (not centred: a bias counts), flagged above [`LEVEL_LIMIT`];
//! - the **Ljung–Box** statistic Q = n(n + 2) Σ_{k=1..L} ρ_k²/(n − k) of the centred e over
//!   [`LAGS`] lags, χ²(L) for white noise, flagged above its 0.999 quantile [`WHITE_LIMIT`]
//!   (six coordinates tested: a false flag in about 0.6 % of adequate runs).
//!
//! The samples are the recorded history's (every `record_every` steps): the noise is drawn
//! anew at every step, so the recorded samples' noise is white as well.

use crate::model::quadcopter::{COORD_NAMES, N};
use serde::Serialize;

/// Lags of the Ljung–Box statistic.
pub const LAGS: usize = 20;

/// The 0.999 quantile of χ² with [`LAGS`] = 20 degrees of freedom.
pub const WHITE_LIMIT: f64 = 45.315;

/// Largest RMS(e)/σ of an adequate model: 20 % above the noise level (with n ≥ 100 samples
/// the level's own spread is under 7 %).
pub const LEVEL_LIMIT: f64 = 1.2;

/// Fewest samples for a verdict.
pub const MIN_SAMPLES: usize = 100;

/// One coordinate's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CoordinateDiagnostic {
    /// Coordinate name (x, y, z, phi, theta, psi).
    pub name: &'static str,
    /// RMS(e)/σ over the window (1 for the noise alone).
    pub level: f64,
    /// The mean of e in units of σ (a sensor bias shows here).
    pub mean: f64,
    /// The Ljung–Box statistic of e over [`LAGS`] lags (χ²(20) for white noise, mean 20).
    pub ljung_box: f64,
    /// Whether the level and the whiteness both pass.
    pub adequate: bool,
}

/// A case's verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnostics {
    /// True if every coordinate's output error is white and at the noise level.
    pub adequate: bool,
    /// The window's first and last sample times (s).
    pub window: [f64; 2],
    /// Samples in the window.
    pub samples: usize,
    /// Per coordinate, in q's order.
    pub coordinates: Vec<CoordinateDiagnostic>,
    /// One sentence for the report and the page.
    pub summary: String,
}

/// Q of the centred series `e` over `lags` lags (0 if `e` is constant).
pub fn ljung_box(e: &[f64], lags: usize) -> f64 {
    let n = e.len();
    let mean = e.iter().sum::<f64>() / n as f64;
    let c0: f64 = e.iter().map(|v| (v - mean) * (v - mean)).sum();
    if c0 == 0.0 {
        return 0.0;
    }
    let mut q = 0.0;
    for k in 1..=lags.min(n.saturating_sub(1)) {
        let ck: f64 = (0..n - k).map(|j| (e[j] - mean) * (e[j + k] - mean)).sum();
        let rho = ck / c0;
        q += rho * rho / (n - k) as f64;
    }
    n as f64 * (n as f64 + 2.0) * q
}

/// The verdict on the output errors `e[i]` (one series per coordinate, the window's samples,
/// times `t`) against the noise σ `sigma[i]` the estimators assume; `None` with fewer than
/// [`MIN_SAMPLES`] samples or a coordinate without noise (nothing to compare with).
pub fn diagnose(t: &[f64], e: &[Vec<f64>; N], sigma: &[f64; N]) -> Option<Diagnostics> {
    let n = t.len();
    if n < MIN_SAMPLES || sigma.iter().any(|&s| s <= 0.0) || e.iter().any(|x| x.len() != n) {
        return None;
    }
    let coordinates: Vec<CoordinateDiagnostic> = (0..N)
        .map(|i| {
            let rms = (e[i].iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            let level = rms / sigma[i];
            let ljung_box = ljung_box(&e[i], LAGS);
            CoordinateDiagnostic {
                name: COORD_NAMES[i],
                level,
                mean: e[i].iter().sum::<f64>() / n as f64 / sigma[i],
                ljung_box,
                adequate: level <= LEVEL_LIMIT && ljung_box <= WHITE_LIMIT,
            }
        })
        .collect();
    let adequate = coordinates.iter().all(|c| c.adequate);
    Some(Diagnostics {
        adequate,
        window: [t[0], t[n - 1]],
        samples: n,
        summary: summary(&coordinates),
        coordinates,
    })
}

impl Diagnostics {
    /// The verdict of a model corrected by its own measurements (Case 1's disturbance
    /// observer): its output error is the observer's filtered noise even where the model is
    /// right, so neither test applies, and Θ̂'s stated σ, which takes the error as white, is
    /// optimistic. Flagged, the per-coordinate figures kept.
    pub fn corrected_by_measurements(&mut self) {
        self.adequate = false;
        self.summary = "not assessed: the model is corrected by its measurements (the disturbance \
             observer), so its output error is not white even where Θ̂ is right and Θ̂'s \
             stated σ is optimistic"
            .into();
    }
}

/// "model adequate", or which coordinates' errors are coloured or above the noise.
fn summary(cs: &[CoordinateDiagnostic]) -> String {
    let names = |f: &dyn Fn(&CoordinateDiagnostic) -> bool| {
        cs.iter()
            .filter(|c| f(c))
            .map(|c| c.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let coloured = names(&|c| c.ljung_box > WHITE_LIMIT);
    let loud = names(&|c| c.level > LEVEL_LIMIT);
    const WHY: &str = "the model with this Θ̂ does not explain the data (Θ̂ off, or the world outside the model class)";
    match (coloured.is_empty(), loud.is_empty()) {
        (true, true) => "model adequate: the output error is white and at the noise level".into(),
        (false, true) => format!("output error coloured on {coloured}: {WHY}"),
        (true, false) => format!(
            "output error above the noise on {loud}: Θ̂ off, a sensor bias, or more noise than assumed"
        ),
        (false, false) => {
            format!("output error coloured on {coloured} and above the noise on {loud}: {WHY}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::noise::Gaussian;

    fn white(n: usize, seed: u64, sd: f64) -> Vec<f64> {
        let mut g = Gaussian::new(seed);
        (0..n).map(|_| sd * g.sample()).collect()
    }

    /// For white noise Q is χ²(20): mean 20, variance 40. Over 400 series of 2 500 samples the
    /// mean of Q is within 4 % of 20 and Q exceeds the 0.999 quantile at most twice.
    #[test]
    fn white_noise_has_the_chi_square_statistic() {
        let qs: Vec<f64> = (0..400)
            .map(|s| ljung_box(&white(2500, s, 1.0), LAGS))
            .collect();
        let mean = qs.iter().sum::<f64>() / qs.len() as f64;
        assert!((mean / 20.0 - 1.0).abs() < 0.04, "mean Q {mean}");
        assert!(qs.iter().filter(|&&q| q > WHITE_LIMIT).count() <= 2);
    }

    /// An AR(1) series with a = 0.5 has ρ_k = 0.5^k: Q ≈ n·Σ 0.25^k ≈ n/3, far above the limit.
    #[test]
    fn a_coloured_series_is_flagged() {
        let mut x = 0.0;
        let noise = white(2500, 9, 1.0);
        let ar: Vec<f64> = noise
            .iter()
            .map(|v| {
                x = 0.5 * x + v;
                x
            })
            .collect();
        let q = ljung_box(&ar, LAGS);
        assert!((q / (2500.0 / 3.0) - 1.0).abs() < 0.15, "Q {q}");
    }

    #[test]
    fn the_verdict_names_what_fails() {
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.02).collect();
        let sigma = [0.1, 0.1, 0.1, 0.01, 0.01, 0.01];
        let mut e: [Vec<f64>; N] = core::array::from_fn(|i| white(1000, i as u64, sigma[i]));
        let d = diagnose(&t, &e, &sigma).unwrap();
        assert!(d.adequate, "{d:?}");
        assert!(d.summary.starts_with("model adequate"));
        // A bias of 1 σ on z: level √2, flagged above the noise (its centred whiteness intact).
        for v in e[2].iter_mut() {
            *v += 0.1;
        }
        // A slow sine on θ: coloured.
        for (k, v) in e[4].iter_mut().enumerate() {
            *v += 0.005 * libm::sin(k as f64 * 0.05);
        }
        let d = diagnose(&t, &e, &sigma).unwrap();
        assert!(!d.adequate);
        assert!(
            (d.coordinates[2].level - 2f64.sqrt()).abs() < 0.1
                && (d.coordinates[2].mean - 1.0).abs() < 0.1
        );
        assert_eq!(
            d.summary,
            "output error coloured on theta and above the noise on z: the model with this Θ̂ does \
             not explain the data (Θ̂ off, or the world outside the model class)"
        );
        assert!(
            diagnose(
                &t[..50],
                &core::array::from_fn(|i| e[i][..50].to_vec()),
                &sigma
            )
            .is_none()
        );
    }
}
