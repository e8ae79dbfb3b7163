"""One evaluation episode: seed, reset, roll the policy out, time it, and record how it ended.

A crash inside the episode (an exception from the policy or the simulator, a non-finite state) ends that episode
as a failure whose reason names what went wrong; it never propagates to the run.
"""

from __future__ import annotations

import hashlib
import random
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from rynn.constants import ACTION_DIM, TASK, VIEWS
from rynn.eval.results_file import EpisodeRecord
from rynn.eval.policies import CHUNK_COUNTER_ATTR, LATENCY_PARTS_ATTR, SEED_METHOD, Policy
from rynn.eval.video import write_video
from rynn.sim.rollout import (  # noqa: F401 - the failure reasons and seeds, re-exported for eval's users
    FAIL_NONFINITE,
    FAIL_TERMINATED,
    FAIL_TIMEOUT,
    FAIL_UNSTABLE,
    GOAL_INFO,
    SEED_MASK,
    episode_seed,
    exception_reason,
    physics_warnings,
    StepOutcome,
    run_steps,
)

LATENCY_DTYPE = np.float32  # per-call policy timings of an episode


@dataclass(frozen=True)
class EpisodeSpec:
    """Which episode to run: episode i of a task starts from init state i."""

    suite: str
    task: int
    init_state: int
    video_path: str | None = None


@dataclass
class EpisodeResult:
    """How one episode ended, plus the policy's call timings (kept out of the per-episode JSON)."""

    suite: str
    task: int
    init_state: int
    seed: int
    success: bool
    steps: int
    failure: str | None
    digest: str  # sha256 prefix of every action taken and the final state: equal digests = identical rollouts
    wall_time_s: float
    # how far it got: the goal's predicates (the env's reset info), the first step after which each held (0: at the
    # reset, None: never) and whether each held at the end; empty for an env that does not report them
    goal: tuple[str, ...] = ()
    goal_first_step: tuple[int | None, ...] = ()
    goal_final: tuple[bool, ...] = ()
    # float32 arrays, not lists of Python floats: the parent keeps every episode's timings for the report, and
    # a float object per call grew it by 11 KB an episode (the 2000-episode soak, docs/EVAL.md)
    action_latencies_s: np.ndarray = field(default_factory=lambda: np.zeros(0, LATENCY_DTYPE), repr=False)
    chunk_latencies_s: np.ndarray = field(default_factory=lambda: np.zeros(0, LATENCY_DTYPE), repr=False)
    # the policy's named parts per chunk (LATENCY_PARTS_ATTR), e.g. {"base": ..., "refiner": ...}
    latency_parts_s: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def record(self) -> EpisodeRecord:
        """The results.json record of this episode (timings summarised, not listed)."""
        return EpisodeRecord(self.suite, self.task, self.init_state, self.seed, self.success, self.steps,
                             self.failure, self.digest, float(np.sum(self.action_latencies_s, dtype=np.float64)),
                             self.wall_time_s, list(self.goal), list(self.goal_first_step), list(self.goal_final))


def seed_everything(seed: int, policy: Policy) -> None:
    """Seed the global RNGs a policy might draw from (random, numpy, torch if loaded) and the policy's own."""
    random.seed(seed)
    np.random.seed(seed)
    if "torch" in sys.modules:
        sys.modules["torch"].manual_seed(seed)
    seeder = getattr(policy, SEED_METHOD, None)
    if callable(seeder):
        seeder(seed)


def check_action(action: Any) -> np.ndarray:
    """The policy's action as float32 (7,), or a ValueError naming what it got instead.

    The suite's env checks actions too; checking here blames the policy, not the simulator, in the failure reason,
    and holds for any env the harness is given.
    """
    array = np.asarray(action, dtype=np.float32)
    if array.shape != (ACTION_DIM,):
        raise ValueError(f"policy returned an action of shape {array.shape}, expected ({ACTION_DIM},)")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"policy returned a non-finite action {array.tolist()}")
    return array


def video_frame(obs: dict[str, Any]) -> np.ndarray:
    """The camera views of an observation side by side, (H, V*W, 3) uint8."""
    return np.concatenate([obs[view] for view in VIEWS if view in obs], axis=1)


