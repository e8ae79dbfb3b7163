"""benchmarks/layer_probe.py's ridge probe: it recovers what a layer holds linearly, and nothing from noise."""

from __future__ import annotations

import numpy as np

from fixtures.benchmark_scripts import load_benchmark

ridge_probe = load_benchmark("layer_probe").ridge_probe


def test_the_probe_recovers_a_linear_target_and_not_a_random_one() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(600, 20))
    y = np.c_[x @ rng.normal(size=20), rng.normal(size=600), np.zeros(600)]  # linear, noise, constant
    r2, mae = ridge_probe(x[:400], y[:400], x[400:], y[400:])
    assert r2[0] > 0.99 and mae[0] < 0.1
    assert r2[1] < 0.05
    assert np.isnan(r2[2]) and mae[2] < 1e-6  # a constant axis has no R^2, and is predicted exactly
