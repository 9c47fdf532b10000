//! The small amount of statistics the panels need, following SPSS's conventions (the
//! figures reproduce SPSS output):
//!
//! * boxplots ([`box_stats`]) as SPSS Explore draws them: the box spans **Tukey's
//!   hinges** (R's `fivenum`, not percentiles), whiskers reach the last value within
//!   1.5 box lengths of the box, values beyond that are outliers and values beyond
//!   3 box lengths extremes;
//! * normal Q-Q plotting positions ([`qq_points`]) as in SPSS Explore: **Van der
//!   Waerden** `r/(n+1)` with tied values given their mean rank;
//! * linear-interpolation (type 7) quantiles ([`quantile_sorted`], not used for the
//!   boxplot), histogram binning, the normal pdf and the normal quantile function
//!   (Wichura's AS241).
//!
//! Every function here ignores non-finite input values instead of failing.

/// Quantile of already **sorted**, finite data by linear interpolation between order
/// statistics (Hyndman & Fan type 7, the default of R and NumPy): with `h = (n-1)p`,
/// `Q(p) = x[⌊h⌋] + (h-⌊h⌋)(x[⌊h⌋+1] - x[⌊h⌋])`.
///
/// Returns NaN for empty data or `p` outside `[0, 1]`.
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    let frac = h - lo as f64;
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

/// The finite values of `data`, sorted ascending.
pub fn finite_sorted(data: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = data.iter().copied().filter(|x| x.is_finite()).collect();
    dualctl_stats::sort_total(&mut v);
    v
}

/// Tukey boxplot statistics of one group, as SPSS Explore draws them.
///
/// The box is Tukey's hinges, not percentiles: the field names `q1`/`q3` are kept for
/// familiarity, but they hold the lower/upper **hinge**, and `iqr` is the hinge spread
/// (SPSS's "box length").
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    /// Number of finite values used.
    pub n: usize,
    /// Lower Tukey hinge (R `fivenum()[2]`): the median of the lower half of the sorted
    /// data, the half including the median when `n` is odd. *Not* the 25th percentile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Upper Tukey hinge (R `fivenum()[4]`): the median of the upper half, including the
    /// median when `n` is odd. *Not* the 75th percentile.
    pub q3: f64,
    /// Hinge spread `q3 - q1`, the box length.
    pub iqr: f64,
    /// Lower whisker end: the smallest value `>= q1 - 1.5 box lengths`.
    pub whisker_lo: f64,
    /// Upper whisker end: the largest value `<= q3 + 1.5 box lengths`.
    pub whisker_hi: f64,
    /// Outliers: more than 1.5 but at most 3 box lengths beyond the box (drawn as
    /// circles, SPSS "o"), ascending.
    pub outliers: Vec<f64>,
    /// Extremes: more than 3 box lengths beyond the box (drawn as stars, SPSS "*"),
    /// ascending.
    pub extremes: Vec<f64>,
}

/// Tukey's five-number summary `(min, lower hinge, median, upper hinge, max)` of
/// already **sorted**, finite, non-empty data, computed exactly as R's `fivenum`:
/// with `n4 = ⌊(n+3)/2⌋ / 2` the depths are `1, n4, (n+1)/2, n+1-n4, n` (1-based), and a
/// half-integer depth averages its two neighbouring order statistics.
fn fivenum_sorted(sorted: &[f64]) -> [f64; 5] {
    let n = sorted.len();
    debug_assert!(n > 0);
    // Depths doubled, so they are integers: 2·n4 = ⌊(n+3)/2⌋.
    let n4x2 = (n + 3) / 2;
    let depths_x2 = [2, n4x2, n + 1, 2 * (n + 1) - n4x2, 2 * n];
    depths_x2.map(|d2| {
        // 1-based depth d = d2/2 → 0-based indices ⌊d⌋-1 and ⌈d⌉-1.
        let (lo, hi) = (d2 / 2 - 1, d2.div_ceil(2) - 1);
        0.5 * (sorted[lo] + sorted[hi])
    })
}

