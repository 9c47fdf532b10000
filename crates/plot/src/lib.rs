//! Figures for dualctl, written as both SVG and PNG with pure-Rust backends.
//!
//! A [`Figure`] is a grid of [`Panel`]s: line/trajectory plots ([`LinePanel`]), Tukey
//! boxplots ([`BoxPanel`]), means with error bars ([`MeansPanel`]), histograms with an
//! optional normal overlay ([`HistogramPanel`]), normal Q-Q plots ([`QqPanel`]) and
//! tables of coloured cells ([`HeatmapPanel`]).
//! [`save`] writes `stem.svg` and `stem.png`.
//!
//! The statistical figures follow SPSS's conventions (see [`stats`]): boxplots use
//! Tukey's hinges (R `fivenum`) with outliers beyond 1.5 and extremes beyond 3 box
//! lengths, and normal Q-Q plots use Van der Waerden plotting positions `r/(n+1)`.
//!
//! Nothing outside cargo is needed at run time: PNG text is rasterised with `ab_glyph`
//! from an embedded copy of DejaVu Sans (`assets/DejaVuSans.ttf`, licence in
//! `assets/LICENSE-DejaVu.txt`); SVG text names the `sans-serif` family.
//!
//! Bad data never makes rendering fail: non-finite points are skipped (a line is broken
//! at them), values ≤ 0 are skipped on log axes, and a panel with nothing left to draw
//! shows "no data".
//!
//! ```no_run
//! use dualctl_plot::{save, Figure, LinePanel, Series, VLine};
//! let pts: Vec<(f64, f64)> = (0..100).map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin())).collect();
//! let fig = Figure::new("Step response").with_panel(
//!     LinePanel::new("Angle", "t [s]", "θ [rad]")
//!         .with_series(Series::line("dual", pts))
//!         .with_vline(VLine::new(3.0, "fault: nan")),
//! );
//! let written = save(&fig, std::path::Path::new("/tmp/step")).unwrap();
//! assert_eq!(written.len(), 2);
//! ```
//!
//! # Scope
//!
//! This crate owns figures as data (a [`Figure`] and its panels are plain values that
//! callers build and compare) and their rendering to SVG and PNG with the embedded font.
//! It must not simulate anything, compute statistics beyond what a panel itself draws
//! (a boxplot's hinges, whiskers and outliers, histogram bins, the mean and standard
//! deviation behind a normal fit, Q-Q plotting positions; see [`stats`]), nor read or
//! write any file other than the two that [`save`] writes. Running experiments and
//! summarising their results belong to the crates that call it.
#![deny(missing_docs)]

mod axis;
mod render;
pub mod stats;

use std::path::{Path, PathBuf};

pub use stats::{box_stats, box_stats_log10, normal_quantile, BoxStats};

/// Errors from building or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The figure cannot be laid out (e.g. a zero or absurdly large panel size).
    #[error("invalid figure: {0}")]
    InvalidFigure(String),
    /// The embedded font could not be loaded.
    #[error("font error: {0}")]
    Font(String),
    /// A drawing backend reported an error.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for PlotError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// The fixed palette used for series (and box groups) without an explicit colour
/// (Tableau 10; the i-th uncoloured item gets `PALETTE[i % 10]`).
pub const PALETTE: [Rgb; 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// A whole figure: a title over a grid of panels.
///
/// The image is `columns' * panel_width` by `rows * panel_height + title band` pixels,
/// where `columns' = clamp(columns, 1, panels.len())`, `rows = ⌈panels / columns'⌉` and the
/// title band is [`Figure::TITLE_HEIGHT`] pixels when `title` is non-empty (see
/// [`Figure::size_px`]). A figure without panels is one "no data" panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Figure title (drawn above the grid; empty for none).
    pub title: String,
    /// Panels, filled into the grid row by row.
    pub panels: Vec<Panel>,
    /// Number of grid columns.
    pub columns: usize,
    /// Width of one panel in pixels.
    pub panel_width: u32,
    /// Height of one panel in pixels.
    pub panel_height: u32,
}

impl Default for Figure {
    fn default() -> Self {
        Figure {
            title: String::new(),
            panels: Vec::new(),
            columns: 2,
            panel_width: 640,
            panel_height: 400,
        }
    }
}

