//! A body's heading and velocity on a snapshot, under `double` and `unicycle` (point
//! masses have neither, and their maps are unchanged): the heading as a short dark tick from
//! the agent's dot, the velocity as the displacement over [`VELOCITY_STEPS`] steps at it.

use super::data::finite;
use super::draw::{DrawResult, Map};
use super::figures::Frame;
use plotters::prelude::{Color, EmptyElement, PathElement, RGBColor};

/// The heading tick's colour.
pub(super) const HEADING: RGBColor = RGBColor(20, 60, 60);
/// The velocity line's colour.
pub(super) const VELOCITY: RGBColor = RGBColor(154, 26, 179);
/// The velocity is drawn as the displacement over this many steps at it.
pub(super) const VELOCITY_STEPS: f64 = 10.0;
/// The heading tick's length (px).
const TICK: f64 = 11.0;

/// Whether any agent of `frames` has a body.
pub(super) fn any(frames: &[Frame]) -> bool {
    frames
        .iter()
        .any(|f| f.agents.iter().any(|a| a.body.is_some()))
}

/// Every body of `frame`: its velocity line and its heading tick.
pub(super) fn draw(chart: &mut Map, frame: &Frame) -> DrawResult {
    for a in frame.agents.iter().filter(|a| finite(&a.position)) {
        let Some(b) = a.body else { continue };
        let p = (a.position.x, a.position.y);
        let end = a.position + b.velocity * VELOCITY_STEPS;
        if finite(&end) && b.velocity.norm() > 0.0 {
            let line = PathElement::new(vec![p, (end.x, end.y)], VELOCITY.stroke_width(2));
            chart.draw_series(std::iter::once(line))?;
        }
        if b.heading.is_finite() {
            // pixel y points down
            let tip = (
                (TICK * b.heading.cos()).round() as i32,
                (-TICK * b.heading.sin()).round() as i32,
            );
            let tick = PathElement::new(vec![(0, 0), tip], HEADING.stroke_width(2));
            chart.draw_series(std::iter::once(EmptyElement::at(p) + tick))?;
        }
    }
    Ok(())
}
