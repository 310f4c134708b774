//! The Gauss–Newton law's information step under stabilized forgetting and the covariance it
//! implies: R ← f R + (1 − f) R(0) + h MMᵀ, then P = R⁻¹ by Gauss–Jordan elimination on the
//! diagonally scaled R. Written for the 9×9 matrix the law inverts every integration step:
//! whole-row loops that vectorize, ≈ 3.9 k instructions a step against ≈ 6.6 k for nalgebra's
//! Cholesky factorization and inverse with the loops around them, and more for a sweep on one
//! triangle with half the multiply–adds (its short inner loops stay scalar; performance.md);
//! no allocation.

use crate::model::quadcopter::{P, Theta};

/// R ← f R + diag((1 − f) r0) + h M Mᵀ (`m` a P×C matrix, column-major as nalgebra's).
/// Each (M Mᵀ)_ij is the sum over the columns in their order, the first product first, then
/// times h; (M Mᵀ)_ji is the same products in the same order, so R stays exactly symmetric.
/// Row by row over whole rows (the loops vectorize).
pub fn accumulate<const C: usize>(
    r: &mut [[f64; P]; P],
    r0: &Theta,
    m: &nalgebra::SMatrix<f64, P, C>,
    h: f64,
    f: f64,
) {
    let cols: [[f64; P]; C] = core::array::from_fn(|c| core::array::from_fn(|i| m[(i, c)]));
    for (i, ri) in r.iter_mut().enumerate() {
        let mut mm = cols[0].map(|v| cols[0][i] * v);
        for col in &cols[1..] {
            let a = col[i];
            for (s, v) in mm.iter_mut().zip(col) {
                *s += a * v;
            }
        }
        for (rij, s) in ri.iter_mut().zip(&mm) {
            *rij = f * *rij + s * h;
        }
        ri[i] += (1.0 - f) * r0[i];
    }
}

