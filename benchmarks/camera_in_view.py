"""Whether the goal's objects stay in the agentview under the camera factor: fewest pixels of any entity a goal
names, per level, over every task x init states.

    MUJOCO_GL=egl python benchmarks/camera_in_view.py [--levels 0,3] [--inits 10] [--size 64]

Level 0 is the clean camera. An entity with 0 pixels has left the frame: the policy can then find it only with
the wrist camera.
"""

from __future__ import annotations

import argparse
import os


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", default="0,3")
    parser.add_argument("--inits", type=int, default=10)
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--worst", type=int, default=5, help="list this many of the fewest-pixel episodes")
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    import rynn.sim as rs
    from rynn.sim.perturb import Perturbation

    for level in (int(v) for v in args.levels.split(",")):
        rows = []
        for suite in rs.list_suites():
            for task in range(len(rs.load_suite(suite).tasks)):
                pert = Perturbation(("camera",), level, seed=0) if level else None
                env = rs.make_env(suite, task, image_size=args.size, segmentation=True, perturbation=pert)
                u = env.unwrapped
                named = sorted({a for p in u.task_spec.goal for a in p.args})
                for init in range(args.inits):
                    obs, _ = env.reset(seed=0, options={"init_state": init})
                    seg = obs["agentview_segmentation"]
                    pixels = {n: int((seg == u.entity_names.index(n) + 1).sum()) for n in named}
                    name = min(pixels, key=pixels.get)
                    rows.append((pixels[name], f"{suite}/{task} init {init} {name}"))
                env.close()
        rows.sort()
        gone = sum(px == 0 for px, _ in rows)
        print(f"camera level {level}: {gone} of {len(rows)} episodes have a goal entity out of the agentview; "
              f"fewest pixels: " + ", ".join(f"{where} {px}" for px, where in rows[:args.worst]))


if __name__ == "__main__":
    main()
