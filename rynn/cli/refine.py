"""`python -m rynn.refine.train RECIPE [key.path=value ...]` (or through `accelerate launch -m rynn.refine.train`):
train one GeoRefiner stage (rynn.refine.train)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rynn.cli._startup import run_cli, start


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: a bad recipe value is one line and exit 2, Ctrl-C 130 (the refiner and optimizer are saved)."""
    return run_cli("rynn.refine.train", _main, argv,
                   interrupted="interrupted; the same command resumes from the saved step")


def _main(argv: list[str]) -> int:
    start()  # before anything imports mujoco
    from rynn.eval.policies import resolve_policy
    from rynn.refine.train import load_recipe, train

    p = argparse.ArgumentParser(prog="rynn.refine.train", description=__doc__.splitlines()[0])
    p.add_argument("recipe", help="e.g. recipes/refiner-stage2.yaml")
    p.add_argument("overrides", nargs="*", help="recipe overrides such as train.steps=20 data.episodes=1")
    args = p.parse_args(argv)
    folder = train(load_recipe(args.recipe, args.overrides), resolve_base=resolve_policy)
    print(f"refiner written to {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
