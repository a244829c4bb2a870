//! What every figure draws with: the error type, the styles (font and colours), rendering to
//! a file, the two kinds of chart (values against the step `k`, and maps at equal scale on
//! both axes) and the scene (obstacles, centre line, target, agents).

use super::data::{finite, finite_runs, number_label, step_labels, Bounds};
use super::figures::Scene;
use plotters::chart::MeshStyle;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::Circle as Dot;
use plotters::prelude::{
    Cartesian2d, ChartBuilder, ChartContext, Color, Cross, DashedLineSeries, DrawingArea,
    EmptyElement, IntoDrawingArea, IntoFont, PathElement, RGBColor, SVGBackend, ShapeStyle, Text,
    BLACK, WHITE,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::BTreeMap;
use std::error::Error;
use std::fmt;
use std::path::Path;
use tether_common::Vec2;

/// A plot that could not be drawn or written; the message names the file and the cause.
#[derive(Debug)]
pub struct PlotError(String);

impl PlotError {
    fn new(path: &Path, cause: impl fmt::Display) -> Self {
        PlotError(format!("plot {}: {cause}", path.display()))
    }
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl Error for PlotError {}

pub(super) type DrawResult = Result<(), Box<dyn Error>>;
pub(super) type Root<'b> = DrawingArea<SVGBackend<'b>, Shift>;
pub(super) type Map<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

pub(super) const FONT: &str = "sans-serif";
pub(super) const LEADER: RGBColor = RGBColor(220, 20, 20);
pub(super) const TARGET: RGBColor = RGBColor(0, 140, 60);
pub(super) const OBSTACLE_FILL: RGBColor = RGBColor(205, 205, 205);
pub(super) const OBSTACLE_EDGE: RGBColor = RGBColor(110, 110, 110);
pub(super) const CENTRE_LINE: RGBColor = RGBColor(150, 150, 150);
/// The broken link of a disconnection and its label.
pub(super) const BROKEN: RGBColor = RGBColor(200, 0, 0);
/// Follower colours (a categorical palette without red, which is the leader's).
pub(super) const FOLLOWERS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(57, 59, 121),
];

/// The style of the active links of a snapshot: thin, dark grey, half see-through.
pub(super) fn active_link() -> ShapeStyle {
    RGBColor(40, 40, 40).mix(0.55).stroke_width(1)
}

/// The style of the sensing links of an initial state: thin, mid grey, a little see-through.
pub(super) fn sensing_link() -> ShapeStyle {
    RGBColor(90, 90, 90).mix(0.6).stroke_width(1)
}

/// Colours by id: the leader red, the followers through the palette in id order.
pub(super) fn colour_map(ids: impl Iterator<Item = u32>, leader: u32) -> BTreeMap<u32, RGBColor> {
    let mut ids: Vec<u32> = ids.collect();
    ids.sort_unstable();
    ids.dedup();
    let mut n = 0;
    ids.into_iter()
        .map(|id| {
            if id == leader {
                (id, LEADER)
            } else {
                n += 1;
                (id, FOLLOWERS[(n - 1) % FOLLOWERS.len()])
            }
        })
        .collect()
}

/// The comment every SVG tether writes carries as its second line, after the opening
/// `<svg ...>` tag: what tells a figure tether may replace (`figures --into`) from any other.
pub const MARKER: &str = "<!-- made by tether-world -->";

/// Whether `svg` is an SVG tether wrote: its second line is [`MARKER`].
pub fn marked(svg: &str) -> bool {
    let mut lines = svg.lines();
    lines.next().is_some_and(|l| l.starts_with("<svg")) && lines.next() == Some(MARKER)
}

/// Draws into an SVG string, then writes it to `path` (so that a failed drawing leaves no
/// file), with [`MARKER`] after the opening tag.
pub(super) fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Root) -> DrawResult,
) -> Result<(), PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| PlotError::new(path, e))?;
        draw(&root).map_err(|e| PlotError::new(path, format!("cannot draw: {e}")))?;
        root.present().map_err(|e| PlotError::new(path, e))?;
    }
    let opened = svg.find('>').map_or(0, |i| i + 1);
    svg.insert_str(opened, &format!("\n{MARKER}"));
    crate::output::write_file("figure", path, svg.as_bytes())
        .map_err(|e| PlotError::new(path, format!("cannot write: {e}")))
}

/// The mesh of `chart`, ready to draw: light grid lines in `grid`, tick labels at `size` px,
/// the axes' descriptions at one px more.
pub(super) fn mesh<'a, 'c, 'b>(
    chart: &'c mut Map<'a, 'b>,
    grid: RGBColor,
    size: i32,
    x_desc: &str,
    y_desc: &str,
) -> MeshStyle<'a, 'c, RangedCoordf64, RangedCoordf64, SVGBackend<'b>> {
    let mut style = chart.configure_mesh();
    style
        .light_line_style(grid)
        .label_style((FONT, size))
        .axis_desc_style((FONT, size + 1))
        .x_desc(x_desc)
        .y_desc(y_desc);
    style
}

/// A chart of values against the step `k`, with its mesh and labels drawn.
pub(super) fn step_chart<'a, 'b>(
    root: &'a Root<'b>,
    caption: &str,
    x: (f64, f64),
    y: (f64, f64),
    y_desc: &str,
) -> Result<Map<'a, 'b>, Box<dyn Error>> {
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    mesh(&mut chart, RGBColor(235, 235, 235), 15, "step k", y_desc)
        .x_labels(step_labels(x.1 - x.0))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;
    Ok(chart)
}

