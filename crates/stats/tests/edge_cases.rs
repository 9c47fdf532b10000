//! Invalid and degenerate inputs give the documented `StatsError` variants,
//! and borderline-valid inputs give finite answers.

use dualctl_stats::{self as st, StatsError};

const A: [f64; 5] = [1.0, 2.0, 3.0, 4.5, 6.0];
const B: [f64; 4] = [2.0, 2.5, 5.0, 7.0];
const C: [f64; 6] = [0.5, 1.5, 1.0, 3.0, 2.0, 2.5];

/// The result is `StatsError::Degenerate`.
fn assert_degenerate<T: std::fmt::Debug>(r: st::Result<T>) {
    assert!(matches!(r, Err(StatsError::Degenerate { .. })), "{r:?}");
}

type GroupTest = fn(&[&[f64]]) -> st::Result<()>;

fn all_group_tests() -> Vec<(&'static str, GroupTest)> {
    vec![
        ("levene", |g| st::levene(g).map(|_| ())),
        ("welch", |g| st::welch_anova(g).map(|_| ())),
        ("bf", |g| st::brown_forsythe_means(g).map(|_| ())),
        ("anova", |g| st::one_way_anova(g).map(|_| ())),
        ("kw", |g| st::kruskal_wallis(g).map(|_| ())),
        ("gh", |g| st::games_howell(g).map(|_| ())),
    ]
}

#[test]
fn fewer_than_two_groups() {
    for (name, f) in all_group_tests() {
        assert!(
            matches!(
                f(&[]),
                Err(StatsError::TooFewGroups {
                    got: 0,
                    required: 2,
                    ..
                })
            ),
            "{name}"
        );
        assert!(
            matches!(f(&[&A]), Err(StatsError::TooFewGroups { got: 1, .. })),
            "{name}"
        );
    }
}

#[test]
fn group_with_fewer_than_two_values() {
    let one = [3.0];
    for (name, f) in all_group_tests() {
        let r = f(&[&A, &B, &one]);
        if name == "kw" {
            // Kruskal–Wallis only needs a non-empty group.
            assert!(r.is_ok(), "kw with a singleton group: {r:?}");
        } else {
            assert!(
                matches!(
                    r,
                    Err(StatsError::GroupTooSmall {
                        group: 2,
                        n: 1,
                        required: 2,
                        ..
                    })
                ),
                "{name}: {r:?}"
            );
        }
        let r = f(&[&A, &[], &B]);
        assert!(
            matches!(r, Err(StatsError::GroupTooSmall { group: 1, n: 0, .. })),
            "{name}: {r:?}"
        );
    }
}

#[test]
fn non_finite_data() {
    let bad = [1.0, 2.0, f64::NAN, 4.0];
    let inf = [1.0, f64::INFINITY, 3.0];
    for (name, f) in all_group_tests() {
        let r = f(&[&A, &bad]);
        assert!(
            matches!(
                r,
                Err(StatsError::NonFinite {
                    group: 1,
                    index: 2,
                    ..
                })
            ),
            "{name}: {r:?}"
        );
        let r = f(&[&inf, &A]);
        assert!(
            matches!(r, Err(StatsError::NonFinite { group: 0, index: 1, value }) if value == f64::INFINITY),
            "{name}: {r:?}"
        );
    }
    assert!(matches!(
        st::describe(&bad),
        Err(StatsError::NonFinite {
            group: 0,
            index: 2,
            ..
        })
    ));
    assert!(matches!(
        st::welch_t(&A, &bad),
        Err(StatsError::NonFinite { group: 1, .. })
    ));
}

#[test]
fn zero_variance_group() {
    let constant = [4.0, 4.0, 4.0];
    // Welch divides by each variance.
    assert_eq!(
        st::welch_anova(&[&A, &B, &constant]),
        Err(StatsError::ZeroVariance {
            test: "Welch ANOVA",
            group: 2
        })
    );
    // Brown–Forsythe, ANOVA, Levene, Kruskal–Wallis and Games–Howell are
    // defined with one constant group.
    let g: [&[f64]; 3] = [&A, &B, &constant];
    assert!(st::brown_forsythe_means(&g).is_ok());
    assert!(st::one_way_anova(&g).is_ok());
    assert!(st::levene(&g).is_ok());
    assert!(st::kruskal_wallis(&g).is_ok());
    let gh = st::games_howell(&g).unwrap();
    // Pair (0, 2): only group 0's variance enters, so df = n0 − 1.
    assert!((gh[1].df - 4.0).abs() < 1e-12);
}

