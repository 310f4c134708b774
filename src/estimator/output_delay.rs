//! The sensors' latency in a CLOE case's output map (`gauss_newton.latency`): the model's
//! predicted measurement is its own output δ̂ earlier, ŷ(t) = [w, ẇ](t − δ̂), with the
//! sensitivities ∂ŷ/∂Θ̂ = S(t − δ̂) and ∂ŷ/∂δ̂ = −d[w, ẇ]/dt at t − δ̂.
//!
//! The model's past is kept at its RK4 stages over the deepest latency the law allows, and
//! interpolated between a stage's states of two consecutive steps by cubic Hermite polynomials
//! on the values and their derivatives ([w, ẇ] with [ẇ, ẅ], S with Ṡ): exact to O(h⁴), and
//! carrying the stage's own integration error as the drone's sensed stage state does (the law
//! compares them at every stage). Interpolated between step starts instead, the stage error
//! of the drone's sensed state (O(h²)) is left unmatched: measured at 1 ms, θ3 4.9 of its
//! bounds off, against 0.75 this way (seed 1). A Taylor expansion in δ̂
//! (w − δ̂ ẇ + δ̂²/2 ẅ) is not enough: the `robust` flight's attitude information lies at tens
//! of hertz, where ω·δ̂ is not small at a millisecond (measured with the latency known: Case
//! 1's θ3 still 2.7 % off at 1 ms and 193 % at 5 ms, against 0.04 % without a latency).
//!
//! A latency below one step interpolates between the stage's state of the previous step and
//! the stage being evaluated; a negative one (δ̂ ≥ −h, allowed so that an estimate near 0 is
//! not biased by a bound) extrapolates them. Before the model's
//! start its past is its start at rest, as the sensors report the drone's start before the
//! latency has passed ([`crate::inputs::latency`]).

use crate::model::quadcopter::{N, P};

/// Components of [w, ẇ].
pub const Z: usize = 2 * N;
/// Components of S (rows w, then ẇ; 12×9 row-major).
pub const SD: usize = 2 * N * P;

/// A point of the model's trajectory: [w, ẇ] and its time derivative [ẇ, ẅ], S and Ṡ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// [w, ẇ] (m, rad; m/s, rad/s).
    pub z: [f64; Z],
    /// [ẇ, ẅ].
    pub dz: [f64; Z],
    /// S = ∂[w, ẇ]/∂Θ̂.
    pub s: [f64; SD],
    /// Ṡ.
    pub ds: [f64; SD],
}

impl Point {
    /// The model at rest at `z`, with no sensitivity.
    pub fn at_rest(z: &[f64; Z]) -> Self {
        Self {
            z: *z,
            dz: [0.0; Z],
            s: [0.0; SD],
            ds: [0.0; SD],
        }
    }
}

/// The point of a model at [w, ẇ] = (`w`, `wd`) with ẅ = `acc`, S = `s` (12×9 row-major)
/// and the ẇ rows of Ṡ, S_ẅ = `sacc` (6×9): Ṡ's w rows are S's ẇ rows.
pub fn point(w: &[f64], wd: &[f64], acc: &[f64], s: &[f64], sacc: &[f64]) -> Point {
    let mut p = Point::at_rest(&[0.0; Z]);
    p.z[..N].copy_from_slice(&w[..N]);
    p.z[N..].copy_from_slice(&wd[..N]);
    p.dz[..N].copy_from_slice(&wd[..N]);
    p.dz[N..].copy_from_slice(&acc[..N]);
    p.s.copy_from_slice(&s[..SD]);
    p.ds[..N * P].copy_from_slice(&s[N * P..SD]);
    p.ds[N * P..].copy_from_slice(&sacc[..N * P]);
    p
}

/// The predicted measurement at one query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delayed {
    /// ŷ = [w, ẇ](t − δ̂).
    pub y: [f64; Z],
    /// ∂ŷ/∂Θ̂ = S(t − δ̂).
    pub s: [f64; SD],
    /// ∂ŷ/∂δ̂ = −dŷ/dt (s⁻¹ times ŷ's units).
    pub d_delta: [f64; Z],
}

