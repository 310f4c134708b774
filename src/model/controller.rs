//! The known controller of Section V, `u = K f(q^d − q) + η`, applied alike to the drone
//! (with its true Θ) and to each estimated model (with Θ̂, giving v).
//!
//! Position PD → commands r; desired roll/pitch
//! φ^d = arcsin((r_x sψ − r_y cψ)/‖(r_x, r_y, r_z + g)‖), θ^d = arctan((r_x cψ + r_y sψ)/(r_z + g));
//! thrust F = r_x b_x + r_y b_y + (r_z + g) b_z with `b` the thrust direction (no mass factor, as
//! printed); attitude PD τ = (desired angular acceleration) + k_d ė + k_p e (no inertia factor,
//! as printed).
//!
//! **Choice (paper silent): derivatives of φ^d and θ^d.** They are the exact time derivatives
//! along the vehicle's own trajectory, obtained by propagating Taylor jets
//! ([`crate::model::jet::Jet`]) through the closed forms above. That needs ṙ and r̈, hence the
//! vehicle's acceleration p̈ and jerk p⃛, which the controller computes from the vehicle's
//! model `q̈ = Φᵀ Θ_model` with Θ_model = Θ for the drone and Θ̂ (held constant within the
//! derivative) for an estimated model. ψ (the measured yaw of the vehicle, not ψ^d) enters the
//! desired angles, and its jet uses ψ̈ from the same model.

use crate::error::{ConfigError, check_all, check_range};
use crate::model::jet::{Dual, Jet, Scalar};
use crate::model::quadcopter::{N, Regressor, Theta, thrust_axis};
use serde::{Deserialize, Serialize};

/// PD gains of Section V and the controller's own (known, fixed) gravity constant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Gains {
    /// k_p for x, y, z (1/s²).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e4})))]
    pub kp_pos: [f64; 3],
    /// k_d for x, y, z (1/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e4})))]
    pub kd_pos: [f64; 3],
    /// k_p for φ, θ, ψ (1/s²).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e4})))]
    pub kp_att: [f64; 3],
    /// k_d for φ, θ, ψ (1/s).
    #[cfg_attr(not(target_arch = "wasm32"), schemars(extend("items" = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e4})))]
    pub kd_att: [f64; 3],
    /// g used inside the control law (m/s²); the plant's g is θ9.
    #[cfg_attr(not(target_arch = "wasm32"), schemars(range(max = 1e3), extend("exclusiveMinimum" = 0.0)))]
    pub g: f64,
    /// **Not in the paper:** the mass m_c (kg) the thrust law is scaled by,
    /// F = m_c·(r_x b_x + r_y b_y + (r_z + g) b_z) + η_F (a hover feed-forward: a drone of mass
    /// m_c hovers at the z reference, and its position loop has the gains k_p, k_d). `None`
    /// (JSON: absent) is the printed law, with no mass factor (a drone of mass m hovers
    /// g(m − 1 kg)/k_pz below the reference: 6.1 m above it for the paper's 0.56 kg, and the
    /// desired pitch arctan(·/(r_z + g)) is singular where r_z + g crosses 0, which a light
    /// drone's climb reaches). Under `prior_adapted` a given m_c is replaced by the prior's mass.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// **Not in the paper:** the inertias I_c = [Ixx, Iyy, Izz] (kg·m²) the attitude law is
    /// scaled by, τ_j = I_c,j·(desired angular acceleration + k_d ė + k_p e) + η_j, so that a
    /// drone with these inertias has the attitude poles of s² + k_d s + k_p whatever its size
    /// (k_p, k_d are then per unit inertia: the paper's loop on the paper's drone is
    /// k_d = 6.9177·θ3 = 487 1/s). `None` (JSON: absent) is the printed law, with no inertia
    /// factor: a drone's attitude pole is θ3·k_d, five times stiffer on a 0.3-kg drone than on
    /// the paper's, which then rejects its torque excitation (and the couplings θ6…θ8) five
    /// times more. Under `prior_adapted` given inertias are replaced by the prior's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia: Option<[f64; 3]>,
    /// **Not in the paper:** what the simulated drone's controller flies on: `"truth"` (the
    /// paper's, and the default: its true q, q̇) or `"measured"` (q and q̇ as its sensors give
    /// them, the noise of the sample held over the step), so that the sensor noise enters
    /// the dynamics as on a real drone. The estimators' models always fly on their own state.
    #[serde(skip_serializing_if = "Feedback::is_truth")]
    pub feedback: Feedback,
}

