"""Perturbations: each factor changes what it names and nothing else, deterministically; the expert still solves."""

import pickle

import numpy as np
import pytest

import rynn.sim as rs
from rynn.constants import VIEWS
from rynn.eval.harness import SimEnvFactory
from rynn.sim.env import WORKSPACE
from rynn.sim.experts.rollout import run_expert
from rynn.sim.assets import OBJECT_KINDS
from rynn.sim.init_states import init_state
from rynn.sim.perturb import FACTORS, LEVELS, Perturbation, load_factor
from rynn.sim.perturb_geometry import DISTRACTOR_CLEARANCE, SIZED_KINDS, layout_keeps
from rynn.sim import predicates
from rynn.sim.scene import TABLE_TOP, build_model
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
    names = ("cam_pos", "light_diffuse", "geom_rgba", "mat_rgba", "geom_size", "geom_pos", "bvh_aabb", "body_ipos")
    fields = [getattr(model, name).copy() for name in names]
    qpos = env.unwrapped.data.qpos.copy()
    env.reset(seed=0, options={"init_state": 7})
    again = env.reset(seed=0, options={"init_state": 3})[0]
    for before, name in zip(fields, names):
        np.testing.assert_array_equal(before, getattr(model, name), err_msg=name)
    np.testing.assert_array_equal(qpos, env.unwrapped.data.qpos)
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


# --- geometry factors: distractors, layout, object_size -------------------------------------------------------
def entity_geoms(env):
    return np.flatnonzero(env.world.entity_of_geom >= 0)


def test_distractors_are_extra_bodies_that_no_task_knows():
    clean, c_obs, c_info = reset(suite="object", task=0, object_state=True, segmentation=True)
    env, obs, info = reset(suite="object", task=0, object_state=True, segmentation=True,
                           perturbation=Perturbation(("distractors",), 3, seed=1))
    assert env.model.nbody == clean.model.nbody + 9 and env.entity_names == clean.entity_names
    assert clean.model.nbody == build_model(clean.task_spec).nbody  # the clean env compiles no distractor
    np.testing.assert_array_equal(obs["state"], c_obs["state"])  # object state: the task's entities only
    assert info == c_info
    on_table = [b for slot in env.distractor_bodies for b in slot.values() if env.data.xpos[b][2] > -0.1]
    assert len(on_table) == 3
    for b in on_table:  # clear of every task object
        for name, e in zip(env.entity_names, env.task_spec.entities):
            gap = np.linalg.norm(env.data.xpos[b][:2] - env.world.pos(name)[:2])
            assert gap >= OBJECT_KINDS[e.kind].footprint + DISTRACTOR_CLEARANCE, name
    seg = obs[f"{AGENTVIEW}_segmentation"]
    assert seg.max() <= len(env.entity_names) + 1
    moved = obs[AGENTVIEW] != c_obs[AGENTVIEW]
    assert moved.any() and (seg[moved.any(-1)] == 0).mean() > 0.9  # the new pixels are id 0 (no entity)
    # the task's physics is untouched (the distractors sit clear of its objects)
    action = np.array([0.3, -0.2, -0.3, 0.0, 0.0, 0.0, -1.0])
    for _ in range(3):
        np.testing.assert_allclose(env.step(action)[0]["state"], clean.step(action)[0]["state"], atol=1e-5)


def test_layout_shifts_fixtures_and_receptacles_only():
    task = rs.load_suite("long").task(2)
    clean, c_obs, _ = reset(suite="long", task=2, render=False)
    env, obs, _ = reset(suite="long", task=2, render=False, perturbation=Perturbation(("layout",), 3, seed=0))
    lo, hi = load_factor("layout").levels[3]["xy"]
    moved = 0
    for e in task.entities:
        shift = np.abs(env.world.pos(e.name)[:2] - clean.world.pos(e.name)[:2])
        if layout_keeps(task, e.name):
            assert shift.max() < 1e-3, e.name  # manipulated objects stay (up to settling)
        elif shift.max() > 1e-3:
            moved += 1
            assert np.all(shift >= lo - 1e-3) and np.all(shift <= hi + 1e-3), (e.name, shift)
    assert moved >= 3
    np.testing.assert_array_equal(env.model.geom_size, clean.model.geom_size)
    np.testing.assert_allclose(obs["state"], c_obs["state"], atol=1e-6)  # the gripper starts where it did
    assert init_state(task, 3).as_array().tobytes() == init_state(task, 3).as_array().tobytes()


