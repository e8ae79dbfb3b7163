"""Build a full TokenizerSet from a LeRobotDataset: train the VQ, train the text BPE, fit state/action stats.

This is the data layer's side of the tokenizers: it reads the dataset and hands arrays to the builders of
rynn.tokenizers (train_vq, TextTokenizer.train, StateActionTokenizer.fit), which never read a dataset themselves.

The VQ trains on a seeded split of the episodes and reports PSNR / codebook usage on the held-out ones
(`metrics.json` beside the tokenizers). Text and statistics use every episode of the dataset.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from rynn.config import save_json
from rynn.constants import VIEWS
from rynn.data.dataset import split_episodes
from rynn.data.lerobot_io import LeRobotSource
from rynn.tokenizers.state_action import StateActionConfig, StateActionTokenizer
from rynn.tokenizers.text import TextConfig, TextTokenizer
from rynn.tokenizers.tokenizer_set import TokenizerSet
from rynn.tokenizers.vq import VQConfig, resize_images
from rynn.tokenizers.vq_train import VQTrainConfig, evaluate_vq, train_vq

BUILD_CONFIG_FILE = "build_config.json"
METRICS_FILE = "metrics.json"


@dataclass
class TokenizerBuildConfig:
    """Everything `rynn-train-tokenizers build` needs (one YAML file in tokenizers/)."""

    name: str = "tiny"
    views: tuple[str, ...] = VIEWS
    # rynn name (view, state, action) -> the dataset's feature key, as the recipe's data.features
    features: dict[str, str] = field(default_factory=dict)
    vq: VQConfig = field(default_factory=VQConfig)
    vq_train: VQTrainConfig = field(default_factory=VQTrainConfig)
    text: TextConfig = field(default_factory=TextConfig)
    state_action: StateActionConfig = field(default_factory=StateActionConfig)

    def __post_init__(self) -> None:
        self.views = tuple(self.views)


def load_frames(source: LeRobotSource, rows: np.ndarray, size: int, max_frames: int, seed: int,
                batch_size: int = 256) -> np.ndarray:
    """uint8 frames (N, size, size, 3) of every view at `rows`, subsampled (seeded) to at most max_frames."""
    per_view = max(1, max_frames // len(source.views))
    if len(rows) > per_view:
        rows = np.sort(np.random.default_rng(seed).choice(rows, per_view, replace=False))
    out = [resize_images(f, size) for v in source.views for _, f in source.iter_frames(v, batch_size, rows)]
    return np.concatenate(out) if out else np.zeros((0, size, size, 3), np.uint8)


def build_tokenizers(cfg: TokenizerBuildConfig, dataset: str | Path, out: str | Path,
                     progress: bool = True) -> tuple[TokenizerSet, dict]:
    """Train and save a TokenizerSet to `out`; returns it with the held-out VQ metrics."""
    source = LeRobotSource(dataset, views=cfg.views, features=cfg.features)
    stages = tqdm(total=4, desc="building tokenizers", unit="stage", disable=not progress)
    train_eps, val_eps = split_episodes(source.num_episodes, cfg.vq_train.val_fraction, cfg.vq_train.seed)
    size, tc = cfg.vq.image_size, cfg.vq_train
    frames = load_frames(source, source.rows_of_episodes(train_eps), size, tc.max_frames, tc.seed)
    stages.set_postfix_str(f"VQ on {len(frames)} frames of {len(train_eps)} episodes")
    vq = train_vq(cfg.vq, tc, frames, progress=progress)
    stages.update()
    text = TextTokenizer.train(source.task_strings, cfg.text)
    stages.update()
    sa = StateActionTokenizer.fit(source.states, source.actions, cfg.state_action)
    stages.update()
    tokenizers = TokenizerSet.build(vq, text, sa)
    metrics = {"train_episodes": len(train_eps), "val_episodes": len(val_eps), "vq_training_frames": int(len(frames))}
    if val_eps:
        val = load_frames(source, source.rows_of_episodes(val_eps), size, tc.max_frames, tc.seed)
        metrics.update({f"val_{k}": v for k, v in evaluate_vq(vq, val).items()})
    pick = np.random.default_rng(tc.seed).choice(len(frames), min(len(frames), 2048), replace=False)
    metrics.update({f"train_{k}": v for k, v in evaluate_vq(vq, frames[np.sort(pick)]).items()})
    metrics["fingerprint"] = tokenizers.fingerprint()
    out = tokenizers.save(out)
    save_json(cfg, out / BUILD_CONFIG_FILE)
    (out / METRICS_FILE).write_text(json.dumps(metrics, indent=2) + "\n")
    stages.update()
    stages.close()
    return tokenizers, metrics


def refit_state_action(source_set: str | Path, datasets: list[str | Path], out: str | Path,
                       features: dict[str, str] | None = None) -> TokenizerSet:
    """A copy of the tokenizer set in `source_set` (the same VQ and text model) whose state/action statistics are
    fitted again, with its build config's binning, on every frame of `datasets`: for a run that trains on more
    datasets than the set was built from, or on a state of another size (the diagnostic object state).
    `features`: the datasets' state / action feature keys where they are not rynn's (views are not read)."""
    source_set, out = Path(source_set), Path(out)
    if not datasets:
        raise ValueError("refit_state_action needs at least one dataset")
    if out.resolve() == source_set.resolve():
        raise ValueError(f"--out {out} is the source tokenizer set; write the refitted set to a new folder")
    base = TokenizerSet.load(source_set)
    columns = {k: v for k, v in (features or {}).items() if k in ("state", "action")}
    sources = [LeRobotSource(d, need_images=False, features=columns) for d in datasets]
    dims = {str(s.root): s.states.shape[1] for s in sources}
    if len(set(dims.values())) != 1:
        raise ValueError(f"the datasets' states differ in size, so one set of bins cannot fit them: {dims}")
    states = np.concatenate([s.states for s in sources])
    actions = np.concatenate([s.actions for s in sources])
    sa = StateActionTokenizer.fit(states, actions, base.state_action.config)  # the source set's binning
    tokenizers = TokenizerSet.build(base.vq, base.text, sa)
    tokenizers.save(out)
    if (source_set / BUILD_CONFIG_FILE).is_file():
        shutil.copyfile(source_set / BUILD_CONFIG_FILE, out / BUILD_CONFIG_FILE)
    metrics = {"refit_from": str(source_set), "datasets": [str(d) for d in datasets], "frames": int(len(states)),
               "state_dim": int(states.shape[1]), "fingerprint": tokenizers.fingerprint()}
    if (source_set / METRICS_FILE).is_file():  # the VQ is the source's: so are its quality figures
        vq_metrics = json.loads((source_set / METRICS_FILE).read_text())
        metrics.update({k: v for k, v in vq_metrics.items() if k.startswith(("val_", "train_"))})
    (out / METRICS_FILE).write_text(json.dumps(metrics, indent=2) + "\n")
    return tokenizers


def summarize(metrics: dict) -> str:
    """One line of the headline numbers."""
    keys = [k for k in ("val_psnr", "val_codebook_usage", "val_perplexity", "train_psnr") if k in metrics]
    return ", ".join(f"{k}={metrics[k]:.3f}" if isinstance(metrics[k], float) else f"{k}={metrics[k]}"
                     for k in keys) or json.dumps(metrics)

