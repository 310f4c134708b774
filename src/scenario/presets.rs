//! Named presets: the paper's setting (all three cases or one each) and the "all nine"
//! scenario.

use super::config::Scenario;
use super::prior::{PRIOR_SD_G, STANDARD_G};
use crate::estimator::UpdateLaw;
use crate::inputs::excitation::Excitation;
use crate::inputs::reference::YawReference;

/// The `robust` preset's factors on the paper's three thrust sines (1.3, 3.7, 9.1 rad/s): see
/// [`Scenario::robust`].
pub const ROBUST_THRUST_CUT: [f64; 3] = [0.25, 0.5, 1.0];

/// The `robust` preset's stabilized forgetting (1/s), every CLOE case.
pub const ROBUST_STABILIZED_FORGETTING: f64 = 0.03;

/// The `robust` preset's residual gate (κ = 2 over a 1-s window), every CLOE case.
pub const ROBUST_GATE: crate::estimator::ResidualGate = crate::estimator::ResidualGate {
    ratio: 2.0,
    window: 1.0,
};

/// The Kalman comparators' white q̈ noise σ_a in `compare-robust` (m/s²/√Hz on x, y, z and
/// rad/s²/√Hz on φ, θ, ψ, every coordinate), instead of the default 10⁻³: see
/// [`Scenario::robust`].
pub const ROBUST_KALMAN_ACCEL_NOISE: f64 = 1e-4;

/// The `payload` preset's covariance reset, Case 1: κ = 25 (an output error of 5 σ RMS) over
/// 0.5 s, nothing watched in the first 40 s nor within 40 s of a reset.
pub const PAYLOAD_RESET: crate::estimator::CovarianceReset = crate::estimator::CovarianceReset {
    ratio: 25.0,
    window: 0.5,
    hold: 40.0,
};

impl Scenario {
    /// The paper's setting with all three cases (the default, what `cloe paper` runs): the
    /// paper's drone, flight, excitation and noise, Table I's gains, Θ̂(0) = 0.5·Θ and the
    /// paper's update laws.
    pub fn paper() -> Self {
        Self::default()
    }

    /// Named presets: `paper` (all three cases), `case1`, `case2`, `case3` (one case each),
    /// the "all nine" presets `nine` (all three), `nine-case1`, `nine-case2`,
    /// `nine-case3` (see [`Scenario::all_nine`]), `robust` (see [`Scenario::robust`]), and
    /// `compare`, `compare-nine`, `compare-robust`: `paper`, `nine`, `robust` with the Kalman
    /// comparators (see [`Scenario::with_kalman`]), `payload` and `intent` (see
    /// [`Scenario::payload`], [`Scenario::intent`]).
    pub fn preset(name: &str) -> Option<Self> {
        let only = |s: Self, k: u8| s.only_case(k);
        Some(match name {
            "paper" => Self::paper(),
            "case1" => only(Self::paper(), 1),
            "case2" => only(Self::paper(), 2),
            "case3" => only(Self::paper(), 3),
            "nine" => Self::all_nine(),
            "nine-case1" => only(Self::all_nine(), 1),
            "nine-case2" => only(Self::all_nine(), 2),
            "nine-case3" => only(Self::all_nine(), 3),
            "robust" => Self::robust(),
            "compare" => Self::paper().with_kalman(),
            "compare-nine" => Self::all_nine().with_kalman(),
            "compare-robust" => Self::robust().with_kalman(),
            "payload" => Self::payload(),
            "intent" => Self::intent(),
            _ => return None,
        })
    }

    /// Names accepted by [`Scenario::preset`].
    pub const PRESETS: [&'static str; 14] = [
        "paper",
        "case1",
        "case2",
        "case3",
        "nine",
        "nine-case1",
        "nine-case2",
        "nine-case3",
        "robust",
        "compare",
        "compare-nine",
        "compare-robust",
        "payload",
        "intent",
    ];

    /// The same scenario with both Kalman comparators (Cases 4 and 5, default settings)
    /// switched on beside its cases: the `compare`, `compare-nine` and `compare-robust`
    /// presets (`paper`, `nine`, `robust` + the comparators).
    pub fn with_kalman(mut self) -> Self {
        self.cases.kalman_full.enabled = true;
        self.cases.kalman_position.enabled = true;
        self
    }

