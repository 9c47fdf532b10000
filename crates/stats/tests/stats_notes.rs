//! The reference values of the project's STATS-NOTES (SPSS conventions,
//! checked there against scipy 1.17.1, pingouin 0.7.0, statsmodels 0.15.0,
//! R 4.2.2 and mpmath): a six-group unbalanced fixture with ties, raw and
//! log-transformed, and studentized-range tail values and quantiles.

use dualctl_stats::{
    brown_forsythe_means, describe, games_howell, kruskal_wallis, levene, ptukey_sf, qtukey,
    quantile_type6, welch_anova,
};

fn fixture() -> Vec<Vec<f64>> {
    vec![
        vec![10.2, 11.5, 9.8, 12.1, 10.9, 11.3, 10.4, 11.8],
        vec![13.4, 15.9, 12.2, 17.5, 14.1, 16.3, 13.0],
        vec![9.1, 9.4, 8.8, 9.9, 9.6, 9.2, 9.5, 9.0, 9.7],
        vec![20.5, 14.2, 25.8, 11.9, 18.3, 22.7],
        vec![10.9, 12.4, 11.1, 13.8, 12.4, 11.5, 10.9, 12.9],
        vec![15.2, 18.9, 13.1, 21.4, 16.6, 19.8, 14.7, 17.3],
    ]
}

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * b.abs().max(1e-300),
        "{what}: {a} vs {b}"
    );
}

/// The values both fixtures are checked on, in the order of
/// [`shared_values`]: `(what, raw value, its tolerance, log value, its
/// tolerance)`.
#[rustfmt::skip]
const SHARED: [(&str, f64, f64, f64, f64); 16] = [
    ("Levene W",    9.3750966029,    1e-9, 6.2818956995,    1e-9),
    ("Levene p",    5.686247412e-06, 1e-8, 2.17368914e-04,  1e-7),
    ("Welch F",     30.4866964031,   1e-9, 39.3529881085,   1e-9),
    ("Welch df2",   15.8525955135,   1e-9, 16.3390204226,   1e-9),
    ("Welch p",     1.352401418e-07, 1e-8, 1.509912127e-08, 1e-8),
    ("BF F*",       14.6502216449,   1e-9, 21.0241028537,   1e-9),
    ("BF df2",      10.1858810368,   1e-9, 12.5392476361,   1e-9),
    ("BF p",        2.276197083e-04, 1e-8, 1.073921329e-05, 1e-8),
    ("GH 1-2 diff", -3.6285714286,   1e-9, -0.2798829494,   1e-9),
    ("GH 1-2 SE",   0.7939396300,    1e-9, 0.0568011277,    1e-9),
    ("GH 1-2 t",    -4.5703367001,   1e-9, -4.9274188834,   1e-9),
    ("GH 1-2 df",   7.8003898616,    1e-9, 9.1572333141,    1e-9),
    ("GH 1-2 p",    0.0161808507,    1e-7, 0.00715521955,   1e-8),
    ("GH 3-6 t",    -7.8064692711,   1e-9, -9.9587317670,   1e-9),
    ("GH 3-6 df",   7.2037296661,    1e-9, 7.6734082212,    1e-9),
    ("GH 3-6 p",    8.070890753e-04, 1e-7, 1.098700401e-04, 1e-7),
];

/// The Games–Howell pair of groups `a` and `b` (0-based) of `r`.
fn pair(r: &[&[f64]], a: usize, b: usize) -> dualctl_stats::PairTest {
    let gh = games_howell(r).unwrap();
    gh.into_iter().find(|p| p.a == a && p.b == b).unwrap()
}

/// The [`SHARED`] values of the groups `r`: Levene, Welch and
/// Brown–Forsythe, then the Games–Howell pairs 1-2 and 3-6.
fn shared_values(r: &[&[f64]]) -> [f64; 16] {
    let l = levene(r).unwrap();
    let w = welch_anova(r).unwrap();
    let b = brown_forsythe_means(r).unwrap();
    let (p12, p36) = (pair(r, 0, 1), pair(r, 2, 5));
    [
        l.statistic,
        l.p,
        w.statistic,
        w.df2,
        w.p,
        b.statistic,
        b.df2,
        b.p,
        p12.mean_diff,
        p12.se,
        p12.t,
        p12.df,
        p12.p,
        p36.t,
        p36.df,
        p36.p,
    ]
}

