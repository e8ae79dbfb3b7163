"""KV-cache decoding: parallel == sequential == uncached greedy decoding, the mask ablation, cached interleaved
forwards equal the training forward, per-query mask rows equal the training mask, seeded sampling in a range."""

from __future__ import annotations

import pytest
import torch

from rynn import decoding as dec
from rynn.constants import SEG_ACTION, SEG_PAD, SEG_PROMPT, SEG_TARGET
from rynn.model.mask import build_attention_mask
from rynn.policy import RynnPolicy
from rynn.testing import TinySpec, build_tiny_checkpoint, fake_observation

from fixtures.rynn_checkpoint import (  # noqa: F401
    TINY_SPEC, batch_obs, discrete, one_torch_thread, prompts_of, tiny_checkpoint,
)

SPEC = TINY_SPEC


@torch.no_grad()
def test_parallel_equals_sequential_and_uncached_greedy(discrete):
    obs, _ = batch_obs(3)
    prompts, template = prompts_of(discrete, obs)
    assert len(set(prompts.lengths.tolist())) > 1, "the batch should mix prompt lengths (padding)"
    sampler = dec.action_sampler(discrete.tok.vocab)
    par, n_par = dec.decode_actions_parallel(discrete.model, prompts, template, sampler)
    seq, n_seq = dec.decode_actions_sequential(discrete.model, prompts, template, sampler)
    ref, n_ref = dec.decode_actions_uncached(discrete.model, prompts, template, sampler)
    k, a = SPEC.chunk_size, 7
    assert par.shape == (3, k, a)
    assert torch.equal(par, seq) and torch.equal(par, ref)
    assert n_par == a and n_seq == k * a and n_ref == 3 * k * a


@torch.no_grad()
def test_without_the_action_mask_decoding_is_sequential(tiny_checkpoint):
    """The mask ablation: parallel decoding is refused, sequential equals the uncached reference, auto picks it."""
    policy = RynnPolicy.from_pretrained(tiny_checkpoint, mode="discrete", device="cpu")
    policy.model.config.action_attention = False
    obs, _ = batch_obs(2)
    prompts, template = prompts_of(policy, obs)
    sampler = dec.action_sampler(policy.tok.vocab)
    with pytest.raises(ValueError, match="parallel decoding needs the action-attention mask"):
        dec.decode_actions_parallel(policy.model, prompts, template, sampler)
    seq, _ = dec.decode_actions_sequential(policy.model, prompts, template, sampler)
    ref, _ = dec.decode_actions_uncached(policy.model, prompts, template, sampler)
    assert torch.equal(seq, ref)
    assert torch.equal(policy.decode_action_ids(prompts, template), seq)  # decoding="auto"
    assert policy.last_decode_passes == SPEC.chunk_size * 7


@pytest.fixture(scope="module")
def chameleon(tmp_path_factory) -> RynnPolicy:
    """A Chameleon backbone under eager attention (float masks must be honoured there too)."""
    spec = TinySpec(chunk_size=SPEC.chunk_size, backbone_kind="chameleon", attn_implementation="eager")
    folder = build_tiny_checkpoint(tmp_path_factory.mktemp("chameleon") / "ckpt", spec)
    return RynnPolicy.from_pretrained(folder, mode="discrete", device="cpu")


