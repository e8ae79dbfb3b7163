"""Goal predicates on constructed states: objects posed by hand, articulations set directly."""

import mujoco
import pytest

import rynn.sim as rs
from rynn.sim import predicates as P
from rynn.sim.assets import DRAWER_TRAVEL


@pytest.fixture
def kitchen():
    """The goal suite's scene (cabinet, stove, plate, bowl, block, cylinder, mat) at init state 0."""
    env = rs.make_env("goal", 0, render=False)
    env.reset(seed=0, options={"init_state": 0})
    yield env.unwrapped.world
    env.close()


def _place(world, name, xyz, settle=True):
    m, d = world.model, world.data
    adr = m.jnt_qposadr[m.body_jntadr[world.body[name]]]
    d.qpos[adr: adr + 3] = xyz
    d.qpos[adr + 3: adr + 7] = (1, 0, 0, 0)
    d.qvel[m.jnt_dofadr[m.body_jntadr[world.body[name]]]: m.jnt_dofadr[m.body_jntadr[world.body[name]]] + 6] = 0
    mujoco.mj_forward(m, d)
    if settle:
        mujoco.mj_step(m, d, nstep=100)


def test_on_plate_true_only_when_resting_on_it(kitchen):
    plate = kitchen.pos("plate")
    _place(kitchen, "red_block", plate + [0.02, 0.0, 0.012 + 0.02 + 0.002])
    assert P.on(kitchen, "red_block", "plate")
    _place(kitchen, "red_block", plate + [0.02, 0.0, 0.15], settle=False)  # hovering above it
    assert not P.on(kitchen, "red_block", "plate")
    _place(kitchen, "red_block", plate + [0.12, 0.0, 0.02])  # beside it on the table
    assert not P.on(kitchen, "red_block", "plate")


def test_moving_object_is_not_on(kitchen):
    plate = kitchen.pos("plate")
    _place(kitchen, "red_block", plate + [0.0, 0.0, 0.032])
    assert P.on(kitchen, "red_block", "plate")
    kitchen.data.qvel[kitchen.model.jnt_dofadr[kitchen.model.body_jntadr[kitchen.body["red_block"]]]] = 0.5
    mujoco.mj_forward(kitchen.model, kitchen.data)
    assert not P.on(kitchen, "red_block", "plate")


def test_in_bowl_and_not_in_when_outside(kitchen):
    bowl = kitchen.pos("bowl")
    _place(kitchen, "red_block", bowl + [0.0, 0.0, 0.03])
    assert P.inside(kitchen, "red_block", "bowl")
    _place(kitchen, "red_block", bowl + [0.1, 0.0, 0.02])
    assert not P.inside(kitchen, "red_block", "bowl")


def test_drawer_open_close_and_in_drawer(kitchen):
    slide = kitchen.joint["cabinet"]
    assert P.is_closed(kitchen, "cabinet") and not P.is_open(kitchen, "cabinet")
    kitchen.data.qpos[slide] = 0.9 * DRAWER_TRAVEL
    mujoco.mj_forward(kitchen.model, kitchen.data)
    assert P.is_open(kitchen, "cabinet") and not P.is_closed(kitchen, "cabinet")
    inside = kitchen.to_world("cabinet", [0.0, -0.03, 0.04], "/drawer")
    _place(kitchen, "red_block", inside)
    assert P.inside(kitchen, "red_block", "cabinet")
    top = kitchen.to_world("cabinet", [0.0, 0.0, 0.14 + 0.021])
    _place(kitchen, "red_block", top)
    assert P.on(kitchen, "red_block", "cabinet") and not P.inside(kitchen, "red_block", "cabinet")


def test_stove_turns_on_past_the_threshold(kitchen):
    hinge = kitchen.joint["stove"]
    assert not P.turned_on(kitchen, "stove")
    kitchen.data.qpos[hinge] = P.KNOB_ON + 0.05
    mujoco.mj_forward(kitchen.model, kitchen.data)
    assert P.turned_on(kitchen, "stove")


def test_goal_conjunction_and_held_object(kitchen):
    task = rs.load_suite("goal").task("block_on_plate")
    plate = kitchen.pos("plate")
    _place(kitchen, "red_block", plate + [0.0, 0.0, 0.032])
    assert P.goal_held(kitchen, task.goal) == (True,)
    # Close the fingers on the block where it lies: a held block is not "on" anything.
    m, d = kitchen.model, kitchen.data
    gadr = m.jnt_qposadr[m.body_jntadr[kitchen.gripper]]
    d.qpos[gadr: gadr + 3] = kitchen.pos("red_block")
    d.mocap_pos[kitchen.mocap_target] = kitchen.pos("red_block")
    d.ctrl[:] = 0.0
    mujoco.mj_step(m, d, nstep=150)
    assert kitchen.touching_fingers("red_block") == 2
    assert P.goal_held(kitchen, task.goal) == (False,)
