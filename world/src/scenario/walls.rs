//! The walls of a corridor as a scenario file gives them, checked: the half width under its
//! convention (`corridor.half_width_to`), the circles' size and count, and the turns'
//! room (decision 8 in docs/decisions.md).

use super::build::{invalid, positive, MAX_WALL_CIRCLES};
use super::corridor;
use super::error::ScenarioError;
use super::file::CorridorSpec;
use tether_common::{Circle, Params, Vec2};

/// The circles lining both walls of `c` round the centre line `centre` (with its `turns` as
/// `(angle, length)`), or the error naming the field of `label` at fault.
pub(super) fn walls(
    c: &CorridorSpec,
    centre: &[Vec2],
    turns: &[(f64, f64)],
    params: &Params,
    label: &str,
) -> Result<Vec<Circle>, ScenarioError> {
    let given = c.half_width.ok_or_else(|| {
        invalid(
            label,
            "corridor.half_width",
            "missing: a walled corridor needs its half width eta",
        )
    })?;
    positive(label, "corridor.half_width", given)?;
    positive(label, "corridor.obstacle_radius", c.obstacle_radius)?;
    // eta: the distance from the centre line to the surface, under the convention
    let eta = c
        .half_width_to
        .surface(given, c.obstacle_radius, params.d_o);
    positive(label, "corridor.obstacle_spacing", c.obstacle_spacing)?;
    if c.obstacle_spacing > 2.0 * c.obstacle_radius {
        return Err(invalid(
            label,
            "corridor.obstacle_spacing",
            format!(
                "{} leaves gaps in the walls: at most 2 * obstacle_radius = {}",
                c.obstacle_spacing,
                2.0 * c.obstacle_radius
            ),
        ));
    }
    if eta < params.d_o {
        return Err(invalid(
            label,
            "corridor.half_width",
            format!(
                "{} puts the walls {eta} m from the centre line: an agent must keep d_o = {} from the walls (eta = d_o leaves only the centre line)",
                given,
                params.d_o
            ),
        ));
    }
    // the walls' circles, counted before they are made: absurd sizes are an error, not
    // an allocation of every circle they would take
    let offset = eta + c.obstacle_radius;
    let circles: f64 = [offset, -offset]
        .iter()
        .map(|&o| {
            let wall = corridor::offset_polyline(centre, o);
            wall.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>() / c.obstacle_spacing
        })
        .sum();
    if circles.is_nan() || circles > MAX_WALL_CIRCLES {
        return Err(invalid(
            label,
            "corridor",
            format!("the walls would need {circles:.3e} circles, at most {MAX_WALL_CIRCLES:.0}: shorten or narrow the corridor, or space the circles wider"),
        ));
    }
    let circles = corridor::walls(centre, eta, c.obstacle_radius, c.obstacle_spacing);
    let angles: Vec<f64> = turns.iter().map(|t| t.0).collect();
    corridor::check_walls(centre, &angles, eta, &circles).map_err(|f| {
        invalid(
            label,
            &format!("corridor.turns[{}]", f.turn),
            format!("angle = {}: {}", turns[f.turn].0, f.reason),
        )
    })?;
    Ok(circles)
}

#[cfg(test)]
mod tests {
    use super::super::load::load_str;
    use super::super::ScenarioError;
    use tether_common::geometry::surface_distance;
    use tether_common::params::C1;
    use tether_common::Vec2;

    const STRAIGHT: &str = "[corridor]\nfirst_length = 3.0\n";

    fn corridor(extra: &str) -> Result<super::super::Scenario, ScenarioError> {
        load_str(&format!("{STRAIGHT}{extra}"), "test.toml", "test", &[])
    }

    /// The distance from a point of the centre line to the nearest wall surface.
    fn surface(extra: &str) -> f64 {
        let s = corridor(extra).unwrap();
        s.obstacles
            .iter()
            .map(|c| surface_distance(Vec2::new(1.5, 0.0), c))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn the_half_width_ends_where_its_convention_says() {
        assert!((surface("half_width = 0.2\n") - 0.2).abs() < 1e-9);
        let centres = "half_width = 0.25\nhalf_width_to = \"centres\"\n";
        assert!((surface(centres) - 0.2).abs() < 1e-9);
        let clearance = "half_width = 0.1\nhalf_width_to = \"clearance\"\n";
        assert!((surface(clearance) - 0.2).abs() < 1e-9);
        // 2 eta = 0.2 to the surface leaves only the centre line: refused, naming the field
        let e = corridor("half_width = 0.05\n").unwrap_err().to_string();
        assert!(
            e.contains("corridor.half_width") && e.contains("d_o"),
            "{e}"
        );
        let e = corridor("half_width = 0.1\nhalf_width_to = \"edge\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("half_width_to") && e.contains("edge"), "{e}");
    }

    #[test]
    fn c1_by_the_rule_follows_the_scenario_and_the_balanced_preset_uses_it() {
        let s = corridor("half_width = 0.25\n[params]\nc1 = \"rule\"\n").unwrap();
        assert_eq!(s.params.c1, C1::Rule);
        assert!((s.params.c1() - 9.765625).abs() < 1e-9, "{}", s.params.c1());
        let text = format!("preset = \"chapter3-balanced\"\n{STRAIGHT}half_width = 0.25\n");
        let s = load_str(&text, "test.toml", "test", &[]).unwrap();
        assert_eq!((s.params.d_r, s.params.c1), (0.5, C1::Rule));
        assert!((s.params.c1() - 156.25).abs() < 1e-9);
        // ten agents under the same set: the rule divides by N - 1 = 9
        let s = load_str(
            &format!("{text}[params]\nagents = 10\n"),
            "test.toml",
            "test",
            &[],
        )
        .unwrap();
        assert!((s.params.c1() - 1.0 / (9.0 * 0.2f64.powi(4))).abs() < 1e-9);
        let e = corridor("half_width = 0.25\n[params]\nc1 = \"ruled\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c1") && e.contains("a number or \"rule\""),
            "{e}"
        );
    }
}
