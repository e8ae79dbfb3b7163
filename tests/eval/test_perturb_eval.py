"""rynn-eval --perturb: one row per factor beside the clean row, on the same episodes, with intervals and drops."""

import json

import pytest

from rynn.cli.eval import main
from rynn.eval.evaluate import EvalConfig
from rynn.eval.metrics import wilson_interval


def test_expert_eval_writes_a_row_per_factor(tmp_path, capsys):
    out = tmp_path / "eval"
    args = ["--policy", "expert", "--suite", "spatial", "--tasks", "0", "--episodes", "2", "--perturb",
            "camera,robot_init", "--level", "3", "--image-size", "32", "--out", str(out), "--quiet"]
    assert main(args) == 0
    table = capsys.readouterr().out
    data = json.loads((out / "results.json").read_text())
    robust = data["summary"]["robustness"]
    assert list(robust["factors"]) == ["camera", "robot_init"] and robust["level"] == 3
    clean = [(e["task"], e["init_state"]) for e in data["episodes"]]
    for factor, row in robust["factors"].items():
        assert [(e["task"], e["init_state"]) for e in data["perturbed_episodes"][factor]] == clean
        assert row["episodes"] == 2 and row["success_rate"] == 1.0  # the expert acts from state
        assert row["ci95"] == list(wilson_interval(2, 2)) and row["drop"] == 0.0
    assert robust["clean"]["success_rate"] == 1.0 and robust["mean_over_factors"] == 1.0
    assert "| clean | 0 | 100.0% |" in table and "| robot_init | 3 | 100.0% |" in table and "+0.0 pt" in table
    assert (out / "results.md").read_text() in table
    assert (out / "robustness.png").stat().st_size > 0
    digests = {f: [e["digest"] for e in eps] for f, eps in data["perturbed_episodes"].items()}
    assert digests["camera"] == [e["digest"] for e in data["episodes"]]  # the expert never looks at the camera
    assert set(digests["robot_init"]).isdisjoint(digests["camera"])  # but starts elsewhere under robot_init


@pytest.mark.parametrize(("args", "message"), [
    (["--perturb", "camra"], "unknown perturbation factor(s) ['camra']; valid factors: ['camera',"),
    (["--perturb", "camera", "--level", "5"], "level must be an int in 0..3"),
    (["--perturb", "all", "--level", "0"], "expected --level 1..3 with --perturb"),
])
def test_bad_perturbation_arguments_are_named(tmp_path, capsys, args, message):
    base = ["--policy", "noop", "--suite", "spatial", "--out", str(tmp_path / "x"), "--quiet"]
    assert main(base + args) == 2
    assert message in capsys.readouterr().err


def test_all_expands_to_every_factor(tmp_path):
    from rynn.sim.perturb import FACTORS

    assert EvalConfig(policy="noop", out=tmp_path, perturb="all").perturb == FACTORS


@pytest.mark.slow
def test_perturbed_eval_is_the_same_on_one_and_two_workers(tmp_path):
    rows = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        args = ["--policy", "random", "--suite", "spatial", "--tasks", "1", "--episodes", "2", "--seed", "3",
                "--perturb", "robot_init", "--workers", str(workers), "--out", str(out), "--quiet"]
        assert main(args) == 0
        episodes = json.loads((out / "results.json").read_text())["perturbed_episodes"]["robot_init"]
        rows.append([(e["digest"], e["steps"]) for e in episodes])
    assert rows[0] == rows[1]
