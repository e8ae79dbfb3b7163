"""Evaluation statistics: Wilson score intervals for success rates and latency percentiles."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

Z_95 = 1.959963984540054  # two-sided 95% standard-normal quantile


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (0.0, 1.0) when there are no trials.

    Preferred over the normal approximation because it stays inside [0, 1] and is sensible at 0% and 100%,
    which is exactly where scripted experts and random policies land.
    """
    if n < 0 or not 0 <= successes <= max(n, 0):
        raise ValueError(f"expected 0 <= successes <= n, got successes={successes}, n={n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    center = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n)) / denom
    # The interval always holds p; at 0 or n successes a float bound can land a rounding error past it.
    return min(p, max(0.0, center - half)), max(p, min(1.0, center + half))


def latency_summary(seconds: Sequence[float]) -> dict[str, float | int | None]:
    """p50 / p95 / mean in milliseconds of a list of call durations (None values when the list is empty)."""
    if len(seconds) == 0:
        return {"n": 0, "p50_ms": None, "p95_ms": None, "mean_ms": None}
    ms = np.asarray(seconds, dtype=np.float64) * 1e3
    return {
        "n": int(ms.size),
        "p50_ms": float(np.percentile(ms, 50)),
        "p95_ms": float(np.percentile(ms, 95)),
        "mean_ms": float(ms.mean()),
    }
