//! Every agent's input magnitude `|u|` of a run against the step `k`.

use super::data::{decimate_min_max, finite_segments, series_ranges, Bounds, MAX_POINTS};
use super::draw::{colour_map, note, render, step_chart, DrawResult, Map, PlotError};
use super::figures::Frame;
use super::legend::{emptiest_corner, legend_box};
use plotters::prelude::{Color, LineSeries, PathElement, RGBColor, BLACK};
use std::collections::BTreeMap;
use std::path::Path;

/// An agent's `|u|` against the step, as its finite runs.
type Segments = BTreeMap<u32, Vec<Vec<(f64, f64)>>>;

/// Writes `path`: each agent's input magnitude `|u|` against the step `k`, one line per
/// agent, the leader's red and thicker, with a legend.
pub fn inputs(path: &Path, title: &str, leader: u32, frames: &[Frame]) -> Result<(), PlotError> {
    let per_agent = magnitudes(frames);
    let colours = colour_map(per_agent.keys().copied(), leader);
    render(path, (900, 480), |root| {
        let segments: Segments = per_agent
            .iter()
            .map(|(&id, s)| (id, finite_segments(s)))
            .collect();
        let values = segments.values().flatten().flatten().map(|p| p.1);
        let (x, y) = series_ranges(frames, values);
        let mut chart = step_chart(
            root,
            &format!("{title}: input magnitudes"),
            x,
            y,
            "|u| (m per step)",
        )?;
        lines(&mut chart, &segments, leader, &colours)?;
        if segments.values().all(Vec::is_empty) {
            note(root, "no data")?;
        } else {
            let points: Vec<(f64, f64)> = segments.values().flatten().flatten().copied().collect();
            let corner = emptiest_corner(
                Bounds {
                    x0: x.0,
                    x1: x.1,
                    y0: y.0,
                    y1: y.1,
                },
                &points,
            );
            legend_box(&mut chart, corner, BLACK, 15)?;
        }
        Ok(())
    })
}

/// Each agent's `(k, |u|)` at every frame it is in, by id.
fn magnitudes(frames: &[Frame]) -> BTreeMap<u32, Vec<(f64, f64)>> {
    let mut per_agent: BTreeMap<u32, Vec<(f64, f64)>> = BTreeMap::new();
    for f in frames {
        for a in &f.agents {
            per_agent
                .entry(a.id)
                .or_default()
                .push((f.step as f64, a.input.norm()));
        }
    }
    per_agent
}

/// Draws every agent's line, the followers first and the leader's on top, each labelled
/// for the legend: one entry per agent up to 12 agents, else the leader's and one for the
/// followers.
fn lines<'a, 'b: 'a>(
    chart: &mut Map<'a, 'b>,
    segments: &Segments,
    leader: u32,
    colours: &BTreeMap<u32, RGBColor>,
) -> DrawResult {
    let each = segments.len() <= 12;
    let mut followers_labelled = false;
    let order = segments
        .iter()
        .filter(|(&id, _)| id != leader)
        .chain(segments.get_key_value(&leader));
    for (&id, segs) in order {
        let is_leader = id == leader;
        let colour = colours[&id];
        // Filled, for the markers of short series; lines ignore it.
        let style = if is_leader {
            colour.filled().stroke_width(2)
        } else {
            colour.mix(0.8).filled().stroke_width(1)
        };
        let few = segs.iter().map(Vec::len).sum::<usize>() <= 60;
        for (n, seg) in segs.iter().enumerate() {
            let pts = decimate_min_max(seg, MAX_POINTS);
            let anno = chart.draw_series(LineSeries::new(pts, style).point_size(if few {
                2
            } else {
                0
            }))?;
            let label = match (n, is_leader, each) {
                (0, true, _) => Some(format!("agent {id} (leader)")),
                (0, false, true) => Some(format!("agent {id}")),
                (0, false, false) if !followers_labelled => {
                    followers_labelled = true;
                    Some(format!(
                        "followers ({})",
                        segments.len() - usize::from(segments.contains_key(&leader))
                    ))
                }
                _ => None,
            };
            if let Some(label) = label {
                anno.label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
    }
    Ok(())
}
