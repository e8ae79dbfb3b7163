"""Run many evaluation episodes, in this process or in a pool of spawned worker processes.

Workers are spawned, never forked: a process forked after its parent made an EGL context hangs at its first render.
Each worker keeps one environment (and the policy built for it) alive while consecutive episodes share a task.
Results come back in the order of the specs, whatever the number of workers, so a run is reproducible.

A worker that dies (a segfault, an out-of-memory kill) breaks the whole process pool. Then the pool is rebuilt,
the episodes that were in flight on it are re-run one at a time in a fresh single worker (an episode is a pure
function of its seed), and only the one that kills its worker again is reported, as FAIL_WORKER_DIED; every other
episode runs normally.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
from tqdm.auto import tqdm

from rynn.eval.episode import EpisodeResult, EpisodeSpec, run_episode
from rynn.sim.rollout import episode_seed, exception_reason
from rynn.eval.policies import Policy, PolicyFactory
from rynn.constants import DEFAULT_IMAGE_SIZE

if TYPE_CHECKING:
    from rynn.sim.perturb import Perturbation

log = logging.getLogger(__name__)

EnvFactory = Callable[[str, int], gym.Env]
FAIL_WORKER_DIED = "worker process died (segfault or out of memory) before this episode finished"


@dataclass(frozen=True)
class SimEnvFactory:
    """Picklable `factory(suite, task) -> env` over `rynn.sim.make_env` (render=False: state-only observations)."""

    image_size: int = DEFAULT_IMAGE_SIZE
    render: bool = True
    object_state: bool = False  # the diagnostic state with every object's position (rynn.sim.env.RynnEnv)
    perturbation: Perturbation | None = None  # applied at every reset (rynn.sim.perturb); a frozen dataclass pickles

    def __call__(self, suite: str, task: int) -> gym.Env:
        from rynn.sim import make_env  # imported in the worker, after MUJOCO_GL is set

        extra = {"object_state": True} if self.object_state else {}
        if self.perturbation is not None:
            extra["perturbation"] = self.perturbation
        return make_env(suite, task, image_size=self.image_size, render=self.render, **extra)


class EpisodeRunner:
    """Runs specs one after another, reusing the env and policy while the (suite, task) stays the same."""

    def __init__(self, env_factory: EnvFactory, policy_factory: PolicyFactory, seed: int,
                 threads: int | None = None) -> None:
        self.env_factory = env_factory
        self.policy_factory = policy_factory
        self.seed = seed
        self.threads = threads  # torch intra-op threads per worker, so that workers do not oversubscribe cores
        self._key: tuple[str, int] | None = None
        self._env: gym.Env | None = None
        self._policy: Policy | None = None

    def _prepare(self, suite: str, task: int) -> tuple[gym.Env, Policy]:
        if self._key != (suite, task) or self._env is None:
            self.close()
            self._env = self.env_factory(suite, task)
            self._policy = self.policy_factory(self._env)
            if self.threads is not None and "torch" in sys.modules:
                sys.modules["torch"].set_num_threads(self.threads)
            self._key = (suite, task)
        return self._env, self._policy

    def __call__(self, spec: EpisodeSpec) -> EpisodeResult:
        """Run one episode; a failure to even build the env or policy is that episode's failure."""
        try:
            env, policy = self._prepare(spec.suite, spec.task)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # noqa: BLE001 - reported as the episode's failure, with its reason
            self.close()
            reason = f"setup failed: {exception_reason(exc)}"
            log.error("%s task %d init %d: %s", spec.suite, spec.task, spec.init_state, reason)
            return _failed(spec, self.seed, reason)
        result = run_episode(env, policy, spec, self.seed)
        if result.failure and result.failure.startswith("exception"):
            log.warning("%s task %d init %d failed: %s", spec.suite, spec.task, spec.init_state, result.failure)
            self.close()  # do not trust a simulator that just raised: rebuild it for the next episode
        return result

    def close(self) -> None:
        """Close the cached env."""
        if self._env is not None:
            self._env.close()
        self._env, self._policy, self._key = None, None, None


