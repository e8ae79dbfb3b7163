"""Success of the scripted experts on the fixed init states of every task, as a Markdown table.

    python benchmarks/expert_table.py [--suites spatial,goal] [--episodes 50] [--workers 2] [--write docs/EXPERTS.md]

Rendering is off (the experts read the simulator state); tasks run in parallel over `spawn` workers.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

COMMAND = "MUJOCO_GL=egl python benchmarks/expert_table.py --episodes 50 --workers 2 --write docs/EXPERTS.md"
ABOUT = ("The experts (`rynn.sim.experts.make_expert(env)`) are planned from each task's goal predicates, in order: "
         "On/In -> pick-and-place (or a push for a plate onto a mat), Open/Close -> pull the drawer by its handle "
         "or push it shut, TurnOn -> grasp and twist the stove knob. Each skill is a closed-loop state machine "
         "over waypoints recomputed from the simulator state every step; a skill whose predicate still fails is "
         "retried. They are deterministic. This table is generated; do not edit it by hand.")


def _run_task(job: tuple[str, int, int]) -> tuple[str, int, list]:
    """Worker: every episode of one task (imports here so spawn workers set MUJOCO_GL first)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import rynn.sim as rs
    from rynn.sim.experts.rollout import run_expert

    suite, task, episodes = job
    env = rs.make_env(suite, task, render=False)
    results = [run_expert(env, i) for i in range(episodes)]
    env.close()
    return suite, task, results


def table(rows: list[tuple[str, int, list]]) -> str:
    """Markdown table: one row per task, then one mean row per suite."""
    import rynn.sim as rs

    lines = ["| suite | task | instruction | success | mean steps | longest | step limit |",
             "|---|---|---|---|---|---|---|"]
    by_suite: dict[str, list[float]] = {}
    for suite, task, results in sorted(rows, key=lambda r: (rs.list_suites().index(r[0]), r[1])):
        spec = rs.load_suite(suite).task(task)
        wins = sum(r.success for r in results)
        steps = sum(r.steps for r in results if r.success) / max(wins, 1)
        longest = max((r.steps for r in results if r.success), default=0)
        by_suite.setdefault(suite, []).append(wins / len(results))
        rate = f"{wins}/{len(results)} ({100 * wins / len(results):.0f}%)"
        lines.append(f"| {suite} | {task} | {spec.instruction} | {rate} | {steps:.1f} | {longest} | {spec.max_steps} |")
    lines.append("")
    lines.append("| suite | mean success |")
    lines.append("|---|---|")
    for suite, rates in by_suite.items():
        lines.append(f"| {suite} | {100 * sum(rates) / len(rates):.1f}% |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suites", default="spatial,object,goal,long")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--write", type=Path, default=None, help="also write the table to this Markdown file")
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco
    jobs = [(s, t, args.episodes) for s in args.suites.split(",") for t in range(10)]
    start = time.time()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        rows = list(pool.imap_unordered(_run_task, jobs))
    text = table(rows)
    print(text)
    print(f"\n{len(jobs) * args.episodes} episodes in {time.time() - start:.0f} s", file=sys.stderr)
    if args.write is not None:
        failures = [f"{s}/{t}: init states {[r.init_state for r in res if not r.success]}"
                    for s, t, res in sorted(rows) if any(not r.success for r in res)]
        body = ["# Scripted expert success", "", "Measured with:", "", "```", COMMAND, "```", "", ABOUT, "",
                f"Episodes per task: {args.episodes} (init states 0..{args.episodes - 1}); "
                "mean steps over successful episodes.", "", text, ""]
        if failures:
            body += ["Failed episodes:", ""] + [f"- {f}" for f in failures] + [""]
        args.write.write_text("\n".join(body))


if __name__ == "__main__":
    main()
