//! The legend of a map (which entries it has and how each looks) and where a legend goes:
//! the corner with the least data in it.

use super::bodies::{HEADING, VELOCITY, VELOCITY_STEPS};
use super::data::{finite, Bounds};
use super::draw::{
    active_link, sensing_link, DrawResult, Map, BROKEN, CENTRE_LINE, FOLLOWERS, FONT, LEADER,
    OBSTACLE_EDGE, OBSTACLE_FILL, TARGET,
};
use super::figures::Scene;
use plotters::element::{Circle as Dot, IntoDynElement};
use plotters::prelude::{
    Color, Cross, EmptyElement, PathElement, RGBColor, SVGBackend, SeriesLabelPosition, ShapeStyle,
    BLACK, WHITE,
};

/// Which legend entries a map has.
#[derive(Default)]
pub(super) struct Legend {
    pub(super) leader: bool,
    pub(super) followers: bool,
    pub(super) dots: bool,
    pub(super) links: bool,
    pub(super) sensing: bool,
    pub(super) obstacles: bool,
    pub(super) centre_line: bool,
    pub(super) target: bool,
    /// One entry per follower id with its colour (instead of one "followers" entry).
    pub(super) ids: Vec<(u32, RGBColor)>,
    /// The dashed red broken link of a disconnection.
    pub(super) broken: bool,
    /// The bodies' heading ticks.
    pub(super) headings: bool,
    /// The bodies' velocity lines.
    pub(super) velocities: bool,
}

impl Legend {
    pub(super) fn scene(scene: &Scene) -> Self {
        Legend {
            obstacles: !scene.obstacles.is_empty(),
            centre_line: scene.centre_line.len() >= 2,
            target: scene.target.is_some_and(|t| finite(&t)),
            ..Legend::default()
        }
    }

    /// Draws the legend's entries (leader, followers, links, centre line, obstacles, target; in
    /// that order) in a box at `position`; nothing if it has none.
    pub(super) fn draw<'a, 'b: 'a>(
        &self,
        chart: &mut Map<'a, 'b>,
        position: SeriesLabelPosition,
    ) -> DrawResult {
        let dots = self.dots;
        // An agent: a ringed dot of radius `r`, on a track unless the map shows dots only.
        // Parts added to an `EmptyElement` are drawn relative to it: the track starts at 0.
        let agent = |colour: RGBColor, width: u32, r: i32| {
            move |(x, y): (i32, i32)| {
                let track = if dots {
                    vec![(0, 0)]
                } else {
                    vec![(0, 0), (20, 0)]
                };
                EmptyElement::at((x, y))
                    + PathElement::new(track, colour.stroke_width(width))
                    + Dot::new((10, 0), r, colour.filled())
                    + Dot::new((10, 0), r, BLACK.stroke_width(1))
            }
        };
        let line =
            |style: ShapeStyle| move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style);
        // two dashes, relative to the entry
        let dashed = |style: ShapeStyle| {
            move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (7, 0)], style)
                    + PathElement::new(vec![(12, 0), (20, 0)], style)
            }
        };
        if self.leader {
            entry(chart, "leader", agent(LEADER, 2, 5))?;
        }
        if self.followers && self.ids.is_empty() {
            entry(chart, "followers", agent(FOLLOWERS[0], 1, 4))?;
        }
        for &(id, colour) in &self.ids {
            entry(chart, &format!("agent {id}"), agent(colour, 1, 4))?;
        }
        if self.links {
            entry(chart, "active links", line(active_link()))?;
        }
        if self.broken {
            entry(chart, "link that broke", dashed(BROKEN.stroke_width(3)))?;
        }
        if self.headings {
            entry(chart, "heading", line(HEADING.stroke_width(2)))?;
        }
        if self.velocities {
            let label = format!("velocity x {VELOCITY_STEPS} steps");
            entry(chart, &label, line(VELOCITY.stroke_width(2)))?;
        }
        if self.sensing {
            entry(chart, "sensing links", line(sensing_link()))?;
        }
        if self.centre_line {
            entry(chart, "centre line", dashed(CENTRE_LINE.stroke_width(1)))?;
        }
        if self.obstacles {
            entry(chart, "obstacles", |(x, y)| {
                EmptyElement::at((x, y))
                    + Dot::new((10, 0), 6, OBSTACLE_FILL.filled())
                    + Dot::new((10, 0), 6, OBSTACLE_EDGE.stroke_width(1))
            })?;
        }
        if self.target {
            entry(chart, "target", |(x, y)| {
                let style = TARGET.stroke_width(2);
                EmptyElement::at((x + 10, y))
                    + Cross::new((0, 0), 5, style)
                    + PathElement::new(vec![(-7, 0), (7, 0)], style)
                    + PathElement::new(vec![(0, -7), (0, 7)], style)
            })?;
        }
        if self.any() {
            legend_box(chart, position, BLACK, 15)?;
        }
        Ok(())
    }

    /// Whether the legend has an entry, and so a box (the per-id entries come with
    /// `followers`).
    fn any(&self) -> bool {
        self.leader
            || self.followers
            || self.broken
            || self.links
            || self.sensing
            || self.centre_line
            || self.obstacles
            || self.target
    }
}

/// One legend entry: an empty series with `label` and its `glyph`, drawn at the legend's
/// pixel position.
fn entry<'a, 'b: 'a, E, F>(chart: &mut Map<'a, 'b>, label: &str, glyph: F) -> DrawResult
where
    E: IntoDynElement<'a, SVGBackend<'b>, (i32, i32)>,
    F: Fn((i32, i32)) -> E + 'a,
{
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
        .label(label)
        .legend(glyph);
    Ok(())
}

/// The corner of `b` with the fewest of `points` in it, for the legend.
pub(super) fn emptiest_corner(b: Bounds, points: &[(f64, f64)]) -> SeriesLabelPosition {
    let (w, h) = ((b.x1 - b.x0) * 0.35, (b.y1 - b.y0) * 0.4);
    let count = |left: bool, upper: bool| {
        points
            .iter()
            .filter(|p| {
                let in_x = if left {
                    p.0 <= b.x0 + w
                } else {
                    p.0 >= b.x1 - w
                };
                let in_y = if upper {
                    p.1 >= b.y1 - h
                } else {
                    p.1 <= b.y0 + h
                };
                in_x && in_y
            })
            .count()
    };
    let corners = [
        (SeriesLabelPosition::UpperRight, count(false, true)),
        (SeriesLabelPosition::UpperLeft, count(true, true)),
        (SeriesLabelPosition::LowerRight, count(false, false)),
        (SeriesLabelPosition::LowerLeft, count(true, false)),
    ];
    corners
        .into_iter()
        .min_by_key(|c| c.1)
        .map_or(SeriesLabelPosition::UpperRight, |c| c.0)
}

/// Draws the legend of `chart`'s labelled series at `position`: a white, slightly see-through
/// box with a `border`, labels at `size` px.
pub(super) fn legend_box<'a, 'b: 'a>(
    chart: &mut Map<'a, 'b>,
    position: SeriesLabelPosition,
    border: RGBColor,
    size: i32,
) -> DrawResult {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(border)
        .label_font((FONT, size))
        .draw()?;
    Ok(())
}