@pytest.mark.parametrize("suite, task", [("long", 1), ("long", 5), ("spatial", 0)])
def test_layout_keeps_every_block_cylinder_and_object_the_task_moves(suite, task):
    spec = rs.load_suite(suite).task(task)
    kept = {e.name for e in spec.entities if layout_keeps(spec, e.name)}
    assert {e.name for e in spec.entities if e.kind in ("block", "cylinder")} <= kept
    assert {p.args[0] for p in spec.goal if p.name in ("On", "In")} <= kept
    assert not kept & {e.name for e in spec.entities if not OBJECT_KINDS[e.kind].movable}  # fixtures always shift


def test_object_size_scales_the_objects_and_nothing_else():
    clean, c_obs, _ = reset(suite="long", task=0, render=False)
    env, obs, _ = reset(suite="long", task=0, render=False, perturbation=Perturbation(("object_size",), 3, seed=0))
    lo, hi = load_factor("object_size").levels[3]["scale"]
    geoms = entity_geoms(env)
    others = np.setdiff1d(np.arange(env.model.ngeom), geoms)
    np.testing.assert_array_equal(env.model.geom_size[others], clean.model.geom_size[others])  # table, gripper
    for name, e in zip(env.entity_names, env.task_spec.entities):
        g = env.model.body_geomadr[env.world.body[name]]
        ratio = env.model.geom_size[g][env.model.geom_size[g] > 0] / clean.model.geom_size[g][env.model.geom_size[g] > 0]
        if e.kind in SIZED_KINDS:
            assert np.allclose(ratio, ratio[0]) and 1 - hi - 1e-9 <= ratio[0] <= 1 + hi + 1e-9
            assert abs(ratio[0] - 1) >= lo - 1e-9, name
        else:
            np.testing.assert_array_equal(ratio, 1.0)
        np.testing.assert_allclose(env.world.pos(name)[:2], clean.world.pos(name)[:2], atol=2e-3)
    np.testing.assert_allclose(obs["state"], c_obs["state"], atol=1e-6)  # the gripper starts where it did


def test_predicates_judge_a_scaled_object_by_its_own_size():
    env, _, _ = reset(suite="long", task=5, init=9, render=False, perturbation=Perturbation(("object_size",), 3, seed=0))
    movable = [e for e in env.task_spec.entities if OBJECT_KINDS[e.kind].movable and e.kind in SIZED_KINDS]
    assert any(abs(env.world.scale[e.name] - 1.0) >= 0.1 for e in movable)
    for e in movable:  # every scaled object rests on the table: its scaled bottom is at the table top
        z = env.world.pos(e.name)[2]
        assert abs(predicates._bottom(env.world, e.name, z) - TABLE_TOP) < 2e-3, e.name
    clean, _, _ = reset(suite="long", task=5, init=9, render=False)
    assert set(clean.world.scale.values()) == {1.0}
    first = dict(env.world.scale)
    env.reset(seed=0, options={"init_state": 9})  # restored to 1.0, then the same episode draws the same scales
    assert env.world.scale == first
    env.reset(seed=0, options={"init_state": 3})
    assert env.world.scale != first and max(abs(s - 1.0) for s in env.world.scale.values()) <= 0.15 + 1e-9


@pytest.mark.parametrize("suite, task, factor, init", [("long", 1, "layout", 8), ("long", 5, "object_size", 9)])
def test_level_3_episodes_the_expert_once_failed(suite, task, factor, init):
    # long/1: layout moved the red block beside the turned cabinet; long/5: the clean predicate read a shrunk cylinder
    # in an enlarged bowl as out of it. Both fixed (layout keeps the blocks; predicates read world.scale).
    env = rs.make_env(suite, task, image_size=SIZE, render=False, perturbation=Perturbation((factor,), 3, seed=0))
    assert run_expert(env, init).success


