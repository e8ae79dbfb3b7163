"""WorldModel.imagine: shapes, greedy and seeded determinism, its own predictions fed back, cache == reference."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from rynn import decoding as dec
from rynn.constants import TASK
from rynn.observation import ObservationError
from rynn.testing import fake_observation

from fixtures.rynn_checkpoint import TINY_SPEC, one_torch_thread, tiny_checkpoint  # noqa: F401
from rynn.world_model import WorldModel

SPEC = TINY_SPEC
H = 3


@pytest.fixture(scope="module")
def wm(tiny_checkpoint) -> WorldModel:
    return WorldModel.from_pretrained(tiny_checkpoint, device="cpu")


@pytest.fixture(scope="module")
def actions() -> np.ndarray:
    return np.random.default_rng(0).uniform(-1, 1, size=(H, 7)).astype(np.float32)


def test_imagine_shapes_and_views(wm, actions):
    obs = fake_observation(SPEC)
    frames = wm.imagine(obs, actions)
    s = SPEC.image_size
    assert frames.shape == (H, len(SPEC.views), s, s, 3) and frames.dtype == np.uint8
    wrist = wm.imagine(obs, actions, views=["wrist"])
    np.testing.assert_array_equal(wrist[:, 0], frames[:, SPEC.views.index("wrist")])
    grid = s // SPEC.factor
    assert wm.last_passes == H * len(SPEC.views) * grid * grid  # one pass per predicted code with the cache


def test_greedy_is_deterministic_and_seeded_sampling_replays(wm, actions):
    obs = fake_observation(SPEC)
    np.testing.assert_array_equal(wm.imagine(obs, actions), wm.imagine(obs, actions))
    a = wm.imagine(obs, actions, temperature=1.0, top_k=8, seed=3)
    b = wm.imagine(obs, actions, temperature=1.0, top_k=8, seed=3)
    c = wm.imagine(obs, actions, temperature=1.0, top_k=8, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_predictions_are_fed_back(wm, actions):
    codes = wm.encode(fake_observation(SPEC))[0]  # (V, h, w)
    task = fake_observation(SPEC)[TASK]
    two = wm.imagine_codes(codes, task, actions[:2])  # (2, V, h, w)
    one = wm.imagine_codes(codes, task, actions[:1])
    then = wm.imagine_codes(one[0], task, actions[1:2])
    np.testing.assert_array_equal(two[0], one[0])
    np.testing.assert_array_equal(two[1], then[0])
    assert not np.array_equal(wm.imagine_codes(codes, task, actions[1:2])[0], two[1])  # history matters


def test_cached_step_equals_full_forward_reference(wm, actions):
    """One imagined frame from the cached decoder equals greedy decoding with the training forward (no cache)."""
    codes = wm.encode(fake_observation(SPEC))[0]
    task = fake_observation(SPEC)[TASK]
    got = wm.imagine_codes(codes, task, actions[:1])[0]  # (V, h, w)
    uncached = wm.imagine_codes(codes, task, actions[:1], use_cache=False)[0]
    p = wm.builder.wm_prompt(task, {v: codes[i] for i, v in enumerate(wm.views)}, actions[0])
    ids = torch.from_numpy(np.concatenate([p.input_ids, p.target_ids]))[None]  # (1, T)
    seg = torch.from_numpy(np.concatenate([p.segment_ids, p.target_segment_ids]))[None]
    n = len(p.input_ids)
    lo, hi = wm.tok.vocab.range("image")
    with torch.no_grad():
        for slot in p.code_positions.reshape(-1):
            hidden = wm.model.hidden_states(ids[:, : n + slot], seg[:, : n + slot])
            ids[0, n + slot] = dec.sample_from_range(wm.model.logits(hidden[:, -1]), (lo, hi))[0]
    expected = wm.builder.codes_from_ids(ids[0, n:].numpy()[p.code_positions])
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(uncached, expected)


def test_bad_inputs(wm, actions):
    obs = fake_observation(SPEC)
    with pytest.raises(ValueError, match=r"actions of shape \(H, 7\)"):
        wm.imagine(obs, actions[:, :6])
    with pytest.raises(ValueError, match="unknown views"):
        wm.imagine(obs, actions, views=["top"])
    with pytest.raises(ObservationError, match="'agentview'"):
        wm.imagine({k: v for k, v in obs.items() if k != "agentview"}, actions)
