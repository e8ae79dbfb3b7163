"""The rollout harness on a fake env: outcomes, failure reasons, latency, determinism, workers, reports."""

import json

import numpy as np
import pytest
from fixtures.fake_env import MAX_STEPS, SUCCESS_STEPS, chunking_factory, make_fake_env

from rynn.eval.episode import FAIL_NONFINITE, FAIL_TIMEOUT, FAIL_UNSTABLE, EpisodeSpec, episode_seed, run_episode
from rynn.eval.harness import FAIL_WORKER_DIED, run_episodes
from rynn.eval.policies import BuiltinPolicyFactory
from rynn.eval.report import latency_report, markdown_table, summarize, write_reports
from rynn.eval.results_file import EpisodeRecord
from rynn.sim.rollout import GOAL_HELD_INFO, SimEnvFactory, StepOutcome

RANDOM = BuiltinPolicyFactory("random")


def specs(tasks=(0, 1, 2, 3), n=2):
    return [EpisodeSpec("fake", t, i) for t in tasks for i in range(n)]


def test_outcomes_and_failure_reasons():
    results = run_episodes(specs(), RANDOM, make_fake_env, seed=1, progress=False)
    by = {(r.task, r.init_state): r for r in results}
    assert [(r.task, r.init_state) for r in results] == [(s.task, s.init_state) for s in specs()]
    assert by[0, 0].success and by[0, 0].steps == SUCCESS_STEPS and by[0, 0].failure is None
    assert not by[1, 0].success and by[1, 0].steps == MAX_STEPS and by[1, 0].failure == FAIL_TIMEOUT
    assert by[2, 0].failure == FAIL_TIMEOUT  # even init states do not blow up
    crash = by[2, 1]
    assert not crash.success and crash.steps == 2
    assert crash.failure.startswith("exception: RuntimeError: simulated physics blow-up (at ")
    assert "fake_env.py" in crash.failure
    assert by[3, 0].failure == FAIL_NONFINITE and by[3, 0].steps == 2


def test_same_seed_same_results_and_seed_matters():
    a = run_episodes(specs(), RANDOM, make_fake_env, seed=3, progress=False)
    b = run_episodes(specs(), RANDOM, make_fake_env, seed=3, progress=False)
    c = run_episodes(specs(), RANDOM, make_fake_env, seed=4, progress=False)
    assert [r.digest for r in a] == [r.digest for r in b]
    assert [r.record().steps for r in a] == [r.record().steps for r in b]
    assert [r.digest for r in a] != [r.digest for r in c]
    assert len({r.digest for r in a if r.task == 1}) == 2  # different init states, different rollouts


def test_episode_seed_depends_on_every_part():
    base = episode_seed(7, "spatial", 0, 0)
    others = {episode_seed(8, "spatial", 0, 0), episode_seed(7, "goal", 0, 0), episode_seed(7, "spatial", 1, 0),
              episode_seed(7, "spatial", 0, 1)}
    assert base not in others and len(others) == 4 and 0 <= base < 2**31


def test_chunk_latency_counts_only_new_chunks():
    (result,) = run_episodes([EpisodeSpec("fake", 1, 0)], chunking_factory, make_fake_env, progress=False)
    assert len(result.action_latencies_s) == MAX_STEPS
    assert len(result.chunk_latencies_s) == int(np.ceil(MAX_STEPS / 3))


def test_an_episode_keeps_its_timings_in_four_bytes_a_call():
    """The parent keeps every episode's timings until the report: as Python floats (32 bytes a call with the list
    slot) the 2000-episode soak's parent grew by 23 MiB, linearly; float32 arrays keep 4 bytes a call."""
    (result,) = run_episodes([EpisodeSpec("fake", 1, 0)], chunking_factory, make_fake_env, progress=False)
    lat = result.action_latencies_s
    assert isinstance(lat, np.ndarray) and lat.dtype == np.float32 and lat.nbytes == 4 * MAX_STEPS
    summary = latency_report([result, result])
    assert summary["per_action"]["n"] == 2 * MAX_STEPS
    assert summary["policy_time_s"] == pytest.approx(2 * float(lat.astype(np.float64).sum()))


def test_two_workers_equal_one_worker():
    one = run_episodes(specs(n=3), RANDOM, make_fake_env, seed=5, workers=1, progress=False)
    two = run_episodes(specs(n=3), RANDOM, make_fake_env, seed=5, workers=2, progress=False)
    assert [r.record().to_dict() | {"wall_time_s": 0, "policy_time_s": 0} for r in one] == [
        r.record().to_dict() | {"wall_time_s": 0, "policy_time_s": 0} for r in two
    ]


