//! The map of a run (thesis Figs. 3.12–3.14): the scene, every agent's trajectory and a few
//! snapshots of the flock with its active links.

use super::data::{decimate, finite, scene_bounds, thin_by_distance, MAX_POINTS};
use super::draw::{
    active_link, bounds_of_chart, colour_map, draw_agent, draw_scene, draw_target, map_chart,
    map_size, note, render, DrawResult, Map, PlotError, FOLLOWERS, FONT, LEADER,
};
use super::figures::{Frame, Scene};
use super::legend::{emptiest_corner, Legend};
use plotters::prelude::{
    Color, EmptyElement, IntoFont, PathElement, RGBColor, Rectangle, Text, BLACK, WHITE,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::BTreeMap;
use std::path::Path;

/// How many snapshots of the flock [`snapshots`] draws at most (first, last and evenly between).
const SNAPSHOTS: usize = 5;

/// Writes `path`: one map with the scene, every agent's trajectory (from all frames, decimated)
/// and up to five snapshots (first, last and evenly between) of the agents and their active
/// links, each labelled with its step `k`. The leader is red and drawn larger.
pub fn snapshots(path: &Path, scene: &Scene, frames: &[Frame]) -> Result<(), PlotError> {
    let tracks = trajectories(frames);
    let picks = pick_snapshots(frames.len());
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
        for &i in &picks {
            draw_snapshot(&mut chart, &frames[i], scene.leader, &colours)?;
        }
        draw_target(&mut chart, scene.target)?;
        if frames.is_empty() {
            note(root, "no recorded frames")?;
        }
        occupied.extend(scene.obstacles.iter().map(|c| (c.center.x, c.center.y)));
        let mut legend = Legend::scene(scene);
        legend.links = !picks.is_empty();
        legend.followers = tracks.keys().any(|&id| id != scene.leader);
        legend.leader = tracks.contains_key(&scene.leader);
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

/// One snapshot: active links, the agents' dots and a label `k=…` above the flock.
fn draw_snapshot(
    chart: &mut Map,
    frame: &Frame,
    leader: u32,
    colours: &BTreeMap<u32, RGBColor>,
) -> DrawResult {
    let at: BTreeMap<u32, (f64, f64)> = frame
        .agents
        .iter()
        .filter(|a| finite(&a.position))
        .map(|a| (a.id, (a.position.x, a.position.y)))
        .collect();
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
    if !at.is_empty() {
        let (x0, x1) = at
            .values()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let top = at.values().fold(f64::NEG_INFINITY, |a, p| a.max(p.1));
        let text = format!("k={}", frame.step);
        let style = (FONT, 17)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        // A rough width (the SVG backend cannot measure text) for a backing box.
        let half = (text.chars().count() as i32 * 7 + 6) / 2;
        let backing = Rectangle::new([(-half, -27), (half, -9)], WHITE.mix(0.75).filled());
        let label = Text::new(text, (0, -10), style);
        chart.draw_series(std::iter::once(
            EmptyElement::at(((x0 + x1) / 2.0, top)) + backing + label,
        ))?;
    }
    Ok(())
}
