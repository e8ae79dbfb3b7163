"""Shared by the benchmarks that time two arms of one training run side by side, in alternating blocks of steps
on the same machine load (batch_grouping.py, precision_speed.py): the real-data run and the timing loop."""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager
from typing import Any

import torch

from rynn.training.loop import Run, setup, train_step
from rynn.training.recipe import load_recipe

# The `small` rung's model (half width, history 1, wm_ratio 0.2) unless the command line overrides it.
SMALL = ["model.history=1", "data.wm_ratio=0.2", "model.backbone.hidden_size=128",
         "model.backbone.intermediate_size=344"]


def parser(doc: str, threads: int) -> argparse.ArgumentParser:
    """The arguments both benchmarks take: the recipe, the real data and the block schedule."""
    p = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--recipe", default="recipes/tiny-cpu.yaml")
    p.add_argument("--dataset", required=True)
    p.add_argument("--tokenizers", required=True)
    p.add_argument("--cache-dir", required=True)
    p.add_argument("--rounds", type=int, default=6, help="blocks of each arm (after one warm-up block each)")
    p.add_argument("--block", type=int, default=5, help="steps per block")
    p.add_argument("--threads", type=int, default=threads)
    p.add_argument("overrides", nargs="*")
    return p


def real_run(args: argparse.Namespace, name: str, out: str, fixed: list[str]) -> Run:
    """The recipe's run on the real data under the temporary folder `out` (nothing else is written)."""
    torch.set_num_threads(args.threads)
    recipe = load_recipe(args.recipe, [*SMALL, *fixed, f"name={name}", f"out_dir={out}", "train.resume=false",
                                       f"data.datasets=[{args.dataset}]", f"data.tokenizers={args.tokenizers}",
                                       f"data.cache_dir={args.cache_dir}", *args.overrides])
    return setup(recipe)


def time_arms(run: Run, arms: dict[str, tuple[Iterator[dict], Callable[[], AbstractContextManager[Any]]]],
              rounds: int, block: int) -> dict[str, float]:
    """Median seconds per step of each arm: (its batch stream, the context its steps run in), in alternating
    blocks of `block` steps, `rounds` timed blocks each after one warm-up block; prints them."""
    times: dict[str, list[float]] = {name: [] for name in arms}
    for r in range(rounds + 1):
        for name, (batches, context) in arms.items():
            for _ in range(block):
                t0 = time.perf_counter()
                with context():
                    train_step(run, batches)
                if r:  # the first block of each is a warm-up
                    times[name].append(time.perf_counter() - t0)
    med = {name: statistics.median(v) for name, v in times.items()}
    for name, s in med.items():
        print(f"{name:8s} {s:.3f} s/step (median of {len(times[name])})")
    return med
