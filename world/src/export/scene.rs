//! The `/scene` topic: one Foxglove `foxglove.SceneUpdate` per step, as JSON, and the
//! schema it is written with.
//!
//! The schema is Foxglove's published `SceneUpdate` JSON schema cut to what tether writes
//! (`scene_update.schema.json` beside this file, written by hand with `$defs`); the `$ref`s
//! are inlined when it is embedded, so the file holds one self-contained document like
//! Foxglove's own.

use super::playback::{Frame, Playback};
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

/// `value` with every `{"$ref": "#/$defs/NAME"}` replaced by the definition `NAME`,
/// recursively.
fn inline(value: &Value, defs: &Map<String, Value>) -> Result<Value, String> {
    Ok(match value {
        Value::Object(o) => {
            if let Some(r) = o.get("$ref") {
                let name = r
                    .as_str()
                    .and_then(|s| s.strip_prefix("#/$defs/"))
                    .ok_or_else(|| format!("scene_update.schema.json: unknown $ref {r}"))?;
                let def = defs
                    .get(name)
                    .ok_or_else(|| format!("scene_update.schema.json: no $defs/{name}"))?;
                return inline(def, defs);
            }
            let mut out = Map::new();
            for (k, v) in o {
                out.insert(k.clone(), inline(v, defs)?);
            }
            Value::Object(out)
        }
        Value::Array(a) => Value::Array(a.iter().map(|v| inline(v, defs)).collect::<Result<_, _>>()?),
        other => other.clone(),
    })
}

/// The `foxglove.SceneUpdate` JSON schema as written into the MCAP file: the document with
/// its `$ref`s inlined and its `$defs` dropped.
pub fn schema() -> Result<Value, String> {
    let mut doc: Value = serde_json::from_str(DOCUMENT)
        .map_err(|e| format!("scene_update.schema.json: {e}"))?;
    let defs = match doc.as_object_mut().and_then(|o| o.remove("$defs")) {
        Some(Value::Object(defs)) => defs,
        _ => return Err("scene_update.schema.json: no $defs object".to_string()),
    };
    inline(&doc, &defs)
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

/// The scene at one step, logged at `ns`: every entity in full, so that Foxglove shows the
/// right scene after any seek. Entities: `obstacles` (cylinders of radius r and height
/// [`OBSTACLE_HEIGHT`]), `agents` (spheres of diameter d_c, so two spheres touch at the
/// collision distance; the leader in its own colour; ids as labels), `links` (the active
/// links of `G_n`, G_sigma, as a line list), `inactive_links` (links some follower
/// deactivated by the triplet rules (2.8)-(2.15), another line list) and `leader_path` (the
/// leader's start and waypoints, a line strip).
pub fn update(playback: &Playback, frame: &Frame, ns: u64) -> Value {
    let s = &playback.scenario;
    let d_c = s.params.d_c;
    let z = d_c / 2.0;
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
    let spheres = frame
        .agents
        .iter()
        .map(|a| {
            let c = if a.id == playback.leader { LEADER } else { FOLLOWER };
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
    let start = (playback.leader as usize)
        .checked_sub(1)
        .and_then(|i| s.initial.get(i))
        .copied();
    let path = start
        .into_iter()
        .chain(s.path.iter().copied())
        .map(|p| point(p, 0.0))
        .collect();
    let entities = vec![
        entity("obstacles", ns, vec![("cylinders", cylinders)]),
        entity("agents", ns, vec![("spheres", spheres), ("texts", labels)]),
        entity(
            "links",
            ns,
            vec![("lines", vec![line(2, link_points(frame, &frame.links, z), ACTIVE_LINK)])],
        ),
        entity(
            "inactive_links",
            ns,
            vec![("lines", vec![line(2, link_points(frame, &frame.inactive, z), INACTIVE_LINK)])],
        ),
        entity("leader_path", ns, vec![("lines", vec![line(0, path, PATH)])]),
    ];
    json!({ "deletions": [], "entities": entities })
}
