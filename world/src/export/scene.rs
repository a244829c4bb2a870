//! The `/scene` topic: one Foxglove `foxglove.SceneUpdate` per step, as JSON, and the
//! schema it is written with.
//!
//! The schema is Foxglove's published `SceneUpdate` JSON schema cut to what tether writes
//! (`scene_update.schema.json` beside this file, written by hand with `$defs`); the `$ref`s
//! are inlined when it is embedded, so the file holds one self-contained document like
//! Foxglove's own.

use crate::record::playback::{Frame, Playback};
use serde_json::{json, Map, Value};
use tether_common::Vec2;

/// The schema's name, which Foxglove's 3D panel recognises.
pub const SCHEMA_NAME: &str = "foxglove.SceneUpdate";

/// The frame every entity is drawn in (choose it as the 3D panel's display frame).
pub const FRAME_ID: &str = "world";

/// Height of the obstacle cylinders (m): the plane is the thesis's, the height only shows.
pub const OBSTACLE_HEIGHT: f64 = 0.5;

/// Thickness of the link and path lines (m).
const LINE_THICKNESS: f64 = 0.03;

/// The hand-written schema document, `$defs` and `$ref`s included.
const DOCUMENT: &str = include_str!("scene_update.schema.json");

/// An RGBA colour, each channel in 0-1.
type Rgba = [f64; 4];
const FOLLOWER: Rgba = [0.20, 0.45, 0.90, 1.0];
const LEADER: Rgba = [0.95, 0.50, 0.05, 1.0];
const OBSTACLE: Rgba = [0.55, 0.55, 0.55, 0.9];
const ACTIVE_LINK: Rgba = [0.15, 0.70, 0.30, 1.0];
const INACTIVE_LINK: Rgba = [0.90, 0.15, 0.15, 0.8];
const PATH: Rgba = [0.95, 0.50, 0.05, 0.6];
const LABEL: Rgba = [1.0, 1.0, 1.0, 1.0];
const HEADING: Rgba = [0.10, 0.10, 0.10, 1.0];
const VELOCITY: Rgba = [0.60, 0.10, 0.70, 1.0];

/// A body's velocity is drawn as the displacement over this many steps at that velocity.
pub const VELOCITY_STEPS: f64 = 10.0;

/// `value` with every `{"$ref": "#/$defs/NAME"}` replaced by the definition `NAME`,
/// recursively.
fn inline(value: &Value, defs: &Map<String, Value>) -> Result<Value, SchemaError> {
    Ok(match value {
        Value::Object(o) => {
            if let Some(r) = o.get("$ref") {
                let name = r
                    .as_str()
                    .and_then(|s| s.strip_prefix("#/$defs/"))
                    .ok_or_else(|| SchemaError::UnknownRef(r.to_string()))?;
                let def = defs
                    .get(name)
                    .ok_or_else(|| SchemaError::NoDef(name.to_string()))?;
                return inline(def, defs);
            }
            let mut out = Map::new();
            for (k, v) in o {
                out.insert(k.clone(), inline(v, defs)?);
            }
            Value::Object(out)
        }
        Value::Array(a) => Value::Array(
            a.iter()
                .map(|v| inline(v, defs))
                .collect::<Result<_, _>>()?,
        ),
        other => other.clone(),
    })
}

/// The `foxglove.SceneUpdate` JSON schema as written into the MCAP file: the document with
/// its `$ref`s inlined and its `$defs` dropped.
pub fn schema() -> Result<Value, SchemaError> {
    let mut doc: Value = serde_json::from_str(DOCUMENT)?;
    let defs = match doc.as_object_mut().and_then(|o| o.remove("$defs")) {
        Some(Value::Object(defs)) => defs,
        _ => return Err(SchemaError::NoDefs),
    };
    inline(&doc, &defs)
}