#[test]
fn all_groups_constant() {
    let c1 = [1.0, 1.0, 1.0];
    let c2 = [2.0, 2.0];
    let g: [&[f64]; 2] = [&c1, &c2];
    assert_degenerate(st::brown_forsythe_means(&g));
    assert_degenerate(st::one_way_anova(&g));
    assert_degenerate(st::levene(&g));
    assert_degenerate(st::games_howell(&g));
    assert_degenerate(st::welch_t(&c1, &c2));
    assert!(matches!(
        st::welch_anova(&g),
        Err(StatsError::ZeroVariance { group: 0, .. })
    ));
    // Different constants are still rankable for Kruskal–Wallis …
    assert!(st::kruskal_wallis(&g).is_ok());
    // … but not if every value is the same.
    let c3 = [1.0, 1.0];
    assert_degenerate(st::kruskal_wallis(&[&c1, &c3]));
}

#[test]
fn levene_with_pairs_only_is_degenerate() {
    // With n = 2, |x1 − m| = |x2 − m|: no within-group spread of deviations.
    let p1 = [1.0, 3.0];
    let p2 = [2.0, 7.0];
    assert_degenerate(st::levene(&[&p1, &p2]));
}

#[test]
fn equal_means_give_f_zero_p_one() {
    let a = [1.0, 2.0, 3.0];
    let b = [0.0, 2.0, 4.0];
    for r in [
        st::welch_anova(&[&a, &b]).unwrap(),
        st::brown_forsythe_means(&[&a, &b]).unwrap(),
        st::one_way_anova(&[&a, &b]).unwrap(),
    ] {
        assert_eq!(r.statistic, 0.0);
        assert_eq!(r.p, 1.0);
    }
}

#[test]
fn tiny_p_values_are_not_rounded_to_zero() {
    // Means ~50 sd apart: p is astronomically small but representable.
    let a: Vec<f64> = (0..40).map(|i| (i % 7) as f64 * 0.1).collect();
    let b: Vec<f64> = a.iter().map(|x| x + 10.0).collect();
    let w = st::welch_anova(&[&a, &b]).unwrap();
    assert!(w.p > 0.0 && w.p < 1e-100, "{}", w.p);
    let gh = st::games_howell(&[&a, &b]).unwrap();
    assert!(gh[0].p > 0.0 && gh[0].p < 1e-50, "{}", gh[0].p);
    // Absurd separation: p underflows and is floored at 0, never NaN.
    let c: Vec<f64> = a.iter().map(|x| x + 1e6).collect();
    let w = st::welch_anova(&[&a, &c]).unwrap();
    assert_eq!(w.p, 0.0);
    let gh = st::games_howell(&[&a, &c]).unwrap();
    assert_eq!(gh[0].p, 0.0);
}

#[test]
fn describe_edge_cases() {
    assert!(matches!(
        st::describe(&[]),
        Err(StatsError::GroupTooSmall {
            n: 0,
            required: 2,
            ..
        })
    ));
    assert!(matches!(
        st::describe(&[1.0]),
        Err(StatsError::GroupTooSmall { n: 1, .. })
    ));
    assert!(matches!(
        st::quantile(&[], 0.5),
        Err(StatsError::GroupTooSmall { .. })
    ));
    assert!(matches!(
        st::quantile(&A, f64::NAN),
        Err(StatsError::InvalidParameter { name: "p", .. })
    ));
}

