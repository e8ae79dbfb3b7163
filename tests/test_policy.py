"""RynnPolicy: batched and one-env predictions, the action queue, the gripper snap, history, LeRobot-style and bad
observations, a real env (decoding itself: tests/test_decoding.py)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from rynn.constants import OBS_STATE, TASK, image_key
from rynn.observation import ObservationError
from rynn.policy import PolicyConfig, RynnPolicy
from rynn.testing import fake_observation

from fixtures.rynn_checkpoint import TINY_SPEC, batch_obs, discrete, one_torch_thread, tiny_checkpoint  # noqa: F401

SPEC = TINY_SPEC


@pytest.fixture(scope="module")
def checkpoint(tiny_checkpoint):
    return tiny_checkpoint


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


@pytest.mark.parametrize("dims", [(2, 6), "0,1,5"])
def test_hybrid_takes_its_discrete_dims_from_the_discrete_head_and_the_rest_from_the_continuous(checkpoint, dims):
    obs, _ = batch_obs(2)
    chunks = {mode: RynnPolicy.from_pretrained(checkpoint, mode=mode, device="cpu").predict_action_chunk(obs)
              for mode in ("continuous", "discrete")}
    hybrid = RynnPolicy.from_pretrained(checkpoint, mode="hybrid", device="cpu", discrete_dims=dims)
    chunk = hybrid.predict_action_chunk(obs)
    taken = list(hybrid.config.discrete_dims)
    rest = [d for d in range(7) if d not in taken]
    np.testing.assert_allclose(chunk[..., taken], chunks["discrete"][..., taken], atol=1e-6)
    np.testing.assert_allclose(chunk[..., rest], chunks["continuous"][..., rest], atol=1e-6)
    assert not np.allclose(chunks["discrete"][..., taken], chunks["continuous"][..., taken])  # the heads differ
    assert hybrid.last_decode_passes == 7 + 1  # the parallel decoding's A passes and the continuous head's one


def test_task_modes_act_on_each_instruction_in_its_own_mode(checkpoint):
    """A batch of two instructions, one routed to the discrete head: each row equals its own mode's chunk."""
    obs, _ = batch_obs(2)
    chunks = {mode: RynnPolicy.from_pretrained(checkpoint, mode=mode, device="cpu").predict_action_chunk(obs)
              for mode in ("continuous", "discrete")}
    routed = RynnPolicy.from_pretrained(checkpoint, mode="continuous", device="cpu",
                                        task_modes={obs[TASK][1]: "discrete"})
    chunk = routed.predict_action_chunk(obs)
    np.testing.assert_allclose(chunk[0], chunks["continuous"][0], atol=1e-6)
    np.testing.assert_allclose(chunk[1], chunks["discrete"][1], atol=1e-6)
    assert not np.allclose(chunks["discrete"][1], chunks["continuous"][1])  # the heads differ: the route shows
    assert routed.last_decode_passes == 1 + 7  # both heads ran for the mixed batch
    every = RynnPolicy.from_pretrained(checkpoint, mode="discrete", device="cpu",
                                       task_modes={t: "continuous" for t in obs[TASK]})
    np.testing.assert_allclose(every.predict_action_chunk(obs), chunks["continuous"], atol=1e-6)
    assert every.last_decode_passes == 1  # one mode for the whole batch: one head ran


def test_a_task_modes_entry_may_set_that_instructions_other_options(checkpoint):
    """{instruction: {"mode": ..., option: value}}: that instruction's episodes act exactly as a policy built with
    those options, the others as the plain config; a batch may not mix options besides the mode."""
    one, _ = batch_obs(1)
    instruction = one[TASK][0]
    routed = RynnPolicy.from_pretrained(checkpoint, mode="discrete", device="cpu", task_modes={
        instruction: {"mode": "continuous", "temporal_ensemble": 0.01, "binarize_gripper": True}})
    alone = RynnPolicy.from_pretrained(checkpoint, mode="continuous", device="cpu", temporal_ensemble=0.01,
                                       binarize_gripper=True)
    steps = [fake_observation(SPEC, seed=s) | {TASK: instruction} for s in range(3)]
    for obs in steps:  # ensembled: a chunk every step, as the policy built with the option
        np.testing.assert_allclose(routed.select_action(obs), alone.select_action(obs), atol=1e-6)
    assert routed.num_chunks_predicted == 3
    plain = RynnPolicy.from_pretrained(checkpoint, mode="discrete", device="cpu")
    for policy in (routed, plain):
        policy.reset()
    other = [obs | {TASK: instruction + " again"} for obs in steps]  # an instruction it does not list
    for obs in other:
        np.testing.assert_allclose(routed.select_action(obs), plain.select_action(obs), atol=1e-6)
    assert routed.num_chunks_predicted == 3 + 1  # the plain config executes its chunk open loop
    mixed, _ = batch_obs(2)
    both = RynnPolicy.from_pretrained(checkpoint, device="cpu", task_modes={
        mixed[TASK][0]: {"mode": "continuous", "temporal_ensemble": 0.01}})
    with pytest.raises(ObservationError, match="must share their policy options besides the mode"):
        both.select_action(mixed)
    with pytest.raises(ValueError, match=r"task_modes\['a'\]: temporal_ensemble re-plans every step"):
        PolicyConfig(task_modes={"a": {"mode": "continuous", "temporal_ensemble": 0.01, "n_action_steps": 2}})
    with pytest.raises(ValueError, match="a mapping needs a 'mode' and may set only"):
        PolicyConfig(task_modes={"a": {"mode": "continuous", "tempo": 1}})
    assert PolicyConfig(task_modes={"a": {"mode": "discrete"}}).modes == {"continuous", "discrete"}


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
    assert PolicyConfig(mode="hybrid").discrete_dims == (2, 6)
    assert PolicyConfig(mode="hybrid", discrete_dims="6, 2").discrete_dims == (2, 6)
    for bad in ("7", [-1], "", "z"):
        with pytest.raises(ValueError, match="discrete_dims"):
            PolicyConfig(mode="hybrid", discrete_dims=bad)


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


