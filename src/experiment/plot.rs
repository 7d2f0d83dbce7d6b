//! SVG line plots of means with standard errors (plotters): the figures of
//! the experiments and learning curves. One or more panels share the x
//! axis (stacked); the legend sits beside the panels, never over the data;
//! each line has its own marker shape and dash as well as its colour;
//! integer axes (episodes, areas) are labelled with integers, and sizes
//! that double are drawn on a log scale.

use plotters::coord::combinators::BindKeyPoints;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;

/// One line: its label and points (x, mean, standard error).
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64, f64)>,
}

/// One panel: its y axis and its lines.
pub struct Panel<'a> {
    pub y_desc: &'a str,
    pub series: &'a [Series],
}

/// The shared x axis.
#[derive(Clone, Copy, Debug)]
pub struct XAxis<'a> {
    pub desc: &'a str,
    /// Label with whole numbers only (episodes, areas).
    pub integer: bool,
    /// A log scale (sizes that double).
    pub log: bool,
}

/// Whether the x values grow by a factor rather than a step (every ratio
/// of successive distinct values at least 1.9): such axes read better on
/// a log scale.
pub fn doubling(xs: &[f64]) -> bool {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| *x > 0.0).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v.len() >= 3 && v.windows(2).all(|w| w[1] / w[0] >= 1.9)
}

const LEGEND_WIDTH: u32 = 210;
const PANEL_HEIGHT: u32 = 300;

/// The colour of line `i` (every other line is dashed too).
fn color(i: usize) -> RGBAColor {
    Palette99::pick(i).to_rgba()
}

/// Writes the panels, stacked, with the legend (every series of every
/// panel, by label) on the right.
pub fn lines(
    path: &Path,
    title: &str,
    x: XAxis,
    panels: &[Panel],
) -> Result<(), Box<dyn std::error::Error>> {
    let n = panels.len().max(1) as u32;
    let height = 60 + PANEL_HEIGHT * n;
    let root = SVGBackend::new(path, (860 + LEGEND_WIDTH, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let (plots, legend) = root.split_horizontally(860);
    let areas = plots.split_evenly((n as usize, 1));
    let all: Vec<f64> = panels
        .iter()
        .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)))
        .collect();
    let xmin = all.iter().copied().fold(f64::INFINITY, f64::min);
    let xmax = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (xmin, xmax) = if xmin.is_finite() {
        (xmin, xmax)
    } else {
        (0.0, 1.0)
    };
    // Series are numbered across panels, so that a label's marker and
    // colour are the same wherever it is drawn.
    let mut first = 0;
    for (area, panel) in areas.iter().zip(panels) {
        if x.log && xmin > 0.0 {
            // Ticks at the sizes themselves (plotters' own log ticks skip
            // most of them).
            let mut ticks = all.clone();
            ticks.sort_by(f64::total_cmp);
            ticks.dedup();
            let range = (xmin / 1.25..xmax * 1.25)
                .log_scale()
                .with_key_points(ticks);
            draw_panel(area, range, xmax - xmin, x, panel, first)?;
        } else {
            let pad = ((xmax - xmin) * 0.04).max(0.5);
            draw_panel(
                area,
                (xmin - pad)..(xmax + pad),
                xmax - xmin + 2.0 * pad,
                x,
                panel,
                first,
            )?;
        }
        first += panel.series.len();
    }
    // The legend, beside the data.
    let mut i = 0;
    for panel in panels {
        for s in panel.series {
            let y = 40 + 26 * i as i32;
            let c = color(i);
            let line = PathElement::new(vec![(8, y), (44, y)], c.stroke_width(2));
            legend.draw(&line)?;
            match i % 4 {
                0 => legend.draw(&Circle::new((26, y), 4, c.filled()))?,
                1 => legend.draw(&TriangleMarker::new((26, y), 5, c.filled()))?,
                2 => legend.draw(&Rectangle::new([(22, y - 4), (30, y + 4)], c.filled()))?,
                _ => legend.draw(&Cross::new((26, y), 4, c.stroke_width(2)))?,
            }
            legend.draw(&Text::new(s.label.clone(), (52, y - 7), ("sans-serif", 14)))?;
            i += 1;
        }
    }
    root.present()?;
    Ok(())
}

fn draw_panel<X>(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    xrange: X,
    span: f64,
    x: XAxis,
    panel: &Panel,
    first: usize,
) -> Result<(), Box<dyn std::error::Error>>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let pts = panel.series.iter().flat_map(|s| s.points.iter());
    let ymax = pts
        .clone()
        .map(|p| p.1 + p.2)
        .fold(f64::NEG_INFINITY, f64::max);
    let ymin = pts.map(|p| p.1 - p.2).fold(f64::INFINITY, f64::min);
    let (ymin, ymax) = if ymax.is_finite() {
        (ymin.min(0.0), ymax.max(ymin.min(0.0) + 1e-9))
    } else {
        (0.0, 1.0)
    };
    let pad = (ymax - ymin) * 0.08;
    let mut chart = ChartBuilder::on(area)
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(
            xrange,
            (ymin - if ymin < 0.0 { pad } else { 0.0 })..(ymax + pad),
        )?;
    let integer_labels = |v: &f64| format!("{:.0}", v);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x.desc).y_desc(panel.y_desc);
    if x.integer {
        mesh.x_label_formatter(&integer_labels);
        if !x.log {
            // No more labels than whole numbers in the range, so that the
            // steps plotters picks are whole (1, 2, 5, 10, ...).
            mesh.x_labels((span.floor() as usize + 1).clamp(2, 10));
        }
    }
    mesh.draw()?;
    for (k, s) in panel.series.iter().enumerate() {
        let i = first + k;
        let c = color(i);
        let line: Vec<(f64, f64)> = s.points.iter().map(|&(x, y, _)| (x, y)).collect();
        if i % 2 == 1 {
            chart.draw_series(DashedLineSeries::new(line, 8, 5, c.stroke_width(2)))?;
        } else {
            chart.draw_series(LineSeries::new(line, c.stroke_width(2)))?;
        }
        chart.draw_series(
            s.points
                .iter()
                .map(|&(x, y, se)| PathElement::new(vec![(x, y - se), (x, y + se)], c)),
        )?;
        // Marker shapes in turn: circle, triangle, square, cross.
        let at = s.points.iter().map(|&(x, y, _)| (x, y));
        match i % 4 {
            0 => chart.draw_series(at.map(|p| Circle::new(p, 4, c.filled())))?,
            1 => chart.draw_series(at.map(|p| TriangleMarker::new(p, 5, c.filled())))?,
            2 => {
                chart.draw_series(at.map(|p| {
                    EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], c.filled())
                }))?
            }
            _ => chart.draw_series(at.map(|p| Cross::new(p, 4, c.stroke_width(2))))?,
        };
    }
    Ok(())
}
