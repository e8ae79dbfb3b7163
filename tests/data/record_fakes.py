"""A fake env and expert for recording tests that must not wait for MuJoCo."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

STEPS = 6  # task 0 succeeds after this many steps; task 1 never does (truncated)
IMAGE = 16


class FakeEnv(gym.Env):
    """Images whose brightness is the step count; the state is (step, init state, 0...)."""

    metadata = {"render_fps": 20}

    def __init__(self, suite: str, task: int) -> None:
        self.task = task
        self.instruction = f"fake instruction {task}"

    def _obs(self) -> dict:
        image = np.full((IMAGE, IMAGE, 3), self.t * 10, np.uint8)
        state = np.zeros(8, np.float32)
        state[:2] = self.t, self.init_state
        return {"agentview": image, "wrist": 255 - image, "state": state}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.init_state = 0, int(options["init_state"])
        return self._obs(), {"is_success": False}

    def step(self, action):
        self.t += 1
        success = self.task == 0 and self.t >= STEPS
        return self._obs(), 0.0, success, not success and self.t >= 2 * STEPS, {"is_success": success}


class FakeExpert:
    """Moves on even steps and holds still (a no-op after the first step) on odd ones."""

    def reset(self) -> None:
        self.t = 0

    def select_action(self, observation) -> np.ndarray:
        self.t += 1
        action = np.zeros(7, np.float32)
        action[-1] = -1.0
        if self.t % 2 == 1:
            action[0] = 0.5
        return action


def make_env(suite: str, task: int) -> FakeEnv:
    return FakeEnv(suite, task)


def make_expert(env) -> FakeExpert:
    return FakeExpert()


class CrashingExpertFactory:
    """An expert factory whose experts end the whole process (a hard crash) at episode `crash_at`."""

    def __init__(self, crash_at: int, hard: bool) -> None:
        self.crash_at, self.hard, self.episodes = crash_at, hard, 0

    def __call__(self, env) -> CrashingExpertFactory:
        return self

    def reset(self) -> None:
        self.episodes += 1
        self.expert = FakeExpert()
        self.expert.reset()

    def select_action(self, observation) -> np.ndarray:
        if self.episodes == self.crash_at:
            if self.hard:
                import os

                os._exit(3)
            raise KeyboardInterrupt("simulated Ctrl-C")
        return self.expert.select_action(observation)


def record_then_crash(out: str, crash_at: int, commit_every: int) -> None:
    """Entry point of a child process that records fake demos until it dies at episode `crash_at`."""
    from rynn.data.record import RecordConfig, record

    config = RecordConfig(suite="fake", out=out, episodes_per_task=4, image_size=IMAGE, commit_every=commit_every)
    record(config, make_env, CrashingExpertFactory(crash_at, hard=True), plan={"fake": [0]}, progress_bar=False)


def record_and_die_in_commit(out: str, commit_number: int, step: str, episodes: int, commit_every: int) -> None:
    """Entry point of a child process: record fake demos and die (os._exit(3)) at `step` of the
    `commit_number`-th commit (0-based), through rynn.data.record_progress.COMMIT_HOOK."""
    import os

    from rynn.data import record_progress
    from rynn.data.record import RecordConfig, record

    calls = {"n": 0}

    def hook(at: str) -> None:
        if at == step and calls["n"] == commit_number:
            os._exit(3)
        if at == record_progress.COMMIT_STEPS[-1]:
            calls["n"] += 1

    record_progress.COMMIT_HOOK = hook
    config = RecordConfig(suite="fake", out=out, episodes_per_task=episodes, image_size=IMAGE,
                          commit_every=commit_every)
    record(config, make_env, make_expert, plan={"fake": [0]}, progress_bar=False)
