"""The action-attention mask: equal to a straightforward loop reference on random layouts, plus its rules."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from rynn.constants import SEG_ACTION, SEG_PAD, SEG_PROMPT, SEG_TARGET
from rynn.model.mask import build_allowed, build_attention_mask, build_block_mask, segment_mask_mod


def reference_allowed(segment_ids: torch.Tensor, action_attention: bool = True) -> torch.Tensor:
    """The rules of DESIGN.md written token by token (slow, obviously right)."""
    b, t = segment_ids.shape
    out = torch.zeros(b, t, t, dtype=torch.bool)
    for n in range(b):
        seg = segment_ids[n].tolist()
        for q in range(t):
            if seg[q] == SEG_PAD:
                out[n, q, q] = True
                continue
            for k in range(q + 1):
                if seg[k] == SEG_PAD:
                    continue
                if action_attention and seg[q] >= SEG_ACTION and seg[k] >= SEG_ACTION and seg[k] < seg[q]:
                    continue
                out[n, q, k] = True
    return out


def random_layout(rng: np.random.Generator, t: int, chunk: int) -> list[int]:
    """prompt, then maybe an action chunk (steps of random length), a target, right padding."""
    seg = [SEG_PROMPT] * int(rng.integers(1, max(2, t // 2)))
    if rng.random() < 0.7:
        for j in range(chunk):
            seg += [SEG_ACTION + j] * int(rng.integers(1, 5))
    seg += [SEG_TARGET] * int(rng.integers(0, 4))
    return (seg + [SEG_PAD] * t)[:t] if rng.random() < 0.6 else seg[:t]


def random_batch(seed: int, b: int = 4, chunk: int = 3) -> torch.Tensor:
    rng = np.random.default_rng(seed)
    layouts = [random_layout(rng, 40, chunk) for _ in range(b)]
    t = max(len(x) for x in layouts)
    return torch.tensor([x + [SEG_PAD] * (t - len(x)) for x in layouts])


@pytest.mark.parametrize("seed", range(20))
def test_vectorised_mask_equals_the_loop_reference_on_seeded_layouts(seed):
    seg = random_batch(seed)
    assert torch.equal(build_allowed(seg), reference_allowed(seg))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.integers(0, SEG_ACTION + 5), min_size=1, max_size=24), min_size=1, max_size=4))
def test_vectorised_mask_equals_the_loop_reference_on_arbitrary_segments(rows):
    t = max(len(r) for r in rows)
    seg = torch.tensor([r + [SEG_PAD] * (t - len(r)) for r in rows])
    assert torch.equal(build_allowed(seg), reference_allowed(seg))


@pytest.mark.parametrize("seed", range(10))
def test_mask_without_the_action_rule_equals_its_reference(seed):
    seg = random_batch(seed)
    assert torch.equal(build_allowed(seg, action_attention=False), reference_allowed(seg, action_attention=False))


def test_without_the_action_rule_a_step_sees_the_earlier_steps():
    P, A = SEG_PROMPT, SEG_ACTION
    seg = torch.tensor([[P, P, A, A + 1, A + 2]])
    assert not build_allowed(seg)[0, 4, 2:4].any()
    assert build_allowed(seg, action_attention=False)[0, 4].all()  # plain causal: step 2 sees steps 0 and 1


def test_float_mask_values_shape_and_dtype():
    seg = random_batch(0)
    for dtype in (torch.float32, torch.bfloat16):
        mask = build_attention_mask(seg, dtype=dtype)
        assert mask.shape == (seg.shape[0], 1, seg.shape[1], seg.shape[1]) and mask.dtype == dtype
        allowed = reference_allowed(seg)
        assert (mask[:, 0][allowed] == 0).all()
        assert (mask[:, 0][~allowed] == torch.finfo(dtype).min).all()
        assert torch.isfinite(torch.softmax(mask.float(), -1)).all()  # every row has an allowed key


def test_the_rules_on_a_hand_written_layout():
    P, T, A = SEG_PROMPT, SEG_TARGET, SEG_ACTION
    seg = torch.tensor([[P, P, A, A, A + 1, A + 1, A + 2, T, SEG_PAD]])
    allowed = build_allowed(seg)[0]
    assert allowed[4, :2].all() and allowed[4, 4]  # step 1 sees the prompt and itself
    assert not allowed[4, 2:4].any()  # ... but not step 0
    assert not allowed[6, 2:6].any() and allowed[6, :2].all()  # step 2 sees neither 0 nor 1
    assert allowed[3, 2] and not allowed[2, 3]  # causal inside a step
    assert allowed[7, :8].all()  # the trailing eos attends everything before it
    assert not allowed[:8, 8].any() and allowed[8].tolist() == [False] * 8 + [True]  # pad: only itself


def test_world_model_input_actions_are_plain_causal_prompt():
    seg = torch.tensor([[SEG_PROMPT] * 6 + [SEG_TARGET] * 4])
    assert torch.equal(build_allowed(seg)[0], torch.ones(10, 10, dtype=torch.bool).tril())


def test_bad_shape_is_refused():
    with pytest.raises(ValueError, match=r"expected segment_ids of shape \(B, T\), got \(5,\)"):
        build_attention_mask(torch.zeros(5, dtype=torch.long))


@pytest.mark.parametrize("seed", range(6))
def test_float_mask_follows_the_bool_mask_on_right_padded_and_unpadded_batches(seed):
    seg = random_batch(seed, b=6)
    shortest = int((seg != SEG_PAD).sum(1).min())
    for s in (seg, seg[:, :shortest]):  # right-padded, and cut to a batch with no pads
        assert torch.equal(build_attention_mask(s)[:, 0] == 0, reference_allowed(s))


def test_a_returned_mask_never_shares_memory_with_the_cached_patterns():
    seg = random_batch(3)
    first = build_allowed(seg)
    first[:] = False
    mask = build_attention_mask(seg)
    mask.fill_(1.0)
    assert torch.equal(build_allowed(seg), reference_allowed(seg))
    assert (build_attention_mask(seg)[:, 0] == 0).equal(reference_allowed(seg))


@pytest.mark.parametrize("action_attention", [True, False])
@pytest.mark.parametrize("seed", range(6))
def test_flex_mask_mod_equals_the_loop_reference(seed, action_attention):
    """The FlexAttention rule, evaluated index by index, is the same pattern (left padding included)."""
    from torch.nn.attention.flex_attention import create_mask

    seg = random_batch(seed)
    seg[0] = seg[0].roll(3)  # padding before real tokens too
    b, t = seg.shape
    got = create_mask(segment_mask_mod(seg, action_attention), b, 1, t, t, device="cpu")[:, 0]
    assert torch.equal(got, reference_allowed(seg, action_attention))


def test_flex_attention_under_the_block_mask_equals_sdpa_under_the_float_mask():
    """The BlockMask path gives the attention output of the float mask (torch's eager flex_attention on CPU)."""
    from torch.nn.attention.flex_attention import flex_attention

    seg = random_batch(3, b=2)
    b, t = seg.shape
    q, k, v = torch.randn(3, b, 2, t, 8, generator=torch.Generator().manual_seed(0)).unbind(0)
    block = build_block_mask(seg)
    assert block.shape == (b, 1, t, t)
    with pytest.warns(UserWarning):  # eager flex_attention warns that it is not compiled
        got = flex_attention(q, k, v, block_mask=block)
    want = torch.nn.functional.scaled_dot_product_attention(q, k, v, attn_mask=build_attention_mask(seg))
    assert torch.allclose(got, want, atol=1e-5)