impl Figure {
    /// Height in pixels of the title band above the panels (when the title is non-empty).
    pub const TITLE_HEIGHT: u32 = 40;
    /// Smallest accepted panel size.
    pub const MIN_PANEL: (u32, u32) = (160, 120);
    /// Largest accepted image side in pixels.
    pub const MAX_SIDE: u32 = 16_384;

    /// An empty figure with 2 columns of 640×400 panels.
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            ..Figure::default()
        }
    }

    /// Appends a panel.
    pub fn with_panel(mut self, panel: impl Into<Panel>) -> Self {
        self.panels.push(panel.into());
        self
    }

    /// Sets the number of grid columns.
    pub fn with_columns(mut self, columns: usize) -> Self {
        self.columns = columns;
        self
    }

    /// Sets the size of one panel in pixels.
    pub fn with_panel_size(mut self, width: u32, height: u32) -> Self {
        self.panel_width = width;
        self.panel_height = height;
        self
    }

    /// Grid shape `(rows, columns)` actually used.
    pub fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = self.columns.clamp(1, n);
        (n.div_ceil(cols), cols)
    }

    /// Size `(width, height)` in pixels of the rendered image (SVG and PNG alike).
    pub fn size_px(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        let title = if self.title.is_empty() {
            0
        } else {
            Self::TITLE_HEIGHT
        };
        let w = (cols as u64 * u64::from(self.panel_width)).min(u64::from(u32::MAX)) as u32;
        let h = (rows as u64 * u64::from(self.panel_height) + u64::from(title))
            .min(u64::from(u32::MAX)) as u32;
        (w, h)
    }

    fn validate(&self) -> Result<(u32, u32), PlotError> {
        if self.panel_width < Self::MIN_PANEL.0 || self.panel_height < Self::MIN_PANEL.1 {
            return Err(PlotError::InvalidFigure(format!(
                "panel size {}x{} is below the minimum {}x{}",
                self.panel_width,
                self.panel_height,
                Self::MIN_PANEL.0,
                Self::MIN_PANEL.1
            )));
        }
        let (w, h) = self.size_px();
        if w > Self::MAX_SIDE || h > Self::MAX_SIDE {
            return Err(PlotError::InvalidFigure(format!(
                "image size {w}x{h} exceeds {} pixels per side",
                Self::MAX_SIDE
            )));
        }
        Ok((w, h))
    }
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Panel {
    /// Lines / scatter / trajectories.
    Lines(LinePanel),
    /// Tukey boxplots, one per group.
    Box(BoxPanel),
    /// Group means joined by a line, with error bars.
    Means(MeansPanel),
    /// Histogram with an optional fitted normal curve.
    Histogram(HistogramPanel),
    /// Normal Q-Q plot.
    QQ(QqPanel),
    /// A table of coloured cells with text.
    Heatmap(HeatmapPanel),
}

/// `impl From<$kind> for Panel`, wrapping the panel in `Panel::$variant`.
macro_rules! panel_from {
    ($($kind:ident => $variant:ident),+ $(,)?) => {
        $(
            impl From<$kind> for Panel {
                fn from(p: $kind) -> Self {
                    Panel::$variant(p)
                }
            }
        )+
    };
}

panel_from!(
    LinePanel => Lines,
    BoxPanel => Box,
    MeansPanel => Means,
    HistogramPanel => Histogram,
    QqPanel => QQ,
    HeatmapPanel => Heatmap,
);

/// A line/scatter panel with a legend of series names.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinePanel {
    /// Panel title.
    pub title: String,
    /// x-axis label, with units (e.g. `"t [s]"`).
    pub x_label: String,
    /// y-axis label, with units.
    pub y_label: String,
    /// The data series, drawn in order.
    pub series: Vec<Series>,
    /// Base-10 logarithmic y axis (values ≤ 0 are skipped).
    pub log_y: bool,
    /// Same data units per pixel on both axes (the smaller range is widened); ignored
    /// with `log_y`.
    pub equal_axes: bool,
    /// Labelled point markers (e.g. start / goal).
    pub markers: Vec<Marker>,
    /// Labelled dashed vertical lines (e.g. fault injection times).
    pub vlines: Vec<VLine>,
    /// A fixed y extent `(lo, hi)` used in place of the data's (then padded as the
    /// data's would be): to give panels the same scale, or to zoom in. Whatever lies
    /// outside is clipped at the frame. `None` (the default): the data's extent. Ignored
    /// unless `lo < hi`, both finite (and positive with `log_y`).
    pub y_range: Option<(f64, f64)>,
}

