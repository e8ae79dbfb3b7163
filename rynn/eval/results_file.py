"""`results.json`, typed: what rynn-eval writes and what the pipeline's tables and the demo report read.

    results = EvalResults.load(folder)       # errors name the file and what is missing or mistyped
    results.config["policy"], results.summary["success_rate"], results.episodes[0].success

`config` (the evaluation's settings) and `summary` (per task and suite, latency, robustness rows: rynn.eval.report)
stay mappings; every episode is an `EpisodeRecord`.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

RESULTS_JSON = "results.json"


class ResultsFileError(ValueError):
    """A results.json that is missing, not JSON, or not what rynn-eval writes; the message names the file."""


def write_json(folder: str | Path, name: str, data: dict[str, Any]) -> Path:
    """Write `data` as `folder/name`, indented, with a final newline (the format of every rynn JSON file)."""
    path = Path(folder) / name
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


def read_json(folder: str | Path, name: str, writer: str, error: type[ValueError]) -> tuple[Path, Any]:
    """(path, parsed JSON) of `folder/name` (or of the file `folder` itself); `error` names the file and says
    which command writes it when it is missing or not JSON."""
    path = Path(folder)
    path = path / name if path.is_dir() or not path.suffix else path
    if not path.is_file():
        raise error(f"expected {path} (written by {writer})")
    try:
        return path, json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise error(f"{path} is not JSON: {exc}") from exc


GOAL_FIELDS = ("goal", "goal_first_step", "goal_final")  # EpisodeRecord's per-predicate record, one entry each


@dataclass(frozen=True)
class EpisodeRecord:
    """One evaluated episode as results.json stores it."""

    suite: str
    task: int
    init_state: int
    seed: int
    success: bool
    steps: int
    failure: str | None
    digest: str  # sha256 prefix of every action taken and the final state: equal digests = identical rollouts
    policy_time_s: float
    wall_time_s: float
    # how far it got (rynn.sim.rollout.StepOutcome): the goal's predicates, the first step after which each held
    # (0: at the reset, None: never) and whether each held at the end. Empty where the env does not report them,
    # and in files written before they were recorded (such files still load).
    goal: list[str] = field(default_factory=list)
    goal_first_step: list[int | None] = field(default_factory=list)
    goal_final: list[bool] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any, where: str) -> EpisodeRecord:
        if not isinstance(data, dict):
            raise ResultsFileError(f"{where}: expected an episode object, got {data!r}")
        fields = dataclasses.fields(cls)
        required = [f.name for f in fields if f.default_factory is dataclasses.MISSING]
        missing = [n for n in required if n not in data]
        if missing:
            raise ResultsFileError(f"{where}: episode lacks {missing}")
        record = cls(**{f.name: data[f.name] for f in fields if f.name in data})
        for name, kind in (("task", int), ("init_state", int), ("steps", int), ("success", bool)):
            if not isinstance(getattr(record, name), kind):
                raise ResultsFileError(f"{where}: episode {name} must be {kind.__name__}, got {getattr(record, name)!r}")
        lengths = {name: len(getattr(record, name)) for name in GOAL_FIELDS}
        if len(set(lengths.values())) > 1:
            raise ResultsFileError(f"{where}: episode goal fields differ in length, got {lengths}")
        return record


@dataclass
class EvalResults:
    """The whole file: settings, summary, the clean episodes and, per perturbation factor, its episodes."""

    config: dict[str, Any]
    summary: dict[str, Any]
    episodes: list[EpisodeRecord]
    perturbed_episodes: dict[str, list[EpisodeRecord]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        data = {"config": self.config, "summary": self.summary, "episodes": [e.to_dict() for e in self.episodes]}
        if self.perturbed_episodes:
            data["perturbed_episodes"] = {f: [e.to_dict() for e in es] for f, es in self.perturbed_episodes.items()}
        return data

    def save(self, folder: str | Path) -> Path:
        return write_json(folder, RESULTS_JSON, self.to_dict())

    @classmethod
    def load(cls, folder: str | Path) -> EvalResults:
        """The results.json of an evaluation folder (or the file itself)."""
        path, data = read_json(folder, RESULTS_JSON, "rynn-eval", ResultsFileError)
        missing = [k for k in ("config", "summary", "episodes") if not isinstance(data, dict) or k not in data]
        if missing:
            raise ResultsFileError(f"{path} lacks {missing}: not a rynn-eval results file")
        if not isinstance(data["episodes"], list):
            raise ResultsFileError(f"{path}: episodes must be a list, got {type(data['episodes']).__name__}")
        episodes = [EpisodeRecord.from_dict(e, f"{path} episode {i}") for i, e in enumerate(data["episodes"])]
        perturbed = {f: [EpisodeRecord.from_dict(e, f"{path} {f} episode {i}") for i, e in enumerate(es)]
                     for f, es in data.get("perturbed_episodes", {}).items()}
        return cls(dict(data["config"]), dict(data["summary"]), episodes, perturbed)
