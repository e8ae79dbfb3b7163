"""The continuous action head: regresses a K-step chunk of normalised actions from the prompt's hidden states.

K x A learnable queries (one per chunk step and action dimension) join the projected last-layer hidden states of
the prompt in a small bidirectional transformer; the A query outputs of each step are concatenated and an MLP maps
them to that step's A action values (as in RynnVLA-002's action transformer).
"""

from __future__ import annotations

import math

import torch
from torch import nn

from rynn.model.config import ContinuousHeadConfig


def sinusoidal_positions(n: int, dim: int, device: torch.device, dtype: torch.dtype) -> torch.Tensor:
    """Fixed sine/cosine encodings (n, dim) of positions 0..n-1, so the head can tell prompt tokens apart."""
    pos = torch.arange(n, device=device, dtype=torch.float32)[:, None]  # (n, 1)
    freq = torch.exp(torch.arange(0, dim, 2, device=device, dtype=torch.float32) * (-math.log(10000.0) / dim))
    angles = pos * freq  # (n, dim / 2)
    return torch.cat([angles.sin(), angles.cos()], dim=-1)[:, :dim].to(dtype)  # (n, dim)


class ContinuousActionHead(nn.Module):
    """Prompt hidden states (B, P, D_backbone) + key-padding mask (B, P) -> actions (B, K, A)."""

    def __init__(self, cfg: ContinuousHeadConfig, backbone_dim: int, chunk_size: int, action_dim: int) -> None:
        super().__init__()
        d = cfg.hidden_size
        self.chunk_size, self.action_dim = chunk_size, action_dim
        self.proj = nn.Linear(backbone_dim, d)
        self.queries = nn.Parameter(torch.randn(chunk_size * action_dim, d) * 0.02)  # (K*A, d)
        layer = nn.TransformerEncoderLayer(
            d_model=d,
            nhead=cfg.num_heads,
            dim_feedforward=d * cfg.mlp_ratio,
            dropout=cfg.dropout,
            activation="gelu",
            batch_first=True,
            norm_first=True,
        )
        self.encoder = nn.TransformerEncoder(layer, cfg.num_layers, norm=nn.LayerNorm(d), enable_nested_tensor=False)
        self.mlp = nn.Sequential(
            nn.LayerNorm(action_dim * d),
            nn.Linear(action_dim * d, d),
            nn.GELU(),
            nn.Linear(d, action_dim),
        )

    def forward(self, prompt_hidden: torch.Tensor, prompt_mask: torch.Tensor) -> torch.Tensor:
        """prompt_hidden (B, P, D), prompt_mask (B, P) bool True on real prompt tokens -> actions (B, K, A)."""
        b, p, _ = prompt_hidden.shape
        q = self.queries.shape[0]
        x = self.proj(prompt_hidden.to(self.proj.weight.dtype))  # (B, P, d)
        x = x + sinusoidal_positions(p, x.shape[-1], x.device, x.dtype)  # (B, P, d)
        x = torch.cat([x, self.queries.unsqueeze(0).expand(b, -1, -1)], dim=1)  # (B, P + K*A, d)
        keep = torch.cat([prompt_mask, prompt_mask.new_ones(b, q)], dim=1)  # (B, P + K*A)
        x = self.encoder(x, src_key_padding_mask=~keep)  # (B, P + K*A, d)
        out = x[:, p:].reshape(b, self.chunk_size, -1)  # (B, K, A*d)
        return self.mlp(out)  # (B, K, A)