impl LinePanel {
    /// An empty line panel.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        LinePanel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..LinePanel::default()
        }
    }

    /// Appends a series.
    pub fn with_series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Appends a marker.
    pub fn with_marker(mut self, m: Marker) -> Self {
        self.markers.push(m);
        self
    }

    /// Appends a vertical line.
    pub fn with_vline(mut self, v: VLine) -> Self {
        self.vlines.push(v);
        self
    }

    /// Sets the log-y flag.
    pub fn log_y(mut self, on: bool) -> Self {
        self.log_y = on;
        self
    }

    /// Sets the equal-axes flag.
    pub fn equal_axes(mut self, on: bool) -> Self {
        self.equal_axes = on;
        self
    }

    /// Sets a fixed y extent (see [`LinePanel::y_range`]).
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// The y extent of the data (series and markers) that a log or linear axis can
    /// show, before padding; `None` without such data.
    #[must_use]
    pub fn data_y_extent(&self) -> Option<(f64, f64)> {
        self.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(self.markers.iter().map(|m| (m.x, m.y)))
            .filter(|&(x, y)| x.is_finite() && y.is_finite() && (!self.log_y || y > 0.0))
            .fold(None, |acc, (_, y)| match acc {
                None => Some((y, y)),
                Some((a, b)) => Some((f64::min(a, y), f64::max(b, y))),
            })
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeriesStyle {
    /// Solid line through the points (broken at non-finite points).
    #[default]
    Line,
    /// Unconnected dots.
    Points,
    /// Solid line with a dot at every point.
    LineAndPoints,
    /// Dashed line.
    Dashed,
}

/// A named sequence of `(x, y)` points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend entry (an empty name is left out of the legend).
    pub name: String,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Line / points / dashed.
    pub style: SeriesStyle,
    /// Explicit colour; `None` takes the next colour of [`PALETTE`].
    pub color: Option<Rgb>,
}

impl Series {
    /// A series with the given style.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: SeriesStyle) -> Self {
        Series {
            name: name.into(),
            points,
            style,
            color: None,
        }
    }
    /// A solid line.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, points, SeriesStyle::Line)
    }
    /// Unconnected points.
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, points, SeriesStyle::Points)
    }
    /// A line with dots.
    pub fn line_and_points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, points, SeriesStyle::LineAndPoints)
    }
    /// A dashed line.
    pub fn dashed(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(name, points, SeriesStyle::Dashed)
    }
    /// Sets an explicit colour.
    pub fn with_color(mut self, rgb: Rgb) -> Self {
        self.color = Some(rgb);
        self
    }
}

/// Shape of a [`Marker`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MarkerShape {
    /// Filled circle.
    #[default]
    Circle,
    /// Diagonal cross.
    Cross,
    /// Filled square.
    Square,
    /// Filled triangle.
    Triangle,
}

/// A labelled point, drawn in black with its label beside it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Marker {
    /// x position (data units).
    pub x: f64,
    /// y position (data units).
    pub y: f64,
    /// Text drawn next to the marker.
    pub label: String,
    /// Shape.
    pub shape: MarkerShape,
}

impl Marker {
    /// A marker.
    pub fn new(x: f64, y: f64, label: impl Into<String>, shape: MarkerShape) -> Self {
        Marker {
            x,
            y,
            label: label.into(),
            shape,
        }
    }
}

/// A dashed vertical line across the panel with a label at its top (e.g. "fault: nan").
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VLine {
    /// x position (data units).
    pub x: f64,
    /// Label text.
    pub label: String,
}

impl VLine {
    /// A vertical line.
    pub fn new(x: f64, label: impl Into<String>) -> Self {
        VLine {
            x,
            label: label.into(),
        }
    }
}

/// Tukey boxplots (as SPSS Explore draws them): the box spans Tukey's hinges (R
/// `fivenum`, the medians of the lower and upper halves, each including the median when
/// n is odd; not the 25th/75th percentiles) with the median line; whiskers reach the
/// last value within 1.5 box lengths (hinge spread) of the box; outliers (more than 1.5
/// box lengths beyond it) are circles, extremes (more than 3 box lengths) stars.
/// See [`box_stats`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BoxPanel {
    /// Panel title.
    pub title: String,
    /// y-axis label, with units.
    pub y_label: String,
    /// `(group name, values)`, one box each, left to right.
    pub groups: Vec<(String, Vec<f64>)>,
    /// Logarithmic y axis; values ≤ 0 are dropped and the statistics are computed on
    /// the axis' scale, log10 of the values ([`box_stats_log10`]), so the fences drawn
    /// are 1.5 and 3 box lengths *as seen on the axis*.
    pub log_y: bool,
}

