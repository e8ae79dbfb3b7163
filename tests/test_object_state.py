"""The diagnostic object state (issue "a policy that succeeds", lever 6): every object's position appended to the
state, through the env, the recorder, the policy and the evaluation, so that a policy can be trained without
perception and evaluated on the same seams."""

import json

import numpy as np
import pytest

import rynn.sim as rs
from rynn.constants import OBS_STATE, STATE_DIM
from rynn.data.record_config import RecordConfig
from rynn.eval.episode import FAIL_TIMEOUT
from rynn.eval.evaluate import wants_object_state
from rynn.sim.spec import load_suite, object_state_dim
from rynn.testing import TinySpec, build_tiny_checkpoint


def test_the_object_state_is_the_state_then_every_entity_position():
    plain, diag = rs.make_env("spatial", 3, render=False), rs.make_env("spatial", 3, render=False, object_state=True)
    assert object_state_dim("spatial") == STATE_DIM + 3 * 5  # five entities in every spatial scene
    assert diag.observation_space["state"].shape == (object_state_dim("spatial"),)
    obs_p, _ = plain.reset(seed=0, options={"init_state": 4})
    obs_d, _ = diag.reset(seed=0, options={"init_state": 4})
    action = np.array([0.5, -0.3, -0.4, 0.0, 0.0, 0.0, -1.0])
    for _ in range(3):
        obs_p, *_ = plain.step(action)
        obs_d, *_ = diag.step(action)
    world = diag.unwrapped.world
    names = sorted(diag.unwrapped.entity_names)
    np.testing.assert_array_equal(obs_d["state"][:STATE_DIM], obs_p["state"])  # the plain state, unchanged
    np.testing.assert_allclose(obs_d["state"][STATE_DIM:].reshape(-1, 3), [world.pos(n) for n in names], atol=1e-6)
    assert diag.observation_space["state"].contains(obs_d["state"])
    plain.close()
    diag.close()


def test_object_state_is_padded_to_the_largest_scene_of_the_suite():
    suite = load_suite("long")
    slots = max(len(t.entities) for t in suite.tasks)
    small = min(suite.tasks, key=lambda t: len(t.entities))
    env = rs.make_env("long", small.index, render=False, object_state=True)
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    assert obs["state"].shape == (STATE_DIM + 3 * slots,)
    assert not obs["state"][STATE_DIM + 3 * len(small.entities):].any()  # the empty slots are zeros
    env.close()


def test_rynn_record_object_state_stores_the_longer_state(tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from rynn.cli.record import main

    out = tmp_path / "spatial_objects"
    assert main(["--suite", "spatial", "--tasks", "0", "--episodes-per-task", "1", "--image-size", "16",
                 "--object-state", "--out", str(out), "--quiet"]) == 0
    ds = LeRobotDataset("rynn/spatial", root=out)
    assert ds.features[OBS_STATE]["shape"] == (object_state_dim("spatial"),)
    assert json.loads((out / "record_progress.json").read_text())["config"]["object_state"] is True
    with pytest.raises(ValueError, match="object_state needs one suite"):
        RecordConfig(suite="all", out=tmp_path / "all", object_state=True)


def test_an_evaluation_gives_the_object_state_to_a_policy_that_reads_it():
    plan = {"spatial": [0]}
    assert not wants_object_state(None, plan, "p") and not wants_object_state(STATE_DIM, plan, "p")
    assert wants_object_state(object_state_dim("spatial"), plan, "p")
    with pytest.raises(ValueError, match="reads a 11-d state, but the suite's state is 8-d"):
        wants_object_state(11, plan, "p")
    with pytest.raises(ValueError, match="object state"):  # the suites' scenes differ in size
        wants_object_state(object_state_dim("spatial"), {"spatial": [0], "long": [0]}, "p")


@pytest.mark.slow
def test_rynn_eval_runs_a_checkpoint_that_reads_the_object_state(tmp_path):
    from rynn.cli.eval import main

    folder = build_tiny_checkpoint(tmp_path / "ckpt", TinySpec(state_dim=object_state_dim("spatial")))
    out = tmp_path / "eval"
    assert main(["--policy", str(folder), "--suite", "spatial", "--tasks", "0", "--episodes", "1",
                 "--out", str(out), "--quiet"]) == 0
    episode = json.loads((out / "results.json").read_text())["episodes"][0]
    assert episode["steps"] == 220 and episode["failure"] == FAIL_TIMEOUT  # the random model ran every step