/// A note in the middle of the picture (for empty data).
pub(super) fn note(root: &Root, text: &str) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    let style = (FONT, 22)
        .into_font()
        .color(&RGBColor(150, 30, 30))
        .pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(
        text.to_string(),
        (w as i32 / 2, h as i32 / 2),
        style,
    ))?;
    Ok(())
}

const MAP_TITLE: u32 = 36;
const MAP_MARGIN: u32 = 12;
const MAP_X_LABELS: u32 = 40;
const MAP_Y_LABELS: u32 = 56;

/// The pixel size of a map of `b`: the plotting area's long side is about 1000 px (900 px if
/// upright), the short side at least 320 px; equal scales come from widening the data range.
pub(super) fn map_size(b: Bounds) -> (u32, u32) {
    let b = b.padded();
    let (w, h) = (b.x1 - b.x0, b.y1 - b.y0);
    let (pw, ph) = if w >= h {
        (1000.0, (1000.0 * h / w).max(320.0))
    } else {
        ((900.0 * w / h).max(320.0), 900.0)
    };
    (
        pw.round() as u32 + 2 * MAP_MARGIN + MAP_Y_LABELS,
        ph.round() as u32 + 2 * MAP_MARGIN + MAP_X_LABELS + MAP_TITLE,
    )
}

/// A map of `b` on `root` with equal scales on both axes, titled, with its mesh drawn.
/// Returns the chart and its scale (pixels per metre).
pub(super) fn map_chart<'a, 'b>(
    root: &'a Root<'b>,
    title: &str,
    b: Bounds,
) -> Result<(Map<'a, 'b>, f64), Box<dyn Error>> {
    let (w, _) = root.dim_in_pixel();
    let title_style = (FONT, 20)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    root.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, 10),
        title_style,
    ))?;
    let area = root.margin(MAP_TITLE, 0, 0, 0);
    let builder = || {
        let mut cb = ChartBuilder::on(&area);
        cb.margin(MAP_MARGIN)
            .x_label_area_size(MAP_X_LABELS)
            .y_label_area_size(MAP_Y_LABELS);
        cb
    };
    // A first build only to learn the plotting area's pixel size.
    let (px, py) = builder()
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?
        .plotting_area()
        .get_pixel_range();
    let (pw, ph) = (
        f64::from((px.end - px.start).max(1)),
        f64::from((py.end - py.start).max(1)),
    );
    let b = b.padded();
    let scale = (pw / (b.x1 - b.x0)).min(ph / (b.y1 - b.y0));
    let (cx, cy) = ((b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0);
    let (hw, hh) = (pw / scale / 2.0, ph / scale / 2.0);
    let mut chart = builder().build_cartesian_2d(cx - hw..cx + hw, cy - hh..cy + hh)?;
    mesh(&mut chart, RGBColor(238, 238, 238), 15, "x (m)", "y (m)")
        .x_label_formatter(&|v| number_label(*v))
        .y_label_formatter(&|v| number_label(*v))
        .draw()?;
    Ok((chart, scale))
}

/// The data bounds a map chart shows.
pub(super) fn bounds_of_chart(chart: &Map) -> Bounds {
    let (x, y) = (chart.x_range(), chart.y_range());
    Bounds {
        x0: x.start,
        x1: x.end,
        y0: y.start,
        y1: y.end,
    }
}

/// Obstacles at true scale and the corridor's centre line, dashed.
pub(super) fn draw_scene(chart: &mut Map, scene: &Scene, scale: f64) -> DrawResult {
    let discs: Vec<((f64, f64), i32)> = scene
        .obstacles
        .iter()
        .filter(|c| finite(&c.center) && c.radius.is_finite())
        .map(|c| {
            (
                (c.center.x, c.center.y),
                ((c.radius * scale).round() as i32).max(1),
            )
        })
        .collect();
    chart.draw_series(
        discs
            .iter()
            .map(|&(c, r)| Dot::new(c, r, OBSTACLE_FILL.filled())),
    )?;
    chart.draw_series(
        discs
            .iter()
            .map(|&(c, r)| Dot::new(c, r, OBSTACLE_EDGE.stroke_width(1))),
    )?;
    for part in finite_runs(scene.centre_line) {
        if part.len() >= 2 {
            chart.draw_series(DashedLineSeries::new(
                part,
                8,
                6,
                CENTRE_LINE.stroke_width(1),
            ))?;
        }
    }
    Ok(())
}

/// The target as a star (a `+` over an `x`).
pub(super) fn draw_target(chart: &mut Map, target: Option<Vec2>) -> DrawResult {
    if let Some(t) = target.filter(finite) {
        let style = TARGET.stroke_width(2);
        let star = EmptyElement::at((t.x, t.y))
            + Cross::new((0, 0), 6, style)
            + PathElement::new(vec![(-9, 0), (9, 0)], style)
            + PathElement::new(vec![(0, -9), (0, 9)], style);
        chart.draw_series(std::iter::once(star))?;
    }
    Ok(())
}

/// An agent's dot; the leader's is larger, red and ringed in black.
pub(super) fn draw_agent(
    chart: &mut Map,
    p: (f64, f64),
    leader: bool,
    colour: RGBColor,
) -> DrawResult {
    let (r, fill) = if leader { (6, LEADER) } else { (4, colour) };
    chart.draw_series(std::iter::once(
        EmptyElement::at(p)
            + Dot::new((0, 0), r, fill.filled())
            + Dot::new((0, 0), r, BLACK.stroke_width(1)),
    ))?;
    Ok(())
}