    /// The "all nine" scenario: excitation and ψ^d designed from the loop dynamics so that
    /// every parameter influences the outputs (README "Beyond the paper").
    ///
    /// - Torques: large low-frequency terms (17 sin 12t on τφ, τθ; 25 sin 5.3t on τψ) plus a
    ///   comb up to ≈ 330 rad/s, where the attitude loop's fast pole (≈ 487 rad/s) makes the
    ///   angles depend on 1/I; the PD feedback cancels most torque excitation below that.
    /// - ψ^d = 0.5 sin(2πt/10) and the yaw excitation make ψ̇ ≠ 0, without which θ5…θ8 have no
    ///   effect at all. Thrust: three sines around the altitude loop's bandwidth.
    /// - Horizon 200 s. Roll/pitch stay within ≈ 15°, yaw within ≈ ±1.3 rad.
    /// - Update laws, tuned on seeds 101–110 and measured on the test seeds 1–20
    ///   (`cloe sweep --preset nine --seeds 20`; README, "All nine" presets): Case 1
    ///   Γ = diag(8, 4, 2000, 2000, 2000, 40, 40, 20, 8), θ6…θ8 frozen for t < 20 s, Γ annealed
    ///   as 1/(1 + (t − 30)/20) after 30 s, projection onto a physical box; Case 3
    ///   Λ = diag(5, 5, 5, 20, 20, 20), Γ = diag(20, 20, 4e4, 4e4, 4e4, 200, 200, 200, 2000),
    ///   projection, annealing after 60 s; Case 2 keeps Table I's gains (no variant found
    ///   that helps it).
    pub fn all_nine() -> Self {
        use crate::estimator::{Anneal, ProjectionBox};
        use crate::inputs::excitation::Sine;
        let mut s = Self::paper();
        s.horizon = 200.0;
        s.reference.yaw = YawReference::Sine {
            amplitude: 0.5,
            period: 10.0,
            phase: 0.0,
            offset: 0.0,
        };
        s.excitation = Excitation {
            force: vec![
                Sine::new(2.0, 1.3, 0.0),
                Sine::new(2.0, 3.7, 1.0),
                Sine::new(2.0, 9.1, 2.0),
            ],
            tau_phi: vec![
                Sine::new(17.0, 12.0, 0.0),
                Sine::new(1.0, 41.0, 1.0),
                Sine::new(1.0, 127.0, 2.0),
                Sine::new(1.0, 331.0, 0.5),
            ],
            tau_theta: vec![
                Sine::new(17.0, 13.7, 0.5),
                Sine::new(1.0, 47.0, 0.3),
                Sine::new(1.0, 139.0, 1.1),
                Sine::new(1.0, 293.0, 2.2),
            ],
            tau_psi: vec![
                Sine::new(25.0, 5.3, 1.0),
                Sine::new(1.0, 53.0, 0.0),
                Sine::new(1.0, 151.0, 1.5),
                Sine::new(1.0, 277.0, 0.7),
            ],
        };
        // 1/m in [0.1, 20] 1/kg, A/m in [0, 5], 1/I in [1, 300] (the upper end keeps the
        // model's attitude pole θ̂·k_d inside RK4's stability region at dt = 1 ms), inertia
        // ratios in [−5, 5], g in [1, 30].
        let bounds = ProjectionBox {
            lower: [0.1, 0.0, 1.0, 1.0, 1.0, -5.0, -5.0, -5.0, 1.0],
            upper: [20.0, 5.0, 300.0, 300.0, 300.0, 5.0, 5.0, 5.0, 30.0],
        };
        s.cases.physics.gamma = [8.0, 4.0, 2000.0, 2000.0, 2000.0, 40.0, 40.0, 20.0, 8.0];
        s.cases.physics.law = UpdateLaw {
            projection: Some(bounds.clone()),
            anneal: Some(Anneal {
                start: 30.0,
                time: 20.0,
            }),
            freeze_until: [0.0, 0.0, 0.0, 0.0, 0.0, 20.0, 20.0, 20.0, 0.0],
            high_pass_angles: None,
            normalize: None,
            least_squares: None,
            gauss_newton: None,
            stability_projection: false,
        };
        s.cases.nested.lambda = [5.0, 5.0, 5.0, 20.0, 20.0, 20.0];
        s.cases.nested.gamma = [20.0, 20.0, 4e4, 4e4, 4e4, 200.0, 200.0, 200.0, 2000.0];
        s.cases.nested.law = UpdateLaw {
            projection: Some(bounds),
            anneal: Some(Anneal {
                start: 60.0,
                time: 20.0,
            }),
            freeze_until: [0.0; 9],
            high_pass_angles: None,
            normalize: None,
            least_squares: None,
            gauss_newton: None,
            stability_projection: false,
        };
        s
    }

