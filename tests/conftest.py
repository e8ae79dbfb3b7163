"""Test-wide settings: offline hubs, EGL rendering, few threads (CI machines have 2 cores)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ["HF_HUB_OFFLINE"] = "1"
os.environ.setdefault("TOKENIZERS_PARALLELISM", "false")
