//! The batch refine (`--refine`): it recovers the truth from noise-free data, its normal
//! matrix is the residuals' Gauss–Newton matrix, its refined errors are those of an efficient
//! estimator, it is deterministic, and bad input gives a note or an error, not a panic.
#![allow(clippy::needless_range_loop)]

use cloe_drone::analysis::crlb::CramerRaoBound;
use cloe_drone::analysis::refine::{
    Measurements, Problem, Q, RefineSettings, Refined, refine_case,
};
use cloe_drone::analysis::report::BoundColumns;
use cloe_drone::estimator::CaseConfig;
use cloe_drone::model::quadcopter::{P, Theta};
use cloe_drone::scenario::{InitialEstimate, Scenario};
use cloe_drone::{Report, Simulation};

/// The `robust` preset over `horizon` s with only case `case` enabled.
fn robust(case: u8, horizon: f64) -> Scenario {
    let mut s = Scenario::robust().only_case(case);
    s.horizon = horizon;
    s
}

/// Case `case`'s settings in the run's effective scenario.
fn config(meas: &Measurements, case: u8) -> &dyn CaseConfig {
    meas.scenario()
        .cases
        .all()
        .into_iter()
        .find(|c| c.info().number == case)
        .unwrap()
}

/// Noise-free data, the prior's mean at the truth (so J's minimum, 0, is at the truth): from
/// a start 1–3 % off on every parameter but the held g, Cases 1 and 2 refine back to the true
/// Θ within 10⁻⁶ relative (θ8 = 0: absolute), their initial state too, and the refined
/// model's trajectory is the drone's (RMS against the truth below 10⁻⁷, where the start's is
/// a thousand times larger).
#[test]
fn noise_free_data_refine_back_to_the_truth() {
    let mut s = robust(1, 20.0);
    s.cases.admittance.enabled = true;
    s.noise.position_mean_abs = [0.0; 6];
    s.noise.velocity_mean_abs = [0.0; 6];
    s.initial_estimate = InitialEstimate::Physical(cloe_drone::analysis::family::paper_drone());
    let meas = Measurements::fly(&s).unwrap();
    let truth = meas.scenario().theta_true();
    let start: Theta = core::array::from_fn(|k| {
        if k == 8 {
            truth[k]
        } else {
            truth[k] * (1.0 + 0.01 * (1 + k % 3) as f64) + if truth[k] == 0.0 { 0.01 } else { 0.0 }
        }
    });
    let settings = RefineSettings {
        step_tol: 1e-9,
        max_iterations: 20,
        ..RefineSettings::default()
    };
    for case in [1, 2] {
        let r = refine_case(&meas, config(&meas, case), &start, &settings);
        assert!(r.converged, "case {case}: {r:?}");
        for k in 0..P {
            let err = (r.theta_hat[k] - truth[k]).abs() / truth[k].abs().max(1.0);
            assert!(
                err < 1e-6,
                "case {case} θ{}: {} vs {}",
                k + 1,
                r.theta_hat[k],
                truth[k]
            );
        }
        let z0 = r.initial_state.unwrap();
        let want = [s.initial_state.q, s.initial_state.qdot].concat();
        for i in 0..12 {
            assert!(
                (z0[i] - want[i]).abs() < 1e-6,
                "case {case} z0[{i}] = {}",
                z0[i]
            );
        }
        assert!(r.cost_after.unwrap() < 1e-6 * r.cost_before.unwrap());
        // The smoothed trajectory (the refined model's) is the true one; the start's is not.
        let rms = r.rms_error_vs_truth.unwrap();
        assert!(rms.iter().all(|&e| e < 1e-7), "case {case}: {rms:?}");
        let pb = Problem::new(&meas, config(&meas, case), 0.0, 20.0).unwrap();
        let off = pb.rms_error_vs_truth(&pb.params(&start)).unwrap();
        assert!(off[2] > 1e3 * rms[2].max(1e-12), "case {case}: {off:?}");
    }
}