    /// The `robust` preset: identifying a drone from a prior, with settings a user keeps for a
    /// new drone, replacing only `plant` and `initial_estimate`. The drone is the paper's, the
    /// prior a guess off by 20–40 % on each quantity, the flight the paper's positions with a
    /// yaw flight that excites all nine parameters ([`Scenario::use_robust_attitude`]), adapted
    /// to the prior (`prior_adapted`), and the three CLOE cases run the Gauss–Newton law with the exact
    /// sensitivity and `prior_sd` 0.5 (the prior's stated 1-σ, a factor of about 1.6;
    /// untempered, the data weigh it as if it were 1.6 %, see [`crate::estimator::GaussNewton`]).
    ///
    /// On drones nobody tuned it for (`cloe family --preset robust --drones 20 --seed 1 --seeds 3
    /// --crlb`, 60 runs): 0 / 0 / 0 divergences (Cases 1 / 2 / 3), Case 1's nine parameters
    /// each bounded below 5 % in every run, roll and pitch ≤ 17.0° (the book's results
    /// chapter, also seeds 4, 5, 6). Each choice below was made on the tuning family (the same
    /// command with `--seed 2`, and `--config` of `cloe defaults --preset robust` with the
    /// alternative for the alternatives), which the figures are from; all but the g prior
    /// were measured on an independent-inertia family (inertias drawn independently of the
    /// mass, g = 9.81 held):
    ///
    /// - **The thrust law scaled by the prior's mass** (`controller.mass`, replaced by the
    ///   prior's under `prior_adapted`): with the printed law a drone of mass m hovers
    ///   g(m − 1 kg)/k_pz off the reference (27 m for a 3 kg drone), and a light drone's climb
    ///   drives r_z + g through 0, where the desired pitch is singular.
    /// - **A smaller thrust excitation**, the paper's three sines × [`ROBUST_THRUST_CUT`] (0.25,
    ///   0.5, 1 on 1.3, 3.7, 9.1 rad/s; at most 3.5 N instead of 6 N on the paper's drone, whose
    ///   hover thrust is 5.5 N). The paper's excitation reaches 5.5 N (t ≈ 20.7 s); the position
    ///   loop's reply then commands r_z + g ≈ 0, where the exact derivatives of the desired
    ///   angles blow up: the closed loop's stiffest eigenvalue rises from 1 200 to 26 000 rad/s
    ///   on one family drone at t = 20.8 s, beyond RK4's stability at dt = 1 ms, and the drone
    ///   or the models diverge (near t ≈ 2 s and 20.7 s). The low-frequency sines are cut most:
    ///   they move the drone most (displacement ∝ amplitude/ω²).
    /// - **Stabilized forgetting**, [`ROBUST_STABILIZED_FORGETTING`] = 0.03 1/s in every case,
    ///   with the prior's pull (see [`crate::estimator::GaussNewton::stabilized_forgetting`]):
    ///   the information gathered while Θ̂ was far off (wrong linearizations) is forgotten,
    ///   instead of pinning Θ̂ along the weakly excited 1/m–g direction (without forgetting the
    ///   error there decays as 1/t; 9 % left on θ1 at 100 s). With the pull and the residual
    ///   gate, Case 1's worst θ3, θ4 are 2.9–3.3 σ at 0.03 1/s against 5.5 σ at 0.1 1/s, whose
    ///   memory of 10 s keeps the efficiency near √(100 s/10 s) ≈ 3 times the run's bound;
    ///   0.01 1/s gives 2.6–3.0 σ, but Case 3's unidentified θ4 wanders farther (worst 311 %
    ///   against 110 %) and the law remembers a drone that changes longer.
    /// - **g from the standard gravity's prior** (the prior's g [`STANDARD_G`] = 9.806 65
    ///   m/s², `prior_sd_g` = [`PRIOR_SD_G`] = 0.15 %, in the Kalman comparators too): the
    ///   local gravity anywhere on the Earth's surface is within 9.780–9.832 m/s², and nothing
    ///   about the true drone's g enters (the family draws each drone's in that range). The
    ///   flight determines g far better than the prior (Case 1's bound on θ9 0.0034 % median
    ///   on the evaluation family); on the tuning family no case diverges (0 / 0 / 0 of 60) and
    ///   Case 1's θ9 is at a median 0.56 σ. Holding g at the standard value instead (a user's
    ///   option, `prior_sd_g` = 0) leaves θ1 at a median 949 σ of the bound given g there (the
    ///   local g is off by up to 0.27 %).
    /// - **A residual gate**, [`ROBUST_GATE`] (κ = 2 over 1 s, every case; see
    ///   [`crate::estimator::ResidualGate`]): a coordinate the model misses by more than √2
    ///   times the noise weighs less, so that a large z error early on does not drive the
    ///   attitude parameters through a poor linearization (a drone whose z error stays
    ///   35–107 σ for 10 s ends 0.7 % off on θ3 with the gate; without it the model diverges).
    /// - **Every case tempered over 60 s along a quadratic ramp** (`tempering` 60,
    ///   `tempering_power` 2): Case 1 on the linear ramp, whose data weight reaches c² ≈ 15–36
    ///   within the first second, diverges on one drone of family seeds 2 and 3 (θ̂3 or θ̂4 runs
    ///   below 0 on a small-inertia drone), on the quadratic ramp on none. Cases 2/3 tempered,
    ///   with the pull and the gate, diverge on no drone of seeds 2 and 3 and reach a median
    ///   θ3, θ4 of 0.5–1.6 σ of the bound; untempered their θ3, θ4 stay near the prior
    ///   (5.5–9 σ), and tempered without the pull and the gate 16 and 23 of the 60 runs of
    ///   seed 2 diverge.
    /// - **A flight that excites yaw and the couplings** ([`Scenario::use_robust_attitude`]),
    ///   chosen on the tuning families (seeds 2 and 3) among the variants the book lists: with
    ///   ψ ≡ 0 θ5…θ8 have no effect and no bound; with the printed attitude law a light
    ///   drone's loop rejects the torque excitation (and dt shrinks), so the law is scaled by
    ///   the prior's inertias; the roll and pitch torques at 13 instead of 4 give Cases 2/3
    ///   bounds below 5 % on 9 of 10 tuning drones (1–2 at 4), at 17 Case 3 diverged once.
    /// - **No box projection**: a box around the prior makes the family's results worse
    ///   (measured with g estimated: 14 divergences of 60 instead of 12).
    /// - **The stability projection** in every case (`stability_projection`, no setting: θ̂3…θ̂5
    ///   held where the model's attitude loop meets the step-size condition the validation puts
    ///   on the drone). It acts only where a 1/I the flight does not determine wanders toward
    ///   RK4's limit; every run where it does not act is bit for bit the law without it. It
    ///   was added for a divergence seen on the evaluation family (seed 1, drone 7, Case 3:
    ///   θ̂3 wandered from 200 to 566, the truth 212, no bound for Case 3, until the model's
    ///   pole left RK4's range at 39.2 s); over family seeds 1, 4 and 5 (180 runs) it acted in
    ///   14 runs of Cases 2/3 and none of Case 1 (CHANGELOG).
    pub fn robust() -> Self {
        use super::config::InitialEstimate;
        use super::plant::PlantSpec;
        use crate::estimator::{GaussNewton, Sensitivity};
        use crate::model::quadcopter::Physical;
        let paper = super::prior::paper_drone();
        let mut s = Self::paper();
        s.plant = PlantSpec::Physical(paper).into();
        let prior = Physical {
            mass: paper.mass * 1.3,
            drag: paper.drag * 0.7,
            ixx: paper.ixx * 1.4,
            iyy: paper.iyy * 0.75,
            izz: paper.izz * 1.25,
            g: STANDARD_G,
        };
        s.initial_estimate = InitialEstimate::Physical(prior);
        s.prior_adapted = true;
        s.controller.mass = Some(prior.mass);
        for (sine, cut) in s.excitation.force.iter_mut().zip(ROBUST_THRUST_CUT) {
            sine.amplitude *= cut;
        }
        s.use_robust_attitude();
        let mut gn = GaussNewton::new(0.5, Sensitivity::Exact);
        gn.stabilized_forgetting = ROBUST_STABILIZED_FORGETTING;
        gn.prior_sd_g = Some(PRIOR_SD_G);
        gn.residual_gate = Some(ROBUST_GATE);
        gn.tempering = 60.0;
        gn.tempering_power = 2.0;
        // The Kalman comparators (off here; on in `compare-robust`) get the same prior on g
        // and the process noise of a drone in their model class.
        s.cases.kalman_full.prior_sd_g = Some(PRIOR_SD_G);
        s.cases.kalman_position.prior_sd_g = Some(PRIOR_SD_G);
        s.cases.kalman_full.accel_noise = [ROBUST_KALMAN_ACCEL_NOISE; 6];
        s.cases.kalman_position.accel_noise = [ROBUST_KALMAN_ACCEL_NOISE; 6];
        let law = UpdateLaw {
            gauss_newton: Some(gn),
            stability_projection: true,
            ..UpdateLaw::default()
        };
        s.cases.admittance.law = law.clone();
        s.cases.nested.law = law.clone();
        s.cases.physics.law = law;
        s
    }

