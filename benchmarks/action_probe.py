"""How far a checkpoint's continuous head follows the demos, per translation axis, on recorded frames.

    python benchmarks/action_probe.py CHECKPOINT DATASET

Every 8th episode, every 4th frame: the std of the demo action and of the prediction, their correlation and the
mean absolute error. A head that ignores what it sees predicts the mean of an object-dependent axis (std near 0).
"""

from __future__ import annotations

import sys

import numpy as np
import torch

from rynn.data.lerobot_io import LeRobotSource
from rynn.policy import RynnPolicy


def main(checkpoint: str, dataset: str) -> None:
    torch.set_num_threads(1)
    src = LeRobotSource(dataset)
    policy = RynnPolicy.from_pretrained(checkpoint, mode="continuous")
    pred, true = [], []
    for ep in range(0, src.num_episodes, 8):
        start, stop = src.episode_bounds[ep]
        for t in range(start, stop, 4):
            policy.reset()
            obs = {v: src.frames(v, np.array([t]))[0] for v in src.views}
            obs["state"], obs["task"] = src.states[t], src.task_strings[int(src.task_index[t])]
            pred.append(np.asarray(policy.predict_action_chunk(obs)).reshape(-1, 7)[0])
            true.append(src.actions[t])
    pred, true = np.array(pred), np.array(true)  # (N, 7) first action of each chunk, and the demo's
    print(f"{checkpoint} on {len(pred)} frames of {dataset}")
    print("| axis | demo std | prediction std | correlation | mean abs error |\n|---|---:|---:|---:|---:|")
    for d, name in enumerate(("x", "y", "z")):
        corr = np.corrcoef(pred[:, d], true[:, d])[0, 1]
        print(f"| {name} | {true[:, d].std():.3f} | {pred[:, d].std():.3f} | {corr:.2f} | "
              f"{np.abs(pred[:, d] - true[:, d]).mean():.3f} |")


if __name__ == "__main__":
    if len(sys.argv) == 1:  # `make bench` runs every script bare: this one needs a trained checkpoint
        print("action_probe: skipped (usage: python benchmarks/action_probe.py CHECKPOINT DATASET)")
        sys.exit(0)
    if len(sys.argv) != 3:
        sys.exit("usage: python benchmarks/action_probe.py CHECKPOINT DATASET")
    main(sys.argv[1], sys.argv[2])
