"""Scripted-expert success under every perturbation factor at one level (default 3), as a suite x factor table.

    MUJOCO_GL=egl python benchmarks/perturb_solvability.py [--level 3] [--inits 10] [--workers 2] [--visual-sample 1]

The experts act from the simulator state, so the factors that change only pixels or the instruction (camera, light,
table, object_color, sensor_noise, language) cannot change their actions: those are 100% by construction and are
only run, with rendering on, on a small sample (`--visual-sample` init states of task 0 of each suite) to show that
nothing else moved. The factors that change physics or geometry (robot_init, distractors, layout, object_size) are
measured with rendering off on every task x `--inits` init states. Tasks run in parallel over `spawn` workers.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import time

COMMAND = "MUJOCO_GL=egl nice -n 19 python benchmarks/perturb_solvability.py --level 3 --inits 10 --workers 2"
PHYSICAL = ("robot_init", "distractors", "layout", "object_size")  # change what the expert acts on
TARGET = 0.95  # the bar: the expert keeps at least this success under every factor


def _run(job: tuple[str, int, str, int, tuple[int, ...], bool]) -> tuple[str, int, str, list[bool], float]:
    """Worker: the expert on `inits` of one task under one factor; (suite, task, factor, wins, mean distractors)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import rynn.sim as rs
    from rynn.sim.experts.rollout import run_expert
    from rynn.sim.perturb import Perturbation

    suite, task, factor, level, inits, render = job
    env = rs.make_env(suite, task, render=render, image_size=32, perturbation=Perturbation((factor,), level, seed=0))
    u = env.unwrapped
    wins, shown = [], 0
    for i in inits:
        wins.append(run_expert(env, i).success)
        env.reset(seed=0, options={"init_state": i})  # count the distractors this episode put on the table
        shown += sum(u.data.xpos[b][2] > -0.1 for slot in u.distractor_bodies for b in slot.values())
    env.close()
    return suite, task, factor, wins, shown / len(inits)


def table(rows: list, factors: tuple[str, ...], suites: list[str]) -> str:
    """Markdown: one row per suite, one column per factor, success % (episodes); visual columns marked."""
    cell: dict[tuple[str, str], list[bool]] = {}
    for suite, _task, factor, wins, _ in rows:
        cell.setdefault((suite, factor), []).extend(wins)
    head = [f if f in PHYSICAL else f"{f}*" for f in factors]
    lines = ["| suite | " + " | ".join(head) + " |", "|---|" + "---|" * len(factors)]
    for suite in [*suites, "all"]:
        vals = []
        for f in factors:
            wins = [w for s in suites for w in cell.get((s, f), []) if suite in ("all", s)]
            vals.append(f"{100 * sum(wins) / len(wins):.1f}% ({len(wins)})" if wins else "-")
        lines.append(f"| {suite} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suites", default="spatial,object,goal,long")
    parser.add_argument("--level", type=int, default=3)
    parser.add_argument("--inits", type=int, default=10, help="init states 0..N-1 of every task (physical factors)")
    parser.add_argument("--tasks", type=int, default=10, help="tasks 0..N-1 of every suite (physical factors)")
    parser.add_argument("--visual-sample", type=int, default=1,
                        help="init states of task 0 per suite for the pixel/language factors, rendered (0: skip)")
    parser.add_argument("--factors", default="all")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco
    from rynn.sim.perturb import parse_factors

    factors, suites = parse_factors(args.factors), args.suites.split(",")
    jobs = [(s, t, f, args.level, tuple(range(args.inits)), False)
            for f in factors if f in PHYSICAL for s in suites for t in range(args.tasks)]
    jobs += [(s, 0, f, args.level, tuple(range(args.visual_sample)), True)
             for f in factors if f not in PHYSICAL and args.visual_sample for s in suites]
    start = time.time()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        rows = list(pool.imap_unordered(_run, jobs))
    print(f"Expert success under each factor at level {args.level} (seed 0): % of episodes (episodes).")
    print(f"Physical factors: tasks 0..{args.tasks - 1} x init states 0..{args.inits - 1} of each suite, "
          "render off.")
    print("* the expert acts from the simulator state, so a factor that changes only pixels or the instruction "
          f"is 100% by construction; run only as a rendered sample (task 0, init states 0..{args.visual_sample - 1}).")
    print()
    print(table(rows, factors, suites))
    low = sorted((s, t, f, sum(w), len(w)) for s, t, f, w, _ in rows if sum(w) < TARGET * len(w))
    print(f"\nTasks under {TARGET:.0%}: " + (", ".join(f"{s}/{t} {f} {k}/{n}" for s, t, f, k, n in low) or "none"))
    shown = {s: [d for s2, _, f, _, d in rows if s2 == s and f == "distractors"] for s in suites}
    if any(shown.values()):
        print("Mean distractors on the table per episode: " +
              ", ".join(f"{s} {sum(v) / len(v):.2f}" for s, v in shown.items() if v))
    print(f"\n{sum(len(r[3]) for r in rows)} episodes in {time.time() - start:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
