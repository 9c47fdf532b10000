//! A rejected setting of the configuration layer: [`ConfigError`], keyed by
//! the scenario key it names, and [`show_number`], the one way a rejected
//! number is shown.

/// A rejected setting: its key path (`section.key`), its value as written
/// and the allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key} = {value}: must be {allowed}")]
pub struct ConfigError {
    /// The key path, `section.key` (e.g. `controller.k_d`).
    pub key: String,
    /// The rejected value, as written.
    pub value: String,
    /// The allowed range.
    pub allowed: String,
}

impl ConfigError {
    /// A core configuration error, keyed below `section` (the core names the
    /// field: `q1[0]` in `controller` is `controller.q1[0]`).
    #[must_use]
    pub fn from_core(section: &str, e: dualctl_core::RangeError) -> Self {
        Self {
            key: format!("{section}.{}", e.key),
            value: show_number(e.value),
            allowed: e.allowed.to_string(),
        }
    }
}

/// A rejected value as an error shows it: numbers beyond `[1e-4, 1e6)` in
/// magnitude in exponent form (`1e300`, not three hundred digits), others
/// as written (`0.05`, `40`).
#[must_use]
pub fn show_number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}
/// How a rejected value is shown: [`show_number`] for floats, as written
/// otherwise.
pub(crate) trait Shown {
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        show_number(*self)
    }
}

macro_rules! shown_as_display {
    ($($t:ty),*) => {$(
        impl Shown for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
shown_as_display!(u64, usize, u32, String, &str, &String);

pub(crate) fn err(key: &str, value: impl Shown, allowed: &str) -> ConfigError {
    ConfigError {
        key: key.to_string(),
        value: value.shown(),
        allowed: allowed.to_string(),
    }
}

pub(crate) fn need(
    ok: bool,
    key: &str,
    value: impl Shown,
    allowed: &str,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(err(key, value, allowed))
    }
}
