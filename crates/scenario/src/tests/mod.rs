//! Unit tests of the configuration layer (they reach its private items).

mod prelude {
    pub use crate::error::ConfigError;
    pub use crate::schema::number;
    pub use crate::text::*;
    pub use crate::*;
    pub use dualctl_core::math::Vec2;
    pub use dualctl_core::{
        ComputedTorque, DualLaw, EstimatorConfig, Friction, KinematicGains, Mode, Robot,
        RobotParams, UkfParams,
    };
    pub use dualctl_sim::controllers::ControllerSettings;
    pub use dualctl_sim::run::InitialSpeed;
    pub use dualctl_sim::trial::TrialRanges;

    /// The range `(lo, hi)` of numeric key `key` in the schema.
    pub fn bounds_of(key: &str) -> (f64, f64) {
        match crate::schema::find(key)
            .unwrap_or_else(|| panic!("{key}"))
            .allowed
        {
            crate::schema::Allowed::Range(crate::schema::Range { lo, hi, .. }) => (lo, hi),
            other => panic!("{key}: {other:?}"),
        }
    }
}

mod bounds;
mod core_ranges;
mod overrides;
mod schema_text;
