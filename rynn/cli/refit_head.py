"""`rynn-refit-head CHECKPOINT --out FOLDER [--steps N ...]`: refit a checkpoint's continuous head on its frozen
backbone (rynn.training.head_refit); the output folder is a model folder every rynn loader reads."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import fields

from rynn.cli._startup import run_cli, start


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: a bad value is one line and exit 2, Ctrl-C 130 (the refit's state is saved in --out)."""
    return run_cli("rynn-refit-head", _main, argv,
                   interrupted="interrupted; the same command resumes the refit from its saved step")


def _main(argv: list[str]) -> int:
    start()
    from rynn.cli.options import add_dataclass_options
    from rynn.training.head_refit import HeadRefitConfig, refit_head

    p = argparse.ArgumentParser(prog="rynn-refit-head", description="Refit a checkpoint's continuous head on its frozen backbone (docs/TRAINING.md).")
    p.add_argument("checkpoint", help="a training checkpoint folder, e.g. runs/ladder/small_dart_xyz/checkpoints/last")
    p.add_argument("--out", required=True, help="the model folder to write (the checkpoint with the refit head)")
    add_dataclass_options(p, HeadRefitConfig, [f.name for f in fields(HeadRefitConfig)])
    args = p.parse_args(argv)
    config = HeadRefitConfig(**{f.name: getattr(args, f.name) for f in fields(HeadRefitConfig)})
    report = refit_head(args.checkpoint, args.out, config)
    print(json.dumps(report, indent=1))
    print(f"refit head written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
