"""`noisy-expert`: the scripted expert with seeded, structured action errors (rynn.refine.errors), a base that is
wrong locally but right in intent, the case GeoRefiner targets.

Every episode (`seed(seed)`, called by the harness) draws one ActionErrors: a constant offset and a scale error
on the motion dimensions, and a gripper shift d. d > 0 (late): the gripper command is the expert's of d steps
ago. d < 0 (early): the motion commands are the expert's of |d| steps ago while the gripper is current, so the
gripper changes |d| steps ahead of the motion it belongs with (a causal policy cannot read the expert's future).
The expert stays closed-loop: it reacts to where the erroneous actions took the arm.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from rynn.constants import GRIPPER, GRIPPER_OPEN
from rynn.refine.errors import ActionErrorConfig, ActionErrors

DEFAULT_SEED = 0


class NoisyExpert:
    """Wraps an expert policy (`select_action(obs)`, `reset()`) with per-episode seeded ActionErrors."""

    def __init__(self, expert: Any, config: ActionErrorConfig | None = None, seed: int = DEFAULT_SEED) -> None:
        self.expert = expert
        self.config = config or ActionErrorConfig()
        self.seed(seed)
        self.reset()

    def seed(self, seed: int) -> None:
        """Draw this episode's errors (and the noise stream) from `seed`."""
        self._rng = np.random.default_rng(int(seed))
        self.errors = ActionErrors.draw(self.config, self._rng)

    def reset(self) -> None:
        """Restart the expert and empty the delay line."""
        self.expert.reset()
        self._delayed: deque[np.ndarray] = deque()

    def select_action(self, observation: Any) -> np.ndarray:
        """The expert's action with this episode's errors."""
        action = np.asarray(self.expert.select_action(observation), dtype=np.float32).copy()
        d = self.errors.shift
        self._delayed.append(action.copy())
        if len(self._delayed) > abs(d) + 1:
            self._delayed.popleft()
        old = self._delayed[0] if len(self._delayed) == abs(d) + 1 else None  # the action |d| steps ago
        out = self.errors.motion(action)
        if d > 0:
            out[GRIPPER] = old[GRIPPER] if old is not None else GRIPPER_OPEN
        elif d < 0:
            out = self.errors.motion(old if old is not None else np.zeros_like(action))
            out[GRIPPER] = action[GRIPPER]
        motion = np.arange(len(out)) != GRIPPER
        out[motion] += self._rng.normal(0.0, self.config.noise, int(motion.sum()))
        return out.astype(np.float32)
