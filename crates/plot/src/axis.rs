//! A single coordinate type for every panel: linear, base-10 logarithmic or categorical,
//! with its own tick placement and tick-label formatting.

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use std::ops::Range;

/// What kind of axis.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum AxisKind {
    /// Linear axis.
    Linear,
    /// Base-10 logarithmic axis; `lo` and `hi` are positive.
    Log,
    /// Categories at 0, 1, …, n-1 with the given (already fitted) labels;
    /// the range is `-0.5 .. n-0.5`.
    Category(Vec<String>),
}

/// A value axis `lo..hi`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub kind: AxisKind,
    /// Target maximum number of major ticks (labels).
    pub max_ticks: usize,
}

impl Axis {
    pub fn linear(lo: f64, hi: f64) -> Self {
        Axis {
            lo,
            hi,
            kind: AxisKind::Linear,
            max_ticks: 8,
        }
    }

    pub fn log(lo: f64, hi: f64) -> Self {
        Axis {
            lo,
            hi,
            kind: AxisKind::Log,
            max_ticks: 8,
        }
    }

    pub fn category(labels: Vec<String>) -> Self {
        let n = labels.len().max(1) as f64;
        Axis {
            lo: -0.5,
            hi: n - 0.5,
            kind: AxisKind::Category(labels),
            max_ticks: n as usize + 1,
        }
    }

    pub fn with_max_ticks(mut self, n: usize) -> Self {
        self.max_ticks = n.max(2);
        self
    }

    pub fn is_log(&self) -> bool {
        self.kind == AxisKind::Log
    }

    /// Whether a data value can be placed on this axis at all.
    pub fn accepts(&self, v: f64) -> bool {
        v.is_finite() && (!self.is_log() || v > 0.0)
    }

    /// Position of `v` as a fraction of the axis (0 at `lo`, 1 at `hi`).
    pub fn frac(&self, v: f64) -> f64 {
        match self.kind {
            AxisKind::Log => {
                let (a, b) = (self.lo.log10(), self.hi.log10());
                (v.log10() - a) / (b - a)
            }
            _ => (v - self.lo) / (self.hi - self.lo),
        }
    }

    /// Pixel position of `v` between `limit.0` (at `lo`) and `limit.1` (at `hi`).
    pub fn to_pixel(&self, v: f64, limit: (i32, i32)) -> i32 {
        let t = self.frac(v);
        let p = f64::from(limit.0) + t * f64::from(limit.1 - limit.0);
        if p.is_nan() {
            return limit.0;
        }
        // Keep far-away points representable for the rasteriser.
        p.round().clamp(-1.0e6, 1.0e6) as i32
    }

    /// Major tick values, at most about `max_ticks` of them.
    pub fn major_ticks(&self) -> Vec<f64> {
        let max = self.max_ticks.max(2);
        match &self.kind {
            AxisKind::Linear => linear_ticks(self.lo, self.hi, max).0,
            AxisKind::Log => log_ticks(self.lo, self.hi, max),
            AxisKind::Category(labels) => {
                let n = labels.len();
                let step = n.div_ceil(max.max(1)).max(1);
                (0..n).step_by(step).map(|i| i as f64).collect()
            }
        }
    }

    /// Minor tick values for light grid lines.
    fn minor_ticks(&self, max: usize) -> Vec<f64> {
        let n_major = self.max_ticks.max(2);
        match &self.kind {
            AxisKind::Linear => {
                let (_, step) = linear_ticks(self.lo, self.hi, n_major);
                let minor = step / 5.0;
                let first = (self.lo / minor).ceil() as i64;
                let last = (self.hi / minor).floor() as i64;
                if last < first || (last - first) as usize > max {
                    return Vec::new();
                }
                (first..=last).map(|k| k as f64 * minor).collect()
            }
            AxisKind::Log => {
                let d0 = self.lo.log10().floor() as i32;
                let d1 = self.hi.log10().ceil() as i32;
                if d1 - d0 > 6 {
                    return Vec::new();
                }
                let mut v = Vec::new();
                for d in d0..=d1 {
                    for m in 1..10 {
                        let x = f64::from(m) * 10f64.powi(d);
                        if x >= self.lo && x <= self.hi {
                            v.push(x);
                        }
                    }
                }
                if v.len() > max {
                    Vec::new()
                } else {
                    v
                }
            }
            AxisKind::Category(_) => Vec::new(),
        }
    }

