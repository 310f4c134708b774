//! A flipped drone is a diverged drone: beyond 90° of roll or pitch the thrust points down
//! and the printed PD controller cannot recover, so the drone's own check stops the run
//! (`plant_diverged`, with the angle in the reason) and the family's largest roll/pitch of
//! the drones that did not diverge stays ≤ 90°.

use cloe_drone::analysis::family::{adapt, draw, run};
use cloe_drone::{Report, Scenario, Simulation};

/// The `robust` preset flown on the paper's thrust (`Scenario::use_paper_thrust`: the printed
/// thrust law, no mass factor, and the paper's full thrust excitation): family seed 1's drone 15
/// (0.30 kg, a prior of 0.43 kg) then flips within the first 3 s, the only one of the first
/// 20 drones to. (On the preset's own thrust no drone of that family diverges.) Only the
/// Kalman comparator Case 4 runs, told a q̈ noise of 10⁻² and a prior σ of 10 % only so that
/// it outlives the drone (its estimates are not what is tested): it corrects its state at
/// every sample, where the CLOE cases' free-running models diverge first on this drone
/// (1.9 s) and end the run before the flip.
fn printed_base() -> Scenario {
    let mut base = Scenario::preset("compare-robust").unwrap().only_case(4);
    base.cases.kalman_full.accel_noise = [1e-2; 6];
    base.cases.kalman_full.prior_sd_relative = 0.1;
    base.use_paper_thrust();
    base.use_paper_attitude();
    base.horizon = 4.0;
    base
}

/// Drone 15 of family seed 1 under [`printed_base`], over a short horizon.
fn flipping() -> Scenario {
    let mut base = printed_base();
    base.seed = 1;
    adapt(&base, &draw(16, 1)[15])
}

#[test]
fn a_drone_that_flips_is_reported_as_diverged_with_its_angle() {
    let mut sim = Simulation::new(flipping()).unwrap();
    sim.run_to_end();
    let f = sim.plant_failure().expect("the drone flips");
    assert!(
        f.reason
            .starts_with("the simulated drone itself diverged: roll φ = ")
            || f.reason
                .starts_with("the simulated drone itself diverged: pitch θ = "),
        "{}",
        f.reason
    );
    assert!(f.reason.contains("° beyond ±90°"), "{}", f.reason);
    assert!(f.time > 1.0 && f.time < 3.0, "flipped at {} s", f.time);
    let r = Report::of(&sim);
    assert!(r.plant_diverged && r.done);
    assert!(r.cases.iter().all(|c| c.diverged));
    // The peaks are of the states that passed the check.
    assert!(r.peaks.angle_deg[0].max(r.peaks.angle_deg[1]) <= 90.0);
}

#[test]
fn the_family_peak_roll_pitch_stays_within_90_degrees() {
    let base = printed_base();
    let members = draw(16, 1);
    let f = run(&base, &members[14..16], &[1], 1, false, &|_, _| {}).unwrap();
    assert_eq!(f.drone_diverged, vec![(15, 1)]);
    assert!(
        f.peak_roll_pitch_deg > 0.0 && f.peak_roll_pitch_deg <= 90.0,
        "{}",
        f.peak_roll_pitch_deg
    );
    for c in &f.cases {
        assert!(c.diverged.contains(&(15, 1)), "case {}", c.case);
    }
}
