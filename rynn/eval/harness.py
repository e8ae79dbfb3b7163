"""Run many evaluation episodes, in this process or in a pool of spawned worker processes.

Workers are spawned, never forked: a process forked after its parent made an EGL context hangs at its first render.
Each worker keeps one environment (and the policy built for it) alive while consecutive episodes share a task.
Results come back in the order of the specs, whatever the number of workers, so a run is reproducible.

The pool is rynn.sim.pool's, shared with the recorder: a worker that dies (a segfault, an out-of-memory kill) costs
only the episode that kills its worker twice, reported as FAIL_WORKER_DIED; every other episode runs normally. On
the Ray backend (rynn.sim.pool.PoolBackend) the workers are actors on a cluster, with the same results.
"""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Sequence

import gymnasium as gym
from tqdm.auto import tqdm

from rynn.constants import EVAL_SEED
from rynn.eval.episode import EpisodeResult, EpisodeSpec, run_episode
from rynn.eval.policies import Policy, PolicyFactory
from rynn.sim.pool import FAIL_WORKER_DIED, PoolBackend, current_backend, ordered_map
from rynn.sim.rollout import (  # noqa: F401 - EnvFactory and SimEnvFactory re-exported
    EnvFactory,
    SimEnvFactory,
    episode_seed,
    exception_reason,
    is_exception,
)

log = logging.getLogger(__name__)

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
        if is_exception(result.failure):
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


def run_episodes(
    specs: Sequence[EpisodeSpec],
    policy_factory: PolicyFactory,
    env_factory: EnvFactory,
    seed: int = EVAL_SEED,
    workers: int = 1,
    progress: bool = True,
    backend: PoolBackend | None = None,
) -> list[EpisodeResult]:
    """Run every spec and return their results in spec order (one local worker runs in this process; `backend`:
    the pool's, default rynn.sim.pool.current_backend())."""
    if workers < 1:
        raise ValueError(f"expected workers >= 1, got {workers}")
    backend = backend or current_backend()
    runner = EpisodeRunner(env_factory, policy_factory, seed)
    with tqdm(total=len(specs), desc="episodes", unit="ep", disable=not progress) as bar:
        if not specs or (not backend.remote and (workers == 1 or len(specs) <= 1)):
            results = []
            for spec in specs:
                results.append(runner(spec))
                bar.update(1)
            runner.close()
            return results
        workers = min(workers, len(specs))
        # each worker's torch threads: its share of the cores, so that workers do not oversubscribe them (a Ray
        # actor asks for one CPU of its node)
        threads = 1 if backend.remote else max(1, (os.cpu_count() or 1) // workers)
        pooled = EpisodeRunner(env_factory, policy_factory, seed, threads)
        results = []
        for result in ordered_map(specs, pooled, workers, on_death=lambda spec: _failed(spec, seed, FAIL_WORKER_DIED),
                                  backend=backend):
            results.append(result)
            bar.update(1)
        return results
