"""`rynn-eval`: roll a policy (expert, noisy-expert, random, noop or a checkpoint folder), optionally refined by a
GeoRefiner folder (--refiner), out on the suite and report success."""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import yaml

from rynn.cli._startup import run_cli, start

if TYPE_CHECKING:
    from rynn.sim.pool import PoolBackend


def int_list(what: str):
    """An argparse type: '0,3' -> (0, 3), and an error naming `what` (e.g. 'task ids like 0,3') otherwise."""
    def parse(text: str) -> tuple[int, ...]:
        try:
            return tuple(int(t) for t in text.split(",") if t.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected comma-separated {what}, got {text!r}") from None
    return parse


parse_tasks = int_list("task ids like 0,3")


def sigterm_to_interrupt(signum: int, frame: object) -> None:
    """Signal handler: treat SIGTERM like Ctrl-C, so that workers are stopped and partial work is handled."""
    raise KeyboardInterrupt(f"signal {signum}")


def add_backend_args(p: argparse.ArgumentParser) -> None:
    """--backend and --address, shared by rynn-eval and rynn-record (rynn.sim.pool.PoolBackend)."""
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="where the workers run: local spawned processes, or Ray actors (pip install 'rynn[ray]')")
    p.add_argument("--address", default=None,
                   help="with --backend ray: the cluster to join (auto, or host:port); default: Ray's (RAY_ADDRESS, "
                        "a cluster `ray start` made here, else a new local instance)")


def pool_backend(args: argparse.Namespace) -> PoolBackend:
    """The pool backend of --backend and --address; a missing Ray is a one-line error here, before any work."""
    from rynn.sim.pool import PoolBackend  # after start(): rynn.sim imports mujoco

    return PoolBackend(args.backend, args.address)


def parse_option(text: str) -> tuple[str, Any]:
    """'n_action_steps=5' -> ('n_action_steps', 5): the value is parsed as YAML (numbers, booleans, strings)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    return key.strip(), yaml.safe_load(value)


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface of rynn-eval."""
    p = argparse.ArgumentParser(prog="rynn-eval", description=__doc__)
    p.add_argument("--policy", required=True, help="expert | noisy-expert | random | noop | a checkpoint folder")
    p.add_argument("--suite", default="spatial", help="spatial | object | goal | long | all")
    p.add_argument("--tasks", type=parse_tasks, default=None, help="comma-separated task ids (default: all)")
    p.add_argument("--episodes", type=int, default=50,
                   help="episodes per task; episode i uses init state FIRST_INIT_STATE + i")
    p.add_argument("--first-init-state", type=int, default=0,
                   help="init state of each task's first episode (e.g. past those a dataset was recorded from)")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--workers", type=int, default=1, help="spawned worker processes (Ray actors with --backend ray)")
    add_backend_args(p)
    p.add_argument("--video", type=int, default=0, help="film the first N episodes of every task (mp4)")
    p.add_argument("--image-size", type=int, default=None,
                   help="render size (default: the size a checkpoint was trained on; 128 for the built-ins)")
    p.add_argument("--render", action=argparse.BooleanOptionalAction, default=None,
                   help="render the cameras (default: only for videos and checkpoint policies)")
    p.add_argument("--mode", default=None, help="passed to the checkpoint loader (e.g. continuous | discrete)")
    p.add_argument("--device", default=None, help="passed to the checkpoint loader (e.g. cpu | cuda)")
    p.add_argument("--policy-option", type=parse_option, action="append", default=[], metavar="KEY=VALUE",
                   help="more loader options, repeatable (e.g. n_action_steps=5); values are parsed as YAML")
    p.add_argument("--perturb", default="",
                   help="perturbation factors, comma-separated, or 'all' (eval/perturbations/*.yaml): each one "
                        "re-runs the clean episodes and adds a row beside the clean one")
    p.add_argument("--level", type=int, default=2, help="level of the --perturb factors, 1..3")
    p.add_argument("--refiner", default=None,
                   help="a GeoRefiner folder (rynn.refine) that refines the policy's actions")
    p.add_argument("--out", required=True, help="output folder for results.json, results.md, success.png, videos/")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the rynn-eval console script (errors: rynn.cli._startup.run_cli)."""
    return run_cli("rynn-eval", _main, argv, interrupted="interrupted; no reports written")


def _main(argv: list[str]) -> int:
    start()  # before anything imports mujoco
    args = build_parser().parse_args(argv)
    backend = pool_backend(args)
    from rynn.eval.evaluate import EvalConfig, evaluate
    from rynn.sim.pool import use_backend

    signal.signal(signal.SIGTERM, sigterm_to_interrupt)  # stop the workers cleanly, as on Ctrl-C

    options = {k: v for k, v in (("mode", args.mode), ("device", args.device)) if v is not None}
    options.update(dict(args.policy_option))
    config = EvalConfig(
        policy=args.policy, out=args.out, suite=args.suite, tasks=args.tasks, episodes=args.episodes,
        first_init_state=args.first_init_state,
        seed=args.seed, workers=args.workers, video=args.video, image_size=args.image_size,
        policy_options=options, render=args.render, perturb=args.perturb, level=args.level,
        refiner=args.refiner,
    )
    with use_backend(backend):
        evaluate(config, progress=not args.quiet)
    print(f"reports written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
