"""Datasets recorded elsewhere, read through a feature mapping (data.features): LIBERO-format names, one camera.

The datasets are written here with LeRobot's writer and rynn's feature spec (rynn.data.synthetic), the features
renamed: LIBERO's `observation.images.image` / `observation.images.wrist_image` and 8-D state, and an SO-100-like
arm with one camera (`observation.images.laptop`) and 6-D state and action.
"""

import contextlib
import types

import numpy as np
import pytest

from fixtures.rynn_data import tiny_vq_config
from rynn.config import ConfigError, from_dict
from rynn.constants import ACTION, OBS_STATE, TASK, image_key
from rynn.data.cache import CacheMismatchError, TokenCache, build_cache
from rynn.data.lerobot_io import DatasetFeatureError, LeRobotSource, parse_features
from rynn.data.synthetic import SYNTHETIC_TASKS, synthetic_features

LIBERO = {"agentview": "observation.images.image", "wrist": "observation.images.wrist_image"}
SO100 = {"agentview": "observation.images.laptop"}


def write_renamed(root, cameras, state_dim, action_dim, episodes=2, length=5, size=32, seed=0):
    """A LeRobotDataset with rynn's feature spec under other names; returns {camera key: frames (N, H, W, 3)}."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    spec = synthetic_features(size, views=("camera",))
    features = {key: dict(spec[image_key("camera")]) for key in cameras}
    features[OBS_STATE] = {**spec[OBS_STATE], "shape": (state_dim,)}
    features[ACTION] = {**spec[ACTION], "shape": (action_dim,)}
    ds = LeRobotDataset.create(repo_id="test/renamed", fps=10, features=features, root=root, use_videos=False)
    rng = np.random.default_rng(seed)
    written = {key: [] for key in cameras}
    for ep in range(episodes):
        for _ in range(length):
            frame = {key: rng.integers(0, 256, (size, size, 3), dtype=np.uint8) for key in cameras}
            for key in cameras:
                written[key].append(frame[key])
            frame[OBS_STATE] = rng.uniform(-1, 1, state_dim).astype(np.float32)
            frame[ACTION] = rng.uniform(-1, 1, action_dim).astype(np.float32)
            frame[TASK] = SYNTHETIC_TASKS[ep % len(SYNTHETIC_TASKS)]
            ds.add_frame(frame)
        ds.save_episode()
    ds.finalize()
    return {key: np.stack(frames) for key, frames in written.items()}


@pytest.fixture(scope="module")
def libero(tmp_path_factory):
    root = tmp_path_factory.mktemp("features") / "libero_like"
    return root, write_renamed(root, list(LIBERO.values()), state_dim=8, action_dim=7)


@pytest.fixture(scope="module")
def so100(tmp_path_factory):
    root = tmp_path_factory.mktemp("features") / "so100_like"
    return root, write_renamed(root, list(SO100.values()), state_dim=6, action_dim=6, seed=1)


def tokenizers_for(source, **state_action):
    import torch

    from rynn.tokenizers import StateActionConfig, StateActionTokenizer, TextConfig, TextTokenizer, TokenizerSet
    from rynn.tokenizers import VQTokenizer

    torch.manual_seed(0)
    sa = StateActionTokenizer.fit(source.states, source.actions, StateActionConfig(**state_action))
    text = TextTokenizer.train(source.task_strings, TextConfig(vocab_size=300, max_tokens=24))
    return TokenizerSet.build(VQTokenizer(tiny_vq_config()).eval(), text, sa)


def test_libero_names_are_read_through_the_mapping(libero):
    root, written = libero
    with pytest.raises(DatasetFeatureError) as err:
        LeRobotSource(root)  # rynn's own names: not in this dataset
    msg = str(err.value)
    assert "lacks feature(s) ['observation.images.agentview', 'observation.images.wrist']" in msg
    assert "observation.images.image (image, [32, 32, 3])" in msg and "observation.state (float32, [8])" in msg
    source = LeRobotSource(root, features=LIBERO)
    rows = np.array([0, 3, 7])
    assert np.array_equal(source.frames("agentview", rows), written[LIBERO["agentview"]][rows])
    assert np.array_equal(source.frames("wrist", rows), written[LIBERO["wrist"]][rows])
    assert source.image_shape("wrist") == (32, 32, 3)
    assert source.states.shape == (10, 8) and source.actions.shape == (10, 7) and source.num_episodes == 2
    assert source.view_features() == LIBERO


def test_a_mapping_that_does_not_fit_names_the_dataset_features(libero):
    root, _ = libero
    with pytest.raises(DatasetFeatureError) as err:
        LeRobotSource(root, features={**LIBERO, "wrist": "observation.images.wrist"})
    msg = str(err.value)
    assert "lacks feature(s) ['observation.images.wrist'] (mapped from 'wrist' -> 'observation.images.wrist')" in msg
    for key in ("observation.images.image", "observation.images.wrist_image", "observation.state", "action"):
        assert key in msg
    with pytest.raises(DatasetFeatureError, match=r"mapped from 'state' -> 'observation.joints'"):
        LeRobotSource(root, features={**LIBERO, "state": "observation.joints"})
    with pytest.raises(DatasetFeatureError, match=r"names \['agentveiw'\], which are neither the views"):
        LeRobotSource(root, features={"agentveiw": "observation.images.image"})
    with pytest.raises(DatasetFeatureError, match="state feature 'observation.images.image' must be a 1-D numeric"):
        LeRobotSource(root, features={**LIBERO, "state": "observation.images.image"})
    with pytest.raises(DatasetFeatureError, match=r"feature 'observation.state' \(view 'wrist'\) must be an image"):
        LeRobotSource(root, features={**LIBERO, "wrist": "observation.state"})


def test_the_cache_records_its_features_and_refuses_another_mapping(libero, tmp_path):
    root, _ = libero
    source = LeRobotSource(root, features=LIBERO)
    tok = tokenizers_for(source)
    cache = build_cache(source, tok, tmp_path / "c", progress=False)
    assert TokenCache(tmp_path / "c").features == LIBERO
    assert np.array_equal(cache.codes("agentview", [0, 1]),
                          tok.vq.encode(tok.vq.resize(source.frames("agentview", np.array([0, 1])))).numpy())
    swapped = LeRobotSource(root, features={"agentview": LIBERO["wrist"], "wrist": LIBERO["agentview"]})
    with pytest.raises(CacheMismatchError, match="encoded view 'agentview' from 'observation.images.image', not "
                                                 "'observation.images.wrist_image'"):
        build_cache(swapped, tok, tmp_path / "c", progress=False)
    with pytest.raises(CacheMismatchError, match="encoded view"):
        TokenCache.open(tmp_path / "c", tok, swapped)
    assert build_cache(swapped, tok, tmp_path / "c", overwrite=True, progress=False).features == swapped.view_features()


def test_one_camera_six_dim_dataset_trains_through_a_mixed_dataset(so100, tmp_path):
    from rynn.data.dataset import MixedDataset
    from rynn.data.samples import SampleBuilder, SampleConfig

    root, written = so100
    source = LeRobotSource(root, views=("agentview",), features=SO100)
    assert source.states.shape == (10, 6) and source.actions.shape == (10, 6)
    with pytest.raises(ValueError, match="action_keep_dims entry 6 out of range for action dim 6"):
        tokenizers_for(source)  # the default keeps rynn's gripper dimension (index 6) as is
    tok = tokenizers_for(source, action_keep_dims=())
    cache = build_cache(source, tok, tmp_path / "c", progress=False)
    assert cache.views == ("agentview",) and cache.features == SO100
    builder = SampleBuilder(tok, SampleConfig(history=2, views=("agentview",), chunk=3))
    ds = MixedDataset(source, cache, builder, wm_ratio=0.5, seed=0)
    assert len(ds) == 2 * source.num_frames
    vla, wm = ds[0], ds[len(ds) - 1]
    assert vla.actions.shape == (3, 6)
    assert np.allclose(vla.actions[0], tok.state_action.normalize("action", source.actions[0]))
    assert wm.kind != vla.kind


def test_recipe_features_reach_the_sources_and_dims_are_checked(libero, so100, tmp_path):
    from rynn.model.config import RynnConfig
    from rynn.training.data import build_training_data
    from rynn.training.recipe import DataConfig

    cfg = from_dict(DataConfig, {"features": LIBERO})
    assert cfg.features == LIBERO and DataConfig().features == {}
    root, _ = libero
    tok = tokenizers_for(LeRobotSource(root, features=LIBERO))
    tok.save(tmp_path / "tok")
    acc = types.SimpleNamespace(main_process_first=contextlib.nullcontext, is_main_process=False)
    cfg = DataConfig(datasets=(str(root),), tokenizers=str(tmp_path / "tok"), cache_dir=str(tmp_path / "cache"),
                     features=LIBERO, held_out_fraction=0.5)
    data = build_training_data(cfg, RynnConfig(), seed=0, acc=acc)
    assert len(data.train) > 0 and len(data.held_out) > 0
    assert TokenCache(tmp_path / "cache" / root.name).features == LIBERO
    with pytest.raises(DatasetFeatureError, match="lacks feature"):  # the mapping left out: rynn's names
        build_training_data(DataConfig(cfg.datasets, cfg.tokenizers, cfg.cache_dir), RynnConfig(), 0, acc)
    one_camera = RynnConfig(views=("agentview",))
    so_root, _ = so100
    cfg = DataConfig(datasets=(str(so_root),), tokenizers=str(tmp_path / "tok"), cache_dir=str(tmp_path / "cache"),
                     features=SO100)
    with pytest.raises(ConfigError, match=r"its state \('observation.state'\) has 6 dims, but the tokenizers' "
                                          "state has 8"):
        build_training_data(cfg, one_camera, seed=0, acc=acc)


def test_parse_features():
    assert parse_features(["agentview=observation.images.image", "state=observation.state"]) == {
        "agentview": "observation.images.image", "state": "observation.state"}
    with pytest.raises(ValueError, match="NAME=KEY"):
        parse_features(["agentview"])


def test_tokenize_cli_takes_the_mapping(libero, tmp_path):
    from rynn.cli.pretokenize import main

    root, _ = libero
    tokenizers_for(LeRobotSource(root, features=LIBERO)).save(tmp_path / "tok")
    argv = ["--dataset", str(root), "--tokenizers", str(tmp_path / "tok"), "--out", str(tmp_path / "c"),
            "--no-progress"]
    assert main([*argv, "--features", *(f"{k}={v}" for k, v in LIBERO.items())]) == 0
    assert TokenCache(tmp_path / "c").features == LIBERO
    assert main(argv) != 0  # without the mapping: rynn's names, which this dataset lacks