class _Rollout:
    """Mutable state of one running episode."""

    def __init__(self, record_video: bool) -> None:
        self.outcome = StepOutcome()  # filled by the step loop as it goes: the steps taken survive an exception
        self.success = False
        self.failure: str | None = None
        self.hasher = hashlib.sha256()
        self.frames: list[np.ndarray] | None = [] if record_video else None
        self.action_latencies: list[float] = []
        self.chunk_latencies: list[float] = []

    @property
    def steps(self) -> int:
        return self.outcome.steps

    def timed_action(self, policy: Policy, observation: dict[str, Any]) -> np.ndarray:
        """Call the policy, timing the call (as a chunk call too when the chunk counter moved)."""
        before = getattr(policy, CHUNK_COUNTER_ATTR, None)
        start = time.perf_counter()
        action = policy.select_action(observation)
        elapsed = time.perf_counter() - start
        self.action_latencies.append(elapsed)
        if before is not None and getattr(policy, CHUNK_COUNTER_ATTR) != before:
            self.chunk_latencies.append(elapsed)
        return check_action(action)

    def loop(self, env: gym.Env, policy: Policy, obs: dict[str, Any], instruction: str) -> None:
        """Step until the episode ends (rynn.sim.rollout.run_steps), filming and hashing every action."""

        def on_step(seen: dict[str, Any], action: np.ndarray) -> None:
            if self.frames is not None:
                self.frames.append(video_frame(seen))
            self.hasher.update(action.tobytes())

        outcome = run_steps(env, lambda o: self.timed_action(policy, {**o, TASK: instruction}), obs,
                            on_step=on_step, outcome=self.outcome)
        self.success, self.failure = outcome.success, outcome.failure
        if outcome.ended_by_env:
            if self.frames is not None:
                self.frames.append(video_frame(outcome.obs))  # the final frame shows how it ended
            self.hasher.update(np.asarray(outcome.obs["state"]).tobytes())


def run_episode(env: gym.Env, policy: Policy, spec: EpisodeSpec, seed: int) -> EpisodeResult:
    """Roll `policy` out in `env` from `spec.init_state`; exceptions become the episode's failure reason."""
    start = time.perf_counter()
    ep_seed = episode_seed(seed, spec.suite, spec.task, spec.init_state)
    rollout = _Rollout(record_video=spec.video_path is not None)
    goal: tuple[str, ...] = ()
    try:
        seed_everything(ep_seed, policy)
        obs, info = env.reset(seed=ep_seed, options={"init_state": spec.init_state})
        goal = tuple(str(name) for name in info.get(GOAL_INFO, ()))
        rollout.outcome.track_goal(info)  # step 0: what holds at the reset (and a record as long as the goal)
        policy.reset()
        rollout.loop(env, policy, obs, str(env.unwrapped.instruction))
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - recorded as this episode's failure (sys.exit() in a policy too)
        rollout.success, rollout.failure = False, exception_reason(exc)
    if rollout.frames:
        write_video(spec.video_path, rollout.frames, fps=int(env.metadata.get("render_fps", 20)))
    return EpisodeResult(
        suite=spec.suite,
        task=spec.task,
        init_state=spec.init_state,
        seed=ep_seed,
        success=rollout.success,
        steps=rollout.steps,
        failure=rollout.failure,
        digest=rollout.hasher.hexdigest()[:16],
        wall_time_s=time.perf_counter() - start,
        goal=goal,
        goal_first_step=tuple(rollout.outcome.goal_first_step),
        goal_final=tuple(rollout.outcome.goal_final),
        action_latencies_s=np.asarray(rollout.action_latencies, LATENCY_DTYPE),
        chunk_latencies_s=np.asarray(rollout.chunk_latencies, LATENCY_DTYPE),
        latency_parts_s=latency_parts(policy),
    )


def latency_parts(policy: Policy) -> dict[str, np.ndarray]:
    """The policy's per-chunk timings of its named parts this episode (LATENCY_PARTS_ATTR), if it keeps any."""
    parts = getattr(policy, LATENCY_PARTS_ATTR, None) or {}
    return {str(name): np.asarray(seconds, LATENCY_DTYPE) for name, seconds in parts.items()}
