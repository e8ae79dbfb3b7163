"""The refiner's state window (model.state_window): each nominal action's state joins the action encoder as its
difference from the current state. The batch carries the recorded states of the window, the policy the states it
saw, a refiner without the window ignores them, and a stage-2 recipe may add it over a stage-1 refiner."""

import numpy as np
import pytest
import torch

from rynn.config import ConfigError
from rynn.constants import ACTION_DIM, STATE_DIM
from rynn.refine.config import RefinerConfig
from rynn.refine.data import RefinerData
from rynn.refine.errors import ActionErrorConfig
from rynn.refine.model import Refiner, RefinerEnsemble
from rynn.refine.policy import RefinedPolicy

from .conftest import make_inputs
from .test_base_chunks import LENGTHS, write_data


def _windowed(config):
    return RefinerConfig(**{**config.to_dict(), "state_window": True})


def _open(model):
    """Non-zero residual weights, so the output reads its inputs (at init the residual head is zero)."""
    torch.manual_seed(3)
    for p in model.residual_head.parameters():
        torch.nn.init.normal_(p, std=0.5)
    return model.eval()


def test_the_batch_carries_the_recorded_states_of_the_window_and_draws_as_before(tmp_path, tiny_config):
    path = write_data(tmp_path / "data.npz")
    plain = RefinerData(path, tiny_config).chunk_batch(np.random.default_rng(4), 16, ActionErrorConfig())
    batch = RefinerData(path, _windowed(tiny_config)).chunk_batch(np.random.default_rng(4), 16, ActionErrorConfig())
    for key in ("expert", "nominal", "state"):
        np.testing.assert_array_equal(batch[key], plain[key])
    assert "window_states" not in plain and batch["window_states"].shape == (16, tiny_config.chunk_size, STATE_DIM)
    np.testing.assert_array_equal(batch["window_states"][:, -1], batch["state"])  # the window ends at the anchor
    steps = batch["window_states"][..., 0].astype(int)  # state[0] is the global step index
    starts = np.cumsum((0,) + LENGTHS[:-1])
    for row in steps:
        e = int(np.searchsorted(starts, row[-1], side="right") - 1)
        want = starts[e] + np.clip(row[-1] - starts[e] - np.arange(tiny_config.chunk_size)[::-1], 0, LENGTHS[e] - 1)
        np.testing.assert_array_equal(row, want)  # K steps back, the episode's first step repeated


def test_a_windowed_refiner_reads_the_states_and_one_without_ignores_them(tiny_config):
    images, text, nominal, state = make_inputs(tiny_config)
    window = state[:, None].repeat(1, tiny_config.chunk_size, 1)
    moved = window.clone()
    moved[:, 0, :3] -= 0.1  # the arm was 2 steps' worth away at the window's first action
    windowed = _open(Refiner(_windowed(tiny_config)))
    with torch.no_grad():
        a = windowed(images, text, nominal, state, window).refined
        b = windowed(images, text, nominal, state, moved).refined
    assert not torch.allclose(a, b)
    plain = _open(Refiner(tiny_config))
    with torch.no_grad():
        torch.testing.assert_close(plain(images, text, nominal, state, moved).refined,
                                   plain(images, text, nominal, state).refined)
    with pytest.raises(ValueError, match="window_states"):
        windowed(images, text, nominal, state)
    fresh = Refiner(_windowed(tiny_config)).eval()  # the zeroed residual head: the identity at init, window or not
    with torch.no_grad():
        assert (fresh(images, text, nominal, state, moved).refined - nominal).abs().max() == 0


def test_the_window_needs_an_end_anchored_chunk_and_ensembles_share_it(tiny_config):
    with pytest.raises(ConfigError, match="state_window needs chunk_anchor 'end'"):
        RefinerConfig(**{**tiny_config.to_dict(), "state_window": True, "chunk_anchor": "start"})
    with pytest.raises(ValueError, match="state_window"):
        RefinerEnsemble([Refiner(tiny_config), Refiner(_windowed(tiny_config))])


class _Steps:
    """A base acting with its step count, seen through a state whose first entry is that count."""

    def __init__(self):
        self.t = 0

    def reset(self):
        self.t = 0

    def select_action(self, observation):
        self.t += 1
        return np.full(ACTION_DIM, 0.01 * self.t, np.float32)


def test_the_policy_keeps_the_state_of_every_step_of_its_window(tiny_config):
    policy = RefinedPolicy(_Steps(), Refiner(_windowed(tiny_config)))
    views = {v: np.zeros((32, 32, 3), np.uint8) for v in tiny_config.views}
    seen = []
    for t in range(3):
        state = np.full(STATE_DIM, float(t), np.float32)
        policy.select_action({**views, "state": state, "task": "put the bowl on the plate"})
        seen.append(policy.window_states[:, 0].tolist())
    assert seen == [[0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 2]]  # K = 4, the first state repeated before it
    policy.reset()
    assert policy.window_states is None
    assert RefinedPolicy(_Steps(), Refiner(tiny_config)).window_states is None
