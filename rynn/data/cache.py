"""Pretokenized cache: the VQ codes of every frame of every view, as uint16 memory maps, built once.

Folder: `codes_<view>.u16` (N, h, w) uint16, `index.npz` (episode_index, frame_index, episode_bounds) and
`meta.json` (written last: its presence marks a complete cache) with the tokenizer and dataset fingerprints.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from rynn.data.lerobot_io import LeRobotSource
from rynn.tokenizers.tokenizer_set import TokenizerSet

META_FILE = "meta.json"
INDEX_FILE = "index.npz"
CODE_DTYPE = np.uint16


class CacheMismatchError(ValueError):
    """The cache was built with other tokenizers (or from another dataset) than the ones given."""


def codes_file(view: str) -> str:
    return f"codes_{view}.u16"


class TokenCache:
    """Read side of a pretokenized cache; `open` checks it against the tokenizers (and dataset) in use."""

    def __init__(self, directory: str | Path):
        self.dir = Path(directory)
        meta_path = self.dir / META_FILE
        if not meta_path.is_file():
            raise FileNotFoundError(f"no complete token cache at {self.dir} ({META_FILE} missing); run rynn-tokenize")
        self.meta = json.loads(meta_path.read_text())
        self.views: tuple[str, ...] = tuple(self.meta["views"])
        self.grid: int = int(self.meta["grid"])
        self.num_frames: int = int(self.meta["num_frames"])
        index = np.load(self.dir / INDEX_FILE)
        self.episode_index = index["episode_index"]
        self.frame_index = index["frame_index"]
        self.episode_bounds = index["episode_bounds"]
        self._codes = self._open_maps()

    def _open_maps(self) -> dict[str, np.memmap]:
        shape = (self.num_frames, self.grid, self.grid)
        return {v: np.memmap(self.dir / codes_file(v), dtype=CODE_DTYPE, mode="r", shape=shape) for v in self.views}

    def __getstate__(self) -> dict:
        """Pickle without the memory maps (DataLoader workers reopen the files instead of copying them)."""
        state = dict(self.__dict__)
        state.pop("_codes")
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._codes = self._open_maps()

    @classmethod
    def open(cls, directory: str | Path, tokenizers: TokenizerSet | None = None,
             source: LeRobotSource | None = None) -> TokenCache:
        """Open a cache, refusing one built with different tokenizers or from a different dataset."""
        cache = cls(directory)
        if tokenizers is not None:
            cache.check_tokenizers(tokenizers.fingerprint())
        if source is not None:
            cache.check_dataset(source)
        return cache

    @property
    def fingerprint(self) -> str:
        return str(self.meta["tokenizer_fingerprint"])

    def check_tokenizers(self, fingerprint: str) -> None:
        if fingerprint != self.fingerprint:
            raise CacheMismatchError(
                f"token cache {self.dir} was built with tokenizers {self.fingerprint}, but the tokenizers in use "
                f"are {fingerprint}; rebuild it with rynn-tokenize --overwrite"
            )

    def check_dataset(self, source: LeRobotSource) -> None:
        if source.fingerprint() != self.meta["dataset_fingerprint"]:
            raise CacheMismatchError(
                f"token cache {self.dir} was built from dataset {self.meta['dataset_fingerprint']} "
                f"({self.meta['dataset']}), not from {source.root} ({source.fingerprint()})"
            )

    def codes(self, view: str, rows: np.ndarray | int) -> np.ndarray:
        """Local VQ codes (..., h, w) int64 of one view at global frame rows."""
        if view not in self._codes:
            raise KeyError(f"view {view!r} not in cache {self.dir}; cached views: {self.views}")
        return self._codes[view][rows].astype(np.int64)


def build_cache(source: LeRobotSource, tokenizers: TokenizerSet, out_dir: str | Path, batch_size: int = 64,
                overwrite: bool = False, progress: bool = True) -> TokenCache:
    """Encode every frame of every view of `source` once; reuse a matching cache, refuse a different one."""
    out = Path(out_dir)
    fingerprint = tokenizers.fingerprint()
    if (out / META_FILE).is_file() and not overwrite:
        cache = TokenCache.open(out, source=None)
        cache.check_tokenizers(fingerprint)
        cache.check_dataset(source)
        return cache
    out.mkdir(parents=True, exist_ok=True)
    (out / META_FILE).unlink(missing_ok=True)
    vq = tokenizers.vq
    grid, n = vq.config.grid, source.num_frames
    bar = tqdm(total=n * len(source.views), desc="tokenizing frames", unit="frame", disable=not progress)
    for view in source.views:
        mm = np.memmap(out / codes_file(view), dtype=CODE_DTYPE, mode="w+", shape=(n, grid, grid))
        for rows, frames in source.iter_frames(view, batch_size):
            with torch.inference_mode():
                mm[rows] = vq.encode(vq.resize(frames), batch_size=batch_size).numpy().astype(CODE_DTYPE)
            bar.update(len(rows))
        mm.flush()
        del mm
    bar.close()
    np.savez(out / INDEX_FILE, episode_index=source.episode_index, frame_index=source.frame_index,
             episode_bounds=source.episode_bounds)
    meta = {
        "tokenizer_fingerprint": fingerprint,
        "dataset_fingerprint": source.fingerprint(),
        "dataset": str(source.root),
        "views": list(source.views),
        "grid": grid,
        "num_frames": n,
        "codebook_size": vq.codebook_size,
    }
    (out / META_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    return TokenCache(out)
