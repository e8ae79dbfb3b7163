"""Console names kept for one version after a rename: each prints a notice on stderr and runs the new command.

`rynn-tokenizer` (it trains tokenizers) and `rynn-tokenize` (it builds the code cache) were one letter apart, and
`rynn-demo` was a second name of `rynn-pipeline`. The pipeline hashes a renamed command under its old name
(rynn.pipeline.stages.FINGERPRINT_NAMES), so stages finished before the rename are not redone.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

RENAMED = {"rynn-tokenizer": "rynn-train-tokenizers", "rynn-tokenize": "rynn-pretokenize", "rynn-demo": "rynn-pipeline"}


def notice(old: str) -> str:
    return f"{old}: renamed to {RENAMED[old]}; the old name works in this version only"


def _forward(old: str, main: Callable[[list[str] | None], int], argv: list[str] | None) -> int:
    print(notice(old), file=sys.stderr)
    return main(argv)


def tokenizer(argv: list[str] | None = None) -> int:
    from rynn.cli.train_tokenizers import main

    return _forward("rynn-tokenizer", main, argv)


def tokenize(argv: list[str] | None = None) -> int:
    from rynn.cli.pretokenize import main

    return _forward("rynn-tokenize", main, argv)


def demo(argv: list[str] | None = None) -> int:
    from rynn.cli.pipeline import main

    return _forward("rynn-demo", main, argv)
