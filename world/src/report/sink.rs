//! What receives a run as it happens ([`Sink`]): the run folder, a sweep, a test, or the
//! memory of all of it ([`Memory`]).

use super::event::Event;
use super::step::StepRecord;

/// Receives the run as it happens (the run folder, a test).
pub trait Sink {
    /// One step (called before the next one starts).
    fn step(&mut self, record: &StepRecord);
    /// One event, as it happens.
    fn event(&mut self, event: &Event);
}

/// A sink that keeps everything in memory.
#[derive(Debug, Default, Clone)]
pub struct Memory {
    /// Every step record, in order.
    pub steps: Vec<StepRecord>,
    /// Every event, in the order reported.
    pub events: Vec<Event>,
}

impl Sink for Memory {
    fn step(&mut self, record: &StepRecord) {
        self.steps.push(record.clone());
    }
    fn event(&mut self, event: &Event) {
        self.events.push(event.clone());
    }
}
