"""RefinerEnsemble: several refiners' corrections averaged, within the shared bound, from comma-separated folders."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from rynn.cli.eval import main
from rynn.eval.evaluate import EvalConfig
from rynn.eval.policies import BuiltinPolicyFactory
from rynn.refine.model import Refiner, RefinerEnsemble, load_refiners
from rynn.refine.policy import RefinedPolicy, refined_factory
from rynn.sim import make_env

from .conftest import make_inputs


def _member(config, seed, scale=0.5):
    """A refiner whose residual head is re-drawn (seeded), so that members disagree."""
    torch.manual_seed(seed)
    model = Refiner(config)
    with torch.no_grad():
        for p in model.residual_head.parameters():
            p.normal_(0, scale)
    return model.eval()


def test_the_ensemble_is_the_mean_of_its_members_corrections(tiny_config):
    members = [_member(tiny_config, s) for s in (0, 1, 2)]
    inputs = make_inputs(tiny_config)
    nominal = inputs[2]
    with torch.no_grad():
        outs = [m(*inputs).refined for m in members]
        got = RefinerEnsemble(members)(*inputs)
    assert not torch.allclose(outs[0], outs[1])  # the members disagree, so the mean is not any one of them
    torch.testing.assert_close(got.refined, torch.stack(outs).mean(0))
    torch.testing.assert_close(got.refined, nominal + got.gate * got.residual)  # Eq. (4) still reads the same


def test_the_ensemble_keeps_the_bound(tiny_config):
    members = [_member(tiny_config, s, scale=50.0) for s in (0, 1)]
    for m in members:
        with torch.no_grad():
            m.gate_head[1][-1].bias.fill_(30.0)  # gates open: each member's correction reaches s
    images, text, nominal, state = make_inputs(tiny_config, scale=1e3)
    with torch.no_grad():
        out = RefinerEnsemble(members)(images, text, nominal, state)
    assert torch.all((out.refined - nominal).abs() <= torch.tensor(tiny_config.bound))


def test_members_of_different_interfaces_are_refused(tiny_config):
    other = dataclasses.replace(tiny_config, chunk_size=tiny_config.chunk_size + 1)
    with pytest.raises(ValueError, match="chunk_size"):
        RefinerEnsemble([Refiner(tiny_config), Refiner(other)])
    with pytest.raises(ValueError, match="at least 2"):
        RefinerEnsemble([Refiner(tiny_config)])
    # a training lever (the gate) is not part of the interface: members with and without it may be averaged
    RefinerEnsemble([Refiner(tiny_config), Refiner(dataclasses.replace(tiny_config, use_gate=False))])


def test_comma_separated_folders_load_as_the_ensemble(tiny_config, tmp_path):
    folders = [_member(tiny_config, s).save_pretrained(tmp_path / f"r{s}") for s in (0, 1)]
    one = load_refiners(folders[0])
    assert isinstance(one, Refiner)
    ensemble = load_refiners(f"{folders[0]}, {folders[1]}")
    assert isinstance(ensemble, RefinerEnsemble) and len(ensemble.members) == 2
    inputs = make_inputs(tiny_config)
    with torch.no_grad():
        expected = RefinerEnsemble([_member(tiny_config, s) for s in (0, 1)])(*inputs).refined
        torch.testing.assert_close(ensemble(*inputs).refined, expected)
    with pytest.raises(ValueError, match="comma-separated"):
        load_refiners(f"{folders[0]},")
    with pytest.raises(ValueError, match="not folders"):
        EvalConfig(policy="noisy-expert", out=tmp_path / "e", refiner=f"{folders[0]},{tmp_path / 'nope'}")


def test_rynn_eval_runs_an_ensemble(tiny_config, tmp_path):
    folders = [_member(tiny_config, s, scale=0.05).save_pretrained(tmp_path / f"r{s}") for s in (0, 1)]
    env = make_env("spatial", 0, image_size=32)
    factory = refined_factory(BuiltinPolicyFactory("noisy-expert"), ",".join(map(str, folders)))
    assert isinstance(factory(env).refiner, RefinerEnsemble)
    out = tmp_path / "eval"
    args = ["--policy", "noisy-expert", "--refiner", ",".join(map(str, folders)), "--suite", "spatial",
            "--tasks", "0", "--episodes", "1", "--image-size", "32", "--out", str(out), "--quiet"]
    assert main(args) == 0
    (episode,) = json.loads((out / "results.json").read_text())["episodes"]
    assert episode["steps"] > 0


def test_the_ensemble_benchmark_measures_cancelling_corrections_and_split_grippers():
    from fixtures.benchmark_scripts import load_benchmark

    bench = load_benchmark("refiner_ensemble")
    deltas = np.zeros((2, 2, 7), np.float32)  # two steps, two members
    deltas[0, :, 0] = [0.2, 0.2]  # x: the members agree
    deltas[0, :, 1] = [0.2, -0.2]  # y: they cancel
    errors = np.array([[0.4, 0.2, 0.1, 0.3], [0.2, 0.2, 0.1, 0.3]])  # nominal, ensemble, two members
    episode = {"deltas": deltas, "member_grip": np.array([[0.9, -0.9], [0.9, 0.8]]), "grip": np.array([0.0, 0.85]),
               "errors": errors, "success": False}
    stats = bench.summarise([episode])
    assert stats["shrink_xyz"][:2] == [1.0, 0.0]
    assert stats["gripper_split"] == 0.5  # the first step: one member closes, the other opens
    assert stats["gripper_mid_ensemble"] == 0.5 and stats["gripper_mid_members"] == [0.0, 0.0]
    assert stats["xyz_error"] == {"nominal": 0.3, "ensemble": 0.2, "members": [0.1, 0.3]}


def test_a_refined_policy_exposes_the_window_it_refined(tiny_config):
    env = make_env("spatial", 0, image_size=32)
    policy = RefinedPolicy(BuiltinPolicyFactory("noisy-expert")(env), Refiner(tiny_config))
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    policy.seed(0)
    policy.select_action({**obs, "task": env.unwrapped.instruction})
    window = policy.nominal_window
    assert len(window) == tiny_config.chunk_size and all(np.array_equal(w, window[-1]) for w in window)
    np.testing.assert_array_equal(window[-1], policy.last_nominal)


def test_the_ensemble_benchmark_s_members_average_to_the_executed_action(tiny_config):
    """Each member refines the very window and observation the ensemble refined: their mean is what was executed."""
    from fixtures.benchmark_scripts import load_benchmark

    bench = load_benchmark("refiner_ensemble")
    config = dataclasses.replace(tiny_config, image_size=32)
    members = [_member(config, s, scale=0.05) for s in (0, 1)]
    env = make_env("spatial", 0, image_size=32)
    policy = RefinedPolicy(BuiltinPolicyFactory("noisy-expert")(env), RefinerEnsemble(members))
    episode = bench.episode_stats(env, policy, members, init_state=0, seed=3, max_steps=4)
    assert episode["deltas"].shape == (4, 2, config.action_dim) and episode["errors"].shape == (4, 4)
    np.testing.assert_allclose(episode["member_grip"].mean(1), episode["grip"], atol=1e-6)
    assert np.abs(episode["deltas"]).max() > 0  # the members do correct
