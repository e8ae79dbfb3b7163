"""How far a checkpoint's heads follow the demos, per translation axis, on recorded frames.

    python benchmarks/action_probe.py CHECKPOINT DATASET [--modes continuous,discrete] [--every 8]
        [--task 8 --first-frames 4 --frame-step 1] [--axes x,y,z,yaw]

Every 8th episode, every 4th frame, each head predicts the chunk from the demo's own frame: the std of the demo
action and of the prediction, their correlation and the mean absolute error, per head. A head that ignores what it
sees predicts the mean of an object-dependent axis (std near 0). Both heads read the same frames, so their rows
compare the heads of one backbone directly. `--axes` picks the action dimensions reported (default the translation;
`yaw` is the wrist's turn, which the drawer and the stove's knob need: docs/RESULTS.md section 29).

`--task T` probes only the episodes of task T (every `--every`-th of them), and `--first-frames N` only the first
N frames of each (the start of the approach, where the action depends on where the object lies within the task's
region), every `--frame-step`-th.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from rynn.data.lerobot_io import LeRobotSource
from rynn.policy import MODES, RynnPolicy

AXES = ("x", "y", "z", "roll", "pitch", "yaw", "gripper")  # the action's dimensions, in order
DEFAULT_AXES = "x,y,z"


def probe_frames(src: LeRobotSource, every: int, task: int | None = None, first_frames: int | None = None,
                 frame_step: int = 4) -> list[int]:
    """Global frame rows: every `every`-th episode (of `task`), every `frame_step`-th frame (of its first
    `first_frames`)."""
    episodes = list(range(src.num_episodes))
    if task is not None:
        episodes = [ep for ep in episodes if int(src.task_index[src.episode_bounds[ep][0]]) == task]
        if not episodes:
            raise ValueError(f"{src.root} has no episode of task {task} (its tasks: 0..{len(src.task_strings) - 1})")
    frames: list[int] = []
    for ep in episodes[::every]:
        start, stop = (int(b) for b in src.episode_bounds[ep])
        frames += range(start, stop if first_frames is None else min(stop, start + first_frames), frame_step)
    return frames


def probe(checkpoint: str, dataset: str, modes: list[str], every: int, task: int | None = None,
          first_frames: int | None = None, frame_step: int = 4) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{mode: (predicted first actions (N, 7), demo actions (N, 7))} over every `every`-th episode (of `task`),
    every `frame_step`-th frame (of its first `first_frames`)."""
    src = LeRobotSource(dataset)
    frames = probe_frames(src, every, task, first_frames, frame_step)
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


def parse_axes(text: str) -> list[int]:
    """'x,y,yaw' -> the action dimensions [0, 1, 5]."""
    names = [a.strip() for a in text.split(",") if a.strip()]
    bad = [a for a in names if a not in AXES]
    if bad or not names:
        raise ValueError(f"--axes must name action dimensions among {AXES}, got {text!r}")
    return [AXES.index(a) for a in names]


def axis_row(pred: np.ndarray, true: np.ndarray) -> tuple[float, float, float | None, float]:
    """(demo std, prediction std, correlation or None where either is constant, mean absolute error) of one axis."""
    ps, ts = float(pred.std()), float(true.std())
    corr = float(np.corrcoef(pred, true)[0, 1]) if ps > 1e-9 and ts > 1e-9 else None
    return ts, ps, corr, float(np.abs(pred - true).mean())


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("dataset")
    parser.add_argument("--modes", default="continuous", help=f"comma-separated heads among {MODES}")
    parser.add_argument("--every", type=int, default=8, help="probe every N-th episode")
    parser.add_argument("--task", type=int, default=None, help="only the episodes of this task index")
    parser.add_argument("--first-frames", type=int, default=None, help="only the first N frames of each episode")
    parser.add_argument("--frame-step", type=int, default=4, help="probe every N-th frame")
    parser.add_argument("--axes", default=DEFAULT_AXES, help=f"comma-separated action dimensions among {AXES}")
    args = parser.parse_args(argv)
    try:
        axes = parse_axes(args.axes)
    except ValueError as err:
        parser.error(str(err))
    modes = args.modes.split(",")
    bad = sorted(set(modes) - set(MODES))
    if bad or args.every < 1 or args.frame_step < 1 or (args.first_frames or 1) < 1:
        parser.error(f"--modes must name heads among {MODES} (got {bad}); --every, --frame-step and --first-frames "
                     f"must be >= 1 (got {args.every}, {args.frame_step}, {args.first_frames})")
    torch.set_num_threads(1)
    rows = probe(args.checkpoint, args.dataset, modes, args.every, args.task, args.first_frames, args.frame_step)
    n = len(next(iter(rows.values()))[0])
    which = "" if args.task is None else f" (task {args.task}" + (
        f", first {args.first_frames} frames)" if args.first_frames else ")")
    print(f"{args.checkpoint} on {n} frames of {args.dataset}{which}")
    print("| head | axis | demo std | prediction std | correlation | mean abs error |\n|---|---|---:|---:|---:|---:|")
    for mode, (pred, true) in rows.items():
        for d in axes:
            ts, ps, corr, err = axis_row(pred[:, d], true[:, d])
            shown = "n/a" if corr is None else f"{corr:.2f}"  # a constant prediction has no correlation
            print(f"| {mode} | {AXES[d]} | {ts:.3f} | {ps:.4f} | {shown} | {err:.3f} |")


if __name__ == "__main__":
    import sys

    if len(sys.argv) == 1:  # `make bench` runs every script bare: this one needs a trained checkpoint
        print("action_probe: skipped (usage: python benchmarks/action_probe.py CHECKPOINT DATASET)")
        sys.exit(0)
    main()