/// JᵀJ and Jᵀe of a pass against central differences of the residuals r = (y − w)/σ over
/// Θ and the initial state (JᵀJ = Σ ∂r/∂x ∂r/∂xᵀ, Jᵀe = −Σ ∂r/∂x r), for a case measuring
/// q and q̇ and one measuring q, on a short noisy run with the initial state's sensitivity
/// kept over the whole run (so that no column is dropped).
#[test]
fn the_normal_equations_match_central_differences_of_the_residuals() {
    for case in [1u8, 2] {
        let s = robust(case, 2.0);
        let meas = Measurements::fly(&s).unwrap();
        let pb = Problem::new(&meas, config(&meas, case), 0.0, 3.0).unwrap();
        let theta0 = meas.scenario().theta0();
        let x = pb.params(&core::array::from_fn(|k| theta0[k] * 1.05));
        let pass = pb.pass(&x).unwrap();
        let r0 = pb.residuals(&x).unwrap();
        let cost: f64 = r0.iter().map(|v| v * v).sum();
        assert!((cost - pass.cost_data).abs() <= 1e-9 * cost);
        let d: Vec<Vec<f64>> = (0..Q)
            .map(|a| {
                let h = 1e-4 * x[a].abs().max(1.0);
                let (mut xp, mut xm) = (x, x);
                xp[a] += h;
                xm[a] -= h;
                let (rp, rm) = (pb.residuals(&xp).unwrap(), pb.residuals(&xm).unwrap());
                rp.iter()
                    .zip(&rm)
                    .map(|(p, m)| (p - m) / (2.0 * h))
                    .collect()
            })
            .collect();
        for a in 0..Q {
            let jte: f64 = -d[a].iter().zip(&r0).map(|(p, r)| p * r).sum::<f64>();
            let scale = (pass.jtj[a][a] * cost).sqrt();
            assert!(
                (jte - pass.jte[a]).abs() <= 1e-3 * scale,
                "case {case} Jᵀe[{a}] {} vs {jte}",
                pass.jte[a]
            );
            for b in 0..Q {
                let v: f64 = d[a].iter().zip(&d[b]).map(|(p, q)| p * q).sum();
                let scale = (pass.jtj[a][a] * pass.jtj[b][b]).sqrt();
                assert!(
                    (v - pass.jtj[a][b]).abs() <= 1e-3 * scale,
                    "case {case} JᵀJ[{a}][{b}] {} vs {v}",
                    pass.jtj[a][b]
                );
            }
        }
    }
}

/// The run, its report with the bound, and its refine.
fn run_refined(s: &Scenario, bound: &CramerRaoBound) -> Report {
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    let mut r = Report::of(&sim);
    r.add_crlb(bound);
    r.add_refined(
        &Measurements::fly(s).unwrap(),
        Some(bound),
        &RefineSettings::default(),
    );
    r
}

/// An efficient estimator's errors are N(0, σ²) with σ the bound: over 4 seeds of Case 2 on
/// the `robust` flight, the refined z_k = (θ̂_k − θ_k)/σ_k of every parameter whose bound is
/// below 5 % (θ1…θ3: 12 values) must have a mean square within the χ² spread — below 3.3,
/// the 0.999 quantile of χ²(8)/8, allowing for correlation between a run's parameters (fewer
/// effective degrees of freedom than 12) — and above 0.1 (the 0.001 quantile of χ²(12)/12 is
/// 0.23; an estimator that knew the truth would give 0); the recursive estimates' mean square
/// is larger. And the refine's own σ (from its final normal matrix, the prior and the
/// initial position included) is the bound's to within [0.8, 1.25]: the prior can only shrink
/// it; the fitted initial position widens it (the bound knows the initial state: measured
/// ×1.085 on θ2), and the normal matrix is taken at θ̂, not at Θ (θ3 2.4 σ = 6 % off, where
/// the attitude sensitivities differ by as much: measured ×1.15).
#[test]
fn refined_errors_are_those_of_an_efficient_estimator() {
    let base = robust(2, 60.0);
    let bound = CramerRaoBound::of(&base).unwrap();
    let (mut refined, mut recursive, mut n) = (0.0, 0.0, 0);
    for seed in 1..=4 {
        let mut s = base.clone();
        s.seed = seed;
        let r = run_refined(&s, &bound);
        let c = &r.cases[0];
        let f = c.refined.as_ref().unwrap();
        assert!(f.converged, "seed {seed}: {f:?}");
        let b = BoundColumns::of(&bound, 2, &c.theta_true, &f.theta_hat, &c.held);
        let sigma = bound.for_case_given(false, &c.held).sigma;
        for k in 0..P {
            let (Some(pct), Some(sk)) = (b.crlb_pct[k], sigma[k]) else {
                continue;
            };
            if pct >= 5.0 {
                continue;
            }
            let z = (f.theta_hat[k] - c.theta_true[k]) / sk;
            let zr = (c.theta_hat[k] - c.theta_true[k]) / sk;
            refined += z * z;
            recursive += zr * zr;
            n += 1;
            let ratio = f.sd[k].unwrap() / sk;
            assert!(
                (0.8..1.25).contains(&ratio),
                "seed {seed} θ{}: sd/σ = {ratio}",
                k + 1
            );
        }
    }
    assert!(n >= 12, "{n} determined parameters");
    let (ms, msr) = (refined / n as f64, recursive / n as f64);
    assert!(
        (0.1..3.3).contains(&ms),
        "refined mean z² = {ms} (recursive {msr})"
    );
    assert!(ms < msr, "refined mean z² = {ms}, recursive {msr}");
}

