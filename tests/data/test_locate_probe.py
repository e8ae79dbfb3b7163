"""benchmarks/locate_probe.py: which frames it probes, how it splits them, and its two probes' arithmetic."""

from __future__ import annotations

import json

import numpy as np
import torch

from fixtures.benchmark_scripts import load_benchmark
from fixtures.rynn_checkpoint import one_torch_thread, tiny_checkpoint  # noqa: F401 - fixtures
from fixtures.rynn_data import synthetic_dataset, synthetic_source  # noqa: F401 - fixtures
from rynn.constants import GRIPPER

locate_probe = load_benchmark("locate_probe")


def test_only_the_approach_is_probed_and_the_split_follows_the_init_states(synthetic_source):  # noqa: F811
    src = synthetic_source  # 4 episodes of 12 frames, one task each (0..3)
    tasks = [int(src.task_index[int(src.episode_bounds[ep][0])]) for ep in range(src.num_episodes)]
    # init states: 0 and 2 train; 31 is neither (below --test-from 40); 45 tests
    inits = {tasks[0]: [0], tasks[1]: [31], tasks[2]: [45], tasks[3]: [2]}
    frames, train = locate_probe.approach_frames(src, inits, every=1, test_from=40)
    by_episode = {ep: [t for t in frames if src.episode_bounds[ep][0] <= t < src.episode_bounds[ep][1]]
                  for ep in range(src.num_episodes)}
    assert by_episode[1] == [] and by_episode[0] and by_episode[2]
    for ep, rows in by_episode.items():
        start = int(src.episode_bounds[ep][0])
        if rows:  # every probed frame is before the episode's first close command, and the approach is whole
            assert rows == list(range(start, rows[-1] + 1))
            assert np.all(np.asarray(src.actions[start:rows[-1] + 1, GRIPPER]) <= 0)
            stop = int(src.episode_bounds[ep][1])
            assert rows[-1] + 1 == stop or src.actions[rows[-1] + 1, GRIPPER] > 0
    assert [bool(train[frames.index(by_episode[ep][0])]) for ep in (0, 2, 3)] == [True, False, True]
    # without --test-from the default keeps every init state not trained on for the test
    frames, train = locate_probe.approach_frames(src, inits, every=2, first_frames=3)
    assert len(frames) == 4 * 2 and train.sum() == 4  # frames 0 and 2 of each episode, two of them tested


def test_init_states_come_from_the_recording_s_progress_file(tmp_path):
    done = {"spatial/0/1": {"saved": True}, "spatial/0/0": {"saved": True}, "spatial/0/2": {"saved": False},
            "spatial/1/3": {"saved": True}, "object/0/5": {"saved": True}}
    (tmp_path / "record_progress.json").write_text(json.dumps({"done": done}))
    assert locate_probe.init_states(str(tmp_path), "spatial") == {0: [0, 1], 1: [3]}
    assert locate_probe.init_states(str(tmp_path / "none"), "spatial") == {}


def test_standardise_keeps_features_constant_over_training_finite():
    train = np.array([[1.0, 5.0], [3.0, 5.0]], np.float32)
    test = np.array([[2.0, 6.0]], np.float32)  # the second feature never moved in training
    x, xt = locate_probe.standardise(train, test)
    assert torch.allclose(x[:, 0], torch.tensor([-1.0, 1.0])) and torch.allclose(xt, torch.tensor([[0.0, 1.0]]))


def test_ridge_in_the_dual_recovers_a_linear_map():
    g = torch.Generator().manual_seed(0)
    x, w = torch.randn(40, 100, generator=g, dtype=torch.float64), torch.randn(100, 2, generator=g, dtype=torch.float64)
    xt = torch.randn(10, 100, generator=g, dtype=torch.float64)
    exact = torch.linalg.lstsq(x, x @ w).solution  # the minimum-norm solution of the underdetermined fit
    assert torch.allclose(locate_probe.ridge(x, x @ w, xt, 1e-9), xt @ exact, atol=1e-4)


def test_the_two_learned_probes_beat_the_mean_on_a_place_they_can_see():
    """A bright pixel's place in a 16 px image (both views): the CNN and the MLP recover it far better than the
    training mean does, so a probe row near the mean means the input lost the place, not that the probe failed."""
    g = torch.Generator().manual_seed(0)
    where = torch.randint(0, 16, (600, 2), generator=g)
    images = torch.zeros(600, 2, 16, 16, 3)
    images[torch.arange(600), :, where[:, 0], where[:, 1]] = 1.0
    x, y = images.reshape(600, -1), where.float()
    mean_error = (y[400:] - y[:400].mean(0)).abs().mean()
    cnn = (locate_probe.cnn(x[:400], y[:400], x[400:], steps=300, seed=0, views=2) - y[400:]).abs().mean()
    mlp = (locate_probe.mlp(x[:400], y[:400], x[400:], steps=300, seed=0) - y[400:]).abs().mean()
    assert cnn < 0.5 * mean_error and mlp < 0.8 * mean_error, (cnn, mlp, mean_error)


def test_features_are_the_pixels_the_image_tokens_and_the_backbone_states_of_each_frame(tiny_checkpoint,  # noqa: F811
                                                                                     synthetic_source):  # noqa: F811
    from rynn.policy import RynnPolicy

    src, frames = synthetic_source, [0, 5, 13]
    feats = locate_probe.features(str(tiny_checkpoint), src, frames)
    model = RynnPolicy.from_pretrained(tiny_checkpoint, mode="continuous").model
    d = model.config.backbone.hidden_size
    assert {k: v.shape[0] for k, v in feats.items()} == dict.fromkeys(locate_probe.INPUTS, 3)
    size = src.frames(src.views[0], np.array([0]))[0].size
    assert feats["pixels"].shape[1] == len(src.views) * size and feats["pixels"].max() <= 1.0
    tokens = feats["codes"].shape[1] // d
    assert feats["codes"].shape[1] == tokens * d == feats["backbone"].shape[1] and tokens > 0
    assert feats["prompt"].shape[1] % d == 0 and feats["prompt"].shape[1] > feats["backbone"].shape[1]
    assert not np.allclose(feats["backbone"][0], feats["backbone"][2])  # other frames, other states
