# %% [markdown]
# # A sweep's results in pandas
#
# Runs a sweep with `tether-world sweep` (resumable: the cases already in `results.csv` are
# skipped, so a second run only loads), reads its `results.csv` into pandas, and plots the
# share of cases that reached the target per turn angle, one bar per controller, with
# matplotlib. Cells are marked `# %%`: run it as a script or cell by cell in an editor that
# knows them (VS Code, Spyder, Jupytext).
#
#     python examples/python/sweep_results.py                  # world/sweeps/ci.toml, into runs/ci
#     TETHER_SWEEP=examples/python/sweep_tiny.toml TETHER_SWEEP_OUT=runs/tiny \
#         python examples/python/sweep_results.py
#
# `tether-world plot-sweep DIR` draws the thesis's figures from the same file; this is the
# starting point for figures of one's own.

# %%
import os
import pathlib
import shutil
import subprocess

import matplotlib

matplotlib.use("Agg")  # no display needed: the figure goes to a file
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2] if "__file__" in globals() else pathlib.Path()
SWEEP = pathlib.Path(os.environ.get("TETHER_SWEEP", ROOT / "world" / "sweeps" / "ci.toml"))
OUT = pathlib.Path(os.environ.get("TETHER_SWEEP_OUT", ROOT / "runs" / SWEEP.stem))
GROUP = os.environ.get("TETHER_SWEEP_GROUP", "controller")  # a case column but angle
WORLD = os.environ.get("TETHER_WORLD") or shutil.which("tether-world") \
    or str(ROOT / "target" / "release" / "tether-world")

# %% Run the sweep (or only load it, when every case is already in results.csv)
subprocess.run([WORLD, "sweep", str(SWEEP), "--out", str(OUT)], check=True,
               capture_output=True, text=True)
results = pd.read_csv(OUT / "results.csv")
results["reached"] = results["outcome"] == "reached"
results[["case", "outcome", "steps", "collisions", "min_fiedler"]]

# %% The share reached per angle and per GROUP, and the mean steps of the cases that reached
share = results.pivot_table(index="angle", columns=GROUP, values="reached", aggfunc="mean")
steps = results[results["reached"]].pivot_table(index="angle", columns=GROUP, values="steps")
print(share, steps, sep="\n\n")

# %% The figure
fig, ax = plt.subplots(figsize=(5, 3.2))
share.plot.bar(ax=ax, rot=0)
ax.set_xlabel("turn angle (degrees)")
ax.set_ylabel("share of cases reached")
ax.set_ylim(0, 1.05)
ax.set_title(f"{SWEEP.stem}: {len(results)} cases")
fig.tight_layout()
FIGURE = OUT / "reached.png"
fig.savefig(FIGURE, dpi=120)
plt.close(fig)
print(f"wrote {FIGURE}")
