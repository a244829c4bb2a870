//! A scenario before it runs: the scene, the agents at their initial positions and the
//! sensing links between them.

use super::bodies;
use super::data::{finite, scene_bounds};
use super::draw::{
    bounds_of_chart, colour_map, draw_agent, draw_scene, draw_target, map_chart, map_size, note,
    render, sensing_link, PlotError, FONT,
};
use super::figures::Scene;
use super::figures::{AgentAt, Frame};
use super::legend::{emptiest_corner, Legend};
use plotters::prelude::{EmptyElement, IntoFont, PathElement, Text, BLACK};
use std::collections::BTreeMap;
use std::path::Path;
use tether_common::{BodyState, Vec2};

/// Writes `path`: the scene with the agents at their initial positions (labelled with their
/// ids) and the sensing links as thin lines, to check a scenario before running it. With a
/// `heading` (a body, at rest), each agent's heading tick too.
pub fn initial_state(
    path: &Path,
    scene: &Scene,
    positions: &[(u32, Vec2)],
    sensing_links: &[(u32, u32)],
    heading: Option<f64>,
) -> Result<(), PlotError> {
    let mut bounds = scene_bounds(scene);
    positions.iter().for_each(|&(_, p)| bounds.add((p.x, p.y)));
    let at: BTreeMap<u32, (f64, f64)> = positions
        .iter()
        .filter(|(_, p)| finite(p))
        .map(|&(id, p)| (id, (p.x, p.y)))
        .collect();
    let colours = colour_map(at.keys().copied(), scene.leader);
    let title = format!(
        "{}: initial state ({} agents, {} sensing links)",
        scene.title,
        positions.len(),
        sensing_links.len()
    );
    render(path, map_size(bounds), |root| {
        let (mut chart, scale) = map_chart(root, &title, bounds)?;
        draw_scene(&mut chart, scene, scale)?;
        let links = sensing_links
            .iter()
            .filter_map(|(i, j)| Some((*at.get(i)?, *at.get(j)?)));
        let style = sensing_link();
        chart.draw_series(links.map(|(a, b)| PathElement::new(vec![a, b], style)))?;
        draw_target(&mut chart, scene.target)?;
        if let Some(h) = heading {
            bodies::draw(&mut chart, &at_rest(positions, h))?;
        }
        for (&id, &p) in &at {
            draw_agent(&mut chart, p, id == scene.leader, colours[&id])?;
            let label = Text::new(
                id.to_string(),
                (7, -5),
                (FONT, 14).into_font().color(&BLACK),
            );
            chart.draw_series(std::iter::once(EmptyElement::at(p) + label))?;
        }
        if at.is_empty() {
            note(root, "no agents")?;
        }
        let occupied: Vec<(f64, f64)> = at
            .values()
            .copied()
            .chain(scene.obstacles.iter().map(|c| (c.center.x, c.center.y)))
            .collect();
        let mut legend = Legend::scene(scene);
        legend.sensing = !sensing_links.is_empty();
        legend.followers = at.keys().any(|&id| id != scene.leader);
        legend.leader = at.contains_key(&scene.leader);
        legend.dots = true;
        legend.headings = heading.is_some() && !at.is_empty();
        let corner = emptiest_corner(bounds_of_chart(&chart), &occupied);
        legend.draw(&mut chart, corner)
    })
}

/// The agents at `positions` as a frame of bodies at rest facing `heading`.
fn at_rest(positions: &[(u32, Vec2)], heading: f64) -> Frame {
    Frame {
        step: 0,
        agents: positions
            .iter()
            .map(|&(id, position)| AgentAt {
                id,
                position,
                input: Vec2::zeros(),
                body: Some(BodyState::at_rest(heading)),
            })
            .collect(),
        links: Vec::new(),
        fiedler: f64::NAN,
    }
}
