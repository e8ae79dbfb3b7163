"""rynn.sim.pool on Ray actors: the local pool's contract (ordered results, bounded in flight, a dead actor costs
only the item that kills it twice) and the same rynn-eval episodes as the local pool, on a local two-CPU Ray
instance; without Ray, --backend ray is a one-line error naming the extra."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from fixtures.pool_runners import SquareOrDie  # the actors import it too

from rynn.cli.eval import main
from rynn.data.record import iter_demos
from rynn.sim.pool import PoolBackend, current_backend, ordered_map, use_backend

TESTS = Path(__file__).resolve().parents[1]  # where `fixtures` lives, for the actors' imports


@pytest.fixture(scope="module")
def ray_backend():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, runtime_env={"env_vars": {"PYTHONPATH": str(TESTS)}})
    yield PoolBackend("ray")
    ray.shutdown()


def test_results_come_back_in_item_order_as_on_the_local_pool(ray_backend):
    runner = SquareOrDie(slow=1.0)  # item 0 finishes last
    local = list(ordered_map(list(range(7)), runner, 2, on_death=lambda i: None, per_worker=2, max_pending=3))
    on_ray = list(ordered_map(list(range(7)), runner, 2, on_death=lambda i: None, per_worker=2, max_pending=3,
                              backend=ray_backend))
    assert on_ray == local == [i * i for i in range(7)]


def test_a_dying_actor_costs_only_the_item_that_kills_it(ray_backend):
    died = []
    out = list(ordered_map(list(range(8)), SquareOrDie(deadly=(2, 5)), 2, on_death=lambda i: died.append(i) or -1,
                           per_worker=2, max_pending=4, backend=ray_backend))
    assert out == [0, 1, -1, 9, 16, -1, 36, 49]
    assert sorted(died) == [2, 5]  # actors run in parallel: which death is confirmed first is a matter of timing


def test_the_recorder_runs_on_ray_even_with_one_worker(ray_backend):
    assert list(iter_demos([3, 1, 2], SquareOrDie(), 1, backend=ray_backend)) == [9, 1, 4]


def test_rynn_eval_gives_the_same_episodes_on_either_backend(ray_backend, tmp_path):
    """Same seeds, same episodes (success, steps, failure, rollout digest); the actors render (EGL) at 32 px."""
    episodes = {}
    for backend in ("local", "ray"):
        out = tmp_path / backend
        assert main(["--policy", "expert", "--suite", "spatial", "--tasks", "0", "--episodes", "2", "--seed", "3",
                     "--render", "--image-size", "32", "--workers", "2", "--backend", backend, "--out", str(out),
                     "--quiet"]) == 0
        data = json.loads((out / "results.json").read_text())["episodes"]
        episodes[backend] = [(e["init_state"], e["success"], e["steps"], e["failure"], e["digest"]) for e in data]
    assert episodes["ray"] == episodes["local"]
    assert [e[:2] for e in episodes["local"]] == [(0, True), (1, True)]
    assert current_backend().name == "local"  # the CLI's use_backend ended with its run


def test_use_backend_is_scoped():
    inner = PoolBackend("local")
    with use_backend(inner):
        assert current_backend() is inner
    assert current_backend() is not inner


@pytest.mark.parametrize(("args", "message"), [
    (["--backend", "ray"], "--backend ray needs Ray, an optional extra: pip install 'rynn[ray]'"),
    (["--address", "auto"], "--address 'auto' names a Ray cluster; it needs --backend ray"),
])
def test_a_missing_ray_or_a_stray_address_is_named(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    assert main(["--policy", "noop", "--out", str(tmp_path / "x"), *args]) == 2
    assert message in capsys.readouterr().err
