"""Run checkpoints: `runs/<name>/checkpoints/step_000200/` holding a model folder plus the training state.

    step_000200/
      config.json  backbone/  model.safetensors  tokenizers/  vocab.json   (rynn/model/pretrained.py)
      train_config.json                                                    (the resolved recipe)
      lerobot/            (LeRobot's config.json and processors, pointing at `..`: train.lerobot_files)
      training_state/     (accelerate: optimizer and RNG of every process, loaded with weights_only=True;
                           scheduler.json, the LR schedule's state as JSON; progress.json)
    last -> step_000200                                                    (a relative symlink, replaced atomically)

A checkpoint is written into a hidden temporary folder and renamed into place, so a crash never leaves a
half-written `step_*` folder; `last` moves only after the rename.

Nothing in a checkpoint is unpickled on resume: accelerate loads the optimizer and RNG states with
`weights_only=True`, and the scheduler (which accelerate would pickle as a "custom checkpoint" and load with
`weights_only=False`) is stored as JSON. A folder from someone else therefore cannot run code when resumed.
A sharded (FSDP) state's `.metadata` files are pickles that torch.distributed.checkpoint loads with `pickle.load`;
they are read first with an unpickler that builds only torch.distributed.checkpoint's records, and refused otherwise.
"""

from __future__ import annotations

import json
import os
import pickle
import re
import shutil
from pathlib import Path
from typing import Any

from accelerate import Accelerator

from rynn.config import save_json
from rynn.model.config import RynnConfig
from rynn.model.pretrained import CONFIG_FILE, CheckpointMismatchError
from rynn.runs import LAST, TRAIN_CONFIG_FILE, checkpoints_dir, list_checkpoints, step_dir_name

STATE_DIR = "training_state"
PROGRESS_FILE = "progress.json"
SCHEDULER_FILE = "scheduler.json"
_PICKLED_STATE_RE = re.compile(r"^custom_checkpoint_\d+\.pkl$")  # what accelerate's register_for_checkpointing writes
_DCP_METADATA = ".metadata"  # torch.distributed.checkpoint's index of a sharded folder (pytorch_model_fsdp_0/ ...)
# What a .metadata pickle may name: torch.distributed.checkpoint's records (any class of its metadata module), the
# storage record of its file writer, torch.Size, torch's dtypes, layouts and memory formats, and paths. Each only
# builds a value.
_DCP_METADATA_MODULE = "torch.distributed.checkpoint.metadata"
_DCP_GLOBALS = {("torch.serialization", "_get_layout"), ("pathlib", "PosixPath"),
                ("pathlib._local", "PosixPath"), ("torch.distributed.checkpoint.filesystem", "_StorageInfo")}


def save(
    acc: Accelerator,
    run_dir: str | Path,
    step: int,
    model: Any,
    state_dict: dict,
    tokenizers: Any,
    recipe: Any,
    keep_last: int,
    scheduler: Any = None,
) -> Path:
    """Write checkpoint `step` on every process (accelerate's state is collective), publish it on the main one.
    `scheduler` (an LR scheduler, not registered with accelerate) is saved as JSON."""
    root = checkpoints_dir(run_dir)
    final = root / step_dir_name(step)
    tmp = root / f".tmp_{final.name}"
    if acc.is_main_process:
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
    acc.wait_for_everyone()
    acc.save_state(str(tmp / STATE_DIR))
    if acc.is_main_process:
        model.save_pretrained(tmp, tokenizers, state_dict)
        if getattr(getattr(recipe, "train", None), "lerobot_files", False):
            write_lerobot_files_for(tmp, model.config, tokenizers)
        save_json(recipe, tmp / TRAIN_CONFIG_FILE)
        (tmp / STATE_DIR / PROGRESS_FILE).write_text(json.dumps({"step": step}) + "\n")
        if scheduler is not None:
            (tmp / STATE_DIR / SCHEDULER_FILE).write_text(json.dumps(scheduler.state_dict()) + "\n")
        if final.exists():  # the same step saved again (e.g. Ctrl-C right after a periodic save)
            shutil.rmtree(final)
        os.replace(tmp, final)
        _point_last(root, final.name)
        _prune(run_dir, keep_last)
    acc.wait_for_everyone()
    return final


def write_lerobot_files_for(folder: Path, config: RynnConfig, tokenizers: Any) -> Path:
    """LeRobot's files in `folder/lerobot`, so `lerobot-eval --policy.path=<checkpoint>/lerobot` loads the checkpoint
    without an export step (rynn.integrations.lerobot.export)."""
    from rynn.integrations.lerobot.export import LEROBOT_DIR, write_lerobot_files

    layout = config.layout
    if layout is None:
        raise ValueError(f"cannot write LeRobot's files into {folder}: the model config has no layout")
    state_dim = tokenizers.state_action.dim("state") if layout.use_state else None
    return write_lerobot_files(folder / LEROBOT_DIR, folder, config.views, tokenizers.vq.config.image_size, state_dim)


