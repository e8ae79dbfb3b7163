"""A tiny deterministic stand-in for the suite's env, to test the evaluation harness without MuJoCo.

Behaviour by task id: 0 succeeds after `SUCCESS_STEPS` steps; 1 never succeeds (truncated at `MAX_STEPS`);
2 raises inside `step` on odd init states; 3 returns a NaN state on step 2; 4 kills its process (a segfault);
5 raises MuJoCo's bad-qacc warning counter on step 2 of even init states (a blow-up MuJoCo recovers from);
6 segfaults its process (SIGSEGV) on step 2 of odd init states and succeeds like task 0 on even ones.
`exiting_factory` builds a policy that calls sys.exit() on its second action in odd init states.
"""

from __future__ import annotations

from types import SimpleNamespace

import gymnasium as gym
import numpy as np

SUCCESS_STEPS = 5
MAX_STEPS = 8
IMAGE = 16


class FakeEnv(gym.Env):
    """Observations like the suite's: two small images and an 8-d state that integrates the actions."""

    metadata = {"render_fps": 20}

    def __init__(self, suite: str, task: int) -> None:
        self.suite, self.task = suite, task
        self.instruction = f"fake task {task}"
        self.observation_space = gym.spaces.Dict(
            {
                "agentview": gym.spaces.Box(0, 255, (IMAGE, IMAGE, 3), np.uint8),
                "wrist": gym.spaces.Box(0, 255, (IMAGE, IMAGE, 3), np.uint8),
                "state": gym.spaces.Box(-np.inf, np.inf, (8,), np.float32),
            }
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, (7,), np.float32)
        self.data = SimpleNamespace(warning=[SimpleNamespace(number=0) for _ in range(8)])  # like mujoco.MjData

    def _obs(self) -> dict:
        level = np.uint8(int(np.nan_to_num(abs(self.state[0])) * 50) % 256)
        image = np.full((IMAGE, IMAGE, 3), level, np.uint8)
        return {"agentview": image, "wrist": image.copy(), "state": self.state.copy()}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.init_state = int((options or {})["init_state"])
        self.t = 0
        self.state = self.np_random.normal(size=8).astype(np.float32)
        return self._obs(), {"is_success": False}

    def step(self, action):
        self.t += 1
        self.state[:7] += 0.1 * np.asarray(action, np.float32)
        if self.task == 2 and self.init_state % 2 == 1 and self.t == 3:
            raise RuntimeError("simulated physics blow-up")
        if self.task == 4:
            import os

            os._exit(1)
        if self.task == 6 and self.t == 2 and self.init_state % 2 == 1:
            import os
            import signal

            os.kill(os.getpid(), signal.SIGSEGV)
        if self.task == 5 and self.t == 2 and self.init_state % 2 == 0:
            self.data.warning[5].number += 1  # mjWARN_BADQACC
        if self.task == 3 and self.t == 2:
            self.state[0] = np.nan
        success = self.task in (0, 6) and self.t >= SUCCESS_STEPS
        truncated = not success and self.t >= MAX_STEPS
        return self._obs(), 0.0, success, truncated, {"is_success": success}


def make_fake_env(suite: str, task: int) -> FakeEnv:
    """Picklable env factory for the harness."""
    return FakeEnv(suite, task)


class ChunkingPolicy:
    """Emits chunks of `chunk` random actions and counts them in `num_chunks_predicted`."""

    def __init__(self, chunk: int = 3) -> None:
        self.chunk = chunk
        self.num_chunks_predicted = 0
        self.queue: list[np.ndarray] = []
        self.rng = np.random.default_rng(0)

    def seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        self.queue = []

    def select_action(self, observation):
        if not self.queue:
            self.queue = list(self.rng.uniform(-1, 1, size=(self.chunk, 7)).astype(np.float32))
            self.num_chunks_predicted += 1
        return self.queue.pop(0)


def chunking_factory(env) -> ChunkingPolicy:
    """Picklable policy factory."""
    return ChunkingPolicy()


class ExitingPolicy(ChunkingPolicy):
    """Calls sys.exit(3) on its second action when the env's init state is odd."""

    def __init__(self, env) -> None:
        super().__init__()
        self.env = env
        self.calls = 0

    def reset(self) -> None:
        super().reset()
        self.calls = 0

    def select_action(self, observation):
        self.calls += 1
        if self.calls == 2 and self.env.unwrapped.init_state % 2 == 1:
            import sys

            sys.exit(3)
        return super().select_action(observation)


def exiting_factory(env) -> ExitingPolicy:
    """Picklable policy factory."""
    return ExitingPolicy(env)
