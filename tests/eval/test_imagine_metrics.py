"""metrics.json of rynn-imagine, typed (rynn.eval.imagine_metrics): the file the writer makes loads and saves back
byte for byte, bad files are named with their fault, and the pipeline's table and the demo report read the same
numbers as they did from the raw JSON."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from rynn.constants import TASK
from rynn.eval.imagination import Episode, run_imagination
from rynn.eval.imagine_metrics import METRICS_JSON, ImagineMetrics, ImagineMetricsError
from rynn.pipeline.report import _imagine_section, _rel
from rynn.pipeline.results import HORIZONS, IMAGINE_ROWS, imagine_row

VIEWS, SIDE, HORIZON = ("agentview", "wrist"), 16, 10


class _FakeWorldModel:
    """The WorldModel surface run_imagination uses: an identity resize, a lossy 'VQ' and a random imagination."""

    views, image_size = VIEWS, SIDE

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.tok = SimpleNamespace(vq=SimpleNamespace(resize=lambda img: img[None]))

    def encode(self, images: dict[str, np.ndarray]) -> np.ndarray:
        return np.stack([images[v] for v in self.views], axis=1)  # (N, V, S, S, 3)

    def decode(self, codes: np.ndarray) -> np.ndarray:
        return (codes // 32 * 32 + 16).astype(np.uint8)

    def imagine(self, first, actions, temperature=0.0, top_k=None, seed=None) -> np.ndarray:
        return self.rng.integers(0, 256, (len(actions), len(self.views), SIDE, SIDE, 3), dtype=np.uint8)


def _write(folder: Path, seed: int, still_first_step: bool = False) -> dict[str, Any]:
    """One episode through the real writer; with still_first_step nothing moves at +1, so copy-last's PSNR is null."""
    rng = np.random.default_rng(seed)
    first = {v: rng.integers(0, 256, (SIDE, SIDE, 3), dtype=np.uint8) for v in VIEWS}
    frames = {v: rng.integers(0, 256, (HORIZON, SIDE, SIDE, 3), dtype=np.uint8) for v in VIEWS}
    if still_first_step:
        for v in VIEWS:
            frames[v][0] = first[v]
    episode = Episode({**first, TASK: "put the bowl on the plate"}, np.zeros((HORIZON, 7), np.float32), frames)
    return run_imagination(_FakeWorldModel(seed), episode, folder, temperature=0.5, top_k=4, seed=seed)


def _old_imagine_row(folders: list[Path]) -> dict[str, list[float | None]]:
    """rynn.pipeline.results.imagine_row as it read the raw JSON before the file was typed."""
    metrics = [json.loads((f / "metrics.json").read_text()) for f in folders]
    row = {}
    for key in IMAGINE_ROWS:
        for q in ("psnr", "ssim"):
            per_h = []
            for h in HORIZONS:
                vals = [m[key]["mean"][q][m["horizons"].index(h)] for m in metrics
                        if key in m and h in m["horizons"] and m[key]["mean"][q][m["horizons"].index(h)] is not None]
                per_h.append(float(np.mean(vals)) if vals else None)
            row[f"{key}/{q}"] = per_h
    return row


