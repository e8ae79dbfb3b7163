"""RefinedPolicy in rynn-eval, and the noisy-expert base."""

import json

import numpy as np

from rynn.cli.eval import main
from rynn.eval.policies import BuiltinPolicyFactory
from rynn.refine.config import RefinerConfig
from rynn.refine.model import Refiner
from rynn.refine.policy import RefinedPolicy
from rynn.sim import make_env


def test_rynn_eval_runs_the_noisy_expert_through_a_refiner_folder(tmp_path, capsys):
    folder = Refiner(RefinerConfig(chunk_size=4, hidden=32, heads=2, region_queries=2)).save_pretrained(tmp_path / "r")
    out = tmp_path / "eval"
    args = ["--policy", "noisy-expert", "--refiner", str(folder), "--suite", "spatial", "--tasks", "0",
            "--episodes", "1", "--image-size", "32", "--out", str(out), "--quiet"]
    assert main(args) == 0
    data = json.loads((out / "results.json").read_text())
    (episode,) = data["episodes"]
    assert episode["failure"] is None or episode["failure"].startswith("timeout")
    latency = data["summary"]["latency"]
    assert latency["per_chunk_parts"]["refiner"]["n"] == latency["per_chunk"]["n"] == episode["steps"]
    assert "per chunk: refiner" in capsys.readouterr().out


def _actions(policy, env, steps, seed):
    policy.seed(seed)
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    policy.reset()
    out = []
    for _ in range(steps):
        action = policy.select_action({**obs, "task": env.unwrapped.instruction})
        out.append(action)
        obs, *_ = env.step(action)
    return np.stack(out)


def test_noisy_expert_is_seeded_and_differs_from_the_expert():
    env = make_env("spatial", 0, render=False)
    noisy, expert = BuiltinPolicyFactory("noisy-expert")(env), BuiltinPolicyFactory("expert")(env)
    a, b = _actions(noisy, env, 15, seed=3), _actions(noisy, env, 15, seed=3)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, _actions(noisy, env, 15, seed=4))
    expert_actions = []
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    expert.reset()
    for _ in range(15):
        expert_actions.append(expert.select_action(obs))
        obs, *_ = env.step(expert_actions[-1])
    assert np.abs(a - np.stack(expert_actions)).max() > 0.05


def test_an_untrained_refined_policy_acts_like_its_base():
    env = make_env("spatial", 0, image_size=32)
    refiner = Refiner(RefinerConfig(chunk_size=4, hidden=32, heads=2, region_queries=2))
    base = BuiltinPolicyFactory("noisy-expert")(env)
    refined = RefinedPolicy(BuiltinPolicyFactory("noisy-expert")(env), refiner)
    a, b = _actions(base, env, 8, seed=5), _actions(refined, env, 8, seed=5)
    assert np.abs(a - b).max() < 1e-3 and refined.num_chunks_predicted == 8
    assert np.abs(refined.last_nominal - b[-1]).max() < 1e-3  # the base's action at the last step
    refined.reset()
    assert refined.last_nominal is None
