"""RefinedPolicy in rynn-eval, and the noisy-expert base."""

import json

import numpy as np
import pytest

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


class _Replay:
    """An 'expert' replaying fixed actions, one a call (the noisy expert's errors act on what it says)."""

    def __init__(self, actions: np.ndarray) -> None:
        self.actions, self.t = actions, 0

    def reset(self) -> None:
        self.t = 0

    def select_action(self, observation) -> np.ndarray:
        self.t += 1
        return self.actions[self.t - 1].copy()


@pytest.mark.parametrize("shift", [-3, -1, 0, 2])
def test_synthetic_errors_of_the_motion_form_are_the_noisy_experts_windows(shift):
    """errors.early='motion' draws what the noisy-expert base executes: for an early shift the motion |d| steps
    late (zero before the start) and the gripper current; for other shifts both forms are the base's."""
    from rynn.refine.errors import ActionErrorConfig, ActionErrors, perturb_window
    from rynn.refine.noisy_expert import NoisyExpert

    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (30, 7)).astype(np.float32)
    actions[:, -1] = np.where(np.arange(30) < 12, -1.0, 1.0)  # one close at step 12
    noisy = NoisyExpert(_Replay(actions), ActionErrorConfig(noise=0.0))
    noisy.errors = ActionErrors(noisy.errors.offset, noisy.errors.scale, shift)
    executed = np.stack([noisy.select_action(None) for _ in range(30)])
    index = np.arange(10, 18)
    window = perturb_window(actions, index, noisy.errors, 0.0, rng, early="motion")
    np.testing.assert_allclose(window, executed[index], atol=1e-6)
    start = perturb_window(actions, np.zeros(8, int), noisy.errors, 0.0, rng, early="motion")
    np.testing.assert_allclose(start[-1], executed[0], atol=1e-6)  # before the start: the offset alone
    old = perturb_window(actions, index, noisy.errors, 0.0, rng, early="gripper")
    assert np.allclose(old, window) == (shift >= 0)


def test_an_unknown_early_form_is_refused():
    from rynn.refine.errors import ActionErrorConfig

    with pytest.raises(ValueError, match="early must be one of"):
        ActionErrorConfig(early="late")