/// What the simulated drone's controller flies on (`controller.feedback`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Feedback {
    /// The true state (the paper's).
    #[default]
    Truth,
    /// The measured state: the true one plus the sample's noise (and `noise.bias`).
    Measured,
}

impl Feedback {
    /// Whether this is the paper's (and default) feedback on the true state.
    pub fn is_truth(&self) -> bool {
        *self == Feedback::Truth
    }
}

impl Default for Gains {
    /// Section V: k_p = 0.7071, k_d = 1.3836 (x, y, z); k_p = 1.8597, k_d = 6.9177 (φ, θ, ψ).
    // 0.7071 is the paper's printed gain, not an approximation of 1/√2.
    #[allow(clippy::approx_constant)]
    fn default() -> Self {
        Self {
            kp_pos: [0.7071; 3],
            kd_pos: [1.3836; 3],
            kp_att: [1.8597; 3],
            kd_att: [6.9177; 3],
            g: 9.81,
            mass: None,
            inertia: None,
            feedback: Feedback::Truth,
        }
    }
}

impl Gains {
    /// Checks every gain (`field` = the gains' JSON path, `controller`).
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        check_all(&format!("{field}.kp_pos"), &self.kp_pos, 0.0, 1e4, true)?;
        check_all(&format!("{field}.kd_pos"), &self.kd_pos, 0.0, 1e4, true)?;
        check_all(&format!("{field}.kp_att"), &self.kp_att, 0.0, 1e4, true)?;
        check_all(&format!("{field}.kd_att"), &self.kd_att, 0.0, 1e4, true)?;
        check_range(&format!("{field}.g"), self.g, 0.0, 1e3, true)?;
        if let Some(m) = self.mass {
            check_range(&format!("{field}.mass"), m, 0.0, 1e6, true)?;
        }
        if let Some(i) = &self.inertia {
            check_all(&format!("{field}.inertia"), i, 0.0, 1e6, true)?;
        }
        Ok(())
    }

    /// The factor of axis j's attitude law (φ, θ, ψ): I_c,j, or 1 for the printed law.
    pub fn attitude_scale(&self, j: usize) -> f64 {
        self.inertia.map_or(1.0, |i| i[j])
    }

    /// The stiffest pole (rad/s) of axis j's attitude loop on a vehicle with θ_{3+j} =
    /// `theta_inertia` (1/I): [`attitude_stiffness`] of θ·I_c,j with k_p, k_d.
    pub fn attitude_pole(&self, theta_inertia: f64, j: usize) -> f64 {
        crate::model::quadcopter::attitude_stiffness(
            theta_inertia * self.attitude_scale(j),
            self.kp_att[j],
            self.kd_att[j],
        )
    }

    /// The stiffest pole of each attitude axis (rad/s; [`Gains::attitude_pole`]) on a vehicle
    /// whose θ3…θ5 (1/I) are `theta[2..5]` (`theta` Θ, or any vector that starts with Θ).
    pub fn attitude_poles(&self, theta: &[f64]) -> [f64; 3] {
        core::array::from_fn(|j| self.attitude_pole(theta[2 + j], j))
    }

    /// (k_p, k_d) per coordinate of q = [x, y, z, φ, θ, ψ], the attitude gains times their
    /// inertia factor I_c,j ([`Gains::attitude_scale`]; 1 for the printed law).
    pub fn per_coordinate(&self) -> ([f64; N], [f64; N]) {
        let (p, dp) = (&self.kp_pos, &self.kd_pos);
        let a: [f64; 3] = core::array::from_fn(|j| self.kp_att[j] * self.attitude_scale(j));
        let da: [f64; 3] = core::array::from_fn(|j| self.kd_att[j] * self.attitude_scale(j));
        (
            [p[0], p[1], p[2], a[0], a[1], a[2]],
            [dp[0], dp[1], dp[2], da[0], da[1], da[2]],
        )
    }
}

/// The reference q^d evaluated at one instant (made by `inputs::reference`), the
/// controller's input.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceSample {
    /// `pos[i][k]` = k-th time derivative of the i-th desired position, k = 0…4.
    pub pos: [[f64; 5]; 3],
    /// ψ^d, ψ̇^d, ψ̈^d.
    pub yaw: [f64; 3],
}

/// Everything time-dependent and state-independent at one instant: the reference and η.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Exogenous {
    /// Time (s).
    pub t: f64,
    /// q^d and derivatives.
    pub reference: ReferenceSample,
    /// Excitation η(t) for [F, τφ, τθ, τψ].
    pub eta: [f64; 4],
    /// η̇(t).
    pub eta_dot: [f64; 4],
}

