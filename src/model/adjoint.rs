//! The roll and pitch laws of a [`Grad`] by one reverse pass through the desired angles.
//!
//! The attitude laws' PD terms `L_φ = φ̈ᵈ + (φ̇ᵈ − φ̇) k_d + (φᵈ − φ) k_p` (and `L_θ`) depend
//! on the state and Θ̂ through 15 numbers: the jets (r, ṙ, r̈) of the three position commands
//! and the jets of sin ψ and cos ψ. Carried forward, the second-order jets of φᵈ and θᵈ cost
//! about 70 products of K-direction dual numbers per evaluation, half the closed loop's.
//! Here the values are evaluated in `f64` ([`desired_roll_pitch`], the same operations as the
//! `f64` path, so the same bits), the two gradients ∂L/∂(those 15 numbers) come from one
//! reverse sweep each through the jet operations, and each L's K directional derivatives are
//! that gradient applied to the 15 inputs' tangents: 2 × 15 × K products instead.
//!
//! Every jet operation's linearization is a product by a fixed jet: for a function f,
//! δ(f∘x) = δx · (f′∘x) in jet arithmetic, and for a quotient δ(x/y) = (δx − (x/y)·δy)·(1/y).
//! The adjoint of δx ↦ δx·w is [`transpose`].

use crate::model::ad::Grad;
use crate::model::controller::{ControlScalar, Gains, desired_roll_pitch};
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

fn add(a: Jet, b: Jet) -> Jet {
    a + b
}

fn neg(a: Jet) -> Jet {
    -a
}

/// The adjoints of the five input jets [r_x, r_y, r_z, sin ψ, cos ψ] for L_φ and L_θ.
type Adjoints = [[Jet; 5]; 2];

/// The gradients of L_φ and L_θ with respect to the commands' jets `r` and (sin ψ, cos ψ)'s
/// `(s, c)`, at the values `d` of the desired angles, seeded by each axis's (k_p, k_d, 1).
fn adjoints(r: &[Jet; 3], (s, c): (Jet, Jet), gains: &Gains) -> Adjoints {
    let d = desired_roll_pitch(r, s, c, gains.g);
    let one = Jet::constant(1.0);
    let seed = |j: usize| Jet::new(gains.kp_att[j], gains.kd_att[j], 1.0);
    // φᵈ = asin p, p = u/‖·‖, u = r_x s − r_y c, ‖·‖ = √(r_x² + r_y² + r_z'²), r_z' = r_z + g.
    let inv_norm = one / d.norm;
    let p_bar = transpose(one / (one - d.p * d.p).sqrt(), seed(0));
    let u_bar = transpose(inv_norm, p_bar);
    let norm_bar = neg(transpose(d.p, u_bar));
    let sq_bar = transpose(inv_norm * 0.5, norm_bar);
    let phi = [
        add(transpose(r[0] * 2.0, sq_bar), transpose(s, u_bar)),
        add(transpose(r[1] * 2.0, sq_bar), neg(transpose(c, u_bar))),
        transpose(d.rz * 2.0, sq_bar),
        transpose(r[0], u_bar),
        neg(transpose(r[1], u_bar)),
    ];
    // θᵈ = atan m/r_z', m = r_x c + r_y s.
    let ratio_bar = transpose(one / (d.ratio * d.ratio + 1.0), seed(1));
    let m_bar = transpose(one / d.rz, ratio_bar);
    let theta = [
        transpose(c, m_bar),
        transpose(s, m_bar),
        neg(transpose(d.ratio, m_bar)),
        transpose(r[1], m_bar),
        transpose(r[0], m_bar),
    ];
    [phi, theta]
}

