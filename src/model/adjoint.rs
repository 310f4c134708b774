//! The roll and pitch laws of a [`Grad`] by one reverse pass.
//!
//! The attitude laws' PD terms `L_φ = φ̈ᵈ + (φ̇ᵈ − φ̇) k_d + (φᵈ − φ) k_p` (and `L_θ`) need the
//! desired angles to second order in time, hence ṙ, r̈, Ḟ, the model's jerk and ḃ: carried
//! forward in K-direction dual numbers, about 110 of their products per evaluation, most of
//! the closed loop's cost. Here those intermediate values are evaluated in `f64`
//! ([`attitude_laws`], the same operations as the `f64` path, so the same bits), each law's
//! gradient with respect to the [`AttitudeInputs`] the closed loop has already formed as dual
//! numbers (φ, θ, ψ, q̇, ψ̈, r, p̈, b, F, θ1, θ2: 22 numbers) comes from one reverse sweep
//! ([`adjoints`] through the desired angles, [`sweep`] through the position loop and ḃ), and
//! each law's K directional derivatives are that gradient applied to the inputs' tangents:
//! 2 × 22 × K products.
//!
//! Every jet operation's linearization is a product by a fixed jet: for a function f,
//! δ(f∘x) = δx · (f′∘x) in jet arithmetic, and for a quotient δ(x/y) = (δx − (x/y)·δy)·(1/y).
//! The adjoint of δx ↦ δx·w is [`transpose`]; first-order dual numbers are jets whose second
//! derivative is not used.

use crate::model::ad::Grad;
use crate::model::controller::{
    AttitudeInputs, AttitudeTrace, ControlScalar, Exogenous, Gains, RollPitch, attitude_laws,
};
use crate::model::jet::Jet;
use crate::model::quadcopter::N;

/// The adjoint of the jet product δx ↦ δx·w at the output adjoint `o`: ∂⟨o, x·w⟩/∂x.
#[inline(always)]
fn transpose(w: Jet, o: Jet) -> Jet {
    Jet::new(
        o.v * w.v + o.d1 * w.d1 + o.d2 * w.d2,
        o.d1 * w.v + o.d2 * 2.0 * w.d1,
        o.d2 * w.v,
    )
}

/// The adjoints of the five input jets [r_x, r_y, r_z, sin ψ, cos ψ] for L_φ and L_θ.
type Adjoints = [[Jet; 5]; 2];

/// The gradients of L_φ and L_θ with respect to the commands' jets `r` and (sin ψ, cos ψ)'s
/// `(s, c)`, at the desired angles `d` they give, seeded by each axis's (k_p, k_d, 1).
#[inline(always)]
fn adjoints(r: &[Jet; 3], (s, c): (Jet, Jet), d: &RollPitch<f64>, gains: &Gains) -> Adjoints {
    let one = Jet::constant(1.0);
    let seed = |j: usize| Jet::new(gains.kp_att[j], gains.kd_att[j], 1.0);
    // φᵈ = asin p, p = u/‖·‖, u = r_x s − r_y c, ‖·‖ = √(r_x² + r_y² + r_z'²), r_z' = r_z + g.
    let inv_norm = one / d.norm;
    let p_bar = transpose(one / (one - d.p * d.p).sqrt(), seed(0));
    let u_bar = transpose(inv_norm, p_bar);
    let norm_bar = -transpose(d.p, u_bar);
    let sq_bar = transpose(inv_norm * 0.5, norm_bar);
    let phi = [
        transpose(r[0] * 2.0, sq_bar) + transpose(s, u_bar),
        transpose(r[1] * 2.0, sq_bar) - transpose(c, u_bar),
        transpose(d.rz * 2.0, sq_bar),
        transpose(r[0], u_bar),
        -transpose(r[1], u_bar),
    ];
    // θᵈ = atan m/r_z', m = r_x c + r_y s.
    let ratio_bar = transpose(one / (d.ratio * d.ratio + 1.0), seed(1));
    let m_bar = transpose(one / d.rz, ratio_bar);
    let theta = [
        transpose(c, m_bar),
        transpose(s, m_bar),
        -transpose(d.ratio, m_bar),
        transpose(r[1], m_bar),
        transpose(r[0], m_bar),
    ];
    [phi, theta]
}

