//! Drones nobody tuned for: the family's draws, the adaptation of a scenario from the prior
//! only, a prior given as physical quantities, and a small family run.

use cloe_drone::analysis::family::{adapt, draw, paper_drone, run};
use cloe_drone::scenario::{InitialEstimate, PlantSpec, Scenario};

#[test]
fn draws_are_seeded_and_within_their_ranges() {
    let a = draw(200, 5);
    assert_eq!(a, draw(200, 5));
    assert_ne!(a, draw(200, 6));
    for m in &a {
        let d = &m.drone;
        assert!((0.3..=3.0).contains(&d.mass));
        assert!((0.05..=0.5).contains(&(d.drag / d.mass)));
        // A physical drone: Ixx = m·r², r the radius of gyration in [0.1, 0.2] m.
        let r = (d.ixx / d.mass).sqrt();
        assert!((0.1..=0.2).contains(&r), "radius of gyration {r}");
        assert!((0.8..=1.25).contains(&(d.iyy / d.ixx)));
        assert!((1.5..=2.5).contains(&(d.izz / d.ixx)));
        for (p, t) in [
            (m.prior.mass, d.mass),
            (m.prior.drag, d.drag),
            (m.prior.ixx, d.ixx),
            (m.prior.iyy, d.iyy),
            (m.prior.izz, d.izz),
        ] {
            assert!((0.5..=2.0).contains(&(p / t)), "prior factor {}", p / t);
        }
        // The local gravity is drawn over the Earth's range; the prior states the standard
        // gravity, never the drone's.
        assert!((9.780..=9.832).contains(&d.g), "g {}", d.g);
        assert_eq!(m.prior.g, 9.806_65);
    }
    // g is drawn, not fixed: both halves of its range occur.
    assert!(a.iter().any(|m| m.drone.g < 9.806) && a.iter().any(|m| m.drone.g > 9.806));
    // The radii of gyration cover both ends of their range.
    let r = |m: &cloe_drone::analysis::family::Member| (m.drone.ixx / m.drone.mass).sqrt();
    assert!(a.iter().any(|m| r(m) < 0.12) && a.iter().any(|m| r(m) > 0.18));
    // The draws cover their ranges (log-uniform mass: both decades).
    assert!(a.iter().any(|m| m.drone.mass < 0.6) && a.iter().any(|m| m.drone.mass > 1.5));
}

#[test]
fn adaptation_uses_the_prior_never_the_drone() {
    let base = Scenario::preset("nine").unwrap();
    let mut m = draw(1, 3).remove(0);
    let a = adapt(&base, &m);
    assert_eq!(a.plant.spec, PlantSpec::Physical(m.drone));
    assert_eq!(a.initial_estimate, InitialEstimate::Physical(m.prior));
    assert!(a.prior_adapted);
    let ea = a.effective();
    assert!(!ea.prior_adapted);
    assert_eq!(ea.effective(), ea, "effective is idempotent");
    // Another true drone behind the same prior: everything but the plant is the same.
    m.drone.mass *= 1.7;
    m.drone.ixx *= 0.6;
    let mut eb = adapt(&base, &m).effective();
    assert_ne!(ea.plant, eb.plant);
    eb.plant = ea.plant.clone();
    assert_eq!(ea, eb);
    // With the paper's drone as the prior, the excitation is the preset's; a lighter prior
    // scales the force, a prior with less inertia the torques.
    m.prior = paper_drone();
    let c = adapt(&base, &m).effective();
    for (x, y) in c
        .excitation
        .channels()
        .iter()
        .zip(base.excitation.channels())
    {
        for (s, t) in x.iter().zip(y.iter()) {
            assert!((s.amplitude - t.amplitude).abs() <= 1e-12 * t.amplitude.abs());
        }
    }
    m.prior.mass *= 0.5;
    m.prior.ixx *= 0.25;
    let d = adapt(&base, &m).effective();
    let ratio = |x: &[cloe_drone::inputs::excitation::Sine],
                 y: &[cloe_drone::inputs::excitation::Sine]| {
        x[0].amplitude / y[0].amplitude
    };
    assert!((ratio(&d.excitation.force, &base.excitation.force) - 0.5).abs() < 1e-12);
    assert!((ratio(&d.excitation.tau_phi, &base.excitation.tau_phi) - 0.25).abs() < 1e-12);
    // Its attitude pole is 4× faster: dt shrinks to 1/λ_prior.
    assert!(d.dt < base.dt);
}