def test_object_size_matches_compiling_the_scaled_body():
    """The in-place scaling gives the bounding volumes MuJoCo's compiler would (else contacts are missed)."""
    import mujoco

    env, _, _ = reset(suite="object", task=0, render=False, perturbation=Perturbation(("object_size",), 3, seed=0))
    m = env.model
    name = next(n for n, e in zip(env.entity_names, env.task_spec.entities) if e.kind == "basket")
    body = env.world.body[name]
    g0, ng = m.body_geomadr[body], m.body_geomnum[body]
    s = m.geom_size[g0, 0] / build_model(env.task_spec).geom_size[g0, 0]
    spec = mujoco.MjSpec.from_string(f"<mujoco><worldbody>{OBJECT_KINDS['basket'].build('o', (1, 1, 1))}</worldbody></mujoco>")
    for geom in spec.geoms:
        geom.size, geom.pos = np.array(geom.size) * s, np.array(geom.pos) * s
    ref = spec.compile()
    b, b0, nb = ref.body("o").id, m.body_bvhadr[body], m.body_bvhnum[body]
    np.testing.assert_allclose(m.geom_rbound[g0: g0 + ng], ref.geom_rbound[:ng], atol=1e-12)
    np.testing.assert_allclose(m.bvh_aabb[b0: b0 + nb], ref.bvh_aabb[ref.body_bvhadr[b]:][:nb], atol=1e-12)
    np.testing.assert_allclose(m.body_ipos[body], ref.body_ipos[b], atol=1e-12)


@pytest.mark.parametrize("factor", ("distractors", "layout", "object_size"))
def test_geometry_factor_is_a_function_of_the_episode(factor):
    def qpos(seed, init=3):
        env, _, _ = reset(suite="goal", task=1, init=init, render=False, perturbation=Perturbation((factor,), 3, seed))
        return env.data.qpos.copy(), env.model.geom_size.copy()

    (a, sa), (b, sb) = qpos(0), qpos(0)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(sa, sb)
    (c, sc), (d, sd) = qpos(1), qpos(0, init=4)
    assert not (np.array_equal(a, c) and np.array_equal(sa, sc))
    assert not (np.array_equal(a, d) and np.array_equal(sa, sd))


@pytest.mark.parametrize("suite, task", [("spatial", 1), ("object", 2), ("goal", 5), ("long", 3)])
def test_no_factor_at_level_3_warns_or_blows_up(suite, task):
    """250 random actions (a fresh episode at each termination) with every factor at level 3 at once."""
    env = rs.make_env(suite, task, render=False, perturbation=Perturbation("all", 3, seed=0))
    env.reset(seed=0, options={"init_state": 5})
    data, rng = env.unwrapped.data, np.random.default_rng(0)
    for step in range(250):
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 7))
        assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(obs["state"])), step
        if terminated or truncated:
            env.reset(seed=step, options={"init_state": step % rs.NUM_INIT_STATES})
    assert data.warning.number.sum() == 0, data.warning.number
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("suite, task", [(s, t) for s in rs.list_suites() for t in range(10)])
def test_every_task_under_every_factor_at_level_3_steps_without_warnings(suite, task):
    """The issue's reliability bar on every task: 250 random-action steps, all factors at level 3, two episodes."""
    env = rs.make_env(suite, task, render=False, perturbation=Perturbation("all", 3, seed=task))
    data, rng = env.unwrapped.data, np.random.default_rng(task)
    for init in (0, 7):
        env.reset(seed=init, options={"init_state": init})
        for step in range(250):
            obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 7))
            assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(obs["state"])), (init, step)
            if terminated or truncated:
                break
    assert data.warning.number.sum() == 0, data.warning.number
    env.close()
