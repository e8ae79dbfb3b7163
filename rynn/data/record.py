"""Record scripted-expert demonstrations of the suite as a LeRobotDataset v3 (`rynn-record`).

Episode i of a task starts from the task's init state i. Only successful demonstrations are kept, and no-op steps
(no motion and the gripper command unchanged) are dropped, as in LIBERO's regenerated datasets. With a driver
(DAgger) a policy acts instead of the expert, the expert's action at each state the policy reaches is the label,
and every episode is kept whatever its outcome: its states are the ones the policy needs labels for. Rollouts run in
spawned worker processes (a process forked after its parent rendered with EGL hangs), or on Ray actors (`--backend
ray`); the parent alone writes, in a fixed order, so the dataset does not depend on the number of workers. Crash safety: see `record_progress`.
With `perturb` every demo's env applies those perturbation factors (rynn.sim.perturb) at the given level, seeded by
the recording's seed; the perturbation is part of the settings a `--resume` must repeat.
"""

from __future__ import annotations

import logging
import shutil
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from rynn.constants import (
    ACTION, ACTION_DIM, GRIPPER, MOTION_DIMS, OBS_STATE, STATE_DIM, TASK, VIEWS, image_key,
)
from rynn.data.record_config import ActionNoise, RecordConfig
from rynn.data.record_progress import (
    STATE_COMPLETE,
    STATE_INTERRUPTED,
    STATE_RECORDING,
    Progress,
    commit,
    rollback,
)
from rynn.sim.pool import FAIL_WORKER_DIED, PoolBackend, current_backend, ordered_map
from rynn.sim.rollout import EnvFactory, SimEnvFactory, StepOutcome, episode_seed, exception_reason, run_steps

ExpertFactory = Callable[[Any], Any]  # picklable env -> expert with reset() and select_action(obs)
DriverFactory = Callable[[Any], Any]  # picklable env -> policy (rynn.eval.policies.resolve_policy gives one)


def scripted_expert(env: Any, labels: str = "plan") -> Any:
    """The default expert factory: the suite's scripted expert (imported in the worker, after MUJOCO_GL is set), or
    a driven recording's labeller (`driver_labels`): `corrective` (make_expert's corrective approach) or `state`
    (rynn.sim.experts.state_labels, the phase read from the state)."""
    from rynn.sim.experts import make_expert
    from rynn.sim.experts.state_labels import StateLabeller

    return StateLabeller(env) if labels == "state" else make_expert(env, labels == "corrective")

log = logging.getLogger(__name__)

FPS = 20
ROBOT_TYPE = "rynn_gripper"
NOOP_EPS = 1e-4  # an action whose motion part has a smaller norm moves nothing


def dataset_features(image_size: int, videos: bool, state_dim: int = STATE_DIM) -> dict[str, dict[str, Any]]:
    """LeRobot feature spec: both camera views, the state (8-d unless object_state) and the 7-d action."""
    camera = {"dtype": "video" if videos else "image", "shape": (image_size, image_size, 3),
              "names": ["height", "width", "channels"]}
    features = {image_key(view): dict(camera) for view in VIEWS}
    features[OBS_STATE] = {"dtype": "float32", "shape": (state_dim,), "names": None}
    features[ACTION] = {"dtype": "float32", "shape": (ACTION_DIM,), "names": None}
    return features


def is_noop(action: np.ndarray, previous: np.ndarray | None) -> bool:
    """True when `action` neither moves the gripper nor changes its command (the first action never is)."""
    if previous is None:
        return False
    return bool(np.linalg.norm(action[:GRIPPER]) < NOOP_EPS and action[GRIPPER] == previous[GRIPPER])


@dataclass
class Demo:
    """One expert rollout: the kept (observation, action) frames and how it ended."""

    suite: str
    task: int
    init_state: int
    instruction: str
    success: bool
    steps: int
    noops: int = 0
    failure: str | None = None
    frames: dict[str, np.ndarray] = field(default_factory=dict, repr=False)  # feature key -> (T, ...)
    keep_failures: bool = False  # a DAgger episode: kept whatever its outcome

    @property
    def saved(self) -> bool:
        """Whether the recording keeps this demo: a success, or any driven episode that ran without error."""
        return self.success or (self.keep_failures and self.length > 0)

    def summary(self) -> dict[str, Any]:
        """The progress-file record of this demo."""
        out = {"saved": self.saved, "frames": self.length, "steps": self.steps, "noops": self.noops,
               "failure": self.failure}
        return {**out, "success": self.success} if self.keep_failures else out  # a driven episode: did it succeed

    @property
    def length(self) -> int:
        """Number of kept frames."""
        return len(self.frames.get(ACTION, ()))


