"""The one env step loop: every rollout (evaluation episodes, recording, the experts' rollout, imagination's expert
episode) runs `run_steps`, and reports how it ended with the FAIL_* reasons below.

    outcome = run_steps(env, act, obs)             # act(obs) -> action (7,)
    outcome.steps, outcome.success, outcome.failure, outcome.obs
    outcome.goal_first_step, outcome.goal_final       # per goal predicate, where the env reports them

Hooks keep the callers' own work out of the loop: `execute(action)` is what the env is given (DART noise on a
recorded demo; the label stays `action`), and `on_step(obs, action)` sees each observation with the action taken
from it, before the step (video frames, recorded columns, the action digest). The loop stops at success,
termination, truncation (or `max_steps` of its own), a non-finite state, or an unstable simulation (MuJoCo resets
one that blows up, so its warning counters are the only trace). Where the env reports which of its goal's
predicates hold (`info[GOAL_HELD_INFO]`, as RynnEnv does), the outcome keeps the first step after which each held
and whether it held at the end: how far a failed two-step episode got.
"""

from __future__ import annotations

import traceback
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from rynn.constants import DEFAULT_IMAGE_SIZE

if TYPE_CHECKING:
    from rynn.sim.perturb import Perturbation

# How an episode that did not succeed ended (exceptions: `exception_reason`).
FAIL_TIMEOUT = "timeout: max_steps reached without success"
FAIL_NONFINITE = "physics: non-finite state"
FAIL_TERMINATED = "terminated without success"
FAIL_UNSTABLE = "physics: MuJoCo reported an unstable simulation (bad qpos/qvel/qacc) and reset it"
EXCEPTION_PREFIX = "exception: "
SEED_MASK = 2**31 - 1
GOAL_INFO = "goal"  # reset's info: the goal's predicates, named (str of rynn.sim.spec.Predicate), in goal order
GOAL_HELD_INFO = "goal_held"  # every step's info: which of them hold now, a tuple of bools in that order

EnvFactory = Callable[[str, int], gym.Env]


@dataclass(frozen=True)
class SimEnvFactory:
    """Picklable `factory(suite, task) -> env` over `rynn.sim.make_env` (render=False: state-only observations)."""

    image_size: int = DEFAULT_IMAGE_SIZE
    render: bool = True
    object_state: bool = False  # the diagnostic state with every object's position (rynn.sim.env.RynnEnv)
    perturbation: Perturbation | None = None  # applied at every reset (rynn.sim.perturb); a frozen dataclass pickles

    def __call__(self, suite: str, task: int) -> gym.Env:
        from rynn.sim import make_env  # imported in the worker, after MUJOCO_GL is set

        extra = {"object_state": True} if self.object_state else {}
        if self.perturbation is not None:
            extra["perturbation"] = self.perturbation
        return make_env(suite, task, image_size=self.image_size, render=self.render, **extra)


@dataclass
class StepOutcome:
    """How a step loop ended: steps taken, success, the failure reason (None on success) and the last observation."""

    steps: int = 0
    success: bool = False
    failure: str | None = None
    obs: dict[str, Any] | None = None
    goal_first_step: list[int | None] = field(default_factory=list)  # per predicate: first step it held, or None
    goal_final: list[bool] = field(default_factory=list)  # per predicate: whether it held after the last step

    def track_goal(self, info: dict[str, Any]) -> None:
        """Update the per-predicate record from a step's info (a no-op for envs that do not report it)."""
        held = info.get(GOAL_HELD_INFO)
        if held is None:
            return
        if not self.goal_first_step:
            self.goal_first_step = [None] * len(held)
        self.goal_first_step = [first if first is not None or not now else self.steps
                                for first, now in zip(self.goal_first_step, held, strict=True)]
        self.goal_final = [bool(now) for now in held]

    @property
    def ended_by_env(self) -> bool:
        """The env ended the episode (success, termination, truncation), not the state checks or `max_steps`."""
        return self.success or self.failure in (FAIL_TIMEOUT, FAIL_TERMINATED)


def episode_seed(seed: int, suite: str, task: int, init_state: int) -> int:
    """A 31-bit seed that depends only on (run seed, suite, task, init state), never on the worker."""
    sequence = np.random.SeedSequence([seed, zlib.crc32(suite.encode()), task, init_state])
    return int(sequence.generate_state(1)[0]) & SEED_MASK


def exception_reason(exc: BaseException) -> str:
    """'exception: Type: message (at file:line in function)' from the innermost frame of the traceback."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {frames[-1].filename}:{frames[-1].lineno} in {frames[-1].name})" if frames else ""
    return f"{EXCEPTION_PREFIX}{type(exc).__name__}: {exc}{where}"


def is_exception(failure: str | None) -> bool:
    """Whether a failure reason is a crash (`exception_reason`), not one of the FAIL_* endings."""
    return bool(failure) and failure.startswith(EXCEPTION_PREFIX)


def physics_warnings(env: gym.Env) -> np.ndarray | None:
    """Counts of MuJoCo's instability warnings (bad qpos / qvel / qacc) of a MuJoCo env; None for other envs."""
    warnings = getattr(getattr(env.unwrapped, "data", None), "warning", None)
    if warnings is None:
        return None
    import mujoco  # only for envs that carry MuJoCo data

    kinds = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)
    return np.array([warnings[int(kind)].number for kind in kinds])


def run_steps(env: gym.Env, act: Callable[[dict[str, Any]], np.ndarray], obs: dict[str, Any], *,
              execute: Callable[[np.ndarray], np.ndarray] | None = None,
              on_step: Callable[[dict[str, Any], np.ndarray], None] | None = None,
              max_steps: int | None = None, outcome: StepOutcome | None = None) -> StepOutcome:
    """Step `env` from `obs` with `act` until the episode ends (module docstring). An exception propagates; an
    `outcome` given by the caller is filled in place, so it then still holds the steps taken."""
    out = outcome if outcome is not None else StepOutcome()
    out.obs = obs
    baseline = physics_warnings(env)
    while max_steps is None or out.steps < max_steps:
        action = act(obs)
        if on_step is not None:
            on_step(obs, action)
        obs, _reward, terminated, truncated, info = env.step(action if execute is None else execute(action))
        out.steps, out.obs = out.steps + 1, obs
        out.track_goal(info)
        if not np.all(np.isfinite(np.asarray(obs["state"]))):
            out.failure = FAIL_NONFINITE
            return out
        if baseline is not None and np.any(physics_warnings(env) > baseline):
            out.failure = FAIL_UNSTABLE
            return out
        if terminated or truncated or info.get("is_success", False):
            out.success = bool(info.get("is_success", False))
            if not out.success:
                out.failure = FAIL_TIMEOUT if truncated else FAIL_TERMINATED
            return out
    return out
