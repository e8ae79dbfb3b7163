"""A RynnModel folder: everything needed to rebuild the model and its tokenizers, and nothing loaded by pickle.

    config.json            RynnConfig
    backbone/config.json   the backbone's transformers config (so a pretrained backbone rebuilds without its source)
    model.safetensors      all weights
    vocab.json             the shared Vocabulary
    tokenizers/            TokenizerSet.save
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import torch
from safetensors.torch import load_file, save_file

from rynn.config import save_json
from rynn.model.backbone import load_backbone_config
from rynn.model.config import RynnConfig

if TYPE_CHECKING:
    from rynn.model.rynn_model import RynnModel
    from rynn.tokenizers import TokenizerSet

CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"
BACKBONE_DIR = "backbone"
TOKENIZERS_DIR = "tokenizers"
VOCAB_FILE = "vocab.json"


class CheckpointMismatchError(ValueError):
    """A model folder's vocabulary, tokenizers and config disagree (files from different builds)."""


def save_pretrained(
    model: RynnModel, folder: str | Path, tokenizers: TokenizerSet | None = None, state_dict: dict | None = None
) -> Path:
    """Write the model folder. `state_dict` overrides model.state_dict() (e.g. one gathered from FSDP shards)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    save_json(model.config, folder / CONFIG_FILE)
    model.backbone.config.save_pretrained(folder / BACKBONE_DIR)
    state = state_dict if state_dict is not None else model.state_dict()
    # Contiguous, unshared copies: safetensors refuses tensors that share storage (tied embeddings).
    tensors = {k: v.detach().to("cpu").contiguous().clone() for k, v in state.items()}
    save_file(tensors, str(folder / WEIGHTS_FILE), metadata={"format": "pt"})
    if tokenizers is not None:
        _check_vocab_size(model.config, len(tokenizers.vocab), "the tokenizer set being saved")
        tokenizers.save(folder / TOKENIZERS_DIR)
        tokenizers.vocab.save(folder / VOCAB_FILE)
    return folder


def load_pretrained(
    folder: str | Path, map_location: str | torch.device = "cpu"
) -> tuple[RynnModel, TokenizerSet | None]:
    """Rebuild (model, tokenizers) from a folder; tokenizers is None for a folder saved without them."""
    from rynn.model.rynn_model import RynnModel

    folder = Path(folder)
    if not (folder / CONFIG_FILE).is_file() or not (folder / WEIGHTS_FILE).is_file():
        raise FileNotFoundError(f"{folder} is not a rynn model folder (needs {CONFIG_FILE} and {WEIGHTS_FILE})")
    config = RynnConfig.from_json(folder / CONFIG_FILE)
    tokenizers = load_verified_tokenizers(folder, config)
    model = RynnModel(config, hf_config=load_backbone_config(folder / BACKBONE_DIR))
    state = load_file(str(folder / WEIGHTS_FILE), device=str(map_location))
    missing, unexpected = model.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise CheckpointMismatchError(f"{folder / WEIGHTS_FILE}: missing keys {missing}, unexpected keys {unexpected}")
    return model, tokenizers


def load_verified_tokenizers(folder: Path, config: RynnConfig) -> TokenizerSet | None:
    """Load tokenizers/ and check them against vocab.json and the config; raise CheckpointMismatchError if not."""
    has_tok, has_vocab = (folder / TOKENIZERS_DIR).is_dir(), (folder / VOCAB_FILE).is_file()
    if not has_tok and not has_vocab:
        return None
    if has_tok != has_vocab:
        raise CheckpointMismatchError(f"{folder}: has {'tokenizers/' if has_tok else 'vocab.json'} but not the other")
    from rynn.tokenizers import TokenizerSet
    from rynn.tokenizers.vocab import Vocabulary

    saved = Vocabulary.load(folder / VOCAB_FILE)
    tokenizers = TokenizerSet.load(folder / TOKENIZERS_DIR)
    if tokenizers.vocab != saved:
        raise CheckpointMismatchError(
            f"{folder}: the tokenizers' vocabulary {tokenizers.vocab.sizes} does not match vocab.json {saved.sizes}"
        )
    _check_vocab_size(config, len(saved), f"{folder / VOCAB_FILE}")
    fp = tokenizers.fingerprint()
    if config.tokenizer_fingerprint and fp != config.tokenizer_fingerprint:
        raise CheckpointMismatchError(
            f"{folder}: tokenizers fingerprint {fp} differs from the one the model was trained with "
            f"({config.tokenizer_fingerprint})"
        )
    return tokenizers


def _check_vocab_size(config: RynnConfig, size: int, source: str) -> None:
    if size != config.vocab_size:
        raise CheckpointMismatchError(f"model vocab_size is {config.vocab_size} but {source} has {size} tokens")
