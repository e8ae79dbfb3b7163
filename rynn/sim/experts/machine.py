"""A skill is a list of phases run in order; each phase aims at a waypoint until its exit condition holds."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from rynn.sim.experts.control import Target, action_towards, reached
from rynn.sim.world import World

MAX_PHASE_STEPS = 60  # a phase that has not finished by then is abandoned
STALL_WINDOW = 5  # a phase is also abandoned once the eef has not moved over this many steps ...
STALL_MOTION = (0.002, 0.02)  # ... by more than this many metres and radians (it is blocked)


@dataclass
class Phase:
    """One phase: `target(world)` is re-evaluated every step (closed loop); the phase ends when
    `done(world, steps_in_phase)` holds, or, with `done` None, when the target is reached. A `check` that
    fails at the phase's start sends the skill back to phase `retry_from`."""

    name: str
    target: Callable[[World], Target]
    done: Callable[[World, int], bool] | None = None
    check: Callable[[World], bool] | None = None
    retry_from: int = 0


def hold(n: int) -> Callable[[World, int], bool]:
    """Exit condition: the phase has run `n` steps (gripper closing or opening)."""
    return lambda world, steps: steps >= n


class Skill:
    """Runs its phases in order; `step` returns the next action, or None once the skill is finished."""

    def __init__(self, name: str, phases: list[Phase]):
        self.name, self.phases = name, phases
        self.index, self.steps, self.restarts = 0, 0, 0
        self.history: list[tuple[np.ndarray, np.ndarray]] = []  # eef poses since the phase began

    def _stalled(self, world: World) -> bool:
        self.history.append((world.eef_pos, world.eef_quat))
        if len(self.history) <= STALL_WINDOW:
            return False
        (p0, q0), (p1, q1) = self.history[-STALL_WINDOW - 1], self.history[-1]
        turned = 2 * np.arccos(min(1.0, abs(float(np.dot(q0, q1)))))
        return bool(np.linalg.norm(p1 - p0) < STALL_MOTION[0] and turned < STALL_MOTION[1])

    def _advance(self, world: World) -> None:
        self.index, self.steps, self.history = self.index + 1, 0, []
        if self.index < len(self.phases):
            phase = self.phases[self.index]
            if phase.check is not None and not phase.check(world):
                self.index, self.restarts = phase.retry_from, self.restarts + 1

    def step(self, world: World) -> np.ndarray | None:
        for _ in range(len(self.phases) + 1):  # skip phases that are already done at their start
            if self.index >= len(self.phases):
                return None
            phase = self.phases[self.index]
            target = phase.target(world)
            finished = (phase.done(world, self.steps) if phase.done is not None else reached(world, target))
            if finished or self.steps >= MAX_PHASE_STEPS or self._stalled(world):
                self._advance(world)
                continue
            self.steps += 1
            return action_towards(world, target)
        return None
