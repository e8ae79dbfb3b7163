"""FSDP2 on CPU: two gloo processes under `accelerate launch` (recipes/accelerate/fsdp-cpu.yaml) save a sharded
training state, resume from it to the uninterrupted run's losses, and gather a model.safetensors that one process
loads with the shards' parameters.

Sharding is checked in the saved files themselves: before rynn.training.loop.make_accelerator, an FSDP launch on a
machine without a GPU ran every process as its own one-process run, and the state looked like one process's
(model.safetensors, optimizer.bin, random_states_0.pkl).
"""

from __future__ import annotations

import os
import pickle
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import torch
import yaml
from safetensors.torch import load_file
from torch.distributed.checkpoint import FileSystemReader
from torch.distributed.checkpoint.format_utils import dcp_to_torch_save

import rynn.training.loop as rt
from fixtures.train_run import data_dir, recipe_dict, run  # noqa: F401 - data_dir is a fixture
from rynn.config import from_dict
from rynn.model.pretrained import WEIGHTS_FILE, CheckpointMismatchError, load_pretrained
from rynn.runs import LAST, checkpoints_dir, latest, step_dir_name
from rynn.training.checkpoints import STATE_DIR
from rynn.training.recipe import Recipe

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / "recipes" / "accelerate" / "fsdp-cpu.yaml"
SAVED_AT = 2  # the checkpoint the second launch resumes from; both launches then train steps 3 and 4
STEPS = SAVED_AT + 2
MODEL_DIR, OPTIMIZER_DIR = "pytorch_model_fsdp_0", "optimizer_0"  # accelerate's SHARDED_STATE_DICT folders
COMPARED = ("loss/total", "loss/action_ce", "loss/image_ce", "loss/action_l1", "train/lr", "train/grad_norm")


@pytest.mark.slow
def test_two_process_fsdp_saves_sharded_state_resumes_and_gathers_the_model(data_dir, tmp_path):
    full = _launch(data_dir, tmp_path, "full")
    state = checkpoints_dir(full) / step_dir_name(SAVED_AT) / STATE_DIR
    for folder in (MODEL_DIR, OPTIMIZER_DIR):
        assert sorted(p.name for p in (state / folder).glob("*.distcp")) == ["__0_0.distcp", "__1_0.distcp"], folder
    assert not list(state.glob("*.safetensors")) and not list(state.glob("*.bin"))  # no full (one-file) state
    assert sorted(p.name for p in state.glob("random_states_*.pkl")) == ["random_states_0.pkl", "random_states_1.pkl"]
    # each process wrote its own half of every weight with at least two rows, not a replica
    stored = FileSystemReader(str(state / MODEL_DIR)).read_metadata().state_dict_metadata
    split = {k: sorted(tuple(c.offsets)[0] for c in md.chunks) for k, md in stored.items() if md.size[0] >= 2}
    assert split and all(len(rows) == 2 and rows[0] == 0 < rows[1] for rows in split.values()), split

    # a second launch resuming from the step-2 checkpoint trains steps 3 and 4 to the same losses
    resumed_dir = tmp_path / "resumed"
    root = checkpoints_dir(resumed_dir)
    shutil.copytree(checkpoints_dir(full) / step_dir_name(SAVED_AT), root / step_dir_name(SAVED_AT))
    (root / LAST).symlink_to(step_dir_name(SAVED_AT), target_is_directory=True)
    resumed = _launch(data_dir, tmp_path, "resumed")
    assert latest(resumed).name == step_dir_name(STEPS)
    before, after = _scalars(full), _scalars(resumed)
    assert sorted(after["loss/total"]) == [SAVED_AT + 1, STEPS]
    for key in COMPARED:
        for step in (SAVED_AT + 1, STEPS):
            assert after[key][step] == pytest.approx(before[key][step], rel=1e-5, abs=1e-6), (key, step)
    assert before["loss/total"][STEPS] != before["loss/total"][SAVED_AT]  # the model did train

    # the gathered model.safetensors loads in one process and holds exactly the shards' weights
    folder = checkpoints_dir(full) / step_dir_name(SAVED_AT)
    model, tokenizers = load_pretrained(folder)
    assert tokenizers is not None and len(tokenizers.vocab) == model.config.vocab_size
    dcp_to_torch_save(state / MODEL_DIR, tmp_path / "gathered.pt")
    gathered = torch.load(tmp_path / "gathered.pt", weights_only=True)["model"]
    loaded = model.state_dict()
    assert {name for name, _ in model.named_parameters()} <= set(gathered)
    assert set(gathered) <= set(load_file(folder / WEIGHTS_FILE))
    for name, tensor in gathered.items():
        assert torch.equal(loaded[name], tensor), name


def test_resume_refuses_a_sharded_state_whose_index_would_run_code(data_dir, tmp_path):
    """torch.distributed.checkpoint unpickles a sharded folder's .metadata on resume; a planted one is refused
    before anything is loaded (the real ones pass: the resume above reads them)."""
    run(data_dir, tmp_path, "planted", steps=1, save_every=1)
    marker = tmp_path / "ran"
    index = latest(tmp_path / "planted") / STATE_DIR / MODEL_DIR / ".metadata"
    index.parent.mkdir()
    index.write_bytes(pickle.dumps(_Payload(marker)))
    with pytest.raises(CheckpointMismatchError, match=r"\.metadata is not a torch.distributed.checkpoint index"):
        rt.train(from_dict(Recipe, recipe_dict(data_dir, tmp_path, "planted", steps=2)))
    assert not marker.exists()


class _Payload:
    """Unpickling this writes a marker file: proof that code from the folder ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.write_text, (self.marker, "ran"))


def _launch(data_dir: Path, out_dir: Path, name: str) -> Path:
    """`accelerate launch` two FSDP processes of rynn.train for train.steps=STEPS, saving at SAVED_AT; returns the
    run folder."""
    recipe = out_dir / f"{name}.yaml"
    recipe.write_text(yaml.safe_dump(recipe_dict(data_dir, out_dir, name, steps=STEPS, save_every=SAVED_AT,
                                                 grad_accum=1, eval_every=100, keep_last=2)))
    accelerate = shutil.which("accelerate", path=str(Path(sys.executable).parent)) or "accelerate"
    port = _free_port()
    cmd = [accelerate, "launch", "--config_file", str(CONFIG), "--num_processes", "2", "--main_process_port",
           str(port), "-m", "rynn.train", str(recipe)]
    env = dict(os.environ, HF_HUB_OFFLINE="1", OMP_NUM_THREADS="1", MUJOCO_GL="egl", MASTER_PORT=str(port))
    out = subprocess.run(cmd, cwd=out_dir, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return out_dir / name


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _scalars(run_dir: Path) -> dict[str, dict[int, float]]:
    """Every scalar the main process logged to the run's TensorBoard folder: {tag: {step: value}}."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(run_dir / "tensorboard"))
    events.Reload()
    return {tag: {e.step: e.value for e in events.Scalars(tag)} for tag in events.Tags()["scalars"]}
