"""Steps/s of training with batches of one sample kind (data.group_by_kind) against mixed batches, on real data.

    python -m benchmarks.batch_grouping --dataset runs/ladder/data/spatial --tokenizers runs/ladder/tokenizers \
        --cache-dir runs/ladder/cache [--rounds 6] [key=value ...]

One run (the tiny recipe at the `small` rung's half width, history 1, wm_ratio 0.2, unless overridden) trains in
alternating blocks of steps drawn from a mixed and from a grouped sampler over the same training set, so that
both are timed side by side in one process on the same machine load; it prints the median seconds per step of
each and their ratio. Nothing is saved (the run writes under a temporary folder).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import torch

from rynn.training.data import StepBatches, dataset_kinds, make_loader
from rynn.training.loop import setup, train_step
from rynn.training.recipe import load_recipe

SMALL = ["model.history=1", "data.wm_ratio=0.2", "model.backbone.hidden_size=128",
         "model.backbone.intermediate_size=344"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--recipe", default="recipes/tiny-cpu.yaml")
    p.add_argument("--dataset", required=True)
    p.add_argument("--tokenizers", required=True)
    p.add_argument("--cache-dir", required=True)
    p.add_argument("--rounds", type=int, default=6, help="blocks of each sampler (after one warm-up block each)")
    p.add_argument("--block", type=int, default=5, help="steps per block")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("overrides", nargs="*")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as out:
        recipe = load_recipe(args.recipe, [*SMALL, "name=batch_grouping", f"out_dir={out}", "train.resume=false",
                                           f"data.datasets=[{args.dataset}]", f"data.tokenizers={args.tokenizers}",
                                           f"data.cache_dir={args.cache_dir}", *args.overrides])
        run = setup(recipe)
        n, b = len(run.data.train), recipe.train.batch_size
        streams = {
            "mixed": iter(make_loader(run.data.train, StepBatches(n, b, 0, 0, 0, 1), run.data, 0)),
            "grouped": iter(make_loader(run.data.train, StepBatches(n, b, 0, 0, 0, 1, kinds=dataset_kinds(run.data.train)),
                                    run.data, 0)),
        }
        times: dict[str, list[float]] = {name: [] for name in streams}
        for r in range(args.rounds + 1):
            for name, batches in streams.items():
                for _ in range(args.block):
                    t0 = time.perf_counter()
                    train_step(run, batches)
                    if r:  # the first block of each is a warm-up
                        times[name].append(time.perf_counter() - t0)
    med = {name: statistics.median(v) for name, v in times.items()}
    for name, s in med.items():
        print(f"{name:8s} {s:.3f} s/step (median of {len(times[name])})")
    print(f"grouped / mixed steps per second: {med['mixed'] / med['grouped']:.2f}x")


if __name__ == "__main__":
    main()