def _stack(columns: dict[str, list[np.ndarray]]) -> dict[str, np.ndarray]:
    return {key: np.stack(values) for key, values in columns.items() if values}


def noisy_action(action: np.ndarray, noise: ActionNoise, rng: np.random.Generator) -> np.ndarray:
    """DART: the action to execute, `action` plus N(0, sigma^2) on `noise.dims` (the gripper command is always
    left clean), clipped to [-1, 1]. The dataset stores the clean expert action as the label, so a policy sees
    the states a slightly wrong policy drifts into, each with the expert's correction."""
    if noise.sigma <= 0:
        return action
    out = action.copy()
    dims = list(noise.dims)
    out[dims] = np.clip(out[dims] + rng.normal(0.0, noise.sigma, size=len(dims)), -1.0, 1.0)
    return out.astype(action.dtype)


def rollout_demo(env: Any, expert: Any, suite: str, task: int, init_state: int, seed: int,
                 action_noise: ActionNoise = ActionNoise(), driver: Any = None) -> Demo:
    """Run the expert from `init_state`; keep the non-no-op frames of a successful episode. With `action_noise`
    the env executes the expert's action plus noise (DART) while the frame keeps the clean action. With `driver`
    (a policy: reset(), select_action(obs)) the env executes the driver's action and the frame keeps the expert's
    (DAgger), and the frames are kept whatever the outcome (an error still drops them)."""
    demo = Demo(suite, task, init_state, "", success=False, steps=0, keep_failures=driver is not None)
    columns: dict[str, list[np.ndarray]] = {k: [] for k in (*map(image_key, VIEWS), OBS_STATE, ACTION)}
    outcome = StepOutcome()  # filled as the loop goes: the steps taken survive an exception
    try:
        ep_seed = episode_seed(seed, suite, task, init_state)
        obs, _ = env.reset(seed=ep_seed, options={"init_state": init_state})
        # read after the reset: the language perturbation sets the episode's instruction there
        instruction = demo.instruction = str(getattr(env.unwrapped, "instruction", ""))
        expert.reset()
        rng = np.random.default_rng([ep_seed, 1])
        previous: list[np.ndarray | None] = [None]
        driven: list[np.ndarray] = []  # the driver's action for the observation the expert has just labelled
        if driver is not None:
            if callable(getattr(driver, "seed", None)):
                driver.seed(ep_seed)
            driver.reset()

        def label(o: dict[str, Any]) -> np.ndarray:
            action = np.asarray(expert.select_action({**o, TASK: instruction}), np.float32)
            if driver is not None:
                executed = np.asarray(driver.select_action({**o, TASK: instruction}), np.float32)
                if executed.shape != action.shape or not np.all(np.isfinite(executed)):
                    raise ValueError(f"driver action {executed.tolist()}: expected {action.shape[0]} finite values")
                driven[:] = [executed]
            return action

        def execute(action: np.ndarray) -> np.ndarray:
            return driven[0] if driver is not None else noisy_action(action, action_noise, rng)

        def keep(seen: dict[str, Any], action: np.ndarray) -> None:
            if is_noop(action, previous[0]):
                demo.noops += 1
            else:
                for view in VIEWS:
                    columns[image_key(view)].append(seen[view])
                columns[OBS_STATE].append(np.asarray(seen["state"], dtype=np.float32))
                columns[ACTION].append(action)
            previous[0] = action

        # an unstable simulation (MuJoCo reset it) or a non-finite state ends the demo unsaved, like a timeout
        run_steps(env, label, obs, execute=execute, on_step=keep, outcome=outcome)
        demo.success, demo.failure = outcome.success, outcome.failure
    except Exception as exc:  # noqa: BLE001 - a failed demo is reported and not saved
        demo.success, demo.failure, demo.keep_failures = False, exception_reason(exc), False
    demo.steps = outcome.steps
    if demo.success or demo.keep_failures:
        demo.frames = _stack(columns)
    return demo


