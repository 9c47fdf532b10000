//! Sorting `f64` data in the order of [`f64::total_cmp`], by radix.
//!
//! Every quantile, median and rank here sorts its data; at 10⁶ costs per
//! controller (a merged study) a comparison sort is most of the analysis.
//! [`sort_total`] is `slice::sort_unstable_by(f64::total_cmp)` with the
//! same result, bit for bit: values equal under `total_cmp` are the same
//! bits, so any correct sort gives the one order. Large slices use the
//! `radsort` crate's LSB radix sort (its key for a float is the IEEE bit
//! pattern in `total_cmp`'s order: negative NaNs, −∞, …, −0, +0, …, +∞,
//! positive NaNs), a few times faster than a comparison sort there; short
//! ones, where its fixed cost dominates, the standard library's sort.

/// Below this length the standard library's sort is used.
const RADIX_FROM: usize = 512;

/// Sorts `v` in [`f64::total_cmp`]'s order: the result of
/// `v.sort_unstable_by(f64::total_cmp)`, bit for bit (values equal under
/// `total_cmp` are the same bits, so any correct sort gives the one
/// order), by the `radsort` crate's LSB radix sort from 512 values (a few
/// times faster than a comparison sort there) and by the standard
/// library's sort below.
pub fn sort_total(v: &mut [f64]) {
    if v.len() < RADIX_FROM {
        v.sort_unstable_by(f64::total_cmp);
    } else {
        radsort::sort(v);
    }
}

/// Sorts `v` by `key` in [`f64::total_cmp`]'s order, stably for large
/// slices and not for short ones: for callers to whom the order among
/// elements of equal keys does not matter (ranks, which average a run of
/// equal values).
pub fn sort_by_total_key<T: Copy>(v: &mut [T], key: impl Fn(&T) -> f64 + Copy) {
    if v.len() < RADIX_FROM {
        v.sort_unstable_by(|a, b| key(a).total_cmp(&key(b)));
    } else {
        radsort::sort_by_key(v, key);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bit patterns of every kind: both zeros, both infinities, NaNs of
    /// both signs and payloads, subnormals, and random finite values, many
    /// repeated.
    fn data(n: usize, seed: u64) -> Vec<f64> {
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
            f64::from_bits(0xfff0_0000_0000_0001),
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::MAX,
            f64::MIN,
        ];
        let mut s = seed;
        (0..n)
            .map(|i| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                match i % 5 {
                    0 => special[(s % special.len() as u64) as usize],
                    1 => f64::from_bits(s),
                    2 => ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e3,
                    // Repeats: a few hundred distinct values.
                    _ => (s % 300) as f64 * 0.1 - 15.0,
                }
            })
            .collect()
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn radix_and_comparison_sorts_give_the_same_bits() {
        for n in [0, 1, 2, 17, RADIX_FROM - 1, RADIX_FROM, 5_000, 100_003] {
            let mut a = data(n, n as u64 + 1);
            let mut b = a.clone();
            sort_total(&mut a);
            b.sort_unstable_by(f64::total_cmp);
            assert_eq!(bits(&a), bits(&b), "n = {n}");
            // Both paths of sort_total checked against each other too.
            let mut c = data(n, n as u64 + 1);
            radsort::sort(&mut c);
            assert_eq!(bits(&c), bits(&b), "n = {n}, radix");
        }
    }

    #[test]
    fn by_key_orders_the_keys_and_keeps_the_elements() {
        for n in [3, RADIX_FROM + 1, 20_000] {
            let keys = data(n, 7 + n as u64);
            let mut v: Vec<(f64, usize)> = keys.iter().copied().zip(0..).collect();
            sort_by_total_key(&mut v, |p| p.0);
            let mut expected = keys.clone();
            expected.sort_unstable_by(f64::total_cmp);
            assert_eq!(
                bits(&v.iter().map(|p| p.0).collect::<Vec<_>>()),
                bits(&expected)
            );
            // A permutation: every index once, with its own key.
            let mut seen = vec![false; n];
            for &(k, i) in &v {
                assert!(!seen[i]);
                seen[i] = true;
                assert_eq!(k.to_bits(), keys[i].to_bits());
            }
        }
    }
}