/// The same run refined twice gives the same bits, from measurements flown twice.
#[test]
fn the_refine_is_deterministic() {
    let s = robust(1, 3.0);
    let start = s.effective().theta0();
    let once = || -> Refined {
        let meas = Measurements::fly(&s).unwrap();
        refine_case(&meas, config(&meas, 1), &start, &RefineSettings::default())
    };
    let (a, b) = (once(), once());
    assert_eq!(a.theta_hat.map(f64::to_bits), b.theta_hat.map(f64::to_bits));
    assert_eq!(
        a.cost_after.map(f64::to_bits),
        b.cost_after.map(f64::to_bits)
    );
    assert_eq!(a, b);
}

/// Bad or degenerate input: an invalid scenario is an error; a case without a Gauss–Newton
/// law, a non-finite start, a start whose model leaves RK4's stability region, a negative or
/// too long skip each give an unrefined record with a note — never a panic, never a NaN cost.
#[test]
fn bad_input_gives_an_error_or_a_note() {
    let mut bad = robust(1, 3.0);
    bad.dt = -1.0;
    assert!(Measurements::fly(&bad).is_err());
    // Beyond the record's budget (3.6 million samples): an error naming the horizon, before
    // anything is flown.
    let mut long = robust(1, 3600.0);
    long.dt = 1e-3;
    let e = Measurements::fly(&long).unwrap_err();
    assert_eq!(e.field, "horizon", "{e}");

    let paper = {
        let mut s = Scenario::paper().only_case(1);
        s.horizon = 2.0;
        s
    };
    let meas = Measurements::fly(&paper).unwrap();
    let r = refine_case(
        &meas,
        config(&meas, 1),
        &paper.theta0(),
        &RefineSettings::default(),
    );
    assert!(
        !r.converged && r.note.as_ref().unwrap().contains("Gauss–Newton"),
        "{r:?}"
    );

    let s = robust(1, 2.0);
    let meas = Measurements::fly(&s).unwrap();
    let theta0 = meas.scenario().theta0();
    let check = |start: Theta, settings: RefineSettings, want: &str| {
        let r = refine_case(&meas, config(&meas, 1), &start, &settings);
        assert!(!r.converged, "{r:?}");
        assert!(r.note.as_ref().unwrap().contains(want), "{r:?}");
        assert!(r.cost_after.is_none_or(f64::is_finite));
    };
    let mut nan = theta0;
    nan[2] = f64::NAN;
    check(nan, RefineSettings::default(), "diverges");
    let mut stiff = theta0;
    stiff[2] = 1e9;
    check(stiff, RefineSettings::default(), "diverges");
    let neg = RefineSettings {
        skip: -1.0,
        ..RefineSettings::default()
    };
    check(theta0, neg, "≥ 0");
    let long = RefineSettings {
        skip: 10.0,
        ..RefineSettings::default()
    };
    check(theta0, long, "no sample");
    // A start far off (θ3, θ4 ×3): the fit either converges or says why, never NaN.
    let mut far = theta0;
    far[2] *= 3.0;
    far[3] *= 3.0;
    let r = refine_case(&meas, config(&meas, 1), &far, &RefineSettings::default());
    assert!(r.theta_hat.iter().all(|v| v.is_finite()), "{r:?}");
    assert!(r.cost_after.unwrap() <= r.cost_before.unwrap());
}

/// A law that estimates g (θ9 with a prior σ, not held) has it fitted with its prior, with a
/// σ; one that holds it keeps it at the prior, with none.
#[test]
fn an_estimated_g_is_fitted_and_a_held_one_is_not() {
    for (sd_g, held) in [(0.003, false), (0.0, true)] {
        let mut s = robust(1, 3.0);
        s.cases
            .physics
            .law
            .gauss_newton
            .as_mut()
            .unwrap()
            .prior_sd_g = Some(sd_g);
        let meas = Measurements::fly(&s).unwrap();
        let start = meas.scenario().theta0();
        let mut off = start;
        off[8] *= 1.001;
        let r = refine_case(&meas, config(&meas, 1), &off, &RefineSettings::default());
        assert_eq!(r.sd[8].is_none(), held, "{r:?}");
        if held {
            assert_eq!(r.theta_hat[8], off[8]);
        } else {
            assert!(
                r.theta_hat[8] != off[8] && r.theta_hat[8].is_finite(),
                "{r:?}"
            );
        }
    }
}

