"""The gymnasium env: API checker, registration, observation layout, action rules, determinism, truncation."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rynn.sim as rs
from rynn.constants import ACTION_DIM, STATE_DIM, VIEWS


def test_passes_gymnasium_env_checker():
    env = gym.make("rynn/goal-v1", task=3, image_size=32)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("suite", rs.list_suites())
def test_registered_ids_build_the_named_task(suite):
    env = gym.make(rs.env_id(suite), task=2, render=False)
    assert env.unwrapped.instruction == rs.load_suite(suite).task(2).instruction
    env.close()


def test_observation_layout_with_depth_and_segmentation():
    env = rs.make_env("goal", 0, image_size=48, depth=True, segmentation=True)
    obs, info = env.reset(seed=1, options={"init_state": 4})
    assert info["is_success"] is False and info["init_state"] == 4
    for v in VIEWS:
        assert obs[v].shape == (48, 48, 3) and obs[v].dtype == np.uint8
        assert obs[f"{v}_depth"].dtype == np.float32 and 0.0 < obs[f"{v}_depth"].min() < 3.0
        seg = obs[f"{v}_segmentation"]
        assert seg.dtype == np.int32 and seg.shape == (48, 48)
    names = env.unwrapped.entity_names
    seen = set(np.unique(obs["agentview_segmentation"]))
    assert names.index("cabinet") + 1 in seen and len(names) + 1 in seen  # cabinet and gripper are visible
    assert obs["state"].shape == (STATE_DIM,) and obs["state"].dtype == np.float32
    assert env.observation_space.contains(obs)
    env.close()


def test_render_false_has_state_only():
    env = rs.make_env("spatial", 0, render=False)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"state"}
    env.close()


def test_bad_actions_raise_and_out_of_range_is_clipped():
    env = rs.make_env("spatial", 1, render=False)
    env.reset(seed=0, options={"init_state": 0})
    with pytest.raises(ValueError, match=r"shape \(7,\), got \(6,\)"):
        env.step(np.zeros(6))
    with pytest.raises(ValueError, match="finite action"):
        env.step(np.array([0, 0, np.nan, 0, 0, 0, 0]))
    big = np.array([5.0, 0, 0, 0, 0, 0, -3.0])
    one = np.clip(big, -1, 1)
    a, _ = env.reset(seed=0, options={"init_state": 0})
    s_big = env.step(big)[0]["state"]
    env.reset(seed=0, options={"init_state": 0})
    s_one = env.step(one)[0]["state"]
    np.testing.assert_array_equal(s_big, s_one)
    assert s_one[0] - a["state"][0] > 0.02  # a full +x action moves the eef several centimetres
    with pytest.raises(ValueError, match="init_state"):
        env.reset(options={"init_state": 99})
    env.close()


def test_same_seed_and_init_state_give_identical_observations():
    def rollout():
        env = rs.make_env("object", 0, image_size=32)
        obs, _ = env.reset(seed=3, options={"init_state": 5})
        rng = np.random.default_rng(0)
        frames = [obs]
        for _ in range(50):
            frames.append(env.step(rng.uniform(-1, 1, ACTION_DIM))[0])
        env.close()
        return frames

    for a, b in zip(rollout(), rollout()):
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])


def test_truncated_at_max_steps_and_success_reported_every_step():
    env = rs.make_env("spatial", 0, render=False)
    env.reset(seed=0, options={"init_state": 0})
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, info = env.step(np.array([0, 0, 0.3, 0, 0, 0, -1.0]) * (-1) ** steps)
        assert "is_success" in info and not terminated
        steps += 1
    assert steps == env.unwrapped.max_steps == 220
    env.close()


def test_render_returns_agentview():
    env = rs.make_env("spatial", 0, image_size=40, render_mode="rgb_array")
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    np.testing.assert_array_equal(env.render(), obs["agentview"])
    env.close()


def tilt(env) -> float:
    """Angle (rad) between the gripper's z axis and the world's (roll and pitch together)."""
    z = env.unwrapped.data.xmat[env.unwrapped.world.gripper].reshape(3, 3)[:, 2]
    return float(np.arccos(np.clip(z[2], -1.0, 1.0)))


def test_a_zero_rotation_action_holds_the_orientation_through_fast_moves():
    """v0 composed rotation onto the measured orientation: the soft weld lags in a fast move, so six full-speed
    sideways steps with a zero rotation action left 0.168 rad of pitch that never went away. v1 composes onto the
    commanded orientation, which a zero rotation action leaves as it is."""
    env = rs.make_env("spatial", 0, render=False)
    env.reset(seed=0, options={"init_state": 0})
    sideways = np.zeros(ACTION_DIM)
    worst = 0.0
    for t in range(100):
        sideways[0] = 1.0 if (t // 6) % 2 == 0 else -1.0  # full speed, reversing every six steps
        env.step(sideways)
        worst = max(worst, tilt(env))
    still = np.zeros(ACTION_DIM)
    for _ in range(10):
        env.step(still)
    assert tilt(env) < 0.01, (tilt(env), worst)  # no ratchet: the orientation comes back to upright
    assert worst < 0.1  # and the lag during the moves stays small
    env.close()
