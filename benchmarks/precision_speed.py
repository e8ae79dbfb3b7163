"""Steps/s of training under bf16 autocast against float32, on real data, side by side in one process.

    python -m benchmarks.precision_speed --dataset runs/ladder_goal/data/goal --tokenizers runs/ladder_goal/tokenizers \
        --cache-dir runs/ladder_goal/cache [--rounds 6] [--block 5] [--threads 2] [key=value ...]

One run (the tiny recipe at the `small` rung's half width, history 1, wm_ratio 0.2, batches of one sample kind,
unless overridden) trains in alternating blocks of steps with its forward pass in float32 and under
`torch.autocast("cpu", dtype=torch.bfloat16)`, the autocast that `train.mixed_precision=bf16` makes accelerate
wrap around the forward pass. Both arms draw from the same batch stream on the same machine load; it prints the
median seconds per step of each and their ratio. bf16 pays only where the CPU multiplies bf16 natively (AVX512-BF16
or AMX): it says which flags it sees. Nothing is saved (the run writes under a temporary folder).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import torch

from benchmarks.side_by_side import parser, real_run, time_arms
from rynn.training.data import StepBatches, dataset_kinds, make_loader
from rynn.training.loop import Run


def cpu_bf16_flags() -> list[str]:
    """The CPU flags that multiply bf16 natively, as /proc/cpuinfo names them (empty where it has none)."""
    info = Path("/proc/cpuinfo")
    flags = set(info.read_text().split()) if info.exists() else set()
    return sorted(f for f in flags if f in {"avx512_bf16", "amx_bf16", "amx_tile"})


def forward_of(run: Run, forward: Callable) -> Callable:
    """A context in which the run's model forward is `forward` (how accelerate applies autocast: to forward only)."""
    @contextmanager
    def context() -> Iterator[None]:
        run.model.forward = forward
        yield
    return context


def main() -> None:
    args = parser(__doc__, threads=2).parse_args()
    with tempfile.TemporaryDirectory() as out:
        run = real_run(args, "precision_speed", out, ["data.group_by_kind=true", "train.mixed_precision=no"])
        n, b = len(run.data.train), run.recipe.train.batch_size
        kinds = dataset_kinds(run.data.train) if run.recipe.data.group_by_kind else None
        batches = iter(make_loader(run.data.train, StepBatches(n, b, 0, 0, 0, 1, kinds=kinds), run.data, 0))
        fp32 = run.model.forward
        bf16 = torch.autocast("cpu", dtype=torch.bfloat16)(fp32)
        print(f"threads {args.threads}, CPU bf16 flags: {', '.join(cpu_bf16_flags()) or 'none'}")
        med = time_arms(run, {"float32": (batches, forward_of(run, fp32)), "bf16": (batches, forward_of(run, bf16))},
                        args.rounds, args.block)
    print(f"bf16 / float32 steps per second: {med['float32'] / med['bf16']:.2f}x")


if __name__ == "__main__":
    main()
