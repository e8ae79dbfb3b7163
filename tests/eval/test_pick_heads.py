"""rynn-pick-heads (rynn.eval.pick_heads): each task's best mode, every paraphrase mapped, and refusals that name
the file or the setting that makes candidates incomparable."""

from __future__ import annotations

import pytest

from rynn.cli.pick_heads import main as pick_main
from rynn.eval.pick_heads import format_picked, pick_heads
from rynn.eval.results_file import EpisodeRecord, EvalResults
from rynn.policy import PolicyConfig
from rynn.sim.spec import load_suite

SUITE = "spatial"


def _results(folder, mode, successes, **config_over):
    """A results.json of `mode` with successes[task] successes out of 3 episodes per task (init states 0-2)."""
    episodes = [EpisodeRecord(suite=SUITE, task=task, init_state=i, seed=i, success=i < n, steps=10,
                              failure=None if i < n else "timeout", digest="0", policy_time_s=0.0, wall_time_s=0.0)
                for task, n in enumerate(successes) for i in range(3)]
    config = {"policy": "runs/x/refit", "suite": SUITE, "tasks": list(range(len(successes))), "episodes": 3,
              "first_init_state": 0, "seed": 7, "perturb": "", "policy_options": {"mode": mode}, **config_over}
    EvalResults(config, {}, episodes).save(folder)
    return folder


@pytest.fixture
def two(tmp_path):
    (tmp_path / "c").mkdir(), (tmp_path / "d").mkdir()
    return (_results(tmp_path / "c", "continuous", [3, 0, 1]), _results(tmp_path / "d", "discrete", [1, 2, 1]))


def test_each_task_takes_its_best_mode_and_a_tie_goes_to_the_first_listed(two):
    picked = pick_heads(two)
    assert [row["mode"] for row in picked["tasks"]] == ["continuous", "discrete", "continuous"]
    assert picked["tasks"][1]["successes"] == {"continuous": 0, "discrete": 2}
    assert [row["mode"] for row in pick_heads(two[::-1])["tasks"]] == ["continuous", "discrete", "discrete"]
    suite = load_suite(SUITE)
    for row in picked["tasks"]:
        spec = suite.task(row["task"])
        for instruction in (spec.instruction, *spec.paraphrases):
            assert picked["task_modes"][instruction] == row["mode"]
    assert picked["picked_from"]["init_states"] == [0, 2]


def test_the_written_file_is_what_the_policy_reads(two, tmp_path, capsys):
    out = tmp_path / "picked" / "heads.json"
    assert pick_main([str(two[0]), str(two[1] / "results.json"), "--out", str(out)]) == 0
    assert "discrete" in capsys.readouterr().out
    config = PolicyConfig(mode="continuous", task_modes=str(out))
    suite = load_suite(SUITE)
    assert config.mode_of(suite.task(1).instruction) == "discrete"
    assert config.mode_of(suite.task(0).instruction) == "continuous"
    assert config.mode_of("an instruction no task has") == "continuous"  # unlisted: the config's own mode
    assert config.modes == {"continuous", "discrete"}


@pytest.mark.parametrize("change, message", [
    ({"policy": "runs/y/other"}, "share their policy"),
    ({"first_init_state": 40}, "share their first_init_state"),
    ({"policy_options": {"mode": "discrete", "task_modes": "x.json"}}, r"policy options \['task_modes'\] cannot"),
    ({"perturb": "light"}, "perturbed evaluation"),
])
def test_incomparable_candidates_are_refused_by_name(two, change, message):
    _results(two[1], "discrete", [1, 2, 1], **change)
    with pytest.raises(ValueError, match=message):
        pick_heads(two)


def test_one_candidate_or_one_mode_twice_is_refused(two, tmp_path):
    with pytest.raises(ValueError, match="at least two"):
        pick_heads(two[:1])
    (tmp_path / "c2").mkdir()
    with pytest.raises(ValueError, match=r"another way \(mode or options\); got \['continuous', 'continuous'\]"):
        pick_heads([two[0], _results(tmp_path / "c2", "continuous", [0, 0, 0])])


def test_a_candidates_other_options_go_with_the_tasks_it_wins(two, tmp_path):
    """The same head ensembled is a candidate of its own: the tasks it wins get {"mode", option}, and the policy
    reads that entry as the options of those episodes."""
    (tmp_path / "te").mkdir()
    ensembled = _results(tmp_path / "te", "continuous", [2, 1, 3],
                         policy_options={"mode": "continuous", "temporal_ensemble": 0.01, "device": "cpu"})
    picked = pick_heads([*two, ensembled])
    label = "continuous temporal_ensemble=0.01"  # the run's device is not an option of the pick
    assert [row["mode"] for row in picked["tasks"]] == ["continuous", "discrete", label]
    assert picked["tasks"][2]["successes"] == {"continuous": 1, "discrete": 1, label: 3}
    suite = load_suite(SUITE)
    assert picked["task_modes"][suite.task(2).instruction] == {"mode": "continuous", "temporal_ensemble": 0.01}
    assert picked["task_modes"][suite.task(1).instruction] == "discrete"
    header, *rows = format_picked(picked).splitlines()  # a long label keeps the columns aligned
    assert {len(line) - len(r["mode"]) for line, r in zip(rows, picked["tasks"])} == {len(header) - len("picked")}
    out = tmp_path / "picked.json"
    assert pick_main([*map(str, (*two, ensembled)), "--out", str(out)]) == 0
    config = PolicyConfig(mode="discrete", task_modes=str(out))
    assert config.for_task(suite.task(2).instruction).temporal_ensemble == 0.01
    assert config.for_task(suite.task(0).instruction).temporal_ensemble is None
    assert config.mode_of(suite.task(2).instruction) == "continuous"


@pytest.mark.parametrize("value, message", [
    ({"put it away": "greedy"}, "every mode must be one of"),
    ("no/such/file.json", "cannot read 'no/such/file.json'"),
    (["continuous"], "must map instructions"),
])
def test_bad_task_modes_are_named(value, message):
    with pytest.raises(ValueError, match=message):
        PolicyConfig(task_modes=value)
