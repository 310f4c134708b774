//! The drone's deviations from the model class beyond the quadratic drag: wind on its drag
//! (`plant.wind`), a lag of its motors (`plant.motor_lag`) and a controller flying on the
//! measured state (`controller.feedback`), and a latency of its sensors (`noise.delay`), each
//! checked against an identity it must satisfy.
#![allow(clippy::needless_range_loop)]

use cloe_drone::inputs::noise::MeasurementNoise;
use cloe_drone::inputs::wind::Wind;
use cloe_drone::model::controller::Feedback;
use cloe_drone::model::quadcopter::N;
use cloe_drone::sim::drone::{Drone, DroneStep, exogenous, plant_closed_loop};
use cloe_drone::sim::world::{M, World};
use cloe_drone::{Scenario, Simulation};

/// A state with a velocity in every direction, and a delivered input.
fn state() -> [f64; M] {
    [
        1.0, -2.0, 5.0, 0.1, -0.05, 0.3, 3.0, -4.0, 1.5, 0.2, 0.1, -0.3, 6.0, 0.01, -0.02, 0.03,
    ]
}

fn relative_gap(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(1.0))
        .fold(0.0, f64::max)
}

/// The drone's true positions and attitudes over a run of `s`.
fn flight(s: &Scenario) -> Vec<f64> {
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    sim.history().q.concat()
}

fn short(case: u8) -> Scenario {
    let mut s = Scenario::paper().only_case(case);
    s.horizon = 3.0;
    s
}