impl Delayed {
    /// The output errors q − ŷ and q̇ − ŷ̇ of measurements `mq`, `mqd`.
    pub fn errors(&self, mq: &[f64; N], mqd: &[f64; N]) -> ([f64; N], [f64; N]) {
        (
            core::array::from_fn(|i| mq[i] - self.y[i]),
            core::array::from_fn(|i| mqd[i] - self.y[N + i]),
        )
    }
}

/// The cubic Hermite basis at u ∈ [0, 1] (values, then d/du).
fn basis(u: f64) -> ([f64; 4], [f64; 4]) {
    let (u2, u3) = (u * u, u * u * u);
    (
        [
            2.0 * u3 - 3.0 * u2 + 1.0,
            u3 - 2.0 * u2 + u,
            -2.0 * u3 + 3.0 * u2,
            u3 - u2,
        ],
        [
            6.0 * u2 - 6.0 * u,
            3.0 * u2 - 4.0 * u + 1.0,
            -6.0 * u2 + 6.0 * u,
            3.0 * u2 - 2.0 * u,
        ],
    )
}

/// The model's past at its RK4 stages over the last `depth` steps.
#[derive(Clone, Debug)]
pub struct OutputDelay {
    /// Per step, the model at its four stages.
    ring: Vec<[Point; 4]>,
    /// The slot the next step goes to (the oldest).
    next: usize,
    /// The step (s).
    h: f64,
}

impl OutputDelay {
    /// The past of a model starting at `start`, kept over `depth` ≥ 2 steps of `h` s.
    pub fn new(depth: usize, h: f64, start: &[f64; Z]) -> Self {
        Self {
            ring: vec![[Point::at_rest(start); 4]; depth.max(2)],
            next: 0,
            h,
        }
    }

    /// The depth a law with latency prior (mean, σ) keeps at step `h`: its mean + 6 σ, and two
    /// steps more.
    pub fn depth_for(mean: f64, sd: f64, h: f64) -> usize {
        ((mean + 6.0 * sd) / h).ceil() as usize + 2
    }

    /// The largest latency it can give (s).
    pub fn max_delay(&self) -> f64 {
        (self.ring.len() - 1) as f64 * self.h
    }

    /// Records the model at the four stages of the step just taken.
    pub fn push(&mut self, stages: &[Point; 4]) {
        self.ring[self.next] = *stages;
        self.next = (self.next + 1) % self.ring.len();
    }

    /// The model at the last stage of the step just taken (at rest before the first step): its
    /// derivatives are those the model's point at the current step's start takes before that
    /// step's own are computed.
    pub fn last_stage(&self) -> &Point {
        self.back(1, 3)
    }

    /// Stage `j` of the step `m` ≥ 1 steps before the current one.
    fn back(&self, m: usize, j: usize) -> &Point {
        let n = self.ring.len();
        &self.ring[(self.next + n - m.min(n)) % n][j]
    }

