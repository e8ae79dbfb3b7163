"""Pretokenized cache: codes equal the VQ encoder's, index back to episodes, refusal of other tokenizers."""

import numpy as np
import pytest
import torch

from fixtures.rynn_data import fit_tokenizers, synthetic_dataset, synthetic_source, tiny_tokenizers, token_cache  # noqa: F401
from rynn.constants import VIEWS
from rynn.data.cache import CacheMismatchError, TokenCache, build_cache
from rynn.data.lerobot_io import DatasetFeatureError, LeRobotSource
from rynn.data.synthetic import make_synthetic_dataset


def test_codes_equal_the_encoder_on_every_view(token_cache, synthetic_source, tiny_tokenizers):
    vq = tiny_tokenizers.vq
    rows = np.array([0, 5, synthetic_source.num_frames - 1])
    for view in VIEWS:
        expected = vq.encode(vq.resize(synthetic_source.frames(view, rows)))
        assert torch.equal(torch.from_numpy(token_cache.codes(view, rows)), expected)
    assert token_cache.codes("wrist", 3).shape == (4, 4)
    assert token_cache._codes[("agentview", 0)].dtype == np.uint16 and token_cache.shifts == 0


def test_index_maps_rows_back_to_episode_and_frame(token_cache, synthetic_source):
    assert token_cache.num_frames == synthetic_source.num_frames
    assert np.array_equal(token_cache.episode_index, synthetic_source.episode_index)
    assert np.array_equal(token_cache.frame_index, synthetic_source.frame_index)
    assert np.array_equal(token_cache.episode_bounds, synthetic_source.episode_bounds)


def test_reopening_checks_the_tokenizers(token_cache, synthetic_source, tiny_tokenizers):
    again = TokenCache.open(token_cache.dir, tiny_tokenizers, synthetic_source)
    assert again.fingerprint == tiny_tokenizers.fingerprint()
    other = fit_tokenizers(synthetic_source, seed=7)
    with pytest.raises(CacheMismatchError, match="built with tokenizers .* rebuild it with rynn-pretokenize"):
        TokenCache.open(token_cache.dir, other)
    with pytest.raises(CacheMismatchError, match="built with tokenizers"):
        build_cache(synthetic_source, other, token_cache.dir, progress=False)


def test_rebuild_with_overwrite_and_missing_cache(synthetic_source, tmp_path):
    tok = fit_tokenizers(synthetic_source, seed=3)
    built = build_cache(synthetic_source, tok, tmp_path / "c", progress=False)
    reused = build_cache(synthetic_source, tok, tmp_path / "c", progress=False)
    assert np.array_equal(built.codes("wrist", [1, 2]), reused.codes("wrist", [1, 2]))
    other = fit_tokenizers(synthetic_source, seed=4)
    assert build_cache(synthetic_source, other, tmp_path / "c", overwrite=True, progress=False).fingerprint == \
        other.fingerprint()
    with pytest.raises(FileNotFoundError, match="no complete token cache"):
        TokenCache(tmp_path / "none")


def test_dataset_missing_features_or_other_dataset_is_refused(token_cache, tmp_path):
    root = tmp_path / "one_view"
    make_synthetic_dataset(root, num_episodes=1, episode_length=3, image_size=32, views=("agentview",))
    with pytest.raises(DatasetFeatureError, match=r"lacks feature\(s\) \['observation.images.wrist'\]"):
        LeRobotSource(root)
    one_view = LeRobotSource(root, views=("agentview",))
    with pytest.raises(CacheMismatchError, match="was built from dataset"):
        token_cache.check_dataset(one_view)
    with pytest.raises(FileNotFoundError, match="not a LeRobotDataset"):
        LeRobotSource(tmp_path / "nothing")


def test_video_datasets_decode_to_the_same_frames_as_image_datasets(tmp_path):
    make_synthetic_dataset(tmp_path / "img", num_episodes=2, episode_length=5, image_size=32, seed=5)
    make_synthetic_dataset(tmp_path / "vid", num_episodes=2, episode_length=5, image_size=32, seed=5, use_videos=True)
    img, vid = LeRobotSource(tmp_path / "img"), LeRobotSource(tmp_path / "vid")
    assert vid.dataset.meta.video_keys and not img.dataset.meta.video_keys
    rows = np.array([0, 4, 5, 9])  # both episodes' first and last frames
    a, b = img.frames("wrist", rows).astype(float), vid.frames("wrist", rows).astype(float)
    assert b.shape == a.shape and np.abs(a - b).mean() < 8  # lossy codec, same frames
    assert np.abs(a[0] - b[3]).mean() > np.abs(a[3] - b[3]).mean()  # and in the right order


