"""A mixed flock (tether's MPC followers and one Python follower): the same trajectory,
byte for byte, as processes started by ``tether-world run --agent`` and in-process from
``tether.run``, and as processes from ``tether.run``."""

import json
import pathlib

import tether
from centroid import Centroid
from conftest import agent_command, trajectory, world

SET = {"run.max_steps": 40}


def test_a_python_follower_among_mpc_followers_is_byte_identical_across_modes(tmp_path):
    cli = tmp_path / "cli"
    world("run", "fig3-12", "--out", cli, "--quiet", "--set", "run.max_steps=40",
          "--agent", f"2={agent_command('centroid:Centroid')}")
    inproc = tether.run("fig3-12", set=SET, controllers={2: Centroid()}, mode="inprocess",
                        out=tmp_path / "inprocess")
    assert trajectory(cli) == trajectory(inproc.dir)
    assert len(inproc.trajectory) > 20 * 5 and set(inproc.trajectory["id"]) == {1, 2, 3, 4, 5}
    assert inproc.summary["steps"] > 20
    recorded = json.loads((cli / "world.json").read_text())["run"]["commands"]
    assert recorded["2"][-2:] == ["--controller", "centroid:Centroid"]


def test_tether_run_as_processes_matches_in_process(tmp_path):
    a = tether.run("fig3-12", set=SET, controllers={2: Centroid()}, mode="processes",
                   out=tmp_path / "p")
    b = tether.run("fig3-12", set=SET, controllers={2: Centroid()}, mode="inprocess",
                   out=tmp_path / "i")
    assert trajectory(a.dir) == trajectory(b.dir)
    commands = json.loads((pathlib.Path(a.dir) / "world.json").read_text())["run"]["commands"]
    assert "--pickle" in commands["2"] and "--builtin" in commands["1"]


def test_replay_reruns_the_recorded_commands(tmp_path):
    cli = tmp_path / "cli"
    world("run", "fig3-12", "--out", cli, "--quiet", "--set", "run.max_steps=15",
          "--agent", f"2={agent_command('centroid:Centroid')}")
    r = world("replay", cli, "--out", tmp_path / "again")
    assert "identical" in r.stdout
