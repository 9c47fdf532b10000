//! Statistics used by the panels: quantiles, boxplot statistics (Tukey's hinges, SPSS
//! outliers / extremes), histogram bins, normal quantile function and Q-Q plotting
//! positions (Van der Waerden).

use dualctl_plot::stats::{
    finite_sorted, histogram, mean_sd, normal_pdf, normal_quantile, qq_points, quantile_sorted,
};
use dualctl_plot::{box_stats, BoxStats};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn linear_interpolation_quantiles() {
    let v = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(quantile_sorted(&v, 0.0), 1.0);
    assert_eq!(quantile_sorted(&v, 1.0), 4.0);
    assert_eq!(quantile_sorted(&v, 0.5), 2.5);
    assert_eq!(quantile_sorted(&v, 0.25), 1.75); // h = 0.75
    assert_eq!(quantile_sorted(&[7.0], 0.3), 7.0);
    assert!(quantile_sorted(&[], 0.5).is_nan());
    assert!(quantile_sorted(&v, 1.5).is_nan());
    assert_eq!(
        finite_sorted(&[3.0, f64::NAN, 1.0, f64::INFINITY]),
        vec![1.0, 3.0]
    );
}

#[test]
fn boxplot_uses_tukey_hinges_stats_notes_check() {
    // STATS-NOTES check (n = 10): lower half −1.88 … 2.24 → hinge 1.34, upper half
    // 3.42 … 11.84 → hinge 4.91 (type-7 quartiles would give 1.3775 and 4.5075).
    // Box length 3.57: inner fences 1.34 − 5.355 = −4.015 and 4.91 + 5.355 = 10.265,
    // outer fences −9.37 and 15.62 → 11.84 is an outlier, not an extreme;
    // whiskers −1.88 and 6.52.
    let x = [4.3, -1.88, 11.84, 1.34, 2.24, -0.97, 6.52, 3.42, 1.49, 4.91];
    let s = box_stats(&x).unwrap();
    assert_eq!(s.n, 10);
    assert_eq!((s.q1, s.q3), (1.34, 4.91));
    assert!(close(s.median, (2.24 + 3.42) / 2.0, 1e-15));
    assert!(close(s.iqr, 3.57, 1e-12));
    assert_eq!((s.whisker_lo, s.whisker_hi), (-1.88, 6.52));
    assert_eq!(s.outliers, vec![11.84]);
    assert!(s.extremes.is_empty());
}

