//! The map of a run (thesis Figs. 3.12–3.14): the scene, every agent's trajectory and a few
//! snapshots of the flock with its active links.
//!
//! Each agent keeps its own colour in its trajectory and in every snapshot, and the legend
//! names the colour of each id (up to [`LEGEND_IDS`] agents; beyond, one "followers" entry).
//! A snapshot is told apart by its `k=` label, placed so that no two labels overlap
//! ([`place_labels`]), with a thin leader line to its flock when it had to move away. The
//! link whose loss split `G_n` is drawn dashed red on its snapshot, labelled. A body's
//! heading and velocity are drawn on its snapshots ([`bodies`]).

use super::bodies;
use super::data::{decimate, finite, scene_bounds, thin_by_distance, MAX_POINTS};
use super::draw::{
    active_link, bounds_of_chart, colour_map, draw_agent, draw_scene, draw_target, map_chart,
    map_size, note, render, DrawResult, Map, PlotError, BROKEN, FOLLOWERS, FONT, LEADER,
};
use super::figures::{Broken, Frame, Scene};
use super::legend::{emptiest_corner, Legend};
use plotters::element::DashedPathElement;
use plotters::prelude::{
    Color, EmptyElement, IntoFont, PathElement, RGBColor, Rectangle, Text, BLACK, WHITE,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::BTreeMap;
use std::path::Path;

/// How many snapshots of the flock [`snapshots`] draws at most (first, last and evenly between).
const SNAPSHOTS: usize = 5;

/// Up to this many agents the legend names each id's colour.
pub(super) const LEGEND_IDS: usize = 12;

/// A label's box in pixels, `x0 < x1`, `y0 < y1` (y down).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct LabelBox {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl LabelBox {
    /// Whether two boxes share any pixel area.
    pub fn intersects(&self, o: &LabelBox) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
}

/// The height of a label's box (px).
const LABEL_HEIGHT: i32 = 18;

/// A rough width of `text` at 17 px (the SVG backend cannot measure text), padded.
pub(super) fn label_width(text: &str) -> i32 {
    text.chars().count() as i32 * 8 + 6
}

/// Places labels of widths `widths` over their anchors (pixels, the label's bottom centre
/// wanted 9 px above its anchor), in order, each at the first free spot: straight above,
/// then higher rows of [`LABEL_HEIGHT`] + 2 px, each row tried centred on the anchor, then
/// starting just right of it, then ending just left of it. No two returned boxes intersect.
pub(super) fn place_labels(anchors: &[(i32, i32)], widths: &[i32]) -> Vec<LabelBox> {
    let mut placed: Vec<LabelBox> = Vec::with_capacity(anchors.len());
    for (&(x, y), &w) in anchors.iter().zip(widths) {
        let spot = (0..)
            .flat_map(|row: i32| {
                [-w / 2, 8, -8 - w].map(|dx| {
                    let y1 = y - 9 - row * (LABEL_HEIGHT + 2);
                    let x0 = x + dx;
                    LabelBox {
                        x0,
                        y0: y1 - LABEL_HEIGHT,
                        x1: x0 + w,
                        y1,
                    }
                })
            })
            .find(|b| placed.iter().all(|p| !p.intersects(b)))
            .expect("some row above is free");
        placed.push(spot);
    }
    placed
}

/// Writes `path`: one map with the scene, every agent's trajectory (from all frames, decimated)
/// and up to five snapshots (first, last and evenly between) of the agents and their active
/// links, each labelled with its step `k`. The leader is red and drawn larger.
pub fn snapshots(path: &Path, scene: &Scene, frames: &[Frame]) -> Result<(), PlotError> {
    let tracks = trajectories(frames);
    let mut picks = pick_snapshots(frames.len());
    let broken = scene
        .broken
        .as_ref()
        .and_then(|b| Some((frames.iter().position(|f| f.step == b.step)?, b)));
    if let Some((i, _)) = broken {
        picks.push(i);
        picks.sort_unstable();
        picks.dedup();
    }
    let mut bounds = scene_bounds(scene);
    for track in tracks.values() {
        track.iter().for_each(|&p| bounds.add(p));
    }
    let colours = colour_map(tracks.keys().copied(), scene.leader);
    let title = format!("{}: trajectories and snapshots", scene.title);
    let size = map_size(bounds);
    render(path, size, |root| {
        let (mut chart, scale) = map_chart(root, &title, bounds)?;
        draw_scene(&mut chart, scene, scale)?;
        let tol = 0.5 / scale;
        let mut occupied = Vec::new();
        // The leader's track goes on top of the followers'.
        let order = tracks
            .iter()
            .filter(|(&id, _)| id != scene.leader)
            .chain(tracks.get_key_value(&scene.leader));
        for (&id, track) in order {
            let pts = thin_by_distance(&decimate(track, MAX_POINTS), tol);
            occupied.extend(pts.iter().copied());
            let style = if id == scene.leader {
                LEADER.stroke_width(2)
            } else {
                colours[&id].mix(0.75).stroke_width(1)
            };
            chart.draw_series(std::iter::once(PathElement::new(pts, style)))?;
        }
        let mut labels = Vec::new();
        for &i in &picks {
            let anchor = draw_snapshot(&mut chart, &frames[i], scene.leader, &colours)?;
            bodies::draw(&mut chart, &frames[i])?;
            labels.extend(anchor.map(|a| (a, format!("k={}", frames[i].step), BLACK)));
        }
        if let Some((i, b)) = broken {
            labels.extend(
                draw_broken(&mut chart, &frames[i], b)?.map(|a| (a, b.label.clone(), BROKEN)),
            );
        }
        draw_labels(&mut chart, &labels)?;
        draw_target(&mut chart, scene.target)?;
        if frames.is_empty() {
            note(root, "no recorded frames")?;
        }
        occupied.extend(scene.obstacles.iter().map(|c| (c.center.x, c.center.y)));
        let mut legend = Legend::scene(scene);
        legend.links = !picks.is_empty();
        legend.followers = tracks.keys().any(|&id| id != scene.leader);
        legend.leader = tracks.contains_key(&scene.leader);
        if tracks.len() <= LEGEND_IDS {
            legend.ids = colours
                .iter()
                .filter(|(&id, _)| id != scene.leader)
                .map(|(&id, &c)| (id, c))
                .collect();
        }
        legend.broken = broken.is_some();
        legend.headings = bodies::any(frames);
        legend.velocities = legend.headings;
        let corner = emptiest_corner(bounds_of_chart(&chart), &occupied);
        legend.draw(&mut chart, corner)
    })
}

