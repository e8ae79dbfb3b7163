"""Crash safety of a recording: the progress file, commit points, and rollback to the last commit.

A LeRobotDataset only becomes readable after `finalize()` (it writes the parquet footers). The recorder therefore
finalizes at commit points (every few episodes, on interruption and at the end) and, at each one, writes
`record_progress.json` into the dataset root: the (suite, task, init state) pairs done so far, the files that make
up the committed dataset, and copies of the metadata files that later episodes rewrite. After a hard crash
(state still "recording"), `rollback` deletes what was written after the last commit and restores that metadata,
so `--resume` continues from a valid dataset.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

PROGRESS_FILE = "record_progress.json"
SNAPSHOT_DIR = ".record_commit"
# Metadata files that LeRobotDataset rewrites in place on every episode (all other files are only ever added).
MUTABLE_META = ("meta/info.json", "meta/stats.json", "meta/tasks.parquet")
STATE_RECORDING = "recording"  # writing between commits: a crash now leaves a half-written dataset
STATE_INTERRUPTED = "interrupted"  # finalized after an interruption: loadable, but not every episode is there
STATE_COMPLETE = "complete"


class IncompleteRecordingError(RuntimeError):
    """The dataset at a root is a recording that did not finish."""


@dataclass
class Progress:
    """What a recording has committed; `done` maps 'suite/task/init' to how that episode went."""

    root: Path
    config: dict[str, Any]
    state: str = STATE_RECORDING
    done: dict[str, dict[str, Any]] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)

    @staticmethod
    def key(suite: str, task: int, init_state: int) -> str:
        """The key of one episode in `done`."""
        return f"{suite}/{task}/{init_state}"

    @property
    def saved_episodes(self) -> int:
        """Number of demonstrations committed to the dataset."""
        return sum(1 for d in self.done.values() if d["saved"])

    def save(self) -> None:
        """Write the progress file atomically (write a temporary file, then rename)."""
        payload = {"state": self.state, "config": self.config, "done": self.done, "files": self.files}
        tmp = self.root / (PROGRESS_FILE + ".tmp")
        tmp.write_text(json.dumps(payload, indent=1) + "\n")
        tmp.replace(self.root / PROGRESS_FILE)

    @classmethod
    def load(cls, root: Path) -> Progress | None:
        """The progress of the recording at `root`, or None if there is none."""
        path = Path(root) / PROGRESS_FILE
        if not path.exists():
            return None
        data = json.loads(path.read_text())
        return cls(Path(root), data["config"], data["state"], data["done"], data["files"])


def _dataset_files(root: Path) -> list[str]:
    """Every file under root except the progress file and the snapshot, as sorted relative paths."""
    skip = {PROGRESS_FILE, PROGRESS_FILE + ".tmp"}
    return sorted(
        str(p.relative_to(root))
        for p in root.rglob("*")
        if p.is_file() and p.name not in skip and SNAPSHOT_DIR not in p.relative_to(root).parts
    )


def commit(progress: Progress, state: str) -> None:
    """Record a commit point of a just-finalized dataset: its files, a copy of its mutable metadata, `state`."""
    root = progress.root
    snapshot = root / SNAPSHOT_DIR
    for rel in MUTABLE_META:
        if (root / rel).exists():
            (snapshot / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(root / rel, snapshot / rel)
    progress.files = _dataset_files(root)
    progress.state = state
    progress.save()
    if state == STATE_COMPLETE:
        shutil.rmtree(snapshot, ignore_errors=True)
        remove_empty_dirs(root)


def rollback(progress: Progress) -> int:
    """Undo everything written after the last commit; returns the number of files removed."""
    root = progress.root
    keep = set(progress.files)
    removed = 0
    for rel in _dataset_files(root):
        if rel not in keep:
            (root / rel).unlink()
            removed += 1
    for rel in MUTABLE_META:
        if (root / SNAPSHOT_DIR / rel).exists():
            shutil.copy2(root / SNAPSHOT_DIR / rel, root / rel)
    remove_empty_dirs(root)
    return removed


def remove_empty_dirs(root: Path) -> None:
    """Delete the empty folders under root (e.g. LeRobot's emptied image staging folders), deepest first."""
    for folder in sorted((p for p in root.rglob("*") if p.is_dir()), key=lambda p: len(p.parts), reverse=True):
        if not any(folder.iterdir()):
            folder.rmdir()


def check_recording(root: str | Path, allow_interrupted: bool = False) -> None:
    """Raise IncompleteRecordingError unless the recording at `root` finished (or, if allowed, was finalized).

    Datasets without a progress file (not made by rynn-record) pass. Call this before reading a recording:
    lerobot cannot tell a half-written dataset from a broken one.
    """
    progress = Progress.load(Path(root))
    if progress is None or progress.state == STATE_COMPLETE:
        return
    if progress.state == STATE_INTERRUPTED and allow_interrupted:
        return
    what = "was interrupted (finalized, but not every episode was recorded)"
    if progress.state == STATE_RECORDING:
        what = "crashed or is still being written (files after the last commit are half-written)"
    raise IncompleteRecordingError(
        f"the recording at {str(root)!r} {what}; {progress.saved_episodes} demonstrations are committed. "
        "Rerun the same rynn-record command with --resume to finish it"
    )
