"""Model folders: save -> load gives identical outputs; mismatched vocabularies are refused; local LM resizing."""

from __future__ import annotations

import dataclasses

import pytest
import torch
from synthetic_batches import make_batch

from rynn.model.backbone import backbone_hf_config, build_backbone
from rynn.model.config import BackboneConfig
from rynn.model.pretrained import CheckpointMismatchError, load_pretrained
from rynn.model.rynn_model import RynnModel
from rynn.testing import TinySpec, tiny_tokenizers
from rynn.tokenizers import TokenizerSet


@pytest.fixture(scope="module")
def tokenizers() -> TokenizerSet:
    return tiny_tokenizers(TinySpec(codebook_size=32))


def test_save_load_gives_identical_outputs(tiny_config, tokenizers, tmp_path):
    cfg = tiny_config.with_vocab(len(tokenizers.vocab), tokenizers.fingerprint())
    torch.manual_seed(0)
    model = RynnModel(cfg).eval()
    batch = make_batch(tokenizers.vocab)
    model.save_pretrained(tmp_path / "ckpt", tokenizers)
    loaded, loaded_tok = load_pretrained(tmp_path / "ckpt")
    loaded.eval()
    assert loaded.config == cfg
    assert loaded_tok.fingerprint() == tokenizers.fingerprint()
    with torch.no_grad():
        (l0, logs0), (l1, logs1) = model(batch), loaded(batch)
        h0 = model.hidden_states(batch["input_ids"], batch["segment_ids"])
        h1 = loaded.hidden_states(batch["input_ids"], batch["segment_ids"])
    assert torch.equal(h0, h1) and l0.item() == l1.item() and logs0 == logs1
    assert RynnModel.from_pretrained(tmp_path / "ckpt").config == cfg


def test_load_refuses_tokenizers_from_another_vocabulary(tiny_config, tokenizers, tmp_path):
    cfg = tiny_config.with_vocab(len(tokenizers.vocab), tokenizers.fingerprint())
    RynnModel(cfg).save_pretrained(tmp_path / "ckpt", tokenizers)
    other = tiny_tokenizers(TinySpec(codebook_size=64))
    other.save(tmp_path / "ckpt" / "tokenizers")  # a different tokenizer set dropped into the folder
    with pytest.raises(CheckpointMismatchError, match="vocab"):
        load_pretrained(tmp_path / "ckpt")


def test_load_refuses_retrained_tokenizers_of_the_same_size(tiny_config, tokenizers, tmp_path):
    cfg = tiny_config.with_vocab(len(tokenizers.vocab), tokenizers.fingerprint())
    RynnModel(cfg).save_pretrained(tmp_path / "ckpt", tokenizers)
    tiny_tokenizers(TinySpec(codebook_size=32, seed=1)).save(tmp_path / "ckpt" / "tokenizers")  # same sizes, new weights
    with pytest.raises(CheckpointMismatchError, match="fingerprint"):
        load_pretrained(tmp_path / "ckpt")


def test_save_refuses_a_tokenizer_set_of_another_size(tiny_config, tokenizers, tmp_path):
    model = RynnModel(tiny_config.with_vocab(len(tokenizers.vocab) + 1))
    with pytest.raises(CheckpointMismatchError, match="vocab_size"):
        model.save_pretrained(tmp_path / "ckpt", tokenizers)


def test_pretrained_backbone_is_resized_with_mean_rows_and_reloads_alone(tiny_config, vocab, tmp_path):
    small = 50
    lm = build_backbone(backbone_hf_config(BackboneConfig(hidden_size=64, num_layers=1, num_heads=4), small), "sdpa")
    lm.save_pretrained(tmp_path / "lm")
    old_rows = lm.get_input_embeddings().weight[:small].detach().clone()
    cfg = dataclasses.replace(
        tiny_config, backbone=BackboneConfig(kind="pretrained", pretrained_path=str(tmp_path / "lm"))
    )
    model = RynnModel(cfg)
    emb = model.backbone.get_input_embeddings().weight.detach()
    assert emb.shape[0] == len(vocab)
    torch.testing.assert_close(emb[:small], old_rows)
    torch.testing.assert_close(emb[small:], old_rows.mean(0).expand(len(vocab) - small, -1))
    out_w = model.backbone.get_output_embeddings().weight.detach()
    assert out_w.shape[0] == len(vocab)

    model.save_pretrained(tmp_path / "ckpt")
    (tmp_path / "lm" / "config.json").unlink()  # the source folder is gone: the checkpoint must suffice
    loaded, _ = load_pretrained(tmp_path / "ckpt")
    batch = make_batch(vocab)
    with torch.no_grad():
        assert model.eval()(batch)[0].item() == loaded.eval()(batch)[0].item()
