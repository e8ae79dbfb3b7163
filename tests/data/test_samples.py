"""Sample builders: the exact token layouts of DESIGN.md, labels, segments, padding and inference prompts."""

import numpy as np
import pytest
import torch

from fixtures.rynn_data import synthetic_dataset, synthetic_source, tiny_tokenizers  # noqa: F401
from rynn.constants import IGNORE_INDEX, KIND_VLA, KIND_WM, SEG_ACTION, SEG_PROMPT, SEG_TARGET
from rynn.data.samples import SampleBuilder, SampleConfig, chunk_indices, history_indices
from rynn.tokenizers.text import TextTooLongError

TASK = "put the red block in the bowl"


@pytest.fixture
def builder(tiny_tokenizers) -> SampleBuilder:
    return SampleBuilder(tiny_tokenizers, SampleConfig(history=2, chunk=3))


def _codes(rng, n, g=4, size=64):
    return rng.integers(0, size, size=(n, g, g))


@pytest.fixture
def inputs():
    rng = np.random.default_rng(0)
    images = {"agentview": _codes(rng, 2), "wrist": _codes(rng, 2)}
    state = rng.uniform(-0.2, 0.2, 8).astype(np.float32)
    actions = rng.uniform(-0.5, 0.5, (3, 7)).astype(np.float32)
    actions[:, 6] = [-1, 1, 1]
    return images, state, actions


def _expected_vla(b: SampleBuilder, images, state, actions) -> list[int]:
    """The layout written out by hand from DESIGN.md."""
    v, sp, sa = b.vocab, b.vocab.special, b.state_action
    ids = [sp("bos"), sp("vla"), *v.to_global("text", b.text.encode(TASK)), sp("sep"), sp("bos_state")]
    ids += v.to_global("state", sa.encode("state", state).tolist()) + [sp("eos_state")]
    for m in range(2):
        for view in ("agentview", "wrist"):
            ids += [sp("boi"), *v.to_global("image", images[view][m].reshape(-1).tolist()), sp("eoi")]
    ids.append(sp("sep"))
    for a in actions:
        ids += [sp("boa"), *v.to_global("action", sa.encode("action", a).tolist()), sp("eoa")]
    return ids + [sp("eos")]


def test_vla_sample_layout_labels_and_segments(builder, inputs):
    images, state, actions = inputs
    s = builder.vla(TASK, state, images, actions)
    assert s.kind == KIND_VLA
    assert s.input_ids.tolist() == _expected_vla(builder, images, state, actions)
    is_action = builder.vocab.is_modality("action", torch.from_numpy(s.input_ids)).numpy()
    assert np.array_equal(s.labels != IGNORE_INDEX, is_action)  # loss on a1..a7 of every step
    assert np.array_equal(s.labels[is_action], s.input_ids[is_action])
    boa = np.flatnonzero(s.input_ids == builder.vocab.special("boa"))
    assert (s.segment_ids[: boa[0]] == SEG_PROMPT).all() and s.segment_ids[-1] == SEG_TARGET
    for j, start in enumerate(boa):
        assert (s.segment_ids[start : start + 9] == SEG_ACTION + j).all()
    assert np.allclose(s.actions, builder.state_action.normalize("action", actions))
    assert s.action_mask.all()


def test_padded_chunk_steps_carry_no_loss(builder, inputs):
    images, state, actions = inputs
    s = builder.vla(TASK, state, images, actions, action_mask=np.array([True, True, False]))
    boa = np.flatnonzero(s.input_ids == builder.vocab.special("boa"))
    assert (s.labels[boa[2] : boa[2] + 9] == IGNORE_INDEX).all()
    assert (s.labels[boa[1] + 1 : boa[1] + 8] != IGNORE_INDEX).all()
    assert s.action_mask.tolist() == [True, True, False]


def test_state_can_be_left_out(tiny_tokenizers, inputs):
    images, _, actions = inputs
    b = SampleBuilder(tiny_tokenizers, SampleConfig(history=2, chunk=3, use_state=False))
    s = b.vla(TASK, None, images, actions)
    assert b.vocab.special("bos_state") not in s.input_ids
    assert not b.vocab.is_modality("state", torch.from_numpy(s.input_ids)).any()


