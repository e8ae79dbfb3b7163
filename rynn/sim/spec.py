"""Suite specifications: parse and validate `eval/suites/{suite}.yaml` into SuiteSpec / TaskSpec.

The task data (instructions, objects, init regions, goals, step limits) lives only in the YAML files; this
module turns them into frozen dataclasses and rejects anything the simulator cannot build or check.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml

from rynn.constants import STATE_DIM
from rynn.sim.assets import COLORS, OBJECT_KINDS

SUITES = ("spatial", "object", "goal", "long")
SUITES_DIR_ENV = "RYNN_SUITES_DIR"  # overrides where the suite YAML files are read from
# Predicate name -> (required kind property of the first argument, of the second argument).
PREDICATES = {
    "On": ("movable", "support"),
    "In": ("movable", "container"),
    "Open": ("drawer",),
    "Close": ("drawer",),
    "TurnOn": ("knob",),
}
_PREDICATE_RE = re.compile(r"(?P<name>\w+)\((?P<args>[^()]*)\)")
TABLE_XY = (-0.38, 0.38, -0.28, 0.28)  # init regions must lie on the table top (x0, x1, y0, y1) in metres


class SuiteError(ValueError):
    """A suite file, suite name or task id is invalid."""


@dataclass(frozen=True)
class EntitySpec:
    """One object or fixture of a scene: its kind, colour and where it may start."""

    name: str
    kind: str
    color: str
    region: tuple[float, float, float, float]  # x0, x1, y0, y1 of the object's centre
    yaw: tuple[float, float]  # yaw range in radians
    joint: float  # initial articulation (drawer opening in m, knob angle in rad); 0 for objects without one


@dataclass(frozen=True)
class Predicate:
    """A goal condition, e.g. On(red_block, plate) or Open(cabinet)."""

    name: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)})"


@dataclass(frozen=True)
class TaskSpec:
    """One task of a suite; `goal` is a conjunction, listed in the order an expert achieves it."""

    suite: str
    index: int
    name: str
    instruction: str
    max_steps: int
    entities: tuple[EntitySpec, ...]
    goal: tuple[Predicate, ...]
    paraphrases: tuple[str, ...] = ()  # same meaning, other words: the `language` perturbation (rynn.sim.perturb)

    def entity(self, name: str) -> EntitySpec:
        """The entity called `name`; SuiteError naming the valid ones otherwise."""
        for e in self.entities:
            if e.name == name:
                return e
        raise SuiteError(f"task {self.name!r} has no entity {name!r}; valid: {[e.name for e in self.entities]}")


@dataclass(frozen=True)
class SuiteSpec:
    """A suite: its name and its tasks in index order."""

    name: str
    max_steps: int
    tasks: tuple[TaskSpec, ...]

    def task(self, task: int | str) -> TaskSpec:
        """A task by index or name; SuiteError naming the valid ids otherwise."""
        for t in self.tasks:
            if task == t.index or task == t.name:
                return t
        valid = [f"{t.index}:{t.name}" for t in self.tasks]
        raise SuiteError(f"unknown task {task!r} in suite {self.name!r}; valid: {valid}")

    @property
    def object_slots(self) -> int:
        """How many entity positions the diagnostic `object_state` appends to the state: the largest scene."""
        return max(len(t.entities) for t in self.tasks)


def object_state_dim(suite: str) -> int:
    """The size of the state of `RynnEnv(..., object_state=True)` in `suite`."""
    return STATE_DIM + 3 * load_suite(suite).object_slots


def suites_dir() -> Path:
    """Folder holding the suite YAML files: $RYNN_SUITES_DIR, else `eval/suites` beside the package."""
    override = os.environ.get(SUITES_DIR_ENV)
    return Path(override) if override else Path(__file__).resolve().parents[2] / "eval" / "suites"


def list_suites() -> list[str]:
    """Names of the four suites, in canonical order."""
    return list(SUITES)


@lru_cache(maxsize=None)
def load_suite(name: str) -> SuiteSpec:
    """Parse and validate suite `name` (one of SUITES)."""
    if name not in SUITES:
        raise SuiteError(f"unknown suite {name!r}; valid suites: {list(SUITES)}")
    path = suites_dir() / f"{name}.yaml"
    if not path.is_file():
        raise SuiteError(f"suite file {path} not found (set ${SUITES_DIR_ENV} to the folder of the suite YAMLs)")
    spec = parse_suite(yaml.safe_load(path.read_text()), where=str(path))
    if spec.name != name:
        raise SuiteError(f"{path}: the file is named after suite {name!r} but declares name {spec.name!r}")
    return spec


def parse_suite(raw: Any, where: str = "<suite>") -> SuiteSpec:
    """Build a SuiteSpec from the parsed YAML mapping `raw`; `where` names the source in errors."""
    _expect_keys(raw, {"name", "max_steps", "scenes", "tasks"}, where)
    name, max_steps = raw["name"], raw["max_steps"]
    if not isinstance(max_steps, int) or max_steps <= 0:
        raise SuiteError(f"{where}: max_steps must be a positive int, got {max_steps!r}")
    scenes = {k: _parse_scene(v, f"{where}: scene {k!r}") for k, v in raw["scenes"].items()}
    tasks = []
    for i, t in enumerate(raw["tasks"]):
        tasks.append(_parse_task(t, i, name, max_steps, scenes, f"{where}: task {i}"))
    names = [t.name for t in tasks]
    if len(set(names)) != len(names):
        raise SuiteError(f"{where}: task names must be unique, got {names}")
    return SuiteSpec(name=name, max_steps=max_steps, tasks=tuple(tasks))


def _expect_keys(raw: Any, required: set[str], where: str, optional: frozenset[str] = frozenset()) -> None:
    if not isinstance(raw, dict):
        raise SuiteError(f"{where}: expected a mapping, got {type(raw).__name__}")
    missing, unknown = required - set(raw), set(raw) - required - optional
    if missing or unknown:
        raise SuiteError(f"{where}: missing keys {sorted(missing)}, unknown keys {sorted(unknown)}; "
                         f"expected {sorted(required)} and optionally {sorted(optional)}")


def _parse_scene(raw: Any, where: str) -> tuple[EntitySpec, ...]:
    if not isinstance(raw, dict) or not raw:
        raise SuiteError(f"{where}: expected a non-empty mapping of entity name -> spec, got {raw!r}")
    return tuple(_parse_entity(n, spec, f"{where}: {n!r}") for n, spec in raw.items())


def _parse_entity(name: str, raw: Any, where: str) -> EntitySpec:
    _expect_keys(raw, {"kind"}, where, frozenset({"color", "region", "pos", "yaw", "joint"}))
    kind = raw["kind"]
    if kind not in OBJECT_KINDS:
        raise SuiteError(f"{where}: unknown kind {kind!r}; valid kinds: {sorted(OBJECT_KINDS)}")
    color = raw.get("color", OBJECT_KINDS[kind].default_color)
    if color not in COLORS:
        raise SuiteError(f"{where}: unknown color {color!r}; valid colors: {sorted(COLORS)}")
    if ("region" in raw) == ("pos" in raw):
        raise SuiteError(f"{where}: give exactly one of 'region' [x0, x1, y0, y1] or 'pos' [x, y]")
    if "pos" in raw:
        x, y = _floats(raw["pos"], 2, where, "pos")
        region = (x, x, y, y)
    else:
        region = _floats(raw["region"], 4, where, "region")
    x0, x1, y0, y1 = region
    tx0, tx1, ty0, ty1 = TABLE_XY
    if not (tx0 <= x0 <= x1 <= tx1 and ty0 <= y0 <= y1 <= ty1):
        raise SuiteError(f"{where}: region {region} must satisfy x0<=x1, y0<=y1 and lie inside the table {TABLE_XY}")
    yaw = raw.get("yaw", 0.0)
    yaw_range = (float(yaw), float(yaw)) if isinstance(yaw, (int, float)) else _floats(yaw, 2, where, "yaw")
    joint = float(raw.get("joint", 0.0))
    return EntitySpec(name, kind, color, region, yaw_range, joint)


def _floats(raw: Any, n: int, where: str, what: str) -> tuple[float, ...]:
    if not isinstance(raw, (list, tuple)) or len(raw) != n or not all(isinstance(v, (int, float)) for v in raw):
        raise SuiteError(f"{where}: {what} must be a list of {n} numbers, got {raw!r}")
    return tuple(float(v) for v in raw)


def _parse_task(raw: Any, index: int, suite: str, max_steps: int, scenes: dict, where: str) -> TaskSpec:
    _expect_keys(raw, {"name", "instruction", "scene", "goal"}, where, frozenset({"max_steps", "paraphrases"}))
    if raw["scene"] not in scenes:
        raise SuiteError(f"{where}: unknown scene {raw['scene']!r}; valid scenes: {sorted(scenes)}")
    entities = scenes[raw["scene"]]
    by_name = {e.name: e for e in entities}
    goal = tuple(_parse_predicate(p, by_name, f"{where}: goal {p!r}") for p in raw["goal"])
    if not goal:
        raise SuiteError(f"{where}: goal must list at least one predicate")
    paraphrases = raw.get("paraphrases", [])
    if not isinstance(paraphrases, list) or not all(isinstance(p, str) and p.strip() for p in paraphrases):
        raise SuiteError(f"{where}: paraphrases must be a list of non-empty strings, got {paraphrases!r}")
    if raw["instruction"] in paraphrases or len(set(paraphrases)) != len(paraphrases):
        raise SuiteError(f"{where}: paraphrases must differ from the instruction and from each other, "
                         f"got {paraphrases}")
    return TaskSpec(suite=suite, index=index, name=str(raw["name"]), instruction=str(raw["instruction"]),
                    max_steps=int(raw.get("max_steps", max_steps)), entities=entities, goal=goal,
                    paraphrases=tuple(paraphrases))


def _parse_predicate(raw: Any, entities: dict[str, EntitySpec], where: str) -> Predicate:
    """Parse 'Name(arg, ...)' (a string: YAML 1.1 would read a bare On as a boolean)."""
    match = _PREDICATE_RE.fullmatch(raw.strip()) if isinstance(raw, str) else None
    if match is None or match["name"] not in PREDICATES:
        raise SuiteError(f"{where}: expected 'Name(arg, ...)' with Name in {sorted(PREDICATES)}")
    name = match["name"]
    args = tuple(a.strip() for a in match["args"].split(",") if a.strip())
    needs = PREDICATES[name]
    if len(args) != len(needs):
        raise SuiteError(f"{where}: {name} takes {len(needs)} argument(s), got {len(args)}")
    for arg, prop in zip(args, needs):
        if arg not in entities:
            raise SuiteError(f"{where}: unknown entity {arg!r}; valid: {sorted(entities)}")
        kind = OBJECT_KINDS[entities[arg].kind]
        if not getattr(kind, prop):
            raise SuiteError(f"{where}: {arg!r} is a {entities[arg].kind}, which has no {prop!r} "
                             f"(needed as argument of {name})")
    return Predicate(name, args)
