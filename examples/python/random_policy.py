"""A random policy through the PettingZoo environment ``tether.env.FlockEnv``: every
follower answers a random input each step until the run ends; prints the outcome.

    python3 examples/python/random_policy.py
"""

from tether.env import FlockEnv


def episode(seed=0, scenario="fig3-12", max_steps=200):
    env = FlockEnv(scenario, set={"run.max_steps": max_steps})
    obs, infos = env.reset(seed=seed)
    for a in env.possible_agents:
        env.action_space(a).seed(seed + int(a.split("_")[1]))
    total, steps = 0.0, 0
    while env.agents:
        actions = {a: 0.1 * env.action_space(a).sample() for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)
        total += sum(rewards.values())
        steps += 1
    env.close()
    outcome = next(iter(infos.values()))["outcome"]
    return outcome, steps, total


if __name__ == "__main__":
    outcome, steps, total = episode()
    print(f"random policy: {outcome} after {steps} steps, return {total:.1f}")
