"""An evaluation run end to end: validate the config, plan the episodes, run them, print and write the reports."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rynn.config import option
from rynn.constants import DEFAULT_IMAGE_SIZE, EVAL_SEED, STATE_DIM
from rynn.eval.episode import EpisodeSpec
from rynn.eval.harness import EnvFactory, SimEnvFactory, run_episodes
from rynn.eval.policies import BUILTIN_POLICIES, PolicyFactory, resolve_policy
from rynn.eval.report import VIDEOS_DIR, markdown_table, summarize, write_reports
from rynn.eval.robustness import robustness_summary
from rynn.sim.plan import ALL_SUITES, check_episodes, resolve_suites  # noqa: F401 - re-exported



@dataclass
class EvalConfig:
    """Settings of one `rynn-eval` run; `tasks=None` means every task of each suite."""

    policy: str = option(help="expert | noisy-expert | random | noop | a checkpoint folder")
    out: Path = option(help="output folder for results.json, results.md, success.png, videos/")
    suite: str = option("spatial", help="spatial | object | goal | long | all")
    tasks: tuple[int, ...] | None = option(None, help="comma-separated task ids (default: all)")
    episodes: int = option(50, help="episodes per task; episode i uses init state FIRST_INIT_STATE + i")
    first_init_state: int = option(0, help="init state of each task's first episode (e.g. past those a dataset "
                                           "was recorded from)")
    seed: int = option(EVAL_SEED, help="run seed: each episode's seed derives from it and the episode's suite, "
                                       "task and init state, whatever the number of workers")
    workers: int = option(1, help="spawned worker processes (Ray actors with --backend ray)")
    video: int = option(0, help="film the first N episodes of every task (mp4)")
    image_size: int | None = option(None, help=f"render size (default: the size a checkpoint was trained on; "
                                               f"{DEFAULT_IMAGE_SIZE} for the built-ins)")
    policy_options: dict[str, Any] = field(default_factory=dict)  # the checkpoint loader's (--mode, --device, ...)
    render: bool | None = option(None, help="render the cameras (default: only for videos and checkpoint policies)")
    perturb: tuple[str, ...] = option((), help="perturbation factors, comma-separated, or 'all' "
                                               "(eval/perturbations/*.yaml): each one re-runs the clean episodes "
                                               "and adds a row beside the clean one")
    level: int = option(2, help="level of the --perturb factors, 1..3")
    refiner: str | None = option(None, help="a GeoRefiner folder (rynn.refine) that refines the policy's actions; "
                                            "several, comma-separated, average their corrections")

    def __post_init__(self) -> None:
        self.out = Path(self.out)
        if self.perturb:
            from rynn.sim.perturb import Perturbation, parse_factors

            self.perturb = parse_factors(self.perturb)
            if self.level == 0:
                raise ValueError("expected --level 1..3 with --perturb (level 0 is the clean run, always made)")
            Perturbation(self.perturb, self.level)  # a bad level raises here, before any episode runs
        for name in ("episodes", "workers"):
            if getattr(self, name) < 1:
                raise ValueError(f"expected {name} >= 1, got {getattr(self, name)}")
        if self.image_size is not None and self.image_size < 1:
            raise ValueError(f"expected image_size >= 1, got {self.image_size}")
        if self.render is False and self.video > 0:
            raise ValueError(f"videos need rendering: got render=False with video={self.video}")
        if self.video < 0:
            raise ValueError(f"expected video >= 0 (episodes filmed per task), got {self.video}")
        if self.first_init_state < 0:
            raise ValueError(f"expected first_init_state >= 0, got {self.first_init_state}")
        if self.tasks is not None:
            self.tasks = tuple(int(t) for t in self.tasks)
        if self.refiner is not None:
            from rynn.refine.model import refiner_folders

            missing = [str(f) for f in refiner_folders(self.refiner) if not f.is_dir()]
            if missing:
                raise ValueError(f"--refiner must be a refiner folder (config.json + model.safetensors), or several "
                                 f"comma-separated: {missing} in {self.refiner!r} are not folders")

    @property
    def needs_images(self) -> bool:
        """Whether the cameras must be rendered: for videos, for learned policies or a refiner, or when asked to."""
        if self.render is not None:
            return self.render
        return self.video > 0 or self.policy not in BUILTIN_POLICIES or self.refiner is not None

    def to_json(self) -> dict[str, Any]:
        """The config as JSON-ready values (stored in results.json)."""
        data = dataclasses.asdict(self)
        data["out"] = str(self.out)
        return data


def with_refiner(factory: PolicyFactory, config: EvalConfig) -> PolicyFactory:
    """`factory` wrapped by the refiner of `config.refiner` (a picklable RefinedPolicyFactory), else unchanged."""
    if config.refiner is None:
        return factory
    if config.render is False:
        raise ValueError("the refiner reads the camera views: got render=False with --refiner")
    from rynn.refine.policy import refined_factory

    device = config.policy_options.get("device") or "cpu"
    return refined_factory(factory, config.refiner, str(device))


def task_names(plan: dict[str, list[int]]) -> dict[tuple[str, int], str]:
    """The name of every planned task, for the report."""
    from rynn.sim import load_suite

    return {(s, t): load_suite(s).tasks[t].name for s, tasks in plan.items() for t in tasks}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


def plan_episodes(plan: dict[str, list[int]], episodes: int, video: int, out: Path,
                  first_init_state: int = 0) -> list[EpisodeSpec]:
    """Episode i of every task starts from init state first + i; the first `video` episodes per task are filmed."""
    specs = []
    for suite, tasks in plan.items():
        for task in tasks:
            for i in range(episodes):
                init = first_init_state + i
                path = out / VIDEOS_DIR / f"{_slug(suite)}_task{task:02d}_init{init:02d}.mp4" if i < video else None
                specs.append(EpisodeSpec(suite, task, init, None if path is None else str(path)))
    return specs


def render_size(asked: int | None, trained: int | None, policy: str) -> int:
    """The render size of an evaluation: the one the policy was trained on, unless the user asked for another
    (a mismatch would feed the policy frames its tokenizer never saw, and fail silently)."""
    if trained is None:
        return asked or DEFAULT_IMAGE_SIZE
    if asked is not None and asked != trained:
        raise ValueError(f"--image-size {asked} does not match the {trained} px images that {policy} was trained "
                         f"on; leave --image-size out to use {trained}")
    return trained


def wants_object_state(state_dim: int | None, plan: dict[str, list[int]], policy: str) -> bool:
    """Whether the policy reads the diagnostic object state (rynn.sim.env.RynnEnv(object_state=True)); an error
    when its state fits neither the plain state nor the object state of every suite of the plan."""
    from rynn.sim.spec import object_state_dim

    if state_dim is None or state_dim == STATE_DIM:
        return False
    wrong = {s: object_state_dim(s) for s in plan if object_state_dim(s) != state_dim}
    if wrong:
        raise ValueError(f"{policy} reads a {state_dim}-d state, but the suite's state is {STATE_DIM}-d, and its "
                         f"object state {wrong}")
    return True


def evaluate(
    config: EvalConfig,
    policy_factory: PolicyFactory | None = None,
    env_factory: EnvFactory | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the evaluation described by `config`, write its reports, print the table; return the summary."""
    check_episodes(config.episodes, config.first_init_state)
    plan = resolve_suites(config.suite, config.tasks)
    policy_factory = with_refiner(policy_factory or resolve_policy(config.policy, config.policy_options), config)
    config.image_size = render_size(config.image_size, getattr(policy_factory, "image_size", None), config.policy)
    object_state = wants_object_state(getattr(policy_factory, "state_dim", None), plan, config.policy)
    env_factory = env_factory or SimEnvFactory(config.image_size, render=config.needs_images,
                                               object_state=object_state)
    if config.perturb and not isinstance(env_factory, SimEnvFactory):
        raise ValueError(f"--perturb needs the suite's envs (a SimEnvFactory), got {type(env_factory).__name__}")
    specs = plan_episodes(plan, config.episodes, config.video, config.out, config.first_init_state)
    results = run_episodes(specs, policy_factory, env_factory, config.seed, config.workers, progress)
    summary = summarize(results, task_names(plan))
    perturbed = run_perturbed(config, specs, policy_factory, env_factory, progress)
    if perturbed:
        summary["robustness"] = robustness_summary(results, perturbed, config.level)
    write_reports(config.out, results, summary, config.to_json(), perturbed)
    print(markdown_table(summary), end="")
    return summary


def run_perturbed(config: EvalConfig, specs: Sequence[EpisodeSpec], policy_factory: PolicyFactory,
                  env_factory: SimEnvFactory, progress: bool) -> dict[str, list]:
    """{factor: results} of the clean run's episodes (same seeds, same init states) under each factor alone;
    only the clean run is filmed."""
    from rynn.sim.perturb import Perturbation

    specs = [dataclasses.replace(s, video_path=None) for s in specs]
    perturbed = {}
    for factor in config.perturb:
        factory = dataclasses.replace(env_factory, perturbation=Perturbation((factor,), config.level, config.seed))
        perturbed[factor] = run_episodes(specs, policy_factory, factory, config.seed, config.workers, progress)
    return perturbed
