"""The one worker pool of rollouts: evaluation episodes and recorded demos run through `ordered_map`.

Workers are spawned, never forked: a process forked after its parent made an EGL context hangs at its first render.
Each worker holds one copy of the picklable `runner` (a callable item -> result that keeps its env alive while
consecutive items share a task). Results come back in the order of the items, whatever the number of workers, so
a run is reproducible. `per_worker` items are in flight per worker; `max_pending` bounds the results in flight or
waiting for an earlier one (bounded memory: a recorded demo holds its frames).

A worker that dies (a segfault, an out-of-memory kill) breaks the whole process pool. Then the pool is rebuilt,
the items that were in flight on it are re-run one at a time in a fresh single worker (an item is a pure function
of its seed), and only one that kills its worker again becomes `on_death(item)`; every other item runs normally.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

log = logging.getLogger(__name__)

T = TypeVar("T")
R = TypeVar("R")
FAIL_WORKER_DIED = "worker process died (segfault or out of memory) before this episode finished"
PARENT_POLL_S = 1.0

_RUNNER: Callable[[Any], Any] | None = None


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
                per_worker: int = 1, max_pending: int | None = None) -> Iterator[R]:
    """`runner(item)` for every item in spawned workers, yielded in item order (module docstring)."""
    if workers < 1 or per_worker < 1:
        raise ValueError(f"expected workers >= 1 and per_worker >= 1, got {workers} and {per_worker}")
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
