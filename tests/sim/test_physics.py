"""Every scene steps without MuJoCo warnings; random actions never blow up or push objects through the table."""

import mujoco
import numpy as np
import pytest

import rynn.sim as rs
from rynn.sim.scene import TABLE_TOP

ALL_TASKS = [(s, t) for s in rs.list_suites() for t in range(10)]


@pytest.mark.parametrize("suite, task", ALL_TASKS)
def test_scene_steps_one_second_without_warnings(suite, task):
    env = rs.make_env(suite, task, render=False)
    env.reset(seed=0, options={"init_state": 0})
    data = env.unwrapped.data
    for _ in range(20):  # 20 control steps = 1 s
        env.step(np.zeros(7))
    assert data.warning.number.sum() == 0, {mujoco.mjtWarning(i).name: int(n)
                                            for i, n in enumerate(data.warning.number) if n}
    env.close()


@pytest.mark.parametrize("suite, task", [("spatial", 0), ("object", 0), ("goal", 0), ("long", 1)])
def test_random_actions_stay_stable(suite, task):
    env = rs.make_env(suite, task, render=False)
    env.reset(seed=0, options={"init_state": 0})
    world, rng = env.unwrapped.world, np.random.default_rng(0)
    for step in range(500):
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 7))
        if terminated or truncated:
            env.reset(seed=step, options={"init_state": step % rs.NUM_INIT_STATES})
        assert np.all(np.isfinite(world.data.qpos)) and np.all(np.isfinite(obs["state"]))
        assert world.lowest_object_z() > TABLE_TOP - 0.01, f"an object sank into the table at step {step}"
    assert world.data.warning.number.sum() == 0
    env.close()


def test_grasped_block_does_not_slip_while_carried():
    from rynn.sim.experts import make_expert

    env = rs.make_env("spatial", 0, render=False)
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    expert, world = make_expert(env), env.unwrapped.world
    offsets = []
    for _ in range(60):
        obs, _, terminated, _, _ = env.step(expert.select_action(obs))
        phase = expert.skill.phases[expert.skill.index].name if expert.skill else ""
        if phase == "carry":
            offsets.append(world.eef_pos - world.pos("red_block_a"))
        if terminated:
            break
    assert len(offsets) > 3
    assert np.ptp(np.array(offsets), axis=0).max() < 0.005  # the block moves with the gripper
    env.close()