/// Result of one evaluation of the closed loop for one vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedLoop {
    /// Input u (or v) including the excitation: [F, τφ, τθ, τψ].
    pub u: [f64; 4],
    /// Regressor Φᵀ(q, q̇, u).
    pub phi: Regressor,
    /// q̈ = Φᵀ Θ_model.
    pub accel: [f64; N],
    /// Desired roll, pitch, yaw with two derivatives each.
    pub desired: [Jet; 3],
}

/// Evaluates the controller and the vehicle model at state (q, q̇).
///
/// `theta` is the model the vehicle's acceleration is computed with (true Θ for the drone,
/// Θ̂ for an estimated model). Pure function of its arguments.
pub fn closed_loop(
    gains: &Gains,
    theta: &Theta,
    q: &[f64; N],
    qd: &[f64; N],
    x: &Exogenous,
) -> ClosedLoop {
    let e = closed_loop_in(gains, theta, q, qd, x);
    ClosedLoop {
        u: e.u,
        phi: Regressor::from_parts(&e.b, qd, &e.u),
        accel: e.accel,
        desired: e.desired,
    }
}

/// The closed loop evaluated in any [`Scalar`]: input, thrust direction, q̈ and desired
/// angles.
#[derive(Clone, Copy, Debug)]
pub struct ClosedLoopIn<S> {
    /// Input [F, τφ, τθ, τψ] with the excitation.
    pub u: [S; 4],
    /// Thrust direction b.
    pub b: [S; 3],
    /// q̈ = Φᵀ Θ_model.
    pub accel: [S; N],
    /// Desired roll, pitch, yaw with two time derivatives each (values: no dual number
    /// carries their derivatives with respect to the state).
    pub desired: [Jet; 3],
}

/// [`closed_loop`] in any [`Scalar`] (with `f64` the same operations, bit for bit; with a
/// dual number [`crate::model::ad::Grad`] its derivatives with respect to q, q̇ and Θ).
pub fn closed_loop_in<S: ControlScalar>(
    gains: &Gains,
    theta: &[S; crate::model::quadcopter::P],
    q: &[S; N],
    qd: &[S; N],
    x: &Exogenous,
) -> ClosedLoopIn<S> {
    let c = S::cst;
    // Yaw loop first: ψ̈ does not depend on the roll/pitch commands.
    let yd = x.reference.yaw;
    let scale = |j: usize, law: S| match gains.inertia {
        Some(i) => law * i[j],
        None => law,
    };
    let tau_psi = scale(
        2,
        c(yd[2]) + (c(yd[1]) - qd[5]) * gains.kd_att[2] + (c(yd[0]) - q[5]) * gains.kp_att[2],
    ) + x.eta[3];
    let psi_acc = theta[4] * tau_psi - theta[7] * qd[3] * qd[4];
    let trig: [(S, S); 3] = core::array::from_fn(|j| q[3 + j].sin_cos());
    let b = thrust_axis(&trig);
    let (r, f, acc) = position_loop(gains, theta, (q, qd), x, &b);
    let inputs = AttitudeInputs {
        q,
        qd,
        theta,
        trig,
        b,
        r,
        f,
        acc,
        psi_acc,
    };
    let ([phi_d, theta_d], [law_phi, law_theta]) = S::roll_pitch_laws(&inputs, gains, x);
    let tau_phi = scale(0, law_phi) + x.eta[1];
    let tau_theta = scale(1, law_theta) + x.eta[2];

    ClosedLoopIn {
        u: [f, tau_phi, tau_theta, tau_psi],
        b,
        accel: [
            acc[0],
            acc[1],
            acc[2],
            theta[2] * tau_phi - theta[5] * qd[4] * qd[5],
            theta[3] * tau_theta - theta[6] * qd[3] * qd[5],
            psi_acc,
        ],
        desired: [phi_d, theta_d, Jet::new(yd[0], yd[1], yd[2])],
    }
}

/// What the roll and pitch laws are formed from, as the closed loop has evaluated it: the
/// vehicle's (q, q̇), the model's Θ, the thrust direction b, the position commands
/// r = p̈ᵈ + k_d ė + k_p e, the thrust F, the model's p̈ and ψ̈.
#[derive(Clone, Copy, Debug)]
pub struct AttitudeInputs<'a, S> {
    /// q.
    pub q: &'a [S; N],
    /// q̇.
    pub qd: &'a [S; N],
    /// Θ of the vehicle's model.
    pub theta: &'a [S; crate::model::quadcopter::P],
    /// (sin, cos) of φ, θ, ψ.
    pub trig: [(S, S); 3],
    /// The thrust direction b.
    pub b: [S; 3],
    /// The position commands r.
    pub r: [S; 3],
    /// The thrust F (with the mass factor and the excitation).
    pub f: S,
    /// The model's p̈.
    pub acc: [S; 3],
    /// The model's ψ̈.
    pub psi_acc: S,
}

