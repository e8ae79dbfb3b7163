"""Where a policy's own rollouts leave the expert: a shadow expert asked at every step of the policy's episode.

    MUJOCO_GL=egl python benchmarks/shadow_expert.py CHECKPOINT [--tasks 0,1,...] [--inits 40-44] \
        [--policy-option n_action_steps=1] [--refiner REFINER_FOLDER] [--trace 40] [--json out.json]

The action probe (benchmarks/action_probe.py) scores a checkpoint on the demos' own frames; this scores it on the
frames its own actions lead to. At every step of a closed-loop episode the scripted expert, which acts from the
simulator state, says what it would do from there; nothing of its action is executed. Per episode:

- `approach error`: mean |policy - expert| of the x, y, z action over the first APPROACH_STEPS steps (the demos'
  approach to the first object takes about 9; later steps mix in the expert's recoveries);
- `grasp offset`: the gripper's horizontal distance (cm) from the task's first object when the policy first
  commands a close, or at the episode's lowest point when it never does (a 4 cm block is grasped within ~1.5 cm);
- success.

The first object is the first argument of the task's first goal predicate (the block a pick-and-place moves).

`--refiner FOLDER` puts a GeoRefiner downstream of the checkpoint (as `rynn-eval --refiner`); `--trace N` prints the
first N steps of each episode: the eef position, the x, y, z and gripper of the policy's action, of the base's
nominal one (with a refiner) and of the shadow expert's.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

GRASP_CM = 1.5  # a grasp offset under this closes the fingers around a 4 cm block
APPROACH_STEPS = 8


def parse_range(text: str) -> list[int]:
    """'40-44' or '40,41' -> [40, ..., 44]."""
    if "-" in text:
        lo, hi = (int(v) for v in text.split("-"))
        return list(range(lo, hi + 1))
    return [int(v) for v in text.split(",")]


def _rounded(values, digits: int) -> list[float]:
    return [round(float(v), digits) for v in values]


def shadow_episode(env, policy, init_state: int, trace: int = 0) -> dict:
    """One closed-loop episode of `policy` with a shadow expert; the per-episode measures above. `trace`: print the
    first `trace` steps."""
    from rynn.constants import GRIPPER
    from rynn.sim.experts import make_expert

    u = env.unwrapped
    obs, _ = env.reset(seed=0, options={"init_state": init_state})
    policy.reset()
    expert = make_expert(env)
    world = u.world
    obj = world.task.goal[0].args[0]
    errors, offset, lowest = [], None, (np.inf, 0.0)
    success, steps = False, 0
    for steps in range(1, u.max_steps + 1):  # the env truncates at its task's max_steps
        shadow = expert.select_action()
        action = np.asarray(policy.select_action({**obs, "task": u.instruction}), dtype=np.float32)
        eef, target = world.eef_pos, world.pos(obj)
        if steps <= trace:
            shown = [0, 1, 2, GRIPPER]
            last = getattr(policy, "last_nominal", None)  # a RefinedPolicy's base action at this step
            nominal = f" nominal {_rounded(last[shown], 2)}" if last is not None else ""
            print(f"step {steps}: eef {_rounded(eef, 3)} policy {_rounded(action[shown], 2)}{nominal} "
                  f"expert {_rounded(shadow[shown], 2)}", flush=True)
        distance_cm = 100.0 * float(np.linalg.norm(eef[:2] - target[:2]))
        if steps <= APPROACH_STEPS:
            errors.append(np.abs(action[:3] - shadow[:3]))
        if offset is None and action[GRIPPER] > 0:
            offset = distance_cm
        if eef[2] < lowest[0]:
            lowest = (float(eef[2]), distance_cm)
        obs, _, terminated, truncated, info = env.step(action)
        if info.get("is_success") or terminated or truncated:
            success = bool(info.get("is_success"))
            break
    return {"init_state": init_state, "success": success, "steps": steps,
            "approach_error": np.mean(errors, axis=0).round(4).tolist() if errors else None,
            "grasp_offset_cm": round(offset if offset is not None else lowest[1], 2), "closed": offset is not None}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--suite", default="spatial")
    parser.add_argument("--tasks", default="0-9")
    parser.add_argument("--inits", default="40-44", help="init states, e.g. 40-44 (held out) or 0-4 (recorded)")
    parser.add_argument("--mode", default="continuous")
    parser.add_argument("--policy-option", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--json", default=None, help="write every episode's measures here")
    parser.add_argument("--refiner", default=None, help="a GeoRefiner folder downstream of the checkpoint")
    parser.add_argument("--trace", type=int, default=0, help="print the first N steps of every episode")
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    import torch
    import yaml

    from rynn.eval.checkpoint_policy import checkpoint_loader
    from rynn.sim import make_env

    torch.set_num_threads(1)
    options = {"mode": args.mode, **{k: yaml.safe_load(v) for k, v in (o.split("=", 1) for o in args.policy_option)}}
    factory = checkpoint_loader(Path(args.checkpoint), options)
    if factory is None:
        sys.exit(f"{args.checkpoint} is not a rynn checkpoint folder")
    if args.refiner:
        from rynn.refine.policy import refined_factory

        image_size, factory = factory.image_size, refined_factory(factory, args.refiner)
    else:
        image_size = factory.image_size
    policy, rows = None, []
    for task in parse_range(args.tasks):
        env = make_env(args.suite, task, image_size=image_size)
        policy = policy or factory(env)
        for init in parse_range(args.inits):
            row = {"task": task, **shadow_episode(env, policy, init, args.trace)}
            rows.append(row)
            print(json.dumps(row), flush=True)
        env.close()
    offsets = np.array([r["grasp_offset_cm"] for r in rows])
    errors = np.array([r["approach_error"] for r in rows if r["approach_error"] is not None])
    refined = f" + refiner {args.refiner}" if args.refiner else ""
    print(f"\n{args.checkpoint}{refined} ({args.mode}, {' '.join(args.policy_option) or 'whole chunk'}), "
          f"{args.suite} tasks {args.tasks}, init states {args.inits}: {len(rows)} episodes")
    print("| success | closed at all | grasp offset, median cm | offset < 1.5 cm | approach error x | y | z |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    e = errors.mean(axis=0) if len(errors) else [float("nan")] * 3
    print(f"| {sum(r['success'] for r in rows)}/{len(rows)} | {sum(r['closed'] for r in rows)}/{len(rows)} | "
          f"{np.median(offsets):.1f} | {(offsets < GRASP_CM).sum()}/{len(rows)} | {e[0]:.3f} | {e[1]:.3f} | "
          f"{e[2]:.3f} |")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    if len(sys.argv) == 1:  # `make bench` runs every script bare: this one needs a trained checkpoint
        print("shadow_expert: skipped (usage: python benchmarks/shadow_expert.py CHECKPOINT [--inits 40-44])")
        sys.exit(0)
    main()
