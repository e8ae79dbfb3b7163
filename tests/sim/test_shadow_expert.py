"""benchmarks/shadow_expert.py: the expert shadowing itself agrees with itself and grasps within tolerance, and a
policy that only moves sideways shows a large approach error and never closes."""

from __future__ import annotations

import numpy as np

import rynn.sim as rs
from fixtures.benchmark_scripts import load_benchmark
from rynn.sim.experts import make_expert

shadow_expert = load_benchmark("shadow_expert")


class Sideways:
    def reset(self):
        pass

    def select_action(self, obs):
        return np.array([1.0, 0, 0, 0, 0, 0, -1.0], np.float32)


def test_the_expert_as_its_own_policy_and_a_bad_policy():
    env = rs.make_env("spatial", 0, image_size=32, render=False)
    row = shadow_expert.shadow_episode(env, make_expert(env), 0)
    assert row["success"] and row["closed"]
    assert max(row["approach_error"]) < 0.05 and row["grasp_offset_cm"] < shadow_expert.GRASP_CM
    bad = shadow_expert.shadow_episode(env, Sideways(), 0)
    assert not bad["success"] and not bad["closed"] and max(bad["approach_error"]) > 0.5
    env.close()


def test_the_trace_prints_the_first_steps(capsys):
    env = rs.make_env("spatial", 0, image_size=32, render=False)
    shadow_expert.shadow_episode(env, Sideways(), 0, trace=3)
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("step ")]
    assert len(lines) == 3 and lines[0].startswith("step 1: eef ") and "policy [1.0, 0.0, 0.0, -1.0]" in lines[0]
    assert "nominal" not in lines[0] and " expert [" in lines[0]
    env.close()