def test_world_model_sample_layout(builder):
    rng = np.random.default_rng(1)
    now = {"agentview": _codes(rng, 1)[0], "wrist": _codes(rng, 1)[0]}
    nxt = {"agentview": _codes(rng, 1)[0], "wrist": _codes(rng, 1)[0]}
    action = np.array([0.1, 0, 0, 0, 0, 0, 1], np.float32)
    s = builder.world_model(TASK, now, action, nxt)
    v, sp = builder.vocab, builder.vocab.special
    frame = lambda f: sum(([sp("boi"), *v.to_global("image", f[k].reshape(-1).tolist()), sp("eoi")]  # noqa: E731
                           for k in ("agentview", "wrist")), [])
    act = v.to_global("action", builder.state_action.encode("action", action).tolist())
    prompt = [sp("bos"), sp("wm"), *v.to_global("text", builder.text.encode(TASK)), sp("sep"), *frame(now),
              sp("boa"), *act, sp("eoa"), sp("sep")]
    assert s.input_ids.tolist() == prompt + frame(nxt) + [sp("eos")]
    assert s.kind == KIND_WM and not s.action_mask.any() and s.actions.shape == (3, 7)
    assert (s.segment_ids[: len(prompt)] == SEG_PROMPT).all() and (s.segment_ids[len(prompt):] == SEG_TARGET).all()
    loss = s.labels != IGNORE_INDEX
    assert loss.sum() == 2 * 16 and np.array_equal(s.labels[loss], np.concatenate([
        v.to_global("image", nxt[k].reshape(-1)) for k in ("agentview", "wrist")]))


def test_vla_prompt_matches_the_training_sample_and_locates_the_chunk(builder, inputs):
    images, state, actions = inputs
    s = builder.vla(TASK, state, images, actions)
    p = builder.vla_prompt(TASK, state, images)
    assert len(p.input_ids) == len(s.input_ids) - 1  # everything but the trailing eos
    assert np.array_equal(p.input_ids[: p.prompt_len], s.input_ids[: p.prompt_len])
    assert np.array_equal(p.segment_ids, s.segment_ids[:-1])
    assert p.input_ids[p.prompt_len] == builder.vocab.special("boa")
    filled = p.input_ids.copy()
    filled[p.action_positions] = s.input_ids[p.action_positions]
    assert np.array_equal(filled, s.input_ids[:-1])
    raw, norm = builder.actions_from_ids(s.input_ids[p.action_positions])
    half_bin = builder.state_action.bin_width / 2
    assert np.abs(norm - s.actions).max() <= half_bin + 1e-6 and raw.shape == (3, 7)


def test_wm_prompt_plus_target_layout_rebuilds_the_training_sample(builder):
    rng = np.random.default_rng(2)
    now = {"agentview": _codes(rng, 1)[0], "wrist": _codes(rng, 1)[0]}
    nxt = {"agentview": _codes(rng, 1)[0], "wrist": _codes(rng, 1)[0]}
    action = np.zeros(7, np.float32)
    s = builder.world_model(TASK, now, action, nxt)
    p = builder.wm_prompt(TASK, now, action)
    target = p.target_ids.copy()
    target[p.code_positions] = np.stack([builder.vocab.to_global("image", nxt[k].reshape(-1))
                                         for k in ("agentview", "wrist")])
    assert np.array_equal(np.concatenate([p.input_ids, target]), s.input_ids)
    assert np.array_equal(np.concatenate([p.segment_ids, p.target_segment_ids]), s.segment_ids)
    codes = builder.codes_from_ids(target[p.code_positions])
    assert np.array_equal(codes[1], nxt["wrist"])


def test_episode_padding_indices():
    assert history_indices(10, 10, 3).tolist() == [10, 10, 10]  # first frame repeated at episode start
    assert history_indices(12, 10, 3).tolist() == [10, 11, 12]
    idx, valid = chunk_indices(18, 20, 5)
    assert idx.tolist() == [18, 19, 19, 19, 19] and valid.tolist() == [True, True, False, False, False]


def test_bad_inputs_fail_naming_the_value(builder, inputs):
    images, state, actions = inputs
    with pytest.raises(TextTooLongError, match="max_tokens=24"):
        builder.vla(" ".join([TASK] * 10), state, images, actions)
    with pytest.raises(ValueError, match=r"expected agentview codes of shape \(2, 4, 4\), got \(1, 4, 4\)"):
        builder.vla(TASK, state, {**images, "agentview": images["agentview"][:1]}, actions)
    with pytest.raises(KeyError, match="missing image codes for view 'wrist'"):
        builder.vla(TASK, state, {"agentview": images["agentview"]}, actions)
    with pytest.raises(ValueError, match=r"chunk of actions of shape \(3, 7\), got \(2, 7\)"):
        builder.vla(TASK, state, images, actions[:2])
    with pytest.raises(ValueError, match="use_state is True but no state"):
        builder.vla(TASK, None, images, actions)
    with pytest.raises(ValueError, match=r"local image ids must lie in \[0, 64\)"):
        builder.vla(TASK, state, {**images, "wrist": images["wrist"] + 64}, actions)
    with pytest.raises(ValueError, match="history and chunk must be >= 1"):
        SampleConfig(chunk=0)
