"""The rynn suite as a LeRobot env plugin: `lerobot-eval --env.type=rynn --env.task=spatial
--env.discover_packages_path=rynn.integrations.lerobot ...`.

`RynnEnvConfig` (type `rynn`) builds `{suite: {task_id: VectorEnv}}`, the contract of `EnvConfig.create_envs` in
LeRobot 0.6, one vector env per task of each suite named by `task` (a suite, a comma list of suites, or `all`),
restricted to `task_ids` when given. Each sub-env is a `rynn.sim.make_env` task behind `LeRobotRynnEnv`, which
renames the observation to what `lerobot.envs.utils.preprocess_observation` turns into LeRobot's keys:
`pixels/<view>` -> `observation.images.<view>` (uint8 HxWx3 -> float 3xHxW in [0, 1]) and `agent_pos` ->
`observation.state` (8,), and exposes `task_description` (the instruction, paraphrased under the `language`
perturbation), `task` (the task's name) and `_max_episode_steps` (the task's max_steps) for lerobot-eval's rollout.

Init states and seeds: an episode reset with seed `s` starts from init state `(first_init_state + s) mod 50`.
lerobot-eval seeds episode i of every task with `--seed` + i (default 1000, a multiple of 50), so episode i starts
from init state `first_init_state + i`, as episode i of `rynn-eval --first-init-state` does. `options={"init_state":
k}` picks one explicitly; a reset without seed or option (gymnasium's autoreset) draws one from the env's rng.
Perturbations: `perturb` (factor names, or `all`) at `level` with `perturbation_seed` (rynn-eval's `--seed`, which
seeds its perturbed runs) apply rynn.sim.perturb.Perturbation at every reset.

`expert_action=True` adds the suite's scripted expert's next action to every observation (`expert_action`, which
lerobot-eval passes on as `observation.expert_action`): that is how the `rynn_expert` policy
(configuration_rynn.RynnExpertConfig) runs the privileged expert through lerobot-eval.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.envs.utils import _LazyAsyncVectorEnv, freeze_after_episode_end

from rynn.constants import ACTION, ACTION_DIM, DEFAULT_IMAGE_SIZE, EVAL_SEED, OBS_STATE, STATE_DIM, VIEWS, image_key

ENV_TYPE = "rynn"
ALL_SUITES = "all"
PIXELS, AGENT_POS, EXPERT_ACTION = "pixels", "agent_pos", "expert_action"  # keys preprocess_observation reads
FPS = 20  # RynnEnv.metadata["render_fps"]


class LeRobotRynnEnv(gym.Wrapper):
    """A RynnEnv with LeRobot's observation layout and the attributes lerobot-eval's rollout reads."""

    def __init__(self, env: gym.Env, first_init_state: int = 0, expert_action: bool = False,
                 episode_length: int | None = None) -> None:
        super().__init__(env)
        from rynn.sim import NUM_INIT_STATES

        self.num_init_states = NUM_INIT_STATES
        self.first_init_state = first_init_state
        inner = env.observation_space
        spaces: dict[str, gym.Space] = {
            PIXELS: gym.spaces.Dict({v: inner[v] for v in VIEWS}),
            AGENT_POS: inner["state"],
        }
        self._expert = None
        if expert_action:
            from rynn.sim.experts import make_expert

            self._expert = make_expert(env)
            spaces[EXPERT_ACTION] = gym.spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        self.observation_space = gym.spaces.Dict(spaces)
        self.task = env.unwrapped.task_spec.name
        self._max_episode_steps = min(env.unwrapped.max_steps, episode_length or env.unwrapped.max_steps)

    @property
    def task_description(self) -> str:
        """The instruction of the current episode (what rynn-eval passes a policy as `task`)."""
        return str(self.env.unwrapped.instruction)

    def _observation(self, obs: dict[str, np.ndarray]) -> dict[str, Any]:
        out: dict[str, Any] = {PIXELS: {v: obs[v] for v in VIEWS}, AGENT_POS: obs["state"]}
        if self._expert is not None:
            out[EXPERT_ACTION] = np.asarray(self._expert.select_action(obs), dtype=np.float32)
        return out

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset to init state `options["init_state"]`, else `(first_init_state + seed) mod 50`, else a drawn one."""
        options = dict(options or {})
        if options.get("init_state") is None and seed is not None:
            options["init_state"] = (self.first_init_state + int(seed)) % self.num_init_states
        obs, info = self.env.reset(seed=seed, options=options)
        if self._expert is not None:
            self._expert.reset()
        return self._observation(obs), info

    def step(self, action: np.ndarray):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._observation(obs), reward, terminated, truncated, info


