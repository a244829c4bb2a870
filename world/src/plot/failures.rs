//! `failures.svg`: a sweep's failed cases per path width 2η, one panel per part of the
//! failure class (`summary.failure`, the `fail_*` columns of `results.csv`): where it failed,
//! which link broke, which limit it crossed, what held the stranded agent. Each bar stacks
//! the failed cases of one width by their value in that part; a part left empty (no link
//! broke, no corridor) is stacked as `none`.

use super::draw::{mesh, render, DrawResult, Map, PlotError, FOLLOWERS, FONT};
use super::legend::legend_box;
use super::sweep::Case;
use plotters::prelude::{ChartBuilder, Color, RGBColor, Rectangle, SeriesLabelPosition};
use std::collections::BTreeMap;
use std::path::Path;

/// The class columns of `results.csv` and each panel's caption.
pub(super) const CLASSES: [(&str, &str); 4] = [
    ("fail_where", "where it failed"),
    ("fail_link", "which link broke"),
    ("fail_limit", "which limit it crossed"),
    ("fail_held", "what held the stranded agent"),
];

/// The stack of one bar: value -> count, in the order the values first appear.
type Stack = Vec<(String, usize)>;

/// Per part of the class, per width label (in increasing width), the stack of failed cases.
pub(super) fn stacks(cases: &[&Case]) -> [Vec<(String, Stack)>; 4] {
    let mut widths: Vec<(f64, String)> = Vec::new();
    for c in cases.iter().filter(|c| c.outcome != "reached") {
        let w = c.path_width.unwrap_or(f64::NAN);
        let label = c.path_width.map_or("no walls".into(), |w| format!("{w}"));
        if !widths.iter().any(|x| x.1 == label) {
            widths.push((w, label));
        }
    }
    widths.sort_by(|a, b| a.0.total_cmp(&b.0));
    std::array::from_fn(|part| {
        widths
            .iter()
            .map(|(_, label)| {
                let mut stack: Stack = Vec::new();
                for c in cases.iter().filter(|c| c.outcome != "reached") {
                    let here = c.path_width.map_or("no walls".into(), |w| format!("{w}"));
                    if here != *label {
                        continue;
                    }
                    let value = match c.failure[part].as_str() {
                        "" => "none",
                        v => v,
                    };
                    match stack.iter_mut().find(|s| s.0 == value) {
                        Some(s) => s.1 += 1,
                        None => stack.push((value.to_string(), 1)),
                    }
                }
                (label.clone(), stack)
            })
            .collect()
    })
}

/// Writes `path`: the failure classes of `cases` per path width, stacked bars.
pub(super) fn failures(path: &Path, cases: &[Case]) -> Result<(), PlotError> {
    let all: Vec<&Case> = cases.iter().collect();
    let parts = stacks(&all);
    let failed = cases.iter().filter(|c| c.outcome != "reached").count();
    let top = parts[0]
        .iter()
        .map(|(_, s)| s.iter().map(|v| v.1).sum::<usize>())
        .max()
        .unwrap_or(0)
        .max(1) as f64;
    let title = format!("failure classes of the {failed} failed cases, per path width");
    render(path, (420 * 4, 460), |root| {
        let root = root.titled(&title, (FONT, 22))?;
        for (area, (part, (_, caption))) in root
            .split_evenly((1, 4))
            .iter()
            .zip(parts.iter().zip(CLASSES))
        {
            let n = part.len().max(1) as f64;
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FONT, 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(-0.5..n - 0.5, 0.0..top * 1.45)?;
            let labels: Vec<String> = part.iter().map(|p| p.0.clone()).collect();
            mesh(
                &mut chart,
                RGBColor(235, 235, 235),
                13,
                "path width 2η (m)",
                "failed cases",
            )
            .x_labels(part.len().max(1))
            .x_label_formatter(&|v| {
                let k = v.round();
                let i = k as usize;
                if (v - k).abs() < 1e-6 && k >= 0.0 && i < labels.len() {
                    labels[i].clone()
                } else {
                    String::new()
                }
            })
            .draw()?;
            draw_bars(&mut chart, part)?;
        }
        Ok(())
    })
}

/// The stacked bars of one panel, coloured by value (the same value the same colour across
/// widths, `none` grey), with a legend of the values above the bars.
fn draw_bars<'a, 'b: 'a>(chart: &mut Map<'a, 'b>, part: &[(String, Stack)]) -> DrawResult {
    let mut colours: BTreeMap<String, RGBColor> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for (_, stack) in part {
        for (value, _) in stack {
            if !colours.contains_key(value) {
                let colour = if value == "none" {
                    RGBColor(190, 190, 190)
                } else {
                    FOLLOWERS[order.len() % FOLLOWERS.len()]
                };
                colours.insert(value.clone(), colour);
                order.push(value.clone());
            }
        }
    }
    for (i, (_, stack)) in part.iter().enumerate() {
        let x = i as f64;
        let mut y = 0.0;
        for (value, count) in stack {
            let h = *count as f64;
            let bar = Rectangle::new([(x - 0.3, y), (x + 0.3, y + h)], colours[value].filled());
            chart.draw_series(std::iter::once(bar))?;
            y += h;
        }
    }
    for value in &order {
        let colour = colours[value];
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label(value)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled()));
    }
    if !order.is_empty() {
        // the y range leaves the top third free of bars: the legend sits there
        legend_box(
            chart,
            SeriesLabelPosition::UpperMiddle,
            RGBColor(180, 180, 180),
            12,
        )?;
    }
    Ok(())
}
