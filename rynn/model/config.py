"""RynnConfig: the validated, serialisable description of a RynnModel (backbone, heads, losses, sample layout)."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rynn.config import ConfigError, from_dict, to_dict
from rynn.constants import ACTION_DIM, VIEWS

BACKBONE_KINDS = ("llama", "chameleon", "pretrained")
# Attention kernels that honour the action-attention rule: sdpa and eager take a float additive 4-D mask,
# flex_attention a BlockMask built from the segment ids (no T x T tensor; meant for GPUs). flash-attention takes
# only padding masks, so it would silently drop the action-attention rule.
ATTN_IMPLEMENTATIONS = ("sdpa", "eager", "flex_attention")


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise ConfigError(msg)


@dataclass
class BackboneConfig:
    """The decoder-only transformer.

    kind: `llama` (built from the sizes below, random init), `chameleon` (same, Chameleon blocks with qk-norm),
    or `pretrained` (a local Hugging Face causal-LM folder at `pretrained_path`; the sizes below are ignored and
    its embeddings and output layer are resized to the shared vocabulary).
    """

    kind: str = "llama"
    hidden_size: int = 256
    num_layers: int = 4
    num_heads: int = 4
    num_kv_heads: int | None = None  # None: same as num_heads (no grouped-query attention)
    intermediate_size: int = 688
    max_position_embeddings: int = 2048
    rope_theta: float = 10000.0
    attn_implementation: str = "sdpa"
    pretrained_path: str | None = None
    gradient_checkpointing: bool = False

    def __post_init__(self) -> None:
        _check(self.kind in BACKBONE_KINDS, f"backbone.kind must be one of {BACKBONE_KINDS}, got {self.kind!r}")
        _check(
            self.attn_implementation in ATTN_IMPLEMENTATIONS,
            f"backbone.attn_implementation must be one of {ATTN_IMPLEMENTATIONS}, got {self.attn_implementation!r}",
        )
        if self.kind == "pretrained":
            _check(bool(self.pretrained_path), "backbone.kind 'pretrained' needs backbone.pretrained_path (a folder)")
            return
        for name in ("hidden_size", "num_layers", "num_heads", "intermediate_size", "max_position_embeddings"):
            _check(getattr(self, name) > 0, f"backbone.{name} must be > 0, got {getattr(self, name)}")
        _check(
            self.hidden_size % self.num_heads == 0,
            f"backbone.hidden_size ({self.hidden_size}) must be divisible by num_heads ({self.num_heads})",
        )
        kv = self.num_kv_heads or self.num_heads
        _check(self.num_heads % kv == 0, f"backbone.num_heads ({self.num_heads}) not divisible by num_kv_heads ({kv})")


@dataclass
class ContinuousHeadConfig:
    """The continuous action head: K x action_dim queries, a small bidirectional transformer, an MLP per step."""

    enabled: bool = True
    hidden_size: int = 128
    num_layers: int = 2
    num_heads: int = 4
    mlp_ratio: int = 4
    dropout: float = 0.0
    # Action dimensions the head classifies into n_bins uniform bins of [-1, 1] (cross-entropy, the argmax bin's
    # centre at inference) instead of regressing them (L1), as the discrete head does: z, the descent and the
    # lift, which an L1 head follows less closely (docs/RESULTS.md sections 19-20). Their CE joins the head's L1
    # with weight bin_weight (the main loss's ratio of action CE to alpha * L1 is 1 : 10).
    binned_dims: tuple[int, ...] = ()
    n_bins: int = 256
    bin_weight: float = 0.1

    def __post_init__(self) -> None:
        self.binned_dims = tuple(int(d) for d in self.binned_dims)
        _check(len(set(self.binned_dims)) == len(self.binned_dims) and all(d >= 0 for d in self.binned_dims),
               f"head.binned_dims must be distinct action dimensions >= 0, got {self.binned_dims}")
        _check(self.n_bins >= 2 and self.bin_weight >= 0,
               f"head.n_bins must be >= 2 and head.bin_weight >= 0, got {self.n_bins}, {self.bin_weight}")
        for name in ("hidden_size", "num_layers", "num_heads", "mlp_ratio"):
            _check(getattr(self, name) > 0, f"head.{name} must be > 0, got {getattr(self, name)}")
        _check(
            self.hidden_size % self.num_heads == 0,
            f"head.hidden_size ({self.hidden_size}) must be divisible by head.num_heads ({self.num_heads})",
        )
        _check(0.0 <= self.dropout < 1.0, f"head.dropout must be in [0, 1), got {self.dropout}")


@dataclass
class LossConfig:
    """Weights of the unified loss L = CE_action + w_img * CE_image + alpha * L1 + z_loss * mean(logsumexp^2)."""

    w_action: float = 1.0
    w_img: float = 1.0
    alpha: float = 10.0
    z_loss: float = 0.0

    def __post_init__(self) -> None:
        for name in ("w_action", "w_img", "alpha", "z_loss"):
            _check(getattr(self, name) >= 0, f"loss.{name} must be >= 0, got {getattr(self, name)}")


@dataclass
class ImageEmbedConfig:
    """What image tokens' input embeddings hold besides their token embedding (rynn/model/image_embed.py).

    codebook: a learned projection of the frozen VQ codebook vector of the code; pos2d: row and column
    embeddings of the code's place in the grid. The remaining fields are filled from the tokenizer set when a
    run is set up (`with_image_layout`): the VQ code size and grid, the image id range and the boi id.
    """

    codebook: bool = False
    pos2d: bool = False
    code_dim: int = 0
    grid: int = 0
    image_range: tuple[int, int] = (0, 0)
    boi_id: int | None = None

    def __post_init__(self) -> None:
        self.image_range = tuple(self.image_range)
        _check(len(self.image_range) == 2, f"image_embed.image_range must be (start, stop), got {self.image_range}")

    @property
    def enabled(self) -> bool:
        return self.codebook or self.pos2d

    def check_filled(self) -> None:
        """A model with image terms needs the tokenizer layout (filled at set-up)."""
        start, stop = self.image_range
        _check(not self.enabled or (stop > start and self.boi_id is not None and self.grid > 0
                                    and (self.code_dim > 0 or not self.codebook)),
               f"image_embed is enabled but its tokenizer layout is not filled in: {self}")


@dataclass
class ValueEmbedConfig:
    """Whether state and action bin tokens also embed the value their bin stands for (rynn/model/value_embed.py).

    A bin token's plain embedding is a random vector of an arbitrary id, so neighbouring bins start unrelated and
    a bin the demos rarely visit stays untrained: the policy must see every value to learn it. With `enabled`,
    the embedding also holds a learned projection of Fourier features of the bin centre, smooth in the value.
    The id ranges are filled from the vocabulary when a run is set up (`with_value_layout`).
    """

    enabled: bool = False
    frequencies: int = 8  # sin / cos of k * pi * value for k = 1..frequencies, beside the value itself
    state_range: tuple[int, int] = (0, 0)
    action_range: tuple[int, int] = (0, 0)

    def __post_init__(self) -> None:
        self.state_range, self.action_range = tuple(self.state_range), tuple(self.action_range)
        _check(self.frequencies >= 0, f"value_embed.frequencies must be >= 0, got {self.frequencies}")

    def check_filled(self) -> None:
        """An enabled value embedding needs the vocabulary's state and action ranges (filled at set-up)."""
        ranges = (self.state_range, self.action_range)
        _check(not self.enabled or all(len(r) == 2 and r[1] > r[0] for r in ranges),
               f"value_embed is enabled but its vocabulary ranges are not filled in: {self}")