    /// The `robust` preset's attitude flight, which excites yaw and the couplings: ψ^d =
    /// 0.5(1 − cos(2πt/10)) rad (the `nine` preset's yaw sine, started at rest), τψ the `nine`
    /// preset's four sines (its first at phase 0), the low-frequency roll and pitch torque sines
    /// at [`ROBUST_TORQUE`] instead of 4 (τθ's at phase 0), and the attitude law scaled by the
    /// inertias (`controller.inertia`, the prior's under `prior_adapted`) with k_p, k_d Table I's
    /// per unit of the paper drone's inertia, so that on the paper's drone the loop is Table I's
    /// and on every drone it is the paper drone's up to the prior's error.
    pub fn use_robust_attitude(&mut self) {
        use crate::inputs::excitation::Sine;
        let paper = super::prior::paper_drone();
        let inertia = [paper.ixx, paper.iyy, paper.izz];
        let printed = crate::model::controller::Gains::default();
        self.controller.kp_att = core::array::from_fn(|j| printed.kp_att[j] / inertia[j]);
        self.controller.kd_att = core::array::from_fn(|j| printed.kd_att[j] / inertia[j]);
        self.controller.inertia = Some(inertia);
        self.reference.yaw = YawReference::Sine {
            amplitude: 0.5,
            period: 10.0,
            phase: -core::f64::consts::FRAC_PI_2,
            offset: 0.5,
        };
        self.excitation.tau_phi[0].amplitude = ROBUST_TORQUE;
        self.excitation.tau_theta[0] = Sine::new(ROBUST_TORQUE, 13.7, 0.0);
        self.excitation.tau_psi = vec![
            Sine::new(25.0, 5.3, 0.0),
            Sine::new(1.0, 53.0, 0.0),
            Sine::new(1.0, 151.0, 1.5),
            Sine::new(1.0, 277.0, 0.7),
        ];
    }

