"""Where averaging GeoRefiners loses: each member's correction on the states the ensemble's own episodes visit.

    MUJOCO_GL=egl python benchmarks/refiner_ensemble.py REFINER[,REFINER...] [--suite spatial] [--tasks 0-9] \
        [--inits 40] [--base noisy-expert] [--json out.json]

The base (a built-in policy) acts through the RefinerEnsemble of the comma-separated folders (as `rynn-eval
--refiner A,B,...`), and at every step each member refines the same nominal window on its own. Over all steps:

- `shrink` (x, y, z): |mean_i dA_i| / mean_i |dA_i| of the executed step's correction, dimension by dimension. 1 when
  the members agree; near 0 when their corrections cancel in the mean;
- `gripper_split`: the fraction of steps where the members' refined gripper commands fall on both sides of 0
  (one says close, another open);
- `gripper_mid`: the fraction of steps whose executed gripper command lies in (-0.5, 0.5), for the ensemble and
  for each member on the same states. The suite sets the fingers linearly in the command (rynn/sim/env.py), so a
  command near 0 leaves them half open;
- `xyz_error`: the mean |x, y, z action - label| of the base's nominal step, of the ensemble's executed one and of
  each member's, the label being what the state labeller (rynn/sim/experts/state_labels.py) would do from the
  visited state: how much of the base's error the refiners remove on their own closed-loop states;
- success of the ensemble's episodes.

The episodes are seeded as `rynn-eval --seed 7` seeds them, so the ensemble's are the ones its evaluation ran.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from shadow_expert import parse_range  # noqa: E402

MID = 0.5  # |gripper command| below this leaves the fingers between half open and half closed


def episode_stats(env, policy, members, init_state: int, seed: int, max_steps: int | None = None) -> dict:
    """One episode of `policy` (a RefinedPolicy over an ensemble), or its first `max_steps`; each member's
    executed-step correction."""
    from rynn.constants import TASK
    from rynn.eval.episode import seed_everything
    from rynn.refine.policy import refine_chunk
    from rynn.sim.experts.state_labels import StateLabeller
    from rynn.sim.rollout import run_steps

    u = env.unwrapped
    seed_everything(seed, policy)
    obs, _ = env.reset(seed=seed, options={"init_state": init_state})
    policy.reset()
    labeller = StateLabeller(env)
    labeller.reset()
    deltas, member_grip, executed_grip, errors = [], [], [], []

    def act(obs):
        observation = {**obs, TASK: u.instruction}
        label = np.asarray(labeller.select_action(obs))[:3]
        action = policy.select_action(observation)
        window = np.stack(policy.nominal_window)
        refined = np.stack([refine_chunk(m, observation, window, window_states=policy.window_states)[-1]
                            for m in members])  # (M, A)
        deltas.append(refined - window[-1])
        member_grip.append(refined[:, -1])
        executed_grip.append(action[-1])
        errors.append([np.abs(v[:3] - label).mean() for v in (window[-1], action, *refined)])
        return action

    outcome = run_steps(env, act, obs, max_steps=max_steps)
    return {"deltas": np.stack(deltas), "member_grip": np.stack(member_grip), "grip": np.array(executed_grip),
            "errors": np.array(errors), "success": bool(outcome.success)}


def summarise(episodes: list[dict]) -> dict:
    deltas = np.concatenate([e["deltas"] for e in episodes])  # (T, M, A)
    member_grip = np.concatenate([e["member_grip"] for e in episodes])  # (T, M)
    grip = np.concatenate([e["grip"] for e in episodes])
    mean_abs = np.abs(deltas).mean(1)  # (T, A)
    abs_mean = np.abs(deltas.mean(1))
    shrink = abs_mean[:, :3].sum(0) / np.maximum(mean_abs[:, :3].sum(0), 1e-9)
    split = (member_grip.max(1) > 0) & (member_grip.min(1) < 0)
    errors = np.concatenate([e["errors"] for e in episodes]).mean(0)  # nominal, ensemble, members
    return {
        "steps": int(len(grip)),
        "success": f"{sum(e['success'] for e in episodes)}/{len(episodes)}",
        "shrink_xyz": [round(float(v), 3) for v in shrink],
        "mean_abs_correction_xyz": [round(float(v), 4) for v in mean_abs[:, :3].mean(0)],
        "gripper_split": round(float(split.mean()), 4),
        "gripper_mid_ensemble": round(float((np.abs(grip) < MID).mean()), 4),
        "gripper_mid_members": [round(float(v), 4) for v in (np.abs(member_grip) < MID).mean(0)],
        "xyz_error": {"nominal": round(float(errors[0]), 4), "ensemble": round(float(errors[1]), 4),
                      "members": [round(float(v), 4) for v in errors[2:]]},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("refiners", help="comma-separated refiner folders (at least 2)")
    parser.add_argument("--suite", default="spatial")
    parser.add_argument("--tasks", default="0-9")
    parser.add_argument("--inits", default="40")
    parser.add_argument("--base", default="noisy-expert", help="a built-in policy")
    parser.add_argument("--seed", type=int, default=7, help="the evaluation's run seed (rynn-eval --seed)")
    parser.add_argument("--image-size", type=int, default=64)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from rynn.eval.policies import BuiltinPolicyFactory
    from rynn.refine.model import RefinerEnsemble, load_refiners
    from rynn.refine.policy import RefinedPolicy
    from rynn.sim import make_env
    from rynn.sim.rollout import episode_seed

    ensemble = load_refiners(args.refiners)
    if not isinstance(ensemble, RefinerEnsemble):
        parser.error(f"expected at least 2 comma-separated refiner folders, got {args.refiners!r}")
    episodes = []
    for task in parse_range(args.tasks):
        env = make_env(args.suite, task, image_size=args.image_size)
        policy = RefinedPolicy(BuiltinPolicyFactory(args.base)(env), ensemble)
        for init in parse_range(args.inits):
            seed = episode_seed(args.seed, args.suite, task, init)
            episodes.append(episode_stats(env, policy, list(ensemble.members), init, seed))
            print(f"task {task} init {init}: {'success' if episodes[-1]['success'] else 'failure'}, "
                  f"{len(episodes[-1]['grip'])} steps", flush=True)
        env.close()
    summary = summarise(episodes)
    print(json.dumps(summary, indent=2))
    if args.json:
        args.json.write_text(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
