"""What a recording's labels say where the fingers hold the block: DAgger labellers against the demos.

    python benchmarks/dagger_labels.py DATASET [DATASET ...]

For each LeRobot dataset (rynn-record output: the demos, or a `--driver` recording with its `--driver-labels`), it
counts the frames whose state has both fingers 15-25 mm from the centre (closed on a 4 cm block; 0 is closed on
nothing, 60 mm open) with the gripper above HELD_Z (off the table: lifted or carried), and the share of those
labelled with an open gripper; and the share of all frames labelled an open-gripper rise (z action above 0.5 with
the gripper open), which the demos never hold. One JSON line per dataset.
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


def label_stats(states: np.ndarray, actions: np.ndarray) -> dict:
    """The counts of the module docstring for states (N, S) and actions (N, A)."""
    slides = states[:, list(FINGERS)]
    held = np.all((slides > HELD_SLIDE[0]) & (slides < HELD_SLIDE[1]), axis=1) & (states[:, 2] > HELD_Z)
    open_ = actions[:, GRIPPER] == GRIPPER_OPEN
    return {"frames": len(states), "held_frames": int(held.sum()),
            "held_labelled_open": round(float(open_[held].mean()), 3) if held.any() else None,
            "open_rise_labels": round(float((open_ & (actions[:, 2] > RISE)).mean()), 3)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("datasets", nargs="+", type=Path)
    args = parser.parse_args(argv)
    for root in args.datasets:
        source = LeRobotSource(root, need_images=False)
        print(json.dumps({"dataset": str(root), **label_stats(source.states, source.actions)}))


if __name__ == "__main__":
    main()
