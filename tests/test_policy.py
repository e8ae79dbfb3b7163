"""RynnPolicy and KV-cache decoding: parallel == sequential == uncached greedy decoding, cached forwards equal the
full-sequence forward, the action queue, batched and LeRobot-style observations, bad observations, a real env."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from rynn import decoding as dec
from rynn.constants import OBS_STATE, SEG_ACTION, SEG_PAD, SEG_PROMPT, SEG_TARGET, TASK, image_key
from rynn.data.synthetic import SYNTHETIC_TASKS
from rynn.model.mask import build_attention_mask
from rynn.observation import ObservationError
from rynn.policy import PolicyConfig, RynnPolicy
from rynn.testing import TinySpec, build_tiny_checkpoint, fake_observation

from fixtures.rynn_checkpoint import TINY_SPEC, one_torch_thread, tiny_checkpoint  # noqa: F401

SPEC = TINY_SPEC


@pytest.fixture(scope="module")
def checkpoint(tiny_checkpoint):
    return tiny_checkpoint


@pytest.fixture(scope="module")
def discrete(checkpoint) -> RynnPolicy:
    return RynnPolicy.from_pretrained(checkpoint, mode="discrete", device="cpu")


def batch_obs(n: int, image_size: int = 64) -> tuple[dict, list[dict]]:
    """A batched suite observation of n envs with different tasks (so prompt lengths differ)."""
    singles = [fake_observation(SPEC, image_size, seed=i, task=SYNTHETIC_TASKS[i % 4]) for i in range(n)]
    obs = {v: np.stack([o[v] for o in singles]) for v in SPEC.views}
    obs["state"] = np.stack([o["state"] for o in singles])
    obs[TASK] = [o[TASK] for o in singles]
    return obs, singles


def prompts_of(policy: RynnPolicy, obs: dict):
    policy.reset()
    return policy.tokenize(obs)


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
def test_without_the_action_mask_decoding_is_sequential(checkpoint):
    """The mask ablation: parallel decoding is refused, sequential equals the uncached reference, auto picks it."""
    policy = RynnPolicy.from_pretrained(checkpoint, mode="discrete", device="cpu")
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


@pytest.mark.parametrize("backbone", ["discrete", "chameleon"])
@torch.no_grad()
def test_cached_interleaved_forward_equals_full_forward(backbone, request):
    """Feed a complete VLA sequence with random actions as parallel decoding does (prompt + every boa, then one
    dimension of every step per pass): the hidden states equal those of the training forward under its mask."""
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
    decoder = dec.CachedDecoder(model, 1, policy.device)
    for index in order:
        got = decoder.step(full_ids[:, index], index[None], full_seg[:, index])[0]  # (q, D)
        torch.testing.assert_close(got, expected[index], atol=1e-5, rtol=1e-4)
    # The cache really is used: the last pass fed K tokens while attending to every earlier key.
    assert decoder.length == p + SPEC.chunk_size * 8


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


@pytest.mark.parametrize("mode", ["continuous", "discrete"])
def test_batched_prediction_equals_one_env_at_a_time(checkpoint, mode):
    policy = RynnPolicy.from_pretrained(checkpoint, mode=mode, device="cpu")
    obs, singles = batch_obs(2)
    chunk = policy.predict_action_chunk(obs)
    assert chunk.shape == (2, SPEC.chunk_size, 7) and chunk.dtype == np.float32
    for i, single in enumerate(singles):
        policy.reset()
        np.testing.assert_allclose(policy.predict_action_chunk(single), chunk[i], atol=1e-5)
    low, high = policy.tok.state_action.stats["action"].low, policy.tok.state_action.stats["action"].high
    assert np.all(chunk >= low - 1e-5) and np.all(chunk <= high + 1e-5)


def test_action_queue_open_loop_and_replanning(checkpoint):
    open_loop = RynnPolicy.from_pretrained(checkpoint, device="cpu")
    replan = RynnPolicy.from_pretrained(checkpoint, device="cpu", n_action_steps=1)
    obs = fake_observation(SPEC)
    chunk = RynnPolicy.from_pretrained(checkpoint, device="cpu").predict_action_chunk(obs)
    actions = [open_loop.select_action(obs) for _ in range(SPEC.chunk_size)]
    np.testing.assert_allclose(np.stack(actions), chunk, atol=1e-6)
    assert open_loop.num_chunks_predicted == 1
    open_loop.select_action(obs)
    assert open_loop.num_chunks_predicted == 2
    for _ in range(3):
        assert replan.select_action(obs).shape == (7,)
    assert replan.num_chunks_predicted == 3
    open_loop.reset()
    assert open_loop.select_action(obs).shape == (7,) and open_loop.num_chunks_predicted == 3


@pytest.mark.parametrize("mode", ["continuous", "discrete"])
def test_binarize_gripper_snaps_only_the_gripper(checkpoint, mode):
    obs, _ = batch_obs(2)
    raw = RynnPolicy.from_pretrained(checkpoint, mode=mode, device="cpu").predict_action_chunk(obs)
    snapped = RynnPolicy.from_pretrained(checkpoint, mode=mode, device="cpu",
                                         binarize_gripper=True).predict_action_chunk(obs)
    np.testing.assert_allclose(snapped[..., :6], raw[..., :6], atol=1e-6)
    np.testing.assert_array_equal(snapped[..., 6], np.where(raw[..., 6] >= 0, 1.0, -1.0))
    assert not np.isin(raw[..., 6], (-1.0, 1.0)).all()  # the untrained heads do hedge: there was something to snap


def test_history_changes_the_prediction(checkpoint):
    """M = 2 frames: the second call sees (frame 0, frame 1), not (frame 1, frame 1)."""
    policy = RynnPolicy.from_pretrained(checkpoint, device="cpu")
    first, second = fake_observation(SPEC, seed=0), fake_observation(SPEC, seed=1)
    policy.predict_action_chunk(first)
    with_history = policy.predict_action_chunk(second)
    policy.reset()
    without = policy.predict_action_chunk(second)
    assert not np.allclose(with_history, without)


def test_lerobot_style_batch_equals_suite_dict(checkpoint):
    policy = RynnPolicy.from_pretrained(checkpoint, device="cpu")
    obs, _ = batch_obs(2)
    expected = policy.predict_action_chunk(obs)
    lerobot = {image_key(v): torch.from_numpy(obs[v]).permute(0, 3, 1, 2).float() / 255.0 for v in SPEC.views}
    lerobot[OBS_STATE] = torch.from_numpy(obs["state"])
    lerobot[TASK] = obs[TASK]
    policy.reset()
    np.testing.assert_allclose(policy.predict_action_chunk(lerobot), expected, atol=1e-6)


def _bad(key: str, value) -> dict:
    obs = fake_observation(SPEC)
    if value is None:
        del obs[key]
    else:
        obs[key] = value
    return obs


@pytest.mark.parametrize(
    "obs, match",
    [
        (_bad("wrist", None), "'wrist'"),
        (_bad("state", None), "'state' or 'observation.state'"),
        (_bad(TASK, None), "'task'"),
        (_bad("agentview", np.zeros((64, 64), np.uint8)), r"observation\['agentview'\].*\(64, 64\) uint8"),
        (_bad("agentview", np.zeros((64, 64, 3), np.float64) + 3.0), r"\[0, 1\]"),
        (_bad("state", np.zeros(5, np.float32)), r"observation\['state'\].*\(8,\).*got \(5,\)"),
        (_bad("state", np.array([np.nan] * 8, np.float32)), "finite"),
        (_bad("state", np.array(["a"] * 8)), "dtype"),
        (_bad(TASK, 3), "instruction str"),
    ],
)
def test_bad_observations_name_the_key(discrete, obs, match):
    discrete.reset()
    with pytest.raises(ObservationError, match=match):
        discrete.select_action(obs)


def test_batch_size_may_not_change_without_reset(discrete):
    discrete.reset()
    discrete.select_action(batch_obs(2)[0])
    with pytest.raises(ObservationError, match="batch size changed"):
        discrete.select_action(batch_obs(3)[0])


def test_config_validation():
    with pytest.raises(ValueError, match="mode"):
        PolicyConfig(mode="fast")
    with pytest.raises(ValueError, match="n_action_steps"):
        PolicyConfig(n_action_steps=0)


def test_n_action_steps_may_not_exceed_the_chunk(checkpoint):
    with pytest.raises(ValueError, match="exceeds the chunk size"):
        RynnPolicy.from_pretrained(checkpoint, device="cpu", n_action_steps=SPEC.chunk_size + 1)


@pytest.mark.parametrize("mode", ["continuous", "discrete"])
def test_policy_acts_in_a_real_env(checkpoint, mode):
    from rynn.sim import make_env

    env = make_env("spatial", 0, image_size=64)
    policy = RynnPolicy.from_pretrained(checkpoint, mode=mode, device="cpu")
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    policy.reset()
    for _ in range(SPEC.chunk_size + 1):
        action = policy.select_action({**obs, TASK: env.unwrapped.instruction})
        assert action.shape == (7,) and np.all(np.abs(action) <= 1.0)
        obs, *_ = env.step(action)
    assert policy.num_chunks_predicted == 2
    env.close()
