"""benchmarks/select_refiner.py: the most validation successes wins (ties: the earlier), the chosen candidate's
held-out figures are its own, and validation sharing an episode with the held-out set is refused."""

import json

import pytest

from fixtures.benchmark_scripts import load_benchmark

select_refiner = load_benchmark("select_refiner")


def _results(path, init, wins, n=10, perturbed=None):
    episodes = [{"suite": "spatial", "task": i, "init_state": init, "seed": i, "success": i < wins} for i in range(n)]
    data = {"episodes": episodes}
    if perturbed is not None:
        data["perturbed_episodes"] = {f: [{"success": i < w} for i in range(n)] for f, w in perturbed.items()}
    path.write_text(json.dumps(data))
    return str(path)


def test_the_rule_is_most_validation_successes_and_the_earlier_on_a_tie():
    assert select_refiner.select([3, 7, 7, 2]) == 1
    assert select_refiner.select([5]) == 0
    with pytest.raises(ValueError, match="no candidates"):
        select_refiner.select([])


def test_the_chosen_candidate_is_reported_on_its_own_held_out_and_perturbed_runs(tmp_path):
    val = [_results(tmp_path / f"v{i}.json", 30, w) for i, w in enumerate((4, 6, 5))]
    held = [_results(tmp_path / f"h{i}.json", 40, w) for i, w in enumerate((9, 2, 7))]
    pert = [_results(tmp_path / f"p{i}.json", 40, 0, perturbed={"light": w, "camera": 1}) for i, w in
            enumerate((8, 3, 5))]
    out = select_refiner.report(val, held, pert, bare=held[1], refiners=["r0", "r1", "r2"])
    assert out["chosen"] == 1 and out["validation_successes"] == [4, 6, 5] and out["chosen_refiner"] == "r1"
    assert out["heldout"]["chosen"]["successes"] == 2 and out["heldout"]["each"] == [9, 2, 7]
    assert out["heldout"]["pooled"]["successes"] == 18 and out["heldout"]["pooled"]["episodes"] == 30
    assert out["perturbed"]["chosen"] == {**out["perturbed"]["chosen"], "successes": 4, "episodes": 20}
    lo, hi = out["heldout"]["chosen"]["wilson95"]
    assert lo < 0.2 < hi and out["bare_heldout"]["successes"] == 2


def test_validation_on_the_held_out_episodes_is_refused(tmp_path, capsys):
    same = _results(tmp_path / "v.json", 40, 3)
    held = _results(tmp_path / "h.json", 40, 5)
    with pytest.raises(ValueError, match="share 10 episodes"):
        select_refiner.report([same], [held])
    assert select_refiner.main(["--validation", same, "--heldout", f"{held},{held}"]) == 2
    assert "one entry per candidate" in capsys.readouterr().err
