"""benchmarks/noisy_expert_errors.py: the errors it re-draws from an episode's seed are the ones the noisy-expert
base drew for that episode, and its grouping counts each episode once."""

import json

import numpy as np

from fixtures.benchmark_scripts import load_benchmark
from rynn.refine.errors import ActionErrorConfig
from rynn.refine.noisy_expert import NoisyExpert

errors_bench = load_benchmark("noisy_expert_errors")


class _Still:
    def reset(self):
        pass

    def select_action(self, observation):
        return np.zeros(7, np.float32)


def test_the_redrawn_errors_are_the_bases_own():
    base = NoisyExpert(_Still())
    for seed in (0, 7, 212758840):
        base.seed(seed)
        drawn = errors_bench.drawn_errors(seed)
        np.testing.assert_array_equal(drawn.offset, base.errors.offset)
        np.testing.assert_array_equal(drawn.scale, base.errors.scale)
        assert drawn.shift == base.errors.shift


def test_episodes_are_grouped_by_shift_and_offset_tercile(tmp_path, capsys):
    seeds = list(range(30))
    episodes = [{"seed": s, "success": s % 3 == 0} for s in seeds]
    out = errors_bench.by_error(episodes)
    assert out["episodes"] == 30 and out["success"] == 10
    by_shift = {int(d): n for d, n in out["shift"].items()}
    assert sum(n for _, n in by_shift.values()) == 30 and sum(w for w, _ in by_shift.values()) == 10
    for d, (wins, n) in by_shift.items():
        mine = [s for s in seeds if errors_bench.drawn_errors(s).shift == d]
        assert n == len(mine) and wins == sum(s % 3 == 0 for s in mine)
    assert sum(n for _, n in out["offset_tercile"].values()) == 30
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"episodes": episodes}))
    assert errors_bench.main(["by-error", f"a={path},{path}"]) == 0
    assert json.loads(capsys.readouterr().out)["a"]["episodes"] == 60


def test_the_variants_switch_off_one_family_each():
    v = errors_bench.variants(ActionErrorConfig())
    assert v["full"] == ActionErrorConfig()
    assert v["none"].offset == v["none"].scale == v["none"].noise == 0 and v["none"].gripper_shift == 0
    assert v["gripper shift only"].gripper_shift == 3 and v["gripper shift only"].offset == 0
    assert v["without the gripper shift"].gripper_shift == 0 and v["without the gripper shift"].offset == 0.35


def test_the_oracle_with_a_zero_bound_is_the_bare_base_and_with_the_refiners_bound_repairs_it():
    """Task 0, init 40 (seed 7): the bare noisy expert fails it (its 220 steps run out); moved towards the state
    labeller by at most GeoRefiner's bound it succeeds."""
    config, where = ActionErrorConfig(), ([0], [40], 7, "spatial", 64)
    bare = errors_bench.run_episodes(config, *where)
    assert errors_bench.run_episodes(config, *where, bound=errors_bench.oracle_bound(0, 0)) == bare
    assert bare[0]["success"] is False
    assert errors_bench.run_episodes(config, *where, bound=errors_bench.oracle_bound(0.5, 2))[0]["success"] is True
