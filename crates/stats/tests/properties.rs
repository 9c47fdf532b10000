//! Property tests: invariances of the test statistics and basic properties of
//! the studentized range distribution.

use dualctl_stats as st;
use proptest::prelude::*;

/// 2–5 groups of 3–25 values on the grid i/8 (exact in binary, so shifting
/// by an integer is exact and ties are preserved).
fn grid_groups() -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(
        prop::collection::vec((-400i32..400).prop_map(|i| f64::from(i) / 8.0), 3..25),
        2..6,
    )
}

/// As `grid_groups`, 2–4 groups (Games–Howell costs one ptukey per pair).
fn few_grid_groups() -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(
        prop::collection::vec((-400i32..400).prop_map(|i| f64::from(i) / 8.0), 3..25),
        2..5,
    )
}

fn as_slices(g: &[Vec<f64>]) -> Vec<&[f64]> {
    g.iter().map(Vec::as_slice).collect()
}

/// `a` and `b` agree to `tol` relatively, or both are zero to rounding: a
/// statistic of groups with equal means is `~1e-32` and its shifted copy
/// `~1e-29` (a shift of the data moves the rounding of the means), which
/// no relative tolerance accepts.
fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()) + 1e-12
}

type Stat = fn(&[&[f64]]) -> st::Result<f64>;

