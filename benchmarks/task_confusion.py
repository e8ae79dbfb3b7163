"""Which task a policy does when it fails its own: every task's goal checked in every episode of a shared scene.

    python benchmarks/task_confusion.py CHECKPOINT [--suite goal] [--mode continuous] [--tasks 1,9]
        [--episodes 10] [--first-init-state 40] [--seed 7] [--policy-option KEY=VALUE ...]

In the goal suite every task shares one scene, so the instruction is all that tells them apart (docs/RESULTS.md
section 31). This rolls the same episodes rynn-eval rolls (the same episode seeds, so the same digests) one after
another, and after every step checks the goal of every task of the suite whose objects are in the scene. Per task
it prints the episodes that succeeded, and of those that failed, how many reached another task's goal on the way
(and which): a policy that puts the red block in the bowl when told to put the blue cylinder there confuses the
instructions, while one that reaches no goal fails at the skill. `--trace N` prints, for each episode, the
gripper's position and the action every N steps, and where each object ended: where a failed episode went.
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rynn.cli.eval import parse_option  # noqa: E402
from rynn.sim import predicates  # noqa: E402


class GoalWatcher:
    """A policy wrapper that, before each action, notes which of `goals` hold in `env`'s world (the last step's
    result); everything else is the wrapped policy's."""

    def __init__(self, policy: Any, env: Any, goals: dict[int, tuple]) -> None:
        self.policy, self.env, self.goals = policy, env, goals
        self.reached: set[int] = set()
        self.trace: list[tuple[np.ndarray, np.ndarray]] = []  # (gripper position, action) of every step

    def __getattr__(self, name: str) -> Any:
        return getattr(self.policy, name)

    def reset(self) -> None:
        self.reached, self.trace = set(), []
        self.policy.reset()

    def select_action(self, observation: dict[str, Any]) -> np.ndarray:
        world = self.env.unwrapped.world
        self.reached |= {t for t, goal in self.goals.items()
                         if t not in self.reached and all(predicates.goal_held(world, goal))}
        action = self.policy.select_action(observation)
        if hasattr(world, "gripper"):
            self.trace.append((np.array(world.data.xpos[world.gripper]), np.asarray(action).copy()))
        return action


def print_trace(watcher: GoalWatcher, every: int) -> None:
    """The gripper's position and the action every `every` steps, then where each object ended."""
    for step, (pos, action) in list(enumerate(watcher.trace))[::every]:
        print(f"    step {step:3d}  gripper {_rounded(pos, 3)}  action {_rounded(action, 2)}")
    world = watcher.env.unwrapped.world
    print("    end: " + ", ".join(f"{name} {_rounded(world.pos(name), 3)}" for name in world.body))


def _rounded(values: np.ndarray, digits: int) -> list[float]:
    return [round(float(v), digits) + 0.0 for v in values]  # + 0.0: no "-0.0"


def shared_goals(suite: Any, env: Any) -> dict[int, tuple]:
    """{task: goal} of every task whose goal's objects are all in this env's scene."""
    names = set(env.unwrapped.world.body)  # the scene's entities
    return {t.index: t.goal for t in suite.tasks if all(set(p.args) <= names for p in t.goal)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--suite", default="goal")
    parser.add_argument("--mode", default="continuous")
    parser.add_argument("--tasks", default=None, help="comma-separated task ids (default: every task)")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--first-init-state", type=int, default=40)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--policy-option", type=parse_option, action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--trace", type=int, default=0, help="print every N-th step of each episode (0: none)")
    args = parser.parse_args(argv)
    from rynn.eval.checkpoint_policy import trained_image_size
    from rynn.eval.episode import EpisodeSpec, run_episode
    from rynn.eval.policies import resolve_policy
    from rynn.sim.rollout import SimEnvFactory
    from rynn.sim.spec import load_suite

    import torch

    torch.set_num_threads(1)  # as in a rynn-eval worker of a two-core run, so the rollouts (digests) are the same
    suite = load_suite(args.suite)
    tasks = [t.index for t in suite.tasks] if args.tasks is None else [int(t) for t in args.tasks.split(",")]
    options = {"mode": args.mode, **dict(args.policy_option)}
    policy = resolve_policy(args.checkpoint, options)(None)
    make_env = SimEnvFactory(image_size=trained_image_size(Path(args.checkpoint)), render=True)
    print(f"{args.checkpoint} ({options}) on {args.suite}, init states {args.first_init_state}-"
          f"{args.first_init_state + args.episodes - 1}, seed {args.seed}")
    print("| task | successes | failures | failures that reached another task's goal | which (task: episodes) |\n"
          "|---|---:|---:|---:|---|")
    totals = collections.Counter()
    for task in tasks:
        env = make_env(suite.name, task)
        env.reset(seed=0, options={"init_state": args.first_init_state})  # the world exists after a reset
        watcher = GoalWatcher(policy, env, {t: g for t, g in shared_goals(suite, env).items() if t != task})
        wins, other = 0, collections.Counter()
        confused, digests = 0, []
        for i in range(args.episodes):
            result = run_episode(env, watcher, EpisodeSpec(suite.name, task, args.first_init_state + i), args.seed)
            digests.append(result.digest)
            if args.trace:
                print(f"  task {task}, init state {args.first_init_state + i}: success {result.success}, "
                      f"{result.steps} steps, reached {sorted(watcher.reached)}")
                print_trace(watcher, args.trace)
            wins += int(result.success)
            if not result.success and watcher.reached:
                confused += 1
                other.update(watcher.reached)
        env.close()
        failures = args.episodes - wins
        totals.update(successes=wins, failures=failures, confused=confused)
        which = ", ".join(f"{t}: {n}" for t, n in sorted(other.items())) or "-"
        print(f"| {task} {suite.task(task).name} | {wins} | {failures} | {confused} | {which} |", flush=True)
        print(f"  digests: {' '.join(digests)}", file=sys.stderr)
    print(f"| all | {totals['successes']} | {totals['failures']} | {totals['confused']} | |")


if __name__ == "__main__":
    if len(sys.argv) == 1:  # `make bench` runs every script bare: this one needs a trained checkpoint
        print("task_confusion: skipped (usage: python benchmarks/task_confusion.py CHECKPOINT)")
        sys.exit(0)
    main()
