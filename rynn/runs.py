"""The layout of a training run's folder, read by evaluation and loading and written by training.

    runs/<name>/checkpoints/step_000200/   a model folder (rynn/model/pretrained.py), train_config.json and the
                                           training state (rynn/training/checkpoints.py)
    runs/<name>/checkpoints/last -> step_000200
"""

from __future__ import annotations

import re
from pathlib import Path

CHECKPOINTS_DIR = "checkpoints"
LAST = "last"
TRAIN_CONFIG_FILE = "train_config.json"  # the resolved recipe a checkpoint was trained with
_STEP_RE = re.compile(r"^step_(\d+)$")


def step_dir_name(step: int) -> str:
    """The folder name of the checkpoint of `step`."""
    return f"step_{step:06d}"


def checkpoints_dir(run_dir: str | Path) -> Path:
    """The folder holding a run's checkpoints."""
    return Path(run_dir) / CHECKPOINTS_DIR


def list_checkpoints(run_dir: str | Path) -> list[Path]:
    """Complete checkpoints of a run, oldest first."""
    root = checkpoints_dir(run_dir)
    if not root.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in root.iterdir() if (m := _STEP_RE.match(p.name)) and p.is_dir()]
    return [p for _, p in sorted(found)]


def latest(run_dir: str | Path) -> Path | None:
    """The checkpoint `last` points to (or the newest step folder if the link is missing); None if none."""
    link = checkpoints_dir(run_dir) / LAST
    if link.is_dir():
        return link.resolve()
    found = list_checkpoints(run_dir)
    return found[-1] if found else None
