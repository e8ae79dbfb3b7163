"""The main job end to end at CI scale: recipes/demo.yaml through rynn-pipeline, with every artefact checked."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
REDUCED = [  # a few demos at 64 px, a few training steps: the same stages and entry points as `make demo`
    "vars.tasks=0,1", "vars.episodes_per_task=3", "vars.train_steps=4", "vars.refit_steps=2", "vars.eval_episodes=1",
    "vars.tokenizer_overrides=vq_train.steps=10", "vars.workers=1", "vars.imagine_horizon=3",
]


def _demo(out: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "rynn.cli.pipeline", str(REPO / "recipes" / "demo.yaml"), f"out={out}", *REDUCED]
    return subprocess.run(cmd, cwd=REPO, env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, text=True,
                          timeout=900)


@pytest.mark.slow
def test_reduced_demo_writes_every_artefact_and_reruns_as_a_no_op(tmp_path):
    out = tmp_path / "demo"
    proc = _demo(out)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]

    report = (out / "report.md").read_text()
    for heading in ("## Policy success in the suite", "### continuous:", "### discrete:", "## Training",
                    "## Continuous head refit", "## World-model imagination", "## Stage wall times"):
        assert heading in report
    for png in (out / "loss_curves.png", out / "imagine" / "strip.png",
                out / "eval" / "continuous" / "success.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    for mode in ("continuous", "discrete"):
        results = json.loads((out / "eval" / mode / "results.json").read_text())
        assert len(results["episodes"]) == 2 and {e["task"] for e in results["episodes"]} == {0, 1}
        assert list((out / "eval" / mode / "videos").glob("*.mp4"))
    metrics = json.loads((out / "imagine" / "metrics.json").read_text())
    assert metrics["horizons"] == [1, 2, 3] and len(metrics["imagined"]["mean"]["psnr"]) == 3
    assert "| 3 |" in report  # the imagination table's last horizon

    again = _demo(out)  # every stage's fingerprint matches: nothing runs again
    assert again.returncode == 0, again.stderr[-3000:]
    assert again.stdout.count("done already") == 9, again.stdout