class DemoRunner:
    """Rolls demos out one after another, keeping the env and expert while the (suite, task) stays the same."""

    def __init__(self, env_factory: EnvFactory, expert_factory: ExpertFactory, seed: int,
                 action_noise: ActionNoise = ActionNoise(), driver_factory: DriverFactory | None = None) -> None:
        self.env_factory, self.expert_factory, self.seed = env_factory, expert_factory, seed
        self.action_noise, self.driver_factory = action_noise, driver_factory
        self._key: tuple[str, int] | None = None
        self._env: Any = None
        self._expert: Any = None
        self._driver: Any = None

    def __call__(self, item: tuple[str, int, int]) -> Demo:
        suite, task, init_state = item
        if self._key != (suite, task):
            if self._env is not None:
                self._env.close()
            self._env = self.env_factory(suite, task)
            self._expert = self.expert_factory(self._env)
            self._driver = None if self.driver_factory is None else self.driver_factory(self._env)
            self._key = (suite, task)
        return rollout_demo(self._env, self._expert, suite, task, init_state, self.seed, self.action_noise,
                            self._driver)


def iter_demos(items: Sequence[tuple[str, int, int]], runner: DemoRunner, workers: int,
               backend: PoolBackend | None = None) -> Iterator[Demo]:
    """Demos in the order of `items`; with workers > 1 (or Ray actors: `backend`, default rynn.sim.pool's
    current_backend()) at most 2 per worker are in flight or waiting (bounded memory: a demo holds its frames), on
    rynn.sim.pool's pool. A demo whose worker dies twice is not saved."""
    backend = backend or current_backend()
    if workers == 1 and not backend.remote:
        yield from map(runner, items)
        return
    yield from ordered_map(items, runner, workers, on_death=_lost, per_worker=2,
                           max_pending=2 * workers, backend=backend)


def _lost(item: tuple[str, int, int]) -> Demo:
    suite, task, init_state = item
    return Demo(suite, task, init_state, "", success=False, steps=0, failure=FAIL_WORKER_DIED)


