"""How far a checkpoint's heads follow the demos, per translation axis, on recorded frames.

    python benchmarks/action_probe.py CHECKPOINT DATASET [--modes continuous,discrete] [--every 8]

Every 8th episode, every 4th frame, each head predicts the chunk from the demo's own frame: the std of the demo
action and of the prediction, their correlation and the mean absolute error, per head. A head that ignores what it
sees predicts the mean of an object-dependent axis (std near 0). Both heads read the same frames, so their rows
compare the heads of one backbone directly.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from rynn.data.lerobot_io import LeRobotSource
from rynn.policy import MODES, RynnPolicy

AXES = ("x", "y", "z")


def probe(checkpoint: str, dataset: str, modes: list[str], every: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{mode: (predicted first actions (N, 7), demo actions (N, 7))} over every `every`-th episode."""
    src = LeRobotSource(dataset)
    frames = [t for ep in range(0, src.num_episodes, every) for t in range(*src.episode_bounds[ep], 4)]
    out = {}
    for mode in modes:
        policy = RynnPolicy.from_pretrained(checkpoint, mode=mode)
        pred = []
        for t in frames:
            policy.reset()
            obs = {v: src.frames(v, np.array([t]))[0] for v in src.views}
            obs["state"], obs["task"] = src.states[t], src.task_strings[int(src.task_index[t])]
            pred.append(np.asarray(policy.predict_action_chunk(obs)).reshape(-1, 7)[0])
        out[mode] = (np.array(pred), np.asarray(src.actions[frames]))
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("dataset")
    parser.add_argument("--modes", default="continuous", help=f"comma-separated heads among {MODES}")
    parser.add_argument("--every", type=int, default=8, help="probe every N-th episode")
    args = parser.parse_args(argv)
    modes = args.modes.split(",")
    bad = sorted(set(modes) - set(MODES))
    if bad or args.every < 1:
        parser.error(f"--modes must name heads among {MODES} (got {bad}) and --every must be >= 1 (got {args.every})")
    torch.set_num_threads(1)
    rows = probe(args.checkpoint, args.dataset, modes, args.every)
    n = len(next(iter(rows.values()))[0])
    print(f"{args.checkpoint} on {n} frames of {args.dataset}")
    print("| head | axis | demo std | prediction std | correlation | mean abs error |\n|---|---|---:|---:|---:|---:|")
    for mode, (pred, true) in rows.items():
        for d, name in enumerate(AXES):
            corr = np.corrcoef(pred[:, d], true[:, d])[0, 1]
            print(f"| {mode} | {name} | {true[:, d].std():.3f} | {pred[:, d].std():.3f} | {corr:.2f} | "
                  f"{np.abs(pred[:, d] - true[:, d]).mean():.3f} |")


if __name__ == "__main__":
    import sys

    if len(sys.argv) == 1:  # `make bench` runs every script bare: this one needs a trained checkpoint
        print("action_probe: skipped (usage: python benchmarks/action_probe.py CHECKPOINT DATASET)")
        sys.exit(0)
    main()
