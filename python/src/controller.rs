//! A Python controller as a [`Controller`]: each view goes to its `decide` callable as a
//! tuple `(step, id, odometry, ids, offsets, circles, own_position, velocity, heading)` (flat lists, which
//! `tether.View` turns into numpy arrays), and what comes back, `(ux, uy, status)`, is its
//! decision. A callable that raises (or answers something else) is the step's
//! [`ControllerFailure`], named by the exception's type and message.

use pyo3::prelude::*;
use tether_common::{
    Answer, Briefing, Controller, ControllerFailure, Decision, SolveStatus, Vec2, View,
};

/// The tuple a Python controller is handed for `view`.
type ViewTuple = (
    u64,
    u32,
    (f64, f64),
    Vec<u32>,
    Vec<f64>,
    Vec<f64>,
    Option<(f64, f64)>,
    (f64, f64),
    f64,
);

/// A Python callable `decide(view_tuple) -> (ux, uy, status)` as a controller.
pub struct PyController {
    decide: Py<PyAny>,
}

impl PyController {
    /// The controller calling `decide`.
    pub fn new(decide: Py<PyAny>) -> Self {
        Self { decide }
    }
}

/// `view` as the tuple handed to Python.
fn view_tuple(view: &View) -> ViewTuple {
    let offsets = view
        .agents
        .iter()
        .flat_map(|a| [a.offset.x, a.offset.y])
        .collect();
    let circles = view
        .obstacles
        .iter()
        .flat_map(|c| [c.center.x, c.center.y, c.radius])
        .collect();
    (
        view.step,
        view.agent,
        (view.odometry.x, view.odometry.y),
        view.agents.iter().map(|a| a.id).collect(),
        offsets,
        circles,
        view.own_position.map(|p| (p.x, p.y)),
        (view.body.velocity.x, view.body.velocity.y),
        view.body.heading,
    )
}

/// `briefing` as the JSON a Python `setup` gets: the briefing, and `params.c1_in_force`,
/// the number `c1` stands for (`params.c1` may be `"rule"`).
pub fn briefing_json(briefing: &Briefing) -> Result<String, serde_json::Error> {
    let mut v = serde_json::to_value(briefing)?;
    v["params"]["c1_in_force"] = briefing.params.c1().into();
    serde_json::to_string(&v)
}

/// The failure of a Python exception: `Type: message`.
pub fn failure(py: Python<'_>, e: &PyErr) -> ControllerFailure {
    let kind = e
        .get_type(py)
        .name()
        .map_or_else(|_| "Exception".to_string(), |n| n.to_string());
    ControllerFailure(format!("{kind}: {}", e.value(py)))
}

/// The decision of what `decide` returned.
fn decision(answer: &Bound<'_, PyAny>) -> Answer {
    let (ux, uy, code): (f64, f64, u8) = answer.extract().map_err(|_| {
        ControllerFailure(format!(
            "decide returned {}, not (ux, uy, status)",
            answer.repr().map_or_else(|_| "?".into(), |r| r.to_string())
        ))
    })?;
    let status = SolveStatus::from_code(code)
        .ok_or_else(|| ControllerFailure(format!("status code {code} names no status")))?;
    Ok(Decision {
        input: Vec2::new(ux, uy),
        status,
        ..Decision::default()
    })
}

impl Controller for PyController {
    fn decide(&mut self, view: &View) -> Decision {
        // a failure is no input: a non-finite one, which the world refuses
        self.try_decide(view).unwrap_or_else(|_| Decision {
            input: Vec2::new(f64::NAN, f64::NAN),
            ..Decision::default()
        })
    }

    fn try_decide(&mut self, view: &View) -> Answer {
        Python::with_gil(|py| match self.decide.call1(py, (view_tuple(view),)) {
            Ok(answer) => decision(answer.bind(py)),
            Err(e) => Err(failure(py, &e)),
        })
    }
}
