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
from transformers import PretrainedConfig

from rynn.config import save_json
from rynn.model.backbone import backbone_hf_config, load_backbone_config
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


class ModelFolderError(ValueError):
    """A model folder's file is missing, unreadable or malformed; the message names the file (and the field)."""


# The sizes a from-scratch backbone's transformers config must agree on with the one config.json's backbone
# section builds (rynn.model.backbone.backbone_hf_config).
_BACKBONE_SIZES = ("vocab_size", "hidden_size", "num_hidden_layers", "num_attention_heads", "num_key_value_heads",
                   "intermediate_size", "max_position_embeddings")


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
    """Rebuild (model, tokenizers) from a folder; tokenizers is None for a folder saved without them.
    Every file is checked first (`check_model_folder`), so a bad folder is one error naming the file."""
    from rynn.model.rynn_model import RynnModel

    folder = Path(folder)
    config, hf_config, tokenizers = check_model_folder(folder)
    model = RynnModel(config, hf_config=hf_config)
    state = load_file(str(folder / WEIGHTS_FILE), device=str(map_location))
    missing, unexpected = model.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise CheckpointMismatchError(f"{folder / WEIGHTS_FILE}: missing keys {missing}, unexpected keys {unexpected}")
    return model, tokenizers


def check_model_folder(folder: str | Path) -> tuple[RynnConfig, PretrainedConfig, TokenizerSet | None]:
    """Check a model folder without loading its weights: config.json (JSON and every field's type),
    backbone/config.json (and that it agrees with config.json), the safetensors header (readable, complete, and
    every tensor's shape the config implies) and the tokenizers. Returns (config, backbone config, tokenizers);
    raises ModelFolderError or CheckpointMismatchError naming the file and what is wrong."""
    from rynn.model.rynn_model import RynnModel

    folder = Path(folder)
    if not (folder / CONFIG_FILE).is_file() or not (folder / WEIGHTS_FILE).is_file():
        raise FileNotFoundError(f"{folder} is not a rynn model folder (needs {CONFIG_FILE} and {WEIGHTS_FILE})")
    config = _read_config(folder / CONFIG_FILE)
    hf_config = _read_backbone_config(folder / BACKBONE_DIR, config)
    shapes = _weight_shapes(folder / WEIGHTS_FILE)
    with torch.device("meta"):  # shapes only: no memory, no initialisation
        expected = {k: tuple(v.shape) for k, v in RynnModel(config, hf_config=hf_config).state_dict().items()}
    missing, unexpected = sorted(set(expected) - set(shapes)), sorted(set(shapes) - set(expected))
    if missing or unexpected:
        raise CheckpointMismatchError(f"{folder / WEIGHTS_FILE} does not hold the model {folder / CONFIG_FILE} "
                                      f"describes: missing tensors {missing[:5]}, unexpected tensors {unexpected[:5]}")
    wrong = [(k, expected[k], shapes[k]) for k in expected if expected[k] != shapes[k]]
    if wrong:
        k, want, got = wrong[0]
        raise CheckpointMismatchError(f"{folder / WEIGHTS_FILE}: tensor {k} has shape {list(got)} but "
                                      f"{folder / CONFIG_FILE} implies {list(want)} ({len(wrong)} tensors differ)")
    return config, hf_config, load_verified_tokenizers(folder, config)


def _read_json(path: Path) -> dict:
    import json

    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelFolderError(f"{path}: cannot be read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise ModelFolderError(f"{path}: invalid JSON at line {exc.lineno} column {exc.colno} ({exc.msg})") from None
    if not isinstance(data, dict):
        raise ModelFolderError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def _read_config(path: Path) -> RynnConfig:
    from rynn.config import ConfigError

    data = _read_json(path)
    try:
        return RynnConfig.from_dict(data)
    except ConfigError as exc:
        raise ModelFolderError(f"{path}: {exc}") from None


def _read_backbone_config(folder: Path, config: RynnConfig) -> PretrainedConfig:
    """backbone/config.json, which must agree with config.json's backbone section: one source of truth."""
    path = folder / "config.json"
    if not path.is_file():
        raise ModelFolderError(f"{path} is missing (save_pretrained writes the backbone's transformers config)")
    data = _read_json(path)
    try:
        hf_config = load_backbone_config(folder)
    except (ValueError, KeyError, TypeError) as exc:
        raise ModelFolderError(f"{path}: not a transformers config ({exc})") from None
    if data.get("vocab_size") != config.vocab_size:
        raise CheckpointMismatchError(f"{path} has vocab_size {data.get('vocab_size')} but config.json has "
                                      f"{config.vocab_size}")
    if config.backbone.kind != "pretrained":
        implied = backbone_hf_config(config.backbone, config.vocab_size)
        for key in _BACKBONE_SIZES:
            if data.get(key) != getattr(implied, key):
                raise CheckpointMismatchError(
                    f"{path} has {key} {data.get(key)} but config.json's backbone section implies "
                    f"{getattr(implied, key)}: the two must agree")
    return hf_config


def _weight_shapes(path: Path) -> dict[str, tuple[int, ...]]:
    """Every tensor's shape from the safetensors header; safetensors refuses a truncated or padded file."""
    from safetensors import SafetensorError, safe_open

    try:
        with safe_open(str(path), framework="pt") as f:
            return {k: tuple(f.get_slice(k).get_shape()) for k in f.keys()}
    except (SafetensorError, OSError) as exc:
        raise ModelFolderError(f"{path}: not a complete safetensors file ({exc})") from None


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
