"""The gradient controller of [2] in plain numpy (examples/python/gradient.py) against
tether's Rust one (``--controller gradient``): every follower Python's, the trajectory
byte-identical, on fig3-12 and ch2-open."""

import pytest

import tether
from conftest import trajectory, world
from gradient import Gradient


@pytest.mark.parametrize("scenario", ["fig3-12", "ch2-open"])
def test_the_numpy_gradient_controller_is_the_rust_one_byte_for_byte(scenario, tmp_path):
    rust = tmp_path / "rust"
    world("run", scenario, "--controller", "gradient", "--mode", "inprocess", "--quiet",
          "--out", rust)
    import json
    agents = json.loads(tether._native.briefing(scenario, []))["agents"]
    py = tether.run(scenario, controller="gradient", out=tmp_path / "python",
                    controllers={i: Gradient() for i in range(1, agents)})
    a, b = trajectory(rust), trajectory(py.dir)
    assert len(a) > 1000
    if a != b:
        import pandas as pd
        ra = pd.read_csv(rust / "trajectory.csv")
        diff = (ra[["x", "y"]] - py.trajectory[["x", "y"]]).abs().max().max()
        raise AssertionError(f"not byte-identical; largest difference {diff}")
