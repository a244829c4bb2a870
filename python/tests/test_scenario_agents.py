"""A scenario file's ``[agents]`` table starts its commands as ``--agent`` does."""

import json
import sys

from conftest import ROOT, trajectory, world


def test_an_agents_table_starts_its_commands_and_agent_flags_replace_them(tmp_path):
    base = (ROOT / "world" / "scenarios" / "fig3-12.toml").read_text()
    command = f"{sys.executable} -m tether.agent --controller centroid:Centroid"
    scenario = tmp_path / "mixed.toml"
    scenario.write_text(base + f'\n[agents]\n2 = "{command}"\n')
    world("run", scenario, "--out", tmp_path / "table", "--quiet", "--set", "run.max_steps=20")
    world("run", "fig3-12", "--out", tmp_path / "flag", "--quiet", "--set", "run.max_steps=20",
          "--agent", f"2={command}")
    assert trajectory(tmp_path / "table") == trajectory(tmp_path / "flag")
    recorded = json.loads((tmp_path / "table" / "world.json").read_text())["run"]["commands"]
    assert list(recorded) == ["2"]
    r = world("run", scenario, "--out", tmp_path / "i", "--mode", "inprocess", check=False)
    assert r.returncode != 0 and "[agents] table" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text(base + '\n[agents]\n9 = "python3"\n')
    r = world("run", bad, "--out", tmp_path / "b", check=False)
    assert r.returncode != 0 and "agents.9" in r.stderr
