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
from rynn.cli.options import add_dataclass_options, config_values


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface of rynn-record: RecordConfig's fields (their defaults and help written there,
    once), the pool's backend and --quiet."""
    from rynn.data.record_config import RecordConfig

    p = argparse.ArgumentParser(prog="rynn-record", description=__doc__)
    add_dataclass_options(p, RecordConfig, ("suite", "tasks", "episodes_per_task", "image_size", "out", "videos",
                                            "workers"), flags={"tasks": {"type": parse_tasks}})
    add_backend_args(p)
    add_dataclass_options(p, RecordConfig, (
        "resume", "seed", "commit_every", "repo_id", "action_noise", "action_noise_dims", "object_state", "perturb",
        "level", "driver", "driver_mode", "driver_labels",
    ), flags={"action_noise": {"metavar": "SIGMA"}, "perturb": {"type": str},
              "action_noise_dims": {"type": int_list("action dimensions like 0,1,2"), "metavar": "DIMS"}})
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def driver_factory(config):
    """--driver resolved as rynn-eval resolves --policy (a picklable env -> policy factory), or None; a checkpoint
    trained on another image size than --image-size is refused."""
    if not config.driver:
        return None
    from rynn.eval.policies import resolve_policy

    factory = resolve_policy(config.driver, {"mode": config.driver_mode} if config.driver_mode else {})
    trained = getattr(factory, "image_size", None)
    if trained is not None and trained != config.image_size:
        raise ValueError(f"--driver {config.driver} was trained on {trained} px renders, but --image-size is "
                         f"{config.image_size}")
    return factory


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
    config = RecordConfig(**config_values(args, RecordConfig))
    with use_backend(backend):
        summary = record(config, progress_bar=not args.quiet, driver_factory=driver_factory(config))
    print(json.dumps({k: v for k, v in summary.items() if k != "tasks"}))
    for task, counts in summary["tasks"].items():
        print(f"{task}: saved {counts['saved']}/{counts['attempted']} demos, {counts['frames']} frames, "
              f"{counts['noops_dropped']} no-op steps dropped")
    return 0


if __name__ == "__main__":
    sys.exit(main())
