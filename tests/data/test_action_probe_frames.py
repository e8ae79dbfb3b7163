"""benchmarks/action_probe.py's frame selection: every N-th episode, of one task, the first frames of each."""

from __future__ import annotations

import numpy as np
import pytest

from fixtures.benchmark_scripts import load_benchmark
from fixtures.rynn_data import synthetic_dataset, synthetic_source  # noqa: F401 - fixtures

action_probe = load_benchmark("action_probe")


def test_frames_of_every_episode_one_task_and_the_first_frames(synthetic_source):  # noqa: F811
    src = synthetic_source  # 4 episodes of 12 frames, one task each (0..3)
    bounds = [tuple(int(b) for b in src.episode_bounds[ep]) for ep in range(src.num_episodes)]
    assert action_probe.probe_frames(src, every=2) == [*range(bounds[0][0], bounds[0][1], 4),
                                                       *range(bounds[2][0], bounds[2][1], 4)]
    task = int(src.task_index[bounds[3][0]])
    assert action_probe.probe_frames(src, every=1, task=task, first_frames=3, frame_step=1) == [
        bounds[3][0], bounds[3][0] + 1, bounds[3][0] + 2]
    with pytest.raises(ValueError, match="no episode of task 9"):
        action_probe.probe_frames(src, every=1, task=9)


def test_axes_by_name_and_a_constant_prediction_has_no_correlation():
    assert action_probe.parse_axes("x,y,yaw") == [0, 1, 5]
    with pytest.raises(ValueError, match="among"):
        action_probe.parse_axes("x,twist")
    true = np.array([0.0, 0.0, 1.0, 0.0])
    demo_std, pred_std, corr, err = action_probe.axis_row(np.zeros(4), true)  # a dead head: the labels' median
    assert (pred_std, corr) == (0.0, None) and demo_std > 0.4 and err == 0.25
    assert action_probe.axis_row(true * 2, true)[2] == pytest.approx(1.0)
