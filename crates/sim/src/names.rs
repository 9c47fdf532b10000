//! Names of the option enums, from one source.
//!
//! Every option a user can name (a controller, a trajectory, where the
//! noise enters, an encoder mode, …) is declared once with
//! [`named_enum!`](crate::named_enum): each variant with its kebab-case
//! name. That one literal is the variant's serde name (scenario files,
//! JSON), its [`Display`](core::fmt::Display) text and what
//! [`FromStr`](core::str::FromStr) accepts (case-insensitively), so the
//! command line, scenario files, provenance JSON and CSV files can never
//! disagree. Rust `Debug` text is never persisted.

/// An unknown name: what was asked for, what was given and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} '{got}' (expected one of: {})", .expected.join(", "))]
pub struct UnknownName {
    /// What kind of option (`controller`, `trajectory`, …).
    pub what: &'static str,
    /// The rejected text.
    pub got: String,
    /// The allowed names.
    pub expected: &'static [&'static str],
}

/// Declares an option enum whose variants each have one kebab-case name:
/// the serde name, the `Display` text and what `FromStr` accepts
/// (case-insensitively). Generates `ALL` (every variant, in order),
/// `NAMES` (their names) and `name()`.
#[macro_export]
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $T:ident ($what:literal) {
            $( $(#[$vmeta:meta])* $V:ident = $name:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        $vis enum $T {
            $( $(#[$vmeta])* #[serde(rename = $name)] $V ),+
        }

        impl $T {
            /// Every variant, in declaration order.
            pub const ALL: [$T; [$($name),+].len()] = [$($T::$V),+];
            /// The names of [`ALL`](Self::ALL), in the same order.
            pub const NAMES: [&'static str; [$($name),+].len()] = [$($name),+];

            /// The variant's one name (kebab-case): serde, `Display`, `FromStr`.
            #[must_use]
            pub const fn name(&self) -> &'static str {
                match self {
                    $( $T::$V => $name ),+
                }
            }
        }

        impl ::core::fmt::Display for $T {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::core::str::FromStr for $T {
            type Err = $crate::names::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                let lower = s.to_ascii_lowercase();
                Self::ALL
                    .iter()
                    .copied()
                    .find(|v| v.name() == lower)
                    .ok_or_else(|| $crate::names::UnknownName {
                        what: $what,
                        got: s.to_string(),
                        expected: &Self::NAMES,
                    })
            }
        }
    };
}

#[cfg(test)]
mod tests {
    crate::named_enum! {
        /// A test enum.
        pub enum Colour ("colour") {
            /// Red.
            Red = "red",
            /// Dark blue.
            DarkBlue = "dark-blue",
        }
    }

    #[test]
    fn one_name_for_display_parse_and_serde() {
        for c in Colour::ALL {
            assert_eq!(c.to_string(), c.name());
            assert_eq!(c.name().parse::<Colour>(), Ok(c));
            assert_eq!(c.name().to_uppercase().parse::<Colour>(), Ok(c));
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(json, format!("\"{}\"", c.name()));
            assert_eq!(serde_json::from_str::<Colour>(&json).unwrap(), c);
        }
        let e = "green".parse::<Colour>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown colour 'green' (expected one of: red, dark-blue)"
        );
    }
}
