"""Observations seen by the policy and the world model: the suite's dicts or LeRobot-style batches, validated.

Accepted keys, per camera view `v`: `v` (the suite's dict) or `observation.images.v` (LeRobot); the state as
`state` or `observation.state`; the instruction as `task`. Images are uint8 (H, W, 3) / (B, H, W, 3), or float
(3, H, W) / (B, 3, H, W) in [0, 1] as LeRobot's datasets return them; numpy arrays or torch tensors. A leading batch
dimension means several environments at once. Errors name the key and what was expected.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from rynn.constants import OBS_STATE, TASK, image_key

SUITE_STATE_KEY = "state"
_IMAGE_EXPECTED = "uint8 (H, W, 3) / (B, H, W, 3), or float (3, H, W) / (B, 3, H, W) in [0, 1]"


class ObservationError(ValueError):
    """An observation is missing a key or holds a value of the wrong shape, dtype or range."""


@dataclass
class Observation:
    """A validated observation of B environments."""

    images: dict[str, np.ndarray]  # view -> (B, H, W, 3) uint8
    state: np.ndarray | None  # (B, state_dim) float32
    tasks: list[str]  # (B,)
    batched: bool  # whether the caller passed a leading batch dimension

    @property
    def batch_size(self) -> int:
        return len(self.tasks)


def _lookup(obs: Mapping[str, Any], keys: Sequence[str], what: str) -> tuple[str, Any]:
    for key in keys:
        if key in obs:
            return key, obs[key]
    raise ObservationError(f"observation is missing {what}: expected key {' or '.join(map(repr, keys))}; "
                           f"got keys {sorted(map(str, obs))}")


def _to_numpy(value: Any) -> np.ndarray:
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().numpy()
    return np.asarray(value)


def image_batch(key: str, value: Any) -> tuple[np.ndarray, bool]:
    """One view's image(s) -> (uint8 (B, H, W, 3), batched)."""
    arr = _to_numpy(value)
    batched = arr.ndim == 4
    if arr.ndim == 3:
        arr = arr[None]
    if arr.ndim == 4 and arr.dtype == np.uint8 and arr.shape[-1] == 3:
        return np.ascontiguousarray(arr), batched
    if arr.ndim == 4 and np.issubdtype(arr.dtype, np.floating) and arr.shape[1] == 3:
        if not np.all(np.isfinite(arr)) or arr.min() < 0.0 or arr.max() > 1.0:
            raise ObservationError(f"observation[{key!r}]: float images must be finite and in [0, 1], got values in "
                                   f"[{np.nanmin(arr):.3g}, {np.nanmax(arr):.3g}]")
        hwc = (arr.transpose(0, 2, 3, 1) * 255.0).round().astype(np.uint8)  # (B, H, W, 3)
        return np.ascontiguousarray(hwc), batched
    raise ObservationError(f"observation[{key!r}]: expected image {_IMAGE_EXPECTED}, got {arr.shape} {arr.dtype}")


def state_batch(key: str, value: Any, dim: int, batch: int) -> np.ndarray:
    """The state(s) -> finite float32 (B, dim)."""
    arr = _to_numpy(value)
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ObservationError(f"observation[{key!r}]: expected a float state of shape ({dim},) or ({batch}, {dim}), "
                               f"got dtype {arr.dtype}")
    arr = arr.astype(np.float32).reshape((1, -1) if arr.ndim == 1 else arr.shape)
    if arr.shape != (batch, dim):
        raise ObservationError(f"observation[{key!r}]: expected state of shape ({dim},) or ({batch}, {dim}), got "
                               f"{_to_numpy(value).shape}")
    if not np.all(np.isfinite(arr)):
        raise ObservationError(f"observation[{key!r}]: expected a finite state, got {arr.tolist()}")
    return arr


def task_batch(value: Any, batch: int) -> list[str]:
    """The instruction(s) -> a list of B strings (one string is shared by every environment)."""
    tasks = [value] * batch if isinstance(value, str) else list(value) if isinstance(value, (list, tuple)) else None
    if tasks is None or len(tasks) != batch or not all(isinstance(t, str) for t in tasks):
        raise ObservationError(f"observation[{TASK!r}]: expected an instruction str or a list of {batch} str, got "
                               f"{type(value).__name__} {value!r:.80}")
    return tasks


def parse_observation(obs: Mapping[str, Any], views: Sequence[str], state_dim: int | None) -> Observation:
    """Validate `obs` and return its images for `views`, its state (when state_dim is given) and its task(s)."""
    if not isinstance(obs, Mapping):
        raise ObservationError(f"expected an observation dict, got {type(obs).__name__}")
    images, flags = {}, set()
    for view in views:
        key, value = _lookup(obs, (view, image_key(view)), f"the {view!r} camera image")
        images[view], batched = image_batch(key, value)
        flags.add((batched, images[view].shape[0]))
    if len(flags) != 1:
        raise ObservationError(f"observation images disagree on the batch dimension: "
                               f"{ {v: images[v].shape for v in views} }")
    batched, b = flags.pop()
    state = None
    if state_dim is not None:
        key, value = _lookup(obs, (SUITE_STATE_KEY, OBS_STATE), "the proprioceptive state")
        state = state_batch(key, value, state_dim, b)
    _, task = _lookup(obs, (TASK,), "the instruction")
    return Observation(images, state, task_batch(task, b), batched)
