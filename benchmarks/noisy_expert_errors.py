"""Which of the noisy expert's errors decide its episodes, and which of them a refiner repairs.

    MUJOCO_GL=egl python benchmarks/noisy_expert_errors.py components [--tasks 0-9] [--inits 40-49] [--seed 7]
    MUJOCO_GL=egl python benchmarks/noisy_expert_errors.py oracle [--motion-bound 0.5] [--gripper-bound 2] \
        [--label-noise 0.2]
    python benchmarks/noisy_expert_errors.py by-error LABEL=RESULTS.json[,RESULTS.json...] [LABEL=...]

- `components`: the noisy-expert base (rynn/refine/noisy_expert.py) with its errors one family at a time (offsets,
  scale, the gripper shift, and each left out), on the episodes `rynn-eval --seed 7` runs, so `full` is the bare
  base's row of docs/RESULTS.md section 8;
- `oracle`: a refiner that knows the answer but keeps the refiner's bound: every step the noisy expert's action is
  moved towards the state labeller's (rynn/sim/experts/state_labels.py, what the expert does from the visited
  state) by at most the bound, per dimension (the motion's and the gripper's, GeoRefiner's s: 0.5 and 2), and
  executed. How much a bounded correction can repair, and which dimensions it must correct, shift by shift.
  With `--label-noise SIGMA` the labeller's x, y, z get iid N(0, SIGMA^2) first (seeded by the episode): how
  precise an unbiased correction must be;
- `by-error`: the episodes of rynn-eval results (the noisy expert, refined or not), grouped by the errors that base
  drew for each (its gripper shift d, and the tercile of its translation offset's norm), re-drawn from the episode's
  seed exactly as the base draws them (ActionErrors.draw on default_rng(seed)). Several results files under one
  label are pooled (training seeds).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from shadow_expert import parse_range  # noqa: E402

from rynn.constants import ACTION_DIM, GRIPPER  # noqa: E402
from rynn.refine.errors import ActionErrorConfig, ActionErrors  # noqa: E402


LABEL_NOISE_SEED = 20261222


def variants(full: ActionErrorConfig) -> dict[str, ActionErrorConfig]:
    """The error families of `full` one at a time, and each left out."""
    none = dict(offset=0.0, rotation_offset=0.0, scale=0.0, gripper_shift=0, noise=0.0)
    return {
        "full": full,
        "none": replace(full, **none),
        "offsets only": replace(full, **{**none, "offset": full.offset, "rotation_offset": full.rotation_offset}),
        "scale only": replace(full, **{**none, "scale": full.scale}),
        "gripper shift only": replace(full, **{**none, "gripper_shift": full.gripper_shift}),
        "without offsets": replace(full, offset=0.0, rotation_offset=0.0),
        "without the gripper shift": replace(full, gripper_shift=0),
    }


def drawn_errors(seed: int, config: ActionErrorConfig | None = None) -> ActionErrors:
    """The errors the noisy expert draws for an episode seeded `seed` (NoisyExpert.seed)."""
    return ActionErrors.draw(config or ActionErrorConfig(), np.random.default_rng(int(seed)))


def by_error(episodes: list[dict], config: ActionErrorConfig | None = None) -> dict:
    """Success of rynn-eval episode records grouped by the drawn gripper shift and translation-offset tercile."""
    drawn = [drawn_errors(e["seed"], config) for e in episodes]
    success = np.array([bool(e["success"]) for e in episodes])
    shift = np.array([d.shift for d in drawn])
    norm = np.array([float(np.linalg.norm(d.offset[:3])) for d in drawn])
    out = {"episodes": len(episodes), "success": int(success.sum()), "shift": {}, "offset_tercile": {}}
    for d in sorted(set(shift.tolist())):
        m = shift == d
        out["shift"][str(d)] = [int(success[m].sum()), int(m.sum())]
    edges = np.quantile(norm, [0, 1 / 3, 2 / 3, 1])
    for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        m = (norm >= lo) & ((norm < hi) if i < 2 else (norm <= hi))
        out["offset_tercile"][f"{lo:.2f}-{hi:.2f}"] = [int(success[m].sum()), int(m.sum())]
    return out


class BoundedOracle:
    """The oracle as a rynn-eval policy: `base`'s action moved towards the state labeller's (its x, y, z plus
    N(0, label_noise^2), seeded by the episode) by at most `bound` (A,) per dimension."""

    def __init__(self, base, env, bound: np.ndarray, label_noise: float = 0.0) -> None:
        from rynn.sim.experts.state_labels import StateLabeller

        self.base, self.labeller, self.bound, self.label_noise = base, StateLabeller(env), bound, label_noise
        self.seed(0)

    def seed(self, seed: int) -> None:
        self.base.seed(seed)
        self._noise = np.random.default_rng([LABEL_NOISE_SEED, int(seed)])

    def reset(self) -> None:
        self.base.reset()
        self.labeller.reset()

    def select_action(self, observation) -> np.ndarray:
        nominal = np.asarray(self.base.select_action(observation), np.float32)
        label = np.asarray(self.labeller.select_action(observation), np.float32).copy()
        if self.label_noise > 0:
            label[:3] += self._noise.normal(0.0, self.label_noise, 3).astype(np.float32)
        return (nominal + np.clip(label - nominal, -self.bound, self.bound)).astype(np.float32)


def run_episodes(config: ActionErrorConfig, tasks: list[int], inits: list[int], seed: int, suite: str,
                 image_size: int, bound: np.ndarray | None = None, label_noise: float = 0.0) -> list[dict]:
    """The noisy expert's episodes ({seed, success} records, as rynn-eval's), run by rynn-eval's episode runner
    (rynn.eval.episode.run_episode) as `rynn-eval --seed SEED` runs them; with `bound`, through BoundedOracle."""
    from rynn.eval.episode import EpisodeSpec, run_episode
    from rynn.refine.noisy_expert import NoisyExpert
    from rynn.sim import make_env
    from rynn.sim.experts import make_expert
    from rynn.sim.rollout import is_exception

    records = []
    for task in tasks:
        env = make_env(suite, task, image_size=image_size)
        policy = NoisyExpert(make_expert(env), config)
        if bound is not None:
            policy = BoundedOracle(policy, env, bound, label_noise)
        for init in inits:
            result = run_episode(env, policy, EpisodeSpec(suite, task, init), seed)
            if is_exception(result.failure):
                raise RuntimeError(f"task {task} init state {init}: {result.failure}")
            records.append({"task": task, "init_state": init, "seed": result.seed, "success": result.success})
        env.close()
    return records


def run_components(tasks: list[int], inits: list[int], seed: int, suite: str, image_size: int) -> dict[str, int]:
    """Successes of the noisy expert with each of `variants`' error families."""
    out = {}
    for name, config in variants(ActionErrorConfig()).items():
        out[name] = sum(e["success"] for e in run_episodes(config, tasks, inits, seed, suite, image_size))
        print(f"{name}: {out[name]} / {len(tasks) * len(inits)}", flush=True)
    return out


