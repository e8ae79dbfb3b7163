"""Policies the evaluation harness can run: the contract, the built-ins, and the checkpoint-loader registry.

A policy is any object with `reset()` and `select_action(observation) -> np.ndarray (7,)`; the observation is the
env's obs dict plus `"task"` (the instruction). Two optional hooks refine what the harness measures:

- `seed(seed: int)`: called at the start of every episode with a seed derived from (run seed, suite, task,
  init state), so stochastic policies replay bit for bit whatever worker runs the episode;
- `num_chunks_predicted: int` (`CHUNK_COUNTER_ATTR`): a counter the policy increments each time it computes a new
  action chunk. The harness reads it around every `select_action` call; calls that moved it are timed as
  "per chunk" latency, all calls as "per action" latency;
- `latency_parts_s: dict[str, list[float]]` (`LATENCY_PARTS_ATTR`): seconds per chunk of named parts of the policy
  (a refined policy: "base" and "refiner"), emptied by `reset()`; the report lists each beside "per chunk".

Worker processes are spawned, so the harness takes a picklable *policy factory* `factory(env) -> policy` rather
than a policy. Checkpoint folders are turned into factories by loaders: the built-in ones (`BUILTIN_LOADERS`,
imported by name when a folder is first resolved, so that nothing registers itself at import time and the
evaluation never needs `rynn.policy` imported before it) and any a plugin adds with `register_policy_loader`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from rynn.constants import ACTION_DIM, GRIPPER, GRIPPER_OPEN

CHUNK_COUNTER_ATTR = "num_chunks_predicted"
SEED_METHOD = "seed"
LATENCY_PARTS_ATTR = "latency_parts_s"
BUILTIN_POLICIES = ("expert", "random", "noop", "noisy-expert")
# The built-in checkpoint loaders, "module:function", imported when `--policy` first names a folder. LeRobot's comes
# first: a LeRobot policy folder also holds config.json and model.safetensors, which the rynn loader would take
# for its own.
BUILTIN_LOADERS = ("rynn.integrations.lerobot.policy_loader:lerobot_loader",
                   "rynn.eval.checkpoint_policy:checkpoint_loader")



@runtime_checkable
class Policy(Protocol):
    """What the harness needs from a policy."""

    def reset(self) -> None: ...

    def select_action(self, observation: Mapping[str, Any]) -> np.ndarray: ...


PolicyFactory = Callable[[gym.Env], Policy]
PolicyLoader = Callable[[Path, Mapping[str, Any]], "PolicyFactory | None"]

_LOADERS: list[PolicyLoader] = []


class RandomPolicy:
    """Uniform actions in [-1, 1]^7 from a generator re-seeded by the harness every episode."""

    def __init__(self, seed: int = 0) -> None:
        self.seed(seed)

    def seed(self, seed: int) -> None:
        """Restart the action stream from `seed`."""
        self._rng = np.random.default_rng(seed)

    def reset(self) -> None:
        """Nothing to forget between episodes (the harness re-seeds)."""

    def select_action(self, observation: Mapping[str, Any]) -> np.ndarray:
        """A uniform random action; the observation is ignored."""
        return self._rng.uniform(-1.0, 1.0, size=ACTION_DIM).astype(np.float32)


class NoopPolicy:
    """Holds still with the gripper open: the floor any learned policy must beat."""

    def reset(self) -> None:
        """Stateless."""

    def select_action(self, observation: Mapping[str, Any]) -> np.ndarray:
        """Zero motion, gripper open."""
        action = np.zeros(ACTION_DIM, dtype=np.float32)
        action[GRIPPER] = GRIPPER_OPEN
        return action


class BuiltinPolicyFactory:
    """Picklable factory of the built-in policies `expert`, `noisy-expert` (the expert with the seeded action errors
    of rynn.refine.errors, documented in rynn.refine.noisy_expert), `random` and `noop`."""

    def __init__(self, name: str) -> None:
        if name not in BUILTIN_POLICIES:
            raise ValueError(f"unknown built-in policy {name!r}; expected one of {list(BUILTIN_POLICIES)}")
        self.name = name

    def __call__(self, env: gym.Env) -> Policy:
        if self.name == "expert":
            from rynn.sim.experts import make_expert  # the simulator is only needed for the expert

            return make_expert(env)
        if self.name == "noisy-expert":
            from rynn.refine.noisy_expert import NoisyExpert
            from rynn.sim.experts import make_expert

            return NoisyExpert(make_expert(env))
        if self.name == "random":
            return RandomPolicy()
        return NoopPolicy()

    def __repr__(self) -> str:
        return f"BuiltinPolicyFactory({self.name!r})"


def register_policy_loader(loader: PolicyLoader) -> PolicyLoader:
    """Register `loader(path, options) -> factory | None` for checkpoint folders; usable as a decorator.

    A loader returns None when the folder is not one it understands, so several can coexist; the first that
    returns a factory wins. `options` carries CLI settings such as {"mode": "continuous", "device": "cpu"}.
    The returned factory must be picklable (it is sent to spawned worker processes).
    """
    if not callable(loader):
        raise TypeError(f"expected a callable loader(path, options), got {type(loader).__name__}")
    if loader not in _LOADERS:
        _LOADERS.append(loader)
    return loader


def registered_policy_loaders() -> list[PolicyLoader]:
    """The loaders registered with `register_policy_loader`, in the order they are tried (before the built-ins)."""
    return list(_LOADERS)


def builtin_policy_loaders() -> tuple[list[PolicyLoader], list[str]]:
    """The built-in loaders that can be imported, and a note for each one whose module does not exist."""
    loaders, missing = [], []
    for spec in BUILTIN_LOADERS:
        name, _, attr = spec.partition(":")
        try:
            loaders.append(getattr(importlib.import_module(name), attr))
        except ModuleNotFoundError as exc:
            if exc.name != name:  # the module exists but one of its own imports is broken: say so loudly
                raise
            missing.append(f"{name} is not available")
    return loaders, missing


def load_checkpoint_factory(path: Path, options: Mapping[str, Any] | None = None) -> PolicyFactory:
    """A policy factory for checkpoint folder `path` from the first loader that accepts it (registered ones
    first, then the built-ins)."""
    options = dict(options or {})
    builtin, notes = builtin_policy_loaders()
    loaders = list(_LOADERS) + [fn for fn in builtin if fn not in _LOADERS]
    for loader in loaders:
        factory = loader(path, options)
        if factory is not None:
            return factory
    tried = [getattr(fn, "__qualname__", repr(fn)) for fn in loaders]
    why = f"no loader accepted it (tried {tried})" + "".join(f"; {n}" for n in notes)
    raise ValueError(
        f"cannot load a policy from checkpoint folder {str(path)!r}: {why}. Expected one of "
        f"{list(BUILTIN_POLICIES)} or a checkpoint folder understood by a built-in loader or one registered with "
        "rynn.eval.policies.register_policy_loader"
    )


def resolve_policy(spec: str, options: Mapping[str, Any] | None = None) -> PolicyFactory:
    """Turn `--policy` (a built-in name or a checkpoint folder) into a picklable policy factory."""
    if spec in BUILTIN_POLICIES:
        return BuiltinPolicyFactory(spec)
    path = Path(spec)
    if path.is_dir():
        return load_checkpoint_factory(path, options)
    raise ValueError(
        f"unknown policy {spec!r}: expected one of {list(BUILTIN_POLICIES)} or an existing checkpoint folder"
    )