fn statistics() -> [(&'static str, Stat); 5] {
    [
        ("levene", |g| st::levene(g).map(|r| r.statistic)),
        ("welch", |g| st::welch_anova(g).map(|r| r.statistic)),
        ("bf", |g| st::brown_forsythe_means(g).map(|r| r.statistic)),
        ("anova", |g| st::one_way_anova(g).map(|r| r.statistic)),
        ("kw", |g| st::kruskal_wallis(g).map(|r| r.statistic)),
    ]
}

/// Every statistic of `a` equals that of `b` to `tol` (relative), or both
/// are the same error.
fn same_statistics(a: &[Vec<f64>], b: &[Vec<f64>], tol: f64) -> Result<(), TestCaseError> {
    for (name, f) in statistics() {
        match (f(&as_slices(a)), f(&as_slices(b))) {
            (Ok(x), Ok(y)) => prop_assert!(rel_close(x, y, tol), "{}: {} vs {}", name, x, y),
            (Err(ex), Err(ey)) => prop_assert_eq!(ex, ey),
            (rx, ry) => prop_assert!(false, "{}: {:?} vs {:?}", name, rx, ry),
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn shift_leaves_statistics_unchanged(groups in grid_groups(), c in -1000i32..1000) {
        let shifted: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| g.iter().map(|x| x + f64::from(c)).collect())
            .collect();
        same_statistics(&groups, &shifted, 1e-8)?;
    }

    #[test]
    fn positive_scaling_leaves_statistics_unchanged(groups in grid_groups(), s in 1e-3f64..1e3) {
        let scaled: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| g.iter().map(|x| x * s).collect())
            .collect();
        same_statistics(&groups, &scaled, 1e-9)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn games_howell_is_shift_and_scale_invariant(
        groups in few_grid_groups(), c in -1000i32..1000, s in 0.01f64..100.0
    ) {
        let moved: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| g.iter().map(|x| (x + f64::from(c)) * s).collect())
            .collect();
        if let (Ok(a), Ok(b)) = (
            st::games_howell(&as_slices(&groups)),
            st::games_howell(&as_slices(&moved)),
        ) {
            for (pa, pb) in a.iter().zip(&b) {
                prop_assert!(rel_close(pa.t, pb.t, 1e-8));
                prop_assert!(rel_close(pa.df, pb.df, 1e-8));
                prop_assert!(rel_close(pa.p, pb.p, 1e-6), "{} vs {}", pa.p, pb.p);
            }
        }
    }
}

fn df_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![1.0f64..30.0, 30.0f64..3000.0, Just(f64::INFINITY),]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn ptukey_is_a_monotone_probability(
        k in 2usize..21, df in df_strategy(), q1 in 0.01f64..12.0, dq in 0.0f64..3.0
    ) {
        let q2 = q1 + dq;
        let c1 = st::ptukey(q1, k, df).unwrap();
        let c2 = st::ptukey(q2, k, df).unwrap();
        prop_assert!((0.0..=1.0).contains(&c1) && (0.0..=1.0).contains(&c2));
        // Fixed nodes: the lower tail is monotone exactly.
        prop_assert!(c1 <= c2, "cdf({}) = {} > cdf({}) = {}", q1, c1, q2, c2);
        let s1 = st::ptukey_sf(q1, k, df).unwrap();
        let s2 = st::ptukey_sf(q2, k, df).unwrap();
        prop_assert!((0.0..=1.0).contains(&s1) && (0.0..=1.0).contains(&s2));
        // The upper tail places its nodes by q, so allow rounding-level slack.
        prop_assert!(s2 <= s1 * (1.0 + 1e-11), "sf({}) = {} < sf({}) = {}", q1, s1, q2, s2);
        prop_assert!((c1 + s1 - 1.0).abs() < 1e-11, "cdf + sf = {}", c1 + s1);
    }

    #[test]
    fn ptukey_decreases_in_k(k in 2usize..20, df in df_strategy(), q in 0.5f64..8.0) {
        // More means → larger range → smaller P(Q ≤ q).
        let a = st::ptukey(q, k, df).unwrap();
        let b = st::ptukey(q, k + 1, df).unwrap();
        prop_assert!(b <= a + 1e-15, "k={}: {} then {}", k, a, b);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn qtukey_inverts_ptukey(k in 2usize..12, df in df_strategy(), p in 0.01f64..0.995) {
        let q = st::qtukey(p, k, df).unwrap();
        let back = st::ptukey(q, k, df).unwrap();
        prop_assert!((back - p).abs() < 1e-10, "p={} q={} back={}", p, q, back);
    }
}

/// The case a random run once found: two groups with equal means (to
/// rounding), shifted by 1: every statistic is zero to rounding on both.
#[test]
fn equal_means_shifted_stay_zero_to_rounding() {
    let groups = vec![
        vec![
            15.25, 49.875, -30.875, 28.625, -15.25, -42.5, -34.5, 18.25, 23.0, -39.375, 18.0,
            -44.25, -25.75, 11.375, 37.5,
        ],
        vec![10.25, -40.0, 6.375, -30.625, 31.375, 10.375],
    ];
    let shifted: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| g.iter().map(|x| x + 1.0).collect())
        .collect();
    for (name, f) in statistics() {
        if let (Ok(a), Ok(b)) = (f(&as_slices(&groups)), f(&as_slices(&shifted))) {
            assert!(rel_close(a, b, 1e-8), "{name}: {a} vs {b}");
        }
    }
}

/// The Games-Howell case a random run once found: two groups with equal
/// means, moved by `(x + 563) * 8.37…`: `t` is zero to rounding on both.
#[test]
fn games_howell_of_equal_means_moved_stays_zero_to_rounding() {
    let groups = vec![
        vec![
            -24.625, 11.625, -18.25, -40.375, -46.875, 36.625, 30.25, 25.125, 15.125,
        ],
        vec![
            3.375, -4.0, -27.375, 6.875, 12.25, 21.125, 4.75, 11.5, -39.875,
        ],
    ];
    let (c, s) = (563.0, 8.37339882906739);
    let moved: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| g.iter().map(|x| (x + c) * s).collect())
        .collect();
    let a = st::games_howell(&as_slices(&groups)).unwrap();
    let b = st::games_howell(&as_slices(&moved)).unwrap();
    for (pa, pb) in a.iter().zip(&b) {
        assert!(rel_close(pa.t, pb.t, 1e-8), "{} vs {}", pa.t, pb.t);
        assert!(rel_close(pa.df, pb.df, 1e-8));
        assert!(rel_close(pa.p, pb.p, 1e-6), "{} vs {}", pa.p, pb.p);
    }
}
