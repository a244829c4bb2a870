//! The Fiedler value (algebraic connectivity) of a run against the step `k`: the second-smallest
//! eigenvalue of the neighbour Laplacian `L_n`, thesis (3.9)-(3.10), as in thesis Fig. 2.11(a).

use super::data::{decimate_min_max, finite_segments, series_ranges, MAX_POINTS};
use super::draw::{note, render, step_chart, PlotError};
use super::figures::Frame;
use plotters::prelude::{Color, LineSeries, RGBColor};
use std::path::Path;

/// Writes `path`: the Fiedler value (algebraic connectivity) against the step `k`, with the
/// y axis starting at 0 (or lower, should a value be negative).
pub fn fiedler(path: &Path, title: &str, frames: &[Frame]) -> Result<(), PlotError> {
    let series: Vec<(f64, f64)> = frames.iter().map(|f| (f.step as f64, f.fiedler)).collect();
    render(path, (900, 480), |root| {
        let segments = finite_segments(&series);
        let (x, y) = series_ranges(frames, segments.iter().flatten().map(|p| p.1));
        let mut chart = step_chart(
            root,
            &format!("{title}: algebraic connectivity"),
            x,
            y,
            "Fiedler value λ₂",
        )?;
        let few = segments.iter().map(Vec::len).sum::<usize>() <= 60;
        for seg in &segments {
            let pts = decimate_min_max(seg, MAX_POINTS);
            chart.draw_series(
                LineSeries::new(pts, RGBColor(31, 119, 180).filled().stroke_width(2))
                    .point_size(if few { 3 } else { 0 }),
            )?;
        }
        if segments.is_empty() {
            note(root, "no data")?;
        }
        Ok(())
    })
}
