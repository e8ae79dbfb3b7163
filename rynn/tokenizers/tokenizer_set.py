"""TokenizerSet: the image, text and state/action tokenizers plus the Vocabulary built from them, saved together.

Folder layout: `vq/`, `text/`, `state_action/`, `vocab.json`. Loading verifies the vocabulary against the
tokenizers; the fingerprint identifies a set (pretokenized caches and checkpoints record it).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from rynn.tokenizers.state_action import StateActionTokenizer
from rynn.tokenizers.text import TextTokenizer
from rynn.tokenizers.vocab import VOCAB_FILE, Vocabulary
from rynn.tokenizers.vq import VQTokenizer

VQ_DIR, TEXT_DIR, STATE_ACTION_DIR = "vq", "text", "state_action"


def vocabulary_for(vq: VQTokenizer, text: TextTokenizer, state_action: StateActionTokenizer) -> Vocabulary:
    """The Vocabulary whose ranges are sized by these tokenizers."""
    return Vocabulary(sizes=tokenizer_sizes(vq, text, state_action))


def tokenizer_sizes(vq: VQTokenizer, text: TextTokenizer, state_action: StateActionTokenizer) -> dict[str, int]:
    return {"text": len(text), "image": vq.codebook_size, "state": state_action.n_bins, "action": state_action.n_bins}


@dataclass
class TokenizerSet:
    """All tokenizers of a model and their shared Vocabulary."""

    vq: VQTokenizer
    text: TextTokenizer
    state_action: StateActionTokenizer
    vocab: Vocabulary

    @classmethod
    def build(cls, vq: VQTokenizer, text: TextTokenizer, state_action: StateActionTokenizer) -> TokenizerSet:
        """Assemble a set, deriving the Vocabulary from the tokenizers."""
        return cls(vq, text, state_action, vocabulary_for(vq, text, state_action))

    def __post_init__(self) -> None:
        self.vocab.verify(tokenizer_sizes(self.vq, self.text, self.state_action))

    def save(self, directory: str | Path) -> Path:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        self.vq.save(d / VQ_DIR)
        self.text.save(d / TEXT_DIR)
        self.state_action.save(d / STATE_ACTION_DIR)
        self.vocab.save(d / VOCAB_FILE)
        return d

    @classmethod
    def load(cls, directory: str | Path, device: str = "cpu") -> TokenizerSet:
        """Load a set; raises VocabularyMismatch when vocab.json does not match the tokenizer files."""
        d = Path(directory)
        if not d.is_dir():
            raise FileNotFoundError(f"tokenizer folder not found: {d}")
        vq = VQTokenizer.load(d / VQ_DIR, device=device)
        text = TextTokenizer.load(d / TEXT_DIR)
        sa = StateActionTokenizer.load(d / STATE_ACTION_DIR)
        vocab = Vocabulary.load(d / VOCAB_FILE)
        vocab.verify(tokenizer_sizes(vq, text, sa), source=f"tokenizer files in {d}")
        return cls(vq, text, sa, vocab)

    def fingerprint(self) -> str:
        """sha256 (hex, 16 chars) over the vocabulary, VQ config + weights, text model and state/action stats."""
        h = hashlib.sha256()
        h.update(json.dumps(self.vocab.to_dict(), sort_keys=True).encode())
        h.update(json.dumps(repr(self.vq.config)).encode())
        for name, tensor in sorted(self.vq.state_dict().items()):
            h.update(name.encode())
            h.update(tensor.detach().cpu().contiguous().numpy().tobytes())
        h.update(self.text.model_proto)
        h.update(json.dumps(self.state_action.stats_dict(), sort_keys=True).encode())
        return h.hexdigest()[:16]
