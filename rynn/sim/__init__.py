"""The rynn simulation suite: LIBERO-like MuJoCo tabletop tasks, registered with gymnasium.

`import rynn.sim` registers `rynn/{suite}-v1` for the four suites; `make_env` is the same env
`gymnasium.make` returns. Modules: `spec` (suite YAML -> SuiteSpec/TaskSpec), `assets` (object kinds from
primitives), `scene` (the MJCF of a task), `init_states` (the 50 seeded init states), `world` (named access to
the simulator state), `predicates` (On/In/Open/Close/TurnOn), `env` (RynnEnv), `experts` (scripted experts).
"""

from __future__ import annotations

import gymnasium as gym

from rynn.sim.init_states import NUM_INIT_STATES
from rynn.sim.spec import SuiteError, SuiteSpec, TaskSpec, list_suites, load_suite
from rynn.constants import DEFAULT_IMAGE_SIZE

__all__ = ["NUM_INIT_STATES", "SuiteError", "SuiteSpec", "TaskSpec", "env_id", "list_suites", "load_suite",
           "make_env"]


def env_id(suite: str) -> str:
    """The gymnasium id of `suite`, e.g. 'rynn/spatial-v1'."""
    return f"rynn/{suite}-v1"


def _register() -> None:
    for suite in list_suites():
        if env_id(suite) not in gym.registry:
            gym.register(id=env_id(suite), entry_point="rynn.sim.env:RynnEnv", kwargs={"suite": suite})


def make_env(suite: str, task: int | str = 0, image_size: int = DEFAULT_IMAGE_SIZE, depth: bool = False,
             segmentation: bool = False, render: bool = True, **kwargs) -> gym.Env:
    """`gymnasium.make` of task `task` of `suite`; unknown suites or tasks raise SuiteError naming the valid ones."""
    if suite not in list_suites():
        raise SuiteError(f"unknown suite {suite!r}; valid suites: {list_suites()}")
    return gym.make(env_id(suite), task=task, image_size=image_size, depth=depth, segmentation=segmentation,
                    render=render, **kwargs)


_register()
