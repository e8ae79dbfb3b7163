"""benchmarks/instruction_probe.py's table row and benchmarks/task_confusion.py's goal watching (RESULTS section 31)."""

from __future__ import annotations

import numpy as np
import pytest

from fixtures.benchmark_scripts import load_benchmark

instruction_probe = load_benchmark("instruction_probe")
task_confusion = load_benchmark("task_confusion")


def test_a_model_that_reads_the_instruction_is_closest_under_its_own_and_one_that_ignores_it_does_not_move():
    rng = np.random.default_rng(0)
    true = rng.uniform(-1, 1, size=(6, 7))
    own = np.array([0, 1, 2, 0, 1, 2])
    reads = np.repeat(true[:, None], 3, axis=1) + 0.5  # every other instruction is off by 0.5 ...
    reads[np.arange(6), own] = true  # ... and the own one is exact
    row = instruction_probe.summarise(reads, true, own, [0, 1, 2])
    assert row["own_error"] == 0.0 and row["other_error"] == pytest.approx(0.5)
    assert row["moved"] == pytest.approx(0.5) and row["own_closest"] == 1.0 and row["frames"] == 6
    ignores = np.repeat((true + 0.1)[:, None], 3, axis=1)  # the same action under every instruction
    row = instruction_probe.summarise(ignores, true, own, [0, 1, 2])
    assert row["moved"] == 0.0 and row["own_error"] == pytest.approx(row["other_error"])


def test_each_frame_is_read_under_every_instruction_in_order():
    """predictions(): one batch per frame, row j under instruction j, the frame's own images and state in every row."""

    class Source:
        task_strings, views = ["a", "b", "c"], ("agentview",)
        states = np.arange(8, dtype=np.float32).reshape(4, 2)

        def frames(self, view, rows):
            return np.full((len(rows), 2, 2, 3), rows[0], np.uint8)

    class Policy:
        resets = 0

        def reset(self):
            self.resets += 1

        def predict_action_chunk(self, obs):
            frame = obs["agentview"][:, 0, 0, 0].astype(float)  # (I,)
            which = np.array([Source.task_strings.index(t) for t in obs["task"]], float)
            assert (obs["state"] == obs["state"][0]).all()
            return np.stack([frame, which, obs["state"][:, 1], *np.zeros((4, 3))], axis=-1)[:, None]  # (I, 1, 7)

    policy = Policy()
    pred = instruction_probe.predictions(policy, Source(), [1, 3])
    assert pred.shape == (2, 3, 7) and policy.resets == 2  # a fresh history per frame
    np.testing.assert_array_equal(pred[..., 0], [[1, 1, 1], [3, 3, 3]])
    np.testing.assert_array_equal(pred[..., 1], [[0, 1, 2], [0, 1, 2]])
    np.testing.assert_array_equal(pred[..., 2], [[3, 3, 3], [7, 7, 7]])


def test_every_goal_task_shares_the_scene_and_the_watcher_notes_the_goals_that_held(monkeypatch):
    from rynn.sim.rollout import SimEnvFactory
    from rynn.sim.spec import load_suite

    suite = load_suite("goal")
    env = SimEnvFactory(render=False)("goal", 9)
    env.reset(seed=0, options={"init_state": 0})
    goals = task_confusion.shared_goals(suite, env)
    assert sorted(goals) == [t.index for t in suite.tasks]  # one scene: every task's goal can be checked
    spatial = load_suite("spatial")
    other = SimEnvFactory(render=False)("spatial", 0)
    other.reset(seed=0, options={"init_state": 0})
    assert 0 in task_confusion.shared_goals(spatial, other)

    class Policy:
        def __init__(self):
            self.calls = 0

        def reset(self):
            self.calls = 0

        def select_action(self, observation):
            self.calls += 1
            return np.zeros(7)

    held = {1: False}  # task 1's goal holds from the second step on
    monkeypatch.setattr("rynn.sim.predicates.goal_held", lambda world, goal: (held[1] and goal == goals[1],))
    watcher = task_confusion.GoalWatcher(Policy(), env, {1: goals[1], 2: goals[2]})
    watcher.select_action({})
    assert watcher.reached == set()
    held[1] = True
    watcher.select_action({})
    assert watcher.reached == {1} and watcher.calls == 2  # the wrapped policy acted every step
    assert len(watcher.trace) == 2 and watcher.trace[0][0].shape == (3,)  # the gripper's position, each step
    watcher.reset()
    assert watcher.reached == set() and watcher.calls == 0 and watcher.trace == []
    env.close(), other.close()
