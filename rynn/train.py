"""The training loop: one recipe (YAML) -> a RynnModel trained with accelerate, checkpointed and resumable.

Run: `accelerate launch --config_file recipes/accelerate/cpu.yaml -m rynn.train recipes/tiny-cpu.yaml train.steps=200`
or `rynn-train recipes/tiny-cpu.yaml train.steps=200` (one process).

One optimizer step = `grad_accum` micro-batches of `batch_size` samples on every process. The data order is a
pure function of (seed, step), so resuming at step s replays exactly the batches an uninterrupted run would see.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from accelerate import Accelerator
from accelerate.utils import set_seed
from torch.utils.data import ConcatDataset, DataLoader, Dataset
from tqdm.auto import tqdm
from transformers import get_cosine_with_min_lr_schedule_with_warmup

from rynn.config import ConfigError, load_config
from rynn.constants import SEG_PAD, SEGMENT_IDS
from rynn.model import checkpoints as ckpt
from rynn.model.config import RynnConfig
from rynn.model.image_embed import codebook_vectors, with_tokenizer_layout
from rynn.model.rynn_model import RynnModel


@dataclass
class DataConfig:
    """Training data: LeRobotDataset roots (any with image, state and action features), tokenizers, token caches.

    Each dataset's VQ codes are cached in `cache_dir/<dataset folder name>` (built on first use if missing).
    Whole episodes are held out by a split seeded with train.seed; held-out episodes never reach training.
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

    def __post_init__(self) -> None:
        self.datasets = tuple(self.datasets)
        if not 0.0 <= self.wm_ratio <= 1.0 or not 0.0 <= self.held_out_fraction < 1.0:
            raise ConfigError(
                f"data.wm_ratio must be in [0, 1] and data.held_out_fraction in [0, 1), "
                f"got {self.wm_ratio}, {self.held_out_fraction}"
            )


@dataclass
class TrainingData:
    """Train and held-out datasets of Samples, the collator that batches them, and their tokenizers."""

    train: Dataset
    held_out: Dataset
    collate: Any
    tokenizers: Any


def build_training_data(cfg: DataConfig, model: RynnConfig, seed: int, acc: Accelerator) -> TrainingData:
    """Open every dataset and its token cache (the main process builds missing caches) and split by episode."""
    from rynn.data.cache import build_cache
    from rynn.data.dataset import Collator, MixedDataset, split_episodes
    from rynn.data.lerobot_io import LeRobotSource
    from rynn.data.samples import SampleBuilder, SampleConfig
    from rynn.tokenizers import TokenizerSet

    if not cfg.datasets or not cfg.tokenizers or not cfg.cache_dir:
        raise ConfigError("data.datasets, data.tokenizers and data.cache_dir must all be set in the recipe")
    tokenizers = TokenizerSet.load(cfg.tokenizers)
    _check_action_dim(tokenizers, model)
    builder = SampleBuilder(tokenizers, SampleConfig(model.history, model.views, cfg.use_state, model.chunk_size,
                                                     cfg.max_text_tokens))
    train_parts, held_parts = [], []
    for root in cfg.datasets:
        source = LeRobotSource(root, views=model.views)
        cache_dir = Path(cfg.cache_dir) / Path(root).name
        with acc.main_process_first():
            cache = build_cache(source, tokenizers, cache_dir, progress=acc.is_main_process, shifts=cfg.shifts,
                                shift_px=cfg.shift_px, seed=seed)
        train_eps, held_eps = split_episodes(source.num_episodes, cfg.held_out_fraction, seed)
        train_parts.append(MixedDataset(source, cache, builder, train_eps, cfg.wm_ratio, seed, augment=cfg.shifts > 0))
        held_parts.append(MixedDataset(source, cache, builder, held_eps, cfg.wm_ratio, seed + 1))
    return TrainingData(ConcatDataset(train_parts), ConcatDataset(held_parts),
                        Collator(tokenizers.vocab.special("pad")), tokenizers)


def _check_action_dim(tokenizers: Any, model: RynnConfig) -> None:
    dim = tokenizers.state_action.dim("action")
    if dim != model.action_dim:
        raise ConfigError(f"model.action_dim is {model.action_dim} but the tokenizers' actions have {dim} dims")


@dataclass
class TrainConfig:
    """Optimisation, logging and checkpointing. batch_size is per process and per micro-batch."""

    steps: int = 1000
    batch_size: int = 16
    grad_accum: int = 1
    lr: float = 3e-4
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
    resume: bool = True  # continue from runs/<name>/checkpoints/last when it exists

    def __post_init__(self) -> None:
        for name in ("steps", "batch_size", "grad_accum", "log_every", "eval_every", "save_every", "keep_last"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"train.{name} must be > 0, got {getattr(self, name)}")
        if self.lr <= 0 or not 0 <= self.min_lr_ratio <= 1:
            raise ConfigError(f"train.lr must be > 0 and min_lr_ratio in [0, 1], got {self.lr}, {self.min_lr_ratio}")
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


