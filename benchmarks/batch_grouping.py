"""Steps/s of training with batches of one sample kind (data.group_by_kind) against mixed batches, on real data.

    python -m benchmarks.batch_grouping --dataset runs/ladder/data/spatial --tokenizers runs/ladder/tokenizers \
        --cache-dir runs/ladder/cache [--rounds 6] [key=value ...]

One run (the tiny recipe at the `small` rung's half width, history 1, wm_ratio 0.2, unless overridden) trains in
alternating blocks of steps drawn from a mixed and from a grouped sampler over the same training set, so that
both are timed side by side in one process on the same machine load; it prints the median seconds per step of
each and their ratio. Nothing is saved (the run writes under a temporary folder).
"""

from __future__ import annotations

import tempfile
from contextlib import nullcontext

from benchmarks.side_by_side import parser, real_run, time_arms
from rynn.training.data import StepBatches, dataset_kinds, make_loader


def main() -> None:
    args = parser(__doc__, threads=1).parse_args()
    with tempfile.TemporaryDirectory() as out:
        run = real_run(args, "batch_grouping", out, [])
        n, b = len(run.data.train), run.recipe.train.batch_size
        arms = {
            "mixed": (iter(make_loader(run.data.train, StepBatches(n, b, 0, 0, 0, 1), run.data, 0)), nullcontext),
            "grouped": (iter(make_loader(run.data.train, StepBatches(n, b, 0, 0, 0, 1,
                                                                     kinds=dataset_kinds(run.data.train)),
                                         run.data, 0)), nullcontext),
        }
        med = time_arms(run, arms, args.rounds, args.block)
    print(f"grouped / mixed steps per second: {med['mixed'] / med['grouped']:.2f}x")


if __name__ == "__main__":
    main()
