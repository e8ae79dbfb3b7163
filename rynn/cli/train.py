"""`rynn-train RECIPE.yaml [key.path=value ...]`: train a recipe in this process.

For several processes (DDP, FSDP) launch the same entry point through accelerate:
`accelerate launch --config_file recipes/accelerate/multi_gpu.yaml --num_processes N -m rynn.train RECIPE.yaml`.
"""

from __future__ import annotations

import argparse
import sys

from rynn.cli._startup import run_cli


def main(argv: list[str] | None = None) -> int:
    """Entry point of rynn-train and `python -m rynn.train`: a bad recipe value or file is one line and exit 2,
    a non-finite loss exit 1, Ctrl-C 130 (the last checkpoint is kept)."""
    return run_cli("rynn-train", _main, argv,
                   interrupted="interrupted; the same command resumes from the last checkpoint")


def _main(argv: list[str]) -> int:
    from rynn.training.loop import NonFiniteLossError, train
    from rynn.training.recipe import load_recipe

    p = argparse.ArgumentParser(prog="rynn-train", description="Train a rynn recipe (see docs/TRAINING.md).")
    p.add_argument("recipe", help="recipe YAML, e.g. recipes/tiny-cpu.yaml")
    p.add_argument("overrides", nargs="*", help="recipe overrides such as train.steps=200 model.chunk_size=10")
    args = p.parse_args(argv)
    try:
        train(load_recipe(args.recipe, args.overrides))
    except NonFiniteLossError as e:
        print(f"rynn-train: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
