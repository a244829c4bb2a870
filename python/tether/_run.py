"""``tether.run``: a scenario run from Python, by tether's own world."""

import json
import os
import pickle
import shutil
import sys
import tempfile
from typing import NamedTuple

from . import _native
from ._view import _callables


class Run(NamedTuple):
    """A finished run: its folder, ``trajectory.csv`` as a DataFrame, ``summary.json``."""

    dir: str
    trajectory: "object"
    summary: dict


def _plan(mode, controller, kill, on_fault, restart_hold_ms, deadline_ms, commands):
    plan = json.loads(_native.default_plan())
    plan.update(mode=mode, controller=controller)
    plan["kills"] = [[int(a), int(s)] for a, s in kill]
    if on_fault is not None:
        plan["on_fault"] = on_fault
    if restart_hold_ms is not None:
        plan["restart_hold_ms"] = int(restart_hold_ms)
    if deadline_ms is not None:
        plan["deadline_ms"] = int(deadline_ms)
    plan["commands"] = {str(k): list(v) for k, v in commands.items()}
    return plan


def _agent_commands(controllers, agents, folder):
    """The ``--agent`` commands of a processes run: each Python controller pickled into
    ``folder`` for ``python -m tether.agent --pickle``, the others tether's Rust controller
    (``--builtin``), unless ``agents`` gives an id its own command."""
    me = [sys.executable, "-m", "tether.agent"]
    commands = {}
    for id, controller in controllers.items():
        path = os.path.join(folder, f"controller-{id}.pickle")
        with open(path, "wb") as f:
            pickle.dump({"path": list(sys.path), "controller": pickle.dumps(controller)}, f)
        commands[int(id)] = me + ["--pickle", path]
    commands.update({int(k): list(v) for k, v in agents.items()})
    return commands, me + ["--builtin"]


def _read(dir):
    import pandas as pd

    trajectory = pd.read_csv(os.path.join(dir, "trajectory.csv"))
    with open(os.path.join(dir, "summary.json")) as f:
        return Run(dir, trajectory, json.load(f))


def run(scenario, set=None, controllers=None, mode="inprocess", out=None, controller="mpc",
        kill=(), on_fault=None, restart_hold_ms=None, deadline_ms=None, agents=None,
        profile=False, trace=None, force=False, quiet=True, threads=1):
    """Runs ``scenario`` (a preset name or a scenario file) with ``set`` overrides
    (``{"corridor.half_width": 0.2}``) and returns a ``Run``: the folder, the trajectory
    (pandas) and the summary (dict).

    ``controllers`` maps agent ids to Python controllers, deciding in place of tether's
    (``controller``: ``"mpc"`` or ``"gradient"``). ``mode="inprocess"`` calls them inside
    the world; ``mode="processes"`` runs every agent as its own process, the Python ones as
    ``python -m tether.agent`` (their controllers pickled), the Rust ones too
    (``--builtin``) unless ``agents`` gives an id its own command (a list of words). The
    same controllers give the same ``trajectory.csv``, byte for byte, in both modes.
    ``kill`` (``[(id, step)]``), ``on_fault``, ``restart_hold_ms`` and ``deadline_ms`` are
    the flags of ``tether-world run``; ``threads``, the in-process engine's (the same
    trajectory whatever their number).
    """
    controllers = dict(controllers or {})
    overrides = [f"{k}={v if not isinstance(v, bool) else str(v).lower()}"
                 for k, v in (set or {}).items()]
    out = out if out is not None else tempfile.mkdtemp(prefix="tether-run-")
    out = os.path.abspath(out)
    scratch = tempfile.mkdtemp(prefix="tether-controllers-")
    try:
        if mode == "processes":
            commands, builtin = _agent_commands(controllers, agents or {}, scratch)
            n = json.loads(_native.briefing(scenario, overrides))["agents"]
            for id in range(1, n + 1):
                commands.setdefault(id, builtin)
            native = {}
        else:
            commands = {int(k): list(v) for k, v in (agents or {}).items()}
            native = {int(id): _callables(c) for id, c in controllers.items()}
        plan = _plan(mode, controller, kill, on_fault, restart_hold_ms, deadline_ms, commands)
        _native.run(scenario, overrides, json.dumps(plan), out, native, threads=int(threads),
                    profile=profile, trace=trace, force=force, quiet=quiet)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return _read(out)