/// What is wrong with the scene's schema document.
#[derive(Debug, thiserror::Error)]
pub enum SchemaError {
    /// It is not JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// It has no `$defs` object.
    #[error("no $defs object")]
    NoDefs,
    /// A `$ref` outside `#/$defs/`.
    #[error("unknown $ref {0}")]
    UnknownRef(String),
    /// A `$ref` to a definition it lacks.
    #[error("no $defs/{0}")]
    NoDef(String),
}

/// A time or duration as Foxglove's `{sec, nsec}`.
pub fn time(ns: u64) -> Value {
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn color(c: Rgba) -> Value {
    json!({ "r": c[0], "g": c[1], "b": c[2], "a": c[3] })
}

fn point(p: Vec2, z: f64) -> Value {
    json!({ "x": p.x, "y": p.y, "z": z })
}

/// A pose at `(p, z)` with the identity orientation.
fn pose(p: Vec2, z: f64) -> Value {
    json!({
        "position": point(p, z),
        "orientation": { "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 },
    })
}

/// A line primitive: `kind` 0 is `LINE_STRIP`, 2 is `LINE_LIST` (pairs of points).
fn line(kind: u8, points: Vec<Value>, c: Rgba) -> Value {
    json!({
        "type": kind,
        "pose": pose(Vec2::zeros(), 0.0),
        "thickness": LINE_THICKNESS,
        "scale_invariant": false,
        "points": points,
        "color": color(c),
        "colors": [],
        "indices": [],
    })
}

/// One entity named `id` at time `ns`, with the primitives in `parts` (`spheres`,
/// `cylinders`, `lines`, `texts`); the kinds it leaves out are written empty.
fn entity(id: &str, ns: u64, parts: Vec<(&str, Vec<Value>)>) -> Value {
    let mut e = json!({
        "timestamp": time(ns),
        "frame_id": FRAME_ID,
        "id": id,
        "lifetime": time(0),
        "frame_locked": false,
        "spheres": [], "cylinders": [], "lines": [], "texts": [],
    });
    for (kind, items) in parts {
        e[kind] = Value::Array(items);
    }
    e
}

/// The pairs `links` as the point pairs of a `LINE_LIST` at height `z`; a link whose end is
/// not present in the frame is left out.
fn link_points(frame: &Frame, links: &[(u32, u32)], z: f64) -> Vec<Value> {
    let at = |id: u32| frame.agents.iter().find(|a| a.id == id).map(|a| a.position);
    links
        .iter()
        .filter_map(|&(i, j)| Some([point(at(i)?, z), point(at(j)?, z)]))
        .flatten()
        .collect()
}

/// Under `double` and `unicycle`, the `headings` (from each agent's centre, d_c along its
/// heading) and `velocities` (its velocity times [`VELOCITY_STEPS`]) line lists at height
/// `z`; nothing for point masses, whose scenes stay as they were.
fn body_entities(frame: &Frame, d_c: f64, z: f64, ns: u64) -> Vec<Value> {
    let bodies: Vec<(Vec2, tether_common::BodyState)> = frame
        .agents
        .iter()
        .filter_map(|a| Some((a.position, a.body?)))
        .collect();
    if bodies.is_empty() {
        return Vec::new();
    }
    let list = |end: &dyn Fn(&tether_common::BodyState) -> Vec2, c: Rgba| {
        let points = bodies
            .iter()
            .flat_map(|(p, b)| [point(*p, z), point(*p + end(b), z)])
            .collect();
        vec![("lines", vec![line(2, points, c)])]
    };
    vec![
        entity("headings", ns, list(&|b| b.facing() * d_c, HEADING)),
        entity(
            "velocities",
            ns,
            list(&|b| b.velocity * VELOCITY_STEPS, VELOCITY),
        ),
    ]
}

/// The scenes of one playback: what never moves (the obstacles and the leader's path) is
/// built once, each step's scene around it.
pub struct Scene<'a> {
    playback: &'a Playback,
    cylinders: Vec<Value>,
    path: Vec<Value>,
}

impl<'a> Scene<'a> {
    /// The static entities of `playback`'s scenario.
    pub fn new(playback: &'a Playback) -> Self {
        let s = &playback.scenario;
        let cylinders = s
            .obstacles
            .iter()
            .map(|c| {
                json!({
                    "pose": pose(c.center, OBSTACLE_HEIGHT / 2.0),
                    "size": { "x": 2.0 * c.radius, "y": 2.0 * c.radius, "z": OBSTACLE_HEIGHT },
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": color(OBSTACLE),
                })
            })
            .collect();
        let start = (playback.leader as usize)
            .checked_sub(1)
            .and_then(|i| s.initial.get(i))
            .copied();
        let path = start
            .into_iter()
            .chain(s.path.iter().copied())
            .map(|p| point(p, 0.0))
            .collect();
        Self {
            playback,
            cylinders,
            path,
        }
    }

    /// The scene at one step, logged at `ns`: every entity in full, so that Foxglove shows
    /// the right scene after any seek. Entities: `obstacles` (cylinders of radius r and
    /// height [`OBSTACLE_HEIGHT`]), `agents` (spheres of diameter d_c, so two spheres touch
    /// at the collision distance; the leader in its own colour; ids as labels), `links` (the
    /// active links of `G_n`, G_sigma, as a line list), `inactive_links` (links some follower
    /// deactivated by the triplet rules (2.8)-(2.15), another line list) and `leader_path`
    /// (the leader's start and waypoints, a line strip); under a body also `headings` and
    /// `velocities` ([`body_entities`]).
    pub fn update(&self, frame: &Frame, ns: u64) -> Value {
        let playback = self.playback;
        let d_c = playback.scenario.params.d_c;
        let z = d_c / 2.0;
        let spheres = frame
            .agents
            .iter()
            .map(|a| {
                let c = if a.id == playback.leader {
                    LEADER
                } else {
                    FOLLOWER
                };
                json!({
                    "pose": pose(a.position, z),
                    "size": { "x": d_c, "y": d_c, "z": d_c },
                    "color": color(c),
                })
            })
            .collect();
        let labels = frame
            .agents
            .iter()
            .map(|a| {
                json!({
                    "pose": pose(a.position, d_c + 0.1),
                    "billboard": true,
                    "font_size": 14.0,
                    "scale_invariant": true,
                    "color": color(LABEL),
                    "text": a.id.to_string(),
                })
            })
            .collect();
        let mut entities = vec![
            entity("obstacles", ns, vec![("cylinders", self.cylinders.clone())]),
            entity("agents", ns, vec![("spheres", spheres), ("texts", labels)]),
            entity(
                "links",
                ns,
                vec![(
                    "lines",
                    vec![line(2, link_points(frame, &frame.links, z), ACTIVE_LINK)],
                )],
            ),
            entity(
                "inactive_links",
                ns,
                vec![(
                    "lines",
                    vec![line(
                        2,
                        link_points(frame, &frame.inactive, z),
                        INACTIVE_LINK,
                    )],
                )],
            ),
            entity(
                "leader_path",
                ns,
                vec![("lines", vec![line(0, self.path.clone(), PATH)])],
            ),
        ];
        entities.extend(body_entities(frame, d_c, z, ns));
        json!({ "deletions": [], "entities": entities })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::playback::AgentState;
    use tether_common::SolveStatus;

    /// Where `value` breaks `schema` (the JSON Schema keywords the published schemas use:
    /// `type`, `properties`, `required`, `items`, `oneOf` of `const`, `minimum`), with the
    /// path to it; an object key the schema does not name counts as a break.
    fn breaks(value: &Value, schema: &Value, at: &str, out: &mut Vec<String>) {
        if let Some(options) = schema["oneOf"].as_array() {
            if !options.iter().any(|o| o["const"] == *value) {
                out.push(format!("{at}: {value} is none of the oneOf"));
            }
            return;
        }
        let fits = match schema["type"].as_str() {
            Some("object") => value.is_object(),
            Some("array") => value.is_array(),
            Some("number") => value.is_number(),
            Some("integer") => value.is_u64() || value.is_i64(),
            Some("string") => value.is_string(),
            Some("boolean") => value.is_boolean(),
            other => {
                out.push(format!("{at}: schema type {other:?}"));
                return;
            }
        };
        if !fits {
            out.push(format!("{at}: {value} is not {}", schema["type"]));
            return;
        }
        if let (Some(min), Some(v)) = (schema["minimum"].as_f64(), value.as_f64()) {
            if v < min {
                out.push(format!("{at}: {v} below {min}"));
            }
        }
        if let Some(o) = value.as_object() {
            for key in schema["required"].as_array().into_iter().flatten() {
                if !o.contains_key(key.as_str().unwrap()) {
                    out.push(format!("{at}: no {key}"));
                }
            }
            for (k, v) in o {
                match schema["properties"].get(k) {
                    Some(s) => breaks(v, s, &format!("{at}.{k}"), out),
                    None => out.push(format!("{at}.{k}: not in the schema")),
                }
            }
        }
        for (i, v) in value.as_array().into_iter().flatten().enumerate() {
            breaks(v, &schema["items"], &format!("{at}[{i}]"), out);
        }
    }

    fn playback() -> Playback {
        let scenario = crate::cli::load("fig3-13", &[]).unwrap();
        let agent = |id: u32, x: f64| AgentState {
            id,
            position: Vec2::new(x, 0.25),
            input: Vec2::new(0.05, 0.0),
            status: SolveStatus::Solved,
            body: None,
        };
        let frame = Frame {
            step: 12,
            agents: vec![agent(1, 0.0), agent(2, 0.5), agent(5, 1.0)],
            links: vec![(1, 2), (2, 5)],
            inactive: vec![(1, 5), (1, 3)],
            sensing: vec![(1, 2), (2, 5), (1, 5)],
            fiedler: 0.5,
            last: false,
        };
        Playback {
            leader: 5,
            scenario,
            steps: vec![frame],
            events: Vec::new(),
            summary: None,
            weights: None,
            command: Vec::new(),
        }
    }

    #[test]
    fn the_schema_is_one_self_contained_document() {
        let s = schema().unwrap();
        let text = s.to_string();
        assert!(!text.contains("$ref") && !text.contains("$defs"), "{text}");
        assert_eq!(s["title"], SCHEMA_NAME);
        let sphere = &s["properties"]["entities"]["items"]["properties"]["spheres"]["items"];
        assert_eq!(sphere["title"], "foxglove.SpherePrimitive");
        let position = &sphere["properties"]["pose"]["properties"]["position"];
        assert_eq!(position["title"], "foxglove.Vector3");
    }

    #[test]
    fn a_scene_holds_what_the_frame_holds_and_fits_the_schema() {
        let p = playback();
        let frame = &p.steps[0];
        let v = Scene::new(&p).update(frame, 1_200_000_000);
        let mut found = Vec::new();
        breaks(&v, &schema().unwrap(), "scene", &mut found);
        assert!(found.is_empty(), "{found:#?}");
        let entity = |id: &str| {
            v["entities"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["id"] == id)
                .unwrap()
                .clone()
        };
        assert_eq!(
            entity("agents")["timestamp"],
            json!({"sec": 1, "nsec": 200_000_000})
        );
        let spheres = entity("agents")["spheres"].as_array().unwrap().clone();
        assert_eq!(spheres.len(), 3);
        assert_eq!(spheres[1]["pose"]["position"]["x"], 0.5);
        assert_eq!(spheres[2]["color"], color(LEADER), "the leader, id 5");
        assert_eq!(spheres[0]["color"], color(FOLLOWER));
        let n = p.scenario.obstacles.len();
        assert_eq!(
            entity("obstacles")["cylinders"].as_array().unwrap().len(),
            n
        );
        let points = |id: &str| entity(id)["lines"][0]["points"].as_array().unwrap().len();
        assert_eq!(points("links"), 4, "two links, two points each");
        // (1, 3): agent 3 has no row in this frame, so the link is left out
        assert_eq!(points("inactive_links"), 2);
        assert_eq!(points("leader_path"), p.scenario.path.len() + 1);
    }
}