    /// The model's output δ̂ = `delta` s before RK4 stage `j` of the current step, `now` the
    /// model at that stage. Interpolated between the model's stage-j states of consecutive
    /// steps, so that it carries the same stage error as the sensors' stage-j state of the
    /// drone ([`crate::inputs::latency`]): at δ̂ = D·h exactly the model's stage j of D steps
    /// before.
    pub fn at(&self, delta: f64, j: usize, now: &Point) -> Delayed {
        let h = self.h;
        let r = delta.min(self.max_delay()) / h;
        // Between m + 1 and m steps back (m = 0: the current stage), u from the older end.
        let m = (r.floor().max(0.0) as usize).min(self.ring.len() - 1);
        let u = 1.0 - (r - m as f64);
        let b = if m == 0 { now } else { self.back(m, j) };
        let a = self.back(m + 1, j);
        let (v, d) = basis(u);
        let mut out = Delayed {
            y: [0.0; Z],
            s: [0.0; SD],
            d_delta: [0.0; Z],
        };
        for i in 0..Z {
            let (x0, x1) = (a.z[i], b.z[i]);
            let (m0, m1) = (h * a.dz[i], h * b.dz[i]);
            out.y[i] = v[0] * x0 + v[1] * m0 + v[2] * x1 + v[3] * m1;
            out.d_delta[i] = -(d[0] * x0 + d[1] * m0 + d[2] * x1 + d[3] * m1) / h;
        }
        for k in 0..SD {
            let (m0, m1) = (h * a.ds[k], h * b.ds[k]);
            out.s[k] = v[0] * a.s[k] + v[1] * m0 + v[2] * b.s[k] + v[3] * m1;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trajectory whose components are cubics in t (which the interpolation reproduces
    /// exactly) at times t_k = k·h, with its derivatives.
    fn point(t: f64) -> Point {
        let f = |i: usize, t: f64| (0.3 + 0.01 * i as f64) * t * t * t - 0.5 * t * t + i as f64 * t;
        let df = |i: usize, t: f64| 3.0 * (0.3 + 0.01 * i as f64) * t * t - t + i as f64;
        Point {
            z: core::array::from_fn(|i| f(i, t)),
            dz: core::array::from_fn(|i| df(i, t)),
            s: core::array::from_fn(|j| f(j % 7, t) - 2.0),
            ds: core::array::from_fn(|j| df(j % 7, t)),
        }
    }

    #[test]
    fn a_cubic_past_is_given_back_exactly_with_its_derivative() {
        let h = 0.01;
        let offset = [0.0, 0.5 * h, 0.5 * h, h];
        let stages = |t: f64| core::array::from_fn::<Point, 4, _>(|j| point(t + offset[j]));
        let mut d = OutputDelay::new(8, h, &point(0.0).z);
        for k in 0..20 {
            d.push(&stages(k as f64 * h));
        }
        // The current step starts at t = 0.2.
        let t0 = 0.2;
        for j in 0..4 {
            let now = point(t0 + offset[j]);
            for delta in [-0.9 * h, 0.0, 0.3 * h, h, 1.7 * h, 4.2 * h, 6.0 * h] {
                let got = d.at(delta, j, &now);
                let want = point(t0 + offset[j] - delta);
                for i in 0..Z {
                    let tol = 1e-12 * (1.0 + want.z[i].abs());
                    assert!(
                        (got.y[i] - want.z[i]).abs() < tol,
                        "stage {j}, δ {delta}, {i}"
                    );
                    let dd = (got.d_delta[i] + want.dz[i]).abs();
                    assert!(dd < 1e-9 * (1.0 + want.dz[i].abs()), "stage {j}, δ {delta}");
                }
                for k in 0..SD {
                    assert!((got.s[k] - want.s[k]).abs() < 1e-12 * (1.0 + want.s[k].abs()));
                }
            }
        }
        // A whole number of steps back is that step's own stage, bit for bit.
        let past = d.at(3.0 * h, 2, &point(t0 + 0.5 * h));
        assert_eq!(past.y, stages(t0 - 3.0 * h)[2].z);
        // Beyond the depth the oldest step is given.
        assert!((d.max_delay() - 7.0 * h).abs() < 1e-15);
        assert_eq!(
            d.at(1.0, 0, &point(t0)).y,
            d.at(d.max_delay(), 0, &point(t0)).y
        );
    }

    #[test]
    fn before_the_start_the_past_is_the_start_at_rest() {
        let start = point(0.0).z;
        let d = OutputDelay::new(5, 0.001, &start);
        let got = d.at(0.003, 1, &point(0.0005));
        assert_eq!(got.y, start);
        assert_eq!(got.s, [0.0; SD]);
        assert_eq!(got.d_delta, [0.0; Z]);
        assert_eq!(OutputDelay::depth_for(0.002, 0.001, 0.001), 10);
    }
}
