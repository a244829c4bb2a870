"""examples/python/sweep_results.py on a tiny sweep (4 cases): the sweep runs, its
results.csv loads into pandas with a row per case, and the figure is written."""

import runpy

import pytest

from conftest import EXAMPLES, WORLD

pytest.importorskip("matplotlib")


def test_the_sweep_notebook_loads_the_results_and_draws_the_figure(tmp_path, monkeypatch):
    if not WORLD.exists():
        pytest.skip(f"{WORLD} is not built")
    monkeypatch.setenv("TETHER_WORLD", str(WORLD))
    monkeypatch.setenv("TETHER_SWEEP", str(EXAMPLES / "sweep_tiny.toml"))
    monkeypatch.setenv("TETHER_SWEEP_OUT", str(tmp_path / "tiny"))
    g = runpy.run_path(str(EXAMPLES / "sweep_results.py"))
    results, share = g["results"], g["share"]
    assert len(results) == 4
    assert sorted(results["case"]) == sorted(
        f"angle={a};width=0.25;controller={c};seed=1" for a in (0, 30) for c in ("mpc", "gradient"))
    assert share.shape == (2, 2) and set(share.columns) == {"mpc", "gradient"}
    assert ((share >= 0) & (share <= 1)).all().all()
    figure = tmp_path / "tiny" / "reached.png"
    assert g["FIGURE"] == figure and figure.stat().st_size > 1000
    # a second run finds every case done and only loads them
    again = runpy.run_path(str(EXAMPLES / "sweep_results.py"))
    assert again["results"].equals(results)
