"""Checkpoint folders as rynn-eval policies: a built-in loader of `rynn.eval.policies` (BUILTIN_LOADERS).

The loader accepts a RynnModel folder (config.json + model.safetensors, e.g. `runs/tiny/checkpoints/last`) or a run
folder (its latest checkpoint) and returns a picklable factory. Each worker process loads the model once and
shares it between the policies it builds (one per task). Options: every PolicyConfig field (mode, discrete_dims,
task_modes, n_action_steps, decoding, temperature, top_k, binarize_gripper, exact_zero,
temporal_ensemble), device, and threads (torch intra-op threads; default 1 inside a worker process).
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Mapping
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path
from typing import Any

import gymnasium as gym

from rynn.constants import STATE_DIM
from rynn.runs import latest as latest_checkpoint
from rynn.model.pretrained import CONFIG_FILE, WEIGHTS_FILE, check_model_folder

LOADER_KEYS = ("device", "threads")  # options of the loader itself; the rest are PolicyConfig fields


def option_keys() -> tuple[str, ...]:
    """Every option the loader accepts."""
    from rynn.policy import PolicyConfig

    return tuple(f.name for f in fields(PolicyConfig)) + LOADER_KEYS


def is_model_folder(path: Path) -> bool:
    """Whether `path` holds a saved RynnModel (a LeRobot policy folder also has config.json and
    model.safetensors, but its config names a policy `type`, which a RynnConfig never has)."""
    if not ((path / CONFIG_FILE).is_file() and (path / WEIGHTS_FILE).is_file()):
        return False
    import json

    try:
        return "type" not in json.loads((path / CONFIG_FILE).read_text())
    except (ValueError, OSError):
        return True  # a broken config is still ours to report


@lru_cache(maxsize=4)
def _load(folder: str, device: str | None) -> tuple[Any, Any, Any]:
    """(model, tokenizers, sample config) of a folder, loaded once per process."""
    from rynn.loading import load_for_inference

    b = load_for_inference(folder)
    return b.model, b.tokenizers, b.sample_config


def _require_tokenizers(folder: str | Path, tokenizers: Any) -> None:
    if tokenizers is None:
        raise ValueError(f"{folder} has no tokenizers/: a policy needs the checkpoint's own tokenizers")


@dataclass(frozen=True)
class CheckpointPolicyFactory:
    """Picklable `factory(env) -> RynnPolicy` for a checkpoint folder."""

    folder: str
    options: tuple[tuple[str, Any], ...] = ()
    image_size: int | None = None  # the render size the checkpoint's VQ was trained on
    state_dim: int | None = STATE_DIM  # the state the checkpoint reads (larger: the diagnostic object state)

    def __call__(self, env: gym.Env | None = None) -> Any:
        from rynn.policy import PolicyConfig, RynnPolicy

        opts = dict(self.options)
        device = opts.pop("device", None)
        _set_threads(opts.pop("threads", None))
        model, tokenizers, sample_config = _load(self.folder, device)
        return RynnPolicy(model, tokenizers, sample_config, PolicyConfig(**opts), device)


def _set_threads(threads: int | None) -> None:
    """Intra-op threads of this process: as asked, else 1 in a worker process (N workers already share the cores;
    oversubscribed threads make a small model many times slower), else torch's default."""
    import torch

    if threads is None and multiprocessing.parent_process() is not None:
        threads = 1
    if threads is not None:
        torch.set_num_threads(int(threads))


def checkpoint_loader(path: Path, options: Mapping[str, Any]) -> CheckpointPolicyFactory | None:
    """A factory for a model folder or a run folder with checkpoints; None for anything else."""
    path = Path(path)
    if not is_model_folder(path):
        latest = latest_checkpoint(path)
        if latest is None or not is_model_folder(latest):
            return None
        path = latest
    known = option_keys()
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ValueError(f"unknown checkpoint policy options {unknown}; expected some of {list(known)}")
    opts = tuple(sorted((k, v) for k, v in options.items() if v is not None))
    from rynn.policy import PolicyConfig

    # Fail fast here, in the parent, rather than in every worker: the options, and every file of the folder
    # (config, backbone config, weights header and shapes, tokenizers) once before any episode starts.
    config = PolicyConfig(**{k: v for k, v in opts if k not in ("device", "threads")})
    model_config, _, tokenizers = check_model_folder(path)
    _require_tokenizers(path, tokenizers)
    if config.modes != {"discrete"} and not model_config.head.enabled:
        needs = sorted(config.modes - {"discrete"})[0]
        raise ValueError(f"{path} has no continuous action head (needed by mode {needs}): use --mode discrete")
    from rynn.loading import layout_of

    layout = layout_of(path, model_config, tokenizers.vq.config.image_size)  # refuses a folder without one
    state_dim = tokenizers.state_action.dim("state") if layout.use_state else None
    return CheckpointPolicyFactory(str(path.resolve()), opts, layout.render_size, state_dim)


def trained_image_size(folder: Path) -> int:
    """The render size a checkpoint was trained on (its config's layout)."""
    from rynn.loading import layout_of

    config, _, tokenizers = check_model_folder(folder)
    _require_tokenizers(folder, tokenizers)
    return layout_of(Path(folder), config, tokenizers.vq.config.image_size).render_size
