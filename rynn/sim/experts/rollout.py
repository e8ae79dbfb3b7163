"""Roll the scripted expert out on one init state (used by the expert tests and benchmarks/expert_table.py)."""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym

from rynn.sim.experts import make_expert
from rynn.sim.rollout import run_steps


@dataclass(frozen=True)
class ExpertEpisode:
    """Outcome of one expert episode."""

    init_state: int
    success: bool
    steps: int


def run_expert(env: gym.Env, init_state: int, seed: int = 0) -> ExpertEpisode:
    """Run the expert of `env`'s task from `init_state` until success or truncation."""
    expert = make_expert(env)
    obs, _info = env.reset(seed=seed, options={"init_state": init_state})
    expert.reset()
    outcome = run_steps(env, expert.select_action, obs)
    return ExpertEpisode(init_state, outcome.success, outcome.steps)
