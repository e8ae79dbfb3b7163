"""The settings of one `rynn-record` run (RecordConfig) and its DART noise (ActionNoise).

Kept apart from the recorder (rynn.data.record), which imports the simulator: `rynn-record --help` and the
generated options need only this module.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rynn.config import option
from rynn.constants import DEFAULT_IMAGE_SIZE, GRIPPER, MOTION_DIMS, STATE_DIM

# Settings that must match between a recording and its --resume.
RESUME_KEYS = ("suite", "image_size", "videos", "seed", "repo_id", "action_noise", "action_noise_dims",
               "object_state", "perturbation")
DRIVER_KEYS = ("driver", "driver_mode", "driver_labels")  # in the identity only when a driver is set
DRIVER_LABELS = ("plan", "corrective", "state")
# DART noise goes on the translation by default: noise on the rotation too tilted the gripper at every step, and the
# expert then spent three quarters of its frames straightening it (docs/RESULTS.md, section 5)
TRANSLATION_DIMS = (0, 1, 2)


@dataclass(frozen=True)
class ActionNoise:
    """DART noise on the executed action: N(0, sigma^2) on `dims` (default the translation)."""

    sigma: float = 0.0
    dims: tuple[int, ...] = TRANSLATION_DIMS


@dataclass
class RecordConfig:
    """Settings of one `rynn-record` run; `tasks=None` records every task of the suite."""

    suite: str = option(help="spatial | object | goal | long | all")
    out: Path = option(help="dataset root (must not exist unless --resume)")
    tasks: tuple[int, ...] | None = option(None, help="comma-separated task ids (default: all)")
    episodes_per_task: int = option(50, help="init states 0..N-1 of every task")
    image_size: int = option(DEFAULT_IMAGE_SIZE, help="render size (px) of both camera views")
    videos: bool = option(False, help="store cameras as mp4 video instead of images")
    workers: int = option(1, help="spawned rollout processes, or Ray actors with --backend ray (the parent writes)")
    resume: bool = option(False, help="continue an interrupted recording in --out")
    seed: int = option(0, help="run seed: each demo's reset and DART noise derive from it and the demo's suite, "
                               "task and init state")
    commit_every: int = option(10, help="finalize every N saved episodes: a hard crash loses at most N episodes")
    repo_id: str = option("", help="dataset repo id (default rynn/<suite>)")
    action_noise: float = option(0.0, help="DART: execute the expert's action plus N(0, SIGMA^2) noise on the motion "
                                           "dimensions and store the clean action as the label (recorded in "
                                           "record_progress.json)")
    action_noise_dims: tuple[int, ...] = option(
        TRANSLATION_DIMS, help=f"comma-separated action dimensions the DART noise goes on (default "
                               f"{','.join(map(str, TRANSLATION_DIMS))}: the translation; 0,1,2,3,4,5 adds the "
                               f"rotation)")
    object_state: bool = option(False, help="a diagnostic, never a result: the state also holds every object's "
                                            "position, so a policy trained on it needs no perception")
    perturb: tuple[str, ...] = option((), help="perturbation factors, comma-separated, or 'all' "
                                               "(eval/perturbations/*.yaml), applied to every demo and seeded by "
                                               "--seed (recorded in record_progress.json)")
    level: int = option(2, help="level of the --perturb factors, 1..3")
    driver: str = option("", help="DAgger: this rynn-eval --policy (a checkpoint folder or a built-in) acts, and the "
                                  "expert's action at every state it reaches is the label; every episode is kept, "
                                  "success or not (recorded in record_progress.json)")
    driver_mode: str = option("", help="the driver's --mode (continuous | discrete) when it is a checkpoint")
    driver_labels: str = option("plan", help="the expert's labels on the driver's states: plan (its own path, which "
                                             "rises to its travel height before every approach) | corrective (the "
                                             "approach moves sideways from where the gripper is) | state (the "
                                             "phase of the pick and place read from the state, not remembered: a "
                                             "block the driver grasped is carried)")

    def __post_init__(self) -> None:
        self.out = Path(self.out)
        if not (np.isfinite(self.action_noise) and 0.0 <= self.action_noise <= 1.0):
            raise ValueError(f"expected action_noise in [0, 1], got {self.action_noise!r}")
        self.action_noise_dims = tuple(int(d) for d in self.action_noise_dims)
        if not self.action_noise_dims or not set(self.action_noise_dims) <= set(MOTION_DIMS):
            raise ValueError(f"expected action_noise_dims among the motion dimensions {list(MOTION_DIMS)} (the "
                             f"gripper, {GRIPPER}, stays clean), got {list(self.action_noise_dims)}")
        self.repo_id = self.repo_id or f"rynn/{self.suite}"
        for name in ("episodes_per_task", "image_size", "workers", "commit_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"expected {name} >= 1, got {getattr(self, name)}")
        if self.tasks is not None:
            self.tasks = tuple(int(t) for t in self.tasks)
        if self.object_state and self.suite == "all":
            raise ValueError("object_state needs one suite (its scenes fix the state's size), got suite 'all'")
        if (self.driver_mode or self.driver_labels != "plan") and not self.driver:
            raise ValueError(f"driver_mode {self.driver_mode!r} and driver_labels {self.driver_labels!r} need a "
                             "--driver")
        if self.driver_labels not in DRIVER_LABELS:
            raise ValueError(f"expected driver_labels among {DRIVER_LABELS}, got {self.driver_labels!r}")
        if self.driver and self.action_noise > 0:
            raise ValueError(f"--driver (DAgger: the driver's own actions) and --action-noise {self.action_noise} "
                             "(DART: the expert's noised actions) are two ways to leave the expert's states: pick one")
        if self.perturb:
            from rynn.sim.perturb import Perturbation, parse_factors

            self.perturb = parse_factors(self.perturb)
            if self.level == 0:
                raise ValueError("expected --level 1..3 with --perturb (level 0 is the clean recording)")
            Perturbation(self.perturb, self.level, self.seed)  # a bad level raises here, before any demo runs

    @property
    def sim_perturbation(self) -> Any:
        """The rynn.sim.perturb.Perturbation every demo's env applies, or None for a clean recording."""
        if not self.perturb:
            return None
        from rynn.sim.perturb import Perturbation

        return Perturbation(self.perturb, self.level, self.seed)

    @property
    def perturbation(self) -> dict[str, Any] | None:
        """The perturbation as record_progress.json stores it (factors, level, seed), None when clean."""
        p = self.sim_perturbation
        return None if p is None else {"factors": list(p.factors), "level": p.level, "seed": p.seed}

    @property
    def state_dim(self) -> int:
        """The size of the recorded state."""
        if not self.object_state:
            return STATE_DIM
        from rynn.sim.spec import object_state_dim

        return object_state_dim(self.suite)

    def identity(self) -> dict[str, Any]:
        """The settings a resumed recording must share with the original one (the driver's only when one is set:
        recordings made before it existed resume as they did)."""
        keys = RESUME_KEYS + (DRIVER_KEYS if self.driver else ())
        return {k: list(v) if isinstance(v := getattr(self, k), tuple) else v for k in keys}  # as in JSON

    @property
    def noise(self) -> ActionNoise:
        return ActionNoise(self.action_noise, self.action_noise_dims)
