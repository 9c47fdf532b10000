//! Fixed-length arrays of settings files: a key holding `[f64; N]` (a
//! wheel pair, a pose, a `[lo, hi]` range, a waypoint) takes exactly `N`
//! numbers. serde's own arrays refuse too few but silently drop extra
//! elements (`friction = [0.1, 0.2, 0.3]` read as `[0.1, 0.2]`); these
//! refuse both, with serde's words: `invalid length 3, expected an array
//! of length 2`. Use with `#[serde(deserialize_with = "dualctl_sim::fixed::array")]`
//! (or [`arrays`] for a list of them).

use serde::de::{Deserialize, Deserializer, Error};

/// `[f64; N]` holding exactly `N` numbers.
struct Exact<const N: usize>([f64; N]);

impl<'de, const N: usize> Deserialize<'de> for Exact<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        let n = v.len();
        v.try_into()
            .map(Exact)
            .map_err(|_| D::Error::invalid_length(n, &format!("an array of length {N}").as_str()))
    }
}

/// Deserialises `[f64; N]` from exactly `N` numbers.
pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    Exact::<N>::deserialize(d).map(|e| e.0)
}

/// Deserialises a list of `[f64; N]`, each exactly `N` numbers.
pub fn arrays<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Vec<[f64; N]>, D::Error> {
    Vec::<Exact<N>>::deserialize(d).map(|v| v.into_iter().map(|e| e.0).collect())
}
