"""Build the decoder-only backbone: a Llama or Chameleon causal LM from config, or a local pretrained one.

The backbone is a plain Hugging Face causal LM. RynnModel calls its decoder (`get_decoder()`) for hidden states
and its output layer (`get_output_embeddings()`) only where a loss or a prediction needs logits.
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn
from transformers import (
    AutoConfig,
    AutoModelForCausalLM,
    ChameleonConfig,
    ChameleonForConditionalGeneration,
    LlamaConfig,
    PretrainedConfig,
    PreTrainedModel,
)

from rynn.model.config import BackboneConfig

# Chameleon models carry their own VQ-GAN; rynn tokenizes images itself, so a minimal one is built and dropped.
_TINY_CHAMELEON_VQ = dict(
    embed_dim=32, num_embeddings=4, latent_channels=32, base_channels=32, channel_multiplier=[1], num_res_blocks=1
)


def backbone_hf_config(cfg: BackboneConfig, vocab_size: int) -> PretrainedConfig:
    """The transformers config of a from-scratch backbone of the given vocabulary size."""
    common = dict(
        vocab_size=vocab_size,
        hidden_size=cfg.hidden_size,
        intermediate_size=cfg.intermediate_size,
        num_hidden_layers=cfg.num_layers,
        num_attention_heads=cfg.num_heads,
        num_key_value_heads=cfg.num_kv_heads or cfg.num_heads,
        max_position_embeddings=cfg.max_position_embeddings,
        rope_parameters={"rope_type": "default", "rope_theta": cfg.rope_theta},
        tie_word_embeddings=False,
        use_cache=False,
    )
    if cfg.kind == "llama":
        return LlamaConfig(**common)
    if cfg.kind == "chameleon":
        return ChameleonConfig(**common, vq_config=_TINY_CHAMELEON_VQ, vocabulary_map={})
    raise ValueError(f"backbone kind {cfg.kind!r} is not built from sizes; load it with load_pretrained_backbone")


def build_backbone(hf_config: PretrainedConfig, attn_implementation: str) -> PreTrainedModel:
    """A randomly initialised causal LM from a transformers config."""
    cls = _causal_lm_class(hf_config)
    build = cls.from_config if cls is AutoModelForCausalLM else cls._from_config
    model = build(hf_config, attn_implementation=attn_implementation)
    return _drop_builtin_vq(model)


def load_pretrained_backbone(path: str | Path, vocab_size: int, attn_implementation: str) -> PreTrainedModel:
    """Load a local causal LM folder (no hub access) and resize its vocabulary to `vocab_size`."""
    path = Path(path)
    if not (path / "config.json").is_file():
        raise FileNotFoundError(f"backbone.pretrained_path {path} is not a Hugging Face model folder (no config.json)")
    model = _causal_lm_class(load_backbone_config(path)).from_pretrained(
        path, local_files_only=True, attn_implementation=attn_implementation, dtype=torch.float32
    )
    resize_vocabulary(model, vocab_size)
    return _drop_builtin_vq(model)


def load_backbone_config(folder: str | Path) -> PretrainedConfig:
    """The transformers config saved beside a checkpoint (so a pretrained backbone rebuilds without its source)."""
    return AutoConfig.from_pretrained(folder, local_files_only=True)


@torch.no_grad()
def resize_vocabulary(model: PreTrainedModel, vocab_size: int) -> None:
    """Resize input embeddings and the output layer to `vocab_size`; new rows are the mean of the old rows."""
    old = model.get_input_embeddings().weight.shape[0]
    if old == vocab_size:
        return
    model.resize_token_embeddings(vocab_size, mean_resizing=False)
    if vocab_size > old:
        layers = [model.get_input_embeddings(), model.get_output_embeddings()]
        for layer in {id(m): m for m in layers if m is not None}.values():
            w = layer.weight  # (V, D)
            w[old:] = w[:old].mean(dim=0, keepdim=True)
            bias = getattr(layer, "bias", None)
            if bias is not None:
                bias[old:] = bias[:old].mean()
    model.config.vocab_size = vocab_size


def _causal_lm_class(hf_config: PretrainedConfig) -> type:
    """The causal-LM class of a config; Chameleon's is not registered with AutoModelForCausalLM."""
    if hf_config.model_type == "chameleon":
        return ChameleonForConditionalGeneration
    return AutoModelForCausalLM


def _drop_builtin_vq(model: PreTrainedModel) -> PreTrainedModel:
    """Remove a Chameleon backbone's VQ-GAN: images arrive as rynn VQ tokens, so it is dead weight."""
    decoder = model.get_decoder()
    if isinstance(getattr(decoder, "vqmodel", None), nn.Module):
        decoder.vqmodel = None
    return model
