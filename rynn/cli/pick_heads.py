"""`rynn-pick-heads RESULTS RESULTS [...] --out FILE`: each task's best mode over one rynn-eval results.json per
mode (rynn.eval.pick_heads), written as the policy's `task_modes` file."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rynn.cli._startup import run_cli, start


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: a bad file or value is one line and exit 2."""
    return run_cli("rynn-pick-heads", _main, argv)


def _main(argv: list[str]) -> int:
    start()
    from rynn.eval.pick_heads import format_picked, pick_heads, write_picked

    p = argparse.ArgumentParser(prog="rynn-pick-heads", description=__doc__)
    p.add_argument("results", nargs="+", help="rynn-eval output folders (or results.json files), one per mode, of "
                   "the same checkpoint on the same episodes; pick on init states the reported run does not use")
    p.add_argument("--out", required=True, help="the JSON file to write; pass it to rynn-eval as "
                   "--policy-option task_modes=FILE")
    args = p.parse_args(argv)
    picked = pick_heads(args.results)
    print(format_picked(picked))
    print(f"task modes written to {write_picked(picked, args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
