"""mp4 writing for evaluation videos (imageio with its ffmpeg plugin)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

# libx264 with yuv420p needs even frame sides; imageio pads (rescales) to a multiple of this block.
MACRO_BLOCK = 2


def write_video(path: str | Path, frames: Sequence[np.ndarray], fps: int) -> Path:
    """Write uint8 (H, W, 3) frames to an H.264 mp4 at `fps`; returns the path."""
    if len(frames) == 0:
        raise ValueError(f"no frames to write to {path}")
    first = np.asarray(frames[0])
    if first.ndim != 3 or first.shape[-1] != 3 or first.dtype != np.uint8:
        raise ValueError(f"expected frames of shape (H, W, 3) uint8, got {first.shape} {first.dtype}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=MACRO_BLOCK, ffmpeg_log_level="error")
    with writer:
        for frame in frames:
            writer.append_data(np.asarray(frame))
    return path