/// `prior_adapted` needs a physical prior, and a run uses the effective scenario while
/// reporting the given one.
#[test]
fn a_prior_adapted_run_uses_the_effective_scenario() {
    let mut s = Scenario::paper();
    s.prior_adapted = true;
    assert_eq!(s.validate().unwrap_err().field, "prior_adapted");
    let m = draw(1, 4).remove(0);
    let mut base = Scenario::paper();
    base.horizon = 2.0;
    let a = adapt(&base, &m);
    let sim = cloe_drone::Simulation::new(a.clone()).unwrap();
    assert_eq!(sim.scenario(), &a);
    assert_eq!(sim.effective_scenario(), &a.effective());
    assert_eq!(sim.steps_total(), a.effective().steps());
}

#[test]
fn every_adapted_scenario_is_valid() {
    for base in [Scenario::paper(), Scenario::preset("nine").unwrap()] {
        for m in draw(100, 11) {
            adapt(&base, &m)
                .validate()
                .unwrap_or_else(|e| panic!("drone {}: {e}", m.index));
        }
    }
}

#[test]
fn a_prior_as_physical_quantities_sets_the_initial_estimate() {
    let s = Scenario::from_json(
        r#"{"initial_estimate": {"physical": {"mass": 0.8, "drag": 0.12, "ixx": 0.02, "iyy": 0.025, "izz": 0.04, "g": 9.81}}}"#,
    )
    .unwrap();
    let t = s.theta0();
    assert!(
        (t[0] - 1.25).abs() < 1e-12 && (t[2] - 50.0).abs() < 1e-12 && (t[8] - 9.81).abs() < 1e-12
    );
    let e = Scenario::from_json(
        r#"{"initial_estimate": {"physical": {"mass": 0, "drag": 0.12, "ixx": 0.02, "iyy": 0.025, "izz": 0.04, "g": 9.81}}}"#,
    )
    .unwrap_err();
    assert_eq!(e.field, "initial_estimate.physical.mass");
}

