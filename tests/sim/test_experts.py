"""The scripted expert solves init state 0 of every task (fast, no rendering); a few more states when slow."""

import numpy as np
import pytest

import rynn.sim as rs
from rynn.constants import GRIPPER, GRIPPER_OPEN
from rynn.sim.experts import make_expert
from rynn.sim.experts.rollout import run_expert

ALL_TASKS = [(s, t) for s in rs.list_suites() for t in range(10)]


@pytest.mark.parametrize("suite, task", ALL_TASKS)
def test_expert_solves_init_state_zero(suite, task):
    env = rs.make_env(suite, task, render=False)
    episode = run_expert(env, 0)
    assert episode.success, f"{suite}/{task} failed after {episode.steps} steps"
    assert episode.steps < 0.6 * env.unwrapped.max_steps  # efficient demonstrations
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("suite", rs.list_suites())
def test_expert_solves_more_init_states(suite):
    for task in range(10):
        env = rs.make_env(suite, task, render=False)
        wins = [run_expert(env, i).success for i in (11, 29, 47)]
        assert all(wins), f"{suite}/{task}: {wins}"
        env.close()


def test_expert_is_deterministic_and_moves_every_step():
    """Same init state, same actions; and no pure-wait step (the eef moves even while the fingers close)."""
    env = rs.make_env("goal", 3, render=False)

    def rollout():
        obs, _ = env.reset(seed=0, options={"init_state": 2})
        expert, actions, states = make_expert(env), [], [obs["state"]]
        for _ in range(env.unwrapped.max_steps):
            actions.append(expert.select_action(obs))
            obs, _, terminated, _, _ = env.step(actions[-1])
            states.append(obs["state"])
            if terminated:
                break
        return np.array(actions), np.array(states)

    (a, s), (b, _) = rollout(), rollout()
    np.testing.assert_array_equal(a, b)
    assert a.dtype == np.float32 and a.shape[1] == 7 and np.all(np.abs(a) <= 1.0)
    assert np.abs(a[:, :6]).max(axis=1).min() > 0.02  # every action moves the eef
    assert np.abs(np.diff(s[:, :6], axis=0)).max(axis=1).min() > 5e-4  # and the eef really moved
    env.close()


def test_the_corrective_expert_approaches_from_below_without_the_travel_height_detour():
    """make_expert(env, corrective=True), the DAgger labeller: at the start (above the travel height) it acts as the
    demos' expert; from low beside the block the demos' expert rises to its travel height first, the corrective
    one moves more sideways and only rises to its clearance above the grasp."""
    env = rs.make_env("spatial", 8, image_size=16)
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    assert np.array_equal(make_expert(env).select_action(obs), make_expert(env, corrective=True).select_action(obs))
    for _ in range(6):
        obs, *_ = env.step(np.array([0, 0, -1, 0, 0, 0, -1.0], np.float32))
    plan, corrective = make_expert(env).select_action(obs), make_expert(env, corrective=True).select_action(obs)
    assert plan[2] > corrective[2] + 0.1
    assert np.linalg.norm(corrective[:2]) > np.linalg.norm(plan[:2]) + 0.1
    env.close()


def test_the_state_labeller_solves_the_task_and_follows_the_demos_expert():
    """StateLabeller acting alone solves a spatial task; on the demos' expert's own path it gives the same gripper
    command at nearly every step and the same motion at most."""
    from rynn.sim.experts.state_labels import StateLabeller

    env = rs.make_env("spatial", 3, image_size=16)
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    labeller, terminated, steps = StateLabeller(env), False, 0
    while not terminated and steps < 120:
        obs, _, terminated, _, _ = env.step(labeller.select_action(obs))
        steps += 1
    assert terminated  # the goal holds
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    expert, same_grip, same_motion, terminated = make_expert(env), [], [], False
    while not terminated:
        a, b = expert.select_action(obs), labeller.select_action(obs)
        same_grip.append(a[GRIPPER] == b[GRIPPER])
        same_motion.append(np.abs(a[:3] - b[:3]).max() < 0.05)
        obs, _, terminated, _, _ = env.step(a)
    assert np.mean(same_grip) >= 0.9 and np.mean(same_motion) >= 0.8, (np.mean(same_grip), np.mean(same_motion))
    env.close()


def test_the_state_labeller_carries_a_block_the_driver_grasped_where_the_plan_lets_go():
    """From a state where the fingers hold the block (reached by the expert, then asked afresh, as a DAgger
    labeller is asked of a driver that grasped by itself) the plan's expert, in its approach, says open; the state
    labeller says closed and lifts."""
    from rynn.sim.experts.state_labels import StateLabeller

    env = rs.make_env("spatial", 3, image_size=16)
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    expert, world = make_expert(env), env.unwrapped.world
    obj = world.task.goal[0].args[0]
    for _ in range(100):
        obs, *_ = env.step(expert.select_action(obs))
        if world.touching_fingers(obj) == 2:
            break
    assert world.touching_fingers(obj) == 2
    fresh, state = make_expert(env).select_action(obs), StateLabeller(env).select_action(obs)
    assert fresh[GRIPPER] == GRIPPER_OPEN  # the plan starts over: open and approach
    assert state[GRIPPER] != GRIPPER_OPEN and state[2] > 0.2  # held: closed, and up
    env.close()
