"""What every rynn console script does first: rendering/offline defaults and logging."""

from __future__ import annotations

import logging
import os


def start(log: bool = True) -> None:
    """Set MUJOCO_GL=egl and HF_HUB_OFFLINE=1 unless the user chose otherwise (before mujoco is imported), and
    log rynn's messages at INFO while third parties (OpenGL, datasets) stay at WARNING."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    if log:
        logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
        logging.getLogger("rynn").setLevel(logging.INFO)