impl<const K: usize> ControlScalar for Grad<K> {
    /// The values as the `f64` path forms them, bit for bit; each PD term's derivatives as its
    /// gradient (one reverse sweep, [`adjoints`]) applied to the 15 inputs' tangents, minus
    /// k_d·δφ̇ + k_p·δφ. Equal to the forward evaluation
    /// ([`crate::model::controller::roll_pitch_laws_forward`]) up to the order of the sums.
    #[inline(always)]
    fn roll_pitch_laws(
        rj: &[Jet<Self>; 3],
        (s, c): (Jet<Self>, Jet<Self>),
        (q, qd): (&[Self; N], &[Self; N]),
        gains: &Gains,
    ) -> ([Jet; 2], [Self; 2]) {
        let value = |a: &Jet<Self>| Jet::new(a.v.v, a.d1.v, a.d2.v);
        let r = rj.each_ref().map(value);
        let (sv, cv) = (value(&s), value(&c));
        let f64_q: [f64; N] = q.map(|x| x.v);
        let f64_qd: [f64; N] = qd.map(|x| x.v);
        let (desired, laws) = crate::model::controller::roll_pitch_laws_forward(
            &r,
            (sv, cv),
            (&f64_q, &f64_qd),
            gains,
        );
        let bars = adjoints(&r, (sv, cv), gains);
        let inputs = [&rj[0], &rj[1], &rj[2], &s, &c];
        let law = |j: usize| {
            let mut g = [0.0; K];
            for (bar, x) in bars[j].iter().zip(inputs) {
                for (k, gk) in g.iter_mut().enumerate() {
                    *gk += bar.v * x.v.g[k] + bar.d1 * x.d1.g[k] + bar.d2 * x.d2.g[k];
                }
            }
            let (kd, kp) = (gains.kd_att[j], gains.kp_att[j]);
            let (dq, dqd) = (&q[3 + j].g, &qd[3 + j].g);
            for (k, gk) in g.iter_mut().enumerate() {
                *gk -= dqd[k] * kd + dq[k] * kp;
            }
            Grad { v: laws[j], g }
        };
        (desired, [law(0), law(1)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::controller::roll_pitch_laws_forward;
    use crate::model::jet::Scalar;

    /// A deterministic pseudo-random number in [−1, 1).
    fn noise(k: usize) -> f64 {
        let x = (k as u64)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .rotate_left(17);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// The reverse pass gives the forward evaluation's values bit for bit and its K = 7
    /// directional derivatives to 1e-12 relative, at random commands, yaw and tangents, with
    /// the printed gains and with scaled ones.
    #[test]
    fn the_reverse_pass_equals_the_forward_one() {
        type G = Grad<7>;
        let mut k = 0;
        let mut next = || {
            k += 1;
            noise(k)
        };
        for case in 0..200 {
            let mut gains = Gains::default();
            if case % 2 == 1 {
                gains.kp_att = [3.1, 0.7, 1.0];
                gains.kd_att = [9.0, 2.5, 1.0];
                gains.g = 9.80665;
            }
            let mut grad = |scale: f64| G {
                v: scale * next(),
                g: core::array::from_fn(|_| next()),
            };
            let mut jet = |scale: f64| Jet::new(grad(scale), grad(scale), grad(scale));
            let rj = [jet(3.0), jet(3.0), jet(3.0)];
            let psi = jet(3.0);
            let (s, c) = psi.sin_cos();
            let q: [G; N] = core::array::from_fn(|_| grad(0.5));
            let qd: [G; N] = core::array::from_fn(|_| grad(0.5));
            let (d_rev, l_rev) = G::roll_pitch_laws(&rj, (s, c), (&q, &qd), &gains);
            let (d_fwd, l_fwd) = roll_pitch_laws_forward(&rj, (s, c), (&q, &qd), &gains);
            assert_eq!(d_rev, d_fwd);
            for j in 0..2 {
                assert_eq!(l_rev[j].v.to_bits(), l_fwd[j].val().to_bits());
                let scale = l_fwd[j].g.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
                for (a, b) in l_rev[j].g.iter().zip(&l_fwd[j].g) {
                    assert!((a - b).abs() <= 1e-12 * scale, "case {case}: {a} vs {b}");
                }
            }
        }
    }
}