#[test]
fn boxplot_hinges_match_r_fivenum() {
    // fivenum(c(1,2,3,4,5,6,7)) = 1, 2.5, 4, 5.5, 7 (odd n: the halves share the median).
    let s = box_stats(&[7.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
    assert_eq!((s.q1, s.median, s.q3), (2.5, 4.0, 5.5));
    assert_eq!((s.whisker_lo, s.whisker_hi), (1.0, 7.0));
    assert!(s.outliers.is_empty() && s.extremes.is_empty());

    // fivenum(c(1,2,3,4,5,6,7,8,100)) = 1, 3, 5, 7, 100: box length 4, outer fence
    // 7 + 12 = 19 → 100 is an extreme; the upper whisker stops at 8 (inner fence 13).
    let s = box_stats(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 100.0, f64::NAN]).unwrap();
    assert_eq!(s.n, 9);
    assert_eq!((s.q1, s.median, s.q3, s.iqr), (3.0, 5.0, 7.0, 4.0));
    assert_eq!((s.whisker_lo, s.whisker_hi), (1.0, 8.0));
    assert!(s.outliers.is_empty());
    assert_eq!(s.extremes, vec![100.0]);

    // fivenum(1:8) = 1, 2.5, 4.5, 6.5, 8 (type-7 quartiles: 2.75 and 6.25).
    let s = box_stats(&(1..=8).map(f64::from).collect::<Vec<_>>()).unwrap();
    assert_eq!((s.q1, s.median, s.q3), (2.5, 4.5, 6.5));
    // fivenum(c(1, 2)) = 1, 1, 1.5, 2, 2.
    let s = box_stats(&[2.0, 1.0]).unwrap();
    assert_eq!((s.q1, s.median, s.q3), (1.0, 1.5, 2.0));
}

#[test]
fn boxplot_hand_computed_example() {
    // n = 12 (the NaN is skipped): 1..10, 20, 40.
    // Lower half 1..6 → hinge 3.5; median 6.5; upper half 7, 8, 9, 10, 20, 40 → 9.5;
    // box length 6. Inner fences 3.5 − 9 = −5.5 and 9.5 + 9 = 18.5;
    // outer fences 3.5 − 18 = −14.5 and 9.5 + 18 = 27.5.
    // → whiskers 1 and 10, 20 is an outlier, 40 an extreme.
    let mut data: Vec<f64> = (1..=10).map(f64::from).collect();
    data.extend([40.0, f64::NAN, 20.0]);
    let s = box_stats(&data).unwrap();
    assert_eq!(
        s,
        BoxStats {
            n: 12,
            q1: 3.5,
            median: 6.5,
            q3: 9.5,
            iqr: 6.0,
            whisker_lo: 1.0,
            whisker_hi: 10.0,
            outliers: vec![20.0],
            extremes: vec![40.0],
        }
    );
}

#[test]
fn boxplot_low_side_and_fence_boundaries() {
    // 0, 10, 10, 10, 10, 20: hinges 10 and 10 (depths 2 and 5), box length 0.
    // Every value ≠ 10 is beyond 3 · 0 → extreme; whiskers collapse onto the box.
    let s = box_stats(&[0.0, 10.0, 10.0, 10.0, 10.0, 20.0]).unwrap();
    assert_eq!((s.q1, s.q3, s.iqr), (10.0, 10.0, 0.0));
    assert_eq!((s.whisker_lo, s.whisker_hi), (10.0, 10.0));
    assert_eq!(s.extremes, vec![0.0, 20.0]);
    assert!(s.outliers.is_empty());

    // −9, 1, 2, …, 9 (n = 10): hinges 2 (depth 3) and 7 (depth 8), box length 5.
    // Lower inner fence 2 − 7.5 = −5.5, outer 2 − 15 = −13 → −9 is an outlier.
    let mut d: Vec<f64> = (1..=9).map(f64::from).collect();
    d.push(-9.0);
    let s = box_stats(&d).unwrap();
    assert_eq!((s.q1, s.q3), (2.0, 7.0));
    assert_eq!(s.outliers, vec![-9.0]);
    assert!(s.extremes.is_empty());
    assert_eq!((s.whisker_lo, s.whisker_hi), (1.0, 9.0));

    // 0, 1, 2, 3, x: hinges 1 and 3, box length 2, inner fence 6, outer fence 9.
    // A value exactly on the inner fence is inside (the whisker reaches it) …
    let s = box_stats(&[0.0, 1.0, 2.0, 3.0, 6.0]).unwrap();
    assert_eq!((s.q1, s.q3, s.whisker_hi), (1.0, 3.0, 6.0));
    assert!(s.outliers.is_empty() && s.extremes.is_empty());
    // … and one exactly on the outer fence is an outlier, not an extreme.
    let s = box_stats(&[0.0, 1.0, 2.0, 3.0, 9.0]).unwrap();
    assert_eq!((s.whisker_hi, s.outliers.clone()), (3.0, vec![9.0]));
    assert!(s.extremes.is_empty());

    assert!(box_stats(&[]).is_none());
    assert!(box_stats(&[f64::NAN, f64::INFINITY]).is_none());
    let one = box_stats(&[2.0]).unwrap();
    assert_eq!(
        (one.q1, one.median, one.q3, one.whisker_lo, one.whisker_hi),
        (2.0, 2.0, 2.0, 2.0, 2.0)
    );
}

#[test]
fn normal_quantile_known_values() {
    let cases = [
        (0.975, 1.959963984540054),
        (0.025, -1.959963984540054),
        (0.5, 0.0),
        (0.8413447460685429, 1.0),
        (0.999, 3.090232306167813),
        (0.1, -1.2815515655446004),
        (0.9, 1.2815515655446004),
        (0.3, -0.5244005127080407),
        (1e-10, -6.361340902404056),
        (1e-300, -37.0470962993612),
    ];
    for (p, z) in cases {
        let got = normal_quantile(p);
        assert!(
            close(got, z, 1e-9 * z.abs().max(1.0)),
            "Φ⁻¹({p}) = {got}, want {z}"
        );
    }
    assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
    assert_eq!(normal_quantile(1.0), f64::INFINITY);
    assert!(normal_quantile(-0.1).is_nan() && normal_quantile(1.1).is_nan());
    assert!(normal_quantile(f64::NAN).is_nan());
    // Antisymmetry across all three branches.
    for p in [1e-5, 1e-3, 0.01, 0.2, 0.4, 0.49] {
        assert!(close(normal_quantile(p), -normal_quantile(1.0 - p), 1e-9));
    }
}

#[test]
fn normal_pdf_values() {
    assert!(close(normal_pdf(0.0, 0.0, 1.0), 0.3989422804014327, 1e-15));
    assert!(close(normal_pdf(3.0, 1.0, 2.0), 0.12098536225957168, 1e-15));
}

#[test]
fn qq_points_use_van_der_waerden_positions() {
    // n = 3: p_r = r/4 → 0.25, 0.5, 0.75; Φ⁻¹(0.75) = 0.6744897501960817.
    let pts = qq_points(&[3.0, f64::NAN, 1.0, 2.0]);
    assert_eq!(pts.len(), 3);
    let z75 = 0.6744897501960817;
    assert!(close(pts[0].0, -z75, 1e-12));
    assert!(close(pts[1].0, 0.0, 1e-15));
    assert!(close(pts[2].0, z75, 1e-12));
    assert_eq!((pts[0].1, pts[1].1, pts[2].1), (1.0, 2.0, 3.0));

    // Ties: 1, 2, 2, 3 (n = 4) have ranks 1, 2.5, 2.5, 4 → p = 0.2, 0.5, 0.5, 0.8;
    // Φ⁻¹(0.8) = 0.8416212335729143. The two 2s share the point (0, 2).
    let pts = qq_points(&[2.0, 3.0, 2.0, 1.0]);
    let z80 = 0.8416212335729143;
    let want = [(-z80, 1.0), (0.0, 2.0), (0.0, 2.0), (z80, 3.0)];
    assert_eq!(pts.len(), 4);
    for (got, want) in pts.iter().zip(want) {
        assert!(close(got.0, want.0, 1e-12) && got.1 == want.1, "{pts:?}");
    }
    // Reference line mean + sd · z: mean 2, sd √(2/3).
    let (m, sd) = mean_sd(&[2.0, 3.0, 2.0, 1.0]).unwrap();
    assert_eq!(m, 2.0);
    assert!(close(sd, (2.0f64 / 3.0).sqrt(), 1e-15));

    // All tied: every point at the mean rank (n+1)/2 → p = 0.5 → z = 0.
    assert!(qq_points(&[5.0; 4])
        .iter()
        .all(|&(z, x)| z == 0.0 && x == 5.0));
    assert!(qq_points(&[]).is_empty());
}

#[test]
fn histogram_bins_and_counts() {
    let data = [0.0, 0.1, 0.2, 0.5, 0.9, 1.0, f64::NAN];
    let h = histogram(&data, Some(2)).unwrap();
    assert_eq!(h.edges, vec![0.0, 0.5, 1.0]);
    assert_eq!(h.counts, vec![3, 3]); // 0.5 opens the second bin; the max closes the last
                                      // Sturges: n = 6 → ⌈log2 6⌉ + 1 = 4 bins.
    let h = histogram(&data, None).unwrap();
    assert_eq!(h.counts.len(), 4);
    assert_eq!(h.counts.iter().sum::<usize>(), 6);
    // Constant sample: one bin around the value.
    let h = histogram(&[2.0, 2.0], None).unwrap();
    assert_eq!(h.counts, vec![2]);
    assert!(h.edges[0] < 2.0 && h.edges[1] > 2.0);
    assert!(histogram(&[f64::NAN], None).is_none());
    let (m, sd) = mean_sd(&[1.0, 2.0, 3.0, f64::INFINITY]).unwrap();
    assert_eq!((m, sd), (2.0, 1.0));
}

/// Issue 14, item 9: on a log axis the box statistics are those of log10 x, so the
/// fences drawn are 1.5 / 3 box lengths as the axis shows them. These samples are
/// flagged differently on the two scales.
#[test]
fn log_axis_box_stats_use_the_log_scale() {
    use dualctl_plot::{box_stats_log10, BoxPanel};
    // Doubling values: evenly spaced on the log axis (no outlier there), but the
    // linear fences flag 64.
    let doubling = vec![1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0];
    let lin = box_stats(&doubling).unwrap();
    assert_eq!(lin.outliers, vec![64.0]);
    let log = box_stats_log10(&doubling).unwrap();
    assert!(
        log.outliers.is_empty() && log.extremes.is_empty(),
        "{log:?}"
    );
    assert!(close(log.median, 8.0, 1e-9) && close(log.whisker_hi, 64.0, 1e-9));
    // A tiny value: inside the linear fences, an extreme three decades below on the log axis.
    let tiny = vec![0.001, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
    assert!(box_stats(&tiny).unwrap().extremes.is_empty());
    let log = box_stats_log10(&tiny).unwrap();
    assert_eq!(log.extremes.len(), 1);
    assert!(close(log.extremes[0], 0.001, 1e-12));
    // Non-positive values cannot be placed on a log axis.
    assert_eq!(box_stats_log10(&[-1.0, 0.0, 2.0]).unwrap().n, 1);
    // The panel draws what it computes: log statistics on a log panel.
    let p = BoxPanel::new("", "C")
        .log_y(true)
        .with_group("a", doubling.clone());
    assert_eq!(p.box_stats(), vec![box_stats_log10(&doubling)]);
    let p = p.log_y(false);
    assert_eq!(p.box_stats(), vec![box_stats(&doubling)]);
}
