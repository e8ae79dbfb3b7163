"""A broken model folder is one error naming the file and what is wrong, before anything runs: in
load_pretrained (so RynnPolicy and WorldModel), and in rynn-eval, which exits 2 before any episode starts."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from fixtures.rynn_checkpoint import one_torch_thread, tiny_checkpoint  # noqa: F401 - pytest fixtures

from rynn.cli.eval import main as eval_main
from rynn.model.pretrained import CheckpointMismatchError, ModelFolderError, load_pretrained


def _edit_json(path: Path, change) -> None:
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


def _truncate(d: Path) -> None:
    weights = d / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[: weights.stat().st_size // 2])


BREAKS = {
    "truncated weights": (_truncate, ModelFolderError, r"model\.safetensors: not a complete safetensors file"),
    "random weights": (lambda d: (d / "model.safetensors").write_bytes(os.urandom(4096)), ModelFolderError,
                       r"model\.safetensors: not a complete safetensors file"),
    "invalid JSON": (lambda d: (d / "config.json").write_text((d / "config.json").read_text()[:-4]),
                     ModelFolderError, r"config\.json: invalid JSON at line \d+"),
    "a wrong-typed field": (lambda d: _edit_json(d / "config.json", lambda c: c.update(chunk_size="three")),
                            ModelFolderError, r"config\.json: `chunk_size`: .*'three'"),
    "shapes that differ from the weights": (
        lambda d: _edit_json(d / "config.json", lambda c: c.update(chunk_size=c["chunk_size"] + 1)),
        CheckpointMismatchError, r"tensor action_head\.queries has shape \[\d+, \d+\] but .*config\.json implies"),
    "a backbone section that disagrees": (
        lambda d: _edit_json(d / "config.json", lambda c: c["backbone"].update(intermediate_size=999)),
        CheckpointMismatchError, r"backbone/config\.json has intermediate_size \d+ but config\.json's backbone "
                                 r"section implies 999"),
    "a backbone config that disagrees": (
        lambda d: _edit_json(d / "backbone" / "config.json", lambda c: c.update(num_hidden_layers=7)),
        CheckpointMismatchError, r"num_hidden_layers 7 but config\.json's backbone section implies 2"),
}


@pytest.fixture(params=sorted(BREAKS))
def broken(request, tiny_checkpoint, tmp_path):
    brk, error, match = BREAKS[request.param]
    folder = tmp_path / "ckpt"
    shutil.copytree(tiny_checkpoint, folder)
    brk(folder)
    return folder, error, match


def test_load_names_the_file_and_the_fault(broken):
    folder, error, match = broken
    with pytest.raises(error, match=match):
        load_pretrained(folder)


def test_rynn_eval_refuses_before_any_episode(broken, tmp_path, capsys):
    folder, _, match = broken
    out = tmp_path / "eval"
    status = eval_main(["--policy", str(folder), "--suite", "spatial", "--tasks", "0", "--episodes", "1",
                        "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1, err
    assert str(folder) in err
    assert not (out / "results.json").exists()  # no 0% report


def test_the_intact_folder_still_loads(tiny_checkpoint):
    model, tokenizers = load_pretrained(tiny_checkpoint)
    assert tokenizers is not None and model.config.vocab_size == len(tokenizers.vocab)
