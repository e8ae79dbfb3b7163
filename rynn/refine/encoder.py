"""The language-geometry-action encoder (seed Method), at tiny scale and trained from scratch.

In place of the seed's pretrained parts (CLIP text encoder, DINOv2), which cannot be downloaded here: a byte-level
text encoder with a few transformer layers, and a small CNN per view giving patch tokens.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from rynn.constants import GRIPPER
from rynn.refine.config import RefinerConfig

PAD_BYTE = 0  # text ids are byte value + 1, so 0 is free for padding
GRIPPER_TRANSITION = 0.5  # a gripper command change larger than this between steps is a transition


def encode_text(texts: Sequence[str], length: int) -> np.ndarray:
    """Instructions -> byte ids (B, length) int64, padded with PAD_BYTE (truncated past `length` bytes)."""
    ids = np.full((len(texts), length), PAD_BYTE, dtype=np.int64)
    for i, text in enumerate(texts):
        raw = str(text).encode("utf-8")[:length]
        if not raw:
            raise ValueError(f"expected a non-empty instruction, got {text!r}")
        ids[i, :len(raw)] = np.frombuffer(raw, dtype=np.uint8).astype(np.int64) + 1
    return ids


def encoder_stack(config: RefinerConfig, layers: int) -> nn.TransformerEncoder:
    """`layers` pre-norm self-attention blocks of width config.hidden."""
    d = config.hidden
    layer = nn.TransformerEncoderLayer(d, config.heads, 4 * d, config.dropout, activation="gelu", batch_first=True,
                                       norm_first=True)
    return nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)


class CrossBlock(nn.Module):
    """Queries self-attend, cross-attend to a context, then an MLP; all pre-norm and residual."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        d, h, p = config.hidden, config.heads, config.dropout
        self.norm_self, self.norm_cross, self.norm_ctx, self.norm_mlp = (nn.LayerNorm(d) for _ in range(4))
        self.self_attn = nn.MultiheadAttention(d, h, dropout=p, batch_first=True)
        self.cross_attn = nn.MultiheadAttention(d, h, dropout=p, batch_first=True)
        self.mlp = nn.Sequential(nn.Linear(d, 4 * d), nn.GELU(), nn.Linear(4 * d, d))

    def forward(self, q: torch.Tensor, ctx: torch.Tensor, ctx_pad: torch.Tensor | None = None) -> torch.Tensor:
        """q (B, Q, D), ctx (B, C, D), ctx_pad (B, C) True where padding -> (B, Q, D)."""
        x = self.norm_self(q)
        q = q + self.self_attn(x, x, x, need_weights=False)[0]
        kv = self.norm_ctx(ctx)
        q = q + self.cross_attn(self.norm_cross(q), kv, kv, key_padding_mask=ctx_pad, need_weights=False)[0]
        return q + self.mlp(self.norm_mlp(q))


