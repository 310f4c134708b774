//! Case 1's exact-sensitivity Gauss–Newton pieces: the nuisance parameters' dual-number pass
//! with the latency's delayed output ([`crate::estimator::output_delay`]), the gradient
//! Σ_i S_iᵀ e_i/σ_i² and the information's columns, through the prefilter if the law has one.

use super::nuisance::{DIST, Q};
use super::nuisance_model;
use super::nuisance_state::Nuisance;
use super::output_delay::{Delayed, point};
use super::physics::{NUIS_DIM, PF, PF_S, Physics, SENS, TH, W, WD};
use super::sensitivity::{self, DataWeights, Weights};
use crate::model::controller::{ClosedLoop, Exogenous};
use crate::model::quadcopter::{N, P, Theta};

impl<const D: usize> Physics<D> {
    /// The exact sensitivity's dual-number pass (Ṡ and, under nuisance parameters, the
    /// extension's derivatives into `dy`): the closed loop, n's gradient if the law has
    /// nuisance parameters, and with a latency the delayed output.
    #[allow(clippy::type_complexity)]
    pub(super) fn exact_pass(
        &self,
        stage: usize,
        y: &[f64; D],
        m: (&[f64; N], &[f64; N]),
        exo: &Exogenous,
        wt: &DataWeights,
        dy: &mut [f64; D],
    ) -> (ClosedLoop, Option<[f64; Q]>, Option<Delayed>) {
        if let Some(n) = &self.nuisance {
            let (cl, g, dl) = self.nuisance_rhs(n, stage, y, m, exo, &wt.now, dy);
            return (cl, Some(g), dl);
        }
        let w: &[f64; N] = y[W..W + N].try_into().unwrap();
        let wd: &[f64; N] = y[WD..WD + N].try_into().unwrap();
        let th: &Theta = y[TH..TH + P].try_into().unwrap();
        let s = &y[SENS..SENS + sensitivity::DIM];
        let cl = sensitivity::derivative_along(&self.gains, th, (w, wd), exo, s, &mut dy[SENS..]);
        (cl, None, None)
    }

    /// Θ̂'s gradient with the exact sensitivity for the measurements `mq`, `mqd`: against the
    /// delayed output and its sensitivity with a latency, against w and S otherwise.
    pub(super) fn exact_theta_gradient(
        &self,
        y: &[f64; D],
        (mq, mqd): (&[f64; N], &[f64; N]),
        delayed: Option<&Delayed>,
        wt: &Weights,
        dy: &mut [f64; D],
    ) -> Theta {
        if let Some(dl) = delayed {
            return self.exact_gradient(y, dl.errors(mq, mqd), &dl.s, wt, dy);
        }
        let e = (
            core::array::from_fn(|i| mq[i] - y[W + i]),
            core::array::from_fn(|i| mqd[i] - y[WD + i]),
        );
        self.exact_gradient(y, e, &y[SENS..SENS + sensitivity::DIM], wt, dy)
    }