/// Per law (L_φ, L_θ), the adjoints of the [`AttitudeInputs`] it depends on: the angles φ, θ,
/// ψ, all six rates, ψ̈, the commands r, the model's p̈, b, F, θ1 and θ2.
#[derive(Clone, Copy, Debug, Default)]
struct InputAdjoints {
    angles: [f64; 3],
    qd: [f64; N],
    psi_acc: f64,
    r: [f64; 3],
    acc: [f64; 3],
    b: [f64; 3],
    f: f64,
    theta: [f64; 2],
}

/// One law's reverse sweep from the adjoints `bar` of its commands' jets and of (sin ψ, cos ψ)
/// (from [`adjoints`]) back to the [`AttitudeInputs`], through the position loop's ṙ, Ḟ, p⃛, r̈
/// and the attitude's ḃ, for the law of axis `j` (0: roll, 1: pitch).
#[inline(always)]
fn sweep(
    a: &AttitudeInputs<f64>,
    t: &AttitudeTrace<f64>,
    bar: &[Jet; 5],
    j: usize,
    gains: &Gains,
) -> InputAdjoints {
    let mut out = InputAdjoints::default();
    // The law's own −k_d φ̇ − k_p φ.
    out.angles[j] -= gains.kp_att[j];
    out.qd[3 + j] -= gains.kd_att[j];
    // r̈ = p⁗ᵈ + (p⃛ᵈ − p⃛) k_d + (p̈ᵈ − p̈) k_p, p⃛ = θ1 (Ḟ b + F ḃ) − θ2 p̈.
    let (th1, th2) = (a.theta[0], a.theta[1]);
    let mut rd_bar = [0.0; 3];
    let mut bd_bar = [0.0; 3];
    let mut fd_bar = 0.0;
    for i in 0..3 {
        let (kp, kd) = (gains.kp_pos[i], gains.kd_pos[i]);
        let jerk_bar = -kd * bar[i].d2;
        out.acc[i] = -kp * bar[i].d2 - th2 * jerk_bar;
        out.theta[1] -= jerk_bar * a.acc[i];
        out.theta[0] += jerk_bar * (t.fd * a.b[i] + a.f * t.bd[i]);
        fd_bar += th1 * jerk_bar * a.b[i];
        out.f += th1 * jerk_bar * t.bd[i];
        out.b[i] = th1 * jerk_bar * t.fd;
        bd_bar[i] = th1 * jerk_bar * a.f;
        rd_bar[i] = bar[i].d1;
        out.r[i] = bar[i].v;
    }
    // Ḟ = m_c (Σ ṙ_i b_i + r'_i ḃ_i) + η̇_F, r' = r + g e_z.
    let fd0_bar = gains.mass.map_or(fd_bar, |m| fd_bar * m);
    for i in 0..3 {
        let ri = if i == 2 { a.r[2] + gains.g } else { a.r[i] };
        rd_bar[i] += fd0_bar * a.b[i];
        out.b[i] += fd0_bar * t.rj[i].d1;
        out.r[i] += fd0_bar * t.bd[i];
        bd_bar[i] += fd0_bar * ri;
        // ṙ = p⃛ᵈ + (p̈ᵈ − p̈) k_d + (ṗᵈ − ṗ) k_p.
        out.acc[i] -= gains.kd_pos[i] * rd_bar[i];
        out.qd[i] -= gains.kp_pos[i] * rd_bar[i];
    }
    // ḃ through the dual numbers of b = [cψ sθ cφ + sψ sφ, sψ sθ cφ − cψ sφ, cθ cφ].
    let [(s_phi, c_phi), (s_th, c_th), _] = a.trig;
    let dual =
        |s: f64, c: f64, rate: f64| (Jet::new(s, c * rate, 0.0), Jet::new(c, -s * rate, 0.0));
    let (sphi, cphi) = dual(s_phi, c_phi, a.qd[3]);
    let (sth, cth) = dual(s_th, c_th, a.qd[4]);
    let (spsi, cpsi) = t.psi;
    let first = |x: Jet| Jet::new(x.v, x.d1, 0.0);
    let (sp, cp) = (first(spsi), first(cpsi));
    let seed = |d: f64| Jet::new(0.0, d, 0.0);
    let (b0, b1, b2) = (seed(bd_bar[0]), seed(bd_bar[1]), seed(bd_bar[2]));
    let (u0, u1) = (cp * sth, sp * sth);
    let (u0_bar, u1_bar) = (transpose(cphi, b0), transpose(cphi, b1));
    let cphi_bar = transpose(u0, b0) + transpose(u1, b1) + transpose(cth, b2);
    let sphi_bar = transpose(sp, b0) - transpose(cp, b1);
    let cth_bar = transpose(cphi, b2);
    let sth_bar = transpose(cp, u0_bar) + transpose(sp, u1_bar);
    let sp_bar = transpose(sphi, b0) + transpose(sth, u1_bar);
    let cp_bar = transpose(sth, u0_bar) - transpose(sphi, b1);
    let phi_bar = transpose(cphi, sphi_bar) - transpose(sphi, cphi_bar);
    let th_bar = transpose(cth, sth_bar) - transpose(sth, cth_bar);
    // ψ as a jet: sin ψ, cos ψ to second order (the desired angles) and first (ḃ).
    let s_bar = bar[3] + Jet::new(sp_bar.v, sp_bar.d1, 0.0);
    let c_bar = bar[4] + Jet::new(cp_bar.v, cp_bar.d1, 0.0);
    let psi_bar = transpose(cpsi, s_bar) - transpose(spsi, c_bar);
    out.angles[0] += phi_bar.v;
    out.qd[3] += phi_bar.d1;
    out.angles[1] += th_bar.v;
    out.qd[4] += th_bar.d1;
    out.angles[2] += psi_bar.v;
    out.qd[5] += psi_bar.d1;
    out.psi_acc += psi_bar.d2;
    out
}