impl BoxPanel {
    /// An empty box panel.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>) -> Self {
        BoxPanel {
            title: title.into(),
            y_label: y_label.into(),
            ..BoxPanel::default()
        }
    }
    /// Appends a group.
    pub fn with_group(mut self, name: impl Into<String>, values: Vec<f64>) -> Self {
        self.groups.push((name.into(), values));
        self
    }
    /// Sets the log-y flag.
    pub fn log_y(mut self, on: bool) -> Self {
        self.log_y = on;
        self
    }

    /// The statistics each box is drawn from, one per group: [`box_stats`] on a linear
    /// axis, [`box_stats_log10`] on a log axis.
    #[must_use]
    pub fn box_stats(&self) -> Vec<Option<BoxStats>> {
        self.groups
            .iter()
            .map(|(_, v)| {
                if self.log_y {
                    box_stats_log10(v)
                } else {
                    box_stats(v)
                }
            })
            .collect()
    }
}

/// A means plot (SPSS style): group means with error bars `lo..hi`, the groups listed
/// in each of [`MeansPanel::lines`] joined by a line (e.g. one line per family of
/// groups; none by default: a line between unrelated groups suggests a trend).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeansPanel {
    /// Panel title.
    pub title: String,
    /// x-axis label (what the groups are; empty for none).
    pub x_label: String,
    /// y-axis label, with units.
    pub y_label: String,
    /// One point per group, left to right.
    pub groups: Vec<MeanCi>,
    /// Lines to draw, each the indices (into `groups`) it joins, in order; an index out
    /// of range or a group without a finite mean breaks the line there.
    pub lines: Vec<Vec<usize>>,
}

impl MeansPanel {
    /// An empty means panel.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>) -> Self {
        MeansPanel {
            title: title.into(),
            y_label: y_label.into(),
            ..MeansPanel::default()
        }
    }
    /// Appends a group.
    pub fn with_group(mut self, g: MeanCi) -> Self {
        self.groups.push(g);
        self
    }
    /// Sets the x-axis label.
    pub fn with_x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }
    /// Appends a line joining the groups `indices`, in that order.
    pub fn with_line(mut self, indices: Vec<usize>) -> Self {
        self.lines.push(indices);
        self
    }
}

/// A group mean with its interval (e.g. a 95 % confidence interval).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeanCi {
    /// Group name (x-axis category).
    pub name: String,
    /// Mean.
    pub mean: f64,
    /// Lower end of the error bar.
    pub lo: f64,
    /// Upper end of the error bar.
    pub hi: f64,
}

impl MeanCi {
    /// A mean with interval.
    pub fn new(name: impl Into<String>, mean: f64, lo: f64, hi: f64) -> Self {
        MeanCi {
            name: name.into(),
            mean,
            lo,
            hi,
        }
    }
}

/// A frequency histogram, optionally with the normal pdf of the sample mean and sd
/// scaled to counts (`n · bin width · pdf`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HistogramPanel {
    /// Panel title.
    pub title: String,
    /// x-axis label, with units.
    pub x_label: String,
    /// The sample (non-finite values are skipped).
    pub data: Vec<f64>,
    /// Number of bins; `None` for Sturges' rule. See [`stats::histogram`].
    pub bins: Option<usize>,
    /// Draw the fitted normal curve.
    pub normal_overlay: bool,
}

impl HistogramPanel {
    /// A histogram panel with default bins and no overlay.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, data: Vec<f64>) -> Self {
        HistogramPanel {
            title: title.into(),
            x_label: x_label.into(),
            data,
            bins: None,
            normal_overlay: false,
        }
    }
    /// Sets the number of bins.
    pub fn with_bins(mut self, bins: usize) -> Self {
        self.bins = Some(bins);
        self
    }
    /// Sets the normal-overlay flag.
    pub fn normal_overlay(mut self, on: bool) -> Self {
        self.normal_overlay = on;
        self
    }
}

