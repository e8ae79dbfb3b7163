"""The 50 fixed init states of every task, regenerated deterministically from (suite, task, index).

An init state is a pose (x, y, yaw) per entity, its initial articulation and the gripper's start position.
Placements are rejection-sampled inside each entity's init region so that footprints do not overlap; the
random stream is a numpy Generator seeded from a stable hash of the suite name, the task index and the
init-state index, so every machine gets the same 50 states.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from rynn.sim.assets import OBJECT_KINDS
from rynn.sim.scene import GRIPPER_HOME
from rynn.sim.spec import TaskSpec

NUM_INIT_STATES = 50
GRIPPER_JITTER = 0.02  # the gripper start is moved by up to this much (m) per axis
_MAX_TRIES = 2000


@dataclass(frozen=True)
class InitState:
    """Entity poses (name -> (x, y, yaw)) and the gripper's start position."""

    poses: dict[str, tuple[float, float, float]]
    gripper_pos: tuple[float, float, float]

    def as_array(self) -> np.ndarray:
        """A flat float64 array of every number in the state (used for hashing and comparisons)."""
        vals = [v for name in sorted(self.poses) for v in self.poses[name]] + list(self.gripper_pos)
        return np.asarray(vals, dtype=np.float64)


def init_state(task: TaskSpec, index: int) -> InitState:
    """Init state `index` (0 <= index < NUM_INIT_STATES) of `task`."""
    if not 0 <= index < NUM_INIT_STATES:
        raise ValueError(f"init_state must be in [0, {NUM_INIT_STATES}), got {index!r}")
    rng = np.random.default_rng([zlib.crc32(task.suite.encode()), task.index, index])
    for _ in range(_MAX_TRIES):
        poses = _try_place(task, rng)
        if poses is not None:
            jitter = rng.uniform(-GRIPPER_JITTER, GRIPPER_JITTER, size=3)
            gripper = tuple(float(v) for v in np.asarray(GRIPPER_HOME) + jitter)
            return InitState(poses=poses, gripper_pos=gripper)
    raise RuntimeError(f"could not place the objects of {task.suite}/{task.name} without overlap in "
                       f"{_MAX_TRIES} tries; widen its init regions")


def _try_place(task: TaskSpec, rng: np.random.Generator) -> dict[str, tuple[float, float, float]] | None:
    """One pass over the entities in order; None as soon as one cannot be placed without overlap."""
    placed: list[tuple[float, float, float]] = []  # (x, y, footprint radius)
    poses = {}
    for e in task.entities:
        r = OBJECT_KINDS[e.kind].footprint
        for _ in range(50):
            x = rng.uniform(e.region[0], e.region[1])
            y = rng.uniform(e.region[2], e.region[3])
            if all(np.hypot(x - px, y - py) >= r + pr for px, py, pr in placed):
                break
        else:
            return None
        yaw = rng.uniform(*e.yaw)
        placed.append((x, y, r))
        poses[e.name] = (float(x), float(y), float(yaw))
    return poses
