"""The pipeline runner: stages run in order, finished ones are skipped, changed ones re-run, broken ones stop."""

import json
import sys
from pathlib import Path

import pytest
import yaml

from rynn.config import ConfigError
from rynn.pipeline.stages import Runner, load_pipeline


def _recipe(tmp_path: Path, text: str = "hello", fail: bool = False) -> Path:
    write = (f"import pathlib,sys; p=pathlib.Path(sys.argv[1]); p.parent.mkdir(parents=True, exist_ok=True); "
             f"n=pathlib.Path(sys.argv[2]); n.write_text(n.read_text()+'x' if n.exists() else 'x'); "
             f"sys.exit(3) if {fail} else p.write_text(sys.argv[3])")
    data = {
        "out": str(tmp_path / "out"),
        "vars": {"text": text},
        "stages": [
            {"name": "make", "run": [sys.executable, "-c", write, "{out}/a.txt", "{out}/count_a", "{text}"],
             "outputs": ["{out}/a.txt"], "clean_on_change": False},
            {"name": "copy", "run": [sys.executable, "-c", write, "{out}/b.txt", "{out}/count_b", "{text}!"],
             "resume": ["--resume"], "outputs": ["{out}/b.txt"], "clean_on_change": False},
            {"name": "report", "builtin": "report", "args": {"dst": "{out}/report.md"}, "outputs": ["{out}/report.md"]},
        ],
    }
    path = tmp_path / "pipe.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _report(pipeline, args, stages):
    Path(args["dst"]).write_text(json.dumps(sorted(stages)))


def _run(path: Path, *overrides: str) -> dict:
    return Runner(load_pipeline(path, list(overrides)), {"report": _report}, log=lambda m: None).run()


def test_runs_in_order_then_skips_finished_stages(tmp_path):
    path = _recipe(tmp_path)
    _run(path)
    out = tmp_path / "out"
    assert (out / "b.txt").read_text() == "hello!"
    assert json.loads((out / "report.md").read_text()) == ["copy", "make"]
    _run(path)  # nothing changed: nothing runs again
    assert (out / "count_a").read_text() == "x" and (out / "count_b").read_text() == "x"


def test_changed_variable_reruns_that_stage_and_everything_after(tmp_path):
    path = _recipe(tmp_path)
    _run(path)
    _run(path, "vars.text=bye")
    out = tmp_path / "out"
    assert (out / "b.txt").read_text() == "bye!"
    assert (out / "count_a").read_text() == "xx" and (out / "count_b").read_text() == "xx"


def test_failed_stage_stops_and_is_not_marked_done(tmp_path):
    path = _recipe(tmp_path, fail=True)
    with pytest.raises(RuntimeError, match="stage 'make' failed with exit code 3"):
        _run(path)
    marker = json.loads((tmp_path / "out" / ".stages" / "make.json").read_text())
    assert marker["status"] == "started"


def test_unknown_placeholder_and_bad_stage_are_clear_errors(tmp_path):
    path = _recipe(tmp_path)
    data = yaml.safe_load(path.read_text())
    data["stages"][0]["run"].append("{nope}")
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="unknown placeholder 'nope'"):
        _run(path)
    data["stages"][0]["builtin"] = "report"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="exactly one of"):
        _run(path)


def test_only_runs_the_named_stages_with_the_fingerprints_of_a_full_run(tmp_path):
    path = _recipe(tmp_path)
    out = tmp_path / "out"
    Runner(load_pipeline(path), {"report": _report}, log=lambda m: None).run(only=["copy"])
    assert (out / "b.txt").read_text() == "hello!" and not (out / "a.txt").exists()
    _run(path)  # the full run does what is left and skips what --only finished
    assert (out / "count_a").read_text() == "x" and (out / "count_b").read_text() == "x"
    assert json.loads((out / "report.md").read_text()) == ["copy", "make"]
    with pytest.raises(ConfigError, match=r"unknown stage names \['nope'\]; this pipeline has \['make', 'copy'"):
        Runner(load_pipeline(path), {}, log=lambda m: None).run(only=["nope"])


def test_cli_only_option(tmp_path, capsys):
    from rynn.cli.pipeline import main

    path = _recipe(tmp_path)
    assert main([str(path), "--only", "make", "vars.text=cli"]) == 0
    out = tmp_path / "out"
    assert (out / "a.txt").read_text() == "cli" and not (out / "b.txt").exists()
    assert main([str(path), "--only"]) == 2
    assert "--only needs comma-separated stage names" in capsys.readouterr().err