/// A normal Q-Q plot (as SPSS Explore draws it): sorted sample (y) against theoretical
/// normal quantiles `Φ⁻¹(r/(n + 1))` (x) at Van der Waerden's plotting positions, `r`
/// the rank with ties given their mean rank, with the reference line `mean + sd · z`
/// (sample mean and sd). See [`stats::qq_points`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct QqPanel {
    /// Panel title.
    pub title: String,
    /// The sample (non-finite values are skipped).
    pub data: Vec<f64>,
}

impl QqPanel {
    /// A Q-Q panel.
    pub fn new(title: impl Into<String>, data: Vec<f64>) -> Self {
        QqPanel {
            title: title.into(),
            data,
        }
    }
}

/// A heat map: a table of cells, each coloured by a value in `[0, 1]` on a
/// green (0) – yellow (0.5) – red (1) scale and labelled with its own text;
/// row names on the left, column names on top, an optional caption of the
/// colour scale below. A non-finite value is a grey cell ("no data"), a
/// value outside `[0, 1]` is clamped.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HeatmapPanel {
    /// Panel title.
    pub title: String,
    /// Row names, top to bottom.
    pub rows: Vec<String>,
    /// Column names, left to right.
    pub columns: Vec<String>,
    /// `values[row][column]` in `[0, 1]`; a missing entry is no data.
    pub values: Vec<Vec<f64>>,
    /// `labels[row][column]`, drawn centred in the cell; a missing entry is blank.
    pub labels: Vec<Vec<String>>,
    /// What the colours mean (drawn under the table).
    pub caption: String,
}

impl HeatmapPanel {
    /// A heat map with the given row and column names and no cells yet.
    pub fn new(title: impl Into<String>, rows: Vec<String>, columns: Vec<String>) -> Self {
        HeatmapPanel {
            title: title.into(),
            rows,
            columns,
            ..Self::default()
        }
    }

    /// Sets the cell values and labels (`[row][column]`).
    #[must_use]
    pub fn with_cells(mut self, values: Vec<Vec<f64>>, labels: Vec<Vec<String>>) -> Self {
        self.values = values;
        self.labels = labels;
        self
    }

    /// Sets the caption of the colour scale.
    #[must_use]
    pub fn with_caption(mut self, caption: impl Into<String>) -> Self {
        self.caption = caption.into();
        self
    }

    /// The colour of a cell value (see the type's docs).
    #[must_use]
    pub fn color(value: f64) -> Rgb {
        if !value.is_finite() {
            return (200, 200, 200);
        }
        let v = value.clamp(0.0, 1.0);
        let (a, b, t) = if v <= 0.5 {
            ((102u8, 189u8, 99u8), (254u8, 224u8, 139u8), v / 0.5)
        } else {
            ((254, 224, 139), (215, 48, 39), (v - 0.5) / 0.5)
        };
        let mix = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * t).round() as u8;
        (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }
}

/// Renders the figure as an SVG document.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    render::svg(fig)
}

/// Renders the figure as PNG file bytes (8-bit RGB, [`Figure::size_px`] pixels),
/// every text as [`bitmap_text`] writes it (readable at 100 %).
pub fn render_png(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    render::png(&fig.map_text(bitmap_text))
}

/// The subscript characters and what [`bitmap_text`] writes for them.
const SUBSCRIPTS: [(char, char); 34] = [
    ('₀', '0'),
    ('₁', '1'),
    ('₂', '2'),
    ('₃', '3'),
    ('₄', '4'),
    ('₅', '5'),
    ('₆', '6'),
    ('₇', '7'),
    ('₈', '8'),
    ('₉', '9'),
    ('₊', '+'),
    ('₋', '-'),
    ('₌', '='),
    ('₍', '('),
    ('₎', ')'),
    ('ₐ', 'a'),
    ('ₑ', 'e'),
    ('ₒ', 'o'),
    ('ₓ', 'x'),
    ('ₕ', 'h'),
    ('ₖ', 'k'),
    ('ₗ', 'l'),
    ('ₘ', 'm'),
    ('ₙ', 'n'),
    ('ₚ', 'p'),
    ('ₛ', 's'),
    ('ₜ', 't'),
    ('ᵢ', 'i'),
    ('ᵣ', 'r'),
    ('ᵤ', 'u'),
    ('ᵥ', 'v'),
    ('ⱼ', 'j'),
    ('ᵦ', 'β'),
    ('ᵧ', 'γ'),
];

