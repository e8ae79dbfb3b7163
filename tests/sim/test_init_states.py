"""Init states: deterministic, pinned against drift, inside their regions and without overlaps."""

import hashlib

import numpy as np
import pytest

import rynn.sim as rs
from rynn.sim.assets import OBJECT_KINDS
from rynn.sim.init_states import init_state

# sha256 of rounded init states; a change in the sampler or a suite file's regions changes these on purpose only.
# (v1 moved the gripper's start to the far side of the table; the object poses are those of v0.)
PINNED = {
    ("spatial", 0, 0): "918d6f6dc7ede01a",
    ("object", 3, 7): "34bd3ed6abf4d2df",
    ("long", 9, 49): "7b177f7eca4f8833",
}


def _digest(suite: str, task: int, index: int) -> str:
    state = init_state(rs.load_suite(suite).task(task), index)
    return hashlib.sha256(np.round(state.as_array(), 6).tobytes()).hexdigest()[:16]


@pytest.mark.parametrize("key", sorted(PINNED))
def test_init_states_are_pinned(key):
    assert _digest(*key) == PINNED[key]


def test_init_states_differ_and_repeat():
    task = rs.load_suite("spatial").task(0)
    a, b = init_state(task, 0).as_array(), init_state(task, 1).as_array()
    assert not np.allclose(a, b)
    np.testing.assert_array_equal(a, init_state(task, 0).as_array())


@pytest.mark.parametrize("suite", rs.list_suites())
def test_placements_inside_regions_without_overlap(suite):
    for task in rs.load_suite(suite).tasks:
        for index in (0, 17, rs.NUM_INIT_STATES - 1):
            poses = init_state(task, index).poses
            for e in task.entities:
                x, y, yaw = poses[e.name]
                assert e.region[0] <= x <= e.region[1] and e.region[2] <= y <= e.region[3]
                assert e.yaw[0] <= yaw <= e.yaw[1]
            for i, e in enumerate(task.entities):
                for f in task.entities[i + 1:]:
                    d = np.hypot(poses[e.name][0] - poses[f.name][0], poses[e.name][1] - poses[f.name][1])
                    assert d >= OBJECT_KINDS[e.kind].footprint + OBJECT_KINDS[f.kind].footprint - 1e-9, (task.name, e.name, f.name)


def test_init_state_index_out_of_range():
    with pytest.raises(ValueError, match=r"init_state must be in \[0, 50\), got 50"):
        init_state(rs.load_suite("goal").task(0), 50)
