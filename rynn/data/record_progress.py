"""Crash safety of a recording: the progress file, commit points, and rollback to the last commit.

A LeRobotDataset only becomes readable after `finalize()` (it writes the parquet footers). The recorder therefore
finalizes at commit points (every few episodes, on interruption and at the end) and, at each one, writes
`record_progress.json` into the dataset root: the (suite, task, init state) pairs done so far, the files that make
up the committed dataset, and copies of the metadata files that later episodes rewrite. After a hard crash
(state still "recording"), `rollback` deletes what was written after the last commit and restores that metadata,
so `--resume` continues from a valid dataset.

The commit protocol has one commit point, the atomic rename of the progress file:
1. the mutable metadata is copied into a new snapshot folder `.record_commit/<n>` (the previous one, which the
   progress file on disk still names, is left untouched);
2. the progress file naming snapshot n and the dataset's files is written and renamed into place (the commit);
3. older snapshot folders are deleted (and, for a complete recording, all of them).
A crash before 2 leaves the previous commit whole; a crash after 2 leaves only stale folders, which the next
commit or rollback deletes. `COMMIT_HOOK` lets tests kill the process at each of these steps.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from collections.abc import Callable
from pathlib import Path
from typing import Any

PROGRESS_FILE = "record_progress.json"
SNAPSHOT_DIR = ".record_commit"
# Metadata files that LeRobotDataset rewrites in place on every episode (all other files are only ever added).
MUTABLE_META = ("meta/info.json", "meta/stats.json", "meta/tasks.parquet")
STATE_RECORDING = "recording"  # writing between commits: a crash now leaves a half-written dataset
STATE_INTERRUPTED = "interrupted"  # finalized after an interruption: loadable, but not every episode is there
STATE_COMPLETE = "complete"
# Steps of a commit, in order, passed to COMMIT_HOOK (tests kill the recorder there to prove each is crash-safe).
COMMIT_STEPS = ("finalized", "snapshot_written", "progress_saved", "cleaned")
COMMIT_HOOK: Callable[[str], None] | None = None


def _at(step: str) -> None:
    if COMMIT_HOOK is not None:
        COMMIT_HOOK(step)


class IncompleteRecordingError(ValueError):
    """The dataset at a root is a recording that did not finish."""


@dataclass
class Progress:
    """What a recording has committed; `done` maps 'suite/task/init' to how that episode went."""

    root: Path
    config: dict[str, Any]
    state: str = STATE_RECORDING
    done: dict[str, dict[str, Any]] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)
    snapshot: int | None = None  # the `.record_commit/<n>` of the last commit (None: the older flat layout)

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
        payload = {"state": self.state, "config": self.config, "done": self.done, "files": self.files,
                   "snapshot": self.snapshot}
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
        return cls(Path(root), data["config"], data["state"], data["done"], data["files"], data.get("snapshot"))

    def snapshot_dir(self) -> Path:
        """Where the last commit's copies of the mutable metadata are."""
        base = self.root / SNAPSHOT_DIR
        return base if self.snapshot is None else base / str(self.snapshot)


def _dataset_files(root: Path) -> list[str]:
    """Every file under root except the progress file and the snapshot, as sorted relative paths."""
    skip = {PROGRESS_FILE, PROGRESS_FILE + ".tmp"}
    return sorted(
        str(p.relative_to(root))
        for p in root.rglob("*")
        if p.is_file() and p.name not in skip and SNAPSHOT_DIR not in p.relative_to(root).parts
    )