/// A small family with the refine: each CLOE case's statistics gain `refined` in the JSON,
/// with the recursive pass's statistics (per parameter) and the fits' convergence.
#[test]
fn a_family_with_the_refine_reports_refined_statistics_per_case() {
    let mut base = Scenario::robust();
    base.horizon = 4.0;
    let members = cloe_drone::analysis::family::draw(2, 1);
    let (fam, refined, _) = cloe_drone::analysis::refine_family::run(
        &base,
        &members,
        &[1],
        2,
        true,
        &RefineSettings::default(),
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(refined.len(), 3);
    let doc = cloe_drone::analysis::refine_family::document(&fam, &refined);
    for (c, r) in doc["cases"].as_array().unwrap().iter().zip(&refined) {
        let f = &c["refined"];
        assert_eq!(f["theta_err_pct"].as_array().unwrap().len(), P);
        assert_eq!(f["efficiency_determined"].as_array().unwrap().len(), P);
        assert_eq!(f["refined"].as_u64().unwrap() as usize, r.refined);
        assert_eq!(c["case"], r.case);
    }
}

/// J without the sensitivities equals the pass's J bit for bit; Cases 2 and 3 pose the same
/// batch problem and share one fit, started at whichever recursive Θ̂ has the lower J, while
/// Case 1 (it also measures q̇) fits alone from its own.
#[test]
fn cases_posing_the_same_problem_share_one_fit() {
    use cloe_drone::analysis::refine::refine_cases;
    let mut s = robust(1, 10.0);
    s.cases.admittance.enabled = true;
    s.cases.nested.enabled = true;
    let meas = Measurements::fly(&s).unwrap();
    let settings = RefineSettings::default();
    let pb = |case| Problem::new(&meas, config(&meas, case), 0.0, 20.0).unwrap();
    let (p1, p2, p3) = (pb(1), pb(2), pb(3));
    assert!(p2.same_as(&p3) && p3.same_as(&p2));
    assert!(!p1.same_as(&p2));
    let truth = meas.scenario().theta_true();
    let x = p2.params(&truth.map(|v| v * 1.001));
    let pass = p2.pass(&x).unwrap();
    assert_eq!(
        p2.cost(&x).unwrap().to_bits(),
        (pass.cost_data + p2.prior_cost(&x)).to_bits()
    );
    // Two starts for the shared problem: Case 3's the better one.
    let (good, poor) = (truth.map(|v| v * 1.0001), truth.map(|v| v * 1.01));
    let cases = [
        (config(&meas, 1), good),
        (config(&meas, 2), poor),
        (config(&meas, 3), good),
    ];
    let r = refine_cases(&meas, &cases, &settings);
    assert_eq!(r[0].start_case, Some(1));
    assert_eq!(r[1], r[2]);
    assert_eq!(r[1].start_case, Some(3));
    // The shared fit is Case 3's own fit from its start.
    let alone =
        cloe_drone::analysis::refine::refine_case(&meas, config(&meas, 3), &good, &settings);
    assert_eq!(alone, r[2]);
    assert!(r[1].converged);
}

/// The refined model's verdict (`Refined::diagnostics`, the run's own adequacy test on the
/// refined model's output error): on noisy data of a drone inside the model class the refined
/// model is adequate (its error white and at the noise level), and the same model with 1/m
/// 2 % off is not.
#[test]
fn the_refined_verdict_tells_the_fit_from_a_model_that_is_off() {
    let s = robust(2, 40.0);
    let meas = Measurements::fly(&s).unwrap();
    let truth = meas.scenario().theta_true();
    let start: Theta = core::array::from_fn(|k| truth[k] * if k == 8 { 1.0 } else { 1.01 });
    let r = refine_case(&meas, config(&meas, 2), &start, &RefineSettings::default());
    let d = r.diagnostics.as_ref().unwrap();
    assert!(d.adequate, "{d:?}");
    assert!(d.window[0] >= 20.0 && d.samples > 900, "{d:?}");
    let pb = Problem::new(&meas, config(&meas, 2), 0.0, 20.0).unwrap();
    let mut x = pb.params(&r.theta_hat);
    x[P..].copy_from_slice(&r.initial_state.unwrap());
    assert!(pb.diagnostics(&x).unwrap().adequate);
    x[0] *= 1.02;
    let off = pb.diagnostics(&x).unwrap();
    assert!(!off.adequate, "{off:?}");
}
