"""RynnModel: loss terms, the action-attention mask inside the backbone, and overfitting one batch per head."""

from __future__ import annotations

import dataclasses
import json

import pytest
import torch
from synthetic_batches import make_batch

from rynn.constants import KIND_VLA, SEG_ACTION, SEG_PROMPT
from rynn.model.losses import BadBatchError
from rynn.model.rynn_model import RynnModel


def _model(cfg, **backbone) -> RynnModel:
    torch.manual_seed(0)
    return RynnModel(dataclasses.replace(cfg, backbone=dataclasses.replace(cfg.backbone, **backbone))).eval()


def test_forward_returns_the_weighted_sum_of_its_terms(tiny_config, vocab):
    model = _model(tiny_config)
    loss, logs = model(make_batch(vocab))
    w = tiny_config.loss
    expected = w.w_action * logs["loss/action_ce"] + w.w_img * logs["loss/image_ce"] + w.alpha * logs["loss/action_l1"]
    assert loss.item() == pytest.approx(expected, rel=1e-5)
    assert logs["loss/total"] == pytest.approx(loss.item())
    # untrained: CE near log(V), L1 of random actions in [-1, 1] far from 0
    assert logs["loss/action_ce"] > 1.0 and logs["loss/image_ce"] > 1.0 and logs["loss/action_l1"] > 0.1


def test_loss_terms_come_from_their_own_samples(tiny_config, vocab):
    model = _model(tiny_config)
    _, only_vla = model(make_batch(vocab, n_vla=2, n_wm=0))
    _, only_wm = model(make_batch(vocab, n_vla=0, n_wm=2))
    assert only_vla["loss/image_ce"] == 0.0 and only_vla["loss/action_ce"] > 0
    assert only_wm["loss/action_ce"] == 0.0 and only_wm["loss/action_l1"] == 0.0 and only_wm["loss/image_ce"] > 0


def test_the_continuous_head_reads_policy_samples_only_and_stays_in_the_graph(tiny_config, vocab):
    """A mixed batch's L1 equals the head run on its VLA rows alone; a world-model-only batch still gives every
    head parameter a (zero) gradient, as DDP wants of a batch that holds one sample kind."""
    model = _model(tiny_config)
    batch = make_batch(vocab, n_vla=2, n_wm=2)
    _, logs = model(batch)
    vla = (batch["kind"] == KIND_VLA).nonzero().squeeze(1)
    with torch.no_grad():
        hidden = model.hidden_states(batch["input_ids"][vla], batch["segment_ids"][vla])
        pred = model.continuous_actions(hidden, batch["segment_ids"][vla])
    expected = (pred - batch["actions"][vla]).abs().mean(-1)[batch["action_mask"][vla]].mean()
    assert logs["loss/action_l1"] == pytest.approx(expected.item(), rel=1e-5)
    loss, logs = model(make_batch(vocab, n_vla=0, n_wm=2))
    loss.backward()
    assert logs["loss/action_l1"] == 0.0
    grads = [p.grad for p in model.action_head.parameters()]
    assert all(g is not None and not g.any() for g in grads)


def test_a_binned_head_adds_its_weighted_bin_ce_to_the_loss(tiny_config, vocab):
    """head.binned_dims: the main loss is the discrete terms + alpha * (L1 of the regressed dims + bin_weight *
    bin CE), and the saved config rebuilds the same head."""
    cfg = dataclasses.replace(tiny_config, head=dataclasses.replace(tiny_config.head, binned_dims=(1,), n_bins=8))
    model = _model(cfg)
    loss, logs = model(make_batch(vocab, n_vla=2, n_wm=1))
    w = cfg.loss
    head = w.alpha * (logs["loss/action_l1"] + cfg.head.bin_weight * logs["loss/action_bin_ce"])
    assert loss.item() == pytest.approx(w.w_action * logs["loss/action_ce"] + w.w_img * logs["loss/image_ce"] + head,
                                        rel=1e-5)
    assert logs["loss/action_bin_ce"] > 1.0  # untrained: near log(8)
    rebuilt = type(cfg).from_dict(json.loads(json.dumps(cfg.to_dict())))  # as config.json stores it
    assert rebuilt.head.binned_dims == (1,) and RynnModel(rebuilt).action_head.binned == (1,)


