"""RefinedPolicy: any rynn-eval policy with a GeoRefiner downstream of it (the Policy contract of
rynn.eval.policies: reset, select_action, seed, num_chunks_predicted).

How the nominal chunk is formed depends on the refiner's `chunk_anchor` (rynn.refine.config):
- `start` (bases that plan a chunk: RynnPolicy, LeRobot policies with predict_action_chunk): when the queue is empty
  the base predicts a chunk from the current observation; its first K actions are refined and queued, and
  `n_action_steps` of them (default all) are executed before the next chunk.
- `end` (step-wise bases such as the experts, which give one closed-loop action per call and cannot plan ahead
  without stepping the simulator): every step the base's action joins a window of its last K actions (the first
  action repeated before the episode's start, as in training); the window is refined given the current
  observation and its last, current, step is executed. Each step is then one refined chunk. A refiner with
  `state_window` also gets the state each of those K actions was taken at (the first repeated likewise).

The base's and the refiner's seconds per chunk are kept in `latency_parts_s` (the evaluation report lists them
beside the per-chunk latency of the whole call).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rynn.constants import TASK
from rynn.refine.adapter import view_adapter
from rynn.refine.base_chunks import seed_policy
from rynn.refine.encoder import encode_text
from rynn.refine.model import Refiner, RefinerEnsemble, load_refiners, refiner_folders

BASE, REFINER = "base", "refiner"  # the names of the two latency parts


class RefinedPolicy:
    """`base` (a policy) refined by `refiner` (a Refiner or a RefinerEnsemble); see the module docstring."""

    def __init__(self, base: Any, refiner: Refiner | RefinerEnsemble, n_action_steps: int | None = None,
                 device: str | torch.device = "cpu") -> None:
        self.base, self.device = base, torch.device(device)
        self.refiner = refiner.to(self.device).eval()
        self.config = refiner.config
        k = self.config.chunk_size
        if n_action_steps is not None and not 1 <= n_action_steps <= k:
            raise ValueError(f"n_action_steps must be in [1, {k}] (the refiner's chunk size), got {n_action_steps}")
        self.n_action_steps = n_action_steps or k
        if self.config.chunk_anchor == "start" and not callable(getattr(base, "predict_action_chunk", None)):
            raise ValueError(f"the refiner refines chunks planned at their first step (chunk_anchor 'start'), but "
                             f"the base {type(base).__name__} has no predict_action_chunk(observation)")
        self.num_chunks_predicted = 0  # read by the evaluation harness (rynn.eval.policies.CHUNK_COUNTER_ATTR)
        self.reset()

    def seed(self, seed: int) -> None:
        """Seed the base, when it is seeded."""
        seed_policy(self.base, seed)

    @property
    def last_nominal(self) -> np.ndarray | None:
        """The base's newest nominal action in the window (chunk_anchor 'end'); None before the first step."""
        return self._window[-1] if getattr(self, "_window", None) else None

    @property
    def nominal_window(self) -> list[np.ndarray]:
        """The base's last K actions, oldest first, as refined at the last step (chunk_anchor 'end')."""
        return list(self._window)

    @property
    def window_states(self) -> np.ndarray | None:
        """The states of the window's steps (K, S), oldest first, with state_window; else None."""
        return np.stack(self._states) if self.config.state_window and self._states else None

    def reset(self) -> None:
        """Reset the base and forget the queue, the window and the episode's latencies."""
        self.base.reset()
        self._queue: deque[np.ndarray] = deque()
        self._window: deque[np.ndarray] = deque(maxlen=self.config.chunk_size)
        self._states: deque[np.ndarray] = deque(maxlen=self.config.chunk_size)  # the window's states (state_window)
        self.latency_parts_s: dict[str, list[float]] = {BASE: [], REFINER: []}

    def select_action(self, observation: Mapping[str, Any]) -> np.ndarray:
        """The next refined action (A,)."""
        if self.config.chunk_anchor == "start":
            if not self._queue:
                start = time.perf_counter()
                chunk = np.asarray(self.base.predict_action_chunk(observation), dtype=np.float32)
                if chunk.ndim != 2:
                    raise ValueError(f"expected the base's chunk as (K, A), got shape {chunk.shape}")
                refined = self._refine(observation, chunk[: self.config.chunk_size], start)
                self._queue.extend(refined[: self.n_action_steps])
            return self._queue.popleft()
        start = time.perf_counter()
        action = np.asarray(self.base.select_action(observation), dtype=np.float32)
        state = np.asarray(observation["state"], np.float32)[: self.config.state_dim]
        if not self._window:
            self._window.extend([action] * (self.config.chunk_size - 1))
            self._states.extend([state] * (self.config.chunk_size - 1))
        self._window.append(action)
        self._states.append(state)
        return self._refine(observation, np.stack(self._window), start, self.window_states)[-1]

    @torch.no_grad()
    def _refine(self, observation: Mapping[str, Any], chunk: np.ndarray, start: float,
                window_states: np.ndarray | None = None) -> np.ndarray:
        """Refine one nominal chunk (K, A) -> (K, A), timing the base (since `start`) and the refiner."""
        mid = time.perf_counter()
        refined = refine_chunk(self.refiner, observation, chunk, self.device, window_states)
        end = time.perf_counter()
        self.latency_parts_s[BASE].append(mid - start)
        self.latency_parts_s[REFINER].append(end - mid)
        self.num_chunks_predicted += 1
        return refined


