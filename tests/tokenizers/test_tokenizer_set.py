"""TokenizerSet: save/load round trip, fingerprint, and refusal of mismatched tokenizer files."""

import json
import shutil

import numpy as np
import pytest
import torch

from fixtures.rynn_data import fit_tokenizers
from rynn.tokenizers import TokenizerSet, VocabularyMismatch


def test_save_load_round_trip_keeps_vocab_and_fingerprint(tiny_tokenizers, tmp_path):
    tiny_tokenizers.save(tmp_path / "tok")
    assert sorted(p.name for p in (tmp_path / "tok").iterdir()) == ["state_action", "text", "vocab.json", "vq"]
    again = TokenizerSet.load(tmp_path / "tok")
    assert again.vocab == tiny_tokenizers.vocab
    assert again.fingerprint() == tiny_tokenizers.fingerprint()
    frames = np.random.default_rng(0).integers(0, 256, (2, 32, 32, 3), dtype=np.uint8)
    assert torch.equal(again.vq.encode(frames), tiny_tokenizers.vq.encode(frames))


def test_vocab_sizes_follow_the_tokenizers(tiny_tokenizers):
    v = tiny_tokenizers.vocab
    assert v.sizes == {"text": len(tiny_tokenizers.text), "image": 64, "state": 256, "action": 256}


def test_fingerprint_changes_with_any_tokenizer(synthetic_source, tiny_tokenizers):
    other = fit_tokenizers(synthetic_source, seed=1)  # same shapes, different VQ weights
    assert other.vocab == tiny_tokenizers.vocab
    assert other.fingerprint() != tiny_tokenizers.fingerprint()


def test_mismatched_vocab_file_is_refused_with_a_clear_error(tiny_tokenizers, tmp_path):
    d = tiny_tokenizers.save(tmp_path / "tok")
    data = json.loads((d / "vocab.json").read_text())
    data["sizes"]["image"] = 128
    data.pop("ranges")
    (d / "vocab.json").write_text(json.dumps(data))
    with pytest.raises(VocabularyMismatch, match="image: vocab has 128, tokenizer files in .* have 64"):
        TokenizerSet.load(d)


def test_missing_files_are_named(tiny_tokenizers, tmp_path):
    d = tiny_tokenizers.save(tmp_path / "tok")
    shutil.rmtree(d / "text")
    with pytest.raises(FileNotFoundError, match="text tokenizer file missing: .*text.model"):
        TokenizerSet.load(d)
    with pytest.raises(FileNotFoundError, match="tokenizer folder not found"):
        TokenizerSet.load(tmp_path / "nothing")
