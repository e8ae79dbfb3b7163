"""benchmarks/dagger_labels.py: the held-block frames and what they are labelled."""

import numpy as np

from fixtures.benchmark_scripts import load_benchmark
from rynn.constants import GRIPPER, GRIPPER_OPEN


def test_label_stats_counts_held_frames_labelled_open_and_open_rises():
    bench = load_benchmark("dagger_labels")
    states = np.zeros((4, 8), np.float32)
    states[:, 2] = [0.10, 0.10, 0.02, 0.10]  # the third is on the table
    states[:, 6:8] = [[0.02, 0.02], [0.02, 0.02], [0.02, 0.02], [0.06, 0.06]]  # the last is open
    actions = np.zeros((4, 7), np.float32)
    actions[:, GRIPPER] = [GRIPPER_OPEN, 1.0, GRIPPER_OPEN, GRIPPER_OPEN]
    actions[:, 2] = [0.0, 0.9, 0.0, 0.9]  # the last one is an open-gripper rise; the second is closed
    stats = bench.label_stats(states, actions)
    assert stats == {"frames": 4, "held_frames": 2, "held_labelled_open": 0.5, "open_rise_labels": 0.25}
    assert bench.label_stats(states[3:], actions[3:])["held_labelled_open"] is None


def test_the_replay_s_helpers_read_one_state_and_the_ranges():
    bench = load_benchmark("dagger_labels")
    state = np.zeros(8, np.float32)
    state[2], state[6:8] = 0.10, 0.02
    assert bench.held_looking(state) and not bench.held_looking(np.zeros(8, np.float32))
    assert bench._ints("0-2") == [0, 1, 2] and bench._ints("0,3,6,9") == [0, 3, 6, 9]


def test_check_labeller_solves_and_agrees_on_one_episode():
    stats = load_benchmark("dagger_labels").check_labeller("spatial", [3], [0])
    assert stats["labeller_solved"] == stats["episodes"] == 1
    assert stats["same_gripper"] >= 0.9 and stats["same_translation"] >= 0.8 and stats["expert_steps"] > 20
