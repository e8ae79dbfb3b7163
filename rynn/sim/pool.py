"""The one worker pool of rollouts: evaluation episodes and recorded demos run through `ordered_map`.

Workers are spawned, never forked: a process forked after its parent made an EGL context hangs at its first render.
Each worker holds one copy of the picklable `runner` (a callable item -> result that keeps its env alive while
consecutive items share a task). Results come back in the order of the items, whatever the number of workers, so
a run is reproducible. `per_worker` items are in flight per worker; `max_pending` bounds the results in flight or
waiting for an earlier one (bounded memory: a recorded demo holds its frames).

A worker that dies (a segfault, an out-of-memory kill) breaks the whole process pool. Then the pool is rebuilt,
the items that were in flight on it are re-run one at a time in a fresh single worker (an item is a pure function
of its seed), and only one that kills its worker again becomes `on_death(item)`; every other item runs normally.

The same contract runs on Ray actors instead (`PoolBackend("ray", address)`, rynn.sim.pool_ray), to spread a run over
the nodes of a cluster. A console script picks the backend once (`use_backend`), for every `ordered_map` below it:
evaluate() and its perturbed re-runs call the pool several times, and need not thread it through.
"""

from __future__ import annotations

import contextvars
import importlib.util
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

log = logging.getLogger(__name__)

T = TypeVar("T")
R = TypeVar("R")
FAIL_WORKER_DIED = "worker process died (segfault or out of memory) before this episode finished"
PARENT_POLL_S = 1.0

BACKENDS = ("local", "ray")
RAY_INSTALL = "pip install 'rynn[ray]'"

_RUNNER: Callable[[Any], Any] | None = None


@dataclass(frozen=True)
class PoolBackend:
    """Where `ordered_map` runs its workers: "local" spawned processes, or "ray" actors on the cluster at `address`
    ("auto", "ray://host:10001", ...; None starts a Ray instance on this machine). Checked when made, so that a
    missing Ray fails before any episode runs."""

    name: str = "local"
    address: str | None = None

    def __post_init__(self) -> None:
        from rynn.config import ConfigError

        if self.name not in BACKENDS:
            raise ConfigError(f"unknown backend {self.name!r}; expected one of {list(BACKENDS)}")
        if self.name == "local" and self.address is not None:
            raise ConfigError(f"--address {self.address!r} names a Ray cluster; it needs --backend ray")
        if self.name == "ray" and importlib.util.find_spec("ray") is None:
            raise ConfigError(f"--backend ray needs Ray, an optional extra: {RAY_INSTALL}")

    @property
    def remote(self) -> bool:
        """Whether items run away from this process even with one worker (the point of asking for a cluster)."""
        return self.name != "local"


_BACKEND: contextvars.ContextVar[PoolBackend] = contextvars.ContextVar("rynn_pool_backend", default=PoolBackend())


def current_backend() -> PoolBackend:
    """The backend `ordered_map` uses when given none: local, unless inside `use_backend`."""
    return _BACKEND.get()


@contextmanager
def use_backend(backend: PoolBackend) -> Iterator[PoolBackend]:
    """Run every `ordered_map` inside the block on `backend` (a console script's --backend and --address)."""
    token = _BACKEND.set(backend)
    try:
        yield backend
    finally:
        _BACKEND.reset(token)


def exit_with_parent() -> None:
    """In a worker: ignore Ctrl-C (the parent cancels and joins), and exit if the parent dies.

    Pool workers otherwise outlive a parent that was killed, blocked forever on their task queue.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _init_worker(runner: Callable[[Any], Any]) -> None:
    global _RUNNER
    _RUNNER = runner
    exit_with_parent()


def _run_in_worker(item: Any) -> Any:
    assert _RUNNER is not None, "worker used before _init_worker"
    return _RUNNER(item)


def ordered_map(items: Sequence[T], runner: Callable[[T], R], workers: int, on_death: Callable[[T], R],
                per_worker: int = 1, max_pending: int | None = None,
                backend: PoolBackend | None = None) -> Iterator[R]:
    """`runner(item)` for every item in spawned workers (or Ray actors: `backend`, default `current_backend()`),
    yielded in item order (module docstring)."""
    if workers < 1 or per_worker < 1:
        raise ValueError(f"expected workers >= 1 and per_worker >= 1, got {workers} and {per_worker}")
    backend = backend or current_backend()
    if backend.name == "ray":
        from rynn.sim.pool_ray import ray_ordered_map

        yield from ray_ordered_map(items, runner, workers, on_death, per_worker, max_pending, backend.address)
        return
    done: dict[int, R] = {}
    emitted, suspects = 0, []
    while emitted < len(items):
        if suspects:  # alone, so that a second death names its item
            i = suspects.pop(0)
            for j, result in _until_broken(items, runner, [i], 1, 1, None, {}, lambda _: None):
                done[j] = result
            if i not in done:
                log.error("%s: %s", items[i], FAIL_WORKER_DIED)
                done[i] = on_death(items[i])
        else:
            todo = [i for i in range(emitted, len(items)) if i not in done]
            broken: list[int] = []
            for j, result in _until_broken(items, runner, todo, workers, per_worker, max_pending, done,
                                           broken.extend):
                done[j] = result
                while emitted in done:
                    yield done.pop(emitted)
                    emitted += 1
            suspects = sorted(broken)
        while emitted in done:
            yield done.pop(emitted)
            emitted += 1


def _until_broken(items: Sequence[T], runner: Callable[[T], R], todo: list[int], workers: int, per_worker: int,
                  max_pending: int | None, done: dict[int, R],
                  on_break: Callable[[list[int]], Any]) -> Iterator[tuple[int, R]]:
    """Run `todo` (in order) on a fresh pool, yielding (index, result) as they finish, until all finished or the
    pool broke; at a break, `on_break(the indices in flight)`. `done` is the caller's buffer of results waiting for
    an earlier one: with `max_pending`, an index is submitted only while in flight plus waiting stay under it, or
    when nothing is in flight (the first of `todo` is then the next one the caller yields)."""
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_init_worker, initargs=(runner,))
    queue = list(todo)
    in_flight: dict[Future, int] = {}
    try:
        while queue or in_flight:
            while queue and len(in_flight) < per_worker * workers and (
                    max_pending is None or not in_flight or len(in_flight) + len(done) < max_pending):
                i = queue.pop(0)
                in_flight[pool.submit(_run_in_worker, items[i])] = i
            finished, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            broken = False
            for future in sorted(finished, key=in_flight.get):
                try:
                    result = future.result()
                except BrokenProcessPool:
                    broken = True
                    continue
                i = in_flight.pop(future)
                yield i, result
            if broken:
                log.warning("a worker died; rebuilding the pool (in flight: %s)",
                            ", ".join(str(items[i]) for i in in_flight.values()))
                on_break(sorted(in_flight.values()))
                return
    finally:
        # One shutdown call only: a second one (as `with` makes) resets cancel_futures, and on Ctrl-C the workers
        # would then run every queued item before the process could exit.
        pool.shutdown(wait=True, cancel_futures=True)