@EnvConfig.register_subclass(ENV_TYPE)
@dataclass
class RynnEnvConfig(EnvConfig):
    """lerobot-eval's `--env.*` fields for the rynn suite (see the module docstring)."""

    task: str = "spatial"  # a suite, suites separated by commas, or "all"
    task_ids: list[int] | None = None  # None: every task of each suite
    fps: int = FPS
    image_size: int = DEFAULT_IMAGE_SIZE  # render size of both views (square)
    first_init_state: int = 0
    perturb: list[str] = field(default_factory=list)  # rynn.sim.perturb factors, or ["all"]; empty: the clean suite
    level: int = 2  # perturbation level 1-3
    perturbation_seed: int = EVAL_SEED  # rynn-eval's --seed: the same episodes are perturbed the same way
    expert_action: bool = False  # add the scripted expert's action to each observation (for the rynn_expert policy)
    episode_length: int | None = None  # stop lerobot-eval's rollouts after this many steps; None: the task's max_steps
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    features_map: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.image_size, int) or self.image_size < 8:
            raise ValueError(f"env.image_size must be an int >= 8, got {self.image_size!r}")
        if self.episode_length is not None and self.episode_length < 1:
            raise ValueError(f"env.episode_length must be >= 1 or None, got {self.episode_length}")
        if self.first_init_state < 0:
            raise ValueError(f"env.first_init_state must be >= 0, got {self.first_init_state}")
        self.perturbation()  # a bad factor or level raises here, naming it, before any env is built
        s = self.image_size
        self.features = {ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(ACTION_DIM,)),
                         AGENT_POS: PolicyFeature(type=FeatureType.STATE, shape=(STATE_DIM,))}
        self.features_map = {ACTION: ACTION, AGENT_POS: OBS_STATE}
        for view in VIEWS:
            self.features[f"{PIXELS}/{view}"] = PolicyFeature(type=FeatureType.VISUAL, shape=(s, s, 3))
            self.features_map[f"{PIXELS}/{view}"] = image_key(view)

    def perturbation(self):
        """The rynn.sim.perturb.Perturbation of `perturb` / `level` / `perturbation_seed`, None for the clean suite."""
        if not self.perturb:
            return None
        from rynn.sim.perturb import Perturbation

        if self.level == 0:
            raise ValueError("env.level must be 1..3 with env.perturb (level 0 is the clean suite)")
        return Perturbation(tuple(self.perturb), self.level, self.perturbation_seed)

    def suites(self) -> dict[str, list[int]]:
        """{suite: task ids} of `task` and `task_ids`; errors name the bad suite or ids and the valid ones."""
        from rynn.sim import list_suites, load_suite

        valid = list(list_suites())
        names = valid if self.task == ALL_SUITES else [s.strip() for s in self.task.split(",") if s.strip()]
        bad = [s for s in names if s not in valid]
        if bad or not names:
            raise ValueError(f"unknown rynn suite(s) {bad or self.task!r} in env.task; expected one of {valid}, "
                             f"a comma list of them, or {ALL_SUITES!r}")
        plan = {}
        for name in names:
            n_tasks = len(load_suite(name).tasks)
            ids = list(range(n_tasks)) if self.task_ids is None else [int(t) for t in self.task_ids]
            wrong = [t for t in ids if not 0 <= t < n_tasks]
            if wrong or not ids:
                raise ValueError(f"env.task_ids {self.task_ids} are not tasks of suite {name!r}: valid ids are "
                                 f"0..{n_tasks - 1}")
            plan[name] = ids
        return plan

    @property
    def gym_kwargs(self) -> dict:
        return {"image_size": self.image_size, "render_mode": "rgb_array"}

    def make_one(self, suite: str, task_id: int) -> gym.Env:
        """One sub-env: task `task_id` of `suite`, rendered, perturbed as configured, in LeRobot's layout."""
        from rynn.sim import make_env

        extra = {} if self.perturbation() is None else {"perturbation": self.perturbation()}
        env = make_env(suite, task_id, disable_env_checker=self.disable_env_checker, **self.gym_kwargs, **extra)
        return LeRobotRynnEnv(env, self.first_init_state, self.expert_action, self.episode_length)

    def create_envs(self, n_envs: int, use_async_envs: bool = False) -> dict[str, dict[int, gym.vector.VectorEnv]]:
        """{suite: {task_id: VectorEnv of n_envs sub-envs}}; async envs start their workers on first use."""
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        out: dict[str, dict[int, Any]] = {}
        for suite, ids in self.suites().items():
            out[suite] = {}
            for tid in ids:
                fns = [_EnvFn(self, suite, tid)] * n_envs
                if use_async_envs and n_envs > 1:
                    out[suite][tid] = _LazyAsyncVectorEnv(fns)
                else:
                    out[suite][tid] = gym.vector.SyncVectorEnv(
                        [freeze_after_episode_end(fn) for fn in fns], autoreset_mode=gym.vector.AutoresetMode.NEXT_STEP)
        return out


@dataclass(frozen=True)
class _EnvFn:
    """A picklable sub-env factory (AsyncVectorEnv workers get it pickled)."""

    config: RynnEnvConfig
    suite: str
    task_id: int

    def __call__(self) -> gym.Env:
        return self.config.make_one(self.suite, self.task_id)
