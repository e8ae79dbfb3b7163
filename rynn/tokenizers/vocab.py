"""The shared Vocabulary: the single owner of every token id range in rynn.

Layout: `[specials | text | image | state | action]`. Each range's size comes from its tokenizer; the Vocabulary
maps a modality's local ids (0..size-1) to global ids and back. No other file holds a literal token id.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

# Names of the special tokens, in id order. Only their names are public; ids come from `Vocabulary.special`.
SPECIALS = ("pad", "bos", "eos", "sep", "boi", "eoi", "boa", "eoa", "bos_state", "eos_state", "vla", "wm")
MODALITIES = ("text", "image", "state", "action")
VOCAB_FILE = "vocab.json"

IdArray = torch.Tensor | np.ndarray | list[int] | int


class VocabularyMismatch(ValueError):
    """A tokenizer's size does not match the saved vocabulary (the files come from different builds)."""


@dataclass(frozen=True)
class Vocabulary:
    """Id ranges of all modalities. Build it from the tokenizers' sizes: `Vocabulary(sizes={"text": 300, ...})`."""

    sizes: dict[str, int]
    specials: tuple[str, ...] = SPECIALS
    _starts: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if tuple(sorted(self.sizes)) != tuple(sorted(MODALITIES)):
            raise ValueError(f"vocabulary sizes must name exactly {MODALITIES}, got {sorted(self.sizes)}")
        for name, size in self.sizes.items():
            if not isinstance(size, int) or size <= 0:
                raise ValueError(f"vocabulary size of {name!r} must be a positive int, got {size!r}")
        missing = [s for s in SPECIALS if s not in self.specials]
        if missing or len(set(self.specials)) != len(self.specials):
            raise ValueError(f"specials must be unique and include {SPECIALS}; missing {missing}: {self.specials}")
        starts, offset = {}, len(self.specials)
        for name in MODALITIES:
            starts[name] = offset
            offset += self.sizes[name]
        object.__setattr__(self, "sizes", dict(self.sizes))
        object.__setattr__(self, "_starts", starts)

    def __len__(self) -> int:
        return len(self.specials) + sum(self.sizes.values())

    def special(self, name: str) -> int:
        """Global id of a special token, e.g. `vocab.special("boa")`."""
        try:
            return self.specials.index(name)
        except ValueError:
            raise KeyError(f"unknown special token {name!r}; known: {self.specials}") from None

    def special_ids(self) -> dict[str, int]:
        """All special tokens as {name: global id}."""
        return {name: i for i, name in enumerate(self.specials)}

    def range(self, modality: str) -> tuple[int, int]:
        """Global id range [start, stop) of a modality in text|image|state|action."""
        self._check_modality(modality)
        start = self._starts[modality]
        return start, start + self.sizes[modality]

    def to_global(self, modality: str, local_ids: IdArray) -> IdArray:
        """Map a modality's local ids (0..size-1) to global ids; out-of-range ids raise ValueError."""
        start, stop = self.range(modality)
        self._check_bounds(modality, local_ids, 0, stop - start, "local")
        return _add(local_ids, start)

    def to_local(self, modality: str, global_ids: IdArray) -> IdArray:
        """Map global ids of a modality back to its local ids; ids of another range raise ValueError."""
        start, stop = self.range(modality)
        self._check_bounds(modality, global_ids, start, stop, "global")
        return _add(global_ids, -start)

    def is_modality(self, modality: str, global_ids: torch.Tensor) -> torch.Tensor:
        """Bool tensor: which of `global_ids` fall in the range of `modality`."""
        start, stop = self.range(modality)
        return (global_ids >= start) & (global_ids < stop)

    def to_dict(self) -> dict:
        """JSON form: the specials in order, each modality's size, and its range (for humans)."""
        return {
            "specials": list(self.specials),
            "sizes": {m: self.sizes[m] for m in MODALITIES},
            "ranges": {m: list(self.range(m)) for m in MODALITIES},
            "size": len(self),
        }

    @classmethod
    def from_dict(cls, data: dict) -> Vocabulary:
        """Inverse of `to_dict` (the derived ranges are checked, not trusted)."""
        vocab = cls(sizes={k: int(v) for k, v in data["sizes"].items()}, specials=tuple(data["specials"]))
        if "ranges" in data and {m: list(vocab.range(m)) for m in MODALITIES} != data["ranges"]:
            raise VocabularyMismatch(f"vocab ranges {data['ranges']} disagree with the sizes {data['sizes']}")
        return vocab

    def save(self, path: str | Path) -> Path:
        """Write vocab.json to `path` (a folder or a .json file); returns the file written."""
        path = Path(path)
        if path.suffix != ".json":
            path.mkdir(parents=True, exist_ok=True)
            path = path / VOCAB_FILE
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> Vocabulary:
        """Read a vocab.json (or the one inside folder `path`)."""
        path = Path(path)
        if path.is_dir():
            path = path / VOCAB_FILE
        if not path.is_file():
            raise FileNotFoundError(f"vocabulary file not found: {path}")
        return cls.from_dict(json.loads(path.read_text()))

    def verify(self, sizes: dict[str, int], source: str = "tokenizers") -> None:
        """Raise VocabularyMismatch naming each modality whose size differs from `sizes` (the tokenizers')."""
        bad = [f"{m}: vocab has {self.sizes.get(m)}, {source} have {n}" for m, n in sizes.items() if self.sizes.get(m) != n]
        if bad:
            raise VocabularyMismatch(f"vocabulary does not match the {source} (" + "; ".join(bad) + ")")

    def _check_modality(self, modality: str) -> None:
        if modality not in self.sizes:
            raise KeyError(f"unknown modality {modality!r}; expected one of {MODALITIES}")

    @staticmethod
    def _check_bounds(modality: str, ids: IdArray, lo: int, hi: int, kind: str) -> None:
        arr = ids if isinstance(ids, (torch.Tensor, np.ndarray)) else np.asarray(ids)
        if (arr.numel() if isinstance(arr, torch.Tensor) else arr.size) == 0:
            return
        mn, mx = int(arr.min()), int(arr.max())
        if mn < lo or mx >= hi:
            raise ValueError(f"{kind} {modality} ids must lie in [{lo}, {hi}), got values in [{mn}, {mx}]")


def _add(ids: IdArray, offset: int) -> IdArray:
    """ids + offset, keeping the container type (tensor, array, list or int)."""
    if isinstance(ids, (torch.Tensor, np.ndarray)):
        return ids + offset
    if isinstance(ids, list):
        return [int(i) + offset for i in ids]
    return int(ids) + offset