def test_exact_zero_decodes_the_discrete_heads_zero_bins_as_zero_and_nothing_else(checkpoint):
    obs, _ = batch_obs(2)
    policy = RynnPolicy.from_pretrained(checkpoint, mode="discrete", device="cpu", exact_zero=True)
    sa, vocab = policy.tok.state_action, policy.tok.vocab
    zero = sa.zero_bins("action")
    local = np.random.default_rng(0).integers(0, sa.n_bins, size=(2, SPEC.chunk_size, 7))
    at_zero = np.zeros_like(local, bool)
    at_zero[:, ::2] = zero >= 0  # every other chunk step holds each dimension's zero bin, where it has one
    local = np.where(at_zero, zero, local)
    at_zero = local == zero  # (and wherever a random bin is the zero bin)
    ids = torch.as_tensor(vocab.to_global("action", local))
    policy.decode_action_ids = lambda prompts, template, decoding=None: ids  # what the head decoded
    chunk = policy.predict_action_chunk(obs)
    centres = sa.decode("action", local)
    assert np.abs(centres[at_zero]).min() > 0  # the centres miss 0
    np.testing.assert_array_equal(chunk[at_zero], 0.0)
    np.testing.assert_allclose(chunk[~at_zero], centres[~at_zero], atol=1e-6)
    policy.config.exact_zero = False
    np.testing.assert_allclose(policy.predict_action_chunk(obs), centres, atol=1e-6)  # off: the centres


def test_exact_zero_reaches_the_continuous_heads_binned_dimensions_only(checkpoint):
    obs, _ = batch_obs(2)
    policy = RynnPolicy.from_pretrained(checkpoint, mode="continuous", device="cpu", exact_zero=True)
    sa = policy.tok.state_action
    zero = sa.zero_bins("action")
    centres = torch.as_tensor(sa.normalized_from_bins(np.broadcast_to(zero.clip(0), (2, SPEC.chunk_size, 7))).copy())
    policy.model.continuous_actions = lambda hidden, seg: centres  # every dimension at its zero bin's centre
    policy.model.config.head.binned_dims = (5,)  # as if the head classified the yaw (model.head.binned_dims)
    try:
        chunk = policy.predict_action_chunk(obs)
    finally:
        policy.model.config.head.binned_dims = ()
    assert (chunk[..., 5] == 0.0).all()  # the binned yaw: exactly 0
    regressed = [d for d in range(6) if d != 5 and zero[d] >= 0]
    assert (chunk[..., regressed] != 0.0).all()  # regressed values are left alone, even at a bin's centre


def test_temporal_ensemble_averages_every_chunks_prediction_for_the_step_oldest_weighed_most(checkpoint):
    coeff, steps, k = 0.5, SPEC.chunk_size + 3, SPEC.chunk_size
    chunks = np.random.default_rng(1).uniform(-1, 1, size=(steps, 2, k, 7)).astype(np.float32)
    policy = RynnPolicy.from_pretrained(checkpoint, device="cpu", temporal_ensemble=coeff)
    calls = iter(chunks)
    policy._predict = lambda obs: next(calls)  # the chunk predicted at each step
    obs, _ = batch_obs(2)
    for t in range(steps):
        preds = [chunks[s][:, t - s] for s in range(max(0, t - k + 1), t + 1)]  # oldest first
        w = np.exp(-coeff * np.arange(len(preds)))
        expected = sum(wi * p for wi, p in zip(w, preds)) / w.sum()
        np.testing.assert_allclose(policy.select_action(obs), expected, atol=1e-5)
    policy.reset()  # a new episode forgets the earlier chunks
    policy._predict = lambda obs: chunks[0]
    np.testing.assert_allclose(policy.select_action(obs), chunks[0][:, 0], atol=1e-6)


def test_temporal_ensemble_snaps_the_averaged_gripper_and_replans_every_step(checkpoint):
    policy = RynnPolicy.from_pretrained(checkpoint, device="cpu", temporal_ensemble=0.01, binarize_gripper=True)
    obs = fake_observation(SPEC)
    actions = [policy.select_action(obs) for _ in range(3)]
    assert policy.num_chunks_predicted == 3
    assert all(a.shape == (7,) and a[-1] in (-1.0, 1.0) for a in actions)
    with pytest.raises(ValueError, match="temporal_ensemble re-plans every step.*got 2"):
        PolicyConfig(temporal_ensemble=0.01, n_action_steps=2)
    PolicyConfig(temporal_ensemble=0.01, n_action_steps=1)  # the same thing said twice is fine