    /// Tick label of `v`.
    pub fn label(&self, v: f64) -> String {
        match &self.kind {
            AxisKind::Linear => {
                let (_, step) = linear_ticks(self.lo, self.hi, self.max_ticks.max(2));
                format_linear(v, step, self.lo.abs().max(self.hi.abs()))
            }
            AxisKind::Log => {
                let k = log_label_stride(self.lo, self.hi, self.max_ticks.max(2));
                let e = v.log10();
                let d0 = self.lo.log10().ceil() as i32;
                let is_decade = (e - e.round()).abs() < 1e-9;
                if k > 1 && !(is_decade && (e.round() as i32 - d0) % k == 0) {
                    String::new()
                } else {
                    format_sig(v, 3)
                }
            }
            AxisKind::Category(labels) => {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                    labels[i as usize].clone()
                } else {
                    String::new()
                }
            }
        }
    }
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.to_pixel(*value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor_ticks(hint.max_num_points())
        } else {
            self.major_ticks()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format(value: &f64) -> String {
        format_sig(*value, 4)
    }

    fn format_ext(&self, value: &f64) -> String {
        self.label(*value)
    }
}

/// A "nice" step (1, 2, 2.5 or 5 × 10^k) at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let e = raw.log10().floor();
    let base = 10f64.powf(e);
    let m = raw / base;
    let nice = if m <= 1.0 + 1e-9 {
        1.0
    } else if m <= 2.0 + 1e-9 {
        2.0
    } else if m <= 2.5 + 1e-9 {
        2.5
    } else if m <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    nice * base
}

/// Linear ticks inside `[lo, hi]` with a nice step giving at most `max` ticks.
fn linear_ticks(lo: f64, hi: f64, max: usize) -> (Vec<f64>, f64) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], 1.0);
    }
    let mut step = nice_step(span / max.max(2) as f64);
    loop {
        let first = (lo / step - 1e-9).ceil();
        let last = (hi / step + 1e-9).floor();
        let count = last - first + 1.0;
        if count <= max as f64 || !count.is_finite() {
            let ticks = if count.is_finite() && count >= 1.0 {
                (0..count as usize)
                    .map(|k| {
                        let v = (first + k as f64) * step;
                        if v.abs() < step * 1e-9 {
                            0.0
                        } else {
                            v
                        }
                    })
                    .collect()
            } else {
                Vec::new()
            };
            return (ticks, step);
        }
        step = nice_step(step * 1.01);
    }
}

/// Log ticks: every power of ten in range (tick marks and grid lines on each decade; only
/// every k-th decade is *labelled* when there are more than `max`, see [`log_label_stride`]),
/// plus the 2 and 5 multiples in the partial decades at either end (or everywhere when
/// there are few decades) while the total stays within `max`, so the data's ends always
/// have a labelled tick near them; falls back to linear ticks within a decade.
fn log_ticks(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    let d0 = lo.log10().ceil() as i32;
    let d1 = hi.log10().floor() as i32;
    let decades = d1 - d0 + 1;
    if decades >= 2 {
        let mut v: Vec<f64> = (d0..=d1).map(|d| 10f64.powi(d)).collect();
        let in_range = |x: f64| x >= lo * (1.0 - 1e-12) && x <= hi * (1.0 + 1e-12);
        let mults = |d: i32| [2.0, 5.0].map(|m| m * 10f64.powi(d));
        // The partial decades at the ends first (they hold the data's extremes),
        // then the inner ones when there is room.
        let mut ends: Vec<f64> = mults(d0 - 1)
            .into_iter()
            .chain(mults(d1))
            .filter(|&x| in_range(x))
            .collect();
        ends.sort_by(f64::total_cmp);
        if v.len() + ends.len() <= max {
            v.extend(ends);
            let inner: Vec<f64> = (d0..d1).flat_map(mults).filter(|&x| in_range(x)).collect();
            if v.len() + inner.len() <= max {
                v.extend(inner);
            }
        } else if v.len() < max {
            // Room for one: the multiple nearest the lower end (the small values of an
            // error plot are what a reader looks up).
            if let Some(&x) = ends.iter().find(|&&x| x < 10f64.powi(d0)) {
                v.push(x);
            }
        }
        v.sort_by(f64::total_cmp);
        v
    } else {
        let (mut v, _) = linear_ticks(lo, hi, max.min(6));
        v.retain(|&x| x > 0.0);
        if v.len() < 2 {
            // Too narrow even for that: just label the ends.
            vec![lo, hi]
        } else {
            v
        }
    }
}

/// With more decades in `[lo, hi]` than `max` labels, only every k-th decade (counted from
/// the lowest) is labelled; this is k (1 when all fit).
fn log_label_stride(lo: f64, hi: f64, max: usize) -> i32 {
    let d0 = lo.log10().ceil() as i32;
    let d1 = hi.log10().floor() as i32;
    let decades = (d1 - d0 + 1).max(1) as usize;
    decades.div_ceil(max.max(1)).max(1) as i32
}

