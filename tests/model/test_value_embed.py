"""State and action tokens that embed the value of their bin (rynn/model/value_embed.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from rynn.data.samples import SampleBuilder, SampleConfig
from rynn.model.config import RynnConfig, ValueEmbedConfig
from rynn.model.rynn_model import RynnModel
from rynn.model.value_embed import ValueEmbedding, value_features
from rynn.testing import TinySpec, tiny_config, tiny_tokenizers

SPEC = TinySpec(value_embed=True)


@pytest.fixture(scope="module")
def tok():
    return tiny_tokenizers(SPEC)


@pytest.fixture(scope="module")
def model(tok):
    torch.manual_seed(0)
    return RynnModel(tiny_config(SPEC, tok)).eval()


def vla_ids(tok, seed=0):
    rng = np.random.default_rng(seed)
    g = tok.vq.config.grid
    builder = SampleBuilder(tok, SampleConfig(history=2, chunk=SPEC.chunk_size))
    images = {v: rng.integers(0, SPEC.codebook_size, size=(2, g, g)) for v in SPEC.views}
    s = builder.vla("pick up the black bowl", rng.normal(size=8), images, rng.uniform(-1, 1, (SPEC.chunk_size, 7)))
    return torch.from_numpy(s.input_ids)[None]


def test_the_feature_value_is_the_bin_centre_the_tokenizer_decodes(tok):
    bins = np.arange(tok.state_action.n_bins)
    feats = value_features(torch.from_numpy(bins), tok.state_action.n_bins, frequencies=4)
    assert feats.shape == (len(bins), 9)
    np.testing.assert_allclose(feats[:, 0].numpy(), tok.state_action.normalized_from_bins(bins), atol=1e-6)
    # smooth in the value: a neighbouring bin is nearer than a far one, for every bin
    near = (feats[1:] - feats[:-1]).norm(dim=-1)  # (n - 1,)
    far = (feats - feats.roll(len(bins) // 2, 0)).norm(dim=-1)  # (n,)
    assert near.max() < far.min()


def test_value_terms_change_only_state_and_action_tokens(tok, model):
    ids = vla_ids(tok)
    plain = model.backbone.get_input_embeddings()(ids)[0]
    emb = model.embed(ids)[0]
    bins = torch.zeros_like(ids[0], dtype=torch.bool)
    for kind in ("state", "action"):
        lo, hi = tok.vocab.range(kind)
        bins |= (ids[0] >= lo) & (ids[0] < hi)
    assert bins.sum() == 8 + SPEC.chunk_size * 7
    assert torch.equal(emb[~bins], plain[~bins])
    assert (emb[bins] - plain[bins]).abs().amax(-1).min() > 1e-4
    # the same bin of state and action tokens gets its own kind's projection
    s0, a0 = tok.vocab.range("state")[0], tok.vocab.range("action")[0]
    pair = torch.tensor([[s0, a0]])
    extra = model.embed(pair) - model.backbone.get_input_embeddings()(pair)
    assert not torch.allclose(extra[0, 0], extra[0, 1])


def test_an_unfilled_value_layout_is_refused():
    with pytest.raises(ValueError, match="value_embed is enabled but its vocabulary ranges are not filled"):
        ValueEmbedding(ValueEmbedConfig(enabled=True), d_model=16)


def test_save_and_load_keep_the_value_terms_and_old_configs_read_as_off(tok, model, tmp_path):
    folder = model.save_pretrained(tmp_path / "m", tok)
    again = RynnModel.from_pretrained(folder).eval()
    ids = vla_ids(tok, seed=1)
    torch.testing.assert_close(again.embed(ids), model.embed(ids), rtol=0, atol=0)
    data = json.loads((folder / "config.json").read_text())
    assert data["value_embed"]["enabled"] is True
    del data["value_embed"]  # a folder written before the option existed
    assert RynnConfig.from_dict(data).value_embed.enabled is False


def test_cached_embedding_equals_the_whole_sequence(tok, model):
    """The policy feeds a prompt and then its template to a KV cache: the value terms must not depend on that."""
    ids = vla_ids(tok, seed=2)
    whole = model.embed(ids)
    cut = ids.shape[1] - 20
    pos = torch.arange(ids.shape[1])[None]
    tail = model.embed(ids[:, cut:], pos[:, cut:], past_ids=ids[:, :cut], past_pos=pos[:, :cut])
    torch.testing.assert_close(tail, whole[:, cut:], rtol=0, atol=0)
