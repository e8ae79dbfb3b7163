"""benchmarks/refiner_gate.py: at init the gate is sigmoid(gate_init_bias) and the residual zero, so the measure
reads exactly that; without the gate it reads 1."""

import math

import pytest

from fixtures.benchmark_scripts import load_benchmark
from rynn.refine.data import RefinerDataConfig, record
from rynn.refine.model import Refiner, save_refiner

refiner_gate = load_benchmark("refiner_gate")


def test_the_gate_measure_reads_a_fresh_refiner_s_known_gate_and_zero_residual(tmp_path, tiny_config):
    data = record(RefinerDataConfig(tasks=(0,), episodes=1, max_steps=12, image_size=tiny_config.image_size),
                  tiny_config.region_queries, tmp_path / "data.npz", progress=False)
    gated = save_refiner(Refiner(tiny_config), tmp_path / "gated")
    stats = refiner_gate.gate_stats(str(gated), str(data), batches=2)
    assert stats["gate"] == pytest.approx(1 / (1 + math.exp(-tiny_config.gate_init_bias)), abs=1e-6)
    assert stats["residual"] == 0.0 and stats["moved"] == 0.0
    assert stats["loss_refined"] == stats["loss_nominal"] > 0  # the identity at init: the nominal chunks' loss
    ungated = save_refiner(Refiner(tiny_config.__class__(**{**tiny_config.to_dict(), "use_gate": False})),
                           tmp_path / "ungated")
    assert refiner_gate.gate_stats(str(ungated), str(data), batches=1)["gate"] == 1.0