@dataclass
class LayoutConfig:
    """What a model reads besides the history, views and chunk at RynnConfig's top level: whether the state is in
    the prompt, the instruction's token budget, and the render size of each view. Filled when a run is set up
    (`RynnConfig.with_layout`), so that a model folder says how to feed it (rynn.loading.load_for_inference)."""

    use_state: bool = True
    max_text_tokens: int = 48
    image_size: dict[str, int] = field(default_factory=dict)  # view -> side in px of the frames it was trained on

    def __post_init__(self) -> None:
        _check(self.max_text_tokens > 0, f"layout.max_text_tokens must be > 0, got {self.max_text_tokens}")
        bad = {v: s for v, s in self.image_size.items() if not (isinstance(s, int) and s > 0)}
        _check(not bad, f"layout.image_size must map each view to a size in px > 0, got {bad}")

    @property
    def render_size(self) -> int:
        """The side (px) the env renders at for this model: one VQ encodes every view, so they share it."""
        return next(iter(self.image_size.values()))


@dataclass
class RynnConfig:
    """Everything needed to rebuild a RynnModel; saved as config.json beside model.safetensors.

    vocab_size is taken from the Vocabulary (0 in a recipe means "fill in from the tokenizer set").
    chunk_size (K), history (M) and views also fix the sample layout the data pipeline builds.
    action_attention: RynnVLA-002's action-attention rule (action step j blind to steps < j of its chunk); False is
    the paper's ablation (plain causal attention), which also rules out parallel discrete decoding.
    """

    vocab_size: int = 0
    chunk_size: int = 5
    action_dim: int = ACTION_DIM
    history: int = 2
    views: tuple[str, ...] = VIEWS
    action_attention: bool = True
    backbone: BackboneConfig = field(default_factory=BackboneConfig)
    head: ContinuousHeadConfig = field(default_factory=ContinuousHeadConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    image_embed: ImageEmbedConfig = field(default_factory=ImageEmbedConfig)
    value_embed: ValueEmbedConfig = field(default_factory=ValueEmbedConfig)
    tokenizer_fingerprint: str = ""  # TokenizerSet.fingerprint() of the tokenizers this model was built for
    layout: LayoutConfig | None = None  # filled at set-up; None in a recipe and in folders of older rynn versions

    def __post_init__(self) -> None:
        _check(self.vocab_size >= 0, f"vocab_size must be >= 0, got {self.vocab_size}")
        _check(self.chunk_size > 0, f"chunk_size (K) must be > 0, got {self.chunk_size}")
        _check(self.action_dim > 0, f"action_dim must be > 0, got {self.action_dim}")
        _check(self.history > 0, f"history must be > 0, got {self.history}")
        self.views = tuple(self.views)
        _check(len(self.views) > 0, "views must name at least one camera view")
        _check(len(set(self.views)) == len(self.views), f"views must be distinct, got {self.views}")
        if self.layout is not None and self.layout.image_size:
            _check(set(self.layout.image_size) == set(self.views),
                   f"layout.image_size must name exactly the views {list(self.views)}, got {self.layout.image_size}")

    def with_vocab(self, vocab_size: int, fingerprint: str = "") -> RynnConfig:
        """A copy with the vocabulary size (and tokenizer fingerprint) filled in."""
        return dataclasses.replace(self, vocab_size=vocab_size, tokenizer_fingerprint=fingerprint)

    def with_layout(self, use_state: bool, max_text_tokens: int, image_size: int) -> RynnConfig:
        """A copy that records the sample layout it is trained on; `image_size`: the VQ's side in px (every view)."""
        layout = LayoutConfig(use_state, max_text_tokens, {v: int(image_size) for v in self.views})
        return dataclasses.replace(self, layout=layout)

    def with_image_layout(self, code_dim: int, grid: int, image_range: tuple[int, int], boi_id: int) -> RynnConfig:
        """A copy whose image_embed knows the tokenizers' code size, grid, image id range and boi id."""
        emb = dataclasses.replace(self.image_embed, code_dim=code_dim, grid=grid, image_range=tuple(image_range),
                                  boi_id=boi_id)
        return dataclasses.replace(self, image_embed=emb)

    def with_value_layout(self, state_range: tuple[int, int], action_range: tuple[int, int]) -> RynnConfig:
        """A copy whose value_embed knows the vocabulary's state and action bin id ranges."""
        emb = dataclasses.replace(self.value_embed, state_range=tuple(state_range), action_range=tuple(action_range))
        return dataclasses.replace(self, value_embed=emb)

    def to_dict(self) -> dict[str, Any]:
        return to_dict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RynnConfig:
        return from_dict(cls, data)

    @classmethod
    def from_json(cls, path: str | Path) -> RynnConfig:
        return from_dict(cls, json.loads(Path(path).read_text()))
