"""A small synthetic LeRobotDataset with the suite's features, for tests and benchmarks before real recordings.

Frames show a coloured table with a few moving blocks (both views), the state follows a smooth trajectory and
actions are its scaled deltas plus a gripper that toggles between -1 and +1.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rynn.constants import ACTION, ACTION_DIM, OBS_STATE, STATE_DIM, TASK, VIEWS, image_key

SYNTHETIC_TASKS = (
    "put the red block in the bowl",
    "open the top drawer of the cabinet",
    "place the blue block on the plate",
    "turn on the stove",
)


def synthetic_features(image_size: int, views: tuple[str, ...] = VIEWS, use_videos: bool = False) -> dict:
    """LeRobot feature spec of the suite's datasets (cameras as images, or as video when asked)."""
    kind = "video" if use_videos else "image"
    feats = {
        image_key(v): {"dtype": kind, "shape": (image_size, image_size, 3), "names": ["height", "width", "channels"]}
        for v in views
    }
    feats[OBS_STATE] = {"dtype": "float32", "shape": (STATE_DIM,), "names": None}
    feats[ACTION] = {"dtype": "float32", "shape": (ACTION_DIM,), "names": None}
    return feats


def _render(rng_colors: np.ndarray, pos: np.ndarray, size: int, view: int) -> np.ndarray:
    """One frame: a background gradient and blocks at `pos` (n, 2) in [0, 1]."""
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float32) / size  # (H, W)
    img = np.empty((size, size, 3), np.float32)
    img[..., 0] = 90 + 60 * yy
    img[..., 1] = 110 + 40 * xx
    img[..., 2] = 130 - 50 * yy * (1 + view)
    half = max(2, size // (10 - 3 * view))
    for (px, py), color in zip(pos, rng_colors, strict=True):
        cx, cy = int(px * (size - 2 * half)) + half, int(py * (size - 2 * half)) + half
        img[cy - half : cy + half, cx - half : cx + half] = color
    return img.clip(0, 255).astype(np.uint8)


def make_synthetic_dataset(
    root: str | Path,
    num_episodes: int = 4,
    episode_length: int = 16,
    image_size: int = 64,
    seed: int = 0,
    fps: int = 20,
    views: tuple[str, ...] = VIEWS,
    num_blocks: int = 3,
    use_videos: bool = False,
):
    """Write a LeRobotDataset v3 at `root` (which must not exist) and return it (finalized)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    rng = np.random.default_rng(seed)
    ds = LeRobotDataset.create(
        repo_id="rynn/synthetic", fps=fps, features=synthetic_features(image_size, views, use_videos), root=root,
        use_videos=use_videos,
    )
    for ep in range(num_episodes):
        colors = rng.uniform(0, 255, size=(num_blocks, 3))
        start = rng.uniform(0, 1, size=(num_blocks, 2))
        vel = rng.uniform(-0.04, 0.04, size=(num_blocks, 2))
        state = rng.uniform(-0.3, 0.3, size=STATE_DIM).astype(np.float32)
        for t in range(episode_length):
            pos = np.clip(start + vel * t, 0, 1)  # (n, 2)
            delta = (0.02 * np.sin(0.3 * t + np.arange(STATE_DIM) + ep)).astype(np.float32)
            action = np.empty(ACTION_DIM, np.float32)
            action[:6] = delta[:6] / 0.05
            action[6] = 1.0 if (t // 5) % 2 else -1.0
            frame = {image_key(v): _render(colors, pos, image_size, i) for i, v in enumerate(views)}
            frame[OBS_STATE] = state.copy()
            frame[ACTION] = action
            frame[TASK] = SYNTHETIC_TASKS[ep % len(SYNTHETIC_TASKS)]
            ds.add_frame(frame)
            state = state + delta
        ds.save_episode()
    ds.finalize()
    return ds
