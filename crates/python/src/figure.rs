//! `Figure`: one figure drawn by the CLI's renderer (`dualctl_plot`, the
//! embedded font), as PNG bytes and SVG text, for `Run.plot`,
//! `MonteCarloResult.plot` and `Analysis.plot`; and the figures of a Monte
//! Carlo analysis by name (the CLI's `boxplot`, `means`, `normality`).

use crate::errors::{from_config, from_study, guard, internal_error};
use dualctl_study::analysis::{Analysis, Reading};
use dualctl_study::ConfigError as StudyConfigError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;

/// A figure drawn by dualctl's own renderer, the one the CLI writes its
/// figures with: .png (PNG bytes) and .svg (SVG text), byte-identical to
/// the CLI's NAME.png and NAME.svg. Shown in a notebook (_repr_png_);
/// save(path) writes it atomically.
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct Figure {
    /// The kind (the CLI's file stem: trajectory, errors, boxplot, ...).
    #[pyo3(get)]
    kind: String,
    /// The figure's title.
    #[pyo3(get)]
    title: String,
    /// (width, height) in pixels.
    #[pyo3(get)]
    size: (u32, u32),
    png: Vec<u8>,
    /// The SVG document.
    #[pyo3(get)]
    svg: String,
}

#[pymethods]
impl Figure {
    /// The PNG file's bytes.
    #[getter]
    fn png<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        self.png_bytes(py)
    }

    fn _repr_png_<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        self.png_bytes(py)
    }

    /// Writes the figure atomically (a temporary file renamed into place):
    /// path ending in .png the PNG, in .svg the SVG, else both, as
    /// path.svg and path.png (as the CLI names them). Returns the paths
    /// written.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<Vec<String>> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let (svg, png) = dualctl_plot::figure_paths(&path);
        let files: Vec<(PathBuf, &[u8])> = match ext.as_deref() {
            Some("png") => vec![(path.clone(), &self.png)],
            Some("svg") => vec![(path.clone(), self.svg.as_bytes())],
            _ => vec![(svg, self.svg.as_bytes()), (png, &self.png)],
        };
        py.detach(|| {
            guard(|| {
                files
                    .iter()
                    .map(|(p, bytes)| {
                        dualctl_study::output::write_atomic(p, bytes).map_err(from_study)?;
                        Ok(p.display().to_string())
                    })
                    .collect()
            })
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Figure({:?}, {:?}, {}x{} px)",
            self.kind, self.title, self.size.0, self.size.1
        )
    }
}

impl Figure {
    /// The PNG file's bytes as a Python bytes object.
    pub(crate) fn png_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.png)
    }
}

/// Renders `fig` (PNG and SVG, the GIL released) as the `Figure` of kind
/// `kind`.
pub(crate) fn render(py: Python<'_>, kind: &str, fig: dualctl_plot::Figure) -> PyResult<Figure> {
    let (svg, png) = py.detach(|| {
        guard(|| {
            let draw = |e: dualctl_plot::PlotError| internal_error(&e.to_string());
            Ok((
                dualctl_plot::render_svg(&fig).map_err(draw)?,
                dualctl_plot::render_png(&fig).map_err(draw)?,
            ))
        })
    })?;
    Ok(Figure {
        kind: kind.to_string(),
        title: fig.title.clone(),
        size: fig.size_px(),
        png,
        svg,
    })
}

/// A `ConfigError` on `kind=` of a `plot`: the value and the kinds allowed.
pub(crate) fn bad_kind(kind: &str, allowed: &[&str]) -> PyErr {
    from_config(StudyConfigError {
        key: "kind".into(),
        value: format!("{kind:?}"),
        allowed: format!("one of {}", allowed.join(", ")),
    })
}

/// The figures of a Monte Carlo analysis, by the stem of the CLI's files.
pub(crate) const ANALYSIS_FIGURES: [&str; 3] = ["boxplot", "means", "normality"];

/// Figure `kind` (one of [`ANALYSIS_FIGURES`]) of `analysis`, for the
/// study whose settings (montecarlo.json) are `meta`: what `dualctl
/// montecarlo` writes as `kind.png`.
pub(crate) fn analysis_figure(
    py: Python<'_>,
    analysis: &Analysis,
    meta: &serde_json::Value,
    kind: &str,
) -> PyResult<Figure> {
    let reading = Reading::of(meta);
    let fig = match kind {
        "boxplot" => analysis.boxplot_figure_of(&reading),
        "means" => analysis.means_figure_of(&reading),
        "normality" => analysis.normality_figure(),
        other => return Err(bad_kind(other, &ANALYSIS_FIGURES)),
    };
    render(py, kind, fig)
}
