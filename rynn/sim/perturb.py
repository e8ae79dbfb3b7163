"""Perturbations of the suite (camera, light, table, object colour, robot start, sensor noise, language,
distractors, layout, object size), at reset.

The factors and their level ranges are data (`eval/perturbations/{factor}.yaml`); this module validates them and
applies them to a RynnEnv. A perturbation is a pure function of (factor, level, seed, suite, task, init state):
its random stream is seeded from a sha256 of those, so an episode is perturbed the same way on any worker. No
factor touches the init state (object placement) or the goal predicates, and the clean model values are restored
before every episode's perturbation is applied, because an env is reused across episodes. The sensor noise goes on
the RGB observations (what a policy sees); `env.render()` shows the perturbed scene without it. The factors that
change geometry (distractors, layout, object_size) live in rynn.sim.perturb_geometry; they are applied first, in
APPLY_ORDER, whatever order the factors were named in, so that a combination is the same perturbation.
"""

from __future__ import annotations

import colorsys
import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
import yaml

from rynn.constants import VIEWS
from rynn.sim import perturb_geometry
from rynn.sim.scene import TABLE_TOP
from rynn.sim.world import yaw_quat

if TYPE_CHECKING:
    from rynn.sim.env import RynnEnv

# Factor -> the parameters its YAML levels give, in the order the appliers below read them.
PARAMS: dict[str, tuple[str, ...]] = {
    "camera": ("azimuth_deg", "elevation_deg", "distance"),
    "light": ("intensity", "color", "direction_deg"),
    "table": ("table", "floor"),
    "object_color": ("hue_deg", "saturation", "value"),
    "robot_init": ("xy", "z", "yaw_deg"),
    "sensor_noise": ("noise_std", "blur_sigma"),
    "language": ("paraphrase",),
    "distractors": ("count",),
    "layout": ("xy", "yaw_deg"),
    "object_size": ("scale",),
}
FACTORS = tuple(PARAMS)
# Geometry first (fixtures shift, then sizes change, then distractors go where nothing is), then the gripper start.
APPLY_ORDER = ("layout", "object_size", "distractors", "robot_init", "camera", "light", "table", "object_color",
               "sensor_noise", "language")
ALL_FACTORS = "all"
LEVELS = (1, 2, 3)  # level 0 is the clean env
# Model fields some factor writes: a snapshot of them is restored before each episode's perturbation.
_MODEL_FIELDS = ("cam_pos", "cam_quat", "light_dir", "light_diffuse", "light_ambient", "geom_rgba", "mat_rgba",
                 "geom_size", "geom_pos", "geom_rbound", "geom_aabb", "bvh_aabb", "body_ipos", "body_inertia")


def perturbations_dir() -> Path:
    """Folder of the factor YAML files: `eval/perturbations` beside the package (next to `eval/suites`)."""
    return Path(__file__).resolve().parents[2] / "eval" / "perturbations"


@dataclass(frozen=True)
class Factor:
    """One factor's data: what it perturbs and, per level, its parameters ([lo, hi] ranges, or an index)."""

    name: str
    description: str
    levels: dict[int, dict[str, Any]]


@lru_cache(maxsize=None)
def load_factor(name: str) -> Factor:
    """Parse and validate `eval/perturbations/{name}.yaml`; errors name the file and the bad entry."""
    parse_factors(name)
    path = perturbations_dir() / f"{name}.yaml"
    raw = yaml.safe_load(path.read_text())
    if not isinstance(raw, dict) or set(raw) != {"description", "levels"}:
        raise ValueError(f"{path}: expected keys ['description', 'levels'], got {raw!r}")
    if not isinstance(raw["levels"], dict) or sorted(raw["levels"]) != list(LEVELS):
        raise ValueError(f"{path}: expected levels {list(LEVELS)}, got {raw['levels']!r}")
    for level, params in raw["levels"].items():
        if not isinstance(params, dict) or tuple(sorted(params)) != tuple(sorted(PARAMS[name])):
            raise ValueError(f"{path}: level {level} must give {list(PARAMS[name])}, got {params!r}")
        for key, value in params.items():
            is_index = isinstance(value, int) and value >= 0
            is_range = (isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) for v in value)
                        and 0 <= value[0] <= value[1])
            if not (is_index or is_range):
                raise ValueError(f"{path}: level {level} {key} must be [lo, hi] with 0 <= lo <= hi or an index "
                                 f">= 0, got {value!r}")
    return Factor(name, str(raw["description"]), raw["levels"])


def parse_factors(factors: str | Sequence[str]) -> tuple[str, ...]:
    """'camera,light' / 'all' / ('camera',) -> a tuple of factor names; ValueError naming the valid ones."""
    names = [f.strip() for f in factors.split(",")] if isinstance(factors, str) else list(factors)
    names = [n for n in names if n]
    if names == [ALL_FACTORS]:
        return FACTORS
    bad = [n for n in names if n not in PARAMS]
    if bad or not names:
        raise ValueError(f"unknown perturbation factor(s) {bad or names!r}; valid factors: {list(FACTORS)} "
                         f"or {ALL_FACTORS!r}")
    return tuple(dict.fromkeys(names))


