//! The MCAP file: its schemas and channels, and every step's messages, written with the
//! `mcap` crate (uncompressed chunks, with the summary and indexes Foxglove seeks by).

use super::{scene, state, ExportError, Exported, STEP_NS};
use crate::record::playback::Playback;
use mcap::records::MessageHeader;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use tether_common::dynamics::Model;

/// The message and schema encodings of every channel.
const JSON: &str = "json";
const JSON_SCHEMA: &str = "jsonschema";

/// An open MCAP writer with the file's name for its errors and a sequence per channel.
struct Out<'a> {
    file: &'a Path,
    writer: mcap::Writer<&'a mut BufWriter<File>>,
    sequences: BTreeMap<u16, u32>,
    messages: u64,
}

impl Out<'_> {
    fn fail(&self, source: mcap::McapError) -> ExportError {
        ExportError::Mcap {
            file: self.file.to_path_buf(),
            source,
        }
    }

    /// Adds a JSON channel on `topic` with the JSON schema `schema` named `name`.
    fn channel(&mut self, topic: &str, name: &str, schema: &Value) -> Result<u16, ExportError> {
        let text = serde_json::to_vec(schema).expect("a JSON value serialises");
        let id = self
            .writer
            .add_schema(name, JSON_SCHEMA, &text)
            .map_err(|e| self.fail(e))?;
        self.writer
            .add_channel(id, topic, JSON, &BTreeMap::new())
            .map_err(|e| self.fail(e))
    }

    /// Writes `message` on `channel` at step `step` (log and publish time step * dt).
    fn write(&mut self, channel: u16, step: u64, message: &Value) -> Result<(), ExportError> {
        let ns = log_time(step).ok_or_else(|| ExportError::Time {
            file: self.file.to_path_buf(),
            step,
        })?;
        let sequence = self.sequences.entry(channel).or_insert(0);
        let header = MessageHeader {
            channel_id: channel,
            sequence: *sequence,
            log_time: ns,
            publish_time: ns,
        };
        *sequence = sequence.wrapping_add(1);
        let data = serde_json::to_vec(message).expect("a JSON value serialises");
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| self.fail(e))?;
        self.messages += 1;
        Ok(())
    }
}

/// The log time of step `step` (ns), `None` past `u64`.
pub fn log_time(step: u64) -> Option<u64> {
    step.checked_mul(STEP_NS)
}

/// The step an event of the run folder `dir` happened at; the error names the file and
/// the line.
fn event_step(dir: &Path, number: usize, event: &Value) -> Result<u64, ExportError> {
    event["step"]
        .as_u64()
        .ok_or_else(|| ExportError::EventStep {
            path: dir.join("events.jsonl"),
            line: number + 1,
            event: event.to_string(),
        })
}

/// Writes `playback`, read from `dir`, into `out` (see [`super::mcap`]).
fn write_all(out: &mut Out, playback: &Playback, dir: &Path) -> Result<(), ExportError> {
    let scene_channel = out.channel("/scene", scene::SCHEMA_NAME, &scene::schema()?)?;
    let body = playback.scenario.dynamics.model != Model::Single;
    let agent_schema = state::agent_schema(body);
    let mut agents = BTreeMap::new();
    for id in 1..=playback.scenario.agents() as u32 {
        let channel = out.channel(&state::agent_topic(id), state::AGENT_SCHEMA, &agent_schema)?;
        agents.insert(id, channel);
    }
    let event_channel = out.channel(
        state::EVENT_TOPIC,
        state::EVENT_SCHEMA,
        &state::event_schema(),
    )?;
    let stepped: Vec<(u64, &Value)> = playback
        .events
        .iter()
        .enumerate()
        .map(|(i, e)| event_step(dir, i, e).map(|k| (k, e)))
        .collect::<Result<_, _>>()?;
    let mut events = stepped.into_iter().peekable();
    let scene = scene::Scene::new(playback);
    for frame in &playback.steps {
        // the events up to this step first, so messages go out in log-time order
        while let Some((k, e)) = events.next_if(|&(k, _)| k <= frame.step) {
            out.write(event_channel, k, e)?;
        }
        let ns = log_time(frame.step).unwrap_or(u64::MAX);
        out.write(scene_channel, frame.step, &scene.update(frame, ns))?;
        for a in &frame.agents {
            let channel = *agents.get(&a.id).ok_or(ExportError::NoAgent {
                step: frame.step,
                agent: a.id,
            })?;
            out.write(
                channel,
                frame.step,
                &state::agent_state(frame.step, a, playback.leader, frame.last),
            )?;
        }
    }
    for (k, e) in events {
        out.write(event_channel, k, e)?;
    }
    Ok(())
}

/// Writes `playback`, the run folder `dir` read back, as MCAP to `file` (created or
/// replaced whole: written beside it and renamed into place, so that an error leaves
/// `file` as it was; one that is not a regular file is refused untouched).
pub fn write(playback: &Playback, dir: &Path, file: &Path) -> Result<Exported, ExportError> {
    let fail = |source: std::io::Error| ExportError::Write {
        file: file.to_path_buf(),
        source,
    };
    let mut atomic = crate::output::AtomicFile::create("--mcap", file)?;
    let options = mcap::WriteOptions::new().compression(None).profile("");
    let writer = options
        .create(atomic.writer())
        .map_err(|source| ExportError::Mcap {
            file: file.to_path_buf(),
            source,
        })?;
    let mut out = Out {
        file,
        writer,
        sequences: BTreeMap::new(),
        messages: 0,
    };
    write_all(&mut out, playback, dir)?;
    out.writer.finish().map_err(|e| out.fail(e))?;
    let messages = out.messages;
    drop(out);
    atomic.commit()?;
    let bytes = std::fs::metadata(file).map_err(fail)?.len();
    Ok(Exported {
        steps: playback.steps.len(),
        channels: playback.scenario.agents() + 2,
        messages,
        bytes,
    })
}
