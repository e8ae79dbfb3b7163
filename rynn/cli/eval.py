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
from rynn.cli.options import add_dataclass_options, config_values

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


# rynn-eval's one option whose default is not its field's (both mean no perturbation): a clean run's results.json
# has always held "perturb": "", and an unchanged command line keeps writing the same file.
PERTURB_TEXT = {"perturb": {"type": str, "default": ""}}


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface of rynn-eval: EvalConfig's fields (their defaults and help written there, once),
    then the loader's options and the run's own (call after start(): EvalConfig's module imports mujoco)."""
    from rynn.eval.evaluate import EvalConfig

    p = argparse.ArgumentParser(prog="rynn-eval", description=__doc__)
    add_dataclass_options(p, EvalConfig, ("policy", "suite", "tasks", "episodes", "first_init_state", "seed",
                                          "workers"), flags={"tasks": {"type": parse_tasks}})
    add_backend_args(p)
    add_dataclass_options(p, EvalConfig, ("video", "image_size", "render"))
    p.add_argument("--mode", default=None, help="passed to the checkpoint loader (e.g. continuous | discrete | hybrid; "
                   "hybrid takes --policy-option discrete_dims=[2,6] from the discrete head)")
    p.add_argument("--device", default=None, help="passed to the checkpoint loader (e.g. cpu | cuda)")
    p.add_argument("--policy-option", type=parse_option, action="append", default=[], metavar="KEY=VALUE",
                   help="more loader options, repeatable (e.g. n_action_steps=5); values are parsed as YAML")
    add_dataclass_options(p, EvalConfig, ("perturb", "level", "refiner", "out"), flags=PERTURB_TEXT)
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
    config = EvalConfig(**config_values(args, EvalConfig), policy_options=options)
    with use_backend(backend):
        evaluate(config, progress=not args.quiet)
    print(f"reports written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