/// Boxplot statistics (SPSS Explore / Tukey) of the finite values of `data`; `None` when
/// there are none.
///
/// The box runs from the lower to the upper Tukey hinge (R `fivenum`, see [`BoxStats`]),
/// with the median line; with the box length `h = q3 - q1`, values within `1.5 h` of the
/// box are inside (a value exactly on that fence is inside), the whiskers end at the
/// most extreme inside values, values more than `1.5 h` but at most `3 h` from the box
/// are outliers and values more than `3 h` from it extremes.
pub fn box_stats(data: &[f64]) -> Option<BoxStats> {
    let v = finite_sorted(data);
    if v.is_empty() {
        return None;
    }
    let [_, q1, median, q3, _] = fivenum_sorted(&v);
    let iqr = q3 - q1;
    let (in_lo, in_hi) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let (ex_lo, ex_hi) = (q1 - 3.0 * iqr, q3 + 3.0 * iqr);
    let inside = || v.iter().copied().filter(|&x| x >= in_lo && x <= in_hi);
    // The hinges lie between data points, so `inside` is never empty; fall back anyway.
    let whisker_lo = inside().next().unwrap_or(q1);
    let whisker_hi = inside().next_back().unwrap_or(q3);
    let mut outliers = Vec::new();
    let mut extremes = Vec::new();
    for &x in &v {
        if x < ex_lo || x > ex_hi {
            extremes.push(x);
        } else if x < in_lo || x > in_hi {
            outliers.push(x);
        }
    }
    Some(BoxStats {
        n: v.len(),
        q1,
        median,
        q3,
        iqr,
        whisker_lo,
        whisker_hi,
        outliers,
        extremes,
    })
}

/// Boxplot statistics of the positive finite values of `data` computed on the base-10
/// logarithmic scale, as a log axis shows them, and returned in data units: hinges,
/// median, fences, whiskers, outliers and extremes are those of [`box_stats`] on
/// `log10(x)`, mapped back by `10^v` (so the box length `iqr` is `q3 - q1` in data
/// units, while the fences are 1.5 and 3 box lengths *of log10 x*). Values ≤ 0 cannot be
/// placed on a log axis and are dropped; `None` when no value is left.
pub fn box_stats_log10(data: &[f64]) -> Option<BoxStats> {
    let logs: Vec<f64> = data
        .iter()
        .copied()
        .filter(|&x| x > 0.0 && x.is_finite())
        .map(f64::log10)
        .collect();
    let s = box_stats(&logs)?;
    let back = |v: f64| 10f64.powf(v);
    let (q1, q3) = (back(s.q1), back(s.q3));
    Some(BoxStats {
        n: s.n,
        q1,
        median: back(s.median),
        q3,
        iqr: q3 - q1,
        whisker_lo: back(s.whisker_lo),
        whisker_hi: back(s.whisker_hi),
        outliers: s.outliers.into_iter().map(back).collect(),
        extremes: s.extremes.into_iter().map(back).collect(),
    })
}

/// Sample mean and standard deviation (n-1 denominator) of the finite values.
/// Returns `None` when there are no finite values; the sd is 0 for a single value.
pub fn mean_sd(data: &[f64]) -> Option<(f64, f64)> {
    let v: Vec<f64> = data.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    Some((mean, sd))
}

/// Equal-width histogram of the finite values.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// Bin edges, `counts.len() + 1` of them, ascending.
    pub edges: Vec<f64>,
    /// Count per bin; bins are `[e_i, e_{i+1})`, the last one closed.
    pub counts: Vec<usize>,
}

impl Histogram {
    /// Width of one bin.
    pub fn bin_width(&self) -> f64 {
        self.edges[1] - self.edges[0]
    }
}

/// Bins the finite values of `data` into `bins` equal-width bins spanning `[min, max]`
/// (Sturges' rule `⌈log2 n⌉ + 1` when `bins` is `None` or 0, capped at 1000).
/// A constant sample gets one bin of width 1 (or 10 % of |value|) centred on it.
/// `None` when there is no finite value.
pub fn histogram(data: &[f64], bins: Option<usize>) -> Option<Histogram> {
    let v = finite_sorted(data);
    let (min, max) = (*v.first()?, *v.last()?);
    let k = match bins {
        Some(b) if b > 0 => b.min(1000),
        _ => ((v.len() as f64).log2().ceil() as usize + 1).clamp(1, 1000),
    };
    let span = max - min;
    if span <= 0.0 || !span.is_finite() {
        let half = if min == 0.0 { 0.5 } else { 0.05 * min.abs() };
        return Some(Histogram {
            edges: vec![min - half, min + half],
            counts: vec![v.len()],
        });
    }
    let width = span / k as f64;
    let edges: Vec<f64> = (0..=k)
        .map(|i| if i == k { max } else { min + width * i as f64 })
        .collect();
    let mut counts = vec![0usize; k];
    for &x in &v {
        let i = (((x - min) / width).floor() as usize).min(k - 1);
        counts[i] += 1;
    }
    Some(Histogram { edges, counts })
}