impl<const K: usize> ControlScalar for Grad<K> {
    /// The values as the `f64` path forms them, bit for bit; each PD term's derivatives as its
    /// gradient with respect to the [`AttitudeInputs`] (one reverse sweep, [`sweep`]) applied
    /// to their tangents. Equal to the forward evaluation
    /// ([`crate::model::controller::attitude_laws`] in `Grad<K>`) up to the order of the sums.
    #[inline(always)]
    fn roll_pitch_laws(
        a: &AttitudeInputs<Self>,
        gains: &Gains,
        x: &Exogenous,
    ) -> ([Jet; 2], [Self; 2]) {
        let v = |g: &Self| g.v;
        let (q, qd) = (a.q.map(|g| g.v), a.qd.map(|g| g.v));
        let theta = a.theta.map(|g| g.v);
        let f = AttitudeInputs {
            q: &q,
            qd: &qd,
            theta: &theta,
            trig: a.trig.map(|(s, c)| (s.v, c.v)),
            b: a.b.each_ref().map(v),
            r: a.r.each_ref().map(v),
            f: a.f.v,
            acc: a.acc.each_ref().map(v),
            psi_acc: a.psi_acc.v,
        };
        let t = attitude_laws(&f, gains, x);
        let bars = adjoints(&t.rj, t.psi, &t.rp, gains);
        let w = [
            sweep(&f, &t, &bars[0], 0, gains),
            sweep(&f, &t, &bars[1], 1, gains),
        ];
        // Both laws' directional derivatives in one pass over the inputs' tangents.
        let (mut g0, mut g1) = ([0.0; K], [0.0; K]);
        let mut add = |(b0, b1): (f64, f64), x: &Self| {
            for k in 0..K {
                g0[k] += b0 * x.g[k];
                g1[k] += b1 * x.g[k];
            }
        };
        let pair = |f: fn(&InputAdjoints) -> f64| (f(&w[0]), f(&w[1]));
        for i in 0..3 {
            add((w[0].angles[i], w[1].angles[i]), &a.q[3 + i]);
            add((w[0].r[i], w[1].r[i]), &a.r[i]);
            add((w[0].acc[i], w[1].acc[i]), &a.acc[i]);
            add((w[0].b[i], w[1].b[i]), &a.b[i]);
        }
        for i in 0..N {
            add((w[0].qd[i], w[1].qd[i]), &a.qd[i]);
        }
        add(pair(|w| w.psi_acc), &a.psi_acc);
        add(pair(|w| w.f), &a.f);
        add(pair(|w| w.theta[0]), &a.theta[0]);
        add(pair(|w| w.theta[1]), &a.theta[1]);
        (
            [t.rp.phi, t.rp.theta],
            [
                Grad {
                    v: t.laws[0],
                    g: g0,
                },
                Grad {
                    v: t.laws[1],
                    g: g1,
                },
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::jet::Scalar;

    /// A deterministic pseudo-random number in [−1, 1).
    fn noise(k: usize) -> f64 {
        let x = (k as u64)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .rotate_left(17);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// The reverse pass gives the forward evaluation's values bit for bit and its K = 7
    /// directional derivatives to 1e-12 relative, at random states, commands, references and
    /// tangents, with the printed gains and with a mass factor and other gains.
    #[test]
    fn the_reverse_pass_equals_the_forward_one() {
        use crate::model::controller::{ReferenceSample, attitude_laws};
        use crate::model::quadcopter::P;
        type G = Grad<7>;
        let mut k = 0;
        let mut next = || {
            k += 1;
            noise(k)
        };
        for case in 0..300 {
            let mut gains = Gains::default();
            if case % 2 == 1 {
                gains.kp_att = [3.1, 0.7, 1.0];
                gains.kd_att = [9.0, 2.5, 1.0];
                gains.kp_pos = [0.4, 1.1, 2.0];
                gains.kd_pos = [1.9, 0.6, 1.2];
                gains.g = 9.80665;
                gains.mass = Some(1.7);
            }
            let mut grad = |scale: f64| G {
                v: scale * next(),
                g: core::array::from_fn(|_| next()),
            };
            let q: [G; N] = core::array::from_fn(|_| grad(0.6));
            let qd: [G; N] = core::array::from_fn(|_| grad(0.8));
            let theta: [G; P] = core::array::from_fn(|_| grad(2.0));
            let b = [grad(0.3), grad(0.3), grad(1.0) + 1.0];
            let (r, acc) = (
                [grad(2.0), grad(2.0), grad(2.0)],
                [grad(2.0), grad(2.0), grad(2.0)],
            );
            let (f, psi_acc) = (grad(3.0) + 9.0, grad(1.0));
            let pos = core::array::from_fn(|_| core::array::from_fn(|_| next()));
            let x = Exogenous {
                reference: ReferenceSample { pos, yaw: [0.0; 3] },
                eta_dot: [next(), 0.0, 0.0, 0.0],
                ..Exogenous::default()
            };
            let inputs = AttitudeInputs {
                q: &q,
                qd: &qd,
                theta: &theta,
                trig: core::array::from_fn(|j| q[3 + j].sin_cos()),
                b,
                r,
                f,
                acc,
                psi_acc,
            };
            let (d_rev, l_rev) = G::roll_pitch_laws(&inputs, &gains, &x);
            let fwd = attitude_laws(&inputs, &gains, &x);
            let value = |a: Jet<G>| Jet::new(a.v.v, a.d1.v, a.d2.v);
            assert_eq!(d_rev, [value(fwd.rp.phi), value(fwd.rp.theta)]);
            for j in 0..2 {
                assert_eq!(l_rev[j].v.to_bits(), fwd.laws[j].val().to_bits());
                let scale = fwd.laws[j].g.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
                for (a, b) in l_rev[j].g.iter().zip(&fwd.laws[j].g) {
                    assert!(
                        (a - b).abs() <= 1e-12 * scale,
                        "case {case}, law {j}: {a} vs {b}"
                    );
                }
            }
        }
    }
}