/// Every agent's finite positions over all frames, by id.
fn trajectories(frames: &[Frame]) -> BTreeMap<u32, Vec<(f64, f64)>> {
    let mut tracks: BTreeMap<u32, Vec<(f64, f64)>> = BTreeMap::new();
    for f in frames {
        for a in &f.agents {
            let track = tracks.entry(a.id).or_default();
            if finite(&a.position) {
                track.push((a.position.x, a.position.y));
            }
        }
    }
    tracks
}

/// The frames to draw as snapshots: first, last and evenly between, at most [`SNAPSHOTS`].
pub(super) fn pick_snapshots(n: usize) -> Vec<usize> {
    match n {
        0 => Vec::new(),
        1 => vec![0],
        _ => {
            let count = n.min(SNAPSHOTS);
            let mut picks: Vec<usize> = (0..count)
                .map(|i| ((i * (n - 1)) as f64 / (count - 1) as f64).round() as usize)
                .collect();
            picks.dedup();
            picks
        }
    }
}

/// One snapshot: active links and the agents' dots; returns where its label goes (the top
/// centre of the flock, data coordinates), `None` for an empty frame.
fn draw_snapshot(
    chart: &mut Map,
    frame: &Frame,
    leader: u32,
    colours: &BTreeMap<u32, RGBColor>,
) -> Result<Option<(f64, f64)>, Box<dyn std::error::Error>> {
    let at = positions(frame);
    let links = frame
        .links
        .iter()
        .filter_map(|(i, j)| Some((*at.get(i)?, *at.get(j)?)));
    let style = active_link();
    chart.draw_series(links.map(|(a, b)| PathElement::new(vec![a, b], style)))?;
    for (&id, &p) in at
        .iter()
        .filter(|(&id, _)| id != leader)
        .chain(at.get_key_value(&leader))
    {
        draw_agent(
            chart,
            p,
            id == leader,
            colours.get(&id).copied().unwrap_or(FOLLOWERS[0]),
        )?;
    }
    if at.is_empty() {
        return Ok(None);
    }
    let (x0, x1) = at
        .values()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let top = at.values().fold(f64::NEG_INFINITY, |a, p| a.max(p.1));
    Ok(Some(((x0 + x1) / 2.0, top)))
}

/// The finite positions of a frame's agents, by id.
fn positions(frame: &Frame) -> BTreeMap<u32, (f64, f64)> {
    frame
        .agents
        .iter()
        .filter(|a| finite(&a.position))
        .map(|a| (a.id, (a.position.x, a.position.y)))
        .collect()
}

/// The broken link dashed red on its frame; returns where its label goes (its midpoint).
fn draw_broken(
    chart: &mut Map,
    frame: &Frame,
    b: &Broken,
) -> Result<Option<(f64, f64)>, Box<dyn std::error::Error>> {
    let at = positions(frame);
    let (Some(&p), Some(&q)) = (at.get(&b.agents[0]), at.get(&b.agents[1])) else {
        return Ok(None);
    };
    // on a white halo, so that it stands out from the leader's red track
    let halo = PathElement::new(vec![p, q], WHITE.stroke_width(7));
    chart.draw_series(std::iter::once(halo))?;
    let dashes = DashedPathElement::new(vec![p, q], 7, 4, BROKEN.stroke_width(4));
    chart.draw_series(std::iter::once(dashes))?;
    Ok(Some(((p.0 + q.0) / 2.0, (p.1 + q.1) / 2.0)))
}

/// The labels (anchor in data coordinates, text, colour), placed by [`place_labels`] on a
/// white backing box, with a thin line back to the anchor when moved off it.
fn draw_labels(chart: &mut Map, labels: &[((f64, f64), String, RGBColor)]) -> DrawResult {
    let anchors: Vec<(i32, i32)> = labels.iter().map(|l| chart.backend_coord(&l.0)).collect();
    let widths: Vec<i32> = labels.iter().map(|l| label_width(&l.1)).collect();
    let boxes = place_labels(&anchors, &widths);
    for ((l, a), b) in labels.iter().zip(&anchors).zip(&boxes) {
        let (dx0, dy0, dx1, dy1) = (b.x0 - a.0, b.y0 - a.1, b.x1 - a.0, b.y1 - a.1);
        let centre = (dx0 + dx1) / 2;
        let style = (FONT, 17)
            .into_font()
            .color(&l.2)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        let backing = Rectangle::new([(dx0, dy0), (dx1, dy1)], WHITE.mix(0.75).filled());
        let text = Text::new(l.1.clone(), (centre, dy1 - 1), style);
        let moved = dy1 < -9 || centre != 0;
        let tie = PathElement::new(
            if moved {
                vec![(0, 0), (centre, dy1)]
            } else {
                vec![]
            },
            l.2.mix(0.5).stroke_width(1),
        );
        chart.draw_series(std::iter::once(
            EmptyElement::at(l.0) + tie + backing + text,
        ))?;
    }
    Ok(())
}