/// `text` as a bitmap (PNG) draws it readably at 100 %: the embedded font's
/// subscript letters are a few pixels high (`pᵣ` read as `p`), so a run of
/// subscripts is written `_` and the letters (`pᵣ` → `p_r`, `Σₖ` → `Σ_k`); the
/// double bar `‖`, whose two strokes blur into one grey bar, is written `||`.
/// SVG keeps the text as written (a browser's font draws both well).
#[must_use]
pub fn bitmap_text(text: &str) -> String {
    let sub = |c: char| SUBSCRIPTS.iter().find(|(s, _)| *s == c).map(|p| p.1);
    let mut out = String::with_capacity(text.len() + 4);
    let mut in_sub = false;
    for c in text.chars() {
        match sub(c) {
            Some(plain) => {
                if !in_sub {
                    out.push('_');
                }
                out.push(plain);
                in_sub = true;
            }
            None => {
                in_sub = false;
                if c == '‖' {
                    out.push_str("||");
                } else {
                    out.push(c);
                }
            }
        }
    }
    out
}

impl Figure {
    /// The figure with every text a reader sees (titles, axis labels, series,
    /// group, marker and line labels, heat-map rows, columns, cells and
    /// caption) passed through `f`.
    #[must_use]
    pub fn map_text(&self, f: impl Fn(&str) -> String) -> Figure {
        let mut fig = self.clone();
        let g = |s: &mut String| *s = f(s);
        g(&mut fig.title);
        for p in &mut fig.panels {
            match p {
                Panel::Lines(l) => {
                    g(&mut l.title);
                    g(&mut l.x_label);
                    g(&mut l.y_label);
                    l.series.iter_mut().for_each(|s| g(&mut s.name));
                    l.markers.iter_mut().for_each(|m| g(&mut m.label));
                    l.vlines.iter_mut().for_each(|v| g(&mut v.label));
                }
                Panel::Box(b) => {
                    g(&mut b.title);
                    g(&mut b.y_label);
                    b.groups.iter_mut().for_each(|x| g(&mut x.0));
                }
                Panel::Means(m) => {
                    g(&mut m.title);
                    g(&mut m.x_label);
                    g(&mut m.y_label);
                    m.groups.iter_mut().for_each(|x| g(&mut x.name));
                }
                Panel::Histogram(h) => {
                    g(&mut h.title);
                    g(&mut h.x_label);
                }
                Panel::QQ(q) => g(&mut q.title),
                Panel::Heatmap(h) => {
                    g(&mut h.title);
                    g(&mut h.caption);
                    h.rows.iter_mut().for_each(&g);
                    h.columns.iter_mut().for_each(&g);
                    h.labels.iter_mut().flatten().for_each(&g);
                }
            }
        }
        fig
    }
}

/// Writes `stem.svg` and `stem.png` and returns the two paths, SVG first.
///
/// The extensions are appended (`runs/fig_0.5` → `runs/fig_0.5.svg`), except that a
/// trailing `.svg` or `.png` on `stem` is dropped first. Both images are rendered in
/// memory before anything is written; the parent directory must already exist (nothing
/// else is created).
pub fn save(fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let svg = render_svg(fig)?;
    let png = render_png(fig)?;
    let (svg_path, png_path) = figure_paths(stem);
    for (path, bytes) in [(&svg_path, svg.as_bytes()), (&png_path, png.as_slice())] {
        write_replacing(path, bytes).map_err(|source| PlotError::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok(vec![svg_path, png_path])
}

/// The two files [`save`] writes for `stem`: `stem.svg` and `stem.png`
/// (extensions appended, a trailing `.svg` or `.png` on `stem` dropped first).
#[must_use]
pub fn figure_paths(stem: &Path) -> (PathBuf, PathBuf) {
    let base = match stem.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("svg") || e.eq_ignore_ascii_case("png") => {
            stem.with_extension("")
        }
        _ => stem.to_path_buf(),
    };
    let with_ext = |ext: &str| {
        let mut s = base.clone().into_os_string();
        s.push(".");
        s.push(ext);
        PathBuf::from(s)
    };
    (with_ext("svg"), with_ext("png"))
}

/// Writes `bytes` to a temporary file beside `path`, syncs it and renames it
/// over `path`: a reader (or a crash) sees the old file or the whole new
/// one, never a truncated image. The temporary file is removed on error.
fn write_replacing(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
