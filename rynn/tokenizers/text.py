"""Text tokenizer: sentencepiece BPE trained on the dataset's task strings (plus an optional corpus file).

sentencepiece's own bos/eos/pad are disabled: rynn's specials live in the Vocabulary. Local ids are
0..vocab_size-1 with `<unk>` among them.
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import sentencepiece as spm

from rynn.config import from_dict, to_dict

MODEL_FILE = "text.model"
CONFIG_FILE = "config.json"
BYTE_PIECES = 256  # sentencepiece byte_fallback adds one piece per byte value


class TextTooLongError(ValueError):
    """A text encodes to more tokens than the configured maximum."""


@dataclass
class TextConfig:
    """Sentencepiece BPE settings. `vocab_size` is a soft limit (small corpora give fewer pieces)."""

    vocab_size: int = 512
    max_tokens: int = 48
    byte_fallback: bool = True  # unseen characters become byte pieces instead of <unk>
    character_coverage: float = 1.0
    corpus_file: str | None = None  # optional extra text, one sentence a line
    model_file: str | None = None  # load this existing .model instead of training

    def __post_init__(self) -> None:
        if self.vocab_size < 8:
            raise ValueError(f"text vocab_size must be >= 8, got {self.vocab_size}")
        if self.max_tokens < 1:
            raise ValueError(f"text max_tokens must be >= 1, got {self.max_tokens}")


class TextTokenizer:
    """encode(text) -> local ids, decode(ids) -> text; `len(tok)` is the number of local ids."""

    def __init__(self, model_proto: bytes, config: TextConfig):
        self.config = config
        self.model_proto = model_proto
        self.sp = spm.SentencePieceProcessor(model_proto=model_proto)

    @classmethod
    def train(cls, texts: Iterable[str], config: TextConfig | None = None) -> TextTokenizer:
        """Train BPE on `texts` plus `config.corpus_file`, or load `config.model_file` when it is set."""
        config = config or TextConfig()
        if config.model_file:
            path = Path(config.model_file)
            if not path.is_file():
                raise FileNotFoundError(f"text model_file not found: {path}")
            return cls(path.read_bytes(), config)
        sentences = [t for t in texts if t and t.strip()]
        if config.corpus_file:
            corpus = Path(config.corpus_file)
            if not corpus.is_file():
                raise FileNotFoundError(f"text corpus_file not found: {corpus}")
            sentences += [line for line in corpus.read_text().splitlines() if line.strip()]
        if not sentences:
            raise ValueError("cannot train a text tokenizer on an empty corpus (no task strings found)")
        buf = io.BytesIO()
        # sentencepiece needs room for every character (and the 256 byte pieces); the size is a soft limit anyway.
        needed = len(set("".join(sentences)) | {"\u2581"}) + 1 + (BYTE_PIECES if config.byte_fallback else 0)
        spm.SentencePieceTrainer.train(  # the ids below are sentencepiece-local: -1 disables a piece
            sentence_iterator=iter(sentences),
            model_writer=buf,
            model_type="bpe",
            vocab_size=max(config.vocab_size, needed),
            hard_vocab_limit=False,
            byte_fallback=config.byte_fallback,
            character_coverage=config.character_coverage,
            bos_id=-1,  # token-id-ok: sentencepiece option, disables its bos
            eos_id=-1,  # token-id-ok: sentencepiece option, disables its eos
            pad_id=-1,  # token-id-ok: sentencepiece option, disables its pad
            minloglevel=2,
        )
        return cls(buf.getvalue(), config)

    def __getstate__(self) -> dict:
        """Pickle the model bytes only (the processor is rebuilt), e.g. into DataLoader workers."""
        return {"config": self.config, "model_proto": self.model_proto}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["model_proto"], state["config"])

    def __len__(self) -> int:
        return int(self.sp.get_piece_size())

    def encode(self, text: str, max_tokens: int | None = None) -> list[int]:
        """Local ids of `text`; raises TextTooLongError beyond `max_tokens` (default: the config's)."""
        if not isinstance(text, str):
            raise TypeError(f"expected text of type str, got {type(text).__name__}")
        ids = self.sp.encode(text)
        limit = self.config.max_tokens if max_tokens is None else max_tokens
        if len(ids) > limit:
            raise TextTooLongError(f"text encodes to {len(ids)} tokens, more than max_tokens={limit}: {text!r}")
        return ids

    def decode(self, ids: Iterable[int]) -> str:
        ids = [int(i) for i in ids]
        bad = [i for i in ids if not 0 <= i < len(self)]
        if bad:
            raise ValueError(f"text ids must lie in [0, {len(self)}), got {bad[:5]}")
        return self.sp.decode(ids)

    def save(self, directory: str | Path) -> None:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        (d / MODEL_FILE).write_bytes(self.model_proto)
        (d / CONFIG_FILE).write_text(json.dumps(to_dict(self.config), indent=2) + "\n")

    @classmethod
    def load(cls, directory: str | Path) -> TextTokenizer:
        d = Path(directory)
        for name in (MODEL_FILE, CONFIG_FILE):
            if not (d / name).is_file():
                raise FileNotFoundError(f"text tokenizer file missing: {d / name}")
        config = from_dict(TextConfig, json.loads((d / CONFIG_FILE).read_text()))
        return cls((d / MODEL_FILE).read_bytes(), config)
