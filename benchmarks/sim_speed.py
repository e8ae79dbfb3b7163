"""Env steps per second of the rynn suite: with both 128 px cameras rendered, and without rendering.

    python benchmarks/sim_speed.py [--suite spatial] [--task 0] [--steps 300] [--image-size 128] [--cores 1]

`--cores 1` pins the process to one CPU core and asks llvmpipe for one render thread (the issue's target is
>= 300 rendered steps/s on one core). Set before MuJoCo is imported: MUJOCO_GL=egl.
"""

from __future__ import annotations

import argparse
import os
import time


def _pin(cores: int) -> None:
    """Restrict this process (and llvmpipe's threads) to `cores` CPU cores; 0 leaves everything as is."""
    if cores > 0:
        os.environ.setdefault("LP_NUM_THREADS", str(cores))
        os.sched_setaffinity(0, sorted(os.sched_getaffinity(0))[:cores])


def measure(suite: str, task: int, steps: int, image_size: int, render: bool) -> tuple[float, float]:
    """(steps per wall-clock second, steps per CPU second of this process) over `steps` random-action steps.

    Episodes restart on termination; resets are timed too. The CPU-time rate counts every thread of the process
    (llvmpipe renders in its own threads) and is what a core would give when the machine is shared.
    """
    import numpy as np

    import rynn.sim as rs

    env = rs.make_env(suite, task, image_size=image_size, render=render)
    rng = np.random.default_rng(0)
    env.reset(seed=0, options={"init_state": 0})
    env.step(np.zeros(7))  # warm-up: the renderer is created on the first frame
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 7))
        if terminated or truncated:
            env.reset(seed=0, options={"init_state": 0})
    rates = steps / (time.perf_counter() - start), steps / (time.process_time() - cpu)
    env.close()
    return rates


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="spatial")
    parser.add_argument("--task", type=int, default=0)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--image-size", type=int, default=128)
    parser.add_argument("--cores", type=int, default=1, help="pin to this many cores (0: no pinning)")
    args = parser.parse_args(argv)
    _pin(args.cores)
    os.environ.setdefault("MUJOCO_GL", "egl")
    rendered = measure(args.suite, args.task, args.steps, args.image_size, render=True)
    state_only = measure(args.suite, args.task, 3 * args.steps, args.image_size, render=False)
    where = f"{args.suite}/{args.task}, {args.cores or 'all'} core(s), MUJOCO_GL={os.environ['MUJOCO_GL']}"
    print(f"[{where}]  steps/s: wall clock, and per CPU second of this process")
    print(f"rendered (agentview + wrist, {args.image_size} px): {rendered[0]:7.1f} wall  {rendered[1]:7.1f} cpu")
    print(f"no rendering (state only):            {state_only[0]:7.1f} wall  {state_only[1]:7.1f} cpu")


if __name__ == "__main__":
    main()
