"""Structured action errors: what the `noisy-expert` base makes in closed loop and what stage 2's synthetic nominal
chunks are made of (seed Method, "Full GeoRefiner Training": random errors added to expert actions).

Three kinds, all seeded by the caller's generator:
- offset: a constant bias on every motion dimension, U(-offset, offset) translation, U(-rotation_offset, ...)
  rotation (action units: 1 = 5 cm or 0.5 rad per step in the suite);
- scale: every motion dimension multiplied by one U(1 - scale, 1 + scale) factor per dimension;
- gripper shift: gripper changes moved by d in [-gripper_shift, gripper_shift] steps, d > 0 late, d < 0 early.
Plus small iid Gaussian noise (`noise`) on the motion dimensions.

An early shift can be drawn two ways (`early`), the same relative timing anchored differently:
- `gripper` (the default, as before): the motion is the expert's at the chunk's steps and the gripper is read |d|
  steps ahead of it;
- `motion`: the gripper is the expert's at the chunk's steps and the motion is read |d| steps behind it (zero
  before the episode starts), as the `noisy-expert` base makes it, since a causal base cannot read the expert's
  future. In closed loop that base's control is then |d| steps late, and its deadbeat steps overshoot. No refiner
  trained on either form has solved a held-out episode with d <= -2 (docs/RESULTS.md section 8).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rynn.constants import ACTION_DIM, GRIPPER, MOTION_DIMS

TRANSLATION, ROTATION = list(MOTION_DIMS[:3]), list(MOTION_DIMS[3:])
EARLY_FORMS = ("gripper", "motion")


@dataclass(frozen=True)
class ActionErrorConfig:
    """Magnitudes of the errors (see the module docstring)."""

    offset: float = 0.35
    rotation_offset: float = 0.1
    scale: float = 0.3
    gripper_shift: int = 3
    noise: float = 0.02
    clean_prob: float = 0.15  # stage 2 only: the share of chunks left as the expert's, so the gate learns to stay shut
    early: str = "gripper"  # stage 2 only: how an early shift is drawn, one of EARLY_FORMS (module docstring)

    def __post_init__(self) -> None:
        for name in ("offset", "rotation_offset", "scale", "noise"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"action error {name} must be >= 0, got {getattr(self, name)}")
        if self.scale >= 1:
            raise ValueError(f"action error scale must be < 1 (a factor in (0, 2)), got {self.scale}")
        if self.gripper_shift < 0:
            raise ValueError(f"action error gripper_shift must be >= 0 steps, got {self.gripper_shift}")
        if not 0 <= self.clean_prob <= 1:
            raise ValueError(f"action error clean_prob must be in [0, 1], got {self.clean_prob}")
        if self.early not in EARLY_FORMS:
            raise ValueError(f"action error early must be one of {EARLY_FORMS}, got {self.early!r}")


@dataclass(frozen=True)
class ActionErrors:
    """One draw of the errors: offset and scale per dimension (A,), and the gripper shift in steps."""

    offset: np.ndarray
    scale: np.ndarray
    shift: int

    @classmethod
    def draw(cls, config: ActionErrorConfig, rng: np.random.Generator) -> ActionErrors:
        offset, scale = np.zeros(ACTION_DIM), np.ones(ACTION_DIM)
        offset[TRANSLATION] = rng.uniform(-config.offset, config.offset, len(TRANSLATION))
        offset[ROTATION] = rng.uniform(-config.rotation_offset, config.rotation_offset, len(ROTATION))
        scale[list(MOTION_DIMS)] = rng.uniform(1 - config.scale, 1 + config.scale, len(MOTION_DIMS))
        shift = int(rng.integers(-config.gripper_shift, config.gripper_shift + 1))
        return cls(offset, scale, shift)

    def motion(self, actions: np.ndarray) -> np.ndarray:
        """Scale and offset applied to actions (..., A); the gripper column is left as it is."""
        return (actions * self.scale + self.offset).astype(np.float32)


def perturb_window(actions: np.ndarray, index: np.ndarray, errors: ActionErrors, noise: float,
                   rng: np.random.Generator, early: str = "gripper") -> np.ndarray:
    """A nominal chunk from an expert episode's actions (T, A) at steps `index` (K,): motion errors, the gripper
    read `errors.shift` steps earlier (late) or later (early), clipped to the episode, and motion noise. With
    `early='motion'` an early shift reads the motion |d| steps earlier instead, zero before the episode starts
    (the noisy-expert base's form, module docstring)."""
    if early not in EARLY_FORMS:
        raise ValueError(f"early must be one of {EARLY_FORMS}, got {early!r}")
    if errors.shift < 0 and early == "motion":
        src = index + errors.shift  # |d| steps behind
        source = np.where((src >= 0)[:, None], actions[np.clip(src, 0, len(actions) - 1)], 0.0)
        chunk = errors.motion(source)
        chunk[:, GRIPPER] = actions[index, GRIPPER]
    else:
        chunk = errors.motion(actions[index])  # (K, A)
        src = np.clip(index - errors.shift, 0, len(actions) - 1)
        chunk[:, GRIPPER] = actions[src, GRIPPER]
    chunk[:, list(MOTION_DIMS)] += rng.normal(0.0, noise, (len(index), len(MOTION_DIMS))).astype(np.float32)
    return chunk