/// P = R⁻¹ for a symmetric `r`, the rows and columns of the `held` parameters left out (P's
/// are 0 there: the rest is the covariance given them). R is scaled by its diagonal first,
/// A = D R D with D = diag(R)^−½, so the inversion works on entries of comparable size
/// whatever the parameters' units (θ3 ≈ 70 1/(kg·m²), θ8 ≈ 0); A⁻¹ by Gauss–Jordan
/// elimination in place with the pivots in order (no pivoting needed for a symmetric
/// positive definite A: its pivots are the squares of its Cholesky factor's diagonal);
/// P = D ½(A⁻¹ + A⁻ᵀ) D, exactly symmetric.
/// `None` if A is not positive definite in floating point: a pivot not > 0, which a NaN also
/// fails.
pub fn covariance(r: &[[f64; P]; P], held: &[bool; P]) -> Option<[[f64; P]; P]> {
    // D, 0 on a held parameter (whose row and column of A are then set to the identity's).
    let d: Theta = core::array::from_fn(|k| {
        if held[k] {
            0.0
        } else if r[k][k] <= 0.0 {
            1.0
        } else {
            1.0 / r[k][k].sqrt()
        }
    });
    // A = D R D with a held parameter's row and column the identity's; its inverse's other
    // block is then the inverse of the others' block.
    let mut a: [[f64; P]; P] =
        core::array::from_fn(|i| core::array::from_fn(|j| d[i] * r[i][j] * d[j]));
    for k in (0..P).filter(|&k| held[k]) {
        a[k] = [0.0; P];
        a.iter_mut().for_each(|row| row[k] = 0.0);
        a[k][k] = 1.0;
    }
    // Gauss–Jordan on [A | I] in place, whole rows at a time (the loops vectorize): column k
    // of the left part becomes e_k, so its slot holds column k of the right part (the
    // inverse's). Row k is eliminated with the others (no branch in the loop) and then
    // replaced by the scaled pivot row.
    for k in 0..P {
        let pivot = a[k][k];
        if pivot.is_nan() || pivot <= 0.0 {
            return None;
        }
        let inv = 1.0 / pivot;
        let mut rk = a[k];
        rk[k] = 1.0;
        for v in rk.iter_mut() {
            *v *= inv;
        }
        for ai in a.iter_mut() {
            let f = ai[k];
            ai[k] = 0.0;
            for (v, x) in ai.iter_mut().zip(&rk) {
                *v -= f * x;
            }
        }
        a[k] = rk;
    }
    let mut p = [[0.0; P]; P];
    for i in 0..P {
        for j in i..P {
            p[i][j] = d[i] * (0.5 * (a[i][j] + a[j][i])) * d[j];
            p[j][i] = p[i][j];
        }
    }
    // Exactly 0 (not −0) on a held parameter's row and column.
    for k in (0..P).filter(|&k| held[k]) {
        p[k] = [0.0; P];
        p.iter_mut().for_each(|row| row[k] = 0.0);
    }
    Some(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SMatrix;

    /// A random symmetric positive definite R with diagonal entries spread over ten orders of
    /// magnitude (as the parameters' units make them), from a fixed seed.
    fn information(seed: u64, n_cols: usize) -> [[f64; P]; P] {
        let mut state = seed;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let scale: Theta = core::array::from_fn(|_| libm::pow(10.0, 5.0 * uniform()));
        let mut r = [[0.0; P]; P];
        for _ in 0..n_cols {
            let v: Theta = core::array::from_fn(|k| uniform() * scale[k]);
            for i in 0..P {
                for j in 0..P {
                    r[i][j] += v[i] * v[j];
                }
            }
        }
        r
    }

    #[test]
    fn the_covariance_is_the_inverse_of_the_information() {
        for seed in 0..200 {
            let r = information(seed, 12);
            let p = covariance(&r, &[false; P]).expect("positive definite");
            let rm = SMatrix::<f64, P, P>::from_fn(|i, j| r[i][j]);
            let pm = SMatrix::<f64, P, P>::from_fn(|i, j| p[i][j]);
            // D R P D⁻¹ = I in the scaled coordinates, where its entries are comparable.
            let d = SMatrix::<f64, P, P>::from_fn(
                |i, j| {
                    if i == j { 1.0 / r[i][i].sqrt() } else { 0.0 }
                },
            );
            let di = d.try_inverse().unwrap();
            let e = d * rm * pm * di - SMatrix::<f64, P, P>::identity();
            let scaled = d * rm * d;
            let cond = scaled.norm() * scaled.try_inverse().unwrap().norm();
            assert!(
                e.abs().max() < 1e-15 * cond,
                "seed {seed}: {:e}, cond {cond:e}",
                e.abs().max()
            );
            for i in 0..P {
                for j in 0..P {
                    assert_eq!(p[i][j].to_bits(), p[j][i].to_bits());
                }
            }
        }
    }

    #[test]
    fn a_held_parameter_is_left_out_and_its_row_is_zero() {
        let r = information(7, 12);
        let mut held = [false; P];
        held[P - 1] = true;
        held[2] = true;
        let p = covariance(&r, &held).unwrap();
        let kept: Vec<usize> = (0..P).filter(|&k| !held[k]).collect();
        let sub = nalgebra::DMatrix::from_fn(kept.len(), kept.len(), |a, b| r[kept[a]][kept[b]]);
        let want = sub.try_inverse().unwrap();
        for (a, &i) in kept.iter().enumerate() {
            for (b, &j) in kept.iter().enumerate() {
                let scale = (want[(a, a)] * want[(b, b)]).sqrt();
                assert!((p[i][j] - want[(a, b)]).abs() < 1e-9 * scale);
            }
        }
        for k in [2, P - 1] {
            assert!((0..P).all(|j| p[k][j] == 0.0 && p[j][k] == 0.0));
        }
    }

    #[test]
    fn an_indefinite_or_nan_information_is_refused() {
        let mut r = information(3, 12);
        r[4][4] = -1.0;
        assert!(covariance(&r, &[false; P]).is_none());
        let mut r = information(3, 12);
        r[1][5] = f64::NAN;
        r[5][1] = f64::NAN;
        assert!(covariance(&r, &[false; P]).is_none());
        // Rank 5 < 9: singular.
        let r = information(3, 5);
        let p = covariance(&r, &[false; P]);
        assert!(p.is_none() || p.unwrap().iter().flatten().any(|v| v.abs() > 1e10));
    }

    #[test]
    fn accumulate_equals_the_matrix_expression() {
        let mut r = information(11, 12);
        let r_before = r;
        let r0: Theta = core::array::from_fn(|k| 0.5 + k as f64);
        let m = SMatrix::<f64, P, 12>::from_fn(|i, c| libm::sin((i * 12 + c) as f64 * 0.37));
        let (h, f) = (1e-3, 0.999);
        accumulate(&mut r, &r0, &m, h, f);
        let add = m * m.transpose() * h;
        for i in 0..P {
            for j in 0..P {
                let want =
                    f * r_before[i][j] + add[(i, j)] + if i == j { (1.0 - f) * r0[i] } else { 0.0 };
                assert!((r[i][j] - want).abs() <= 1e-15 * want.abs().max(1.0));
            }
        }
    }
}