    /// Under nuisance parameters: Ṡ and the extension's derivatives into `dy` from one
    /// dual-number pass, with the disturbance observer's terms if the law has one; the closed
    /// loop (q̈ with the observer's correction, without d̂, which the caller adds), n's
    /// gradient and, with a latency, the delayed output the errors are taken against.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn nuisance_rhs(
        &self,
        n: &Nuisance,
        stage: usize,
        y: &[f64; D],
        (mq, mqd): (&[f64; N], &[f64; N]),
        exo: &crate::model::controller::Exogenous,
        wt: &Weights,
        dy: &mut [f64; D],
    ) -> (
        crate::model::controller::ClosedLoop,
        [f64; Q],
        Option<Delayed>,
    ) {
        let w: &[f64; N] = y[W..W + N].try_into().unwrap();
        let wd: &[f64; N] = y[WD..WD + N].try_into().unwrap();
        let th: &Theta = y[TH..TH + P].try_into().unwrap();
        let (head, dtail) = dy.split_at_mut(D - NUIS_DIM);
        let (s, tail) = (&y[SENS..SENS + sensitivity::DIM], &y[D - NUIS_DIM..]);
        let ds = &mut head[SENS..SENS + sensitivity::DIM];
        let mut cl = n.rhs(&self.gains, th, (w, wd), exo, (s, tail), (ds, dtail));
        let (data, c2) = (wt, self.data_weight);
        let Some(delay) = &self.delay else {
            let e: [f64; N] = core::array::from_fn(|i| mq[i] - w[i]);
            let ed: [f64; N] = core::array::from_fn(|i| mqd[i] - wd[i]);
            if let Some(o) = &self.observer {
                let at = nuisance_model::STATE_DIM;
                let (obs, (dtail, dobs)) = (&tail[at..], dtail.split_at_mut(at));
                let c = o.injection(obs, &ed);
                cl.accel[..c.len()]
                    .iter_mut()
                    .zip(c)
                    .for_each(|(a, c)| *a += c);
                let sn = nuisance_model::output_sensitivity(tail);
                let dsn = &mut dtail[nuisance_model::S_N..];
                o.derivatives((obs, &e, &ed), (s, sn), (ds, dsn, dobs));
            }
            let g = n.gradient((&e, &ed), &[0.0; 2 * N], (data, c2), tail);
            return (cl, g, None);
        };
        // ẅ with d̂, as the caller forms it.
        let acc: [f64; N] = core::array::from_fn(|i| match i < DIST {
            true => cl.accel[i] + tail[nuisance_model::VALUES + i],
            false => cl.accel[i],
        });
        let now = point(w, wd, &acc, s, &head[SENS + N * P..SENS + 2 * N * P]);
        let dl = delay.at(n.latency_value(tail), stage, &now);
        let (e, ed) = dl.errors(mq, mqd);
        let g = n.gradient((&e, &ed), &dl.d_delta, (data, c2), tail);
        (cl, g, Some(dl))
    }

    /// The exact sensitivity's Gauss–Newton gradient Σ_i S_iᵀ e_i/σ_i² over q and q̇, through
    /// the prefilter if the law has one (its low-passes' derivatives into `dy`).
    #[inline]
    pub(super) fn exact_gradient(
        &self,
        y: &[f64; D],
        (eq, ed): ([f64; N], [f64; N]),
        s: &[f64],
        wt: &Weights,
        dy: &mut [f64; D],
    ) -> Theta {
        let mut e = [0.0; 2 * N];
        e[..N].copy_from_slice(&eq);
        e[N..].copy_from_slice(&ed);
        let gradient = |e: &[f64; 2 * N], s: &[f64]| {
            let (eq, ed) = e.split_at(N);
            sensitivity::gradient(s, eq.try_into().unwrap(), ed.try_into().unwrap(), wt)
        };
        match self.prefilter {
            Some(omega) => {
                let (mut ehp, mut shp) = ([0.0; 2 * N], [0.0; sensitivity::DIM]);
                let (lp, dlp) = (&y[PF..PF + 2 * N], &mut dy[PF..PF + 2 * N]);
                sensitivity::high_pass(omega, 1, &e, lp, dlp, &mut ehp);
                let (lp, dlp) = (&y[PF_S..], &mut dy[PF_S..]);
                sensitivity::high_pass(omega, P, s, lp, dlp, &mut shp);
                gradient(&ehp, &shp)
            }
            None => gradient(&e, s),
        }
    }

    /// The weighted sensitivity columns of the step's information from S at the step's start,
    /// `s` (through the prefilter, if any).
    pub(super) fn exact_columns(
        &self,
        s: &[f64],
        wt: &Weights,
    ) -> nalgebra::SMatrix<f64, P, { 2 * N }> {
        match self.prefilter {
            Some(_) => {
                let lp = &self.y[PF_S..PF_S + sensitivity::DIM];
                let shp: [f64; sensitivity::DIM] = core::array::from_fn(|j| s[j] - lp[j]);
                sensitivity::columns(&shp, wt)
            }
            None => sensitivity::columns(s, wt),
        }
    }

    /// With a latency, the delayed output at the step's start (its derivatives there those of
    /// the previous step's last stage): for the step's information, the residual gate and the
    /// predicted measurement.
    pub(super) fn delayed_start(&self) -> Option<Delayed> {
        let (delay, n) = (self.delay.as_ref()?, self.nuisance.as_ref()?);
        let tail = &self.y[D - NUIS_DIM..];
        let (w, s) = (&self.y[W..TH], &self.y[SENS..SENS + sensitivity::DIM]);
        let last = delay.last_stage();
        let now = point(&w[..N], &w[N..], &last.dz[N..], s, &last.ds[N * P..]);
        Some(delay.at(n.latency_value(tail), 0, &now))
    }
}