@dataclass(frozen=True)
class Perturbation:
    """Which factors to apply, at which level (0 = clean, 1-3 = the ranges of the YAMLs), from which seed."""

    factors: tuple[str, ...]
    level: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "factors", parse_factors(self.factors))
        if isinstance(self.level, bool) or not isinstance(self.level, (int, np.integer)) or not (
                self.level == 0 or self.level in LEVELS):
            raise ValueError(f"perturbation level must be an int in 0..{LEVELS[-1]} (0 = clean), got {self.level!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ValueError(f"perturbation seed must be an int, got {self.seed!r}")
        object.__setattr__(self, "level", int(self.level))
        object.__setattr__(self, "seed", int(self.seed))

    @property
    def distractor_slots(self) -> int:
        """How many distractor bodies (of every DISTRACTOR_KINDS) the env must compile: 0 without the factor."""
        if "distractors" not in self.factors or not self.level:
            return 0
        return int(load_factor("distractors").levels[self.level]["count"])


def episode_rng(factor: str, level: int, seed: int, suite: str, task: str, init_state: int) -> np.random.Generator:
    """The random stream of one factor in one episode: a sha256 of its inputs (Python's hash() is salted)."""
    key = f"{factor}|{level}|{seed}|{suite}|{task}|{init_state}".encode()
    return np.random.default_rng(int.from_bytes(hashlib.sha256(key).digest()[:16], "little"))


def _signed(rng: np.random.Generator, bounds: Sequence[float], size: int | None = None) -> np.ndarray | float:
    """A random sign times uniform(lo, hi): an offset whose size the level sets and whose direction is random."""
    return rng.choice([-1.0, 1.0], size=size) * rng.uniform(bounds[0], bounds[1], size=size)


def look_at_quat(forward: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of a camera looking along `forward` with the world z axis up in its image."""
    z = -np.asarray(forward, dtype=float) / np.linalg.norm(forward)  # a MuJoCo camera looks along its -z
    x = np.cross(-z, (0.0, 0.0, 1.0))
    x /= np.linalg.norm(x)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, np.cross(z, x), z]).ravel())
    return quat


def gaussian_blur(image: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur of an (H, W, C) image, edges replicated; float32 out."""
    radius = max(1, int(3 * sigma + 0.5))
    kernel = np.exp(-np.arange(-radius, radius + 1) ** 2 / (2 * sigma**2))
    kernel /= kernel.sum()
    out = image.astype(np.float32)
    for axis in (0, 1):
        pad = [(0, 0)] * out.ndim
        pad[axis] = (radius, radius)
        padded, n = np.pad(out, pad, mode="edge"), out.shape[axis]
        out = sum(k * np.take(padded, np.arange(i, i + n), axis=axis) for i, k in enumerate(kernel))
    return out


class Perturber:
    """Applies a Perturbation to one RynnEnv: restores the clean model, then perturbs it for the new episode."""

    def __init__(self, perturbation: Perturbation, env: RynnEnv):
        self.perturbation, self.env = perturbation, env
        self.active = tuple(sorted(perturbation.factors, key=APPLY_ORDER.index)) if perturbation.level else ()
        self.params = {f: load_factor(f).levels[perturbation.level] for f in self.active}
        task = env.task_spec
        if "language" in self.active and len(task.paraphrases) <= self.params["language"]["paraphrase"]:
            raise ValueError(f"task {task.suite}/{task.name} lists {len(task.paraphrases)} paraphrases; language "
                             f"level {perturbation.level} needs paraphrase {self.params['language']['paraphrase']}")
        m = env.model
        self._clean = {name: getattr(m, name).copy() for name in _MODEL_FIELDS}
        self._clean_headlight = (m.vis.headlight.ambient.copy(), m.vis.headlight.diffuse.copy())
        self._noise: tuple[np.random.Generator, float, float] | None = None

    def reset(self, init_state: int) -> str:
        """Perturb the env for the episode from `init_state` (after the init state is placed); the instruction."""
        m, task = self.env.model, self.env.task_spec
        for name, value in self._clean.items():
            getattr(m, name)[:] = value
        m.vis.headlight.ambient[:], m.vis.headlight.diffuse[:] = self._clean_headlight
        self.env.world.scale = dict.fromkeys(self.env.world.scale, 1.0)
        self._noise = None
        instruction = task.instruction
        for factor in self.active:
            rng = episode_rng(factor, self.perturbation.level, self.perturbation.seed, task.suite, task.name,
                              init_state)
            instruction = getattr(self, f"_{factor}")(rng, self.params[factor]) or instruction
        return instruction

    def image(self, rgb: np.ndarray) -> np.ndarray:
        """An RGB observation as the perturbed sensor sees it (unchanged without the sensor_noise factor)."""
        if self._noise is None:
            return rgb
        rng, std, sigma = self._noise
        noisy = gaussian_blur(rgb, sigma) + rng.normal(0.0, std, size=rgb.shape)
        return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)

    # --- factors: each draws from its own rng and writes the model (or data) fields its YAML names -------------
    def _camera(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        m = self.env.model
        cam = m.camera(VIEWS[0]).id
        pos, rot = m.cam_pos[cam].copy(), np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.cam_quat[cam])
        forward = -rot.reshape(3, 3)[:, 2]
        target = pos + forward * (TABLE_TOP - pos[2]) / forward[2]  # where the optical axis meets the table
        offset = pos - target
        dist = np.linalg.norm(offset)
        azimuth = np.arctan2(offset[1], offset[0]) + np.radians(_signed(rng, p["azimuth_deg"]))
        elevation = np.arcsin(offset[2] / dist) + np.radians(_signed(rng, p["elevation_deg"]))
        dist *= 1.0 + _signed(rng, p["distance"])
        new = target + dist * np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                                        np.sin(elevation)])
        m.cam_pos[cam], m.cam_quat[cam] = new, look_at_quat(target - new)

    def _light(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        m = self.env.model
        tint = 1.0 - rng.uniform(*p["color"], size=3)
        gain = (1.0 + _signed(rng, p["intensity"])) * tint / tint.mean()  # (3,) per channel; the tint keeps the mean
        m.light_diffuse[:] = np.clip(self._clean["light_diffuse"] * gain, 0.0, 1.0)
        m.light_ambient[:] = np.clip(self._clean["light_ambient"] * gain, 0.0, 1.0)
        ambient, diffuse = self._clean_headlight
        m.vis.headlight.ambient[:] = np.clip(ambient * gain, 0.0, 1.0)
        m.vis.headlight.diffuse[:] = np.clip(diffuse * gain, 0.0, 1.0)
        sun = m.light("sun").id
        d = m.light_dir[sun] / np.linalg.norm(m.light_dir[sun])
        u = np.cross(d, (1.0, 0.0, 0.0))
        u /= np.linalg.norm(u)
        phi, tilt = rng.uniform(0, 2 * np.pi), np.radians(rng.uniform(*p["direction_deg"]))
        axis = np.cos(phi) * u + np.sin(phi) * np.cross(d, u)  # a random axis perpendicular to d
        m.light_dir[sun] = d * np.cos(tilt) + np.cross(axis, d) * np.sin(tilt)

    def _table(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        m = self.env.model
        mat, floor = m.material("table").id, m.geom("floor").id
        m.mat_rgba[mat, :3] = self._clean["mat_rgba"][mat, :3] * (1.0 - rng.uniform(*p["table"], size=3))
        m.geom_rgba[floor, :3] = np.clip(self._clean["geom_rgba"][floor, :3] + _signed(rng, p["floor"], 3), 0, 1)

    def _object_color(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        m, owner = self.env.model, self.env.world.entity_of_geom
        for i in range(len(self.env.entity_names)):
            hue = _signed(rng, p["hue_deg"]) / 360.0
            sat, val = 1.0 + _signed(rng, p["saturation"]), 1.0 + _signed(rng, p["value"])
            for g in np.flatnonzero(owner == i):  # one transform for all of an object's geoms (a drawer is darker)
                h, s, v = colorsys.rgb_to_hsv(*self._clean["geom_rgba"][g, :3])
                m.geom_rgba[g, :3] = np.clip(colorsys.hsv_to_rgb((h + hue) % 1.0, min(1.0, s * sat),
                                                                 min(1.0, v * val)), 0.0, 1.0)

    def _robot_init(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        from rynn.sim.env import WORKSPACE  # the env imports this module

        m, d, w = self.env.model, self.env.data, self.env.world
        adr = m.jnt_qposadr[m.body_jntadr[w.gripper]]
        offset = np.concatenate([_signed(rng, p["xy"], 2), [_signed(rng, p["z"])]])
        pos = np.clip(d.qpos[adr: adr + 3] + offset, WORKSPACE[0], WORKSPACE[1])
        quat = yaw_quat(np.radians(_signed(rng, p["yaw_deg"])))
        d.qpos[adr: adr + 3], d.qpos[adr + 3: adr + 7] = pos, quat
        d.mocap_pos[w.mocap_target], d.mocap_quat[w.mocap_target] = pos, quat
        mujoco.mj_forward(m, d)

    def _sensor_noise(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        self._noise = (rng, float(rng.uniform(*p["noise_std"])), float(rng.uniform(*p["blur_sigma"])))

    def _language(self, rng: np.random.Generator, p: dict[str, Any]) -> str:
        return self.env.task_spec.paraphrases[p["paraphrase"]]

    def _distractors(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        perturb_geometry.apply_distractors(self.env, rng, p)

    def _layout(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        perturb_geometry.apply_layout(self.env, rng, p)

    def _object_size(self, rng: np.random.Generator, p: dict[str, Any]) -> None:
        perturb_geometry.apply_object_size(self.env, rng, p)