def _step_positions(batch, row: int, step: int) -> torch.Tensor:
    return (batch["segment_ids"][row] == SEG_ACTION + step).nonzero().squeeze(1)


@pytest.mark.parametrize("kind", ["llama", "chameleon"])
@pytest.mark.parametrize("attn", ["sdpa", "eager"])
def test_action_step_is_blind_to_earlier_steps_inside_the_backbone(tiny_config, vocab, kind, attn):
    """Changing step 0's tokens leaves step 2's hidden states and logits unchanged; changing the prompt does not."""
    model = _model(tiny_config, kind=kind, attn_implementation=attn)
    batch = make_batch(vocab, n_vla=1, n_wm=0)
    step0, step2 = _step_positions(batch, 0, 0), _step_positions(batch, 0, 2)
    a_lo, a_hi = vocab.range("action")

    def outputs(ids):
        with torch.no_grad():
            h = model.hidden_states(ids, batch["segment_ids"])[0, step2]
            return h, model.logits(h)

    base_h, base_logits = outputs(batch["input_ids"])
    changed = batch["input_ids"].clone()
    changed[0, step0[1:-1]] = a_lo + (changed[0, step0[1:-1]] - a_lo + 5) % (a_hi - a_lo)  # other action bins
    h, logits = outputs(changed)
    torch.testing.assert_close(h, base_h, rtol=0, atol=1e-5)
    torch.testing.assert_close(logits, base_logits, rtol=0, atol=1e-5)

    prompt = changed.clone()
    text_pos = int((batch["segment_ids"][0] == SEG_PROMPT).nonzero()[2])
    prompt[0, text_pos] = vocab.special("eos")
    h, logits = outputs(prompt)
    assert (h - base_h).abs().max() > 1e-3 and (logits - base_logits).abs().max() > 1e-3


def test_padding_does_not_change_a_sample(tiny_config, vocab):
    model = _model(tiny_config)
    batch = make_batch(vocab, n_vla=1, n_wm=0)
    vla = {k: v[:1] for k, v in batch.items()}
    pad = 9
    padded = dict(vla)
    padded["input_ids"] = torch.nn.functional.pad(vla["input_ids"], (0, pad), value=vocab.special("pad"))
    padded["segment_ids"] = torch.nn.functional.pad(vla["segment_ids"], (0, pad), value=0)
    padded["labels"] = torch.nn.functional.pad(vla["labels"], (0, pad), value=-100)
    with torch.no_grad():
        a, la = model(vla)
        b, lb = model(padded)
    assert a.item() == pytest.approx(b.item(), abs=1e-5)
    assert la["loss/action_l1"] == pytest.approx(lb["loss/action_l1"], abs=1e-6)


def test_bad_batches_name_the_cause(tiny_config, vocab):
    model = _model(tiny_config)
    batch = make_batch(vocab)
    nan = dict(batch, actions=batch["actions"].clone())
    nan["actions"][1, 0, 3] = float("nan")
    with pytest.raises(BadBatchError, match="NaN"):
        model(nan)
    big = dict(batch, input_ids=batch["input_ids"].clone())
    big["input_ids"][0, 0] = len(vocab)
    with pytest.raises(BadBatchError, match="vocabulary"):
        model(big)
    with pytest.raises(BadBatchError, match="missing"):
        model({k: v for k, v in batch.items() if k != "kind"})


def _overfit(model: RynnModel, batch, steps: int) -> dict[str, float]:
    model.train()
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(steps):
        loss, logs = model(batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
    return logs


def test_overfit_discrete_head(tiny_config, vocab):
    cfg = dataclasses.replace(tiny_config, loss=dataclasses.replace(tiny_config.loss, alpha=0.0))
    model = _model(cfg)
    logs = _overfit(model, make_batch(vocab, n_vla=2, n_wm=2), steps=70)  # from ~4.8 (log V)
    assert logs["loss/action_ce"] < 0.05 and logs["loss/image_ce"] < 0.05
    assert logs["acc/action_token"] == 1.0


def test_overfit_continuous_head(tiny_config, vocab):
    cfg = dataclasses.replace(tiny_config, loss=dataclasses.replace(tiny_config.loss, w_action=0.0, w_img=0.0))
    model = _model(cfg)
    logs = _overfit(model, make_batch(vocab, n_vla=3, n_wm=1), steps=100)  # from ~0.5
    assert logs["loss/action_l1"] < 0.05
