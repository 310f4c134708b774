//! Classical fixed-step fourth-order Runge–Kutta on fixed-size states.
//!
//! The joint system (plant → estimators) is a cascade: the plant does not depend on the
//! estimators. One RK4 step of the joint state is therefore exactly the plant's RK4 step
//! followed by each estimator's RK4 step evaluated at the plant's four *stage* states; the
//! closure receives the stage index so that callers can pair the stages. No allocation.

/// RK4's stability limit on the negative real axis (h·λ): beyond it a decaying mode grows.
pub const RK4_REAL_LIMIT: f64 = 2.785;
/// The largest h·λ a scenario accepts for the drone's stiffest pole: RK4's stability limit
/// with a margin, so that the step still resolves the pole.
pub const MAX_DT_TIMES_LAMBDA: f64 = 2.0;

/// Time offset of each RK4 stage as a fraction of the step.
pub const STAGE_OFFSET: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
/// Index of each stage's distinct time (t, t + h/2, t + h) for sharing time-only inputs.
pub const STAGE_TIME: [usize; 4] = [0, 1, 1, 2];

/// One RK4 step of `ẏ = f(stage, y)` of size `h`, in place.
///
/// `f(k, y_k, dy)` must write the derivative at stage `k` (time `t + STAGE_OFFSET[k]·h`) and
/// stage state `y_k` into `dy`.
#[inline]
pub fn rk4_step<const M: usize>(
    y: &mut [f64; M],
    h: f64,
    mut f: impl FnMut(usize, &[f64; M], &mut [f64; M]),
) {
    // y_{n+1} = y + h/6·(k1 + 2k2 + 2k3 + k4), accumulated stage by stage so that only three
    // work arrays are live (the stage input, the slope, the sum).
    let mut k = [0.0; M];
    let mut tmp = [0.0; M];
    let mut acc = *y;
    let (h2, h3, h6) = (0.5 * h, h / 3.0, h / 6.0);
    f(0, y, &mut k);
    for i in 0..M {
        acc[i] += h6 * k[i];
        tmp[i] = y[i] + h2 * k[i];
    }
    f(1, &tmp, &mut k);
    for i in 0..M {
        acc[i] += h3 * k[i];
        tmp[i] = y[i] + h2 * k[i];
    }
    f(2, &tmp, &mut k);
    for i in 0..M {
        acc[i] += h3 * k[i];
        tmp[i] = y[i] + h * k[i];
    }
    f(3, &tmp, &mut k);
    for i in 0..M {
        y[i] = acc[i] + h6 * k[i];
    }
}

// Reference values in tests may use the platform's math library.
#[cfg(test)]
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    /// ẏ = [y2, −y1 + sin(2t)·0 ...]: a damped, forced oscillator with closed-form solution:
    /// ẍ + x = cos(2t), x(0) = 1, ẋ(0) = 0  ⇒  x = (4/3)cos t − (1/3)cos 2t.
    fn solve(h: f64, t_end: f64) -> f64 {
        let n = (t_end / h).round() as usize;
        let mut y = [1.0, 0.0];
        for s in 0..n {
            let t0 = s as f64 * h;
            rk4_step(&mut y, h, |k, y, dy| {
                let t = t0 + STAGE_OFFSET[k] * h;
                dy[0] = y[1];
                dy[1] = -y[0] + (2.0 * t).cos();
            });
        }
        y[0]
    }

    #[test]
    fn observed_order_is_four() {
        let t_end: f64 = 5.0;
        let exact = 4.0 / 3.0 * t_end.cos() - (2.0 * t_end).cos() / 3.0;
        let hs = [0.1, 0.05, 0.025, 0.0125];
        let errs: Vec<f64> = hs
            .iter()
            .map(|&h| (solve(h, t_end) - exact).abs())
            .collect();
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (order - 4.0).abs() < 0.2,
                "observed order {order}, errors {errs:?}"
            );
        }
    }
}