def _failed(spec: EpisodeSpec, seed: int, reason: str) -> EpisodeResult:
    """A result for an episode that never ran."""
    ep_seed = episode_seed(seed, spec.suite, spec.task, spec.init_state)
    return EpisodeResult(spec.suite, spec.task, spec.init_state, ep_seed, False, 0, reason, "", 0.0)


_WORKER_RUNNER: EpisodeRunner | None = None
PARENT_POLL_S = 1.0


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


def _init_worker(env_factory: EnvFactory, policy_factory: PolicyFactory, seed: int, threads: int) -> None:
    global _WORKER_RUNNER
    _WORKER_RUNNER = EpisodeRunner(env_factory, policy_factory, seed, threads)
    exit_with_parent()


def _run_in_worker(spec: EpisodeSpec) -> EpisodeResult:
    assert _WORKER_RUNNER is not None, "worker used before _init_worker"
    return _WORKER_RUNNER(spec)


def _run_pool(runner: EpisodeRunner, specs: Sequence[EpisodeSpec], workers: int, bar: tqdm) -> list[EpisodeResult]:
    """Run specs in a spawned process pool; a dead worker costs only its own episode, never a hang."""
    results: list[EpisodeResult | None] = [None] * len(specs)
    todo = list(range(len(specs)))
    while todo:
        suspects = _run_until_broken(runner, specs, todo, workers, results, bar)
        for i in suspects:  # alone, so that a second death names its episode
            if _run_until_broken(runner, specs, [i], 1, results, bar):
                log.error("%s task %d init %d: %s", specs[i].suite, specs[i].task, specs[i].init_state,
                          FAIL_WORKER_DIED)
                results[i] = _failed(specs[i], runner.seed, FAIL_WORKER_DIED)
                bar.update(1)
        todo = [i for i in todo if results[i] is None]
    return [r for r in results if r is not None]


def _run_until_broken(runner: EpisodeRunner, specs: Sequence[EpisodeSpec], todo: Sequence[int], workers: int,
                      results: list[EpisodeResult | None], bar: tqdm) -> list[int]:
    """Run `todo` on a fresh pool with one episode in flight per worker, filling `results`, until done or the
    pool breaks; returns the episodes that were in flight when it broke (empty when all finished)."""
    context = multiprocessing.get_context("spawn")
    initargs = (runner.env_factory, runner.policy_factory, runner.seed, max(1, (os.cpu_count() or 1) // workers))
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_init_worker, initargs=initargs)
    queue = list(todo)
    in_flight: dict[Future, int] = {}
    try:
        while queue or in_flight:
            while queue and len(in_flight) < workers:
                i = queue.pop(0)
                in_flight[pool.submit(_run_in_worker, specs[i])] = i
            done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            broken = False
            for future in sorted(done, key=in_flight.get):
                try:
                    results[in_flight[future]] = future.result()
                    bar.update(1)
                    del in_flight[future]
                except BrokenProcessPool:
                    broken = True
            if broken:
                log.warning("a worker died; rebuilding the pool (episodes in flight: %s)",
                            ", ".join(f"task {specs[i].task} init {specs[i].init_state}" for i in in_flight.values()))
                return sorted(in_flight.values())
        return []
    finally:
        # One shutdown call only: a second one (as `with` makes) resets cancel_futures, and on Ctrl-C the workers
        # would then run every queued episode before the process could exit.
        pool.shutdown(wait=True, cancel_futures=True)


def run_episodes(
    specs: Sequence[EpisodeSpec],
    policy_factory: PolicyFactory,
    env_factory: EnvFactory,
    seed: int = 7,
    workers: int = 1,
    progress: bool = True,
) -> list[EpisodeResult]:
    """Run every spec and return their results in spec order (workers <= 1 runs in this process)."""
    if workers < 1:
        raise ValueError(f"expected workers >= 1, got {workers}")
    runner = EpisodeRunner(env_factory, policy_factory, seed)
    with tqdm(total=len(specs), desc="episodes", unit="ep", disable=not progress) as bar:
        if workers == 1 or len(specs) <= 1:
            results = []
            for spec in specs:
                results.append(runner(spec))
                bar.update(1)
            runner.close()
            return results
        return _run_pool(runner, specs, min(workers, len(specs)), bar)
