"""The PettingZoo environment: PettingZoo's own API test, and a random policy's episode."""

import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402

from random_policy import episode  # noqa: E402
from tether.env import FlockEnv  # noqa: E402


def test_the_flock_passes_pettingzoos_parallel_api_test():
    env = FlockEnv("fig3-12", set={"run.max_steps": 60})
    parallel_api_test(env, num_cycles=100)
    env.close()


def test_a_random_policy_plays_an_episode_to_the_runs_end():
    outcome, steps, _ = episode(seed=1, max_steps=50)
    assert outcome in {"collision", "disconnected", "deadlock", "timeout", "reached"}
    assert 1 <= steps <= 51
