//! Checks shared by the integration tests.
#![allow(dead_code)]

use cloe_drone::model::quadcopter::{N, P, Theta};

/// Asserts that `sens` (S = ∂w/∂Θ̂, 6×9 row-major) equals central differences of `output`
/// (the model output w after the run, as a function of Θ̂(0)) at `theta0`, each θ_p stepped
/// by 1e-5·max(|θ_p|, 0.1). Compared as the effect of a relative change of each θ_p (S_ip·|θ_p|,
/// the columns' natural scale), to 1e-6 of the row's largest: an unexcited column is checked
/// against the excited ones, not its own rounding. `what` names the case in a failure.
pub fn assert_sensitivity_matches(
    sens: &[f64],
    theta0: Theta,
    output: impl Fn(Theta) -> [f64; N],
    what: &str,
) {
    let fd: Vec<[f64; N]> = (0..P)
        .map(|p| {
            let d = 1e-5 * theta0[p].abs().max(0.1);
            let (mut up, mut down) = (theta0, theta0);
            up[p] += d;
            down[p] -= d;
            let (wu, wl) = (output(up), output(down));
            core::array::from_fn(|i| (wu[i] - wl[i]) / (2.0 * d))
        })
        .collect();
    let mag = |p: usize| theta0[p].abs().max(0.1);
    for i in 0..N {
        let scale = (0..P).fold(1e-12_f64, |m, p| m.max((fd[p][i] * mag(p)).abs()));
        for p in 0..P {
            let got = sens[i * P + p];
            assert!(
                ((got - fd[p][i]) * mag(p)).abs() <= 1e-6 * scale,
                "{what}: ∂w{i}/∂θ{}: S {got:.9e}, central difference {:.9e} (row scale {scale:.3e})",
                p + 1,
                fd[p][i]
            );
        }
    }
}