def commit(progress: Progress, state: str) -> None:
    """Record a commit point of a just-finalized dataset: its files, a copy of its mutable metadata, `state`
    (the protocol is in the module docstring)."""
    _at("finalized")
    root = progress.root
    number = 0 if progress.snapshot is None else progress.snapshot + 1
    if state != STATE_COMPLETE:  # a finished recording is never rolled back: it needs no snapshot
        snapshot = root / SNAPSHOT_DIR / str(number)
        shutil.rmtree(snapshot, ignore_errors=True)  # a leftover of a crash before an earlier commit point
        for rel in MUTABLE_META:
            if (root / rel).exists():
                (snapshot / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(root / rel, snapshot / rel)
    _at("snapshot_written")
    progress.files = _dataset_files(root)
    progress.state = state
    progress.snapshot = None if state == STATE_COMPLETE else number
    progress.save()  # the commit point
    _at("progress_saved")
    _remove_stale_snapshots(progress, keep_current=state != STATE_COMPLETE)
    _at("cleaned")


def _remove_stale_snapshots(progress: Progress, keep_current: bool = True) -> None:
    """Delete every snapshot but the last commit's (all of them for a finished recording), then empty folders."""
    base = progress.root / SNAPSHOT_DIR
    if not keep_current:
        shutil.rmtree(base, ignore_errors=True)
    elif base.is_dir() and progress.snapshot is not None:  # (the older flat layout has nothing stale)
        for child in base.iterdir():
            if child.name != str(progress.snapshot):
                shutil.rmtree(child) if child.is_dir() else child.unlink()
    remove_empty_dirs(progress.root)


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
        if (progress.snapshot_dir() / rel).exists():
            shutil.copy2(progress.snapshot_dir() / rel, root / rel)
    _remove_stale_snapshots(progress)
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
    if progress is None:
        return
    if progress.state == STATE_COMPLETE or (progress.state == STATE_INTERRUPTED and allow_interrupted):
        check_consistency(root, progress)
        return
    what = "was interrupted (finalized, but not every episode was recorded)"
    if progress.state == STATE_RECORDING:
        what = "crashed or is still being written (files after the last commit are half-written)"
    raise IncompleteRecordingError(
        f"the recording at {str(root)!r} {what}; {progress.saved_episodes} demonstrations are committed. "
        "Rerun the same rynn-record command with --resume to finish it"
    )


def check_consistency(root: str | Path, progress: Progress | None = None) -> None:
    """Raise IncompleteRecordingError unless meta/info.json, the episode index (meta/episodes) and the data files
    agree: the same episode count, contiguous episode numbers, the same frame count, and (with `progress`) the
    same files as the last commit and as many episodes as it saved."""
    import pyarrow.parquet as pq

    root = Path(root)
    try:
        info = json.loads((root / "meta" / "info.json").read_text())
        index = [pq.read_table(p, columns=["episode_index", "length", "data/chunk_index", "data/file_index"])
                 for p in sorted((root / "meta" / "episodes").rglob("*.parquet"))]
        # Frame counts from the data files' footers: their columns are never read.
        data_rows = {str(p.relative_to(root)): pq.ParquetFile(p).metadata.num_rows
                     for p in sorted((root / "data").rglob("*.parquet"))}
    except (OSError, ValueError, KeyError) as exc:
        raise IncompleteRecordingError(f"the recording at {str(root)!r} is damaged: {exc}") from None
    episodes = sorted(int(e) for t in index for e in t.column("episode_index").to_pylist())
    index_frames = sum(int(n) for t in index for n in t.column("length").to_pylist())
    referenced = {info["data_path"].format(chunk_index=int(c), file_index=int(f)) for t in index for c, f in
                  zip(t.column("data/chunk_index").to_pylist(), t.column("data/file_index").to_pylist(), strict=True)}
    faults = []
    if info.get("total_episodes") != len(episodes):
        faults.append(f"info.json says {info.get('total_episodes')} episodes, the episode index has {len(episodes)}")
    if episodes != list(range(len(episodes))):
        faults.append(f"episode numbers are not 0..{len(episodes) - 1} (gaps or repeats)")
    if referenced != set(data_rows):
        faults.append(f"the episode index and the data files disagree: missing {sorted(referenced - set(data_rows))}, "
                      f"not indexed {sorted(set(data_rows) - referenced)}")
    if not info.get("total_frames") == index_frames == sum(data_rows.values()):
        faults.append(f"frames: info.json {info.get('total_frames')}, episode index {index_frames}, "
                      f"data files {sum(data_rows.values())}")
    if progress is not None:
        if progress.saved_episodes != len(episodes):
            faults.append(f"{PROGRESS_FILE} committed {progress.saved_episodes} demos, the dataset has "
                          f"{len(episodes)}")
        if progress.state == STATE_COMPLETE and set(progress.files) != set(_dataset_files(root)):
            faults.append(f"its files differ from those {PROGRESS_FILE} committed")
    if faults:
        raise IncompleteRecordingError(f"the recording at {str(root)!r} is inconsistent: " + "; ".join(faults)
                                       + ". Record it again (or --resume, if it was interrupted)")
