//! Renders a sample figure with every panel kind:
//! `cargo run -p dualctl-plot --example sample -- /tmp/plot-sample` writes
//! `/tmp/plot-sample.{svg,png}`; with `SAMPLE_SPLIT=1` also one file pair per panel.
use dualctl_plot::{
    save, BoxPanel, Figure, HistogramPanel, LinePanel, Marker, MarkerShape, MeanCi, MeansPanel,
    QqPanel, Series, VLine,
};

#[path = "../tests/support/mod.rs"]
mod support;
use support::normal_sample;

fn main() {
    let stem = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/plot-sample".into());
    let t: Vec<f64> = (0..=600).map(|i| i as f64 * 0.01).collect();
    let step = |k: f64, z: f64| -> Vec<(f64, f64)> {
        t.iter()
            .map(|&t| (t, 1.0 - (-z * k * t).exp() * (k * t).cos()))
            .collect()
    };
    let mut faulty = step(3.0, 0.5);
    for p in faulty.iter_mut().filter(|p| p.0 > 3.0 && p.0 < 3.4) {
        p.1 = f64::NAN;
    }
    let lines = LinePanel::new("Step response", "t [s]", "position [m]")
        .with_series(Series::line("dual", step(4.0, 0.7)))
        .with_series(Series::dashed("certainty equivalence", step(2.5, 0.3)))
        .with_series(Series::line("with fault", faulty))
        .with_series(Series::line("reference", vec![(0.0, 1.0), (6.0, 1.0)]).with_color((0, 0, 0)))
        .with_vline(VLine::new(3.0, "fault: nan"))
        .with_vline(VLine::new(3.1, "recovered"));
    let traj: Vec<(f64, f64)> = (0..=200)
        .map(|i| {
            let a = i as f64 * 0.05;
            (a.cos() * (1.0 + 0.05 * a), 0.5 * a.sin())
        })
        .collect();
    let plane = LinePanel::new("Trajectory (equal axes)", "x [m]", "y [m]")
        .equal_axes(true)
        .with_series(Series::line_and_points("path", traj))
        .with_marker(Marker::new(1.0, 0.0, "start", MarkerShape::Circle))
        .with_marker(Marker::new(-1.2, 0.2, "goal", MarkerShape::Cross))
        .with_marker(Marker::new(0.0, -0.5, "square", MarkerShape::Square))
        .with_marker(Marker::new(0.3, 0.45, "tri", MarkerShape::Triangle));
    let errs: Vec<(f64, f64)> = (1..200)
        .map(|i| (i as f64, 10f64.powf(-(i as f64) / 40.0)))
        .collect();
    let logp = LinePanel::new("Estimation error (log)", "iteration", "|e| [-]")
        .log_y(true)
        .with_series(Series::line("|e|", errs))
        .with_series(Series::points(
            "scatter",
            vec![(50.0, 0.01), (100.0, 0.0), (150.0, -1.0), (20.0, 0.3)],
        ));
    let mut g1 = normal_sample(60, 1);
    g1.extend([4.0, 7.5]);
    let g2: Vec<f64> = normal_sample(60, 2).iter().map(|x| 1.0 + 0.5 * x).collect();
    let mut g3: Vec<f64> = normal_sample(60, 3).iter().map(|x| 2.0 + 2.0 * x).collect();
    g3.push(f64::NAN);
    let boxes = BoxPanel::new("Cost by controller", "J [-]")
        .with_group("dual", g1.clone())
        .with_group("cautious", g2.clone())
        .with_group("certainty equiv.", g3.clone())
        .with_group("empty", vec![]);
    let means = MeansPanel::new("Mean cost (95 % CI)", "J [-]")
        .with_group(MeanCi::new("dual", 0.1, -0.2, 0.4))
        .with_group(MeanCi::new("cautious", 1.0, 0.85, 1.15))
        .with_group(MeanCi::new("CE", 2.1, 1.6, 2.6));
    let hist = HistogramPanel::new("Cost distribution", "J [-]", g2.clone()).normal_overlay(true);
    let qq = QqPanel::new("Normal Q-Q of J (dual)", g1.clone());
    let empty = LinePanel::new("All NaN", "t [s]", "u [N]").with_series(Series::line(
        "u",
        vec![(f64::NAN, 1.0), (0.0, f64::INFINITY)],
    ));
    let fig = Figure::new("dualctl sample figure: every panel kind")
        .with_columns(3)
        .with_panel(lines)
        .with_panel(plane)
        .with_panel(logp)
        .with_panel(boxes)
        .with_panel(means)
        .with_panel(hist)
        .with_panel(qq)
        .with_panel(empty)
        .with_panel(
            BoxPanel::new("Log box", "time [s]")
                .log_y(true)
                .with_group("a", vec![0.001, 0.01, 0.02, 0.05, -1.0, 0.0, 5.0])
                .with_group("b", g2.iter().map(|x| x.abs() + 0.01).collect()),
        );
    if std::env::var_os("SAMPLE_SPLIT").is_some() {
        for (i, p) in fig.panels.iter().enumerate() {
            let one = Figure {
                title: String::new(),
                panels: vec![p.clone()],
                ..fig.clone()
            };
            save(&one, std::path::Path::new(&format!("{stem}-{i}"))).expect("save");
        }
    }
    let paths = save(&fig, std::path::Path::new(&stem)).expect("save");
    for p in paths {
        println!("{}", p.display());
    }
}
