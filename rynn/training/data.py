"""Training data: the datasets of a recipe, split by episode, and the order in which their batches are drawn.

The data order is a pure function of (seed, step) (StepBatches), so resuming at step s replays exactly the batches
an uninterrupted run would see.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from accelerate import Accelerator
from torch.utils.data import ConcatDataset, DataLoader, Dataset

from rynn.config import ConfigError
from rynn.model.config import RynnConfig
from rynn.training.recipe import DataConfig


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
        source = LeRobotSource(root, views=model.views, features=cfg.features)
        # The dataset's state and action sizes must be the ones the tokenizers were fitted on.
        for kind, found in (("state", source.states.shape[1]), ("action", source.actions.shape[1])):
            expected = tokenizers.state_action.dim(kind)
            if found != expected and (kind == "action" or cfg.use_state):
                raise ConfigError(
                    f"dataset {root}: its {kind} ({source.feature_map[kind]!r}) has {found} dims, but the tokenizers' "
                    f"{kind} has {expected}; build the tokenizers on this dataset (rynn-train-tokenizers build) or refit "
                    f"their statistics on it (rynn-train-tokenizers refit), or map data.features.{kind} to another feature"
                )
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


def make_loader(dataset: Dataset, sampler: StepBatches, data: TrainingData, workers: int) -> DataLoader:
    """A DataLoader drawing `sampler`'s batches of `dataset` with `data`'s collator."""
    # Its own generator: creating a loader must not draw from the global RNG (that would break exact resume).
    gen = torch.Generator().manual_seed(sampler.seed)
    return DataLoader(dataset, batch_sampler=sampler, collate_fn=data.collate, num_workers=workers, generator=gen)


def to_device(batch: dict[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    """A collated batch on `device`."""
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}