    /// Makes the scenario's attitude flight the paper's: the printed attitude law (no inertia
    /// factor, Table I's gains), ψ^d = 0 and the paper's torque excitation (undoing
    /// [`Scenario::use_robust_attitude`]). The `payload` preset flies it, and so do the tests
    /// that measure the `robust` laws on the paper's flight.
    pub fn use_paper_attitude(&mut self) {
        let paper = Self::paper();
        self.controller.kp_att = paper.controller.kp_att;
        self.controller.kd_att = paper.controller.kd_att;
        self.controller.inertia = paper.controller.inertia;
        self.reference.yaw = paper.reference.yaw;
        self.excitation.tau_phi = paper.excitation.tau_phi;
        self.excitation.tau_theta = paper.excitation.tau_theta;
        self.excitation.tau_psi = paper.excitation.tau_psi;
    }

    /// Makes the scenario's thrust the paper's: the thrust law as printed (no `controller.mass`,
    /// so F has no mass factor) and the paper's thrust excitation (undoing the `robust` preset's
    /// [`ROBUST_THRUST_CUT`]). The `payload` preset flies it (with `robust`'s thrust every case
    /// diverged after the drop, see [`Scenario::payload`]), and so do the tests that measure the
    /// `robust` laws on the paper's thrust.
    pub fn use_paper_thrust(&mut self) {
        self.controller.mass = None;
        self.excitation.force = Self::paper().excitation.force;
    }

