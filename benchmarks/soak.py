"""Soak run: many episodes of a policy through rynn-eval, sampling the resident memory of the parent and every
worker, to show that memory stays flat (no leak across episodes).

    python benchmarks/soak.py [--policy random] [--suite all] [--episodes 50] [--workers 2] [--every 5]
                              [--out runs/soak]

The default is the reliability issue's soak: 40 tasks x 50 episodes = 2000 episodes of the random policy on
2 workers. rynn-eval runs as a child process; every `--every` seconds the RSS of it and of each worker is sampled
(psutil). The report compares, per process, the mean RSS of the second fifth of its samples (after warm-up) with
the last fifth, and writes the samples to OUT/soak_memory.json. Exit status 1 if any process grew by more than
`--max-growth` (default 10%) or the evaluation failed.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import psutil


def sample(root: psutil.Process) -> dict[int, float]:
    """RSS (MiB) of `root` and every descendant, by pid."""
    out: dict[int, float] = {}
    for proc in [root, *root.children(recursive=True)]:
        try:
            out[proc.pid] = proc.memory_info().rss / 2**20
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return out


def growth(series: list[float]) -> tuple[float, float, float]:
    """(mean RSS of the second fifth, of the last fifth, relative growth) of one process's samples."""
    n = len(series)
    fifth = max(1, n // 5)
    early = series[fifth : 2 * fifth] or series[:1]
    late = series[-fifth:]
    a, b = sum(early) / len(early), sum(late) / len(late)
    return a, b, (b - a) / a


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", default="random")
    p.add_argument("--suite", default="all")
    p.add_argument("--episodes", type=int, default=50, help="episodes per task")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--every", type=float, default=5.0, help="seconds between memory samples")
    p.add_argument("--max-growth", type=float, default=0.10, help="largest allowed relative RSS growth")
    p.add_argument("--out", default="runs/soak")
    args = p.parse_args()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "rynn.cli.eval", "--policy", args.policy, "--suite", args.suite, "--episodes",
           str(args.episodes), "--workers", str(args.workers), "--out", str(out / "eval"), "--quiet"]
    start = time.perf_counter()
    child = subprocess.Popen(cmd)
    root = psutil.Process(child.pid)
    samples: dict[int, list[float]] = {}
    while child.poll() is None:
        for pid, rss in sample(root).items():
            samples.setdefault(pid, []).append(rss)
        time.sleep(args.every)
    wall = time.perf_counter() - start
    (out / "soak_memory.json").write_text(json.dumps({"command": cmd, "wall_s": wall, "every_s": args.every,
                                                      "rss_mib": {str(k): v for k, v in samples.items()}}) + "\n")
    summary = json.loads((out / "eval" / "results.json").read_text())["summary"] if child.returncode == 0 else {}
    print(f"soak: {' '.join(cmd[2:])}")
    print(f"exit {child.returncode}, {summary.get('episodes', '?')} episodes in {wall / 60:.1f} min, "
          f"{sum(map(len, samples.values()))} samples every {args.every:g} s")
    print("| process | samples | RSS after warm-up (MiB) | RSS at the end (MiB) | growth |")
    print("| --- | ---: | ---: | ---: | ---: |")
    worst = 0.0
    for i, (pid, series) in enumerate(sorted(samples.items(), key=lambda kv: -len(kv[1]))):
        if len(series) < 10:  # short-lived helpers (the spawn's resource tracker and the like)
            continue
        a, b, g = growth(series)
        worst = max(worst, g)
        role = "rynn-eval" if pid == child.pid else f"worker {i}"
        print(f"| {role} | {len(series)} | {a:.0f} | {b:.0f} | {100 * g:+.1f}% |")
    ok = child.returncode == 0 and worst <= args.max_growth
    print(f"largest growth {100 * worst:+.1f}% (limit {100 * args.max_growth:.0f}%): {'flat' if ok else 'FAIL'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
