"""rynn.sim.pool's contract on Ray actors, to spread evaluation episodes or recorded demos over a cluster's nodes.

Each actor holds one copy of the picklable `runner`, like a spawned worker, and asks Ray for one CPU. Ray starts
actors as fresh processes (never forked from this one, which may have made an EGL context), and an actor on another
node does not inherit this process's environment: every actor gets the rendering and offline settings of this one
(`worker_env`), MUJOCO_GL=egl unless set. Actors fate-share with this process: they die with it.

Results come back in item order; at most `per_worker` items are in flight per actor, and `max_pending` bounds those
in flight or waiting for an earlier one, as in rynn.sim.pool. An actor that dies (a segfault, an out-of-memory kill,
a lost node) costs only its own items: it is replaced, its items in flight are re-run one at a time alone on a fresh
actor (an item is a pure function of its seed), and only one that kills that actor too becomes `on_death(item)`. The
other actors keep running meanwhile.
"""

from __future__ import annotations

import logging
import os
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

from rynn.sim.pool import FAIL_WORKER_DIED

log = logging.getLogger(__name__)

T = TypeVar("T")
R = TypeVar("R")
# Forwarded to every actor: how MuJoCo renders, and that the hubs stay offline. RYNN_* variables go along too.
ENV_VARS = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "MUJOCO_EGL_DEVICE_ID", "HF_HUB_OFFLINE", "HF_HOME",
            "HF_DATASETS_DISABLE_PROGRESS_BARS", "TOKENIZERS_PARALLELISM")
ENV_PREFIX = "RYNN_"


class _Worker:
    """One actor: one copy of the runner, kept alive (with its env) between items, like a spawned worker's."""

    def __init__(self, runner: Callable[[Any], Any]) -> None:
        self.runner = runner

    def run(self, item: Any) -> Any:
        return self.runner(item)


@dataclass
class _Slot:
    """One actor and its items in flight (object ref -> item index); `alone`: it runs one suspect item alone."""

    actor: Any
    in_flight: dict[Any, int] = field(default_factory=dict)
    alone: bool = False


def worker_env() -> dict[str, str]:
    """The environment variables every actor is started with (module docstring)."""
    env = {k: v for k, v in os.environ.items() if k in ENV_VARS or k.startswith(ENV_PREFIX)}
    env.setdefault("MUJOCO_GL", "egl")
    return env


def connect(address: str | None) -> Any:
    """The `ray` module, connected to the cluster at `address`; None is Ray's default (RAY_ADDRESS, else the cluster
    `ray start` made on this machine, else a Ray instance started here). A connection this process already made is
    reused: evaluate() calls the pool once per perturbation factor."""
    import ray

    if not ray.is_initialized():
        ray.init(address=address)
    return ray


def ray_ordered_map(items: Sequence[T], runner: Callable[[T], R], workers: int, on_death: Callable[[T], R],
                    per_worker: int = 1, max_pending: int | None = None,
                    address: str | None = None) -> Iterator[R]:
    """`runner(item)` for every item on `workers` Ray actors, yielded in item order (module docstring)."""
    if not items:
        return
    ray = connect(address)
    actor_class = ray.remote(_Worker).options(num_cpus=1, max_restarts=0, runtime_env={"env_vars": worker_env()})
    runner_ref = ray.put(runner)  # stored once, not pickled again for every actor

    def spawn() -> Any:
        return actor_class.remote(runner_ref)

    slots = [_Slot(spawn()) for _ in range(min(workers, len(items)))]
    queue, suspects, done, emitted = deque(range(len(items))), [], {}, 0
    try:
        while emitted < len(items):
            _submit(items, slots, queue, suspects, per_worker, max_pending, len(done))
            owner = {ref: slot for slot in slots for ref in slot.in_flight}
            (ref,), _ = ray.wait(list(owner), num_returns=1)
            slot = owner[ref]
            try:
                done[slot.in_flight[ref]] = ray.get(ref)
            except ray.exceptions.RayActorError as exc:
                if exc.actor_init_failed:  # the runner cannot even be loaded: a bug, not a dead worker
                    raise
                _replace(ray, slot, spawn(), items, suspects, done, on_death)
            else:
                del slot.in_flight[ref]
                slot.alone = False
            while emitted in done:
                yield done.pop(emitted)
                emitted += 1
    finally:
        for slot in slots:
            ray.kill(slot.actor, no_restart=True)


def _submit(items: Sequence[T], slots: list[_Slot], queue: deque[int], suspects: list[int], per_worker: int,
            max_pending: int | None, waiting: int) -> None:
    """Give the actors work: a suspect goes alone to an idle actor, and no new item starts while one waits (so it
    finds an idle actor soon); other items go one per actor per round, in order, while the in-flight plus the
    `waiting` results stay under `max_pending` (or when nothing is in flight)."""
    for slot in slots:
        if suspects and not slot.in_flight:
            i = suspects.pop(0)
            slot.in_flight[slot.actor.run.remote(items[i])] = i
            slot.alone = True
    if suspects:
        return
    for depth in range(per_worker):
        for slot in slots:
            in_flight = sum(len(s.in_flight) for s in slots)
            if not queue or (max_pending is not None and in_flight and in_flight + waiting >= max_pending):
                return
            if not slot.alone and len(slot.in_flight) == depth:
                i = queue.popleft()
                slot.in_flight[slot.actor.run.remote(items[i])] = i


def _replace(ray: Any, slot: _Slot, actor: Any, items: Sequence[T], suspects: list[int], done: dict[int, Any],
             on_death: Callable[[T], Any]) -> None:
    """The slot's actor died: the item it ran alone is `on_death`'s, or its items in flight become suspects; a fresh
    actor takes its place."""
    lost = sorted(slot.in_flight.values())
    if slot.alone:
        log.error("%s: %s", items[lost[0]], FAIL_WORKER_DIED)
        done[lost[0]] = on_death(items[lost[0]])
    else:
        log.warning("a Ray actor died; re-running its items alone (in flight: %s)",
                    ", ".join(str(items[i]) for i in lost))
        suspects.extend(lost)
        suspects.sort()
    ray.kill(slot.actor, no_restart=True)
    slot.actor, slot.in_flight, slot.alone = actor, {}, False
