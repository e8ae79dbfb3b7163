"""Every console script reports an expected error in one line on stderr, naming the bad value, with exit 2;
`--debug` gives the traceback instead (rynn.cli._startup.run_cli)."""

from __future__ import annotations

from pathlib import Path

import pytest

from rynn.cli import eval as eval_cli, imagine, pipeline, pretokenize, record, train, train_tokenizers
from rynn.config import ConfigError

REPO = Path(__file__).resolve().parents[2]


def cases(tmp: Path) -> list[tuple[str, object, list[str], str]]:
    """(name, main, argv, a string the one line must contain)."""
    recipe = str(REPO / "recipes" / "tiny-cpu.yaml")
    return [
        ("train: a value of the wrong type", train.main, [recipe, "train.steps=abc"], "train.steps"),
        ("train: an unknown key", train.main, [recipe, "train.stepz=3"], "stepz"),
        ("train: a string where a list is expected", train.main, [recipe, "model.views=agentview"], "model.views"),
        ("tokenizer: an unknown key", train_tokenizers.main,
         ["build", "--config", str(REPO / "tokenizers" / "tiny.yaml"), "--dataset", str(tmp / "none"),
          "--out", str(tmp / "tok"), "vq_train.stepz=3"], "stepz"),
        ("tokenize: missing folders", pretokenize.main,
         ["--dataset", str(tmp / "nodata"), "--tokenizers", str(tmp / "notok"), "--out", str(tmp / "c")], "notok"),
        ("eval: no such policy", eval_cli.main,
         ["--policy", str(tmp / "nockpt"), "--suite", "spatial", "--out", str(tmp / "e"), "--quiet"], "nockpt"),
        ("eval: an unknown suite", eval_cli.main,
         ["--policy", "expert", "--suite", "kitchen", "--out", str(tmp / "e"), "--quiet"], "kitchen"),
        ("record: an unknown suite", record.main, ["--suite", "kitchen", "--out", str(tmp / "r"), "--quiet"],
         "kitchen"),
        ("imagine: no such checkpoint", imagine.main, ["--checkpoint", str(tmp / "nockpt"), "--out", str(tmp / "i")],
         "nockpt"),
        ("pipeline: no such recipe", pipeline.main, [str(tmp / "missing.yaml")], "missing.yaml"),
        ("pipeline: a recipe that is not valid YAML", pipeline.main, [str(broken_yaml(tmp))], "line 2, column"),
    ]


def broken_yaml(tmp: Path) -> Path:
    """A recipe with an unquoted `{...}` inside a flow list, the slip a hand-edited recipe makes."""
    path = tmp / "broken.yaml"
    path.write_text("stages:\n  - run: [rynn-eval, name={name}, x]\n")
    return path


@pytest.mark.parametrize("index", range(11))
def test_expected_errors_are_one_line_and_exit_2(index, tmp_path, capsys):
    name, main, argv, needle = cases(tmp_path)[index]
    status = main(argv)
    err = capsys.readouterr().err.strip()
    assert status == 2, f"{name}: exit {status}, stderr {err!r}"
    assert len(err.splitlines()) == 1 and "Traceback" not in err, f"{name}: {err!r}"
    assert needle in err, f"{name}: {err!r} does not name {needle!r}"


def test_debug_gives_the_traceback(tmp_path):
    with pytest.raises(ConfigError, match="train.steps"):
        train.main([str(REPO / "recipes" / "tiny-cpu.yaml"), "train.steps=abc", "--debug"])