def test_shift_images_moves_the_content_and_repeats_the_edge():
    from rynn.data.cache import shift_images

    img = np.zeros((1, 8, 8, 3), np.uint8)
    img[0, 2, 3] = 200  # one bright pixel at row 2, column 3
    moved = shift_images(img, dx=2, dy=-1)
    assert moved.shape == img.shape and moved[0, 1, 5, 0] == 200 and moved.sum() == 3 * 200
    edge = np.arange(8, dtype=np.uint8)[None, None, :, None].repeat(8, 1).repeat(3, 3)  # columns 0..7
    assert shift_images(edge, dx=3, dy=0)[0, 0, :4, 0].tolist() == [0, 0, 0, 0]  # the left edge repeats
    assert shift_images(img, 0, 0) is img


def test_shifted_variants_encode_each_episode_moved_as_one(synthetic_source, tiny_tokenizers, tmp_path):
    """rynn-pretokenize --shifts 1: variant 0 is the plain cache; variant 1 encodes every frame of an episode moved by
    the same (dx, dy), so a sample's history and a world-model pair move together."""
    from rynn.data.cache import episode_shift, shift_images

    cache = build_cache(synthetic_source, tiny_tokenizers, tmp_path / "c", progress=False, shifts=1, shift_px=3,
                        seed=5)
    plain = build_cache(synthetic_source, tiny_tokenizers, tmp_path / "p", progress=False)
    assert cache.shifts == 1 and np.array_equal(cache.codes("agentview", np.arange(10)),
                                                plain.codes("agentview", np.arange(10)))
    vq = tiny_tokenizers.vq
    for ep in (0, 1):
        rows = np.arange(*synthetic_source.episode_bounds[ep])[:3]
        dx, dy = episode_shift(5, 1, ep, 3)
        frames = shift_images(np.array(vq.resize(synthetic_source.frames("wrist", rows))), dx, dy)
        assert np.array_equal(cache.codes("wrist", rows, variant=1), vq.encode(frames).numpy())
    shifts = {episode_shift(5, 1, ep, 3) for ep in range(synthetic_source.num_episodes)}
    assert len(shifts) > 1 and all(max(abs(a), abs(b)) <= 3 for a, b in shifts)
    with pytest.raises(ValueError, match="holds shift variants 0..1, got variant 2"):
        cache.codes("wrist", 0, variant=2)
    with pytest.raises(CacheMismatchError, match="holds 1 shifted variants per frame, but 2 were asked"):
        build_cache(synthetic_source, tiny_tokenizers, tmp_path / "c", progress=False, shifts=2)


def test_augmented_dataset_uses_every_variant(synthetic_source, tiny_tokenizers, tmp_path):
    from rynn.data.dataset import MixedDataset
    from rynn.data.samples import SampleBuilder, SampleConfig

    cache = build_cache(synthetic_source, tiny_tokenizers, tmp_path / "c", progress=False, shifts=1, shift_px=3)
    builder = SampleBuilder(tiny_tokenizers, SampleConfig(history=2, chunk=5))
    plain = MixedDataset(synthetic_source, cache, builder, wm_ratio=0.5)
    aug = MixedDataset(synthetic_source, cache, builder, wm_ratio=0.5, augment=True)
    n = len(plain)
    assert len(aug) == 2 * n and aug.variant[:n].max() == 0 and aug.variant[n:].min() == 1
    assert np.array_equal(aug.rows[n:], plain.rows) and np.array_equal(aug.is_wm[n:], plain.is_wm)
    assert np.array_equal(aug[3].input_ids, plain[3].input_ids)
    assert not all(np.array_equal(aug[n + i].input_ids, plain[i].input_ids) for i in range(0, n, 7))
    plain_cache = build_cache(synthetic_source, tiny_tokenizers, tmp_path / "p", progress=False)
    with pytest.raises(ValueError, match="needs a token cache with shifted variants"):
        MixedDataset(synthetic_source, plain_cache, builder, augment=True)


def test_a_head_refit_extracts_the_recorded_frames_of_an_augmented_run(synthetic_source, tiny_tokenizers, tmp_path):
    from torch.utils.data import ConcatDataset

    from rynn.data.dataset import MixedDataset
    from rynn.data.samples import SampleBuilder, SampleConfig
    from rynn.training.head_refit import policy_items

    cache = build_cache(synthetic_source, tiny_tokenizers, tmp_path / "c", progress=False, shifts=2, shift_px=3)
    builder = SampleBuilder(tiny_tokenizers, SampleConfig(history=2, chunk=5))
    plain = MixedDataset(synthetic_source, cache, builder, wm_ratio=0.5)
    aug = ConcatDataset([MixedDataset(synthetic_source, cache, builder, wm_ratio=0.5, augment=True)])
    recorded, every = policy_items(aug), policy_items(aug, shifted=True)
    assert [i for _, i in recorded] == [i for _, i in policy_items(plain)]  # variant 0 comes first, unchanged
    assert len(every) == 3 * len(recorded) and {int(aug.datasets[0].variant[i]) for _, i in every} == {0, 1, 2}
    assert not any(aug.datasets[0].is_wm[i] for _, i in every)