def test_reports(tmp_path):
    results = run_episodes(specs(), chunking_factory, make_fake_env, seed=1, progress=False)
    summary = summarize(results, {("fake", 0): "always wins"})
    task0 = summary["suites"]["fake"]["tasks"]["0"]
    assert task0["success_rate"] == 1.0 and task0["name"] == "always wins"
    assert summary["suites"]["fake"]["success_rate"] == pytest.approx(0.25)
    assert summary["latency"]["per_chunk"]["n"] > 0 and summary["latency"]["actions_per_s"] > 0
    paths = write_reports(tmp_path, results, summary, {"policy": "chunking"})
    data = json.loads(paths["json"].read_text())
    assert len(data["episodes"]) == len(results) and data["summary"]["episodes"] == len(results)
    assert {"suite", "task", "init_state", "success", "steps", "failure"} <= set(data["episodes"][0])
    table = paths["markdown"].read_text()
    assert table == markdown_table(summary) and "| fake | 0 | always wins | 100.0% |" in table
    assert "per chunk" in table
    assert paths["chart"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_worker_count():
    with pytest.raises(ValueError, match="workers >= 1, got 0"):
        run_episodes(specs(), RANDOM, make_fake_env, workers=0)


def broken_factory(env):
    raise OSError("checkpoint weights are corrupt")


def test_policy_that_cannot_be_built_fails_its_episodes_with_the_reason():
    results = run_episodes(specs(tasks=(0,), n=2), broken_factory, make_fake_env, progress=False)
    assert [r.success for r in results] == [False, False]
    expected = "setup failed: exception: OSError: checkpoint weights are corrupt"
    assert all(r.failure.startswith(expected) for r in results)


def test_a_dying_worker_fails_episodes_instead_of_hanging():
    results = run_episodes(specs(tasks=(0, 4), n=2), RANDOM, make_fake_env, workers=2, progress=False)
    assert len(results) == 4
    assert all(r.failure == FAIL_WORKER_DIED for r in results if r.task == 4)
    assert all(r.success for r in results if r.task == 0)  # the pool is rebuilt: the rest still runs


def test_markdown_has_a_mean_over_suites_row():
    results = run_episodes([EpisodeSpec("a", 0, 0), EpisodeSpec("b", 1, 0)], RANDOM, make_fake_env, progress=False)
    summary = summarize(results)
    assert summary["success_rate"] == pytest.approx(0.5) and set(summary["suites"]) == {"a", "b"}
    table = markdown_table(summary)
    assert "| **all** | | **mean over suites** | **50.0%** |" in table
    assert "| b | 1 | 1x timeout: max_steps reached without success |" in table


def test_mujoco_instability_warning_is_a_failure():
    results = run_episodes(specs(tasks=(5,), n=3), RANDOM, make_fake_env, progress=False)
    # the env (and its warning counters) is shared by the three episodes: only new warnings count
    assert [r.failure for r in results] == [FAIL_UNSTABLE, FAIL_TIMEOUT, FAIL_UNSTABLE] and results[0].steps == 2


def test_an_outcome_keeps_each_predicates_first_step_and_its_state_at_the_end():
    outcome = StepOutcome()
    outcome.track_goal({})  # an env that does not report its predicates leaves no record
    assert outcome.goal_first_step == [] and outcome.goal_final == []
    for step, held in enumerate([(False, False), (True, False), (False, False), (True, True)], start=1):
        outcome.steps = step
        outcome.track_goal({GOAL_HELD_INFO: held})
    assert outcome.goal_first_step == [2, 4] and outcome.goal_final == [True, True]
    outcome.steps = 5
    outcome.track_goal({GOAL_HELD_INFO: (False, True)})  # undone: the first step stays, the end says it
    assert outcome.goal_first_step == [2, 4] and outcome.goal_final == [False, True]


def test_a_two_step_task_records_how_far_each_episode_got(tmp_path):
    """On the suite's env, the expert reaches the long task's predicates in goal order and ends holding both; a
    policy that does nothing reaches neither. The report counts both, per predicate, in JSON and Markdown."""
    factory = SimEnvFactory(render=False)
    spec = [EpisodeSpec("long", 0, 0)]
    (expert,) = run_episodes(spec, BuiltinPolicyFactory("expert"), factory, progress=False)
    (noop,) = run_episodes(spec, BuiltinPolicyFactory("noop"), factory, progress=False)
    assert expert.success and expert.goal == ("Open(cabinet)", "In(red_block, cabinet)")
    first, then = expert.goal_first_step
    assert 0 < first < then == expert.steps and expert.goal_final == (True, True)
    assert noop.goal == expert.goal and noop.goal_first_step == (None, None) and noop.goal_final == (False, False)
    assert expert.record().goal_first_step == [first, then]
    summary = summarize([expert, noop])
    assert summary["suites"]["long"]["tasks"]["0"]["goal_progress"] == [
        {"predicate": "Open(cabinet)", "reached": 1, "held_at_end": 1, "episodes": 2},
        {"predicate": "In(red_block, cabinet)", "reached": 1, "held_at_end": 1, "episodes": 2}]
    assert "| long | 0 | Open(cabinet) | 1/2 | 1/2 |" in markdown_table(summary)


class _Crashing:
    """A policy whose first action raises."""

    def reset(self) -> None:
        pass

    def select_action(self, observation):
        raise RuntimeError("no action")


def test_an_episode_that_crashes_before_its_first_step_keeps_a_whole_goal_record():
    env = SimEnvFactory(render=False)("long", 0)
    result = run_episode(env, _Crashing(), EpisodeSpec("long", 0, 0), seed=1)
    assert result.failure.startswith("exception: RuntimeError: no action")
    assert result.goal_first_step == (None, None) and result.goal_final == (False, False)  # nothing held at reset
    back = EpisodeRecord.from_dict(result.record().to_dict(), "here")  # loads: one entry per predicate in each
    assert back.goal == list(result.goal)