/// Checks the [`SHARED`] values of `r`, the log fixture's if `log`.
fn check_shared(r: &[&[f64]], log: bool) {
    for (&(what, raw, raw_tol, ln, ln_tol), got) in SHARED.iter().zip(shared_values(r)) {
        let (want, tol) = if log { (ln, ln_tol) } else { (raw, raw_tol) };
        close(got, want, tol, what);
    }
}

#[test]
fn raw_fixture() {
    let g = fixture();
    let r: Vec<&[f64]> = g.iter().map(Vec::as_slice).collect();
    let d = describe(r[0]).unwrap();
    close(d.mean, 11.0, 1e-12, "G1 mean");
    close(d.variance, 0.6628571429, 1e-9, "G1 var");
    close(d.median, 11.1, 1e-12, "G1 median");
    close(d.skewness.unwrap(), -0.1630619987, 1e-8, "G1 skew");
    close(d.kurtosis.unwrap(), -1.3439209275, 1e-8, "G1 kurt");
    close(quantile_type6(r[0], 0.25).unwrap(), 10.25, 1e-12, "G1 Q1");
    close(quantile_type6(r[0], 0.75).unwrap(), 11.725, 1e-12, "G1 Q3");
    close(quantile_type6(r[3], 0.25).unwrap(), 13.625, 1e-12, "G4 Q1");
    close(quantile_type6(r[3], 0.75).unwrap(), 23.475, 1e-12, "G4 Q3");
    check_shared(&r, false);
    let k = kruskal_wallis(&r).unwrap();
    close(k.statistic, 37.6110549254, 1e-9, "KW H");
    close(k.p, 4.516636629e-07, 1e-8, "KW p");
    let p46 = pair(&r, 3, 5);
    close(p46.t, 0.7560606766, 1e-9, "GH 4-6 t");
    close(p46.df, 7.1478458596, 1e-9, "GH 4-6 df");
    close(p46.p, 0.9671793302, 1e-8, "GH 4-6 p");
}

#[test]
fn log_fixture() {
    let g: Vec<Vec<f64>> = fixture()
        .iter()
        .map(|v| v.iter().map(|x| x.ln()).collect())
        .collect();
    let r: Vec<&[f64]> = g.iter().map(Vec::as_slice).collect();
    check_shared(&r, true);
}

#[test]
fn studentized_range_tail_and_quantiles() {
    let tails = [
        (3.5, 3, 12.0, 6.999549e-02),
        (3.772929, 3, 12.0, 5.000000e-02),
        (1.0, 2, 5.0, 5.110841e-01),
        (2.5, 6, 600.5, 4.875059e-01),
        (4.0, 6, 20.0, 9.345261e-02),
        (5.0, 6, 998.0, 5.676069e-03),
        (6.0, 6, 10.0, 1.563021e-02),
        (0.5, 6, 500.0, 9.992732e-01),
        (3.0, 6, 750.25, 2.773009e-01),
    ];
    for (q, k, df, p) in tails {
        close(
            ptukey_sf(q, k, df).unwrap(),
            p,
            2e-6,
            &format!("P(Q > {q}; {k}, {df})"),
        );
    }
    // Tails to more digits (the last three from mpmath).
    #[rustfmt::skip]
    let far = [
        (4.5,       6, 499.0,     1.9272314307e-02,  1e-8, "P(Q > 4.5; 6, 499)"),
        (8.0,       6, 800.0,     3.20688299839e-07, 1e-8, "mpmath 8"),
        (10.0,      6, 900.0,     4.62702002484e-11, 1e-8, "mpmath 10"),
        (14.083774, 6, 7.6734082, 1.09870040127e-04, 1e-6, "mpmath 14.08"),
    ];
    for (q, k, df, p, tol, what) in far {
        close(ptukey_sf(q, k, df).unwrap(), p, tol, what);
    }
    for (df, q) in [
        (10.0, 4.91201575483784),
        (20.0, 4.44523661932230),
        (60.0, 4.16316081560632),
        (120.0, 4.09598598886727),
        (499.0, 4.04582273449381),
        (998.0, 4.03794831428500),
        (f64::INFINITY, 4.03009208664270),
    ] {
        close(
            qtukey(0.95, 6, df).unwrap(),
            q,
            1e-8,
            &format!("q_0.95(6, {df})"),
        );
    }
}
