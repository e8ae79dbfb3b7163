"""Tiny random-init checkpoints for tests and benchmarks, built only through the public APIs (nothing downloaded).

`build_tiny_checkpoint(folder)` fits a TokenizerSet to synthetic-style data (the suite's instructions plus the
synthetic dataset's tasks, random states, actions in [-1, 1], an untrained VQ with a random codebook) and saves a
random-init RynnModel with it. Sizes are arguments so benchmarks can build the default-sized model.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from rynn.constants import ACTION_DIM, STATE_DIM, VIEWS
from rynn.data.synthetic import SYNTHETIC_TASKS
from rynn.model.config import BackboneConfig, ContinuousHeadConfig, ImageEmbedConfig, RynnConfig, ValueEmbedConfig
from rynn.model.image_embed import codebook_vectors, with_tokenizer_layout
from rynn.model.rynn_model import RynnModel
from rynn.tokenizers import (
    StateActionConfig, StateActionTokenizer, TextConfig, TextTokenizer, TokenizerSet, VQConfig, VQTokenizer,
)


@dataclass
class TinySpec:
    """Sizes of a tiny checkpoint."""

    image_size: int = 32
    factor: int = 8
    codebook_size: int = 64
    chunk_size: int = 3
    history: int = 2
    views: tuple[str, ...] = VIEWS
    hidden_size: int = 64
    num_layers: int = 2
    num_heads: int = 4
    intermediate_size: int = 128
    n_bins: int = 256
    head_hidden: int = 32
    backbone_kind: str = "llama"  # or "chameleon"
    attn_implementation: str = "sdpa"  # or "eager"
    seed: int = 0
    image_embed: tuple[str, ...] = ()  # any of "codebook", "pos2d" (rynn/model/image_embed.py)
    value_embed: bool = False  # state and action bins embed their value (rynn/model/value_embed.py)
    state_dim: int = STATE_DIM  # larger for the diagnostic object state (rynn.sim.spec.object_state_dim)
    extra_texts: tuple[str, ...] = field(default_factory=tuple)


def suite_instructions() -> list[str]:
    """Every instruction of every suite (so the text tokenizer encodes them compactly)."""
    from rynn.sim.spec import list_suites, load_suite

    return [task.instruction for name in list_suites() for task in load_suite(name).tasks]


def tiny_tokenizers(spec: TinySpec) -> TokenizerSet:
    """A TokenizerSet fitted to synthetic-style data: BPE on task strings, stats of random data, random-codebook VQ."""
    torch.manual_seed(spec.seed)
    rng = np.random.default_rng(spec.seed)
    channels = (8,) * (int(np.log2(spec.factor)) + 1)
    vq = VQTokenizer(VQConfig(image_size=spec.image_size, factor=spec.factor, codebook_size=spec.codebook_size,
                              code_dim=8, channels=channels, kmeans_init=False)).eval()
    texts = list(SYNTHETIC_TASKS) + suite_instructions() + list(spec.extra_texts)
    text = TextTokenizer.train(texts, TextConfig(vocab_size=300, max_tokens=48))
    states = rng.normal(0.0, 0.3, size=(256, spec.state_dim))
    actions = rng.uniform(-1.0, 1.0, size=(256, ACTION_DIM))
    sa = StateActionTokenizer.fit(states, actions, StateActionConfig(n_bins=spec.n_bins))
    return TokenizerSet.build(vq, text, sa)


def tiny_config(spec: TinySpec, tokenizers: TokenizerSet) -> RynnConfig:
    """The RynnConfig of a tiny model over `tokenizers`' vocabulary."""
    config = RynnConfig(
        chunk_size=spec.chunk_size,
        history=spec.history,
        views=spec.views,
        backbone=BackboneConfig(kind=spec.backbone_kind, hidden_size=spec.hidden_size, num_layers=spec.num_layers,
                                num_heads=spec.num_heads, intermediate_size=spec.intermediate_size,
                                attn_implementation=spec.attn_implementation),
        head=ContinuousHeadConfig(hidden_size=spec.head_hidden, num_layers=1, num_heads=4),
        image_embed=ImageEmbedConfig(codebook="codebook" in spec.image_embed, pos2d="pos2d" in spec.image_embed),
        value_embed=ValueEmbedConfig(enabled=spec.value_embed),
    ).with_vocab(len(tokenizers.vocab), tokenizers.fingerprint())
    return with_tokenizer_layout(config, tokenizers).with_layout(True, 48, spec.image_size)


def build_tiny_checkpoint(folder: str | Path, spec: TinySpec | None = None) -> Path:
    """Write a random-init RynnModel folder (config, weights, tokenizers, vocab) to `folder`; returns it."""
    spec = spec or TinySpec()
    tokenizers = tiny_tokenizers(spec)
    torch.manual_seed(spec.seed)
    model = RynnModel(tiny_config(spec, tokenizers))
    model.set_codebook(codebook_vectors(tokenizers.vq))
    return model.save_pretrained(folder, tokenizers)


def fake_observation(spec: TinySpec, image_size: int = 64, seed: int = 0, task: str | None = None) -> dict:
    """A suite-style observation dict (views at `image_size`, state, task) with random content."""
    rng = np.random.default_rng(seed)
    obs = {v: rng.integers(0, 256, size=(image_size, image_size, 3), dtype=np.uint8) for v in spec.views}
    obs["state"] = rng.normal(0.0, 0.3, size=spec.state_dim).astype(np.float32)
    obs["task"] = task or SYNTHETIC_TASKS[0]
    return obs


@contextmanager
def torch_threads(n: int = 1) -> Iterator[None]:
    """Run with `n` intra-op threads, then restore: tiny models on a busy CPU are many times faster on one thread."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def add_benchmark_args(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Model-size and runtime flags shared by the benchmarks (defaults: the tiny recipe's backbone)."""
    parser.add_argument("--hidden", type=int, default=256)
    parser.add_argument("--layers", type=int, default=4)
    parser.add_argument("--heads", type=int, default=4)
    parser.add_argument("--image-size", type=int, default=64, help="VQ image size (factor 8: (size/8)^2 codes a view)")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads on CPU")
    parser.add_argument("--device", default=None, help="default: cuda if available, else cpu")
    return parser


def benchmark_spec(args: argparse.Namespace, **overrides) -> TinySpec:
    """The TinySpec of a benchmark's flags (the recipe's MLP ratio, a 512-code VQ, a 128-wide action head)."""
    return TinySpec(image_size=args.image_size, hidden_size=args.hidden, num_layers=args.layers,
                    num_heads=args.heads, intermediate_size=int(args.hidden * 2.6875), head_hidden=128,
                    codebook_size=512, **overrides)