def oracle_bound(motion: float, gripper: float) -> np.ndarray:
    """The oracle's per-dimension bound: `motion` on the six motion dimensions, `gripper` on the gripper."""
    bound = np.full(ACTION_DIM, float(motion), np.float32)
    bound[GRIPPER] = float(gripper)
    return bound


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    comp = sub.add_parser("components", help="the noisy expert with each error family alone and left out")
    oracle = sub.add_parser("oracle", help="the noisy expert moved towards the state labeller within a bound")
    oracle.add_argument("--motion-bound", type=float, default=0.5)
    oracle.add_argument("--gripper-bound", type=float, default=2.0)
    oracle.add_argument("--label-noise", type=float, default=0.0, help="std of the noise on the label's x, y, z")
    grouped = sub.add_parser("by-error", help="rynn-eval episodes grouped by the errors their base drew")
    grouped.add_argument("runs", nargs="+", help="LABEL=RESULTS.json[,RESULTS.json...]")
    for p in (comp, oracle):
        p.add_argument("--suite", default="spatial")
        p.add_argument("--tasks", default="0-9")
        p.add_argument("--inits", default="40-49")
        p.add_argument("--seed", type=int, default=7, help="the evaluation's run seed (rynn-eval --seed)")
        p.add_argument("--image-size", type=int, default=64)
    for p in (comp, oracle, grouped):
        p.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.command in ("components", "oracle"):
        os.environ.setdefault("MUJOCO_GL", "egl")
        where = (parse_range(args.tasks), parse_range(args.inits), args.seed, args.suite, args.image_size)
    if args.command == "components":
        out = run_components(*where)
    elif args.command == "oracle":
        if not (args.motion_bound >= 0 and args.gripper_bound >= 0 and args.label_noise >= 0):
            parser.error(f"the bounds and the label noise must be >= 0, got {args.motion_bound}, "
                         f"{args.gripper_bound} and {args.label_noise}")
        records = run_episodes(ActionErrorConfig(), *where, bound=oracle_bound(args.motion_bound, args.gripper_bound),
                               label_noise=args.label_noise)
        out = {"motion_bound": args.motion_bound, "gripper_bound": args.gripper_bound,
               "label_noise": args.label_noise, **by_error(records)}
        print(json.dumps(out, indent=1))
    else:
        out = {}
        for run in args.runs:
            label, sep, files = run.partition("=")
            if not sep or not files:
                parser.error(f"expected LABEL=RESULTS.json[,RESULTS.json...], got {run!r}")
            episodes = [e for f in files.split(",") for e in json.loads(Path(f).read_text())["episodes"]]
            out[label] = by_error(episodes)
        print(json.dumps(out, indent=1))
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