def _old_imagine_section(folder: Path, out: Path) -> list[str]:
    """rynn.pipeline.report._imagine_section as it read the raw JSON before the file was typed."""
    m = json.loads((folder / "metrics.json").read_text())
    lines = ["## World-model imagination", "", f"Task: {m['task']} (views {', '.join(m['views'])}, "
             f"{m['image_size']} px, temperature {m['temperature']}).", "",
             f"![imagination strip]({_rel(folder / 'strip.png', out)})", "",
             "| horizon | imagined PSNR | imagined SSIM | copy-last PSNR | copy-last SSIM | VQ ceiling PSNR | VQ ceiling SSIM |",
             "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for i, h in enumerate(m["horizons"]):
        cells = [f"{m[k]['mean'][q][i]:.3f}" if q == "ssim" else f"{m[k]['mean'][q][i]:.2f}"
                 for k in ("imagined", "copy_last_frame", "vq_recon") for q in ("psnr", "ssim")]
        lines.append(f"| {h} | " + " | ".join(cells) + " |")
    beat = m["summary"].get("horizons_beating_copy_last_frame_psnr")
    if beat is not None:
        lines += ["", f"Horizons where imagination beats copy-the-last-frame in PSNR: {beat} of {len(m['horizons'])}."]
    return lines + [""]


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> dict[str, Any]:
    """One file's content from the real writer, for the tests that spoil or trim it (writing is the slow part)."""
    return _write(tmp_path_factory.mktemp("written"), seed=5)


def _rewrite(folder: Path, data: dict[str, Any]) -> None:
    (folder / METRICS_JSON).write_text(json.dumps(data))


def test_the_written_file_loads_and_saves_back_byte_for_byte(tmp_path):
    returned = _write(tmp_path / "a", seed=1, still_first_step=True)
    text = (tmp_path / "a" / METRICS_JSON).read_text()
    assert text == json.dumps(returned, indent=2) + "\n"  # what the CLI prints from is the file's content
    metrics = ImagineMetrics.load(tmp_path / "a")
    assert metrics.save(tmp_path).read_text() == text
    assert ImagineMetrics.load(tmp_path / METRICS_JSON) == metrics
    assert list(json.loads(text)) == ["horizon", "views", "image_size", "task", "temperature", "top_k", "seed",
                                      "horizons", "summary", "imagined", "vq_recon", "copy_last_frame",
                                      "copy_last_frame_vq"]  # the order the writer has always used
    assert (metrics.horizons, metrics.views, metrics.top_k) == (tuple(range(1, HORIZON + 1)), VIEWS, 4)
    assert metrics.value("copy_last_frame", "psnr", 1) is None  # identical frames: the PSNR is undefined
    assert metrics.value("copy_last_frame", "ssim", 1) == pytest.approx(1.0, abs=1e-5)
    assert metrics.value("imagined", "psnr", 3) == returned["imagined"]["mean"]["psnr"][2]
    assert metrics.value("imagined", "psnr", 3, view="wrist") == returned["imagined"]["per_view"]["wrist"]["psnr"][2]
    assert metrics.value("imagined", "psnr", HORIZON + 1) is None
    assert metrics.horizons_beating("copy_last_frame") == returned["summary"]["horizons_beating_copy_last_frame_psnr"]
    with pytest.raises(KeyError, match="imaginde"):
        metrics.value("imaginde", "psnr", 1)  # a misspelt row is a mistake, not an absent row


def test_a_file_in_the_old_writers_format_saves_back_unchanged(tmp_path):
    """Spelt out as the writer built it before the file was typed (a dict, json.dumps with indent 2)."""
    def block(psnr, ssim):
        return {"per_view": {"agentview": {"psnr": psnr, "ssim": ssim}}, "mean": {"psnr": psnr, "ssim": ssim}}

    rows = {"imagined": block([21.5, 19.0], [0.8, 0.7]), "vq_recon": block([30.25, 30.0], [0.95, 0.94]),
            "copy_last_frame": block([None, 18.0], [1.0, 0.6]), "copy_last_frame_vq": block([31.0, 17.5], [0.9, 0.5])}
    summary = {"imagined": {"psnr": 20.25, "ssim": 0.75}, "vq_recon": {"psnr": 30.125, "ssim": 0.945},
               "copy_last_frame": {"psnr": 18.0, "ssim": 0.8}, "copy_last_frame_vq": {"psnr": 24.25, "ssim": 0.7},
               "horizons_beating_copy_last_frame_psnr": 2, "horizons_beating_copy_last_frame_vq_psnr": 1}
    old = {"horizon": 2, "views": ["agentview"], "image_size": 64, "task": "open the drawer", "temperature": 0.0,
           "top_k": None, "seed": None, "horizons": [1, 2], "summary": summary, **rows}
    text = json.dumps(old, indent=2) + "\n"
    (tmp_path / METRICS_JSON).write_text(text)
    metrics = ImagineMetrics.load(tmp_path)
    assert metrics.value("copy_last_frame", "psnr", 1) is None and metrics.value("vq_recon", "psnr", 1) == 30.25
    assert metrics.save(tmp_path).read_text() == text


def test_the_pipeline_table_and_the_report_read_what_they_read_before(tmp_path):
    folders = [tmp_path / "imagine" / "e0", tmp_path / "imagine" / "e1"]
    _write(folders[0], seed=2)
    _write(folders[1], seed=3, still_first_step=True)
    row = imagine_row("run", folders)
    assert row == {"name": "run", "episodes": 2, **_old_imagine_row(folders)}
    assert row["copy_last_frame/psnr"][0] == ImagineMetrics.load(folders[0]).value("copy_last_frame", "psnr", 1)
    assert _imagine_section(folders[0], tmp_path) == _old_imagine_section(folders[0], tmp_path)
    still = _imagine_section(folders[1], tmp_path)  # the raw reader failed on the null PSNR; now a dash
    assert next(line for line in still if line.startswith("| 1 |")).split(" | ")[3] == "-"


def test_a_file_from_before_the_vq_copy_last_baseline_loads_without_it(tmp_path, written):
    data = json.loads(json.dumps(written))
    del data["copy_last_frame_vq"], data["summary"]["horizons_beating_copy_last_frame_vq_psnr"]
    _rewrite(tmp_path, data)
    metrics = ImagineMetrics.load(tmp_path)
    assert "copy_last_frame_vq" not in metrics.rows and metrics.value("copy_last_frame_vq", "psnr", 1) is None
    assert imagine_row("run", [tmp_path])["copy_last_frame_vq/psnr"] == [None] * len(HORIZONS)
    assert metrics.horizons_beating("copy_last_frame_vq") is None


@pytest.mark.parametrize("spoil, message", [
    (lambda d: d.pop("task"), r"lacks \['task'\]"),
    (lambda d: d.pop("vq_recon"), r"lacks \['vq_recon'\]"),
    (lambda d: d["imagined"]["per_view"].pop("wrist"), r"imagined.per_view lacks views \['wrist'\]"),
    (lambda d: d["imagined"]["mean"].pop("ssim"), r"imagined.mean lacks \['ssim'\]"),
    (lambda d: d.update(image_size="16"), "image_size must be int, got '16'"),
    (lambda d: d.update(top_k=2.5), "top_k must be int or null, got 2.5"),
    (lambda d: d.update(horizons=[1, "2"]), "horizons must be a list of ints"),
    (lambda d: d["vq_recon"]["per_view"]["agentview"]["psnr"].__setitem__(0, "x"),
     "vq_recon.per_view.agentview.psnr must be a list of numbers or null"),
    (lambda d: d["copy_last_frame"]["mean"]["psnr"].pop(), "copy_last_frame.mean.psnr has 9 values for 10 horizons"),
])
def test_a_missing_or_mistyped_field_is_named_with_the_file(tmp_path, written, spoil, message):
    data = json.loads(json.dumps(written))
    spoil(data)
    _rewrite(tmp_path, data)
    with pytest.raises(ImagineMetricsError, match=message) as info:
        ImagineMetrics.load(tmp_path)
    assert str(tmp_path / METRICS_JSON) in str(info.value)


def test_a_missing_file_and_one_that_is_not_json_are_named(tmp_path):
    with pytest.raises(ImagineMetricsError, match="written by rynn-imagine"):
        ImagineMetrics.load(tmp_path)
    (tmp_path / METRICS_JSON).write_text("{not json")
    with pytest.raises(ImagineMetricsError, match="is not JSON") as info:
        imagine_row("run", [tmp_path])  # the pipeline's reader passes the error on
    assert str(tmp_path / METRICS_JSON) in str(info.value)