def _open_dataset(config: RecordConfig) -> tuple[Any, Progress]:
    """Create the dataset, or reopen it for --resume (rolling back a crashed recording to its last commit)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    progress = Progress.load(config.out) if config.out.exists() else None
    if config.out.exists() and not config.resume:
        raise FileExistsError(f"output folder {str(config.out)!r} exists; pass --resume to continue the recording "
                              "there or choose a new --out")
    if config.out.exists() and progress is None:
        raise FileExistsError(f"{str(config.out)!r} exists but holds no rynn-record progress file; cannot resume it")
    if progress is not None:
        recorded = dict(progress.config)  # recordings older than the option put DART noise on all six dimensions
        recorded.setdefault("action_noise_dims", list(MOTION_DIMS if recorded.get("action_noise") else
                                                      config.action_noise_dims))
        recorded.setdefault("object_state", False)
        recorded.setdefault("perturbation", None)  # recordings older than --perturb were clean
        mismatch = {k: (recorded.get(k), v) for k, v in config.identity().items() if recorded.get(k) != v}
        if mismatch:
            raise ValueError(f"--resume with settings that differ from the recording (recorded, given): {mismatch}")
        if progress.state == STATE_RECORDING:
            log.warning("%s: the last recording did not finish; rolled back %d uncommitted files",
                        config.out, rollback(progress))
        if progress.saved_episodes > 0:
            progress.state = STATE_RECORDING
            progress.save()
            return LeRobotDataset.resume(config.repo_id, root=config.out), progress
        shutil.rmtree(config.out)  # nothing committed: start afresh, but keep the record of failed demos
    features = dataset_features(config.image_size, config.videos, config.state_dim)
    dataset = LeRobotDataset.create(config.repo_id, fps=FPS, features=features, root=config.out,
                                    robot_type=ROBOT_TYPE, use_videos=config.videos)
    fresh = Progress(config.out, config.identity(), done=progress.done if progress else {})
    fresh.save()
    return dataset, fresh


def _write_demo(dataset: Any, demo: Demo) -> None:
    """Append one demo to the dataset as one episode."""
    for t in range(demo.length):
        dataset.add_frame({**{key: values[t] for key, values in demo.frames.items()}, TASK: demo.instruction})
    # parallel_encoding forks encoder processes; with workers=1 this process has an EGL context, so stay serial
    dataset.save_episode(parallel_encoding=False)


def resolve_plan(config: RecordConfig) -> dict[str, list[int]]:
    """{suite: task ids} of the recording, validated against the suite ('all' records every suite)."""
    from rynn.sim.plan import check_episodes, resolve_suites

    check_episodes(config.episodes_per_task)
    return resolve_suites(config.suite, config.tasks)


def record(
    config: RecordConfig,
    env_factory: EnvFactory | None = None,
    expert_factory: ExpertFactory | None = None,
    plan: dict[str, list[int]] | None = None,
    progress_bar: bool = True,
    driver_factory: DriverFactory | None = None,
) -> dict[str, Any]:
    """Record the expert's successful demos into `config.out` (with `config.driver`, every episode that
    `driver_factory`'s policy drives); returns counts per task and in total."""
    if bool(config.driver) != (driver_factory is not None):
        raise ValueError(f"driver {config.driver!r} and driver_factory {driver_factory!r}: a driven recording needs "
                         "both (rynn-record resolves --driver with rynn.eval.policies.resolve_policy), a plain one "
                         "neither")
    plan = plan if plan is not None else resolve_plan(config)
    perturbation = config.sim_perturbation
    if perturbation is not None and env_factory is not None and getattr(env_factory, "perturbation", None) \
            != perturbation:
        raise ValueError(f"--perturb needs an env factory that applies {perturbation}, got {env_factory!r}")
    env_factory = env_factory or SimEnvFactory(config.image_size, object_state=config.object_state,
                                               perturbation=perturbation)
    expert_factory = expert_factory or partial(scripted_expert, labels=config.driver_labels)
    runner = DemoRunner(env_factory, expert_factory, config.seed, config.noise, driver_factory)
    dataset, progress = _open_dataset(config)
    items = [(s, t, i) for s, tasks in plan.items() for t in tasks for i in range(config.episodes_per_task)
             if Progress.key(s, t, i) not in progress.done]
    since_commit = 0
    try:
        with tqdm(items, desc=f"record {config.suite}", unit="ep", disable=not progress_bar) as bar:
            for demo in iter_demos(items, runner, config.workers):
                if demo.saved:
                    _write_demo(dataset, demo)
                    since_commit += 1
                else:
                    log.warning("%s task %d init %d: expert failed (%s), not saved", demo.suite, demo.task,
                                demo.init_state, demo.failure)
                progress.done[Progress.key(demo.suite, demo.task, demo.init_state)] = demo.summary()
                bar.update(1)
                bar.set_postfix(saved=progress.saved_episodes)
                if since_commit >= config.commit_every:
                    dataset = _commit_and_reopen(dataset, progress, config)
                    since_commit = 0
    except BaseException:
        dataset.finalize()
        commit(progress, STATE_INTERRUPTED)
        log.error("recording interrupted: %d demos finalized in %s; rerun with --resume to continue",
                  progress.saved_episodes, config.out)
        raise
    dataset.finalize()
    commit(progress, STATE_COMPLETE)
    return summarize_progress(progress, plan, config.episodes_per_task)


def _commit_and_reopen(dataset: Any, progress: Progress, config: RecordConfig) -> Any:
    """Finalize (a valid dataset on disk), record the commit point, and reopen for appending."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    dataset.finalize()
    commit(progress, STATE_RECORDING)
    return LeRobotDataset.resume(config.repo_id, root=config.out)


def summarize_progress(progress: Progress, plan: dict[str, list[int]], episodes: int) -> dict[str, Any]:
    """Saved demos, expert success and kept frames per task, plus totals."""
    tasks = {}
    for suite, ids in plan.items():
        for task in ids:
            done = [progress.done[Progress.key(suite, task, i)] for i in range(episodes)
                    if Progress.key(suite, task, i) in progress.done]
            tasks[f"{suite}/{task}"] = {"attempted": len(done), "saved": sum(d["saved"] for d in done),
                                        "frames": sum(d["frames"] for d in done),
                                        "noops_dropped": sum(d["noops"] for d in done)}
    return {"root": str(progress.root), "state": progress.state, "episodes": progress.saved_episodes,
            "frames": sum(t["frames"] for t in tasks.values()), "tasks": tasks}
