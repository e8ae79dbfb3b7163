"""Mixed dataset, collate and the seeded episode split."""

import numpy as np
import pytest
import torch

from fixtures.rynn_data import synthetic_dataset, synthetic_source, tiny_tokenizers, token_cache  # noqa: F401
from rynn.constants import IGNORE_INDEX, KIND_VLA, KIND_WM, SEG_PAD
from rynn.data.dataset import Collator, MixedDataset, split_episodes
from rynn.data.samples import SampleBuilder, SampleConfig
from rynn.model.mask import build_attention_mask


@pytest.fixture
def builder(tiny_tokenizers):
    return SampleBuilder(tiny_tokenizers, SampleConfig(history=2, chunk=5))


def test_split_is_seeded_disjoint_and_complete():
    train, val = split_episodes(20, 0.2, seed=0)
    assert len(val) == 4 and not set(train) & set(val) and sorted(train + val) == list(range(20))
    assert split_episodes(20, 0.2, seed=0) == (train, val)
    assert split_episodes(20, 0.2, seed=1) != (train, val)
    assert split_episodes(3, 0.01, seed=0)[1] != []  # asked for validation: at least one episode
    assert split_episodes(5, 0.0, seed=0) == ([0, 1, 2, 3, 4], [])
    with pytest.raises(ValueError, match="val_fraction must be in"):
        split_episodes(5, 1.0, seed=0)


def test_mixed_dataset_is_deterministic_and_mixes_at_the_ratio(synthetic_source, token_cache, builder):
    n = synthetic_source.num_frames
    a = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.5, seed=0)
    b = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.5, seed=0)
    assert len(a) == 2 * n  # every frame as a VLA item, and as many world-model items
    for i in (0, 7, len(a) - 1):
        assert np.array_equal(a[i].input_ids, b[i].input_ids) and a[i].kind == b[i].kind
    assert (a.kinds() == KIND_WM).mean() == 0.5
    assert (MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.0).kinds() == KIND_VLA).all()
    assert (MixedDataset(synthetic_source, token_cache, builder, wm_ratio=1.0).kinds() == KIND_WM).all()
    quarter = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.25, seed=0)
    assert len(quarter) == n + round(n / 3) and abs((quarter.kinds() == KIND_WM).mean() - 0.25) < 0.02
    other = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.25, seed=1)
    assert not np.array_equal(quarter.rows, other.rows)  # the seed picks which frames anchor world-model items


