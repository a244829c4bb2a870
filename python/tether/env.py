"""``tether.env``: a flock as a PettingZoo ``ParallelEnv`` (Gymnasium spaces), the world
being tether's own, in-process.

The learning agents are followers (by default every follower; the leader stays tether's).
At each step every one of them gets its view as a fixed-size observation and answers an
action, its input ``u`` (m):

- observation: ``float64`` vector ``[odometry (2), K x (dx, dy, present), M x (cx, cy, r,
  present)]``, the sensed agents (``x_j - x_i``) and circles padded to K = N - 1 and M
  (``max_circles``, 16 by default) with ``present`` 0;
- action: ``Box(-b, b, (2,))`` with ``b = D_s / 2``; the world applies it as it applies any
  input (a non-finite one, or one longer than ``D_s``, is refused and recorded as a fault);
- reward (default): 1 for each sensed agent within ``D_n`` (links kept), and at the end
  +100 when the flock reached its target, -100 when it collided or disconnected;
- termination: the run's end (reached, collision, disconnected, deadlock); truncation:
  the step limit (``timeout``, ``run.max_steps``).

    from tether.env import FlockEnv
    env = FlockEnv("fig3-12", set={"run.max_steps": 100})
    obs, infos = env.reset(seed=0)
"""

import queue
import shutil
import tempfile
import threading

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

import json

from . import _native
from ._run import run as _run

_END = object()
FAILED = {"collision", "disconnected", "deadlock"}


class _Bridge:
    """A controller that hands its view to the env and waits for the env's action."""

    def __init__(self, id, env):
        self.id, self.env, self.actions = id, env, queue.Queue()

    def decide(self, view):
        if self.env._draining.is_set():
            return (0.0, 0.0)
        self.env._views.put((self.id, view))
        u = self.actions.get()
        return (0.0, 0.0) if u is None else (float(u[0]), float(u[1]))


class FlockEnv(ParallelEnv):
    metadata = {"name": "tether_flock_v0", "render_modes": []}

    def __init__(self, scenario="fig3-12", set=None, agents=None, controller="gradient",
                 max_circles=16):
        self.scenario, self.set, self.controller = scenario, dict(set or {}), controller
        overrides = [f"{k}={v}" for k, v in self.set.items()]
        b = json.loads(_native.briefing(scenario, overrides))
        self.n, p = b["agents"], b["params"]
        self.d_n = p["d_n"]
        self.ids = list(agents or range(1, self.n))
        self.possible_agents = [f"agent_{i}" for i in self.ids]
        self.agents = []
        self.k, self.m = self.n - 1, max_circles
        dim = 2 + 3 * self.k + 4 * self.m
        self._obs_space = spaces.Box(-np.inf, np.inf, (dim,), np.float64)
        bound = p["d_s"] / 2
        self._act_space = spaces.Box(-bound, bound, (2,), np.float64)
        self._thread = None
        self._draining = threading.Event()

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def _observe(self, view):
        o = np.zeros(self._obs_space.shape)
        o[:2] = view.odometry
        k = min(len(view.offsets), self.k)
        a = o[2:2 + 3 * self.k].reshape(self.k, 3)
        a[:k, :2], a[:k, 2] = view.offsets[:k], 1.0
        m = min(len(view.circles), self.m)
        c = o[2 + 3 * self.k:].reshape(self.m, 4)
        c[:m, :3], c[:m, 3] = view.circles[:m], 1.0
        return o

    def _gather(self):
        """The views of the next step, or None when the run has ended."""
        views = {}
        while len(views) < len(self.ids):
            item = self._views.get()
            if item is _END:
                return None
            views[item[0]] = item[1]
        return views

    def _start(self):
        self._draining.clear()
        self._views = queue.Queue()
        self._bridges = {i: _Bridge(i, self) for i in self.ids}
        self._out = tempfile.mkdtemp(prefix="tether-env-")
        self._result = {}

        def go():
            try:
                self._result["run"] = _run(self.scenario, set=self.set,
                                           controllers=self._bridges,
                                           controller=self.controller, out=self._out,
                                           force=True, threads=self.n)
            except Exception as e:  # the env says it at its next step
                self._result["error"] = e
            finally:
                self._views.put(_END)

        self._thread = threading.Thread(target=go, name="tether-env", daemon=True)
        self._thread.start()

    def _stop(self):
        if self._thread is None:
            return
        self._draining.set()
        for b in self._bridges.values():
            b.actions.put(None)
        self._thread.join()
        self._thread = None
        shutil.rmtree(self._out, ignore_errors=True)

    def _answer(self, views):
        obs = {f"agent_{i}": self._observe(v) for i, v in views.items()}
        rewards = {f"agent_{i}": float(np.sum(np.linalg.norm(v.offsets, axis=1) <= self.d_n))
                   for i, v in views.items()}
        self._last = obs
        return obs, rewards

    def reset(self, seed=None, options=None):
        self._stop()
        self._start()
        views = self._gather()
        if views is None:
            raise RuntimeError(f"tether.env: the run ended before its first step: "
                               f"{self._result.get('error')}")
        self.agents = list(self.possible_agents)
        obs, _ = self._answer(views)
        return obs, {a: {} for a in self.agents}

    def step(self, actions):
        for i in self.ids:
            u = actions.get(f"agent_{i}")
            self._bridges[i].actions.put(np.zeros(2) if u is None else np.asarray(u, float))
        views = self._gather()
        agents = list(self.agents)
        if views is not None:
            obs, rewards = self._answer(views)
            no = {a: False for a in agents}
            return obs, rewards, no, dict(no), {a: {} for a in agents}
        self._thread.join()
        run = self._result.get("run")
        if run is None:
            raise RuntimeError(f"tether.env: the run failed: {self._result.get('error')}")
        outcome = run.summary["outcome"]
        bonus = 100.0 if outcome == "reached" else -100.0 if outcome in FAILED else 0.0
        self.agents = []
        self._thread = None
        shutil.rmtree(self._out, ignore_errors=True)
        end = {a: outcome != "timeout" for a in agents}
        return (dict(self._last), {a: bonus for a in agents}, end,
                {a: not end[a] for a in agents}, {a: {"outcome": outcome} for a in agents})

    def close(self):
        self._stop()