@pytest.mark.parametrize("cache", ["growing", "preallocated", "planned"])
@pytest.mark.parametrize("backbone", ["discrete", "chameleon"])
@torch.no_grad()
def test_cached_interleaved_forward_equals_full_forward(backbone, cache, request):
    """Feed a complete VLA sequence with random actions as parallel decoding does (prompt + every boa, then one
    dimension of every step per pass): the hidden states equal those of the training forward under its mask,
    with a growing cache, a preallocated one, and a preallocated one whose mask rows were planned."""
    policy = request.getfixturevalue(backbone)
    model, vocab = policy.model, policy.tok.vocab
    prompts, template = prompts_of(policy, fake_observation(SPEC))
    ids = template.ids.clone()
    lo, hi = vocab.range("action")
    ids[template.fill] = torch.randint(lo, hi, (int(template.fill.sum()),), generator=torch.Generator().manual_seed(0))
    full_ids = torch.cat([prompts.ids[0], ids])[None]  # (1, T)
    full_seg = torch.cat([prompts.seg[0], template.seg])[None]
    expected = model.hidden_states(full_ids, full_seg)[0]  # (T, D)
    p = prompts.ids.shape[1]
    grid = torch.nonzero(template.fill).flatten().reshape(SPEC.chunk_size, -1) + p  # (K, A) sequence positions
    order = [torch.arange(p), grid[:, 0] - 1] + [grid[:, d] for d in range(grid.shape[1])]
    feed = torch.cat(order)
    decoder = dec.CachedDecoder(model, 1, policy.device, capacity=None if cache == "growing" else len(feed))
    if cache == "planned":
        decoder.plan(feed[None], full_seg[:, feed])
    for index in order:
        got = decoder.step(full_ids[:, index], index[None], full_seg[:, index])[0]  # (q, D)
        torch.testing.assert_close(got, expected[index], atol=1e-5, rtol=1e-4)
    # The cache really is used: the last pass fed K tokens while attending to every earlier key.
    assert decoder.length == p + SPEC.chunk_size * 8


def test_a_preallocated_decoder_refuses_overflow_and_a_wrong_plan(discrete):
    model = discrete.model
    decoder = dec.CachedDecoder(model, 1, discrete.device, capacity=4)
    ids, pos = torch.zeros(1, 3, dtype=torch.long), torch.arange(3)[None]
    with pytest.raises(ValueError, match=r"\(B, capacity\) = \(1, 4\)"):
        decoder.plan(pos, pos)
    decoder.step(ids, pos, torch.full_like(ids, SEG_PROMPT))
    with pytest.raises(ValueError, match="holds 4 keys; feeding 3 more after 3"):
        decoder.step(ids, pos + 3, torch.full_like(ids, SEG_PROMPT))


def random_layouts(seed: int, batch: int = 3) -> torch.Tensor:
    """Right-padded segment ids (B, T) of random layouts: prompt, some action steps, a target, padding."""
    gen = torch.Generator().manual_seed(seed)
    rows = []
    for _ in range(batch):
        n = lambda lo, hi: int(torch.randint(lo, hi, (1,), generator=gen))  # noqa: E731
        row = [SEG_PROMPT] * n(1, 6)
        for j in range(n(0, 4)):
            row += [SEG_ACTION + j] * n(1, 4)
        rows.append(row + [SEG_TARGET] * n(0, 3))
    t = max(map(len, rows))
    return torch.tensor([r + [SEG_PAD] * (t - len(r)) for r in rows])


@pytest.mark.parametrize("action_attention", [True, False])
@pytest.mark.parametrize("seed", range(10))
def test_query_mask_equals_training_mask_in_sequence_order(seed, action_attention):
    seg = random_layouts(seed)
    pos = torch.arange(seg.shape[1]).expand_as(seg)
    full = build_attention_mask(seg, torch.float32, action_attention)
    got = dec.query_mask(pos, seg, pos, pos, seg, torch.float32, action_attention)
    assert torch.equal(got, full)
    # The last rows alone, against every key (what a cached pass over the last tokens sees).
    tail = slice(seg.shape[1] - 3, None)
    rows = dec.query_mask(pos[:, tail], seg[:, tail], pos[:, tail], pos, seg, torch.float32, action_attention)
    assert torch.equal(rows, full[:, :, tail])


def test_sampling_stays_inside_the_range_and_is_seeded():
    logits = torch.randn(4, 50)
    gen = lambda: torch.Generator().manual_seed(1)  # noqa: E731
    a = dec.sample_from_range(logits, (10, 20), temperature=1.0, top_k=3, generator=gen())
    b = dec.sample_from_range(logits, (10, 20), temperature=1.0, top_k=3, generator=gen())
    assert torch.equal(a, b) and bool(((a >= 10) & (a < 20)).all())
    top3 = logits[:, 10:20].topk(3).indices + 10
    assert bool((a[:, None] == top3).any(dim=1).all())
    assert torch.equal(dec.sample_from_range(logits, (10, 20)), logits[:, 10:20].argmax(-1) + 10)