#[test]
fn a_wind_adds_theta2_times_w_and_moves_the_quadratic_drag_to_the_airspeed() {
    let mut s = Scenario::paper();
    let theta = s.theta_true();
    let w = [2.0, -1.0, 0.5];
    s.plant.wind = Some(Wind {
        mean: w,
        ..Wind::default()
    });
    s.plant.quadratic_drag = 0.05;
    let world = World::new(&s).unwrap();
    let y = state();
    let exo = exogenous(&s, 12.3);
    let noise = MeasurementNoise::default();
    let plant: [f64; 2 * N] = y[..2 * N].try_into().unwrap();
    // Without wind and lag: the drone's own vector field with its quadratic drag on ṗ.
    let (still, cl) =
        plant_closed_loop(&s.controller, &theta, s.plant.quadratic_drag, &plant, &exo);
    let (dy, u) = world.derivative(&s.controller, &theta, &y, &exo, &noise, &w);
    assert_eq!(u, cl.u, "the controller flies on the true state");
    let c = s.plant.quadratic_drag;
    let v = [y[6], y[7], y[8]];
    let air = [v[0] - w[0], v[1] - w[1], v[2] - w[2]];
    let norm = |a: &[f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    for i in 0..3 {
        let want =
            still[N + i] + theta[1] * w[i] + c * theta[0] * (norm(&v) * v[i] - norm(&air) * air[i]);
        assert!(
            (dy[N + i] - want).abs() < 1e-12 * want.abs().max(1.0),
            "coordinate {i}: {} vs {want}",
            dy[N + i]
        );
    }
    assert_eq!(&dy[..N], &y[N..2 * N]);
    // No motor lag: the delivered input is the command, with no dynamics of its own.
    assert_eq!(&dy[2 * N..], &[0.0; 4]);
    // The wind does not turn the drone.
    for i in 3..N {
        assert!((dy[N + i] - still[N + i]).abs() < 1e-12 * still[N + i].abs().max(1.0));
    }
}

#[test]
fn a_still_world_flies_as_the_drone_without_one() {
    // A wind of zero takes the extended path; it must agree with the drone's own to rounding.
    let s = short(1);
    let mut z = s.clone();
    z.plant.wind = Some(Wind::default());
    assert!(World::new(&s).is_none() && World::new(&z).is_some());
    let gap = relative_gap(&flight(&s), &flight(&z));
    assert!(gap < 1e-12, "{gap:e}");
    // A wind on a drone without drag moves nothing either.
    let mut no_drag = s.clone();
    let mut theta = s.theta_true();
    theta[1] = 0.0;
    no_drag.plant.spec = cloe_drone::scenario::plant::PlantSpec::Theta(theta);
    let mut windy = no_drag.clone();
    windy.plant.wind = Some(Wind {
        mean: [3.0, -2.0, 1.0],
        ..Wind::default()
    });
    let gap = relative_gap(&flight(&no_drag), &flight(&windy));
    assert!(gap < 1e-12, "{gap:e}");
    // With the paper's drag it blows the drone off its path.
    let mut blown = s.clone();
    blown.plant.wind = Some(Wind {
        mean: [3.0, 0.0, 0.0],
        ..Wind::default()
    });
    assert!(relative_gap(&flight(&s), &flight(&blown)) > 1e-3);
}

#[test]
fn gusts_leave_the_measurement_noise_as_it_was_and_reproduce() {
    let s = short(1);
    let mut g = s.clone();
    g.plant.wind = Some(Wind {
        gust_sd: [1.0, 1.0, 0.5],
        gust_time: 0.5,
        ..Wind::default()
    });
    let noises = |s: &Scenario| {
        let mut d = Drone::new(s);
        let mut buf = DroneStep::default();
        (0..500)
            .map(|_| {
                d.step(&mut buf);
                *d.noise()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(noises(&s), noises(&g));
    assert_eq!(flight(&g), flight(&g), "same seed, same bits");
    let mut other = g.clone();
    other.seed += 1;
    assert_ne!(flight(&g)[..], flight(&other)[..]);
    assert!(g.seed_moves_the_drone() && !s.seed_moves_the_drone());
    assert!(
        !g.same_bound(&other)
            && s.same_bound(&Scenario {
                seed: s.seed + 1,
                ..s.clone()
            })
    );
}

#[test]
fn a_motor_lag_starts_at_the_command_and_its_effect_shrinks_at_first_order() {
    let s = short(1);
    let mut lagged = s.clone();
    lagged.plant.motor_lag = 0.02;
    let world = World::new(&lagged).unwrap();
    let theta = s.theta_true();
    let mut plant = [0.0; 2 * N];
    plant[..N].copy_from_slice(&s.initial_state.q);
    let exo = exogenous(&s, 0.0);
    let noise = MeasurementNoise::default();
    let y0 = world.start(&s.controller, &theta, &plant, &exo, &noise);
    let (dy, u) = world.derivative(&s.controller, &theta, &y0, &exo, &noise, &[0.0; 3]);
    assert_eq!(&y0[2 * N..], &u, "the motors deliver the command at t = 0");
    assert_eq!(&dy[2 * N..], &[0.0; 4]);
    // u̇ = (u_c − u)/τ away from the command.
    let mut y = y0;
    y[2 * N] += 1.0;
    let (dy, u) = world.derivative(&s.controller, &theta, &y, &exo, &noise, &[0.0; 3]);
    assert!((dy[2 * N] - (u[0] - y[2 * N]) / 0.02).abs() < 1e-12 * dy[2 * N].abs());
    // The flight's deviation from the unlagged one is O(τ): halving τ halves it.
    let base = flight(&s);
    let dev = |tau: f64| {
        let mut l = s.clone();
        l.plant.motor_lag = tau;
        let f = flight(&l);
        f.iter()
            .zip(&base)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (d4, d2, d1) = (dev(0.004), dev(0.002), dev(0.001));
    for (r, label) in [(d2 / d4, "2 ms / 4 ms"), (d1 / d2, "1 ms / 2 ms")] {
        assert!(
            (r - 0.5).abs() < 0.08,
            "{label}: ratio {r} (deviations {d4:e}, {d2:e}, {d1:e})"
        );
    }
}

#[test]
fn a_controller_on_measured_state_is_the_truth_without_noise_and_lets_noise_fly() {
    let mut quiet = short(2);
    quiet.noise.position_mean_abs = [0.0; 6];
    quiet.noise.velocity_mean_abs = [0.0; 6];
    let mut measured = quiet.clone();
    measured.controller.feedback = Feedback::Measured;
    let gap = relative_gap(&flight(&quiet), &flight(&measured));
    assert!(gap < 1e-12, "{gap:e}");
    // With noise, the drone flies its sensors' errors; the sensors' noise itself is unchanged.
    let s = short(2);
    let mut m = s.clone();
    m.controller.feedback = Feedback::Measured;
    assert!(relative_gap(&flight(&s), &flight(&m)) > 1e-6);
    assert_eq!(flight(&m), flight(&m), "same seed, same bits");
    let noise_of = |s: &Scenario| {
        let mut sim = Simulation::new(s.clone()).unwrap();
        sim.run_to_end();
        let h = sim.history();
        (0..N)
            .map(|i| {
                h.y[i]
                    .iter()
                    .zip(&h.q[i])
                    .map(|(y, q)| y - q)
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
    let (a, b) = (noise_of(&s), noise_of(&m));
    for i in 0..N {
        let gap = relative_gap(&a[i], &b[i]);
        assert!(gap < 1e-9, "coordinate {i}: {gap:e}");
    }
}

#[test]
fn a_delay_gives_the_estimators_the_state_of_d_steps_before_and_leaves_the_flight_as_it_was() {
    let plain = short(1);
    let mut late = plain.clone();
    late.noise.delay = 0.004;
    let d = (late.noise.delay / late.dt).round() as usize;
    assert!(d >= 2, "the test needs a latency of several steps");
    let (mut a, mut b) = (Drone::new(&plain), Drone::new(&late));
    let start: [f64; 2 * N] = *a.state();
    let (mut out_a, mut out_b) = (DroneStep::default(), DroneStep::default());
    let mut flown: Vec<[[f64; 2 * N]; 4]> = Vec::new();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for k in 0..400 {
        let (sa, sb) = (a.sample(), b.sample());
        let sensed = if k < d { [start; 4] } else { flown[k - d] };
        let want: Vec<f64> = (0..N).map(|i| sensed[0][i] + a.noise().q[i]).collect();
        assert_eq!(bits(&sb.y), bits(&want), "the sample at step {k}");
        assert_eq!(bits(&sb.q), bits(&sa.q), "the true q at step {k}");
        a.step(&mut out_a);
        b.step(&mut out_b);
        let (ca, cb) = (out_a.context(), out_b.context());
        for j in 0..4 {
            assert_eq!(
                bits(&cb.plant[j]),
                bits(&ca.plant[j]),
                "stage {j}, step {k}"
            );
            assert_eq!(
                bits(&cb.sensed[j]),
                bits(&sensed[j]),
                "sensed {j}, step {k}"
            );
            let (q, qd) = cb.measured(j);
            for i in 0..N {
                assert_eq!(q[i], sensed[j][i] + cb.noise.q[i]);
                assert_eq!(qd[i], sensed[j][N + i] + cb.noise.qd[i]);
            }
        }
        assert_eq!(
            bits(&ca.sensed[0]),
            bits(&ca.plant[0]),
            "no delay: the state itself"
        );
        flown.push(out_a.stages);
    }
    // A whole run: the drone flies the same; what the estimators conclude does not.
    assert_eq!(flight(&plain), flight(&late));
    let theta = |s: &Scenario| {
        let mut sim = Simulation::new(s.clone()).unwrap();
        sim.run_to_end();
        sim.history().cases[0].theta.concat()
    };
    assert_ne!(theta(&plain), theta(&late));
}
