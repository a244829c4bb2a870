//! A figure of panels side by side, each with lines of points: what the sweep's comparison
//! figures (thesis Figs. 3.15 and 3.16) are drawn with.

use super::draw::{mesh, render, PlotError, FOLLOWERS, FONT};
use super::legend::legend_box;
use plotters::prelude::{
    ChartBuilder, Color, LineSeries, PathElement, RGBColor, SeriesLabelPosition,
};
use std::path::Path;

/// One line of a [`panels`] figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Its text in the panel's legend.
    pub label: String,
    /// Its points, by increasing x.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a [`panels`] figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The caption drawn above the panel.
    pub title: String,
    /// Its lines, coloured in turn from the followers' palette.
    pub lines: Vec<Line>,
}

/// Writes `path`: panels side by side, each with lines of points (markers on every point),
/// sharing the axes' descriptions and the y range (`y_range`, or from the data).
pub fn panels(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    y_range: Option<(f64, f64)>,
    panels: &[Panel],
) -> Result<(), PlotError> {
    let n = panels.len().max(1);
    let values = || {
        panels
            .iter()
            .flat_map(|p| p.lines.iter().flat_map(|l| l.points.iter().copied()))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let (x0, x1) = values().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let (y0, y1) = y_range.unwrap_or_else(|| {
        values().fold((0.0, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        })
    });
    let pad = |a: f64, b: f64| {
        if a.is_finite() && b.is_finite() && b > a {
            ((b - a) * 0.05, a, b)
        } else {
            (1.0, 0.0, 1.0)
        }
    };
    let (px, x0, x1) = pad(x0, x1);
    let (py, y0, y1) = pad(y0, y1);
    render(path, (420 * n as u32, 460), |root| {
        let root = root.titled(title, (FONT, 22))?;
        for (area, panel) in root.split_evenly((1, n)).iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(x0 - px..x1 + px, y0 - py..y1 + py)?;
            mesh(&mut chart, RGBColor(235, 235, 235), 13, x_desc, y_desc).draw()?;
            for (k, line) in panel.lines.iter().enumerate() {
                let colour = FOLLOWERS[k % FOLLOWERS.len()];
                let pts: Vec<(f64, f64)> = line
                    .points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(2)).point_size(4))?
                    .label(&line.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
                    });
            }
            if !panel.lines.is_empty() {
                legend_box(
                    &mut chart,
                    SeriesLabelPosition::UpperRight,
                    RGBColor(180, 180, 180),
                    12,
                )?;
            }
        }
        Ok(())
    })
}
