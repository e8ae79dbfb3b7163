"""Mixed VLA / world-model dataset over a pretokenized cache, the batch collator, and a seeded episode split."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from rynn.constants import (
    ACTION_MASK, ACTIONS, IGNORE_INDEX, INPUT_IDS, KIND, KIND_VLA, KIND_WM, LABELS, SEG_PAD, SEGMENT_IDS,
)
from rynn.data.cache import TokenCache
from rynn.data.lerobot_io import LeRobotSource
from rynn.data.samples import Sample, SampleBuilder, chunk_indices, history_indices

def split_episodes(num_episodes: int, val_fraction: float, seed: int) -> tuple[list[int], list[int]]:
    """Seeded train/val split of episode positions 0..num_episodes-1 (disjoint, sorted, val non-empty if asked)."""
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    if num_episodes < 1:
        raise ValueError(f"need at least one episode, got {num_episodes}")
    perm = np.random.default_rng(seed).permutation(num_episodes)
    n_val = int(round(num_episodes * val_fraction))
    if val_fraction > 0 and num_episodes > 1:
        n_val = min(max(n_val, 1), num_episodes - 1)
    return sorted(perm[n_val:].tolist()), sorted(perm[:n_val].tolist())


@dataclass
class Collator:
    """Pads samples to the longest (right padding) and stacks them into the batch dict of CONTRACTS.md."""

    pad_id: int
    pad_to_multiple_of: int = 1

    def __call__(self, samples: Sequence[Sample]) -> dict[str, torch.Tensor]:
        if not samples:
            raise ValueError("cannot collate an empty list of samples")
        longest = max(len(s.input_ids) for s in samples)
        t = -(-longest // self.pad_to_multiple_of) * self.pad_to_multiple_of
        b = len(samples)
        ids = torch.full((b, t), self.pad_id, dtype=torch.long)
        labels = torch.full((b, t), IGNORE_INDEX, dtype=torch.long)
        segs = torch.full((b, t), SEG_PAD, dtype=torch.long)
        for i, s in enumerate(samples):
            n = len(s.input_ids)
            ids[i, :n] = torch.from_numpy(s.input_ids)
            labels[i, :n] = torch.from_numpy(s.labels)
            segs[i, :n] = torch.from_numpy(s.segment_ids)
        return {
            INPUT_IDS: ids,
            LABELS: labels,
            SEGMENT_IDS: segs,
            KIND: torch.tensor([s.kind for s in samples], dtype=torch.long),
            ACTIONS: torch.from_numpy(np.stack([s.actions for s in samples])).float(),  # (B, K, A)
            ACTION_MASK: torch.from_numpy(np.stack([s.action_mask for s in samples])),  # (B, K)
        }


class MixedDataset(torch.utils.data.Dataset):
    """VLA and world-model samples of the given episodes, mixed at `wm_ratio`.

    Every frame of the selected episodes is a VLA item (items 0..N-1), so that each frame, the rare close and
    release frames included, teaches the policy once per epoch, as RynnVLA-002's data builder makes both
    samples from every frame. World-model items (N..N+M-1) are added on top, M = N * wm_ratio / (1 - wm_ratio),
    so that a uniformly drawn item is a world-model sample with probability `wm_ratio`; at M <= N their anchor
    frames are a subset drawn from `seed`, and wm_ratio 1 gives world-model items only. A world-model item
    anchored at an episode's last frame uses the frame before it (t+1 must exist).

    `augment`: every item also comes in each of the cache's shifted variants (rynn/data/cache.py), so an epoch
    sees every frame once as it was recorded and once per shift.
    """

    def __init__(self, source: LeRobotSource, cache: TokenCache, builder: SampleBuilder,
                 episodes: Sequence[int] | None = None, wm_ratio: float = 0.5, seed: int = 0,
                 augment: bool = False):
        if not 0.0 <= wm_ratio <= 1.0:
            raise ValueError(f"wm_ratio must be in [0, 1], got {wm_ratio}")
        if augment and cache.shifts == 0:
            raise ValueError(f"augment=True needs a token cache with shifted variants, but {cache.dir} has none "
                             "(build it with rynn-pretokenize --shifts N, or data.shifts in the recipe)")
        cache.check_tokenizers(builder.tokenizer_fingerprint)
        cache.check_dataset(source)
        missing = [v for v in builder.config.views if v not in cache.views]
        if missing:
            raise KeyError(f"views {missing} are not in the token cache {cache.dir} (has {cache.views})")
        # Keep plain arrays, not the LeRobotDataset, so that the dataset pickles cheaply into DataLoader workers.
        self.cache, self.builder = cache, builder
        self.states, self.actions = source.states, source.actions  # (N, S), (N, A)
        self.task_strings, self.task_index = source.task_strings, source.task_index
        episodes = list(range(source.num_episodes)) if episodes is None else list(episodes)
        self.episodes = episodes
        rows = source.rows_of_episodes(episodes)  # (N,) anchor frames
        ep_of_row = np.searchsorted(source.episode_bounds[:, 1], rows, side="right")  # episode position
        start, stop = source.episode_bounds[ep_of_row, 0], source.episode_bounds[ep_of_row, 1]
        wm_rows = np.flatnonzero((stop - start) > 1)  # one-frame episodes have no next frame
        n_vla = 0 if wm_ratio == 1.0 else len(rows)
        n_wm = len(wm_rows) if wm_ratio == 1.0 else int(round(len(rows) * wm_ratio / (1.0 - wm_ratio)))
        n_wm = n_wm if len(wm_rows) else 0
        order = np.arange(len(wm_rows)) if n_wm >= len(wm_rows) else np.random.default_rng(seed).permutation(
            len(wm_rows))
        item_rows = np.concatenate([np.arange(n_vla), wm_rows[np.resize(order, n_wm)]]).astype(np.int64)  # (items,)
        variants = cache.shifts + 1 if augment else 1
        item_rows = np.tile(item_rows, variants)
        self.variant = np.repeat(np.arange(variants), len(item_rows) // variants)  # (items,) cache variant
        self.rows, self.ep_start, self.ep_stop = rows[item_rows], start[item_rows], stop[item_rows]
        self.is_wm = np.tile(np.arange(len(item_rows) // variants) >= n_vla, variants)  # (items,)

    def __len__(self) -> int:
        return int(len(self.rows))

    def __getitem__(self, i: int) -> Sample:
        t, start, stop = int(self.rows[i]), int(self.ep_start[i]), int(self.ep_stop[i])
        k = int(self.variant[i])
        text = self.task_strings[int(self.task_index[t])]
        if self.is_wm[i]:
            t = min(t, stop - 2)
            return self.builder.world_model(
                text, self._frame(t, k), self.actions[t], self._frame(t + 1, k)
            )
        cfg = self.builder.config
        hist = history_indices(t, start, cfg.history)
        images = {v: self.cache.codes(v, hist, k) for v in cfg.views}  # {view: (M, h, w)}
        idx, valid = chunk_indices(t, stop, cfg.chunk)
        state = self.states[t] if cfg.use_state else None
        return self.builder.vla(text, state, images, self.actions[idx], valid)

    def kinds(self) -> np.ndarray:
        """Kind (KIND_VLA / KIND_WM) of every item."""
        return np.where(self.is_wm, KIND_WM, KIND_VLA)

    def _frame(self, row: int, variant: int = 0) -> dict[str, np.ndarray]:
        return {v: self.cache.codes(v, row, variant) for v in self.builder.config.views}
