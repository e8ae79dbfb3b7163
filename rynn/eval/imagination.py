"""Imagination against the simulator: replay an expert episode's actions in sim and in the world model, score the
imagined frames per horizon (PSNR/SSIM from torchmetrics) beside the VQ reconstruction ceiling and the
copy-the-last-frame baseline, and write a strip (PNG), a video (mp4) and the metrics (JSON).

Frames are compared at the world model's resolution (the VQ tokenizer's image size): the true frames are resized
to it first, the same way the policy and the world model see them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torchmetrics.functional.image import peak_signal_noise_ratio, structural_similarity_index_measure

from rynn.constants import TASK
from rynn.eval.imagine_metrics import METRICS, ImagineMetrics, RowScores, Scores
from rynn.eval.imagine_metrics import METRICS_JSON as METRICS_JSON  # the CLI and its tests name the file from here
from rynn.eval.video import write_video
from rynn.world_model import WorldModel

STRIP_PNG, VIDEO_MP4 = "strip.png", "imagine.mp4"
ROWS = ("true", "vq_recon", "imagined")
MIN_DISPLAY = 128  # frames are upscaled (nearest) to at least this side in the strip and video
GAP = 2  # pixels between tiles


@dataclass
class Episode:
    """An expert rollout: the first observation, the H actions taken and the H frames that followed."""

    first: dict[str, Any]  # the observation at t = 0 plus "task"
    actions: np.ndarray  # (H, 7)
    frames: dict[str, np.ndarray]  # view -> (H, S, S, 3) uint8 at the simulator's resolution


def expert_episode(suite: str, task: int, init_state: int, horizon: int, image_size: int, seed: int = 0) -> Episode:
    """Roll the scripted expert for up to `horizon` steps from a fixed init state (stops early on success)."""
    from rynn.sim import make_env
    from rynn.sim.experts import make_expert
    from rynn.sim.rollout import run_steps

    env = make_env(suite, task, image_size=image_size)
    try:
        obs, _ = env.reset(seed=seed, options={"init_state": init_state})
        expert = make_expert(env)
        expert.reset()
        first = {**obs, TASK: str(env.unwrapped.instruction)}
        actions, seen = [], []
        outcome = run_steps(env, lambda o: np.asarray(expert.select_action(o), np.float32), obs,
                            on_step=lambda o, a: (seen.append(o), actions.append(a)), max_steps=horizon)
        frames = [*seen[1:], outcome.obs]  # the observation after each action
    finally:
        env.close()
    views = [k for k in first if isinstance(first[k], np.ndarray) and first[k].ndim == 3]
    return Episode(first, np.stack(actions), {v: np.stack([f[v] for f in frames]) for v in views})


def _to_nchw(frames: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.array(frames)).permute(0, 3, 1, 2).float()  # (N, 3, S, S)


def frame_scores(pred: np.ndarray, true: np.ndarray) -> dict[str, list[float | None]]:
    """Per-frame PSNR (dB) and SSIM of uint8 frames (N, S, S, 3) vs (N, S, S, 3); identical frames give None PSNR."""
    p, t = _to_nchw(pred), _to_nchw(true)
    psnr = peak_signal_noise_ratio(p, t, data_range=255.0, reduction="none", dim=(1, 2, 3))  # (N,)
    ssim = structural_similarity_index_measure(p, t, data_range=255.0, reduction="none")  # (N,)
    return {"psnr": [float(x) if math.isfinite(float(x)) else None for x in psnr],
            "ssim": [float(x) for x in ssim]}


def horizon_metrics(true: np.ndarray, rows: dict[str, np.ndarray], views: tuple[str, ...]) -> dict[str, RowScores]:
    """{row: RowScores} (per view and the mean over views, one score per horizon) for frames (H, V, S, S, 3)."""
    out: dict[str, RowScores] = {}
    for name, pred in rows.items():
        per_view = {v: frame_scores(pred[:, i], true[:, i]) for i, v in enumerate(views)}
        mean = []
        for metric in METRICS:
            cols = np.array([[np.nan if x is None else x for x in per_view[v][metric]] for v in views])  # (V, H)
            mean.append(tuple(None if np.all(np.isnan(c)) else float(np.nanmean(c)) for c in cols.T))
        views_scores = {v: Scores(*(tuple(s[m]) for m in METRICS)) for v, s in per_view.items()}
        out[name] = RowScores(views_scores, Scores(*mean))
    return out


def summary_of(scored: dict[str, RowScores]) -> dict[str, Any]:
    """Mean PSNR/SSIM over horizons per row, and at how many horizons the imagination beats copying the last frame."""
    def mean(xs: tuple[float | None, ...]) -> float | None:
        vals = [x for x in xs if x is not None]
        return float(np.mean(vals)) if vals else None

    out: dict[str, Any] = {row: {m: mean(getattr(v.mean, m)) for m in METRICS} for row, v in scored.items()}
    im = scored["imagined"].mean.psnr
    for base in ("copy_last_frame", "copy_last_frame_vq"):
        out[f"horizons_beating_{base}_psnr"] = sum(
            1 for a, b in zip(im, scored[base].mean.psnr, strict=True) if a is not None and (b is None or a > b)
        )
    return out


def _upscale(frames: np.ndarray) -> np.ndarray:
    """Nearest-neighbour upscale (..., S, S, 3) to at least MIN_DISPLAY pixels a side."""
    f = max(1, -(-MIN_DISPLAY // frames.shape[-2]))
    return frames.repeat(f, axis=-3).repeat(f, axis=-2)


def _tile(rows: list[list[np.ndarray]]) -> np.ndarray:
    """A grid of equal-size (h, w, 3) tiles with white gaps."""
    h, w = rows[0][0].shape[:2]
    canvas = np.full((len(rows) * (h + GAP) - GAP, len(rows[0]) * (w + GAP) - GAP, 3), 255, np.uint8)
    for r, row in enumerate(rows):
        for c, tile in enumerate(row):
            canvas[r * (h + GAP) : r * (h + GAP) + h, c * (w + GAP) : c * (w + GAP) + w] = tile
    return canvas


def write_strip(path: Path, first: dict[str, np.ndarray], rows: dict[str, np.ndarray],
                views: tuple[str, ...]) -> Path:
    """PNG: for every view, one line per row (true | VQ recon | imagined), t = 0 first, then each horizon.

    first: {row: (V, S, S, 3)} the t = 0 tile of each row; rows: {row: (H, V, S, S, 3)}. Lines and columns are
    labelled.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first, rows = {k: _upscale(v) for k, v in first.items()}, {k: _upscale(v) for k, v in rows.items()}
    lines = [[first[name][v]] + list(rows[name][:, v]) for v in range(len(views)) for name in ROWS]
    canvas = _tile(lines)
    side = lines[0][0].shape[0] + GAP
    fig, ax = plt.subplots(figsize=(canvas.shape[1] / 100 + 1.6, canvas.shape[0] / 100 + 0.6), dpi=100)
    ax.imshow(canvas, interpolation="nearest")
    ax.set_yticks([side * (i + 0.5) for i in range(len(lines))], [f"{v}\n{n}" for v in views for n in ROWS])
    ax.set_xticks([side * (i + 0.5) for i in range(len(lines[0]))],
                  ["t=0"] + [f"+{h}" for h in range(1, len(lines[0]))])
    ax.tick_params(length=0, labelsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_comparison_video(path: Path, rows: dict[str, np.ndarray], fps: int) -> Path:
    """mp4: each frame shows true | VQ recon | imagined side by side, one line per view."""
    rows = {k: _upscale(v) for k, v in rows.items()}
    horizon, n_views = rows[ROWS[0]].shape[:2]
    frames = [_tile([[rows[name][h, v] for name in ROWS] for v in range(n_views)]) for h in range(horizon)]
    return write_video(path, frames, fps=fps)


def run_imagination(wm: WorldModel, episode: Episode, out: Path, temperature: float = 0.0, top_k: int | None = None,
                    seed: int | None = None, fps: int = 5) -> dict[str, Any]:
    """Imagine the episode, score it, write strip/video/metrics into `out`; returns metrics.json's content as a dict
    (what rynn-imagine prints from; readers of the file use ImagineMetrics.load)."""
    out.mkdir(parents=True, exist_ok=True)
    views = wm.views
    true = np.stack([np.stack([wm.tok.vq.resize(episode.frames[v][h])[0] for v in views])
                     for h in range(len(episode.actions))])  # (H, V, S, S, 3)
    first = np.stack([wm.tok.vq.resize(episode.first[v])[0] for v in views])  # (V, S, S, 3)
    imagined = wm.imagine(episode.first, episode.actions, temperature=temperature, top_k=top_k, seed=seed)
    recon = wm.decode(wm.encode({v: true[:, i] for i, v in enumerate(views)}))  # (H, V, S, S, 3)
    first_recon = wm.decode(wm.encode({v: first[i][None] for i, v in enumerate(views)}))[0]  # (V, S, S, 3)
    copy_last = np.broadcast_to(first, true.shape)  # the last observed frame, held
    # The same through the VQ: what a world model that predicts "nothing moves" would output, so imagined frames
    # can be judged against it without the VQ's own loss counting against them.
    copy_last_recon = np.broadcast_to(first_recon, true.shape)
    rows = {"true": true, "vq_recon": recon, "imagined": imagined}
    scored = horizon_metrics(true, {"imagined": imagined, "vq_recon": recon, "copy_last_frame": copy_last,
                                    "copy_last_frame_vq": copy_last_recon}, views)
    horizons = tuple(range(1, len(episode.actions) + 1))
    metrics = ImagineMetrics(len(episode.actions), tuple(views), wm.image_size, episode.first[TASK], temperature,
                             top_k, seed, horizons, summary_of(scored), scored)
    metrics.save(out)
    # At t = 0 the imagined line shows what the model is given: the VQ codes of the observed frame.
    write_strip(out / STRIP_PNG, {"true": first, "vq_recon": first_recon, "imagined": first_recon}, rows, views)
    write_comparison_video(out / VIDEO_MP4, rows, fps)
    return metrics.to_dict()
