"""Does the policy see in the simulator what it was trained on? A recorded start frame against the live one.

    MUJOCO_GL=egl python benchmarks/replay_consistency.py CHECKPOINT DATASET [--tasks 0-9] [--init 0]

For each task, the env is reset exactly as `rynn-record` reset it for the demo of init state `--init` (the
recording's seed from record_progress.json, rynn.sim.rollout.episode_seed), and the live observation is compared
with the dataset's first frame of that demo: pixels of each view, the state, and the first action of the chunk
each head predicts from either observation. A render, a resize or a state layout that differs between recording and
evaluation shows up here as a pixel or chunk difference; zeros rule that class of fault out. The demo's own first
action is printed beside the heads' for scale.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.shadow_expert import parse_range  # noqa: E402

AXES = slice(0, 3)  # the translation part of the action


def demo_episode(progress: dict, suite: str, task: int, init: int) -> int:
    """The dataset episode of (suite, task, init): the recorder writes demos in plan order (task, then init state),
    saving only successful ones, so it is the count of saved demos before it."""
    done = progress["done"]
    key = f"{suite}/{task}/{init}"
    if not done.get(key, {}).get("saved"):
        raise SystemExit(f"the demo {key} was not saved in this recording")
    order = sorted((tuple(int(p) for p in k.split("/")[1:]), v) for k, v in done.items() if k.startswith(suite + "/"))
    return sum(1 for (t, i), v in order if v.get("saved") and (t, i) < (task, init))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("dataset")
    parser.add_argument("--tasks", default="0-9")
    parser.add_argument("--init", type=int, default=0, help="a recorded init state")
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    import torch

    from rynn.data.lerobot_io import LeRobotSource
    from rynn.policy import MODES, RynnPolicy
    from rynn.sim import make_env
    from rynn.sim.rollout import episode_seed

    torch.set_num_threads(1)
    progress = json.loads((Path(args.dataset) / "record_progress.json").read_text())
    suite, seed = progress["config"]["suite"], int(progress["config"]["seed"])
    src = LeRobotSource(args.dataset)
    policies = {mode: RynnPolicy.from_pretrained(args.checkpoint, mode=mode) for mode in MODES}
    size = src.frames(src.views[0], np.array([0]))[0].shape[0]
    print(f"{args.checkpoint} against {args.dataset} ({suite}, recorded with seed {seed}), init state {args.init}")
    print("| task | max pixel diff (views) | max state diff | head | first action x,y,z: live | recorded | demo |")
    print("|---:|---:|---:|---|---|---|---|")
    for task in parse_range(args.tasks):
        ep = demo_episode(progress, suite, task, args.init)
        t = int(src.episode_bounds[ep][0])
        recorded = {v: src.frames(v, np.array([t]))[0] for v in src.views}
        env = make_env(suite, task, image_size=size)
        live, _ = env.reset(seed=episode_seed(seed, suite, task, args.init), options={"init_state": args.init})
        instruction = env.unwrapped.instruction
        env.close()
        pixels = max(int(np.abs(live[v].astype(int) - recorded[v].astype(int)).max()) for v in src.views)
        state = float(np.abs(np.asarray(live["state"]) - src.states[t]).max())
        for mode, policy in policies.items():
            firsts = []
            for obs in ({**live, "task": instruction}, {**recorded, "state": src.states[t], "task": instruction}):
                policy.reset()
                firsts.append(np.asarray(policy.predict_action_chunk(obs))[0, AXES])
            live_a, rec_a = (np.array2string(a, precision=3, separator=",") for a in firsts)
            demo = np.array2string(src.actions[t][AXES], precision=3, separator=",")
            print(f"| {task} | {pixels} | {state:.2g} | {mode} | {live_a} | {rec_a} | {demo} |")


if __name__ == "__main__":
    if len(sys.argv) == 1:  # benchmarks that need a checkpoint are skipped when run bare
        print("replay_consistency: skipped (usage: python benchmarks/replay_consistency.py CHECKPOINT DATASET)")
        sys.exit(0)
    main()
