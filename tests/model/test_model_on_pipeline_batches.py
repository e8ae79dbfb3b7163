"""RynnModel on the batches the data pipeline builds (SampleBuilder + MixedDataset + Collator), not on hand-made
ones: the loss terms, padding, and the action-attention rule hold on the layout training really feeds it."""

from __future__ import annotations

import pytest
import torch

from fixtures.rynn_data import synthetic_dataset, synthetic_source, tiny_tokenizers, token_cache  # noqa: F401
from rynn.constants import KIND_VLA, KIND_WM, SEG_ACTION, SEG_PAD, VIEWS
from rynn.data.dataset import Collator, MixedDataset
from rynn.data.samples import SampleBuilder, SampleConfig
from rynn.model.config import BackboneConfig, ContinuousHeadConfig, RynnConfig
from rynn.model.rynn_model import RynnModel

K = 3


@pytest.fixture(scope="module")
def batch(tiny_tokenizers, synthetic_source, token_cache) -> dict[str, torch.Tensor]:
    """Two VLA and two world-model samples of the synthetic dataset, collated (so rows are padded)."""
    builder = SampleBuilder(tiny_tokenizers, SampleConfig(history=2, chunk=K, views=VIEWS))
    ds = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.5, seed=0)
    kinds = ds.kinds()
    rows = [i for i in range(len(ds)) if kinds[i] == KIND_VLA][:2] + [i for i in range(len(ds))
                                                                       if kinds[i] == KIND_WM][:2]
    return Collator(tiny_tokenizers.vocab.special("pad"))([ds[i] for i in rows])


@pytest.fixture(scope="module")
def model(tiny_tokenizers) -> RynnModel:
    torch.manual_seed(0)
    config = RynnConfig(vocab_size=len(tiny_tokenizers.vocab), chunk_size=K, history=2, views=VIEWS,
                        backbone=BackboneConfig(hidden_size=64, num_layers=2, num_heads=4, intermediate_size=128),
                        head=ContinuousHeadConfig(hidden_size=32, num_layers=1, num_heads=4))
    return RynnModel(config).eval()


def test_every_loss_term_is_fed_by_a_collated_batch(model, batch):
    assert set(batch["kind"].tolist()) == {KIND_VLA, KIND_WM}
    lengths = (batch["segment_ids"] != SEG_PAD).sum(1)
    assert len(set(lengths.tolist())) > 1, "the batch should mix lengths, so that rows are padded"
    loss, logs = model(batch)
    assert torch.isfinite(loss)
    assert logs["loss/action_ce"] > 1.0 and logs["loss/image_ce"] > 1.0 and logs["loss/action_l1"] > 0.05
    loss.backward()
    grad = model.backbone.get_input_embeddings().weight.grad
    used = torch.unique(batch["input_ids"])
    assert grad is not None and (grad[used].abs().sum(1) > 0).float().mean() > 0.9  # the tokens fed are trained
    model.zero_grad(set_to_none=True)


@torch.no_grad()
def test_a_row_alone_equals_the_row_in_its_padded_batch(model, batch):
    full = model.hidden_states(batch["input_ids"], batch["segment_ids"])
    for row in range(len(batch["input_ids"])):
        n = int((batch["segment_ids"][row] != SEG_PAD).sum())
        alone = model.hidden_states(batch["input_ids"][row : row + 1, :n], batch["segment_ids"][row : row + 1, :n])
        torch.testing.assert_close(full[row : row + 1, :n], alone, rtol=0, atol=1e-5)


@torch.no_grad()
def test_the_last_action_step_is_blind_to_the_first_on_a_pipeline_sample(model, batch, tiny_tokenizers):
    ids, seg = batch["input_ids"][:1], batch["segment_ids"][:1]
    lo, hi = tiny_tokenizers.vocab.range("action")
    first = ((seg[0] == SEG_ACTION) & (ids[0] >= lo) & (ids[0] < hi)).nonzero().squeeze(1)
    last = (seg[0] == SEG_ACTION + K - 1).nonzero().squeeze(1)
    assert len(first) > 0 and len(last) > 0
    base = model.hidden_states(ids, seg)[0, last]
    changed = ids.clone()
    changed[0, first] = lo + (changed[0, first] - lo + 7) % (hi - lo)
    torch.testing.assert_close(model.hidden_states(changed, seg)[0, last], base, rtol=0, atol=1e-5)
