"""Model FLOP utilisation of a real training run, from its own logs and its own batches.

    python benchmarks/mfu_from_log.py RUN_DIR [--batches 32] [--threads 1]

`benchmarks/train_speed.py` measures MFU on a synthetic batch. This reads what a finished run logged instead:
`train/tokens_per_s` (non-pad tokens over data + compute time, every log step; TensorBoard under RUN_DIR), and
rebuilds the run's real batches (its recipe, `RUN_DIR/checkpoints/last/train_config.json`, with the cached VQ
codes and the same seeded batch order) to count their matmul FLOPs per non-pad token with train_speed's
`step_flops` (the FLOPs of padding are not useful work, so they are left out). The peak is the best square matmul
of `--threads` threads in this process, measured before and after: run it on a quiet machine, with the thread
count the run had. Printed: the median and quartiles of the logged tokens/s, FLOPs per token, the peak and the
ratio.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.train_speed import matmul_peak, step_flops  # noqa: E402
from rynn.constants import SEG_PAD, SEGMENT_IDS  # noqa: E402

TOKENS_TAG = "train/tokens_per_s"


def flops_per_token(run_dir: Path, n_batches: int) -> tuple[float, int]:
    """Matmul FLOPs of a training step per non-pad token, over the first `n_batches` batches of the run's order."""
    from accelerate import Accelerator

    from rynn.loading import load_for_inference
    from rynn.training.data import StepBatches, build_training_data, dataset_kinds
    from rynn.training.recipe import load_recipe

    checkpoint = run_dir / "checkpoints" / "last"
    recipe = load_recipe(checkpoint / "train_config.json")
    model = load_for_inference(checkpoint).model
    data = build_training_data(recipe.data, model.config, recipe.train.seed, Accelerator(cpu=True))
    kinds = dataset_kinds(data.train) if recipe.data.group_by_kind else None
    order = StepBatches(len(data.train), recipe.train.batch_size, recipe.train.seed, 0, 0, 1, kinds)
    flops, tokens = 0.0, 0
    for g in range(n_batches):
        batch = data.collate([data.train[i] for i in order.batch(g)])
        real = int((batch[SEGMENT_IDS] != SEG_PAD).sum())
        flops += step_flops(model, batch) * real / batch[SEGMENT_IDS].numel()
        tokens += real
    return flops / tokens, tokens


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a training run's folder, e.g. runs/ladder/small_dart_xyz")
    parser.add_argument("--batches", type=int, default=32, help="real batches to count FLOPs on")
    parser.add_argument("--threads", type=int, default=1, help="threads of the peak matmul (the run's count)")
    args = parser.parse_args(argv)
    from rynn.pipeline.report import read_scalars

    series = read_scalars(args.run_dir)
    if TOKENS_TAG not in series:
        sys.exit(f"{args.run_dir}: no {TOKENS_TAG} scalars in its TensorBoard logs (found {sorted(series)[:8]})")
    rates = np.array([v for _, v in series[TOKENS_TAG]])
    torch.set_num_threads(args.threads)
    device = torch.device("cpu")
    peak = matmul_peak(device, torch.float32)
    per_token, counted = flops_per_token(args.run_dir, args.batches)
    peak = max(peak, matmul_peak(device, torch.float32))
    q1, med, q3 = np.percentile(rates, [25, 50, 75])
    print(f"{args.run_dir}: {len(rates)} logged tokens/s values; FLOPs counted on {args.batches} real batches "
          f"({counted:,} non-pad tokens)")
    print("| tokens/s (median [q1, q3]) | FLOPs per token | model FLOP/s | matmul peak, fp32, "
          f"{args.threads} thread(s) | MFU |")
    print("| --- | ---: | ---: | ---: | ---: |")
    print(f"| {med:,.0f} [{q1:,.0f}, {q3:,.0f}] | {per_token / 1e6:.2f} M | {med * per_token / 1e9:.1f} G | "
          f"{peak / 1e9:.1f} G | {med * per_token / peak:.1%} |")


if __name__ == "__main__":
    if len(sys.argv) == 1:  # `make bench` runs the speed scripts bare: this one needs a finished run
        print("mfu_from_log: skipped (usage: python benchmarks/mfu_from_log.py RUN_DIR)")
        sys.exit(0)
    main()