/// The roll and pitch laws' intermediate values ([`attitude_laws`]): ḃ, the jets of sin ψ and
/// cos ψ, the commands' jets (r, ṙ, r̈), Ḟ, the desired angles and the two PD terms.
#[derive(Clone, Copy, Debug)]
pub struct AttitudeTrace<S> {
    /// ḃ.
    pub bd: [S; 3],
    /// (sin ψ, cos ψ) as jets.
    pub psi: (Jet<S>, Jet<S>),
    /// (r, ṙ, r̈) per axis.
    pub rj: [Jet<S>; 3],
    /// Ḟ.
    pub fd: S,
    /// The desired roll and pitch.
    pub rp: RollPitch<S>,
    /// The PD terms `φ̈ᵈ + (φ̇ᵈ − φ̇) k_d + (φᵈ − φ) k_p` and θ's ([`RollPitch::laws`]).
    pub laws: [S; 2],
}

/// A [`Scalar`] the closed loop is evaluated in, and how it forms the roll and pitch laws'
/// PD terms from [`AttitudeInputs`]: by default in `Self`, operation by operation
/// ([`attitude_laws`]). A dual number may form their derivatives another way (one reverse
/// pass, [`crate::model::adjoint`]) as long as the values are those of the `f64` evaluation,
/// bit for bit.
pub trait ControlScalar: Scalar {
    /// The desired roll and pitch (values, with two time derivatives) and the two PD terms.
    #[inline(always)]
    fn roll_pitch_laws(
        inputs: &AttitudeInputs<Self>,
        gains: &Gains,
        x: &Exogenous,
    ) -> ([Jet; 2], [Self; 2]) {
        let t = attitude_laws(inputs, gains, x);
        let value = |a: Jet<Self>| Jet::new(a.v.val(), a.d1.val(), a.d2.val());
        ([value(t.rp.phi), value(t.rp.theta)], t.laws)
    }
}

impl ControlScalar for f64 {}

/// The position loop: the PD commands r = p̈ᵈ + k_d ė + k_p e, the thrust F and the model's
/// p̈ (ψ̈ aside).
#[inline(always)]
fn position_loop<S: Scalar>(
    gains: &Gains,
    theta: &[S; crate::model::quadcopter::P],
    (q, qd): (&[S; N], &[S; N]),
    x: &Exogenous,
    b: &[S; 3],
) -> ([S; 3], S, [S; 3]) {
    let g = gains.g;
    let pd = &x.reference.pos;
    let c = S::cst;
    let r: [S; 3] = core::array::from_fn(|i| {
        c(pd[i][2])
            + (c(pd[i][1]) - qd[i]) * gains.kd_pos[i]
            + (c(pd[i][0]) - q[i]) * gains.kp_pos[i]
    });
    let f0 = r[0] * b[0] + r[1] * b[1] + (r[2] + g) * b[2];
    let f = match gains.mass {
        Some(m) => f0 * m + x.eta[0],
        None => f0 + x.eta[0],
    };
    let mut acc: [S; 3] = core::array::from_fn(|i| theta[0] * f * b[i] - theta[1] * qd[i]);
    acc[2] = acc[2] - theta[8];
    (r, f, acc)
}

