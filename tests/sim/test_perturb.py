"""Perturbations: each factor changes what it names and nothing else, deterministically; the expert still solves."""

import pickle

import numpy as np
import pytest

import rynn.sim as rs
from rynn.constants import VIEWS
from rynn.eval.harness import SimEnvFactory
from rynn.sim.env import WORKSPACE
from rynn.sim.experts.rollout import run_expert
from rynn.sim.perturb import FACTORS, LEVELS, Perturbation, load_factor
from rynn.sim.spec import SuiteError, parse_suite

AGENTVIEW, WRIST = VIEWS
VISUAL = ("camera", "light", "table", "object_color", "sensor_noise")
SIZE = 48


def reset(suite="spatial", task=0, init=3, perturbation=None, **kwargs):
    env = rs.make_env(suite, task, image_size=SIZE, perturbation=perturbation, **kwargs)
    obs, info = env.reset(seed=0, options={"init_state": init})
    return env.unwrapped, obs, info


def object_positions(env):
    return np.array([env.world.pos(n) for n in env.entity_names])


def pixel_change(a, b):
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())


def test_every_factor_has_its_data():
    for factor in FACTORS:
        data = load_factor(factor)
        assert data.description and sorted(data.levels) == list(LEVELS)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"factors": ("camra",)}, r"unknown perturbation factor\(s\) \['camra'\]; valid factors: \['camera', 'light'"),
    ({"factors": "camera", "level": 4}, r"level must be an int in 0..3 \(0 = clean\), got 4"),
    ({"factors": "camera", "level": -1}, "got -1"),
    ({"factors": ()}, "valid factors"),
])
def test_bad_factor_or_level_is_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Perturbation(**kwargs)


def test_all_and_comma_lists_parse():
    assert Perturbation("all").factors == FACTORS
    assert Perturbation("camera, light").factors == ("camera", "light")
    with pytest.raises(ValueError, match="must be a rynn.sim.perturb.Perturbation"):
        rs.make_env("spatial", 0, render=False, perturbation="camera")


@pytest.mark.parametrize("factor", VISUAL)
def test_visual_factor_changes_pixels_only(factor):
    clean, c_obs, c_info = reset(depth=True, segmentation=True)
    env, obs, info = reset(perturbation=Perturbation((factor,), 3, seed=1), depth=True, segmentation=True)
    assert pixel_change(obs[AGENTVIEW], c_obs[AGENTVIEW]) > 0.5
    np.testing.assert_array_equal(obs["state"], c_obs["state"])
    np.testing.assert_array_equal(object_positions(env), object_positions(clean))
    assert env.instruction == clean.instruction == info["task"] == c_info["task"]
    if factor == "camera":  # only the agentview moves
        np.testing.assert_array_equal(obs[WRIST], c_obs[WRIST])
    else:  # nothing moved: depth and segmentation are exact
        for key in (f"{AGENTVIEW}_depth", f"{AGENTVIEW}_segmentation"):
            np.testing.assert_array_equal(obs[key], c_obs[key])
    action = np.array([0.5, -0.3, 0.2, 0.0, 0.0, 0.1, 1.0])
    for _ in range(3):  # and the physics is untouched
        np.testing.assert_array_equal(env.step(action)[0]["state"], clean.step(action)[0]["state"])


@pytest.mark.parametrize("level", LEVELS)
def test_language_changes_only_the_instruction(level):
    clean, c_obs, _ = reset(suite="goal", task=4)
    env, obs, info = reset(suite="goal", task=4, perturbation=Perturbation(("language",), level))
    assert env.instruction == info["task"] == env.task_spec.paraphrases[level - 1] != clean.instruction
    for key in c_obs:
        np.testing.assert_array_equal(obs[key], c_obs[key])


def test_every_task_has_paraphrases_for_every_level():
    for suite in rs.list_suites():
        for task in rs.load_suite(suite).tasks:
            assert len(set(task.paraphrases)) >= len(LEVELS) and task.instruction not in task.paraphrases