/// Density of the normal distribution `N(mean, sd²)` at `x`.
pub fn normal_pdf(x: f64, mean: f64, sd: f64) -> f64 {
    let z = (x - mean) / sd;
    (-0.5 * z * z).exp() / (sd * (2.0 * std::f64::consts::PI).sqrt())
}

/// The standard normal quantile function Φ⁻¹(p) (Wichura 1988, algorithm AS241 PPND16,
/// relative accuracy about 1e-16).
///
/// Returns −∞ for `p == 0`, +∞ for `p == 1` and NaN outside `[0, 1]` or for NaN.
#[allow(clippy::excessive_precision)]
pub fn normal_quantile(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        let num = (((((((2.5090809287301226727e+3 * r + 3.3430575583588128105e+4) * r
            + 6.7265770927008700853e+4)
            * r
            + 4.5921953931549871457e+4)
            * r
            + 1.3731693765509461125e+4)
            * r
            + 1.9715909503065514427e+3)
            * r
            + 1.3314166789178437745e+2)
            * r
            + 3.3871328727963666080e+0)
            * q;
        let den = ((((((5.2264952788528545610e+3 * r + 2.8729085735721942674e+4) * r
            + 3.9307895800092710610e+4)
            * r
            + 2.1213794301586595867e+4)
            * r
            + 5.3941960214247511077e+3)
            * r
            + 6.8718700749205790830e+2)
            * r
            + 4.2313330701600911252e+1)
            * r
            + 1.0;
        return num / den;
    }
    let r = if q < 0.0 { p } else { 1.0 - p };
    let mut r = (-r.ln()).sqrt();
    let x = if r <= 5.0 {
        r -= 1.6;
        let num = ((((((7.7454501427834140764e-4 * r + 2.2723844989269184583e-2) * r
            + 2.4178072517745061177e-1)
            * r
            + 1.2704582524523683826e+0)
            * r
            + 3.6478483247632045160e+0)
            * r
            + 5.7694972214606914055e+0)
            * r
            + 4.6303378461565452959e+0)
            * r
            + 1.4234371107496835773e+0;
        let den = ((((((1.0507500716444168432e-9 * r + 5.4759380849953449460e-4) * r
            + 1.5198666563616457197e-2)
            * r
            + 1.4810397642748007459e-1)
            * r
            + 6.8976733498510000455e-1)
            * r
            + 1.6763848301838038494e+0)
            * r
            + 2.0531916266377588219e+0)
            * r
            + 1.0;
        num / den
    } else {
        r -= 5.0;
        let num = ((((((2.0103343992922881327e-7 * r + 2.7115555687434875782e-5) * r
            + 1.2426609473880784386e-3)
            * r
            + 2.6532189526576123093e-2)
            * r
            + 2.9656057182850489123e-1)
            * r
            + 1.7848265399172913358e+0)
            * r
            + 5.4637849111641143699e+0)
            * r
            + 6.6579046435011037772e+0;
        let den = ((((((2.0442631033899397856e-15 * r + 1.4215117583164458887e-7) * r
            + 1.8463183175100546818e-5)
            * r
            + 7.8686913114561325910e-4)
            * r
            + 1.4875361290850614853e-2)
            * r
            + 1.3692988092273580531e-1)
            * r
            + 5.9983220655588793769e-1)
            * r
            + 1.0;
        num / den
    };
    if q < 0.0 {
        -x
    } else {
        x
    }
}

/// Normal Q-Q plot points of the finite values of `data`, as SPSS Explore computes
/// them: `(z_i, x_(i))` for the sorted sample `x_(i)` with theoretical quantile
/// `z_i = Φ⁻¹(r_i/(n + 1))` (Van der Waerden's plotting positions), `r_i` the rank of
/// `x_(i)` with tied values all given their mean rank (so ties share one point).
///
/// The panel's reference line is `mean + sd · z` (sample mean and sd, see [`mean_sd`]).
pub fn qq_points(data: &[f64]) -> Vec<(f64, f64)> {
    let v = finite_sorted(data);
    let n1 = v.len() as f64 + 1.0;
    let mut out = Vec::with_capacity(v.len());
    let mut i = 0;
    while i < v.len() {
        // Run of ties v[i..j]: 1-based ranks i+1..=j, mean rank (i+1+j)/2.
        let j = i + v[i..].iter().take_while(|&&x| x == v[i]).count();
        let z = normal_quantile((i + 1 + j) as f64 / 2.0 / n1);
        out.extend(v[i..j].iter().map(|&x| (z, x)));
        i = j;
    }
    out
}
