"""Views and decisions as Python sees them."""

import numpy as np

#: The status codes of docs/protocol.md, by name (the ``status`` column of trajectory.csv).
STATUS = {
    "solved": 0,
    "iteration_limit": 1,
    "fallback": 2,
    "path": 3,
    "arrived": 4,
    "frozen": 5,
    "waiting": 6,
    "stopped": 7,
}


class View:
    """What agent ``id`` senses at step ``step``.

    - ``agents``: the sensed ids (k,), by increasing id;
    - ``offsets``: (k, 2), ``x_j - x_i`` for each sensed agent (m);
    - ``circles``: (m, 3), the sensed obstacle circles: centre relative to the agent, radius;
    - ``odometry``: (2,), the agent's own displacement since its previous view;
    - ``own_position``: (2,), the leader's absolute position, else None;
    - ``velocity``: (2,), proprioception, the agent's own velocity (m per step; zero under
      ``dynamics = "single"``);
    - ``heading``: the agent's own heading (rad; zero unless ``dynamics = "unicycle"``).
    """

    __slots__ = (
        "step", "id", "odometry", "agents", "offsets", "circles", "own_position", "velocity",
        "heading",
    )

    def __init__(
        self, step, id, odometry, agents, offsets, circles, own_position=None,
        velocity=(0.0, 0.0), heading=0.0,
    ):
        self.step = int(step)
        self.id = int(id)
        self.odometry = np.asarray(odometry, dtype=float).reshape(2)
        self.agents = np.asarray(agents, dtype=np.int64).reshape(-1)
        self.offsets = np.asarray(offsets, dtype=float).reshape(-1, 2)
        self.circles = np.asarray(circles, dtype=float).reshape(-1, 3)
        self.own_position = (
            None if own_position is None else np.asarray(own_position, dtype=float).reshape(2)
        )
        self.velocity = np.asarray(velocity, dtype=float).reshape(2)
        self.heading = float(heading)

    @classmethod
    def _of(cls, t):
        return cls(*t)

    def __repr__(self):
        return f"View(step={self.step}, id={self.id}, agents={self.agents.tolist()})"


class Decision:
    """A controller's answer: the input ``u`` (a 2-vector, m) and its status (a name of
    ``STATUS`` or its code; ``solved`` by default)."""

    __slots__ = ("u", "status")

    def __init__(self, u, status="solved"):
        u = np.asarray(u, dtype=float).reshape(-1)
        if u.shape != (2,):
            raise ValueError(f"Decision: u must be a 2-vector, not of shape {u.shape}")
        code = STATUS.get(status, status)
        if not isinstance(code, int) or code not in STATUS.values():
            raise ValueError(f"Decision: status {status!r} is none of {sorted(STATUS)}")
        self.u = u
        self.status = code

    def __repr__(self):
        return f"Decision(u={self.u.tolist()}, status={self.status})"


def _callables(controller):
    """The ``decide`` and ``setup`` callables the extension calls for ``controller``."""
    if not callable(getattr(controller, "decide", None)):
        raise TypeError(f"{controller!r} has no decide(view) method")

    def decide(t):
        d = controller.decide(View._of(t))
        if not isinstance(d, Decision):
            d = Decision(d)
        return (float(d.u[0]), float(d.u[1]), d.status)

    setup = getattr(controller, "setup", None)
    if setup is not None:
        import json

        def brief(text):
            setup(json.loads(text))

        return decide, brief
    return decide, None