@torch.no_grad()
def refine_chunk(refiner: Refiner | RefinerEnsemble, observation: Mapping[str, Any], chunk: np.ndarray,
                 device: torch.device | str = "cpu", window_states: np.ndarray | None = None) -> np.ndarray:
    """One observation (views (H, W, 3), `state`, `task`) and its nominal chunk (K, A) -> the refined chunk;
    `window_states` (K, S): the states the chunk's actions were taken at (a refiner with state_window needs them)."""
    c = refiner.config
    if TASK not in observation:
        raise KeyError(f"the refiner needs the instruction under {TASK!r}; got keys {sorted(observation)}")
    device = torch.device(device)
    images = view_adapter({v: np.asarray(observation[v])[None] for v in c.views if v in observation}, c, device)
    state = torch.as_tensor(np.asarray(observation["state"], np.float32)[None, : c.state_dim], device=device)
    text = torch.as_tensor(encode_text([str(observation[TASK])], c.text_len), device=device)
    nominal = torch.as_tensor(chunk[None], dtype=torch.float32, device=device)  # (1, K, A)
    window = None if window_states is None else torch.as_tensor(
        np.asarray(window_states, np.float32)[None, :, : c.state_dim], device=device)
    return refiner(images, text, nominal, state, window).refined[0].cpu().numpy()


@lru_cache(maxsize=2)
def _cached_refiner(folder: str, device: str) -> Refiner | RefinerEnsemble:
    """A refiner (or an ensemble: comma-separated folders) loaded once per process (every task's policy of a
    worker shares it)."""
    return load_refiners(folder, device)


@dataclass(frozen=True)
class RefinedPolicyFactory:
    """Picklable `factory(env) -> RefinedPolicy` over a base policy factory and a refiner folder (or several,
    comma-separated: their ensemble)."""

    base: Any  # a picklable PolicyFactory
    folder: str
    device: str = "cpu"
    n_action_steps: int | None = None

    def __call__(self, env: Any) -> RefinedPolicy:
        return RefinedPolicy(self.base(env), _cached_refiner(self.folder, self.device), self.n_action_steps,
                             self.device)

    @property
    def image_size(self) -> int | None:
        """The render size the base needs (the refiner resizes whatever it gets)."""
        return getattr(self.base, "image_size", None)

    @property
    def state_dim(self) -> int | None:
        """The state the base reads."""
        return getattr(self.base, "state_dim", None)


def refined_factory(base: Any, folder: str | Path, device: str = "cpu",
                    n_action_steps: int | None = None) -> RefinedPolicyFactory:
    """Wrap a policy factory with the refiner in `folder` (comma-separated folders: their RefinerEnsemble),
    checking the folders once here (not in every worker)."""
    refiner = load_refiners(folder)  # raises naming the folder's problem, or the members' mismatch
    if n_action_steps is not None and not 1 <= n_action_steps <= refiner.config.chunk_size:
        raise ValueError(f"n_action_steps must be in [1, {refiner.config.chunk_size}], got {n_action_steps}")
    spec = ",".join(str(f.resolve()) for f in refiner_folders(folder))
    return RefinedPolicyFactory(base, spec, device, n_action_steps)
