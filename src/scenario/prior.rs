//! A scenario adapted to its prior (`prior_adapted`): everything that depends on the drone is
//! derived from the user's guess of it (`initial_estimate.physical`), never from the true
//! drone (`plant`), so that the same settings serve any drone.

use super::config::{InitialEstimate, Scenario};
use crate::estimator::ProjectionBox;
use crate::model::quadcopter::{Physical, THETA_PAPER, Theta};

/// The standard gravity (m/s², exact by definition): the prior's g for a drone whose local
/// gravity is not known.
pub const STANDARD_G: f64 = 9.806_65;

/// The relative 1-σ uncertainty of [`STANDARD_G`] as a prior for the local gravity anywhere on
/// the Earth's surface (9.780 at the equator to 9.832 m/s² at the poles): the standard
/// deviation of a uniform spread over that range, 0.052/√12 = 0.0150 m/s², relative to
/// 9.806 65 (0.153 %, rounded to 0.15 %). The range's ends are 1.8 σ from the standard value.
pub const PRIOR_SD_G: f64 = 0.0015;

/// The paper's drone as physical quantities (mass 0.56 kg, Ixx = Iyy = 0.0142, Izz = 0.0284).
pub fn paper_drone() -> Physical {
    let t = THETA_PAPER;
    Physical {
        mass: 1.0 / t[0],
        drag: t[1] / t[0],
        ixx: 1.0 / t[2],
        iyy: 1.0 / t[3],
        izz: 1.0 / t[4],
        g: t[8],
    }
}

/// The projection box a prior `th` (Θ of the prior) gives under `prior_adapted`: [θ/4, 4θ] for
/// θ1…θ5 and θ9, [0, 4θ2] for θ2 (a drag is not negative), [−5, 5] for the inertia ratios
/// θ6…θ8.
pub fn prior_box(th: &Theta) -> ProjectionBox {
    ProjectionBox {
        lower: core::array::from_fn(|k| match k {
            1 => 0.0,
            5..=7 => -5.0,
            _ => th[k] / 4.0,
        }),
        upper: core::array::from_fn(|k| match k {
            5..=7 => 5.0,
            _ => th[k] * 4.0,
        }),
    }
}

impl Scenario {
    /// The scenario the run uses: itself, or with `prior_adapted` what depends on the drone
    /// derived from the prior — η scaled so that the prior's drone would see the accelerations
    /// the paper's drone sees (F by m_prior/m_paper, τφ, τθ, τψ by Ixx, Iyy, Izz of the prior
    /// over the paper's); dt shrunk, if needed, to 1/λ_prior (so that dt·λ ≤ 2 for a true
    /// drone up to 2× stiffer than the prior); every projection box replaced by [prior/4,
    /// 4·prior] for θ1…θ5 and θ9 ([0, 4·prior] for θ2, [−5, 5] for θ6…θ8); a given
    /// controller mass m_c (`controller.mass`) replaced by the prior's mass, and given
    /// attitude-law inertias I_c (`controller.inertia`) by the prior's (λ_prior is then the
    /// pole of the prior's θ·I_c). The result has
    /// `prior_adapted` false. Without a physical prior it is returned unchanged (validation
    /// refuses that combination).
    pub fn effective(&self) -> Scenario {
        let mut s = self.clone();
        let InitialEstimate::Physical(prior) = self.initial_estimate else {
            return s;
        };
        if !self.prior_adapted {
            return s;
        }
        s.prior_adapted = false;
        let paper = paper_drone();
        let scale = [
            prior.mass / paper.mass,
            prior.ixx / paper.ixx,
            prior.iyy / paper.iyy,
            prior.izz / paper.izz,
        ];
        for (c, channel) in [
            &mut s.excitation.force,
            &mut s.excitation.tau_phi,
            &mut s.excitation.tau_theta,
            &mut s.excitation.tau_psi,
        ]
        .into_iter()
        .enumerate()
        {
            for sine in channel.iter_mut() {
                sine.amplitude *= scale[c];
            }
        }
        if s.controller.mass.is_some() {
            s.controller.mass = Some(prior.mass);
        }
        if s.controller.inertia.is_some() {
            s.controller.inertia = Some([prior.ixx, prior.iyy, prior.izz]);
        }
        let g = &s.controller;
        let th = prior.theta();
        let lam = g.attitude_poles(&th).into_iter().fold(0.0, f64::max);
        if s.dt * lam > 1.0 {
            s.dt = 1.0 / lam;
        }
        let bounds = prior_box(&th);
        for c in s.cases.cloe_laws_mut() {
            if c.projection.is_some() {
                c.projection = Some(bounds.clone());
            }
        }
        s
    }
}