/// The roll and pitch laws from [`AttitudeInputs`], with their intermediate values: ḃ and the
/// jets of sin ψ, cos ψ (attitude to first order, ψ to second: Ḟ needs ḃ, the desired angles
/// sin ψ, cos ψ to second order), ṙ, Ḟ, the jerk p⃛ and r̈ (the model's p̈ and p⃛ with Θ held),
/// the desired angles ([`desired_roll_pitch`]) and the PD terms.
#[inline(always)]
pub fn attitude_laws<S: Scalar>(
    a: &AttitudeInputs<S>,
    gains: &Gains,
    x: &Exogenous,
) -> AttitudeTrace<S> {
    let (q, qd, theta) = (a.q, a.qd, a.theta);
    let [(s_phi, c_phi), (s_th, c_th), (s_psi, c_psi)] = a.trig;
    let (spsi, cpsi) = Jet::new(q[5], qd[5], a.psi_acc).sin_cos_of(s_psi, c_psi);
    let (sphi, cphi) = Dual::new(q[3], qd[3]).sin_cos_of(s_phi, c_phi);
    let (sth, cth) = Dual::new(q[4], qd[4]).sin_cos_of(s_th, c_th);
    let (spsi1, cpsi1) = (Dual::new(spsi.v, spsi.d1), Dual::new(cpsi.v, cpsi.d1));
    let bd = [
        (cpsi1 * sth * cphi + spsi1 * sphi).d,
        (spsi1 * sth * cphi - cpsi1 * sphi).d,
        (cth * cphi).d,
    ];
    let (b, r, f, acc) = (&a.b, &a.r, a.f, &a.acc);
    let g = gains.g;
    let pd = &x.reference.pos;
    let c = S::cst;
    let rd: [S; 3] = core::array::from_fn(|i| {
        c(pd[i][3])
            + (c(pd[i][2]) - acc[i]) * gains.kd_pos[i]
            + (c(pd[i][1]) - qd[i]) * gains.kp_pos[i]
    });
    let fd0 = rd[0] * b[0]
        + r[0] * bd[0]
        + rd[1] * b[1]
        + r[1] * bd[1]
        + rd[2] * b[2]
        + (r[2] + g) * bd[2];
    let fd = match gains.mass {
        Some(m) => fd0 * m + x.eta_dot[0],
        None => fd0 + x.eta_dot[0],
    };
    let rj: [Jet<S>; 3] = core::array::from_fn(|i| {
        let jerk = theta[0] * (fd * b[i] + f * bd[i]) - theta[1] * acc[i];
        let rdd = c(pd[i][4])
            + (c(pd[i][3]) - jerk) * gains.kd_pos[i]
            + (c(pd[i][2]) - acc[i]) * gains.kp_pos[i];
        Jet::new(r[i], rd[i], rdd)
    });
    let rp = desired_roll_pitch(&rj, spsi, cpsi, g);
    AttitudeTrace {
        bd,
        psi: (spsi, cpsi),
        rj,
        fd,
        rp,
        laws: rp.laws((q, qd), gains),
    }
}

/// The desired roll and pitch with their exact time derivatives and the jets they are formed
/// from (a reverse pass through them needs those):
/// r_z + g, ‖r + g e_z‖, its ratio `p` = (r_x sψ − r_y cψ)/‖·‖ with φᵈ = arcsin p, and
/// `ratio` = (r_x cψ + r_y sψ)/(r_z + g) with θᵈ = arctan(ratio).
#[derive(Clone, Copy, Debug)]
pub struct RollPitch<S> {
    /// r_z + g.
    pub rz: Jet<S>,
    /// ‖(r_x, r_y, r_z + g)‖.
    pub norm: Jet<S>,
    /// sin φᵈ.
    pub p: Jet<S>,
    /// tan θᵈ.
    pub ratio: Jet<S>,
    /// φᵈ.
    pub phi: Jet<S>,
    /// θᵈ.
    pub theta: Jet<S>,
}

impl<S: Scalar> RollPitch<S> {
    /// The roll and pitch laws' PD terms `φ̈ᵈ + (φ̇ᵈ − φ̇) k_d + (φᵈ − φ) k_p` (and θ's) on a
    /// vehicle at (q, q̇), before the inertia factor and the excitation.
    #[inline(always)]
    pub fn laws(&self, (q, qd): (&[S; N], &[S; N]), gains: &Gains) -> [S; 2] {
        let law = |a: Jet<S>, j: usize| {
            a.d2 + (a.d1 - qd[3 + j]) * gains.kd_att[j] + (a.v - q[3 + j]) * gains.kp_att[j]
        };
        [law(self.phi, 0), law(self.theta, 1)]
    }
}

/// Desired roll and pitch with exact derivatives, from the position commands' jets `rj`, the
/// jets of sin ψ and cos ψ, and the controller's g.
#[inline(always)]
pub fn desired_roll_pitch<S: Scalar>(
    rj: &[Jet<S>; 3],
    spsi: Jet<S>,
    cpsi: Jet<S>,
    g: f64,
) -> RollPitch<S> {
    let rz = rj[2] + g;
    let norm = (rj[0].sq() + rj[1].sq() + rz.sq()).sqrt();
    let p = (rj[0] * spsi - rj[1] * cpsi) / norm;
    let ratio = (rj[0] * cpsi + rj[1] * spsi) / rz;
    RollPitch {
        rz,
        norm,
        p,
        ratio,
        phi: p.asin(),
        theta: ratio.atan(),
    }
}
