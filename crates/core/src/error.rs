//! Configuration errors of the core crate, and the range checks behind every
//! `validate()` of the configuration types.
//!
//! Each configuration type (e.g. [`RobotParams`](crate::RobotParams),
//! [`EstimatorConfig`](crate::EstimatorConfig),
//! [`SafetyConfig`](crate::SafetyConfig)) states its allowed ranges once, in
//! its `validate()` method, and its fallible constructors call that method.
//! Front-ends (scenario files, command line, bindings) should call the same
//! `validate()` rather than restate the ranges: the error's
//! [`key`](RangeError::key) names the offending field as they spell it.

use core::fmt;

/// A rejected setting: which parameter, the offending value and the allowed range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeError {
    /// The parameter's name, in the paper's terms (e.g. `"k_d"`, `"Q_1[0]"`).
    pub name: &'static str,
    /// The snake_case name of the configuration field as a front-end spells
    /// it, with an index for vector entries (e.g. `"k_d"`, `"q1[0]"`, `"p0"`,
    /// `"I_c"`, `"friction[1]"`). For errors built with
    /// [`new`](Self::new), the same as [`name`](Self::name).
    pub key: &'static str,
    /// The rejected value.
    pub value: f64,
    /// A human-readable statement of the allowed range.
    pub allowed: &'static str,
}

impl RangeError {
    /// Builds an error for parameter `name` with rejected `value`; the
    /// [`key`](Self::key) is `name` (see [`with_key`](Self::with_key) and
    /// [`keyed`](Self::keyed)).
    #[must_use]
    pub const fn new(name: &'static str, value: f64, allowed: &'static str) -> Self {
        Self {
            name,
            key: name,
            value,
            allowed,
        }
    }

    /// Builds an error for the field `key` (the paper's symbol `name`) with
    /// rejected `value`.
    #[must_use]
    pub const fn keyed(
        key: &'static str,
        name: &'static str,
        value: f64,
        allowed: &'static str,
    ) -> Self {
        Self {
            name,
            key,
            value,
            allowed,
        }
    }

    /// The same error with field name `key`.
    #[must_use]
    pub const fn with_key(self, key: &'static str) -> Self {
        Self { key, ..self }
    }
}

impl fmt::Display for RangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid {} = {}: must be {}",
            self.name, self.value, self.allowed
        )
    }
}

impl core::error::Error for RangeError {}

/// Returns `Ok(v)` when `ok` holds and `v` is finite, otherwise the matching
/// [`RangeError`] (field `key`, symbol `name`).
pub(crate) fn check(
    ok: bool,
    key: &'static str,
    name: &'static str,
    v: f64,
    allowed: &'static str,
) -> Result<f64, RangeError> {
    if ok && v.is_finite() {
        Ok(v)
    } else {
        Err(RangeError::keyed(key, name, v, allowed))
    }
}

/// The one range of a control period `T` in the core and the simulator:
/// `T > 0 s`, finite. Every type that holds a period (the tracking
/// controller, computed torque, the realistic plant, a run's step count)
/// checks it here, keyed `period`; a scenario's `controller.period` has
/// its own, stricter range in the schema (`(0, 1] s`).
pub fn check_period(period: f64) -> Result<f64, RangeError> {
    check(period > 0.0, "period", "period", period, "> 0 s, finite")
}

/// Like [`check`] for a field whose key is also its symbol, but `v = +∞` is
/// accepted when `ok` holds (for bounds where infinity means "no bound");
/// NaN always fails.
pub(crate) fn check_bound(
    ok: bool,
    key: &'static str,
    v: f64,
    allowed: &'static str,
) -> Result<f64, RangeError> {
    if ok && v == f64::INFINITY {
        Ok(v)
    } else {
        check(ok, key, key, v, allowed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_and_keys() {
        let e = RangeError::new("Q_1[0]", -1.0, "> 0");
        assert_eq!(e.key, "Q_1[0]");
        assert_eq!(format!("{e}"), "invalid Q_1[0] = -1: must be > 0");
        let k = e.with_key("q1[0]");
        assert_eq!((k.key, k.name), ("q1[0]", "Q_1[0]"));
        assert_eq!(format!("{k}"), format!("{e}"));
        assert_eq!(RangeError::keyed("q1[0]", "Q_1[0]", -1.0, "> 0"), k);
        let _: &dyn core::error::Error = &k;
    }

    #[test]
    fn bounds_accept_infinity_only_where_asked() {
        assert!(check(true, "a", "a", f64::INFINITY, "").is_err());
        assert!(check_bound(true, "a", f64::INFINITY, "").is_ok());
        assert!(check_bound(true, "a", f64::NAN, "").is_err());
        assert!(check_bound(true, "a", f64::NEG_INFINITY, "").is_err());
    }
}