class NonFiniteLossError(RuntimeError):
    """Training produced a NaN or infinite loss; the last good checkpoint is left as it was."""


# ----- data order ------------------------------------------------------------------------------------------


class StepBatches:
    """Batch sampler: micro-batch g of the run is a pure function of (seed, g), sharded over processes.

    The stream is the concatenation of seeded per-epoch permutations; global micro-batch g covers stream
    positions [g * B * W, (g + 1) * B * W) and process r takes its r-th slice of B.

    kinds (n,) optional: the sample kind of every item. Each epoch's permutation is then regrouped so that every
    global micro-batch holds items of one kind (the at most one partial window of each kind shares a mixed one),
    in a seeded order of windows. Padding follows the longest item of a batch, so a batch of policy samples is
    no longer padded to the world-model sample that happens to sit beside it.
    """

    def __init__(self, n: int, batch_size: int, seed: int, start: int, rank: int, world: int,
                 kinds: np.ndarray | None = None) -> None:
        if n <= 0:
            raise ValueError("the training set is empty")
        if kinds is not None and len(kinds) != n:
            raise ValueError(f"kinds must give the kind of each of the {n} items, got {len(kinds)}")
        self.n, self.b, self.seed, self.start, self.rank, self.world = n, batch_size, seed, start, rank, world
        self.kinds = None if kinds is None else torch.as_tensor(np.asarray(kinds))
        self._perms: dict[int, torch.Tensor] = {}

    def _perm(self, epoch: int) -> torch.Tensor:
        if epoch not in self._perms:  # keep this epoch and the one before (a batch may straddle both)
            self._perms = {e: v for e, v in self._perms.items() if e == epoch - 1}
            gen = torch.Generator().manual_seed(self.seed + epoch)
            perm = torch.randperm(self.n, generator=gen)
            self._perms[epoch] = perm if self.kinds is None else self._grouped(perm, gen)
        return self._perms[epoch]

    def _grouped(self, perm: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
        """perm regrouped into windows of B * W items of one kind, the windows in a seeded order."""
        window = self.b * self.world
        windows, rest = [], []
        for kind in torch.unique(self.kinds):
            items = perm[self.kinds[perm] == kind]
            full = len(items) // window * window
            windows += list(items[:full].split(window))
            rest.append(items[full:])
        leftover = torch.cat(rest)
        windows += list(leftover.split(window)) if len(leftover) else []
        order = torch.randperm(len(windows), generator=gen).tolist()
        return torch.cat([windows[i] for i in order])

    def batch(self, g: int) -> list[int]:
        first = (g * self.world + self.rank) * self.b
        return [int(self._perm(p // self.n)[p % self.n]) for p in range(first, first + self.b)]

    def __iter__(self) -> Iterator[list[int]]:
        g = self.start
        while True:
            yield self.batch(g)
            g += 1


def dataset_kinds(dataset: Dataset) -> np.ndarray:
    """The kind of every item of a MixedDataset or a ConcatDataset of them."""
    parts = dataset.datasets if isinstance(dataset, ConcatDataset) else [dataset]
    return np.concatenate([part.kinds() for part in parts])


def _loader(dataset: Dataset, sampler: StepBatches, data: TrainingData, workers: int) -> DataLoader:
    # Its own generator: creating a loader must not draw from the global RNG (that would break exact resume).
    gen = torch.Generator().manual_seed(sampler.seed)
    return DataLoader(dataset, batch_sampler=sampler, collate_fn=data.collate, num_workers=workers, generator=gen)


def _to_device(batch: dict[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


# ----- setup -----------------------------------------------------------------------------------------------


def build_optimizer(model: torch.nn.Module, cfg: TrainConfig) -> torch.optim.Optimizer:
    """AdamW with weight decay on matrices only (not on norm gains or biases)."""
    params = [p for p in model.parameters() if p.requires_grad]
    groups = [
        {"params": [p for p in params if p.ndim >= 2], "weight_decay": cfg.weight_decay},
        {"params": [p for p in params if p.ndim < 2], "weight_decay": 0.0},
    ]
    # fused: one kernel for all parameters (on 2 CPU cores the foreach version took a third of each step)
    return torch.optim.AdamW(groups, lr=cfg.lr, betas=cfg.betas, fused=cfg.fused_adamw)


@dataclass
class Run:
    """Everything a training loop touches, built once by `setup`."""

    recipe: Recipe
    accelerator: Accelerator
    model: torch.nn.Module
    optimizer: torch.optim.Optimizer
    scheduler: Any
    data: TrainingData
    step: int = 0


def setup(recipe: Recipe) -> Run:
    """Accelerator, tokenizers and data, model, optimizer and schedule; restores the last checkpoint if any."""
    cfg = recipe.train
    kwargs = {} if cfg.mixed_precision is None else {"mixed_precision": cfg.mixed_precision}
    acc = Accelerator(log_with="tensorboard", project_dir=str(recipe.run_dir), **kwargs)
    set_seed(cfg.seed)
    data = build_training_data(recipe.data, recipe.model, cfg.seed, acc)
    recipe.model = recipe.model.with_vocab(len(data.tokenizers.vocab), data.tokenizers.fingerprint())
    recipe.model = with_tokenizer_layout(recipe.model, data.tokenizers)
    recipe.model = recipe.model.with_layout(recipe.data.use_state, recipe.data.max_text_tokens,
                                            data.tokenizers.vq.config.image_size)  # the folder says how to feed it
    set_seed(cfg.seed)  # the same initial weights however much randomness building the data used
    model = RynnModel(recipe.model)
    model.set_codebook(codebook_vectors(data.tokenizers.vq))
    optimizer = build_optimizer(model, cfg)
    scheduler = get_cosine_with_min_lr_schedule_with_warmup(
        optimizer, cfg.warmup_steps, cfg.steps, min_lr_rate=cfg.min_lr_ratio
    )
    model, optimizer = acc.prepare(model, optimizer)
    # The scheduler is not prepared (it steps once per optimizer step on every process) and not registered for
    # accelerate's checkpointing, which would pickle it: checkpoints.save writes it as JSON.
    run = Run(recipe, acc, model, optimizer, scheduler, data)
    last = ckpt.latest(recipe.run_dir)
    if cfg.resume and last is not None:
        run.step = ckpt.restore(acc, last, recipe.model.tokenizer_fingerprint, scheduler)
        acc.print(f"resumed from {last} at step {run.step}")
    return run


# ----- the loop --------------------------------------------------------------------------------------------


def train_step(run: Run, batches: Iterator[dict]) -> tuple[dict[str, float], int]:
    """One optimizer step over grad_accum micro-batches; returns mean logs and the non-pad tokens seen here."""
    acc, cfg = run.accelerator, run.recipe.train
    sums: dict[str, float] = {}
    tokens = 0
    for micro in range(cfg.grad_accum):
        batch = _to_device(next(batches), acc.device)
        tokens += int((batch[SEGMENT_IDS] != SEG_PAD).sum())
        sync = micro == cfg.grad_accum - 1
        with acc.no_sync(run.model) if not sync else nullcontext():
            loss, logs = run.model(batch)
            acc.backward(loss / cfg.grad_accum)
        for k, v in logs.items():
            sums[k] = sums.get(k, 0.0) + v / cfg.grad_accum
    _raise_if_not_finite(acc, sums, run.step + 1)
    sums["train/grad_norm"] = float(acc.clip_grad_norm_(run.model.parameters(), cfg.grad_clip))
    run.optimizer.step()
    run.scheduler.step()
    run.optimizer.zero_grad(set_to_none=True)
    run.step += 1
    sums["train/lr"] = run.scheduler.get_last_lr()[0]
    return sums, tokens


def _raise_if_not_finite(acc: Accelerator, logs: dict[str, float], step: int) -> None:
    """Stop every process together when any of them saw a non-finite loss (nothing is saved)."""
    bad = torch.tensor([0.0 if math.isfinite(logs["loss/total"]) else 1.0], device=acc.device)
    if float(acc.reduce(bad, reduction="sum")) > 0:
        terms = ", ".join(f"{k}={v:.4g}" for k, v in sorted(logs.items()))
        raise NonFiniteLossError(f"non-finite loss at step {step} ({terms}); last good checkpoint left intact")


@torch.no_grad()
def evaluate(run: Run) -> dict[str, float]:
    """Mean loss terms over the first eval_batches held-out batches (a fixed set, sharded over processes)."""
    acc, cfg = run.accelerator, run.recipe.train
    if len(run.data.held_out) == 0:
        return {}
    sampler = StepBatches(len(run.data.held_out), cfg.batch_size, seed=cfg.seed, start=0,
                          rank=acc.process_index, world=acc.num_processes)
    loader = iter(_loader(run.data.held_out, sampler, run.data, 0))
    run.model.eval()
    sums: dict[str, float] = {}
    for _ in range(cfg.eval_batches):
        _, logs = run.model(_to_device(next(loader), acc.device))
        for k, v in logs.items():
            sums[k] = sums.get(k, 0.0) + v / cfg.eval_batches
    run.model.train()
    keys = sorted(sums)
    mean = acc.reduce(torch.tensor([sums[k] for k in keys], device=acc.device), reduction="mean")
    return {f"eval/{k}": float(v) for k, v in zip(keys, mean.tolist(), strict=True)}


def save(run: Run) -> Path:
    """Checkpoint the current step (model folder + training state), atomically."""
    acc = run.accelerator
    return ckpt.save(
        acc, run.recipe.run_dir, run.step, model=acc.unwrap_model(run.model), state_dict=acc.get_state_dict(run.model),
        tokenizers=run.data.tokenizers, recipe=run.recipe, keep_last=run.recipe.train.keep_last,
        scheduler=run.scheduler,
    )


def _due(run: Run, every: int) -> bool:
    return run.step % every == 0 or run.step == run.recipe.train.steps


def _log_and_evaluate(run: Run, logs: dict[str, float], tokens: int, seconds: float, bar: tqdm) -> dict[str, float]:
    """At log steps: tokens/s (all processes) to TensorBoard and the bar; at eval steps: held-out losses."""
    acc, cfg = run.accelerator, run.recipe.train
    out = dict(logs)
    if _due(run, cfg.log_every):
        total = float(acc.reduce(torch.tensor([float(tokens)], device=acc.device), reduction="sum"))
        out["train/tokens_per_s"] = total / max(seconds, 1e-9)
        acc.log(out, step=run.step)
        bar.set_postfix(loss=f"{out['loss/total']:.3f}", tok_s=f"{out['train/tokens_per_s']:.0f}")
    if _due(run, cfg.eval_every):
        out.update(_report_eval(run, bar))
    return out


def _report_eval(run: Run, bar: tqdm) -> dict[str, float]:
    """Held-out losses to TensorBoard and the console."""
    ev = evaluate(run)
    run.accelerator.log(ev, step=run.step)
    if ev and run.accelerator.is_main_process:
        bar.write(f"step {run.step}: held-out " + ", ".join(f"{k}={v:.4f}" for k, v in ev.items()))
    return ev


def train(recipe: Recipe, on_step: Callable[[int, dict[str, float]], None] | None = None) -> dict[str, float]:
    """Run a recipe to train.steps (resuming if a checkpoint exists); returns the last train and eval logs.

    on_step(step, logs) is called after every optimizer step (tests use it to record or interrupt a run).
    """
    run = setup(recipe)
    acc, cfg = run.accelerator, recipe.train
    acc.init_trackers("tensorboard")
    with _sigterm_as_interrupt():
        return _loop(run, on_step)


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Treat SIGTERM (a scheduler preempting the job) like Ctrl-C: save, then exit."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _loop(run: Run, on_step: Callable[[int, dict[str, float]], None] | None) -> dict[str, float]:
    """Train from run.step to train.steps, logging, evaluating and checkpointing on schedule."""
    acc, recipe, cfg = run.accelerator, run.recipe, run.recipe.train
    kinds = dataset_kinds(run.data.train) if recipe.data.group_by_kind else None
    sampler = StepBatches(len(run.data.train), cfg.batch_size, cfg.seed, start=run.step * cfg.grad_accum,
                          rank=acc.process_index, world=acc.num_processes, kinds=kinds)
    batches = iter(_loader(run.data.train, sampler, run.data, recipe.data.num_workers))
    bar = tqdm(total=cfg.steps, initial=run.step, disable=not acc.is_main_process, desc=recipe.name)
    last: dict[str, float] = {}
    if run.step == 0:
        last.update(_report_eval(run, bar))  # the starting point of the held-out curves
    saved_step, tokens, seconds = run.step, 0, 0.0
    try:
        while run.step < cfg.steps:
            t0 = time.perf_counter()
            logs, n = train_step(run, batches)
            tokens, seconds = tokens + n, seconds + time.perf_counter() - t0  # data + compute, not eval/save
            if on_step is not None:
                on_step(run.step, logs)
            last.update(_log_and_evaluate(run, logs, tokens, seconds, bar))
            if _due(run, cfg.log_every):
                tokens, seconds = 0, 0.0
            if _due(run, cfg.save_every):
                save(run)
                saved_step = run.step
            bar.update(1)
    except KeyboardInterrupt:
        if run.step > saved_step:
            acc.print(f"interrupted: saving step {run.step}")
            save(run)
        raise
    finally:
        bar.close()
        acc.end_training()
    return last


def load_recipe(path: str | Path, overrides: list[str] | None = None) -> Recipe:
    """A Recipe from YAML plus `a.b=value` overrides; unknown keys raise ConfigError naming them."""
    return load_config(Recipe, path, overrides)


if __name__ == "__main__":  # `python -m rynn.train RECIPE [key=value ...]`, what `accelerate launch -m rynn.train`
    from rynn.cli.train import main  # runs: the rynn-train command (an entry point, like the CLI itself)

    sys.exit(main())
