//! A figure of panels side by side, each with lines of points: what the sweep's comparison
//! figures (thesis Figs. 3.15 and 3.16) are drawn with.

use super::draw::{bounds_of_chart, mesh, render, PlotError, FOLLOWERS, FONT};
use super::legend::{emptiest_corner, legend_box};
use plotters::prelude::{ChartBuilder, Color, LineSeries, PathElement, RGBColor};
use std::path::Path;

/// One line of a [`panels`] figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Its text in the panel's legend.
    pub label: String,
    /// Its points, by increasing x.
    pub points: Vec<(f64, f64)>,
}

impl Line {
    /// Its points whose coordinates are both finite, in order.
    fn finite_points(&self) -> Vec<(f64, f64)> {
        let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        self.points.iter().copied().filter(finite).collect()
    }
}

/// One panel of a [`panels`] figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The caption drawn above the panel.
    pub title: String,
    /// Its lines, coloured in turn from the followers' palette.
    pub lines: Vec<Line>,
}

/// The range an axis shows for data from `a` to `b`: 5 % more on each side; a single value
/// `a == b` gets 10 % of itself on each side (at least 0.1), so that one path width shows
/// round its value rather than on a range of its own; no finite data, `[0, 1]`.
pub(super) fn axis_range(a: f64, b: f64) -> (f64, f64) {
    if !(a.is_finite() && b.is_finite()) || b < a {
        (0.0, 1.0)
    } else if b > a {
        let pad = (b - a) * 0.05;
        (a - pad, b + pad)
    } else {
        let pad = (a.abs() * 0.1).max(0.1);
        (a - pad, a + pad)
    }
}

/// Points along a panel's lines, every segment sampled at 20 points as well as its ends: what
/// the legend must not cover.
fn ink(panel: &Panel) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for line in &panel.lines {
        let pts = line.finite_points();
        out.extend(pts.iter().copied());
        for w in pts.windows(2) {
            out.extend((1..20).map(|k| {
                let t = f64::from(k) / 20.0;
                (
                    w[0].0 + t * (w[1].0 - w[0].0),
                    w[0].1 + t * (w[1].1 - w[0].1),
                )
            }));
        }
    }
    out
}

/// Writes `path`: panels side by side, each with lines of points (markers on every point),
/// sharing the axes' descriptions and the y range (`y_range`, or from the data). Each
/// panel's legend goes in the corner its lines cross least.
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
    let (x0, x1) = axis_range(x0, x1);
    let (y0, y1) = axis_range(y0, y1);
    render(path, (420 * n as u32, 460), |root| {
        let root = root.titled(title, (FONT, 22))?;
        for (area, panel) in root.split_evenly((1, n)).iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            mesh(&mut chart, RGBColor(235, 235, 235), 13, x_desc, y_desc).draw()?;
            for (k, line) in panel.lines.iter().enumerate() {
                let colour = FOLLOWERS[k % FOLLOWERS.len()];
                let pts = line.finite_points();
                chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(2)).point_size(4))?
                    .label(&line.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
                    });
            }
            if !panel.lines.is_empty() {
                let corner = emptiest_corner(bounds_of_chart(&chart), &ink(panel));
                legend_box(&mut chart, corner, RGBColor(180, 180, 180), 12)?;
            }
        }
        Ok(())
    })
}
