"""The recording's commit protocol is crash-safe at every step: a recorder killed (os._exit) at each step of a
commit, through COMMIT_HOOK rather than by chance timing, resumes to a folder identical to an uninterrupted
recording; check_recording verifies that info.json, the episode index and the data files agree."""

from __future__ import annotations

import json
import multiprocessing
import shutil
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from fixtures.record_fakes import IMAGE, make_env, make_expert, record_and_die_in_commit  # children import it too
from rynn.data.record import RecordConfig, record
from rynn.data.record_progress import (
    COMMIT_STEPS, PROGRESS_FILE, IncompleteRecordingError, Progress, check_recording,
)

EPISODES, COMMIT_EVERY = 5, 2  # commits after demos 2 and 4 (state recording), then the final one (complete)


def _record(out: Path, resume: bool = False) -> None:
    config = RecordConfig(suite="fake", out=out, episodes_per_task=EPISODES, image_size=IMAGE,
                          commit_every=COMMIT_EVERY, resume=resume)
    record(config, make_env, make_expert, plan={"fake": [0]}, progress_bar=False)


def content(root: Path) -> dict[str, object]:
    """Every file of a dataset folder by what it holds: parquet files as their tables (their schema metadata
    carries a per-run fingerprint), JSON as data, anything else as bytes."""
    out: dict[str, object] = {}
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        rel = str(path.relative_to(root))
        if path.suffix == ".parquet":
            out[rel] = pq.read_table(path).replace_schema_metadata(None).to_pylist()
        elif path.suffix == ".json":
            out[rel] = json.loads(path.read_text())
        else:
            out[rel] = path.read_bytes()
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, object]:
    out = tmp_path_factory.mktemp("reference") / "ds"
    _record(out)
    check_recording(out)
    return content(out)


# Every step of a mid-recording commit; in the final commit (no snapshot) just before and after its commit point.
CRASHES = [(1, step) for step in COMMIT_STEPS] + [(2, "snapshot_written"), (2, "progress_saved")]


@pytest.mark.slow
@pytest.mark.parametrize(("commit_number", "step"), CRASHES, ids=[f"commit{n}-{s}" for n, s in CRASHES])
def test_a_crash_at_any_commit_step_resumes_to_the_same_folder(reference, tmp_path, step, commit_number):
    out = tmp_path / "ds"
    child = multiprocessing.get_context("spawn").Process(
        target=record_and_die_in_commit, args=(str(out), commit_number, step, EPISODES, COMMIT_EVERY))
    child.start()
    child.join(180)
    assert child.exitcode == 3, f"the recorder did not die at {step} (exit {child.exitcode})"
    _record(out, resume=True)
    check_recording(out)
    assert content(out) == reference


def test_check_recording_finds_a_folder_whose_parts_disagree(tmp_path):
    out = tmp_path / "ds"
    _record(out)
    info_path = out / "meta" / "info.json"
    info = json.loads(info_path.read_text())
    info["total_episodes"] += 1
    info_path.write_text(json.dumps(info))
    with pytest.raises(IncompleteRecordingError, match=r"info\.json says 6 episodes, the episode index has 5"):
        check_recording(out)
    info["total_episodes"] -= 1
    info_path.write_text(json.dumps(info))
    check_recording(out)
    last = sorted((out / "data").rglob("*.parquet"))[-1]
    shutil.move(last, tmp_path / "moved.parquet")  # a data file gone: its episodes and frames are missing
    with pytest.raises(IncompleteRecordingError, match=r"the episode index and the data files disagree: missing \['data/"):
        check_recording(out)
    assert Progress.load(out) is not None and (out / PROGRESS_FILE).is_file()
