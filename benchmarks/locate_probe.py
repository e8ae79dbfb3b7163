"""Where the target block's place is lost: probes of the pixels, the image tokens and the backbone's states.

    python benchmarks/locate_probe.py CHECKPOINT OBJECT_DATASET [--every-frame 2] [--steps 1500]

OBJECT_DATASET is a `rynn-record --object-state` recording (recipes/ladder.yaml's `record_objects`: the clean demos'
episodes, with every object's position appended to the state). Each recorded frame gives four inputs:

- `pixels`: both 64 px views as recorded;
- `codes`: the image tokens as the backbone receives them (the input embeddings of the VQ codes: codebook vector and
  2-D grid place);
- `backbone`: the last layer's hidden states at the image tokens, what the heads read of the images;
- `prompt`: the last layer's hidden states at the prompt's last positions (as many as the shortest prompt has:
  the state, the images and the instruction's end; most of the continuous head's input).

For each, one small MLP (a 4-layer CNN for the pixels; and a ridge regression for all) is trained on the episodes of init states 0-29 of every task to
predict where the task's target object lies relative to the gripper (x, y, in cm), and tested on init states 30 on
(`--test-from 40` on a 50-episode recording: the held-out init states 40-49, which the checkpoint never saw).
Only the approach is probed: the frames before the demo's first close command, every `--every-frame`-th.
An input that loses the block's place cannot be probed for it better than its predecessor: the step where the test
error rises is where the place is lost. The grasp tolerates about 1.5 cm.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from rynn.constants import GRIPPER
from rynn.data.lerobot_io import LeRobotSource
from rynn.policy import RynnPolicy

INPUTS = ("pixels", "codes", "backbone", "prompt")
TRAIN_INITS = 30  # per task: the first 30 episodes train the probes; those from --test-from on test them


def target_slots(suite: str, tasks: int) -> list[int]:
    """Per task, the object-state slot (index into the sorted entity names) of the object the task moves."""
    from rynn.sim import make_env

    slots = []
    for task in range(tasks):
        env = make_env(suite, task, image_size=16)
        inner = env.unwrapped
        names = sorted(inner.entity_names)
        slots.append(names.index(inner.task_spec.goal[0].args[0]))
        env.close()
    return slots


def init_states(dataset: str, suite: str) -> dict[int, list[int]]:
    """Per task, the init states of its saved episodes in recording order (record_progress.json's; without it,
    0, 1, ... as a recording where every demo succeeded has them)."""
    path = Path(dataset) / "record_progress.json"
    out: dict[int, list[int]] = {}
    if path.exists():
        for key, item in json.loads(path.read_text())["done"].items():
            s, task, init = key.split("/")
            if s == suite and item["saved"]:
                out.setdefault(int(task), []).append(int(init))
    return {task: sorted(inits) for task, inits in out.items()}


def approach_frames(src: LeRobotSource, inits: dict[int, list[int]], every: int, first_frames: int | None = None,
                    test_from: int = TRAIN_INITS) -> tuple[list[int], np.ndarray]:
    """The probed frames (global rows) and which of them train the probes (bool (N,)): every `every`-th frame before
    each episode's first close command (of its first `first_frames`), of the episodes of init states below
    TRAIN_INITS (training) or from `test_from` on (test)."""
    frames, train, seen = [], [], {}
    for ep in range(src.num_episodes):
        start, stop = (int(b) for b in src.episode_bounds[ep])
        task = int(src.task_index[start])
        seen[task] = seen.get(task, -1) + 1  # the episode's place among its task's
        init = inits[task][seen[task]] if task in inits else seen[task]
        if TRAIN_INITS <= init < test_from:
            continue
        closes = np.flatnonzero(np.asarray(src.actions[start:stop, GRIPPER]) > 0)
        stop = start + int(closes[0]) if len(closes) else stop  # the approach: the frames before the first close
        stop = stop if first_frames is None else min(stop, start + first_frames)
        frames += range(start, stop, every)
        train += [init < TRAIN_INITS] * len(range(start, stop, every))
    return frames, np.array(train, bool)


def features(checkpoint: str, src: LeRobotSource, frames: list[int]) -> dict[str, np.ndarray]:
    """{input: (N, F) float32} for the recorded frames."""
    policy = RynnPolicy.from_pretrained(checkpoint, mode="continuous")
    model = policy.model
    lo, hi = model.config.image_embed.image_range
    out: dict[str, list] = {k: [] for k in INPUTS}
    with torch.no_grad():
        for t in tqdm(frames, desc="features", unit="frame"):
            policy.reset()
            obs = {v: src.frames(v, np.array([t]))[0] for v in src.views}
            obs["state"], obs["task"] = src.states[t][:8], src.task_strings[int(src.task_index[t])]
            prompts, _ = policy.tokenize(obs)
            ids = prompts.ids[:1]
            image = (ids[0] >= lo) & (ids[0] < hi)
            hidden = model.hidden_states(ids, prompts.seg[:1])[0]  # (P, D)
            out["pixels"].append(np.concatenate([obs[v].reshape(-1) for v in src.views]).astype(np.float32) / 255)
            out["codes"].append(model.embed(ids)[0][image].reshape(-1).float().numpy())
            out["backbone"].append(hidden[image].reshape(-1).float().numpy())
            out["prompt"].append(hidden.float().numpy())
    shortest = min(len(h) for h in out["prompt"])
    out["prompt"] = [h[-shortest:].reshape(-1) for h in out["prompt"]]
    return {k: np.stack(v) for k, v in out.items()}


def standardise(train: np.ndarray, test: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    mu, sd = train.mean(0), train.std(0)
    sd = np.where(sd < 1e-3, 1.0, sd)  # features constant over the training frames stay as they are
    return torch.from_numpy((train - mu) / sd), torch.from_numpy((test - mu) / sd)


def ridge(x: torch.Tensor, y: torch.Tensor, xt: torch.Tensor, lam: float) -> torch.Tensor:
    """Ridge predictions on xt, solved in the dual (N x N), since the inputs have more features than frames."""
    k = x @ x.T
    alpha = torch.linalg.solve(k + lam * x.shape[1] * torch.eye(len(x)), y)
    return xt @ (x.T @ alpha)


def fit(net: nn.Module, inputs: Callable[[torch.Tensor], torch.Tensor], x: torch.Tensor, y: torch.Tensor,
        xt: torch.Tensor, steps: int, seed: int, batch: int) -> torch.Tensor:
    """Train `net` on net(inputs(x)) -> y (smooth-L1, AdamW, cosine); its predictions on xt."""
    opt = torch.optim.AdamW(net.parameters(), lr=1e-3, weight_decay=0.05)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    g = torch.Generator().manual_seed(seed)
    for _ in range(steps):
        idx = torch.randint(len(x), (batch,), generator=g)
        loss = nn.functional.smooth_l1_loss(net(inputs(x[idx])), y[idx], beta=0.5)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
    net.eval()
    with torch.no_grad():
        return torch.cat([net(inputs(xt[i:i + 256])) for i in range(0, len(xt), 256)])


def mlp(x: torch.Tensor, y: torch.Tensor, xt: torch.Tensor, steps: int, seed: int) -> torch.Tensor:
    """A 2-hidden-layer MLP (input dropout 0.2) on the flat features."""
    torch.manual_seed(seed)
    net = nn.Sequential(nn.Dropout(0.2), nn.Linear(x.shape[1], 256), nn.GELU(), nn.Linear(256, 256), nn.GELU(),
                        nn.Linear(256, y.shape[1]))
    return fit(net, lambda v: v, x, y, xt, steps, seed, batch=128)


def cnn(x: torch.Tensor, y: torch.Tensor, xt: torch.Tensor, steps: int, seed: int, views: int) -> torch.Tensor:
    """A small conv net (4 conv layers, the pixel CNN reference's size) on the views stacked as channels."""
    torch.manual_seed(seed)
    s = int(round(math.sqrt(x.shape[1] / (3 * views))))

    def images(v: torch.Tensor) -> torch.Tensor:  # (N, V*S*S*3) -> (N, 3V, S, S)
        return v.reshape(len(v), views, s, s, 3).permute(0, 1, 4, 2, 3).reshape(len(v), 3 * views, s, s)

    net = nn.Sequential(nn.Conv2d(3 * views, 32, 3, 2, 1), nn.GELU(), nn.Conv2d(32, 64, 3, 2, 1), nn.GELU(),
                        nn.Conv2d(64, 64, 3, 2, 1), nn.GELU(), nn.Conv2d(64, 64, 3, 1, 1), nn.GELU(), nn.Flatten(),
                        nn.Linear(64 * (s // 8) ** 2, 256), nn.GELU(), nn.Linear(256, y.shape[1]))
    return fit(net, images, x, y, xt, steps, seed, batch=64)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("dataset", help="a rynn-record --object-state recording of the suite's demos")
    parser.add_argument("--suite", default="spatial")
    parser.add_argument("--every-frame", type=int, default=2, help="probe every N-th frame of every episode")
    parser.add_argument("--first-frames", type=int, default=None, help="only the first N frames of each episode")
    parser.add_argument("--steps", type=int, default=1500, help="training steps of each MLP probe")
    parser.add_argument("--test-from", type=int, default=TRAIN_INITS,
                        help="test on each task's episodes from this one on (default: every one not trained on)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.every_frame < 1 or args.steps < 1 or (args.first_frames or 1) < 1 or args.test_from < TRAIN_INITS:
        parser.error(f"--every-frame, --steps and --first-frames must be >= 1 and --test-from >= {TRAIN_INITS}, got "
                     f"{args.every_frame}, {args.steps}, {args.first_frames}, {args.test_from}")
    torch.set_num_threads(1)
    src = LeRobotSource(args.dataset)
    if src.states.shape[1] <= 8:
        parser.error(f"{args.dataset} has {src.states.shape[1]}-d states: record it with rynn-record --object-state")
    slots = target_slots(args.suite, len(src.task_strings))
    inits = init_states(args.dataset, args.suite)
    frames, split = approach_frames(src, inits, args.every_frame, args.first_frames, args.test_from)
    states = np.asarray(src.states[frames], np.float64)
    tasks = np.asarray(src.task_index[frames]).astype(int)
    target = np.stack([states[i, 8 + 3 * slots[k]: 8 + 3 * slots[k] + 2] for i, k in enumerate(tasks)])
    y_all = torch.from_numpy(((target - states[:, :2]) * 100).astype(np.float32))  # cm, relative to the gripper
    feats = features(args.checkpoint, src, frames)
    y, yt = y_all[split], y_all[~split]
    print(f"{args.checkpoint}: {split.sum()} training and {(~split).sum()} test frames of {args.dataset}"
          + (f" (first {args.first_frames} of each episode)" if args.first_frames else ""))
    print(f"target offset from the gripper: std x {yt[:, 0].std():.2f} cm, y {yt[:, 1].std():.2f} cm (test); "
          f"predicting the training mean: {(yt - y.mean(0)).abs().mean(0).tolist()}")
    print("| input | features | ridge: mean abs error x, y (cm) | probe (pixels: CNN, else MLP): mean abs error x, y (cm) "
          "| probe: frames within 1.5 cm |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name in INPUTS:
        x, xt = standardise(feats[name][split].astype(np.float32), feats[name][~split].astype(np.float32))
        r = (ridge(x.double(), y.double(), xt.double(), 1.0).float() - yt).abs().mean(0)
        if name == "pixels":  # an MLP on raw pixels localises nothing: the pixels get the CNN reference's probe
            x, xt = (torch.from_numpy(feats[name][m].astype(np.float32)) for m in (split, ~split))
            pred = cnn(x, y, xt, args.steps, args.seed, len(src.views))
        else:
            pred = mlp(x, y, xt, args.steps, args.seed)
        err = (pred - yt).abs()
        within = float((err.norm(dim=1) <= 1.5).float().mean())
        print(f"| {name} | {x.shape[1]} | {r[0]:.2f}, {r[1]:.2f} | {err[:, 0].mean():.2f}, {err[:, 1].mean():.2f} | "
              f"{100 * within:.0f}% |", flush=True)


if __name__ == "__main__":
    import sys

    if len(sys.argv) == 1:  # `make bench` runs every script bare: this one needs a checkpoint and a recording
        print("locate_probe: skipped (usage: python benchmarks/locate_probe.py CHECKPOINT OBJECT_DATASET)")
        sys.exit(0)
    main()