def restore(acc: Accelerator, checkpoint: str | Path, tokenizer_fingerprint: str, scheduler: Any = None) -> int:
    """Load model, optimizer, scheduler and RNG state from a checkpoint; returns the step it was taken at.

    Refuses a checkpoint trained with other tokenizers than the ones in use (its ids would mean other tokens), and
    one holding pickled state (a folder written before the scheduler was saved as JSON, or by other code).
    """
    state = Path(checkpoint) / STATE_DIR
    progress = state / PROGRESS_FILE
    if not progress.is_file():
        raise FileNotFoundError(f"{checkpoint} has no {STATE_DIR}/{PROGRESS_FILE}: not a resumable checkpoint")
    saved = RynnConfig.from_json(Path(checkpoint) / CONFIG_FILE).tokenizer_fingerprint
    if saved != tokenizer_fingerprint:
        raise CheckpointMismatchError(
            f"cannot resume from {checkpoint}: it was trained with tokenizers {saved}, the recipe's are "
            f"{tokenizer_fingerprint}; use another run name or the tokenizers it was trained with"
        )
    pickled = sorted(p.name for p in state.iterdir() if _PICKLED_STATE_RE.match(p.name))
    if pickled:
        raise CheckpointMismatchError(
            f"cannot resume from {checkpoint}: {state} holds pickled state {pickled}, and unpickling a folder can "
            f"run code from it. If you trust the folder, delete {pickled[0]} and resume (the learning-rate schedule "
            "is then rebuilt from the step); otherwise start a new run name")
    _check_sharded_metadata(checkpoint, state)
    acc.load_state(str(state))
    step = int(json.loads(progress.read_text())["step"])
    if scheduler is not None:
        _restore_scheduler(scheduler, state / SCHEDULER_FILE, step)
    return step


def _check_sharded_metadata(checkpoint: str | Path, state: Path) -> None:
    """Refuse a sharded state whose `.metadata` names anything but torch.distributed.checkpoint's records: that
    pickle is loaded with plain `pickle.load` on resume, so a planted one could run code. Reading it here with
    `_MetadataUnpickler` runs nothing (only the allowed constructors)."""
    for path in sorted(state.glob(f"*/{_DCP_METADATA}")):
        try:
            with path.open("rb") as f:
                _MetadataUnpickler(f).load()
        except pickle.UnpicklingError as exc:
            raise CheckpointMismatchError(
                f"cannot resume from {checkpoint}: {path} is not a torch.distributed.checkpoint index ({exc}), and "
                "resuming would unpickle it; start a new run name, or resume only a folder you trust") from None


class _MetadataUnpickler(pickle.Unpickler):
    """An unpickler that resolves only the globals a torch.distributed.checkpoint `.metadata` file names."""

    def find_class(self, module: str, name: str) -> Any:
        import torch
        import torch.distributed.checkpoint.metadata as metadata

        if module == "torch":
            allowed = name == "Size" or isinstance(getattr(torch, name, None),
                                                   (torch.dtype, torch.layout, torch.memory_format))
        elif module == _DCP_METADATA_MODULE:
            allowed = isinstance(getattr(metadata, name, None), type)
        else:
            allowed = (module, name) in _DCP_GLOBALS
        if not allowed:
            raise pickle.UnpicklingError(f"it names {module}.{name}")
        return super().find_class(module, name)


def _restore_scheduler(scheduler: Any, path: Path, step: int) -> None:
    """The scheduler's JSON state, or (a folder without one) the schedule stepped to `step`: it is a pure
    function of the step."""
    if path.is_file():
        scheduler.load_state_dict(json.loads(path.read_text()))
        return
    import warnings

    with warnings.catch_warnings():  # "scheduler.step() before optimizer.step()": intended here
        warnings.simplefilter("ignore", UserWarning)
        for _ in range(step):
            scheduler.step()


def _point_last(root: Path, name: str) -> None:
    """Atomically repoint `last` at `name` (create a new link, then rename it over the old one)."""
    tmp = root / f".{LAST}.tmp"
    if tmp.is_symlink() or tmp.exists():
        tmp.unlink()
    tmp.symlink_to(name, target_is_directory=True)
    os.replace(tmp, root / LAST)


def _prune(run_dir: str | Path, keep_last: int) -> None:
    for old in list_checkpoints(run_dir)[:-keep_last]:
        shutil.rmtree(old)
