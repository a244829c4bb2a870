"""Shared by the tests: the workspace's binaries and examples, and a run folder maker."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORLD = ROOT / "target" / "release" / "tether-world"
EXAMPLES = ROOT / "examples" / "python"
sys.path.insert(0, str(EXAMPLES))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))


def world(*args, check=True):
    """Runs ``tether-world`` (built by ``cargo build --release --workspace``) with the
    examples importable by the agent processes it starts."""
    if not WORLD.exists():
        pytest.skip(f"{WORLD} is not built")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(EXAMPLES), str(pathlib.Path(__file__).resolve().parent), env.get("PYTHONPATH", "")]
    )
    r = subprocess.run([str(WORLD), *map(str, args)], env=env, capture_output=True, text=True,
                       timeout=600)
    if check and r.returncode != 0:
        raise AssertionError(f"tether-world {' '.join(map(str, args))}: exit {r.returncode}\n"
                             f"{r.stdout}\n{r.stderr}")
    return r


def agent_command(spec):
    """The ``--agent`` command that runs the controller ``spec`` (MODULE:NAME) in Python."""
    return f"{sys.executable} -m tether.agent --controller {spec}"


def trajectory(dir):
    return (pathlib.Path(dir) / "trajectory.csv").read_bytes()
