"""The control-barrier-function follower (examples/python/cbf.py) on fig3-13: every follower
a CBF one behind tether's leader, and one among tether's MPC followers. The flock reaches
with no collision and G_n connected throughout, every step's QP solved by Clarabel, and
`tether-world check` agrees with the run's summary."""

import pytest

pytest.importorskip("clarabel")

import tether  # noqa: E402
from cbf import Cbf  # noqa: E402
from conftest import world  # noqa: E402


def assert_safe_and_reached(run):
    s = run.summary
    assert s["outcome"] == "reached", (s["outcome"], s["failure"], s["disconnection"])
    assert s["collisions"] == 0 and s["disconnection"] is None
    assert s["min_fiedler"] > 0
    assert s["min_agent_distance"] >= 0.3 and s["min_obstacle_distance"] >= 0.1
    assert s["fallback_steps"] == 0


def test_a_flock_of_cbf_followers_reaches_fig3_13_connected(tmp_path):
    followers = {i: Cbf() for i in (1, 2, 3, 4)}
    run = tether.run("fig3-13", controllers=followers, mode="inprocess", out=tmp_path / "cbf")
    assert_safe_and_reached(run)
    steps = run.summary["steps"]
    for c in followers.values():  # a QP at every step, each one Clarabel's "Solved"
        assert c.statuses == {"solved": steps} and len(c.solve_s) == steps
    t = run.trajectory
    assert (t[(t["id"] < 5) & (t["step"] < steps)]["status"] == "solved").all()
    r = world("check", run.dir)
    assert "agree with summary.json" in r.stdout


def test_a_cbf_follower_among_mpc_followers_reaches_fig3_13(tmp_path):
    cbf = Cbf()
    run = tether.run("fig3-13", controllers={2: cbf}, mode="inprocess", out=tmp_path / "mixed")
    assert_safe_and_reached(run)
    assert cbf.statuses == {"solved": run.summary["steps"]}
    world("check", run.dir)