class TextEncoder(nn.Module):
    """Byte ids (B, L) -> language tokens F^l (B, L, D) and their padding mask (B, L)."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        self.embed = nn.Embedding(257, config.hidden, padding_idx=PAD_BYTE)
        self.pos = nn.Parameter(torch.randn(config.text_len, config.hidden) * 0.02)
        self.layers = encoder_stack(config, config.text_layers)

    def forward(self, ids: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        pad = ids == PAD_BYTE  # (B, L)
        x = self.embed(ids) + self.pos[: ids.shape[1]]  # (B, L, D)
        return self.layers(x, src_key_padding_mask=pad), pad


class ViewCNN(nn.Module):
    """One view (B, 3, S, S) -> patch tokens (B, g*g, D): stride-2 convolutions, log2(patch) of them."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        n, d = int(math.log2(config.patch)), config.hidden
        widths = [3] + [max(16, d // 2 ** (n - 1 - i)) for i in range(n)]
        layers: list[nn.Module] = []
        for i in range(n):
            layers += [nn.Conv2d(widths[i], widths[i + 1], 3, stride=2, padding=1), nn.GroupNorm(1, widths[i + 1]),
                       nn.GELU()]
        layers.append(nn.Conv2d(widths[-1], d, 1))
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x).flatten(2).transpose(1, 2)  # (B, D, g, g) -> (B, g*g, D)


class GeometryEncoder(nn.Module):
    """Views (B, V, 3, S, S) -> geometry tokens G (B, V*g*g, D): a CNN per view, then cross-view self-attention."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        self.views = config.views
        self.cnns = nn.ModuleDict({v: ViewCNN(config) for v in config.views})
        n_views, tokens = len(config.views), config.grid ** 2
        self.pos = nn.Parameter(torch.randn(n_views, tokens, config.hidden) * 0.02)  # per view and patch
        self.layers = encoder_stack(config, config.geometry_layers)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        tokens = torch.stack([self.cnns[v](images[:, i]) for i, v in enumerate(self.views)], dim=1)  # (B, V, P, D)
        tokens = tokens + self.pos
        return self.layers(tokens.flatten(1, 2))  # (B, V*P, D)


class RegionQFormer(nn.Module):
    """Learnable region queries cross-attending to [G; F^l] -> language-guided region tokens R (B, Nq, D)."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        self.queries = nn.Parameter(torch.randn(config.region_queries, config.hidden) * 0.02)
        self.blocks = nn.ModuleList(CrossBlock(config) for _ in range(config.region_layers))

    def forward(self, geometry: torch.Tensor, text: torch.Tensor, text_pad: torch.Tensor) -> torch.Tensor:
        ctx = torch.cat([geometry, text], dim=1)  # (B, G + L, D)
        pad = torch.cat([text_pad.new_zeros(geometry.shape[:2]), text_pad], dim=1)  # (B, G + L)
        r = self.queries.expand(geometry.shape[0], -1, -1)  # (B, Nq, D)
        for block in self.blocks:
            r = block(r, ctx, pad)
        return r


def action_dynamics(actions: torch.Tensor) -> torch.Tensor:
    """Per-step dynamics features of canonical chunks (B, K, A): gripper velocity, acceleration (backward finite
    differences, 0 at the first step) and transitions (+1 closing, -1 opening, else 0) -> (B, K, 3)."""
    g = actions[..., GRIPPER]  # (B, K)
    vel = torch.diff(g, dim=1, prepend=g[:, :1])
    acc = torch.diff(vel, dim=1, prepend=vel[:, :1])
    transition = torch.sign(vel) * (vel.abs() > GRIPPER_TRANSITION)
    return torch.stack([vel, acc, transition], dim=-1)


class ActionEncoder(nn.Module):
    """Nominal chunk dynamics fused with F^a and F^s, then a temporal transformer -> trajectory tokens T (B, K, D)."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        self.dynamics = nn.Linear(config.action_dim + 3, config.hidden)
        self.pos = nn.Parameter(torch.randn(config.chunk_size, config.hidden) * 0.02)
        self.layers = encoder_stack(config, config.temporal_layers)
        if config.state_window:  # each step's state, relative to the current one (BenchmarkAdapter.window_delta)
            self.window = nn.Linear(config.state_dim, config.hidden)

    def forward(self, canonical: torch.Tensor, f_a: torch.Tensor, f_s: torch.Tensor,
                window_delta: torch.Tensor | None = None) -> torch.Tensor:
        """canonical (B, K, A), f_a (B, K, D), f_s (B, D), window_delta (B, K, S) with state_window -> (B, K, D)."""
        feats = torch.cat([canonical, action_dynamics(canonical)], dim=-1)  # (B, K, A + 3)
        x = self.dynamics(feats) + f_a + f_s[:, None] + self.pos[: canonical.shape[1]]
        if window_delta is not None:
            x = x + self.window(window_delta)
        return self.layers(x)
