"""`rynn-record`: record scripted-expert demonstrations of a suite as a LeRobotDataset v3."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from collections.abc import Sequence

from rynn.cli._startup import run_cli, start
from rynn.cli.eval import add_backend_args, int_list, parse_tasks, pool_backend, sigterm_to_interrupt
from rynn.constants import DEFAULT_IMAGE_SIZE


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface of rynn-record."""
    p = argparse.ArgumentParser(prog="rynn-record", description=__doc__)
    p.add_argument("--suite", required=True, help="spatial | object | goal | long | all")
    p.add_argument("--tasks", type=parse_tasks, default=None, help="comma-separated task ids (default: all)")
    p.add_argument("--episodes-per-task", type=int, default=50, help="init states 0..N-1 of every task")
    p.add_argument("--image-size", type=int, default=DEFAULT_IMAGE_SIZE)
    p.add_argument("--out", required=True, help="dataset root (must not exist unless --resume)")
    p.add_argument("--videos", action="store_true", help="store cameras as mp4 video instead of images")
    p.add_argument("--workers", type=int, default=1,
                   help="spawned rollout processes, or Ray actors with --backend ray (the parent writes)")
    add_backend_args(p)
    p.add_argument("--resume", action="store_true", help="continue an interrupted recording in --out")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--commit-every", type=int, default=10,
                   help="finalize every N saved episodes: a hard crash loses at most N episodes")
    p.add_argument("--repo-id", default="", help="dataset repo id (default rynn/<suite>)")
    p.add_argument("--action-noise", type=float, default=0.0, metavar="SIGMA",
                   help="DART: execute the expert's action plus N(0, SIGMA^2) noise on the motion dimensions and "
                        "store the clean action as the label (recorded in record_progress.json)")
    p.add_argument("--action-noise-dims", type=int_list("action dimensions like 0,1,2"), default=None, metavar="DIMS",
                   help="comma-separated action dimensions the DART noise goes on (default 0,1,2: the translation; "
                        "0,1,2,3,4,5 adds the rotation)")
    p.add_argument("--object-state", action="store_true",
                   help="a diagnostic, never a result: the state also holds every object's position, so a policy "
                        "trained on it needs no perception")
    p.add_argument("--perturb", default="",
                   help="perturbation factors, comma-separated, or 'all' (eval/perturbations/*.yaml), applied to "
                        "every demo and seeded by --seed (recorded in record_progress.json)")
    p.add_argument("--level", type=int, default=2, help="level of the --perturb factors, 1..3")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the rynn-record console script (errors: rynn.cli._startup.run_cli)."""
    return run_cli("rynn-record", _main, argv, interrupted="interrupted; rerun the same command with --resume to "
                                                             "continue in its --out folder")


def _main(argv: list[str]) -> int:
    start()  # before anything imports mujoco
    args = build_parser().parse_args(argv)
    backend = pool_backend(args)
    # One `datasets` bar per episode write would drown ours; lerobot re-enables them unless this is set at import.
    os.environ.setdefault("HF_DATASETS_DISABLE_PROGRESS_BARS", "1")
    from rynn.data.record import RecordConfig, record
    from rynn.sim.pool import use_backend

    signal.signal(signal.SIGTERM, sigterm_to_interrupt)  # finalize what was saved, as on Ctrl-C
    config = RecordConfig(
        suite=args.suite, out=args.out, tasks=args.tasks, episodes_per_task=args.episodes_per_task,
        image_size=args.image_size, videos=args.videos, workers=args.workers, resume=args.resume,
        seed=args.seed, commit_every=args.commit_every, repo_id=args.repo_id,
        action_noise=args.action_noise, object_state=args.object_state, perturb=args.perturb, level=args.level,
        **({} if args.action_noise_dims is None else {"action_noise_dims": args.action_noise_dims}),
    )
    with use_backend(backend):
        summary = record(config, progress_bar=not args.quiet)
    print(json.dumps({k: v for k, v in summary.items() if k != "tasks"}))
    for task, counts in summary["tasks"].items():
        print(f"{task}: saved {counts['saved']}/{counts['attempted']} demos, {counts['frames']} frames, "
              f"{counts['noops_dropped']} no-op steps dropped")
    return 0


if __name__ == "__main__":
    sys.exit(main())
