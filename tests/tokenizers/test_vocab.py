"""Vocabulary: disjoint contiguous ranges, local <-> global maps, JSON round trip, mismatch errors."""

import numpy as np
import pytest
import torch

from rynn.tokenizers.vocab import MODALITIES, SPECIALS, Vocabulary, VocabularyMismatch

SIZES = {"text": 50, "image": 64, "state": 256, "action": 256}


@pytest.fixture
def vocab() -> Vocabulary:
    return Vocabulary(sizes=SIZES)


def test_ranges_are_contiguous_disjoint_and_cover_the_vocabulary(vocab):
    ids = [vocab.special(s) for s in SPECIALS]
    assert sorted(ids) == list(range(len(SPECIALS)))
    stop = len(SPECIALS)
    for m in MODALITIES:  # the layout [specials | text | image | state | action]
        start, end = vocab.range(m)
        assert start == stop and end - start == SIZES[m]
        stop = end
    assert len(vocab) == stop == len(SPECIALS) + sum(SIZES.values())


@pytest.mark.parametrize("container", [list, np.asarray, torch.tensor])
def test_local_global_round_trip_for_every_container(vocab, container):
    for m in MODALITIES:
        local = container([0, 1, SIZES[m] - 1])
        glob = vocab.to_global(m, local)
        assert int(glob[0]) == vocab.range(m)[0]
        assert [int(x) for x in vocab.to_local(m, glob)] == [0, 1, SIZES[m] - 1]
    assert vocab.to_global("image", 3) == vocab.range("image")[0] + 3


def test_out_of_range_ids_name_the_values_and_the_range(vocab):
    with pytest.raises(ValueError, match=r"local image ids must lie in \[0, 64\), got values in \[0, 64\]"):
        vocab.to_global("image", [0, 64])
    text_id = vocab.range("text")[0]
    with pytest.raises(ValueError, match="global action ids"):
        vocab.to_local("action", [text_id])
    with pytest.raises(KeyError, match="unknown modality 'depth'"):
        vocab.range("depth")
    with pytest.raises(KeyError, match="unknown special token 'cls'"):
        vocab.special("cls")


def test_is_modality_masks_each_range(vocab):
    ids = torch.arange(len(vocab))
    total = sum(int(vocab.is_modality(m, ids).sum()) for m in MODALITIES)
    assert total == len(vocab) - len(SPECIALS)
    assert vocab.is_modality("state", torch.tensor([vocab.range("state")[0]])).item()


def test_save_load_round_trip(vocab, tmp_path):
    path = vocab.save(tmp_path)
    assert path.name == "vocab.json"
    loaded = Vocabulary.load(tmp_path)
    assert loaded == vocab and loaded.range("action") == vocab.range("action")


def test_tampered_json_and_size_mismatch_fail_clearly(vocab, tmp_path):
    data = vocab.to_dict()
    data["ranges"]["image"] = [0, 1]
    with pytest.raises(VocabularyMismatch, match="disagree"):
        Vocabulary.from_dict(data)
    with pytest.raises(VocabularyMismatch, match="image: vocab has 64, tokenizers have 128"):
        vocab.verify({**SIZES, "image": 128})
    vocab.verify(SIZES)


def test_invalid_construction_is_refused():
    with pytest.raises(ValueError, match="must name exactly"):
        Vocabulary(sizes={"text": 5})
    with pytest.raises(ValueError, match="positive int"):
        Vocabulary(sizes={**SIZES, "text": 0})
    with pytest.raises(ValueError, match="missing"):
        Vocabulary(sizes=SIZES, specials=("pad", "bos"))