def test_every_training_frame_is_a_vla_sample_each_epoch(synthetic_source, token_cache, builder):
    """The old split fixed each frame's kind once per run, so at wm_ratio 0.5 half the frames never taught the
    policy. Over two epochs of the training sampler every frame must be a VLA sample at least once."""
    from rynn.training.data import StepBatches

    ds = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.5, seed=0)
    sampler = StepBatches(len(ds), batch_size=4, seed=0, start=0, rank=0, world=1)
    seen = [i for g in range(2 * len(ds) // 4) for i in sampler.batch(g)]
    vla_rows = {int(ds.rows[i]) for i in seen if not ds.is_wm[i]}
    assert vla_rows == set(synthetic_source.rows_of_episodes(range(synthetic_source.num_episodes)).tolist())


def test_items_read_the_right_frames_and_pad_at_episode_edges(synthetic_source, token_cache, builder):
    ds = MixedDataset(synthetic_source, token_cache, builder, episodes=[1], wm_ratio=0.0)
    start, stop = synthetic_source.episode_bounds[1]
    first = ds[0]  # frame 0 of episode 1: history repeats it
    manual = builder.vla(
        synthetic_source.task(start), synthetic_source.states[start],
        {v: token_cache.codes(v, [start, start]) for v in builder.config.views},
        synthetic_source.actions[start : start + 5],
    )
    assert np.array_equal(first.input_ids, manual.input_ids)
    last = ds[len(ds) - 1]  # last frame: 4 chunk steps past the end are padded and masked
    assert last.action_mask.tolist() == [True, False, False, False, False]
    assert np.allclose(last.actions[1:], last.actions[0])
    wm = MixedDataset(synthetic_source, token_cache, builder, episodes=[1], wm_ratio=1.0)
    item = wm[len(wm) - 1]  # anchored at the last frame -> predicts it from the one before
    target = builder.vocab.to_global("image", token_cache.codes("agentview", stop - 1).reshape(-1))
    assert np.array_equal(item.labels[item.labels != IGNORE_INDEX][:16], target)


def test_collate_pads_to_the_longest_and_follows_the_contract(synthetic_source, token_cache, builder, tiny_tokenizers):
    ds = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.5, seed=0)
    kinds = ds.kinds()
    items = [ds[int(np.flatnonzero(kinds == KIND_VLA)[0])], ds[int(np.flatnonzero(kinds == KIND_WM)[0])]]
    pad = tiny_tokenizers.vocab.special("pad")
    batch = Collator(pad)(items)
    t = max(len(s.input_ids) for s in items)
    assert set(batch) == {"input_ids", "labels", "segment_ids", "kind", "actions", "action_mask"}
    assert batch["input_ids"].shape == (2, t) and batch["input_ids"].dtype == torch.long
    assert batch["actions"].shape == (2, 5, 7) and batch["actions"].dtype == torch.float32
    assert batch["action_mask"].dtype == torch.bool and batch["kind"].tolist() == [KIND_VLA, KIND_WM]
    short = int(np.argmin([len(s.input_ids) for s in items]))
    n = len(items[short].input_ids)
    assert (batch["input_ids"][short, n:] == pad).all() and (batch["segment_ids"][short, n:] == SEG_PAD).all()
    assert (batch["labels"][short, n:] == IGNORE_INDEX).all()
    assert not batch["action_mask"][1].any()
    assert Collator(pad, pad_to_multiple_of=64)(items)["input_ids"].shape[1] % 64 == 0
    assert build_attention_mask(batch["segment_ids"]).shape == (2, 1, t, t)


def test_dataloader_with_workers_yields_the_same_batches(synthetic_source, token_cache, builder, tiny_tokenizers):
    """Two worker processes (spawned: this test process may have rendered with EGL) give the batches the main
    process gives, in the same order: the dataset pickles into the workers and reopens its cache there."""
    ds = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.5, seed=0)

    def batches(workers: int) -> list[dict[str, torch.Tensor]]:
        loader = torch.utils.data.DataLoader(
            ds, batch_size=4, shuffle=True, collate_fn=Collator(tiny_tokenizers.vocab.special("pad")),
            generator=torch.Generator().manual_seed(0), num_workers=workers,
            multiprocessing_context="spawn" if workers else None)
        return [b for b, _ in zip(loader, range(3))]

    here, there = batches(0), batches(2)
    assert len(there) == 3 and there[0]["input_ids"].shape[0] == 4
    for a, b in zip(here, there, strict=True):
        assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert int(there[0]["input_ids"].max()) < len(tiny_tokenizers.vocab)


def test_bad_arguments(synthetic_source, token_cache, builder):
    with pytest.raises(ValueError, match="wm_ratio must be in"):
        MixedDataset(synthetic_source, token_cache, builder, wm_ratio=1.5)


def test_dataset_pickles_without_copying_the_cache(synthetic_source, token_cache, builder):
    import pickle

    ds = MixedDataset(synthetic_source, token_cache, builder, wm_ratio=0.5, seed=0)
    blob = pickle.dumps(ds)
    again = pickle.loads(blob)
    assert np.array_equal(again[3].input_ids, ds[3].input_ids)
    assert b"LeRobotDataset" not in blob and b"VQTokenizer" not in blob
    text_model = len(builder.text.model_proto)  # the sentencepiece model travels once
    assert len(blob) < text_model + 50_000
