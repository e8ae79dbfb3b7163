"""Each evaluation episode is isolated: a worker that segfaults costs only its own episode (reported with its
cause), the pool is rebuilt and the other episodes run; a policy calling sys.exit() fails only its episode."""

from __future__ import annotations

import pytest

from fixtures.fake_env import SUCCESS_STEPS, exiting_factory, make_fake_env  # spawned workers import it too
from rynn.eval.episode import EpisodeSpec
from rynn.eval.harness import FAIL_WORKER_DIED, run_episodes
from rynn.eval.policies import BuiltinPolicyFactory

RANDOM = BuiltinPolicyFactory("random")


@pytest.mark.parametrize("workers", [1, 2])
def test_a_segfault_costs_only_its_own_episode(workers):
    specs = [EpisodeSpec("fake", t, i) for t in (0, 6) for i in range(4)]  # task 6 dies in init states 1 and 3
    if workers == 1:  # in-process, a segfault would kill the test run: the pool is the isolation
        specs = [s for s in specs if not (s.task == 6 and s.init_state % 2)]
    results = run_episodes(specs, RANDOM, make_fake_env, seed=1, workers=max(workers, 1), progress=False)
    assert [(r.task, r.init_state) for r in results] == [(s.task, s.init_state) for s in specs]
    for r in results:
        if r.task == 6 and r.init_state % 2:
            assert not r.success and r.failure == FAIL_WORKER_DIED
        else:
            assert r.success and r.steps == SUCCESS_STEPS, r


def test_results_after_a_death_equal_a_run_without_it():
    clean = [EpisodeSpec("fake", t, i) for t in (0, 1) for i in range(3)]
    deadly = clean[:2] + [EpisodeSpec("fake", 6, 1)] + clean[2:]
    a = run_episodes(clean, RANDOM, make_fake_env, seed=2, workers=2, progress=False)
    b = [r for r in run_episodes(deadly, RANDOM, make_fake_env, seed=2, workers=2, progress=False) if r.task != 6]
    assert [r.digest for r in a] == [r.digest for r in b]


@pytest.mark.parametrize("workers", [1, 2])
def test_sys_exit_in_a_policy_fails_only_its_episode(workers):
    specs = [EpisodeSpec("fake", 0, i) for i in range(4)]
    results = run_episodes(specs, exiting_factory, make_fake_env, seed=1, workers=workers, progress=False)
    assert [r.success for r in results] == [True, False, True, False]
    assert all(r.failure.startswith("exception: SystemExit: 3") for r in results if r.init_state % 2)