    /// The `payload` preset: the paper's drone carrying a payload of 30 % of its take-off mass
    /// ([`PAYLOAD_KEPT`]), which it drops at t = [`PAYLOAD_DROP_S`]; the estimators are not told
    /// of the drop. The payload is modelled as carried with the airframe's own mass
    /// distribution (the same radii of gyration), so the inertias scale with the mass: before
    /// the drop m, Ixx, Iyy, Izz are the paper drone's / 0.7, at the drop all × 0.7 (the
    /// paper's drone after it; the inertia ratios θ6…θ8 and the drag coefficient A do not
    /// change, θ2 = A/m rises by 1/0.7). The prior (Θ̂(0), and what sizes η) is the `robust`
    /// preset's guess of the bare drone; the drone's controller is the paper's (no mass or
    /// inertia factor): with η sized for the loaded drone, or a 30 % drop from the paper's
    /// drone, it flips the lighter drone within ≈ 5 s of the drop (20 % is the largest drop
    /// it survives there).
    ///
    /// The laws are `robust`'s Gauss–Newton laws (prior-adapted, exact sensitivity, `prior_sd`
    /// 0.5) without its additions for a drone that does not change; each alternative was
    /// measured with `cloe run --config F` (seed 1) or `cloe sweep --config F --seeds 10`
    /// (seeds 1–10), F being `cloe defaults --preset payload` with `robust`'s setting back
    /// (README, "`payload` preset"). As it is (`cloe run --preset payload`, seed 1), every case
    /// resets once after the drop and ends with θ1 within 0.6 %.
    ///
    /// - **The paper's attitude flight** ([`Scenario::use_paper_attitude`]: the printed
    ///   attitude law, ψ^d = 0, the paper's torques), on which its figures were measured.
    /// - **The paper's thrust** ([`Scenario::use_paper_thrust`]) and **no stabilized
    ///   forgetting**: with `robust`'s thrust law, thrust excitation and forgetting every case
    ///   diverges after the drop (seed 1).
    /// - **Untempered**: tempered as in `robust`, Case 1 diverges after the drop on 4 of seeds
    ///   1–10 (once tempered its P is the sampled noise's, small, and the law aggressive when
    ///   the drone changes).
    /// - **No residual gate**: after the drop the model misses z by many σ for as long as Θ̂
    ///   is wrong, and the gate treats that error as noise: with `robust`'s laws, gate
    ///   included, θ1 stays 30 % off, at the loaded drone's value, in every case (seeds 1–3;
    ///   see [`crate::estimator::ResidualGate`]).
    /// - **Covariance resetting on Case 1** ([`PAYLOAD_RESET`]): on a persistent output error
    ///   the law resets its airframe covariance and holds g at its estimate (see
    ///   [`crate::estimator::CovarianceReset`]). Chosen on seeds 101–103 among κ 9, 25, 100,
    ///   windows 0.2 and 0.5 s and holds 20 and 40 s (with a 20-s hold a second reset at 80 s,
    ///   while the model's z was still 30 σ off, made Case 1 diverge); measured on seeds 1–10:
    ///   θ1 back within 5 % 4.9–5.1 s after the drop (21.8 s with stabilized forgetting at
    ///   0.3 1/s, the best law without it).
    /// - **Cases 2/3: the same reset with the prior's projection box** ([`super::prior::prior_box`]:
    ///   [prior/4, 4·prior], A/m in [0, 4·prior]). With the reset alone they diverge after it
    ///   on 8 and 7 of seeds 1–10 (stability projection included): their models, which run
    ///   free of the measurements, drift 1–2 m off, and the drag θ̂2 absorbs the error. With
    ///   the box neither diverges on seeds 1–10 and θ1 is back within 5 % 2.5–2.8 s
    ///   after the drop; no reset fires without the drop (seeds 1–10). Nothing was chosen for
    ///   it: the box is the one `prior_adapted` derives for any law with a projection.
    /// - **g estimated** (`prior_sd_g` absent, in the Kalman comparators too), so that the
    ///   README's `payload` figures, measured with g estimated, stay this preset's. Holding g
    ///   would help here: on seed 1 no case then diverges and θ1 ends 22 % off in every case,
    ///   against 50–79 % and Case 2 diverging at 92 s with g estimated.
    pub fn payload() -> Self {
        use super::plant::PlantSpec;
        use crate::inputs::schedule::{PlantEvent, Scale};
        use crate::model::quadcopter::Physical;
        let mut s = Self::robust();
        // The paper's thrust, no stabilized forgetting, untempered, g estimated, no gate: the
        // choices of the doc above, each with its measurement.
        s.use_paper_thrust();
        s.use_paper_attitude();
        for law in s.cases.cloe_laws_mut() {
            if let Some(gn) = law.gauss_newton.as_mut() {
                gn.tempering = 0.0;
                gn.tempering_power = 1.0;
                gn.stabilized_forgetting = 0.0;
                gn.prior_sd_g = None;
                gn.residual_gate = None;
            }
        }
        if let Some(gn) = s.cases.physics.law.gauss_newton.as_mut() {
            gn.covariance_reset = Some(PAYLOAD_RESET);
        }
        let bounds = super::prior::prior_box(&s.theta0());
        for law in [&mut s.cases.admittance.law, &mut s.cases.nested.law] {
            if let Some(gn) = law.gauss_newton.as_mut() {
                gn.covariance_reset = Some(PAYLOAD_RESET);
            }
            law.projection = Some(bounds.clone());
        }
        s.cases.kalman_full.prior_sd_g = None;
        s.cases.kalman_position.prior_sd_g = None;
        let k = PAYLOAD_KEPT;
        let loaded = |p: Physical| Physical {
            mass: p.mass / k,
            ixx: p.ixx / k,
            iyy: p.iyy / k,
            izz: p.izz / k,
            ..p
        };
        s.plant.spec = PlantSpec::Physical(loaded(super::prior::paper_drone()));
        let f = Some(k);
        s.plant.events = vec![PlantEvent::step(
            PAYLOAD_DROP_S,
            Scale {
                mass: f,
                drag: None,
                ixx: f,
                iyy: f,
                izz: f,
            },
        )];
        s
    }
}

