"""Pretokenized cache: the VQ codes of every frame of every view, as uint16 memory maps, built once.

Folder: `codes_<view>.u16` (N, h, w) uint16, `index.npz` (episode_index, frame_index, episode_bounds) and
`meta.json` (written last: its presence marks a complete cache) with the tokenizer and dataset fingerprints and
the dataset feature each view was encoded from (`features`: a cache is only reused under the same feature mapping).

Augmentation that survives tokenisation: with `shifts=S` the cache also holds S shifted encodings of every frame,
`codes_<view>_shift<k>.u16` for k = 1..S. Variant k of an episode is the episode's frames shifted by one (dx, dy)
in [-shift_px, shift_px] px (edge pixels repeated, as in DrQ's random shift), drawn from (seed, k, episode), so
the frames of one sample (its history, a world-model pair) move together. Variant 0 is the frame itself.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from rynn.constants import image_key
from rynn.data.lerobot_io import LeRobotSource
from rynn.tokenizers.tokenizer_set import TokenizerSet

META_FILE = "meta.json"
INDEX_FILE = "index.npz"
CODE_DTYPE = np.uint16


class CacheMismatchError(ValueError):
    """The cache was built with other tokenizers (or from another dataset) than the ones given."""


def codes_file(view: str, variant: int = 0) -> str:
    return f"codes_{view}.u16" if variant == 0 else f"codes_{view}_shift{variant}.u16"


def episode_shift(seed: int, variant: int, episode: int, shift_px: int) -> tuple[int, int]:
    """The (dx, dy) pixel shift of one episode in cache variant `variant` (0: no shift)."""
    if variant == 0 or shift_px == 0:
        return 0, 0
    dx, dy = np.random.default_rng([seed, variant, episode]).integers(-shift_px, shift_px + 1, size=2)
    return int(dx), int(dy)


def shift_images(images: np.ndarray, dx: int, dy: int) -> np.ndarray:
    """uint8 images (B, H, W, 3) moved by dx px right and dy px down; the uncovered border repeats the edge."""
    if dx == 0 and dy == 0:
        return images
    p = max(abs(dx), abs(dy))
    padded = np.pad(images, ((0, 0), (p, p), (p, p), (0, 0)), mode="edge")  # (B, H+2p, W+2p, 3)
    h, w = images.shape[1:3]
    return padded[:, p - dy: p - dy + h, p - dx: p - dx + w]


class TokenCache:
    """Read side of a pretokenized cache; `open` checks it against the tokenizers (and dataset) in use."""

    def __init__(self, directory: str | Path):
        self.dir = Path(directory)
        meta_path = self.dir / META_FILE
        if not meta_path.is_file():
            raise FileNotFoundError(f"no complete token cache at {self.dir} ({META_FILE} missing); run rynn-pretokenize")
        self.meta = json.loads(meta_path.read_text())
        self.views: tuple[str, ...] = tuple(self.meta["views"])
        self.grid: int = int(self.meta["grid"])
        self.num_frames: int = int(self.meta["num_frames"])
        self.shifts: int = int(self.meta.get("shifts", 0))  # shifted variants beside the frames themselves
        index = np.load(self.dir / INDEX_FILE)
        self.episode_index = index["episode_index"]
        self.frame_index = index["frame_index"]
        self.episode_bounds = index["episode_bounds"]
        self._codes = self._open_maps()

    def _open_maps(self) -> dict[tuple[str, int], np.memmap]:
        shape = (self.num_frames, self.grid, self.grid)
        return {(v, k): np.memmap(self.dir / codes_file(v, k), dtype=CODE_DTYPE, mode="r", shape=shape)
                for v in self.views for k in range(self.shifts + 1)}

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
                f"are {fingerprint}; rebuild it with rynn-pretokenize --overwrite"
            )

    @property
    def features(self) -> dict[str, str]:
        """The dataset feature each cached view was encoded from (caches from before the mapping: rynn's names)."""
        return dict(self.meta.get("features") or {v: image_key(v) for v in self.views})

    def check_dataset(self, source: LeRobotSource) -> None:
        if source.fingerprint() != self.meta["dataset_fingerprint"]:
            raise CacheMismatchError(
                f"token cache {self.dir} was built from dataset {self.meta['dataset_fingerprint']} "
                f"({self.meta['dataset']}), not from {source.root} ({source.fingerprint()})"
            )
        cached, wanted = self.features, source.view_features()
        differ = {v: (cached[v], wanted[v]) for v in wanted if v in cached and cached[v] != wanted[v]}
        if differ:
            which = ", ".join(f"view {v!r} from {a!r}, not {b!r}" for v, (a, b) in differ.items())
            raise CacheMismatchError(
                f"token cache {self.dir} encoded {which} as the feature mapping now asks; rebuild it "
                "(rynn-pretokenize --overwrite) or use another cache folder"
            )

    def codes(self, view: str, rows: np.ndarray | int, variant: int = 0) -> np.ndarray:
        """Local VQ codes (..., h, w) int64 of one view at global frame rows (of shifted variant `variant`)."""
        if view not in self.views:
            raise KeyError(f"view {view!r} not in cache {self.dir}; cached views: {self.views}")
        if not 0 <= variant <= self.shifts:
            raise ValueError(f"cache {self.dir} holds shift variants 0..{self.shifts}, got variant {variant}")
        return self._codes[(view, variant)][rows].astype(np.int64)

    def check_shifts(self, shifts: int) -> None:
        if shifts != self.shifts:
            raise CacheMismatchError(f"token cache {self.dir} holds {self.shifts} shifted variants per frame, but "
                                     f"{shifts} were asked for; rebuild it with rynn-pretokenize --shifts {shifts} "
                                     "--overwrite")


def build_cache(source: LeRobotSource, tokenizers: TokenizerSet, out_dir: str | Path, batch_size: int = 64,
                overwrite: bool = False, progress: bool = True, shifts: int = 0, shift_px: int = 4,
                seed: int = 0) -> TokenCache:
    """Encode every frame of every view of `source` once (plus `shifts` shifted variants); reuse a matching
    cache, refuse a different one."""
    if shifts < 0 or shift_px < 0 or (shifts and not shift_px):
        raise ValueError(f"expected shifts >= 0 and shift_px >= 1 when shifting, got {shifts}, {shift_px}")
    out = Path(out_dir)
    fingerprint = tokenizers.fingerprint()
    if (out / META_FILE).is_file() and not overwrite:
        cache = TokenCache.open(out, source=None)
        cache.check_tokenizers(fingerprint)
        cache.check_dataset(source)
        cache.check_shifts(shifts)
        return cache
    out.mkdir(parents=True, exist_ok=True)
    (out / META_FILE).unlink(missing_ok=True)
    vq = tokenizers.vq
    grid, n = vq.config.grid, source.num_frames
    bar = tqdm(total=n * len(source.views) * (shifts + 1), desc="tokenizing frames", unit="frame",
               disable=not progress)
    episode_of_row = np.searchsorted(source.episode_bounds[:, 1], np.arange(n), side="right")  # (N,)
    for view in source.views:
        for variant in range(shifts + 1):
            mm = np.memmap(out / codes_file(view, variant), dtype=CODE_DTYPE, mode="w+", shape=(n, grid, grid))
            for rows, frames in source.iter_frames(view, batch_size):
                frames = np.array(vq.resize(frames))  # a copy: shifted in place below
                for ep in np.unique(episode_of_row[rows]):
                    sel = episode_of_row[rows] == ep
                    frames[sel] = shift_images(frames[sel], *episode_shift(seed, variant, int(ep), shift_px))
                with torch.inference_mode():
                    mm[rows] = vq.encode(frames, batch_size=batch_size).numpy().astype(CODE_DTYPE)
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
        "features": source.view_features(),
        "grid": grid,
        "num_frames": n,
        "codebook_size": vq.codebook_size,
        "shifts": shifts,
        "shift_px": shift_px if shifts else 0,
        "shift_seed": seed,
    }
    (out / META_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    return TokenCache(out)
