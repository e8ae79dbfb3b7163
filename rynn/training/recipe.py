"""A training recipe: the dataclasses of one run (model, data, optimisation) and its YAML loader.

`load_recipe("recipes/tiny-cpu.yaml", ["train.steps=200"])` gives the Recipe that `rynn.training.loop.train` runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rynn.config import ConfigError, load_config
from rynn.model.config import RynnConfig


@dataclass
class DataConfig:
    """Training data: LeRobotDataset roots (any with image, state and action features), tokenizers, token caches.

    Each dataset's VQ codes are cached in `cache_dir/<dataset folder name>` (built on first use if missing).
    Whole episodes are held out by a split seeded with train.seed; held-out episodes never reach training.

    `features` maps rynn's names (the model's views, `state`, `action`) to every dataset's feature keys, for
    datasets recorded elsewhere; names it leaves out keep rynn's own (`observation.images.<view>`,
    `observation.state`, `action`). LIBERO format: `{agentview: observation.images.image, wrist:
    observation.images.wrist_image}`; one camera: `model.views: [agentview]` and `{agentview:
    observation.images.laptop}`. The tokenizers must be fitted on such a dataset's state and action (their sizes).
    """

    datasets: tuple[str, ...] = ()
    tokenizers: str = ""
    cache_dir: str = ""
    wm_ratio: float = 0.5
    held_out_fraction: float = 0.1
    use_state: bool = True
    max_text_tokens: int = 48
    num_workers: int = 0
    shifts: int = 0  # augmentation: cache this many shifted encodings per frame and train on all of them
    shift_px: int = 4  # largest shift (px, both axes) of a shifted encoding
    # Every batch holds one sample kind (the epoch's leftovers aside): a VLA batch is then padded to the policy
    # prompt, not to the longer world-model sample beside it (StepBatches; benchmarks/train_speed.py --grouped)
    group_by_kind: bool = False
    features: dict[str, str] = field(default_factory=dict)  # rynn name -> dataset feature key (see above)

    def __post_init__(self) -> None:
        self.datasets = tuple(self.datasets)
        if not 0.0 <= self.wm_ratio <= 1.0 or not 0.0 <= self.held_out_fraction < 1.0:
            raise ConfigError(
                f"data.wm_ratio must be in [0, 1] and data.held_out_fraction in [0, 1), "
                f"got {self.wm_ratio}, {self.held_out_fraction}"
            )


@dataclass
class TrainConfig:
    """Optimisation, logging and checkpointing. batch_size is per process and per micro-batch."""

    steps: int = 1000
    batch_size: int = 16
    grad_accum: int = 1
    lr: float = 3e-4
    head_lr_scale: float = 1.0  # the continuous action head learns at lr * head_lr_scale (docs/RESULTS.md section 13)
    min_lr_ratio: float = 0.1
    warmup_steps: int = 50
    weight_decay: float = 0.05
    betas: tuple[float, float] = (0.9, 0.95)
    grad_clip: float = 1.0
    fused_adamw: bool = True
    mixed_precision: bool | str | None = None  # no | bf16 | fp16 (YAML reads a bare no as false); None: the accelerate config
    seed: int = 0
    log_every: int = 10
    eval_every: int = 100
    eval_batches: int = 4
    save_every: int = 200
    keep_last: int = 3
    lerobot_files: bool = True  # write LeRobot's config and processors into every checkpoint (<ckpt>/lerobot)
    resume: bool = True  # continue from runs/<name>/checkpoints/last when it exists

    def __post_init__(self) -> None:
        for name in ("steps", "batch_size", "grad_accum", "log_every", "eval_every", "save_every", "keep_last"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"train.{name} must be > 0, got {getattr(self, name)}")
        if self.lr <= 0 or not 0 <= self.min_lr_ratio <= 1:
            raise ConfigError(f"train.lr must be > 0 and min_lr_ratio in [0, 1], got {self.lr}, {self.min_lr_ratio}")
        if self.head_lr_scale <= 0:
            raise ConfigError(f"train.head_lr_scale must be > 0, got {self.head_lr_scale}")
        if self.mixed_precision is False:  # YAML reads an unquoted `no` as false
            self.mixed_precision = "no"
        if self.mixed_precision not in (None, "no", "bf16", "fp16"):
            raise ConfigError(f"train.mixed_precision must be no|bf16|fp16 or null, got {self.mixed_precision!r}")


@dataclass
class Recipe:
    """A whole training run: its name, where it writes, the model, the data and the optimisation."""

    name: str = "run"
    out_dir: str = "runs"
    model: RynnConfig = field(default_factory=RynnConfig)
    data: DataConfig = field(default_factory=DataConfig)
    train: TrainConfig = field(default_factory=TrainConfig)

    @property
    def run_dir(self) -> Path:
        return Path(self.out_dir) / self.name


def load_recipe(path: str | Path, overrides: list[str] | None = None) -> Recipe:
    """A Recipe from YAML plus `a.b=value` overrides; unknown keys raise ConfigError naming them."""
    return load_config(Recipe, path, overrides)
