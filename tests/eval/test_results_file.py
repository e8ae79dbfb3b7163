"""results.json, typed (rynn.eval.results_file): a round trip, and errors that name the file and the fault."""

from __future__ import annotations

import json

import pytest

from rynn.eval.results_file import EpisodeRecord, EvalResults, ResultsFileError


def _episode(**over):
    base = dict(suite="spatial", task=1, init_state=40, seed=9, success=True, steps=31, failure=None,
                digest="ab12", policy_time_s=0.5, wall_time_s=1.0)
    return EpisodeRecord(**{**base, **over})


def test_round_trip_keeps_every_field(tmp_path):
    results = EvalResults({"policy": "expert", "suite": "spatial"}, {"success_rate": 0.5},
                          [_episode(), _episode(init_state=41, success=False, failure="timeout: x")],
                          {"light": [_episode(init_state=40)]})
    back = EvalResults.load(results.save(tmp_path).parent)
    assert back == results
    assert EvalResults.load(tmp_path / "results.json") == results  # the file itself, too


@pytest.mark.parametrize("content, message", [
    ("not json", "is not JSON"),
    ('{"config": {}, "summary": {}}', r"lacks \['episodes'\]"),
    ('{"config": {}, "summary": {}, "episodes": [{"suite": "s"}]}', "episode 0: episode lacks"),
    ('{"config": {}, "summary": {}, "episodes": "x"}', "episodes must be a list"),
])
def test_a_bad_file_is_named_with_its_fault(tmp_path, content, message):
    (tmp_path / "results.json").write_text(content)
    with pytest.raises(ResultsFileError, match=message) as info:
        EvalResults.load(tmp_path)
    assert str(tmp_path / "results.json") in str(info.value)


def test_a_file_written_before_the_goal_record_loads_and_a_ragged_record_is_refused(tmp_path):
    results = EvalResults({}, {}, [_episode(goal=["Open(cabinet)", "In(red_block, cabinet)"],
                                            goal_first_step=[12, None], goal_final=[True, False])])
    assert EvalResults.load(results.save(tmp_path).parent) == results
    data = results.to_dict()
    for name in ("goal", "goal_first_step", "goal_final"):
        old = json.loads(json.dumps(data))
        for gone in ("goal", "goal_first_step", "goal_final"):
            del old["episodes"][0][gone]
        (tmp_path / "results.json").write_text(json.dumps(old))
        assert EvalResults.load(tmp_path).episodes[0].goal == []  # an older file: no record, still loads
        ragged = json.loads(json.dumps(data))
        ragged["episodes"][0][name] = ragged["episodes"][0][name][:1]
        (tmp_path / "results.json").write_text(json.dumps(ragged))
        with pytest.raises(ResultsFileError, match="goal fields differ in length"):
            EvalResults.load(tmp_path)


def test_a_mistyped_field_and_a_missing_file_are_named(tmp_path):
    data = EvalResults({}, {}, [_episode()]).to_dict()
    data["episodes"][0]["task"] = "one"
    (tmp_path / "results.json").write_text(json.dumps(data))
    with pytest.raises(ResultsFileError, match="task must be int, got 'one'"):
        EvalResults.load(tmp_path)
    with pytest.raises(ResultsFileError, match="written by rynn-eval"):
        EvalResults.load(tmp_path / "nothing")