@pytest.mark.parametrize("paraphrases", [["do it", "do that"], ["do that", "do that"], "do that", [""]])
def test_bad_paraphrases_are_rejected(paraphrases):
    raw = {"name": "t", "max_steps": 10, "scenes": {"s": {"a": {"kind": "block", "pos": [0.0, 0.0]},
                                                         "p": {"kind": "plate", "pos": [0.2, 0.0]}}},
           "tasks": [{"name": "x", "instruction": "do it", "scene": "s", "goal": ["On(a, p)"],
                      "paraphrases": paraphrases}]}
    with pytest.raises(SuiteError, match="paraphrases must"):
        parse_suite(raw)


def test_spatial_paraphrases_keep_the_relation():
    """The spatial referent is picked by the relation words, so every paraphrase keeps them."""
    relations = [("between",), ("next to", "beside", "right by"), ("left",), ("in front of",), ("front",),
                 ("behind",), ("green cylinder",), ("right edge",), ("back",), ("right of",)]
    for task, words in zip(rs.load_suite("spatial").tasks, relations, strict=True):
        assert words[0] in task.instruction
        for text in task.paraphrases:
            assert any(w in text for w in words) and "red" in text and "plate" in text, (task.name, text)


def test_robot_init_moves_the_gripper_not_the_objects():
    clean, c_obs, _ = reset(render=False)
    env, obs, info = reset(render=False, perturbation=Perturbation(("robot_init",), 3, seed=4))
    assert np.linalg.norm(obs["state"][:3] - c_obs["state"][:3]) > 0.04
    assert np.all(obs["state"][:3] >= WORKSPACE[0] - 0.01) and np.all(obs["state"][:3] <= WORKSPACE[1] + 0.01)
    np.testing.assert_allclose(object_positions(env), object_positions(clean), atol=1e-9)
    assert info["task"] == clean.instruction


def test_same_seed_same_perturbation_other_seed_or_episode_differs():
    def frame(seed, init=3):
        return reset(init=init, perturbation=Perturbation(("camera", "light", "sensor_noise"), 2, seed))[1][AGENTVIEW]

    a, b = frame(0), frame(0)
    np.testing.assert_array_equal(a, b)
    assert pixel_change(frame(1), a) > 0.5
    assert pixel_change(frame(0, init=4), reset(init=4)[1][AGENTVIEW]) > 0.5


def test_clean_values_are_restored_between_episodes():
    """The env is reused across episodes: a perturbation must not build on the previous episode's."""
    env = rs.make_env("spatial", 0, image_size=SIZE, perturbation=Perturbation("all", 3, seed=2))
    first = env.reset(seed=0, options={"init_state": 3})[0]
    model = env.unwrapped.model
    fields = [model.cam_pos.copy(), model.light_diffuse.copy(), model.geom_rgba.copy(), model.mat_rgba.copy()]
    env.reset(seed=0, options={"init_state": 7})
    again = env.reset(seed=0, options={"init_state": 3})[0]
    for before, now in zip(fields, [model.cam_pos, model.light_diffuse, model.geom_rgba, model.mat_rgba]):
        np.testing.assert_array_equal(before, now)
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])


def test_no_perturbation_and_level_zero_are_the_clean_env():
    _, c_obs, c_info = reset()
    for perturbation in (None, Perturbation("all", 0)):
        _, obs, info = reset(perturbation=perturbation)
        assert info == c_info
        for key in c_obs:
            np.testing.assert_array_equal(obs[key], c_obs[key])


def test_perturbation_reaches_spawned_workers():
    factory = SimEnvFactory(32, render=False, perturbation=Perturbation(("robot_init",), 2, seed=5))
    clone = pickle.loads(pickle.dumps(factory))
    assert clone == factory and clone("spatial", 0).unwrapped.perturbation == factory.perturbation


@pytest.mark.parametrize("factor", FACTORS)
def test_expert_solves_under_every_factor_at_level_3(factor):
    for suite, task in (("spatial", 0), ("goal", 0)):
        env = rs.make_env(suite, task, render=False, perturbation=Perturbation((factor,), 3, seed=0))
        wins = [run_expert(env, i).success for i in (0, 1)]
        assert all(wins), f"{factor}: {suite}/{task} {wins}"
        env.close()
