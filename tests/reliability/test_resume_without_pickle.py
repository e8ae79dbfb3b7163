"""Resuming a run unpickles nothing: the scheduler is JSON, accelerate's optimizer and RNG files are loaded with
weights_only=True, and a folder holding a pickled custom state is refused before anything is loaded."""

from __future__ import annotations

import pickle
import shutil
from pathlib import Path

import pytest
from fixtures.train_run import data_dir, recipe_dict, run  # noqa: F401 - data_dir is a fixture

import rynn.training.loop as rt
from rynn.config import from_dict
from rynn.runs import latest
from rynn.training import checkpoints as ckpt
from rynn.model.pretrained import CheckpointMismatchError
from rynn.training.recipe import Recipe


class _Payload:
    """Unpickling this writes a marker file: proof that code from the folder ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.write_text, (self.marker, "ran"))


def _plant(path: Path, marker: Path) -> None:
    path.write_bytes(pickle.dumps(_Payload(marker)))


def test_the_scheduler_is_saved_as_json_and_nothing_is_registered(data_dir, tmp_path):
    run(data_dir, tmp_path, "json", steps=2, save_every=2)
    state = latest(tmp_path / "json") / ckpt.STATE_DIR
    assert (state / ckpt.SCHEDULER_FILE).is_file()
    assert not list(state.glob("custom_checkpoint_*.pkl"))


def test_a_planted_custom_pickle_is_refused_and_never_run(data_dir, tmp_path):
    run(data_dir, tmp_path, "planted", steps=2, save_every=2)
    state = latest(tmp_path / "planted") / ckpt.STATE_DIR
    marker = tmp_path / "ran.txt"
    _plant(state / "custom_checkpoint_0.pkl", marker)
    with pytest.raises(CheckpointMismatchError, match="pickled state"):
        rt.train(from_dict(Recipe, recipe_dict(data_dir, tmp_path, "planted", steps=3)))
    assert not marker.exists()


def test_planted_optimizer_and_rng_pickles_do_not_run(data_dir, tmp_path):
    run(data_dir, tmp_path, "rng", steps=2, save_every=2)
    state = latest(tmp_path / "rng") / ckpt.STATE_DIR
    marker = tmp_path / "ran.txt"
    _plant(state / "random_states_0.pkl", marker)  # accelerate loads it with weights_only=True
    try:
        rt.train(from_dict(Recipe, recipe_dict(data_dir, tmp_path, "rng", steps=3)))
    except Exception:  # noqa: BLE001 - refusing is fine too; running the payload is not
        pass
    assert not marker.exists()
    shutil.rmtree(tmp_path / "rng")
    run(data_dir, tmp_path, "rng", steps=2, save_every=2)
    state = latest(tmp_path / "rng") / ckpt.STATE_DIR
    _plant(state / "optimizer.bin", marker)
    with pytest.raises(Exception):  # noqa: B017 - torch's weights_only UnpicklingError
        rt.train(from_dict(Recipe, recipe_dict(data_dir, tmp_path, "rng", steps=3)))
    assert not marker.exists()


def test_a_folder_without_scheduler_json_rebuilds_the_schedule_from_the_step(data_dir, tmp_path):
    full = run(data_dir, tmp_path, "full")
    with pytest.raises(KeyboardInterrupt):
        run(data_dir, tmp_path, "cut", stop_at=2)
    (latest(tmp_path / "cut") / ckpt.STATE_DIR / ckpt.SCHEDULER_FILE).unlink()
    resumed = run(data_dir, tmp_path, "cut")
    for step in (3, 4):
        assert resumed[step]["train/lr"] == pytest.approx(full[step]["train/lr"], rel=1e-9)
