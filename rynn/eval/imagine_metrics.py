"""`metrics.json` of rynn-imagine, typed: what the imagination writes and what the pipeline's tables and the demo
report read.

    metrics = ImagineMetrics.load(folder)    # errors name the file and what is missing or mistyped
    metrics.value("imagined", "psnr", 5)     # mean over views at horizon 5; None where absent or undefined

The JSON format is the one rynn-imagine has always written (`to_dict` keeps its key order, so a saved file is
byte-identical to the old writer's): the settings, `horizons` (1..H), `summary` (rynn.eval.imagination.summary_of)
and one block per scored row, `{"per_view": {view: {"psnr": [H], "ssim": [H]}}, "mean": {...}}`. A PSNR of
identical frames is null. Files from before the VQ copy-last baseline lack `copy_last_frame_vq`: it loads as absent.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rynn.eval.results_file import read_json, write_json

METRICS_JSON = "metrics.json"
METRICS = ("psnr", "ssim")
SCORED_ROWS = ("imagined", "vq_recon", "copy_last_frame", "copy_last_frame_vq")  # the order the file holds them in
OPTIONAL_ROWS = ("copy_last_frame_vq",)  # added after the first runs were written
SETTINGS = {"horizon": int, "views": list, "image_size": int, "task": str, "temperature": (int, float),
            "top_k": (int, type(None)), "seed": (int, type(None)), "horizons": list, "summary": dict}


class ImagineMetricsError(ValueError):
    """A metrics.json that is missing, not JSON, or not what rynn-imagine writes; the message names the file."""


def _scores(data: Any, where: str, length: int) -> tuple[float | None, ...]:
    """One row of per-horizon scores: a list of `length` numbers or nulls (a bool is no score)."""
    ok = isinstance(data, list) and all(x is None or (isinstance(x, int | float) and not isinstance(x, bool))
                                        for x in data)
    if not ok:
        raise ImagineMetricsError(f"{where} must be a list of numbers or null, got {data!r}")
    if len(data) != length:
        raise ImagineMetricsError(f"{where} has {len(data)} values for {length} horizons")
    return tuple(data)


@dataclass(frozen=True)
class Scores:
    """PSNR (dB) and SSIM at every horizon; None where the score is undefined (the PSNR of identical frames)."""

    psnr: tuple[float | None, ...]
    ssim: tuple[float | None, ...]

    def to_dict(self) -> dict[str, list[float | None]]:
        return {"psnr": list(self.psnr), "ssim": list(self.ssim)}

    @classmethod
    def from_dict(cls, data: Any, where: str, length: int) -> Scores:
        if not isinstance(data, dict):
            raise ImagineMetricsError(f"{where} must be an object of psnr and ssim lists, got {data!r}")
        missing = [m for m in METRICS if m not in data]
        if missing:
            raise ImagineMetricsError(f"{where} lacks {missing}")
        return cls(*(_scores(data[m], f"{where}.{m}", length) for m in METRICS))


@dataclass(frozen=True)
class RowScores:
    """One scored row (imagined frames, a baseline or the VQ ceiling): per view, and the mean over views."""

    per_view: dict[str, Scores]
    mean: Scores

    def to_dict(self) -> dict[str, Any]:
        return {"per_view": {v: s.to_dict() for v, s in self.per_view.items()}, "mean": self.mean.to_dict()}

    @classmethod
    def from_dict(cls, data: Any, where: str, views: list[str], length: int) -> RowScores:
        if not isinstance(data, dict) or not isinstance(data.get("per_view"), dict) or "mean" not in data:
            raise ImagineMetricsError(f"{where} must be an object with per_view and mean, got {data!r}")
        missing = [v for v in views if v not in data["per_view"]]
        if missing:
            raise ImagineMetricsError(f"{where}.per_view lacks views {missing}")
        per_view = {v: Scores.from_dict(data["per_view"][v], f"{where}.per_view.{v}", length) for v in views}
        return cls(per_view, Scores.from_dict(data["mean"], f"{where}.mean", length))


@dataclass(frozen=True)
class ImagineMetrics:
    """The whole file: the settings of the run, its horizons, the summary and the scored rows (SCORED_ROWS order)."""

    horizon: int
    views: tuple[str, ...]
    image_size: int
    task: str
    temperature: float
    top_k: int | None
    seed: int | None
    horizons: tuple[int, ...]
    summary: dict[str, Any]  # summary_of: {row: {psnr, ssim}} means over horizons, horizons_beating_<base>_psnr
    rows: dict[str, RowScores]

    def value(self, row: str, metric: str, horizon: int, view: str | None = None) -> float | None:
        """`metric` of `row` at `horizon` (the mean over views, or one view's); None where the file has no such row
        or horizon or the score is undefined. An unknown row or metric name is a mistake, not an absence."""
        if row not in SCORED_ROWS or metric not in METRICS:
            raise KeyError(f"no scored row {row!r} / metric {metric!r}: rows are {SCORED_ROWS}, metrics {METRICS}")
        if row not in self.rows or horizon not in self.horizons:
            return None
        scores = self.rows[row].mean if view is None else self.rows[row].per_view.get(view)
        return None if scores is None else getattr(scores, metric)[self.horizons.index(horizon)]

    def horizons_beating(self, base: str) -> int | None:
        """At how many horizons the imagined PSNR beats `base`'s (summary_of); None where the file does not say."""
        return self.summary.get(f"horizons_beating_{base}_psnr")

    def to_dict(self) -> dict[str, Any]:
        return {"horizon": self.horizon, "views": list(self.views), "image_size": self.image_size, "task": self.task,
                "temperature": self.temperature, "top_k": self.top_k, "seed": self.seed,
                "horizons": list(self.horizons), "summary": self.summary,
                **{name: scores.to_dict() for name, scores in self.rows.items()}}

    @classmethod
    def from_dict(cls, data: Any, where: str) -> ImagineMetrics:
        """Check every field against what rynn-imagine writes; `where` (the file) starts every error message."""
        if not isinstance(data, dict):
            raise ImagineMetricsError(f"{where}: expected an object, got {type(data).__name__}")
        missing = [k for k in (*SETTINGS, *SCORED_ROWS) if k not in data and k not in OPTIONAL_ROWS]
        if missing:
            raise ImagineMetricsError(f"{where} lacks {missing}: not a rynn-imagine metrics file")
        for name, kind in SETTINGS.items():
            if not isinstance(data[name], kind) or isinstance(data[name], bool):
                raise ImagineMetricsError(f"{where}: {name} must be {_kind_name(kind)}, got {data[name]!r}")
        views, horizons = data["views"], data["horizons"]
        if not all(isinstance(v, str) for v in views):
            raise ImagineMetricsError(f"{where}: views must be a list of strings, got {views!r}")
        if not all(isinstance(h, int) and not isinstance(h, bool) for h in horizons):
            raise ImagineMetricsError(f"{where}: horizons must be a list of ints, got {horizons!r}")
        rows = {r: RowScores.from_dict(data[r], f"{where}: {r}", views, len(horizons))
                for r in SCORED_ROWS if r in data}
        return cls(data["horizon"], tuple(views), data["image_size"], data["task"], data["temperature"],
                   data["top_k"], data["seed"], tuple(horizons), data["summary"], rows)

    def save(self, folder: str | Path) -> Path:
        return write_json(folder, METRICS_JSON, self.to_dict())

    @classmethod
    def load(cls, folder: str | Path) -> ImagineMetrics:
        """The metrics.json of a rynn-imagine folder (or the file itself)."""
        path, data = read_json(folder, METRICS_JSON, "rynn-imagine", ImagineMetricsError)
        return cls.from_dict(data, str(path))


def _kind_name(kind: type | tuple[type, ...]) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join("null" if k is type(None) else k.__name__ for k in kinds)
