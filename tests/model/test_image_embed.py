"""Image-token embeddings from the VQ codebook and the 2-D code grid (rynn/model/image_embed.py)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from rynn.data.samples import SampleBuilder, SampleConfig
from rynn.model.image_embed import codebook_vectors, image_grid_index
from rynn.model.rynn_model import RynnModel
from rynn.testing import TinySpec, tiny_config, tiny_tokenizers

SPEC = TinySpec(image_embed=("codebook", "pos2d"))


@pytest.fixture(scope="module")
def tok():
    return tiny_tokenizers(SPEC)


@pytest.fixture(scope="module")
def model(tok):
    torch.manual_seed(0)
    m = RynnModel(tiny_config(SPEC, tok)).eval()
    m.set_codebook(codebook_vectors(tok.vq))
    return m


def vla_sample(tok, seed=0):
    rng = np.random.default_rng(seed)
    g = tok.vq.config.grid
    builder = SampleBuilder(tok, SampleConfig(history=2, chunk=SPEC.chunk_size))
    images = {v: rng.integers(0, SPEC.codebook_size, size=(2, g, g)) for v in SPEC.views}
    return builder.vla("pick up the black bowl", rng.normal(size=8), images, rng.uniform(-1, 1, (SPEC.chunk_size, 7)))


def test_grid_index_counts_codes_from_each_boi(tok):
    s = vla_sample(tok)
    ids = torch.from_numpy(s.input_ids)[None]
    grid = image_grid_index(ids, torch.arange(ids.shape[1])[None], tok.vocab.special("boi"))[0]
    lo, hi = tok.vocab.range("image")
    is_img = (ids[0] >= lo) & (ids[0] < hi)
    g2 = tok.vq.config.grid ** 2
    frames = 2 * len(SPEC.views)
    assert is_img.sum() == frames * g2
    assert grid[is_img].tolist() == list(range(g2)) * frames  # row-major place of every code, frame by frame


def test_codebook_vectors_are_the_ones_the_decoder_sees(tok):
    vectors = codebook_vectors(tok.vq)
    assert vectors.shape == (SPEC.codebook_size, tok.vq.config.code_dim)
    codes = torch.arange(SPEC.codebook_size)[None]
    assert torch.equal(vectors, tok.vq.quantizer.get_output_from_indices(codes)[0])


def test_image_terms_change_only_image_tokens_and_follow_the_codebook(tok, model):
    s = vla_sample(tok)
    ids = torch.from_numpy(s.input_ids)[None]
    plain = model.backbone.get_input_embeddings()(ids)
    emb = model.embed(ids)
    lo, hi = tok.vocab.range("image")
    is_img = (ids[0] >= lo) & (ids[0] < hi)
    assert torch.equal(emb[0, ~is_img], plain[0, ~is_img])
    assert (emb[0, is_img] - plain[0, is_img]).abs().amax(-1).min() > 1e-3
    # Two codes with the same codebook vector differ only by their token embeddings.
    book = model.image_embed.codebook.clone()
    model.image_embed.codebook[1] = model.image_embed.codebook[0]
    pair = torch.tensor([[tok.vocab.special("boi"), lo, lo + 1]])
    extra = model.embed(pair) - model.backbone.get_input_embeddings()(pair)
    pos = model.image_embed.row.weight[0] + model.image_embed.col.weight
    torch.testing.assert_close(extra[0, 1] - pos[0], extra[0, 2] - pos[1])
    model.image_embed.codebook.copy_(book)
    with pytest.raises(ValueError, match="expected codebook vectors of shape"):
        model.set_codebook(torch.zeros(3, 3))


def test_save_and_load_keeps_the_codebook(tok, model, tmp_path):
    folder = model.save_pretrained(tmp_path / "m", tok)
    again = RynnModel.from_pretrained(folder).eval()
    assert torch.equal(again.image_embed.codebook, model.image_embed.codebook)
    ids = torch.from_numpy(vla_sample(tok).input_ids)[None]
    torch.testing.assert_close(again.embed(ids), model.embed(ids))


def test_an_unfilled_layout_is_refused(tok):
    from rynn.config import ConfigError
    from rynn.model.config import ImageEmbedConfig, RynnConfig

    config = RynnConfig(image_embed=ImageEmbedConfig(codebook=True)).with_vocab(len(tok.vocab))
    with pytest.raises(ConfigError, match="tokenizer layout is not filled in"):
        RynnModel(config)
