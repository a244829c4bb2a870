"""Faults of Python agents: a killed one restarted, a raising one recorded."""

import json

import tether
from conftest import agent_command, trajectory, world
from controllers import Raises


def test_a_killed_python_agent_is_restarted_and_the_run_keeps_the_fault_free_trajectory(
        tmp_path):
    command = f"2={agent_command('centroid:Centroid')}"
    common = ["fig3-12", "--quiet", "--set", "run.max_steps=40", "--agent", command]
    world("run", *common, "--out", tmp_path / "clean")
    world("run", *common, "--out", tmp_path / "killed", "--kill", "2@20",
          "--on-fault", "restart", "--restart-hold-ms", "20000")
    summary = json.loads((tmp_path / "killed" / "summary.json").read_text())
    assert [(f["agent"], f["step"], f["kind"]) for f in summary["faults"]] == [(2, 20, "dead")]
    assert trajectory(tmp_path / "killed") == trajectory(tmp_path / "clean")


def _failures(summary):
    return [(f["agent"], f["step"], f["kind"], f["detail"]) for f in summary["faults"]]


def test_a_raising_controller_is_a_fault_naming_the_exception_and_the_run_goes_on(tmp_path):
    want = [(2, 5, "invalid_input",
             "the controller failed: ZeroDivisionError: division by zero")]
    inproc = tether.run("fig3-12", set={"run.max_steps": 12}, controllers={2: Raises(5)},
                        out=tmp_path / "i")
    assert _failures(inproc.summary) == want
    assert inproc.summary["steps"] > 5  # the run went on past the failure
    world("run", "fig3-12", "--out", tmp_path / "p", "--quiet", "--set", "run.max_steps=12",
          "--agent", f"2={agent_command('controllers:RaisesAt5')}")
    summary = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert _failures(summary) == want
    assert trajectory(tmp_path / "p") == trajectory(inproc.dir)


def test_bad_input_is_refused_naming_the_value(tmp_path):
    r = world("run", "fig3-12", "--out", tmp_path / "x", "--agent", "9=python3 -c 1",
              check=False)
    assert r.returncode != 0 and "no agent 9" in r.stderr
    r = world("run", "fig3-12", "--out", tmp_path / "y", "--agent", "2='unbalanced",
              check=False)
    assert r.returncode != 0 and "unbalanced quotes" in r.stderr
    r = world("run", "fig3-12", "--out", tmp_path / "z", "--agent", "2=/no/such/agent",
              "--connect-timeout", "5", check=False)
    assert r.returncode != 0 and "--agent 2=/no/such/agent: cannot start it" in r.stderr