def test_redo_runs_a_finished_stage_again_and_only_it(tmp_path):
    from rynn.cli.pipeline import main

    path = _recipe(tmp_path)
    out = tmp_path / "out"
    _run(path)
    assert main([str(path), "--only", "make,copy", "--redo", "copy"]) == 0  # make is done: skipped; copy runs again
    assert (out / "count_a").read_text() == "x" and (out / "count_b").read_text() == "xx"
    _run(path)  # the redo kept the fingerprint: a later run skips it
    assert (out / "count_b").read_text() == "xx"
    with pytest.raises(ConfigError, match=r"unknown stage names \['nope'\]"):
        Runner(load_pipeline(path), {}, log=lambda m: None).run(redo=["nope"])


def test_foreach_makes_one_stage_per_combination_in_order(tmp_path):
    from rynn.pipeline.stages import Pipeline

    p = Pipeline(out=str(tmp_path), vars={"n": "5"}, stages=[
        {"name": "eval_{run}_{head}", "foreach": [{"run": ["a", "b"], "head": ["x", "y"]}, {"run": "c", "head": "z"}],
         "run": ["eval", "--policy", "{out}/{run}", "--mode", "{head}", "--episodes", "{n}"],
         "outputs": ["{out}/eval/{run}_{head}"]},
        {"name": "last", "builtin": "results", "args": {"dst": "{out}/r"}}])
    assert [s.name for s in p.stages] == ["eval_a_x", "eval_a_y", "eval_b_x", "eval_b_y", "eval_c_z", "last"]
    c = p.stages[4]
    assert [p.fill(a) for a in c.run] == ["eval", "--policy", f"{tmp_path}/c", "--mode", "z", "--episodes", "5"]
    assert p.fill(c.outputs[0]) == f"{tmp_path}/eval/c_z"


@pytest.mark.parametrize("foreach, match", [
    ([], "foreach must be a non-empty list"), ({"run": "a"}, "foreach must be a non-empty list"),
    ([{"run": "a"}, {"run": "a"}], r"duplicate stage names \['eval_a'\]"),
])
def test_bad_foreach_is_a_clear_error(tmp_path, foreach, match):
    from rynn.pipeline.stages import Pipeline

    with pytest.raises(ConfigError, match=match):
        Pipeline(out=str(tmp_path), stages=[{"name": "eval_{run}", "foreach": foreach, "run": ["x", "{run}"]}])


def test_a_stage_that_failed_once_reports_the_time_of_both_attempts(tmp_path):
    from rynn.pipeline.stages import Pipeline

    flaky = ("import pathlib,sys,time; f=pathlib.Path(sys.argv[1]); time.sleep(0.3); ok=f.exists(); "
             "f.parent.mkdir(parents=True, exist_ok=True); f.touch(); sys.exit(0 if ok else 4)")
    p = Pipeline(out=str(tmp_path / "out"), stages=[
        {"name": "flaky", "run": [sys.executable, "-c", flaky, "{out}/flag"], "outputs": ["{out}/flag"],
         "clean_on_change": False}])
    with pytest.raises(RuntimeError, match="exit code 4"):
        Runner(p, {}, log=lambda m: None).run()
    first = json.loads((tmp_path / "out" / ".stages" / "flaky.json").read_text())
    assert first["status"] == "started" and first["seconds"] >= 0.3
    marker = Runner(p, {}, log=lambda m: None).run()["flaky"]
    assert marker["status"] == "done" and marker["seconds"] >= first["seconds"] + 0.3


REPO = Path(__file__).resolve().parents[2]
PIPELINE_RECIPES = ["demo.yaml", "ladder.yaml", "results.yaml", "results-suites.yaml", "act-spatial.yaml"]


@pytest.mark.parametrize("name", PIPELINE_RECIPES)
def test_shipped_pipeline_recipes_load_with_their_foreach_stages(name):
    """Every shipped pipeline recipe decodes (through the typed loader) and expands its foreach entries."""
    raw = yaml.safe_load((REPO / "recipes" / name).read_text())
    pipeline = load_pipeline(REPO / "recipes" / name)
    assert len(pipeline.stages) >= len(raw["stages"])
    for stage in pipeline.stages:
        assert "{" not in stage.name, stage.name  # foreach placeholders filled
        pipeline.fill(" ".join(stage.run))  # every placeholder is a variable