#[test]
fn distribution_parameter_errors() {
    assert!(matches!(
        st::ptukey(1.0, 1, 10.0),
        Err(StatsError::InvalidParameter { name: "k", .. })
    ));
    assert!(matches!(
        st::ptukey_sf(1.0, 3, -1.0),
        Err(StatsError::InvalidParameter { name: "df", .. })
    ));
    assert!(matches!(
        st::qtukey(1.0, 3, 10.0),
        Err(StatsError::InvalidParameter { name: "p", .. })
    ));
    assert!(matches!(
        st::f_sf(1.0, 2.0, 0.0),
        Err(StatsError::InvalidParameter { name: "d2", .. })
    ));
    assert!(matches!(
        st::chi2_sf(f64::NAN, 2.0),
        Err(StatsError::InvalidParameter { name: "x", .. })
    ));
    assert!(matches!(
        st::t_sf(1.0, f64::NAN),
        Err(StatsError::InvalidParameter { name: "df", .. })
    ));
    // Boundaries are values, not errors.
    assert_eq!(st::ptukey(0.0, 3, 10.0).unwrap(), 0.0);
    assert_eq!(st::ptukey_sf(-1.0, 3, 10.0).unwrap(), 1.0);
    assert_eq!(st::ptukey(f64::INFINITY, 3, 10.0).unwrap(), 1.0);
    assert_eq!(st::qtukey(0.0, 3, 10.0).unwrap(), 0.0);
}

#[test]
fn error_messages_are_readable() {
    let e = st::welch_anova(&[&A, &[4.0, 4.0]]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "Welch ANOVA: group 1 has zero variance (all values equal); \
         the test needs a positive variance in every group"
    );
    let e = st::levene(&[&A]).unwrap_err();
    assert_eq!(e.to_string(), "Levene: need at least 2 groups, got 1");
    let e = st::kruskal_wallis(&[&A, &[]]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "Kruskal-Wallis: group 1 has 0 observation(s); at least 1 are required"
    );
}

#[test]
fn games_howell_pair_order_and_signs() {
    let r = st::games_howell(&[&A, &B, &C]).unwrap();
    let pairs: Vec<(usize, usize)> = r.iter().map(|p| (p.a, p.b)).collect();
    assert_eq!(pairs, vec![(0, 1), (0, 2), (1, 2)]);
    for p in &r {
        assert!((p.t - p.mean_diff / p.se).abs() < 1e-14);
        assert!(p.p > 0.0 && p.p <= 1.0);
    }
    // Swapping the groups flips the sign of diff and t, not p.
    let s = st::games_howell(&[&B, &A, &C]).unwrap();
    assert_eq!(s[0].mean_diff, -r[0].mean_diff);
    assert_eq!(s[0].p, r[0].p);
}

#[test]
fn extreme_scales_never_give_nan() {
    // Values near the ends of the f64 range: the (scale-invariant) tests
    // rescale internally and succeed; `describe` succeeds unless its variance
    // itself is not representable (scale 1e170 and up), which is a
    // `Degenerate` error. Nothing is ever NaN.
    for scale in [1e-170, 1e-100, 1e100, 1e150, 1e170, 1e300] {
        let g: Vec<Vec<f64>> = [&A[..], &B[..], &C[..]]
            .iter()
            .map(|v| v.iter().map(|x| x * scale).collect())
            .collect();
        let gs: Vec<&[f64]> = g.iter().map(Vec::as_slice).collect();
        let fs: Vec<st::Result<Vec<f64>>> = vec![
            st::levene(&gs).map(|r| vec![r.statistic, r.df2, r.p]),
            st::welch_anova(&gs).map(|r| vec![r.statistic, r.df2, r.p]),
            st::brown_forsythe_means(&gs).map(|r| vec![r.statistic, r.df2, r.p]),
            st::one_way_anova(&gs).map(|r| vec![r.statistic, r.df2, r.p]),
            st::kruskal_wallis(&gs).map(|r| vec![r.statistic, r.p]),
            st::games_howell(&gs).map(|v| v.iter().flat_map(|p| [p.se, p.t, p.df, p.p]).collect()),
            st::welch_t(gs[0], gs[1]).map(|r| vec![r.statistic, r.df, r.p]),
            st::describe(gs[0]).map(|d| {
                vec![
                    d.mean,
                    d.variance,
                    d.sd,
                    d.iqr,
                    d.skewness.unwrap(),
                    d.kurtosis.unwrap(),
                ]
            }),
        ];
        for (i, r) in fs.into_iter().enumerate() {
            match r {
                Ok(v) => assert!(
                    v.iter().all(|x| x.is_finite()),
                    "scale {scale} fn {i}: {v:?}"
                ),
                Err(e) => assert!(
                    matches!(e, StatsError::Degenerate { .. }),
                    "scale {scale} fn {i}: {e:?}"
                ),
            }
        }
    }
}
