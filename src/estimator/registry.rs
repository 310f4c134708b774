//! The case registry: the `registry!` macro that turns one line per case into the scenario's
//! `cases` object ([`Cases`]) and its iteration, and the lookups of the cases' descriptions.

use super::Cases;
use super::contract::CaseInfo;
use super::update_law::UpdateLaw;
use crate::model::quadcopter::P;

/// Declares the registered cases: one line per case, `key: SettingsType`, in case-number
/// order. Generates [`Cases`] (the scenario's `cases` object, one field per case, the JSON
/// key being the case's [`CaseInfo::key`]) and its iteration over the cases.
macro_rules! registry {
    ($($(#[$doc:meta])* $key:ident: $ty:ty),+ $(,)?) => {
        /// Which cases run and their settings: one field per registered case.
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[cfg_attr(not(target_arch = "wasm32"), derive(schemars::JsonSchema))]
        #[serde(default, deny_unknown_fields)]
        pub struct Cases {
            $($(#[$doc])* pub $key: $ty,)+
        }

        impl Cases {
            /// Number of registered cases.
            pub const COUNT: usize = [$(stringify!($key)),+].len();

            /// Every case's settings, in case-number order.
            pub fn all(&self) -> [&dyn CaseConfig; Self::COUNT] {
                [$(&self.$key),+]
            }

            /// Every case's settings, mutable, in case-number order.
            pub fn all_mut(&mut self) -> [&mut dyn CaseConfig; Self::COUNT] {
                [$(&mut self.$key),+]
            }

            /// The JSON keys, as declared (checked against [`CaseInfo::key`] by the tests).
            pub const KEYS: [&'static str; Self::COUNT] = [$(stringify!($key)),+];
        }
    };
}
pub(crate) use registry;

impl Cases {
    /// The update laws of the three CLOE cases (1, 2, 3), mutable, in case-number order.
    pub fn cloe_laws_mut(&mut self) -> [&mut UpdateLaw; 3] {
        [
            &mut self.physics.law,
            &mut self.admittance.law,
            &mut self.nested.law,
        ]
    }

    /// The parameters case number `number` holds (see [`CaseConfig::held`]); none for an
    /// unknown case.
    pub fn held(&self, number: u8) -> [bool; P] {
        self.all()
            .into_iter()
            .find(|c| c.info().number == number)
            .map_or([false; P], |c| c.held())
    }

    /// The stated 1-σ of case number `number`'s prior around `theta0` (see
    /// [`CaseConfig::prior_sd`](super::contract::CaseConfig::prior_sd)); `None` for a case
    /// without a prior covariance or an unknown case.
    pub fn prior_sd(
        &self,
        number: u8,
        theta0: &crate::model::quadcopter::Theta,
    ) -> Option<[f64; P]> {
        self.all()
            .into_iter()
            .find(|c| c.info().number == number)
            .and_then(|c| c.prior_sd(theta0))
    }
}

/// Descriptions of every registered case, in case-number order.
pub fn case_infos() -> [&'static CaseInfo; Cases::COUNT] {
    Cases::default().all().map(|c| c.info())
}

/// The description of case number `number`, if registered.
pub fn case_info(number: u8) -> Option<&'static CaseInfo> {
    case_infos().into_iter().find(|i| i.number == number)
}
