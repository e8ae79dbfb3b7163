"""What a recording's labels say where the fingers hold the block: DAgger labellers against the demos.

    python benchmarks/dagger_labels.py DATASET [DATASET ...]
    python benchmarks/dagger_labels.py --replay-refiner REFINER [--tasks 0,3,6,9] [--inits 0-2]
    python benchmarks/dagger_labels.py --check-labeller SUITE [--tasks 0-9] [--inits 0-4]

For each LeRobot dataset (rynn-record output: the demos, or a `--driver` recording with its `--driver-labels`), it
counts the frames whose state has both fingers 15-25 mm from the centre (closed on a 4 cm block; 0 is closed on
nothing, 60 mm open) with the gripper above HELD_Z (off the table: lifted or carried), and the share of those
labelled with an open gripper; and the share of all frames labelled an open-gripper rise (z action above 0.5 with
the gripper open), which the demos never hold. One JSON line per dataset; a refiner recording's .npz (its `state`
and `action` arrays) is read as well.

`--replay-refiner` replays the episodes of a `data.driver=noisy-expert data.driver_refiner=REFINER` recording
(rynn/refine/data.py: the same driver, seeded by the init state) with the state labeller asked at every step, and
counts the held-looking frames it labels open by how many fingers really touch the target object: a state at a
block's width need not hold it.

`--check-labeller SUITE` measures the state labeller itself (rynn/sim/experts/state_labels.py): its success acting
alone on the given episodes, and, on the scripted expert's own episodes, the share of steps where the two give the
same gripper command and the same translation (within MOTION_TOL).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from rynn.constants import GRIPPER, GRIPPER_OPEN
from rynn.data.lerobot_io import LeRobotSource

FINGERS = (6, 7)  # the state's finger slides (m from the centre)
HELD_SLIDE = (0.015, 0.025)  # both fingers in this band: closed on a block
HELD_Z = 0.06  # eef height (m, the state's z) above which a closed gripper is off the table
RISE = 0.5  # a z action above this with the gripper open: a rise
MOTION_TOL = 0.05  # --check-labeller: the same translation, to this much in every dimension


def label_stats(states: np.ndarray, actions: np.ndarray) -> dict:
    """The counts of the module docstring for states (N, S) and actions (N, A)."""
    slides = states[:, list(FINGERS)]
    held = np.all((slides > HELD_SLIDE[0]) & (slides < HELD_SLIDE[1]), axis=1) & (states[:, 2] > HELD_Z)
    open_ = actions[:, GRIPPER] == GRIPPER_OPEN
    return {"frames": len(states), "held_frames": int(held.sum()),
            "held_labelled_open": round(float(open_[held].mean()), 3) if held.any() else None,
            "open_rise_labels": round(float((open_ & (actions[:, 2] > RISE)).mean()), 3)}


def held_looking(state: np.ndarray) -> bool:
    """label_stats' held-block test of one state (S,)."""
    return bool(label_stats(state[None], np.zeros((1, GRIPPER + 1), np.float32))["held_frames"])


def replay_touching(refiner: Path, tasks: list[int], inits: list[int]) -> dict:
    """{"touching N": frames} over the held-looking frames the state labeller labels open, and the closed ones."""
    from rynn.constants import TASK
    from rynn.refine.base_chunks import seed_policy
    from rynn.refine.model import load_refiner
    from rynn.refine.noisy_expert import NoisyExpert
    from rynn.refine.policy import RefinedPolicy
    from rynn.sim import make_env
    from rynn.sim.experts import make_expert
    from rynn.sim.experts.state_labels import StateLabeller

    model, counts = load_refiner(refiner), {}
    for task in tasks:
        env = make_env("spatial", task, image_size=model.config.image_size, depth=True, segmentation=True)
        world = env.unwrapped.world
        target = world.task.goal[0].args[0]
        for init in inits:
            labeller, driver = StateLabeller(env), RefinedPolicy(NoisyExpert(make_expert(env)), model)
            obs, _ = env.reset(seed=init, options={"init_state": init})
            seed_policy(driver, init)
            driver.reset()
            done = False
            while not done:
                if held_looking(obs["state"]):
                    opens = labeller.select_action(obs)[GRIPPER] == GRIPPER_OPEN
                    key = f"open, touching {world.touching_fingers(target)}" if opens else "closed"
                    counts[key] = counts.get(key, 0) + 1
                action = driver.select_action({**obs, TASK: env.unwrapped.instruction})
                obs, _, terminated, truncated, _ = env.step(action)
                done = terminated or truncated
        env.close()
    return counts


def check_labeller(suite: str, tasks: list[int], inits: list[int]) -> dict:
    """The state labeller alone (successes) and beside the scripted expert on the expert's path (agreement)."""
    from rynn.sim import make_env
    from rynn.sim.experts import make_expert
    from rynn.sim.experts.state_labels import StateLabeller

    solved, episodes, same_grip, same_motion = 0, 0, [], []
    for task in tasks:
        env = make_env(suite, task, render=False)
        for init in inits:
            for acting in ("labeller", "expert"):
                obs, _ = env.reset(seed=init, options={"init_state": init})
                labeller, expert, done, success = StateLabeller(env), make_expert(env), False, False
                while not done:
                    label = labeller.select_action(obs)
                    if acting == "expert":
                        action = expert.select_action(obs)
                        same_grip.append(action[GRIPPER] == label[GRIPPER])
                        same_motion.append(np.abs(action[:3] - label[:3]).max() <= MOTION_TOL)
                    else:
                        action = label
                    obs, _, terminated, truncated, _ = env.step(action)
                    done, success = terminated or truncated, success or terminated
                if acting == "labeller":
                    solved, episodes = solved + success, episodes + 1
        env.close()
    return {"labeller_solved": int(solved), "episodes": episodes, "expert_steps": len(same_grip),
            "same_gripper": round(float(np.mean(same_grip)), 3),
            "same_translation": round(float(np.mean(same_motion)), 3)}


def _ints(text: str) -> list[int]:
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(t) for t in text.split(",")]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("datasets", nargs="*", type=Path)
    parser.add_argument("--replay-refiner", type=Path)
    parser.add_argument("--check-labeller", metavar="SUITE")
    parser.add_argument("--tasks", default="0,3,6,9")
    parser.add_argument("--inits", default="0-2")
    args = parser.parse_args(argv)
    if not args.datasets and args.replay_refiner is None and args.check_labeller is None:
        parser.error("give DATASET folders or .npz recordings, --replay-refiner or --check-labeller")
    for root in args.datasets:
        if root.suffix == ".npz":
            with np.load(root) as f:
                states, actions = f["state"], f["action"]
        else:
            source = LeRobotSource(root, need_images=False)
            states, actions = source.states, source.actions
        print(json.dumps({"dataset": str(root), **label_stats(states, actions)}))
    if args.replay_refiner is not None:
        counts = replay_touching(args.replay_refiner, _ints(args.tasks), _ints(args.inits))
        print(json.dumps({"replay_refiner": str(args.replay_refiner), "tasks": args.tasks, "inits": args.inits,
                          **counts}))
    if args.check_labeller is not None:
        print(json.dumps({"check_labeller": args.check_labeller, "tasks": args.tasks, "inits": args.inits,
                          **check_labeller(args.check_labeller, _ints(args.tasks), _ints(args.inits))}))


if __name__ == "__main__":
    main()
