"""The renamed console scripts: the old names print the new one and run it; pipeline fingerprints do not move."""

from __future__ import annotations

from pathlib import Path

import pytest

from rynn.cli import renamed
from rynn.pipeline.stages import fingerprint


@pytest.mark.parametrize(("old", "entry"), [("rynn-tokenizer", renamed.tokenizer),
                                            ("rynn-tokenize", renamed.tokenize), ("rynn-demo", renamed.demo)])
def test_an_old_name_names_the_new_one_and_runs_it(old, entry, capsys) -> None:
    try:
        code = entry(["--help"])  # rynn-pipeline prints its usage and returns 0
    except SystemExit as stop:  # argparse's --help exits 0
        code = stop.code
    assert code == 0
    out = capsys.readouterr()
    assert f"{old}: renamed to {renamed.RENAMED[old]}" in out.err
    assert renamed.RENAMED[old] in out.out


def test_a_renamed_command_keeps_its_pipeline_fingerprint(tmp_path: Path) -> None:
    args = ["--dataset", "runs/x/data", "--out", "runs/x/cache"]
    assert fingerprint(["rynn-pretokenize", *args], "up", tmp_path) == fingerprint(["rynn-tokenize", *args], "up",
                                                                                    tmp_path)
    assert fingerprint(["rynn-train-tokenizers", "build"], "", tmp_path) == fingerprint(["rynn-tokenizer", "build"],
                                                                                        "", tmp_path)
    assert fingerprint(["rynn-eval", *args], "up", tmp_path) != fingerprint(["rynn-pretokenize", *args], "up",
                                                                            tmp_path)
