"""Whether a checkpoint's actions follow the instruction: each demo frame read under every task's instruction.

    python benchmarks/instruction_probe.py CHECKPOINT DATASET [--mode continuous] [--every 8] [--frame-step 4]
        [--tasks 1,2,8] [--axes x,y,z]

In the goal and long suites every task shares one scene, so the instruction is the only thing that tells the tasks
apart (docs/RESULTS.md section 31). For every `--every`-th demo episode of `--tasks` (default all), every
`--frame-step`-th frame, the head predicts the first action of the chunk from the demo's own images and state under
each instruction of the dataset. Per task it reports, on `--axes`:
- the mean absolute error to the demo's action under the frame's own instruction, and under the others (their mean);
- how far the prediction moves when only the instruction changes (mean absolute difference from the own one);
- how often the own instruction's prediction is the closest to the demo's action of all of them (chance: 1 / tasks).

A model that ignores the text predicts the same action under every instruction: the movement is 0 and the own
instruction is no closer than the others. Early frames (the reach to a shared object) need not differ; the frames
after a grasp do.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.action_probe import parse_axes, probe_frames  # noqa: E402
from rynn.data.lerobot_io import LeRobotSource  # noqa: E402
from rynn.policy import MODES, RynnPolicy  # noqa: E402


def predictions(policy: RynnPolicy, src: LeRobotSource, frames: list[int]) -> np.ndarray:
    """(frames, instructions, 7): the first action of the chunk for every frame under every instruction, each frame
    read once and predicted as one batch of its copies, one per instruction."""
    texts = list(src.task_strings)
    out = np.zeros((len(frames), len(texts), 7))
    for i, t in enumerate(frames):
        batch = {v: np.repeat(src.frames(v, np.array([t])), len(texts), axis=0) for v in src.views}
        batch["state"] = np.repeat(np.asarray(src.states[t])[None], len(texts), axis=0)
        policy.reset()
        out[i] = np.asarray(policy.predict_action_chunk({**batch, "task": texts}))[:, 0]  # (instructions, 7)
    return out


def summarise(pred: np.ndarray, true: np.ndarray, own: np.ndarray, axes: list[int]) -> dict[str, float]:
    """The table's row for frames whose own instruction index is `own`: pred (N, I, 7), true (N, 7)."""
    err = np.abs(pred[..., axes] - true[:, None, axes]).mean(axis=-1)  # (N, I)
    rows = np.arange(len(own))
    others = np.ones_like(err, dtype=bool)
    others[rows, own] = False
    moved = np.abs(pred[..., axes] - pred[rows, own][:, None, axes]).mean(axis=-1)  # (N, I), 0 at the own one
    return {"frames": len(own), "own_error": float(err[rows, own].mean()),
            "other_error": float(err[others].mean()), "moved": float(moved[others].mean()),
            "own_closest": float(np.mean(err.argmin(axis=1) == own))}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("dataset")
    parser.add_argument("--mode", default="continuous", choices=MODES)
    parser.add_argument("--every", type=int, default=8, help="probe every N-th episode of each task")
    parser.add_argument("--frame-step", type=int, default=4, help="probe every N-th frame")
    parser.add_argument("--tasks", default=None, help="comma-separated task indices (default: every task)")
    parser.add_argument("--axes", default="x,y,z", help="comma-separated action dimensions")
    args = parser.parse_args(argv)
    try:
        axes = parse_axes(args.axes)
    except ValueError as err:
        parser.error(str(err))
    if args.every < 1 or args.frame_step < 1:
        parser.error(f"--every and --frame-step must be >= 1, got {args.every} and {args.frame_step}")
    src = LeRobotSource(args.dataset)
    n_tasks = len(src.task_strings)
    tasks = list(range(n_tasks)) if args.tasks is None else [int(t) for t in args.tasks.split(",")]
    bad = [t for t in tasks if not 0 <= t < n_tasks]
    if bad:
        parser.error(f"--tasks must be task indices in 0..{n_tasks - 1}, got {bad}")
    torch.set_num_threads(1)
    policy = RynnPolicy.from_pretrained(args.checkpoint, mode=args.mode)
    print(f"{args.checkpoint} ({args.mode} head) on {args.dataset}, axes {args.axes}; "
          f"own instruction closest by chance: {1 / n_tasks:.2f}")
    print("| task | frames | error, own instruction | error, the others | moved by the instruction | "
          "own closest |\n|---|---:|---:|---:|---:|---:|")
    everything = []
    for task in tasks:
        frames = probe_frames(src, args.every, task, None, args.frame_step)
        pred, true = predictions(policy, src, frames), np.asarray(src.actions[frames])
        own = np.full(len(frames), task)
        everything.append((pred, true, own))
        row = summarise(pred, true, own, axes)
        print(f"| {task} {src.task_strings[task]} | {row['frames']} | {row['own_error']:.3f} | "
              f"{row['other_error']:.3f} | {row['moved']:.3f} | {row['own_closest']:.2f} |", flush=True)
    pred, true, own = (np.concatenate(parts) for parts in zip(*everything))
    row = summarise(pred, true, own, axes)
    print(f"| all | {row['frames']} | {row['own_error']:.3f} | {row['other_error']:.3f} | {row['moved']:.3f} | "
          f"{row['own_closest']:.2f} |")


if __name__ == "__main__":
    if len(sys.argv) == 1:  # `make bench` runs every script bare: this one needs a trained checkpoint
        print("instruction_probe: skipped (usage: python benchmarks/instruction_probe.py CHECKPOINT DATASET)")
        sys.exit(0)
    main()
