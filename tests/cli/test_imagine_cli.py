"""rynn-imagine end to end on a tiny random checkpoint: strip, video and per-horizon metrics JSON."""

from __future__ import annotations

import json

import imageio.v3 as iio
import numpy as np

from rynn.cli.imagine import main
from rynn.eval.imagination import METRICS_JSON, STRIP_PNG, VIDEO_MP4, frame_scores

from fixtures.rynn_checkpoint import one_torch_thread, tiny_checkpoint  # noqa: F401

HORIZON = 3


def test_imagine_writes_strip_video_and_metrics(tiny_checkpoint, tmp_path):
    out = tmp_path / "imagine"
    argv = ["--checkpoint", str(tiny_checkpoint), "--suite", "spatial", "--task", "0", "--init-state", "3",
            "--horizon", str(HORIZON), "--image-size", "64", "--out", str(out), "--device", "cpu"]
    assert main(argv) == 0
    metrics = json.loads((out / METRICS_JSON).read_text())
    assert metrics["horizons"] == list(range(1, HORIZON + 1))
    for row in ("imagined", "vq_recon", "copy_last_frame", "copy_last_frame_vq"):
        for metric in ("psnr", "ssim"):
            assert len(metrics[row]["mean"][metric]) == HORIZON
            for view in metrics["views"]:
                assert len(metrics[row]["per_view"][view][metric]) == HORIZON
    assert all(-1.0 <= s <= 1.0 for s in metrics["imagined"]["mean"]["ssim"])
    imagined = metrics["imagined"]["mean"]["psnr"]
    for base in ("copy_last_frame", "copy_last_frame_vq"):  # the summary counts what the rows say
        beats = sum(a > b for a, b in zip(imagined, metrics[base]["mean"]["psnr"], strict=True))
        assert metrics["summary"][f"horizons_beating_{base}_psnr"] == beats
    # the VQ reconstruction of the true frames is a real image of them, not noise (a random model's imagination
    # may be anything; its tokenizer was trained on the suite's frames)
    recon = metrics["summary"]["vq_recon"]["psnr"]
    assert 10.0 < recon < 60.0 and recon == np.mean(metrics["vq_recon"]["mean"]["psnr"])
    strip = iio.imread(out / STRIP_PNG)
    assert strip.ndim == 3 and strip.shape[0] > 100 and strip.shape[1] > 100
    assert (out / VIDEO_MP4).stat().st_size > 0


def test_bad_horizon_and_missing_checkpoint(tmp_path, capsys):
    assert main(["--checkpoint", str(tmp_path), "--out", str(tmp_path / "o"), "--horizon", "0"]) == 2
    assert main(["--checkpoint", str(tmp_path / "nope"), "--out", str(tmp_path / "o")]) == 2
    assert "not a rynn model folder" in capsys.readouterr().err


def test_frame_scores_perfect_and_noisy():
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(2, 32, 32, 3), dtype=np.uint8)
    same = frame_scores(frames, frames)
    assert same["psnr"] == [None, None] and all(abs(s - 1.0) < 1e-5 for s in same["ssim"])
    noisy = np.clip(frames.astype(int) + rng.integers(-20, 21, size=frames.shape), 0, 255).astype(np.uint8)
    scores = frame_scores(noisy, frames)
    assert all(15.0 < p < 40.0 for p in scores["psnr"]) and all(s < 0.99 for s in scores["ssim"])
