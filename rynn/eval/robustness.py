"""Robustness rows of a perturbed evaluation: success per factor beside the clean run, on the same episodes."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from rynn.eval.episode import EpisodeResult
from rynn.eval.metrics import wilson_interval

ROBUSTNESS_PNG = "robustness.png"
CLEAN = "clean"


def _row(results: Sequence[EpisodeResult], level: int, clean_rate: float | None) -> dict[str, Any]:
    """Success over all episodes (pooled, so that the Wilson interval counts every episode once) and the drop."""
    n, successes = len(results), sum(r.success for r in results)
    rate = successes / n if n else 0.0
    low, high = wilson_interval(successes, n)
    return {"level": level, "episodes": n, "successes": successes, "success_rate": rate, "ci95": [low, high],
            "drop": None if clean_rate is None else clean_rate - rate}


def robustness_summary(clean: Sequence[EpisodeResult], perturbed: Mapping[str, Sequence[EpisodeResult]],
                       level: int) -> dict[str, Any]:
    """{'clean': row, 'factors': {factor: row}, 'mean_over_factors': ...}; every run must cover the same episodes."""
    key = [(r.suite, r.task, r.init_state) for r in clean]
    for factor, results in perturbed.items():
        if [(r.suite, r.task, r.init_state) for r in results] != key:
            raise ValueError(f"the {factor!r} run covers other episodes than the clean run")
    base = _row(clean, 0, None)
    factors = {f: _row(results, level, base["success_rate"]) for f, results in perturbed.items()}
    mean = float(np.mean([row["success_rate"] for row in factors.values()])) if factors else None
    return {"level": level, CLEAN: base, "factors": factors, "mean_over_factors": mean,
            "mean_drop": None if mean is None else base["success_rate"] - mean}


def robustness_table(robust: Mapping[str, Any]) -> str:
    """The clean row, one row per factor and the mean over factors (LIBERO-Plus's 'Avg') as Markdown."""
    lines = ["| factor | level | success | 95% CI | drop vs clean | episodes |",
             "| --- | ---: | ---: | --- | ---: | ---: |"]
    for name, row in [(CLEAN, robust[CLEAN]), *robust["factors"].items()]:
        low, high = row["ci95"]
        drop = "-" if row["drop"] is None else f"{100 * row['drop']:+.1f} pt"
        lines.append(f"| {name} | {row['level']} | {100 * row['success_rate']:.1f}% | [{100 * low:.1f}, "
                     f"{100 * high:.1f}] | {drop} | {row['episodes']} |")
    if robust["mean_over_factors"] is not None:
        lines.append(f"| **mean over factors** | {robust['level']} | **{100 * robust['mean_over_factors']:.1f}%** | "
                     f"| {100 * robust['mean_drop']:+.1f} pt | |")
    return "\n".join(lines) + "\n"


def plot_robustness(robust: Mapping[str, Any], path: Path) -> Path:
    """Bar chart of success per factor with Wilson 95% error bars; the clean success is the dashed line."""
    names = list(robust["factors"])
    rows = [robust["factors"][n] for n in names]
    rates = [r["success_rate"] for r in rows]
    errors = [[r["success_rate"] - r["ci95"][0] for r in rows], [r["ci95"][1] - r["success_rate"] for r in rows]]
    fig = Figure(figsize=(max(4.0, 0.6 * len(names) + 1.5), 3.5), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(names))
    ax.bar(x, rates, yerr=errors, capsize=3, color="C0")
    ax.axhline(robust[CLEAN]["success_rate"], color="k", linestyle="--", label="clean")
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("success rate")
    ax.set_title(f"success per perturbation factor (level {robust['level']})")
    ax.legend(loc="lower right")
    fig.savefig(path, dpi=100)
    return path
