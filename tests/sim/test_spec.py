"""Suite files: all four parse, hold 10 tasks with LIBERO's step limits, and bad input names the valid values."""

import pytest

import rynn.sim as rs
from rynn.sim.spec import SuiteError, parse_suite

MAX_STEPS = {"spatial": 220, "object": 280, "goal": 300, "long": 520}


@pytest.mark.parametrize("suite", rs.list_suites())
def test_suite_loads_with_ten_tasks(suite):
    spec = rs.load_suite(suite)
    assert spec.name == suite
    assert len(spec.tasks) == 10
    assert all(t.max_steps == MAX_STEPS[suite] for t in spec.tasks)
    assert len({t.instruction for t in spec.tasks}) == 10
    assert [t.index for t in spec.tasks] == list(range(10))


def test_long_tasks_have_two_steps_and_object_suite_shares_one_layout():
    assert all(len(t.goal) == 2 for t in rs.load_suite("long").tasks)
    layouts = {t.entities for t in rs.load_suite("object").tasks}
    assert len(layouts) == 1
    assert len({t.goal for t in rs.load_suite("goal").tasks}) == 10


def test_unknown_suite_and_task_name_the_valid_ones():
    with pytest.raises(SuiteError, match="valid suites.*spatial"):
        rs.load_suite("kitchen")
    with pytest.raises(SuiteError, match="valid.*0:between_plate_and_bowl"):
        rs.load_suite("spatial").task(10)
    with pytest.raises(SuiteError, match="valid suites"):
        rs.make_env("nope", 0)
    with pytest.raises(SuiteError, match="unknown task 42 in suite 'goal'; valid: .*9:cylinder_in_bowl"):
        rs.make_env("goal", 42)
    with pytest.raises(ValueError, match=r"image_size must be an int in \[8, 640\], got 1000"):
        rs.make_env("goal", 0, image_size=1000)


def _raw(goal, kind="block"):
    return {"name": "t", "max_steps": 10,
            "scenes": {"s": {"a": {"kind": kind, "pos": [0.0, 0.0]}, "p": {"kind": "plate", "pos": [0.2, 0.0]}}},
            "tasks": [{"name": "x", "instruction": "do it", "scene": "s", "goal": goal}]}


def test_parse_accepts_a_valid_suite():
    spec = parse_suite(_raw(["On(a, p)"]))
    assert str(spec.tasks[0].goal[0]) == "On(a, p)"


@pytest.mark.parametrize("goal, message", [
    (["Under(a, p)"], "Name in"),
    (["On(a, q)"], "unknown entity 'q'"),
    (["On(a)"], "takes 2 argument"),
    (["In(a, p)"], "has no 'container'"),
    (["Open(a)"], "has no 'drawer'"),
    ([], "at least one predicate"),
])
def test_parse_rejects_bad_goals(goal, message):
    with pytest.raises(SuiteError, match=message):
        parse_suite(_raw(goal))


def test_parse_rejects_unknown_kind_and_regions_off_the_table():
    with pytest.raises(SuiteError, match="unknown kind 'teapot'"):
        parse_suite(_raw(["On(a, p)"], kind="teapot"))
    raw = _raw(["On(a, p)"])
    raw["scenes"]["s"]["a"] = {"kind": "block", "region": [0.0, 0.9, 0.0, 0.1]}
    with pytest.raises(SuiteError, match="inside the table"):
        parse_suite(raw)
