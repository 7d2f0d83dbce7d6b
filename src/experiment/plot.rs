//! SVG line plots of means with standard errors (plotters): the figures of
//! the experiments and learning curves.

use std::path::Path;

/// One line: its label and points (x, mean, standard error).
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64, f64)>,
}

/// Writes an SVG with one line per series, a dot per point and ± one
/// standard error as a bar; the legend goes in the upper left corner
/// (rising lines) or the upper right one (falling lines).
pub fn lines(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    legend_left: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let root = SVGBackend::new(path, (800, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let all = series.iter().flat_map(|s| s.points.iter());
    let xmax = all.clone().map(|p| p.0).fold(1.0, f64::max);
    let ymax = all.map(|p| p.1 + p.2).fold(0.0, f64::max).max(1e-9) * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..xmax * 1.05, 0.0..ymax)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()?;
    for (i, s) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let pts = &s.points;
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|&(x, y, _)| (x, y)),
                color.stroke_width(2),
            ))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
        chart.draw_series(
            pts.iter()
                .map(|&(x, y, _)| Circle::new((x, y), 3, color.filled())),
        )?;
        chart.draw_series(
            pts.iter()
                .map(|&(x, y, se)| PathElement::new(vec![(x, y - se), (x, y + se)], color)),
        )?;
    }
    chart
        .configure_series_labels()
        .position(if legend_left {
            SeriesLabelPosition::UpperLeft
        } else {
            SeriesLabelPosition::UpperRight
        })
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