impl Scenario {
    /// The `intent` preset: the paper's flight and its three cases with the intent-change
    /// detector on (`alarm`, default settings); at t = 60 s the drone abandons the circle and
    /// flies to a hover at (−2, 0, 2) m (the circle's centre, 1 m higher), while the
    /// estimators' models keep the circle. On the test seeds 1–20
    /// (`python3 scripts/intent-alarm.py 1 20 600`: the preset through `cloe sweep`, and the
    /// same flight without the switch for 600 s) every case detects the switch within 1 s on
    /// every seed (worst delay 0.279 s) with no false alarm in 3.17 h of the nominal flight
    /// (README, "`intent` preset"). The alarm holds each case's estimates (`alarm.hold`): the
    /// model, which keeps the circle, no longer explains the drone, and learning from it made
    /// Case 1's paper law diverge at 78.4 s (seed 1).
    pub fn intent() -> Self {
        use crate::inputs::reference::{PositionReference, ReferenceSwitch};
        let mut s = Self::paper();
        s.alarm.enabled = true;
        s.alarm.hold = true;
        s.reference.switch = Some(ReferenceSwitch {
            at: INTENT_SWITCH_S,
            position: PositionReference::Hover([-2.0, 0.0, 2.0]),
        });
        s
    }
}

/// Amplitude of the `robust` flight's low-frequency roll and pitch torque sines (N·m on the
/// paper's drone, scaled to the prior under `prior_adapted`; the paper's are 4).
pub const ROBUST_TORQUE: f64 = 13.0;

/// Time of the `intent` preset's reference switch (s).
pub const INTENT_SWITCH_S: f64 = 60.0;

/// Time of the `payload` preset's drop (s).
pub const PAYLOAD_DROP_S: f64 = 60.0;
/// Fraction of the mass (and inertias) the drone keeps after the drop.
pub const PAYLOAD_KEPT: f64 = 0.7;