#[test]
fn a_small_family_runs_and_reports_every_case() {
    let mut base = Scenario::paper();
    base.horizon = 5.0;
    let members = draw(3, 2);
    let f = run(&base, &members, &[1, 2], 2, true, &|_, _| {}).unwrap();
    assert_eq!(f.cases.len(), 3);
    for c in &f.cases {
        assert_eq!(c.runs, 6);
        assert_eq!(c.theta_err_pct.len(), 9);
        if c.diverged.len() < 6 {
            let s = &c.theta_err_pct[0];
            assert!(s.median.unwrap() <= s.worst.unwrap());
            // θ1 is identifiable in every run; θ5…θ7 in none (ψ ≡ 0).
            let b = c.crlb_pct.as_ref().unwrap();
            assert!(b[0].median.unwrap() > 0.0 && b[4].median.is_none());
            assert!(c.efficiency.as_ref().unwrap()[0].worst.unwrap() >= 0.0);
            // The efficiency where the run determines θ_k (its bound below 5 % of |θ_k|, θ8's
            // below 0.05 absolute) is that of a subset of the runs: recomputed here from the
            // runs' own records and the drones' truth.
            let (e, d) = (
                c.efficiency.as_ref().unwrap(),
                c.efficiency_determined.as_ref().unwrap(),
            );
            let ci = f.cases.iter().position(|x| x.case == c.case).unwrap();
            for k in 0..9 {
                let kept: Vec<f64> = f
                    .runs
                    .iter()
                    .filter(|r| !r.cases[ci].diverged)
                    .filter_map(|r| {
                        let rc = &r.cases[ci];
                        let (ek, bk) = (rc.efficiency.unwrap()[k]?, rc.crlb_pct.unwrap()[k]?);
                        let t = members[r.member].drone.theta()[k].abs();
                        let sigma = bk / 100.0 * if t != 0.0 { t } else { 1.0 };
                        let determined = if k == 7 { sigma < 0.05 } else { bk < 5.0 };
                        determined.then_some(ek)
                    })
                    .collect();
                let worst = kept.iter().copied().reduce(f64::max);
                assert_eq!(d[k].worst, worst, "θ{}", k + 1);
                assert!(d[k].worst.unwrap_or(0.0) <= e[k].worst.unwrap_or(0.0));
                if let Some(mean) = d[k].mean {
                    let want = kept.iter().sum::<f64>() / kept.len() as f64;
                    assert!((mean - want).abs() <= 1e-12 * want, "θ{}", k + 1);
                }
            }
        }
    }
    assert!(f.peak_roll_pitch_deg > 0.0);
    // Every run's own record, in job order, and the spreads' means recomputed from them.
    assert_eq!(
        f.runs
            .iter()
            .map(|r| (r.member, r.seed))
            .collect::<Vec<_>>(),
        vec![(0, 1), (0, 2), (1, 1), (1, 2), (2, 1), (2, 2)]
    );
    for (i, c) in f.cases.iter().enumerate() {
        let ok: Vec<f64> = f
            .runs
            .iter()
            .filter(|r| !r.cases[i].diverged)
            .map(|r| r.cases[i].theta_err_pct[0])
            .collect();
        if let Some(mean) = c.theta_err_pct[0].mean {
            let want = ok.iter().sum::<f64>() / ok.len() as f64;
            assert!((mean - want).abs() <= 1e-12 * want.abs(), "case {}", c.case);
        } else {
            assert!(ok.is_empty());
        }
        // The paper's laws have no prior covariance: no posterior bound.
        assert!(c.posterior_pct.is_none());
    }
}

#[test]
fn stepwise_with_the_bound_equals_run_whatever_the_chunks() {
    use cloe_drone::analysis::family::{Stepwise, Work};
    let mut base = Scenario::paper();
    base.horizon = 2.0;
    let members = draw(2, 3);
    let seeds = [4, 5];
    let expect =
        serde_json::to_string(&run(&base, &members, &seeds, 2, true, &|_, _| {}).unwrap()).unwrap();
    assert!(expect.contains("crlb_pct") && expect.contains("efficiency"));
    for chunk in [1_u64, 733, u64::MAX] {
        let mut f = Stepwise::new(&base, &members, &seeds, true).unwrap();
        assert_eq!((f.total_runs(), f.total_bounds()), (4, 2));
        let (mut bounds, mut runs) = (0, Vec::new());
        while let Some(w) = f.step(chunk) {
            match w {
                Work::Bound {
                    member,
                    done,
                    progress,
                } => {
                    // A drone's bound comes before its runs.
                    assert_eq!(member, runs.len() / seeds.len());
                    assert!((0.0..=1.0).contains(&progress));
                    bounds += usize::from(done);
                }
                Work::Run { member, seed } => {
                    assert_eq!(
                        bounds,
                        member + 1,
                        "the bound of drone {member} is settled first"
                    );
                    runs.push((member, seed));
                }
            }
        }
        assert_eq!(runs, vec![(0, 4), (0, 5), (1, 4), (1, 5)]);
        assert!(f.is_done() && f.bounds_done() == 2.0);
        assert_eq!(
            serde_json::to_string(&f.family()).unwrap(),
            expect,
            "chunk {chunk}"
        );
    }
    // Without the bound: no bound work, and the statistics of `run` without it.
    let mut f = Stepwise::new(&base, &members, &seeds, false).unwrap();
    while let Some(w) = f.step(1) {
        assert!(matches!(w, Work::Run { .. }));
    }
    let plain = run(&base, &members, &seeds, 1, false, &|_, _| {}).unwrap();
    assert_eq!(
        serde_json::to_string(&f.family()).unwrap(),
        serde_json::to_string(&plain).unwrap()
    );
    assert!(!serde_json::to_string(&plain).unwrap().contains("crlb_pct"));
}