/// Formats a linear tick value `v` on an axis with tick spacing `step` and largest
/// magnitude `mag`.
pub(crate) fn format_linear(v: f64, step: f64, mag: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    if !(1e-3..1e5).contains(&mag) {
        // Scientific, with as many mantissa digits as the step needs.
        let digits = (v.abs().log10().floor() - step.log10().floor()).clamp(0.0, 6.0) as usize;
        return trim_exp(format!("{:.*e}", digits, v));
    }
    let decimals = (-(step.log10().floor())).max(0.0) as usize;
    let decimals = if (step / 10f64.powf(step.log10().floor()) - 2.5).abs() < 1e-6 {
        decimals + 1
    } else {
        decimals
    };
    format!("{:.*}", decimals.min(10), v)
}

/// `v` with `sig` significant digits, plain for 1e-3 ≤ |v| < 1e5, else scientific.
pub(crate) fn format_sig(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (sig as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{:.*}", decimals, v);
        trim_zeros(&s)
    } else {
        trim_exp(format!("{:.*e}", sig.saturating_sub(1), v))
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// "1.50e-5" → "1.5e-5", "1.00e3" → "1e3".
fn trim_exp(s: String) -> String {
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{}", trim_zeros(m), e),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_nice() {
        let (t, step) = linear_ticks(0.0, 10.0, 8);
        assert_eq!(step, 2.0);
        assert_eq!(t, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let (t, _) = linear_ticks(-0.03, 0.07, 6);
        assert!(t.len() <= 6 && t.len() >= 3, "{t:?}");
    }

    #[test]
    fn log_ticks_decades() {
        let t = log_ticks(1e-6, 1.0, 10);
        assert_eq!(t.len(), 7);
        let t = log_ticks(2.0, 8.0, 8);
        assert!(t.len() >= 2 && t.iter().all(|&x| (2.0..=8.0).contains(&x)));
    }

    /// Issue 14, item 11: every decade in range has a tick (the (b.i) panel of Fig. 9
    /// had none below 1e-3 though its data reached 1.5e-4), and the partial decade
    /// at the low end gets a labelled tick too.
    #[test]
    fn log_ticks_cover_every_decade() {
        for (lo, hi, max) in [
            (1.2e-4, 0.5, 4),
            (1.2e-4, 0.5, 8),
            (3e-9, 2e2, 5),
            (1e-6, 1.0, 10),
            (0.7, 300.0, 3),
        ] {
            let t = log_ticks(lo, hi, max);
            let d0 = lo.log10().ceil() as i32;
            let d1 = hi.log10().floor() as i32;
            for d in d0..=d1 {
                let x = 10f64.powi(d);
                assert!(
                    t.iter().any(|&v| (v / x - 1.0).abs() < 1e-9),
                    "[{lo}, {hi}] max {max}: no tick at 1e{d}: {t:?}"
                );
            }
            assert!(t.iter().all(|&v| v >= lo && v <= hi), "{t:?}");
        }
        // The data's low end (1.5e-4) has a tick below 1e-3.
        let t = log_ticks(1.2e-4, 0.5, 6);
        assert!(t.iter().any(|&v| v < 1e-3), "{t:?}");
        // Many decades: all ticked, every k-th labelled, the rest blank.
        let a = Axis::log(1e-12, 1e3).with_max_ticks(5);
        let t = a.major_ticks();
        assert_eq!(t.len(), 16, "{t:?}");
        let labelled: Vec<String> = t
            .iter()
            .map(|&v| a.label(v))
            .filter(|s| !s.is_empty())
            .collect();
        assert!(labelled.len() <= 5 && labelled.len() >= 4, "{labelled:?}");
    }

    #[test]
    fn formatting() {
        assert_eq!(format_linear(0.5, 0.5, 2.0), "0.5");
        assert_eq!(format_linear(2.0, 1.0, 10.0), "2");
        assert_eq!(format_linear(0.25, 0.25, 1.0), "0.25");
        assert_eq!(format_sig(1e-5, 3), "1e-5");
        assert_eq!(format_sig(0.001, 3), "0.001");
        assert_eq!(format_sig(250.0, 3), "250");
        assert_eq!(format_linear(150000.0, 50000.0, 2e5), "1.5e5");
    }

    #[test]
    fn mapping() {
        let a = Axis::linear(0.0, 10.0);
        assert_eq!(a.to_pixel(5.0, (0, 100)), 50);
        assert_eq!(a.to_pixel(5.0, (100, 0)), 50);
        let l = Axis::log(1.0, 100.0);
        assert_eq!(l.to_pixel(10.0, (0, 100)), 50);
        assert!(!l.accepts(0.0) && !l.accepts(-1.0) && l.accepts(1e-9));
        let c = Axis::category(vec!["a".into(), "b".into()]);
        assert_eq!(c.label(1.0), "b");
        assert_eq!(c.label(0.5), "");
    }
}
