"""Built-in policies and the checkpoint-loader registry behind `--policy`."""

import pickle

import numpy as np
import pytest

from rynn.eval import policies
from rynn.eval.policies import (
    BuiltinPolicyFactory,
    NoopPolicy,
    RandomPolicy,
    register_policy_loader,
    resolve_policy,
)


@pytest.fixture
def no_loaders(monkeypatch):
    monkeypatch.setattr(policies, "_LOADERS", [])
    monkeypatch.setattr(policies, "BUILTIN_LOADERS", ("rynn._no_such_loader_module:loader",))


def test_random_policy_is_seeded_and_in_range():
    a, b = RandomPolicy(), RandomPolicy()
    a.seed(3)
    b.seed(3)
    xs = np.stack([a.select_action({}) for _ in range(50)])
    ys = np.stack([b.select_action({}) for _ in range(50)])
    assert xs.shape == (50, 7) and xs.dtype == np.float32
    assert np.array_equal(xs, ys) and np.all(np.abs(xs) <= 1.0)
    b.seed(4)
    assert not np.array_equal(xs[0], b.select_action({}))


def test_noop_holds_still_with_gripper_open():
    action = NoopPolicy().select_action({})
    assert np.array_equal(action, [0, 0, 0, 0, 0, 0, -1])


def test_builtin_factories_are_picklable():
    for name in ("random", "noop", "expert"):
        factory = pickle.loads(pickle.dumps(resolve_policy(name)))
        assert isinstance(factory, BuiltinPolicyFactory) and factory.name == name
    assert isinstance(resolve_policy("random")(None), RandomPolicy)


def test_unknown_policy_names_the_choices(no_loaders):
    with pytest.raises(ValueError, match=r"unknown policy 'expret'.*'expert', 'random', 'noop'"):
        resolve_policy("expret")


def test_folder_without_loader_is_a_clear_error(no_loaders, tmp_path):
    with pytest.raises(ValueError, match=r"checkpoint folder .*rynn._no_such_loader_module is not available"):
        resolve_policy(str(tmp_path))


def test_registered_loader_is_used_and_may_decline(no_loaders, tmp_path):
    seen = []

    @register_policy_loader
    def decline(path, options):
        seen.append(("decline", path, options))
        return None

    def accept(path, options):
        return BuiltinPolicyFactory("noop") if (path / "config.json").exists() else None

    register_policy_loader(accept)
    register_policy_loader(accept)  # registering twice keeps one copy
    assert policies.registered_policy_loaders() == [decline, accept]
    with pytest.raises(ValueError, match="no loader accepted it"):
        resolve_policy(str(tmp_path), {"mode": "continuous"})
    (tmp_path / "config.json").write_text("{}")
    assert resolve_policy(str(tmp_path)).name == "noop"
    assert seen[0][2] == {"mode": "continuous"}