/// A reality family has the plain family's drones and priors, each adapted scenario valid and
/// flying in its drawn world; a plain family's JSON is as it was (no `reality` key).
#[test]
fn a_reality_family_is_the_family_in_its_drawn_worlds() {
    use cloe_drone::analysis::family::draw_reality;
    use cloe_drone::model::controller::Feedback;
    let (plain, real) = (draw(6, 3), draw_reality(6, 3, 0.0));
    for (p, r) in plain.iter().zip(&real) {
        assert_eq!((p.drone, p.prior), (r.drone, r.prior));
        let world = r.reality.as_ref().unwrap();
        let s = adapt(&cloe_drone::Scenario::paper(), r);
        s.validate().unwrap();
        assert_eq!(s.plant.wind.as_ref(), Some(&world.wind));
        assert_eq!(s.plant.quadratic_drag, world.quadratic_drag);
        assert_eq!(s.controller.feedback, Feedback::Measured);
        assert!(
            s.plant.motor_lag == world.motor_lag
                || (s.plant.motor_lag == 0.0 && world.motor_lag < s.dt)
        );
        assert!(s.noise.bias.iter().any(|&b| b != 0.0));
        assert_eq!(adapt(&cloe_drone::Scenario::paper(), p).plant.wind, None);
    }
    assert!(!serde_json::to_string(&plain).unwrap().contains("reality"));
    assert!(
        serde_json::to_string(&real)
            .unwrap()
            .contains("\"reality\":{\"wind\"")
    );
}

#[test]
fn each_run_of_a_family_has_its_own_noise() {
    use cloe_drone::analysis::report::Report;
    use cloe_drone::inputs::noise::NoiseSource;
    use cloe_drone::sim::simulation::Simulation;
    // Distinct scenario seeds for every (family, drone, noise seed), each a valid seed.
    let mut all = std::collections::BTreeSet::new();
    for family in 1..=3 {
        for m in draw(20, family) {
            for seed in 1..=5 {
                let s = m.noise_seed(seed);
                assert!(s < 1 << 53, "seed {s}");
                assert!(
                    all.insert(s),
                    "family {family}, drone {}, seed {seed}",
                    m.index
                );
            }
        }
    }
    assert_eq!(all.len(), 300);
    // Two drones' noise for the same noise seed is unrelated (with the noise seed itself
    // as the scenario seed it would be the same sequence, correlation 1).
    let members = draw(2, 1);
    let first = |m: &cloe_drone::analysis::family::Member| {
        let mut n = NoiseSource::new(m.noise_seed(1), [1.0; 6], [1.0; 6]);
        (0..2000).map(|_| n.draw().q[2]).collect::<Vec<f64>>()
    };
    let (a, b) = (first(&members[0]), first(&members[1]));
    let r = a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>()
        / (a.iter().map(|x| x * x).sum::<f64>() * b.iter().map(|y| y * y).sum::<f64>()).sqrt();
    assert!(r.abs() < 4.0 / (2000f64).sqrt(), "correlation {r}");
    // A run's record names the seed that flies it again through the public scenario path.
    let mut base = Scenario::paper();
    base.horizon = 2.0;
    let f = run(&base, &members, &[4], 1, false, &|_, _| {}).unwrap();
    for rec in &f.runs {
        let mut s = adapt(&base, &members[rec.member]);
        s.seed = rec.noise_seed.unwrap();
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end();
        let again = Report::of(&sim);
        for (c, got) in rec.cases.iter().zip(&again.cases) {
            assert_eq!(
                c.theta_hat, got.theta_hat,
                "drone {}, case {}",
                rec.member, c.case
            );
        }
    }
}
